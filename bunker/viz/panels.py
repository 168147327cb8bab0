"""Which signals each paper figure shows, shared by the Rerun blueprint and the matplotlib figures.

What an experiment shows comes from the ``report`` section of its file
(:class:`bunker.spec.world.ReportSpec`): ``panels`` picks one of :data:`PANEL_SETS` and
``sinkage_plot`` adds the Fig 19 sinkage panels. The functions here take that section, the
:class:`~bunker.spec.ExperimentSpec`, or the name of an experiment in ``params/experiments``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from bunker.columns import COLUMNS
from bunker.spec import ExperimentSpec
from bunker.spec.world import PANEL_SETS as _SET_NAMES
from bunker.spec.world import ReportSpec

SIM_COLOR = (214, 39, 40)
"""Simulation colour (RGB), red as in the paper."""
MEASURED_COLOR = (31, 119, 180)
"""Measurement colour (RGB), blue as in the paper."""


@dataclass(frozen=True)
class Panel:
    """One time-series panel of a paper figure.

    Attributes:
        letter: panel letter in the paper figure (``"b"``).
        key: entity/series name (``"yaw"``, ``"pitch_nose_up"``), unique per figure.
        title: human-readable quantity.
        column: column of the signal table (``bunker.columns``) the series comes from.
        unit: SI unit of the plotted values.
        sign: factor applied to the column (-1 turns the project's nose-down pitch into the paper's
            nose-up pitch).
        fallbacks: columns used, in order, when ``column`` is absent from a table.
    """

    letter: str
    key: str
    title: str
    column: str
    unit: str
    sign: float = 1.0
    fallbacks: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """Axis/view label with the unit, e.g. ``"yaw angle [rad]"``."""
        return f"{self.title} [{self.unit}]"

    def values(self, table: pd.DataFrame | None) -> np.ndarray | None:
        """The panel's values from ``table`` (float array, sign applied), or None if it has none."""
        if table is None:
            return None
        for col in (self.column, *self.fallbacks):
            if col in table.columns:
                return self.sign * pd.to_numeric(table[col], errors="coerce").to_numpy(dtype=float)
        return None


def _p(
    letter: str, column: str, title: str, *, key: str | None = None, sign: float = 1.0, fallbacks=()
) -> Panel:
    return Panel(letter, key or column, title, column, COLUMNS[column].unit, sign, tuple(fallbacks))


STANDARD_PANELS: tuple[Panel, ...] = (
    _p("b", "yaw", "yaw angle"),
    _p("c", "vx", "velocity along x"),
    _p("d", "vy", "velocity along y"),
    _p("e", "speed", "linear velocity"),
    _p("f", "yaw_rate", "angular velocity"),
)
"""Panels (b)-(f) of Figs 15, 16, 18, 20; panel (a) is the horizontal trajectory."""

STEP_PANELS: tuple[Panel, ...] = (
    _p("b", "pitch_rate", "pitch angle rate (nose up +)", key="pitch_rate_nose_up", sign=-1.0),
    _p("c", "pitch", "pitch angle (nose up +)", key="pitch_nose_up", sign=-1.0),
    _p("d", "long_accel", "longitudinal acceleration", fallbacks=("imu_ax",)),
)
"""Panels (b)-(d) of Fig 21 (overcoming a step), in the paper's nose-up-positive sign."""

SINKAGE_PANELS: tuple[Panel, ...] = (
    _p("a", "sinkage_grouser13_left", "grouser sinkage, element 13, left track"),
    _p("b", "sinkage_grouser13_right", "grouser sinkage, element 13, right track"),
)
"""Fig 19: sinkage of the grouser of the 13th element (shown for the Fig 18 and Fig 20 runs)."""

SPROCKET_PANELS: tuple[Panel, ...] = (
    _p("", "sprocket_left", "left sprocket speed"),
    _p("", "sprocket_right", "right sprocket speed"),
)
"""Sprocket speeds relative to the chassis (the published inputs of Figs 15-20)."""

