"""Visualisation: Rerun recordings of runs and paper-style report figures.

Never imported by ``bunker.sim`` or ``bunker.metrics``: the simulator fills a
:class:`~bunker.viz.scene.SceneTrajectory`, and the pipeline hands it with the signal tables to
:func:`~bunker.viz.rerun_log.write_rrd` / :func:`~bunker.viz.figures.plot_experiment`. Import the
submodules directly (``from bunker.viz.rerun_log import write_rrd``); this package imports nothing
heavy on its own.
"""
