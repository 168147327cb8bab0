"""Which signals each paper figure shows, shared by the Rerun blueprint and the matplotlib figures.

The figure is picked from the experiment name: the first ``fig<NN>`` (or ``figure_<NN>``) in it, case
insensitive (``"fig21_step"`` -> 21). Names without a figure number get the standard panels of
Figs 15, 16, 18 and 20.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np
import pandas as pd

from bunker.columns import COLUMNS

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

STEP_FIGURE = 21
SINKAGE_FIGURES = (18, 20)

_FIG_RE = re.compile(r"fig(?:ure)?[_\- ]?0*(\d+)", re.IGNORECASE)


def figure_number(experiment: str) -> int | None:
    """Paper figure number named in an experiment name (``"fig15_step_steering"`` -> 15), else None."""
    m = _FIG_RE.search(str(experiment))
    return int(m.group(1)) if m else None


def is_step(experiment: str) -> bool:
    """True for the step-climbing experiment (Fig 21)."""
    return figure_number(experiment) == STEP_FIGURE


def has_sinkage(experiment: str) -> bool:
    """True for the experiments whose grouser sinkage the paper shows (Figs 18 and 20)."""
    return figure_number(experiment) in SINKAGE_FIGURES


def main_panels(experiment: str) -> tuple[Panel, ...]:
    """Time-series panels of the experiment's paper figure (without the trajectory panel (a))."""
    return STEP_PANELS if is_step(experiment) else STANDARD_PANELS


def all_panels(experiment: str) -> tuple[Panel, ...]:
    """All time-series panels of an experiment: its figure's, Fig 19 sinkage (Figs 18, 20), sprockets."""
    return main_panels(experiment) + (SINKAGE_PANELS if has_sinkage(experiment) else ()) + SPROCKET_PANELS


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


def _signal_columns_required(experiment: str) -> tuple[str, ...]:
    """Columns of the simulated table that the experiment's panels need."""
    need = ["x", "y"]
    panels = list(main_panels(experiment)) + (list(SINKAGE_PANELS) if has_sinkage(experiment) else [])
    need += [p.column for p in panels if not p.fallbacks]
    return tuple(dict.fromkeys(need))


def check_signals(signals: object, experiment: str) -> pd.DataFrame:
    """Validate a simulated signal table for ``experiment``; raise ValueError naming what is wrong."""
    table = check_table("signals", signals, _signal_columns_required(experiment))
    for p in main_panels(experiment):
        if p.values(table) is None:
            raise ValueError(
                f"signals: panel {p.key!r} needs column {p.column!r} or one of {list(p.fallbacks)}; "
                f"has {list(table.columns)}"
            )
    return table


def check_measured(measured: object) -> pd.DataFrame | None:
    """Validate an optional measured table (only ``t`` is required); return it or None."""
    return None if measured is None else check_table("measured", measured, ())