PANEL_SETS: dict[str, tuple[Panel, ...]] = {"standard": STANDARD_PANELS, "step": STEP_PANELS}
"""The time-series panels of each ``report.panels`` value (:data:`bunker.spec.world.PANEL_SETS`)."""
if tuple(PANEL_SETS) != _SET_NAMES:  # the spec validates the names, this module defines the sets
    raise ImportError(f"bunker.viz.panels.PANEL_SETS {tuple(PANEL_SETS)} != bunker.spec.world {_SET_NAMES}")

Experiment = str | ExperimentSpec | ReportSpec
"""What the functions below take: an experiment name (``params/experiments/<name>.yaml``), its spec,
or its ``report`` section."""


def report_of(experiment: Experiment, params_dir: Path | None = None) -> ReportSpec:
    """The ``report`` section of an experiment (given by name, spec or the section itself).

    Raises:
        SpecError: a name that is not an experiment in ``params_dir`` (default ``params/``).
    """
    if isinstance(experiment, ReportSpec):
        return experiment
    if isinstance(experiment, ExperimentSpec):
        return experiment.report
    from bunker.spec.experiment import load_experiment

    return load_experiment(str(experiment), params_dir).report


def figure_number(experiment: Experiment) -> int | None:
    """The paper figure the experiment reproduces (``report.figure``), or None."""
    return report_of(experiment).figure


def is_step(experiment: Experiment) -> bool:
    """True when the experiment shows the step-climbing panels (``report.panels: step``, Fig 21)."""
    return report_of(experiment).panels == "step"


def has_sinkage(experiment: Experiment) -> bool:
    """True when the experiment has the grouser-sinkage figure (``report.sinkage_plot``, Figs 18, 20)."""
    return report_of(experiment).sinkage_plot


def main_panels(experiment: Experiment) -> tuple[Panel, ...]:
    """Time-series panels of the experiment's figure (without the trajectory panel (a))."""
    return PANEL_SETS[report_of(experiment).panels]


def all_panels(experiment: Experiment) -> tuple[Panel, ...]:
    """All time-series panels of an experiment: its figure's, the Fig 19 sinkage ones, the sprockets."""
    report = report_of(experiment)
    return main_panels(report) + (SINKAGE_PANELS if has_sinkage(report) else ()) + SPROCKET_PANELS


def check_table(name: str, table: object, required: tuple[str, ...]) -> pd.DataFrame:
    """Check ``table`` is a DataFrame with ``t`` (finite, non-decreasing) and ``required`` columns."""
    if not isinstance(table, pd.DataFrame):
        raise ValueError(f"{name}: expected a pandas DataFrame, got {type(table).__name__}")
    missing = [c for c in ("t", *required) if c not in table.columns]
    if missing:
        raise ValueError(f"{name}: missing columns {missing}; has {list(table.columns)}")
    t = pd.to_numeric(table["t"], errors="coerce").to_numpy(dtype=float)
    if t.size == 0:
        raise ValueError(f"{name}: no rows")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0.0):
        raise ValueError(f"{name}: column 't' must be finite and non-decreasing")
    return table


def _signal_columns_required(experiment: Experiment) -> tuple[str, ...]:
    """Columns of the simulated table that the experiment's panels need."""
    report = report_of(experiment)
    need = ["x", "y"]
    panels = list(main_panels(report)) + (list(SINKAGE_PANELS) if has_sinkage(report) else [])
    need += [p.column for p in panels if not p.fallbacks]
    return tuple(dict.fromkeys(need))


def check_signals(signals: object, experiment: Experiment) -> pd.DataFrame:
    """Validate a simulated signal table for ``experiment``; raise ValueError naming what is wrong."""
    report = report_of(experiment)
    table = check_table("signals", signals, _signal_columns_required(report))
    for p in main_panels(report):
        if p.values(table) is None:
            raise ValueError(
                f"signals: panel {p.key!r} needs column {p.column!r} or one of {list(p.fallbacks)}; "
                f"has {list(table.columns)}"
            )
    return table


def check_measured(measured: object) -> pd.DataFrame | None:
    """Validate an optional measured table (only ``t`` is required); return it or None."""
    return None if measured is None else check_table("measured", measured, ())
