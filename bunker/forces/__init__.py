"""Constitutive force laws (terrain contact, Bekker, Janosi, bulldozing, grousers, ...).

Pure functions of kinematic quantities and parameters: no Exudyn, no time stepping, no file reading.
"""
