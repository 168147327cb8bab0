"""The paper's published TIC values and the summary table that puts the project's beside them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import pandas as pd

from bunker.metrics.compare import NO_MEASUREMENT

NOT_SCORED = "not scored"
"""Status of a paper row whose experiment has no project scores at all."""

EXPERIMENTS: dict[str, str] = {
    "fig15": "indoor step steering (VICON + IMU), V = 0.5 m/s, omega = 1 rad/s",
    "fig16": "indoor ramp steering (VICON + IMU), V = 1 m/s, omega ramp 0 -> 1 rad/s",
    "fig18": "outdoor pivot turn (RTK GPS + IMU), V = 0, omega = 1 rad/s",
    "fig20": "outdoor step steering (RTK GPS + IMU), V = 0.5 m/s, omega = 1 rad/s",
    "fig21": "overcoming a 0.153 m step on concrete (IMU only), V = 0.5 m/s",
}
"""Paper figures with TIC values, keyed as in :func:`paper_tic_table`."""

# (figure, paper label, project column, TIC) from the figure captions of the paper.
_PAPER = [
    ("fig15", "yaw angle", "yaw", 0.004),
    ("fig15", "velocity of the centre of mass along x", "vx", 0.039),
    ("fig15", "velocity of the centre of mass along y", "vy", 0.046),
    ("fig15", "linear velocity V", "speed", 0.028),
    ("fig15", "angular velocity omega", "yaw_rate", 0.037),
    ("fig16", "yaw angle", "yaw", 0.005),
    ("fig16", "velocity of the centre of mass along x", "vx", 0.060),
    ("fig16", "velocity of the centre of mass along y", "vy", 0.048),
    ("fig16", "linear velocity V", "speed", 0.021),
    ("fig16", "angular velocity omega", "yaw_rate", 0.044),
    ("fig18", "yaw angle", "yaw", 0.012),
    ("fig18", "velocity of the centre of mass along x", "vx", 0.756),
    ("fig18", "velocity of the centre of mass along y", "vy", 0.740),
    ("fig18", "linear velocity V", "speed", 0.424),
    ("fig18", "angular velocity omega", "yaw_rate", 0.037),
    ("fig20", "yaw angle", "yaw", 0.012),
    ("fig20", "velocity of the centre of mass along x", "vx", 0.216),
    ("fig20", "velocity of the centre of mass along y", "vy", 0.212),
    ("fig20", "linear velocity V", "speed", 0.068),
    ("fig20", "angular velocity omega", "yaw_rate", 0.080),
    ("fig21", "pitch angle rate", "pitch_rate", 0.229),
    ("fig21", "pitch angle", "pitch", 0.101),
    ("fig21", "longitudinal acceleration", "long_accel", 0.374),
]


def paper_tic_table() -> pd.DataFrame:
    """The TIC values published in the captions of Figs 15, 16, 18, 20 and 21.

    Signals are mapped to project columns: yaw angle -> ``yaw``, velocities along x/y -> ``vx``/``vy``,
    linear velocity V -> ``speed``, angular velocity omega -> ``yaw_rate``, pitch angle rate ->
    ``pitch_rate``, pitch angle -> ``pitch``, longitudinal acceleration -> ``long_accel``. (Fig 21 plots
    the pitch nose-up positive; TIC is unchanged when both series change sign.)

    Returns:
        Columns figure (``fig15``...), description, signal, paper_label, tic [-].
    """
    rows = [
        {"figure": f, "description": EXPERIMENTS[f], "signal": s, "paper_label": label, "tic": v}
        for f, label, s, v in _PAPER
    ]
    return pd.DataFrame(rows, columns=["figure", "description", "signal", "paper_label", "tic"])


def summary_table(
    project_scores: pd.DataFrame, experiments: Mapping[str, str] | Sequence[str]
) -> pd.DataFrame:
    """The paper's TIC beside the project's, one row per published value.

    Args:
        project_scores: concatenated :func:`bunker.metrics.score_table` outputs (columns experiment,
            signal, tic, n, status).
        experiments: project experiment name -> paper figure key (``fig15``...), or a list of names that
            are the figure keys themselves.

    Returns:
        Columns figure, experiment, signal, paper_label, paper_tic, project_tic, project_n, status.
        ``project_tic`` is the project's TIC where a measurement exists and otherwise the text
        "no measurement" (or "not scored" when the experiment has no scores at all), never a number.

    Raises:
        KeyError: an unknown figure key, or ``project_scores`` lacks a required column.
    """
    need = {"experiment", "signal", "tic", "n", "status"}
    if not need <= set(project_scores.columns):
        raise KeyError(f"project_scores lacks column(s) {sorted(need - set(project_scores.columns))}")
    mapping = dict(experiments) if isinstance(experiments, Mapping) else {e: e for e in experiments}
    bad = {e: f for e, f in mapping.items() if f not in EXPERIMENTS}
    if bad:
        raise KeyError(f"unknown paper figure(s) {bad}; known: {list(EXPERIMENTS)}")
    paper = paper_tic_table()
    rows = []
    for exp, fig in mapping.items():
        scores = project_scores[project_scores["experiment"] == exp]
        for _, p in paper[paper["figure"] == fig].iterrows():
            hit = scores[scores["signal"] == p["signal"]]
            if scores.empty:
                value, n, status = NOT_SCORED, 0, NOT_SCORED
            elif hit.empty or hit.iloc[0]["status"] != "ok" or not int(hit.iloc[0]["n"]) > 0:
                value, n, status = NO_MEASUREMENT, 0, NO_MEASUREMENT
            else:
                value, n, status = float(hit.iloc[0]["tic"]), int(hit.iloc[0]["n"]), "ok"
            rows.append(
                {
                    "figure": fig,
                    "experiment": exp,
                    "signal": p["signal"],
                    "paper_label": p["paper_label"],
                    "paper_tic": float(p["tic"]),
                    "project_tic": value,
                    "project_n": n,
                    "status": status,
                }
            )
    cols = [
        "figure",
        "experiment",
        "signal",
        "paper_label",
        "paper_tic",
        "project_tic",
        "project_n",
        "status",
    ]
    out = pd.DataFrame(rows, columns=cols)
    out["project_tic"] = out["project_tic"].astype(object)
    return out
