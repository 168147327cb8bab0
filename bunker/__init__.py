"""bunker: an open simulator of the AgileX Bunker Pro tracked robot.

Layers (arrows point one way): ``spec`` (typed parameters from ``params/``) -> ``model`` (Exudyn
topology) -> ``sim`` (inputs, solver, sensors, ``run``). ``forces`` holds the pure constitutive laws,
``data`` the measurement readers, ``metrics`` the agreement measures and ``viz`` the Rerun logging and
report figures. Frames and units: see :mod:`bunker.conventions`.
"""

__version__ = "0.1.0"
"""The package version (``pyproject.toml`` reads it from here); :mod:`bunker.version` adds the git commit."""
