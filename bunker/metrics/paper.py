"""The paper's published TIC values (the experiments' ``report.paper_tic``) and the summary table that
puts the project's beside them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from bunker.metrics.accuracy import NOT_ASSESSED
from bunker.metrics.compare import NO_MEASUREMENT

NOT_SCORED = "not scored"
"""Status of a paper row whose experiment has no project scores at all."""


def paper_experiments(params_dir: Path | None = None) -> dict[str, str]:
    """The experiments with TIC values from the paper: name -> description (``report`` section).

    Args:
        params_dir: the parameter directory (default ``params/``).
    """
    return {e.name: e.report.description for e in _with_paper_tic(params_dir)}


def _with_paper_tic(params_dir: Path | None):
    from bunker.spec import list_experiments
    from bunker.spec.experiment import load_experiment

    specs = (load_experiment(name, params_dir) for name in list_experiments(params_dir))
    return [e for e in specs if e.report.paper_tic]


def paper_tic_table(params_dir: Path | None = None) -> pd.DataFrame:
    """The TIC values the paper publishes, from the ``report.paper_tic`` sections of the experiments.

    The values are those of the captions of Figs 15, 16, 18, 20 and 21, each signal given as a project
    column: yaw angle -> ``yaw``, velocities along x/y -> ``vx``/``vy``, linear velocity V -> ``speed``,
    angular velocity omega -> ``yaw_rate``, pitch angle rate -> ``pitch_rate``, pitch angle ->
    ``pitch``, longitudinal acceleration -> ``long_accel``. (Fig 21 plots the pitch nose-up positive;
    TIC is unchanged when both series change sign.)

    Args:
        params_dir: the parameter directory (default ``params/``).

    Returns:
        Columns figure (the experiment, ``fig15``...), description, signal, paper_label, tic [-];
        experiments in name order, signals in file order.
    """
    rows = [
        {
            "figure": e.name,
            "description": e.report.description,
            "signal": t.signal,
            "paper_label": t.label,
            "tic": t.value,
        }
        for e in _with_paper_tic(params_dir)
        for t in e.report.paper_tic
    ]
    return pd.DataFrame(rows, columns=["figure", "description", "signal", "paper_label", "tic"])


def summary_table(
    project_scores: pd.DataFrame,
    experiments: Mapping[str, str] | Sequence[str],
    params_dir: Path | None = None,
) -> pd.DataFrame:
    """The paper's TIC beside the project's, one row per published value.

    Args:
        project_scores: concatenated :func:`bunker.metrics.score_table` outputs (columns experiment,
            signal, tic, n, status).
        experiments: project experiment name -> paper figure key (``fig15``...), or a list of names that
            are the figure keys themselves.
        params_dir: where the paper's values are read (:func:`paper_tic_table`; default ``params/``).

    Returns:
        Columns figure, experiment, signal, paper_label, paper_tic, project_tic, project_n, status,
        accuracy. ``project_tic`` is the project's TIC where a measurement exists and otherwise the text
        "no measurement" (or "not scored" when the experiment has no scores at all), never a number;
        ``accuracy`` is the score's (:mod:`bunker.metrics.accuracy`: "receiver-limited" when the
        measurement's noise alone would give a TIC of at least 0.1; "not assessed" without a score or
        noise estimate).

    Raises:
        KeyError: an unknown figure key, or ``project_scores`` lacks a required column.
    """
    need = {"experiment", "signal", "tic", "n", "status"}
    if not need <= set(project_scores.columns):
        raise KeyError(f"project_scores lacks column(s) {sorted(need - set(project_scores.columns))}")
    mapping = dict(experiments) if isinstance(experiments, Mapping) else {e: e for e in experiments}
    paper = paper_tic_table(params_dir)
    known = list(dict.fromkeys(paper["figure"]))
    bad = {e: f for e, f in mapping.items() if f not in known}
    if bad:
        raise KeyError(f"unknown paper figure(s) {bad}; known: {known}")
    rows = []
    for exp, fig in mapping.items():
        scores = project_scores[project_scores["experiment"] == exp]
        for _, p in paper[paper["figure"] == fig].iterrows():
            hit = scores[scores["signal"] == p["signal"]]
            accuracy = str(hit.iloc[0]["accuracy"]) if not hit.empty and "accuracy" in hit else NOT_ASSESSED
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
                    "accuracy": accuracy if status == "ok" else NOT_ASSESSED,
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
        "accuracy",
    ]
    out = pd.DataFrame(rows, columns=cols)
    out["project_tic"] = out["project_tic"].astype(object)
    return out
