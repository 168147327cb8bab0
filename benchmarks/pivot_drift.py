"""The fig18 pivot turn's drift and slip asymmetry (issue 14, items 4 and 5).

Usage:
    python benchmarks/pivot_drift.py [--runs-dir DIR] [--data-dir DIR] [--n 120] [--no-full]
        [--json OUT]

Item 4, where the backward drift and the different track slips come from. Over the steady part of
the pivot (t >= 6 s) it prints the mean forward speed of RP in the chassis frame (``v_forward``, the
drift), the lateral one, the yaw rate, the slips of both tracks and the ICR's x, for
- the full model: ``as_published`` and ``corrected`` at 80 elements, ``corrected`` at ``--n``;
- the reduced model (rigid belt, same soil law): both variants as they are and with the input
  mirrored (left and right sprocket tables swapped: the mirror image of the turn, clockwise). A
  vehicle that is its own mirror image turns the mirrored input into the mirrored motion: the same
  drift, the opposite yaw rate, the two slips swapped;
- the reduced model with the vehicle's CoM moved back (chassis CoM shifted along x), which tests
  the fore-aft load distribution as the cause.

Item 5, the reduced model against the full one on fig18: TIC of ``speed`` (what the pipeline's
reduced_vs_full reports), and the measures that fit a turn on the spot: the RMSE and the mean
difference of the drift (``v_forward``) and of the speed [m/s], with the full model's speed mean and
fluctuation; the same after a 0.5 s moving mean (``*_mean``: the grouser-passing oscillation
removed) and the correlation of the two speeds.

Runs are kept as ``DIR/fig18_<variant>_<n>/signals.csv`` (full model, as in element_count.py) and
``DIR/fig18_<variant>_reduced[_mirrored|_com<i>]/signals.csv`` and read back when present;
``--no-full`` skips the full-model runs that are not there.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from element_count import data_dir, signals_of  # noqa: E402

T_STEADY = 6.0
"""Start of the steady part of the pivot [s] (the recorded turn starts at about 4 s; from 5 s on the
means over 1-10 s spans of the whole run agree to 0.002 m/s and 0.01 in slip)."""
GROUSER_MEAN_S = 0.5
"""Moving-mean window [s] that removes the grouser-passing oscillation (0.0586 m at the track's
0.35 m/s: 6 Hz, out of phase between the two models) from the compared drift and speed."""
COLUMNS = ("v_forward", "v_lateral", "yaw_rate", "slip_left", "slip_right", "icr_x")
COM_OVERRIDES = ("[-0.005443, 0.12598, 0.287]", "[-0.024454, 0.12598, 0.287]")
"""``vehicle.chassis.com_m`` (authors' frame) of the CoM test: the chassis CoM moved back from x = 0.035358
by 4.08 and 5.98 cm, which puts the vehicle's CoM (x = +0.030 m from A, 3 cm ahead of the bogie
pivot between the road wheels) over the bogie pivot and 1.9 cm behind it."""


def with_body_velocity(d: pd.DataFrame) -> pd.DataFrame:
    """``d`` with ``v_lateral``: RP's horizontal velocity along the chassis' left axis [m/s]."""
    d = d.copy()
    d["v_lateral"] = -np.sin(d["yaw"]) * d["vx"] + np.cos(d["yaw"]) * d["vy"]
    return d


def steady_means(d: pd.DataFrame) -> dict[str, float]:
    """Means of :data:`COLUMNS` over t >= :data:`T_STEADY` [m/s, rad/s, -, m]; ``t_end`` the run's end [s]."""
    d = with_body_velocity(d)
    m = d["t"] >= T_STEADY
    return {**{c: float(d[c][m].mean()) for c in COLUMNS}, "t_end": float(d["t"].iloc[-1])}


def mirrored(sin):
    """The sprocket input with the left and right tables swapped (the turn's mirror image)."""
    return dataclasses.replace(
        sin, left=sin.right, right=sin.left, description=f"{sin.description}, mirrored"
    )


def reduced(
    variant: str, data: Path, runs_dir: Path, mirror: bool = False, overrides: tuple[str, ...] = ()
) -> pd.DataFrame:
    """Signals of the reduced model on fig18's recorded input (mirrored when asked), kept in ``runs_dir``.

    The file is named by the variant, ``_mirrored`` and the index of ``overrides`` in
    :data:`COM_OVERRIDES` (``_com<i>``); other overrides are not cached.
    """
    name = f"fig18_{variant}_reduced" + ("_mirrored" if mirror else "")
    if overrides:
        name += "".join(f"_com{COM_OVERRIDES.index(o.split('=', 1)[1])}" for o in overrides)
    f = runs_dir / name / "signals.csv"
    if f.is_file():
        return pd.read_csv(f)
    sys.exudynFast = True
    from bunker.atomic import atomic_write_text
    from bunker.sim.inputs import select_input
    from bunker.sim.run import run
    from bunker.spec import load_setup

    setup = load_setup("fig18", variant=variant, overrides=list(overrides))
    sin = select_input(setup.experiment, data)
    d = run(setup, data_dir=data, model="reduced", sprocket_input=mirrored(sin) if mirror else sin).signals
    f.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(f, d.to_csv(index=False, float_format="%.17g"))
    return d


def reduced_vs_full(red: pd.DataFrame, full: pd.DataFrame) -> dict[str, float]:
    """Item 5: TIC of speed and the RMSE / mean difference of drift and speed, reduced against full."""
    from bunker.metrics.tic import bias, rmse, tic

    k = min(len(red), len(full))
    r, f = with_body_velocity(red.iloc[:k]), with_body_velocity(full.iloc[:k])
    if not np.allclose(r["t"].to_numpy(), f["t"].to_numpy()):
        raise ValueError("reduced and full signals have different output times")
    m = (f["t"] >= T_STEADY).to_numpy()
    out = {
        "tic_speed": tic(r["speed"], f["speed"]),
        "tic_v_forward": tic(r["v_forward"], f["v_forward"]),
        "tic_yaw_rate": tic(r["yaw_rate"], f["yaw_rate"]),
        "rmse_v_forward_m_s": rmse(r["v_forward"], f["v_forward"]),
        "bias_v_forward_m_s": bias(r["v_forward"][m], f["v_forward"][m]),
        "rmse_speed_m_s": rmse(r["speed"], f["speed"]),
        "bias_speed_m_s": bias(r["speed"][m], f["speed"][m]),
        "full_speed_mean_m_s": float(f["speed"][m].mean()),
        "full_speed_std_m_s": float(f["speed"][m].std()),
        "reduced_speed_mean_m_s": float(r["speed"][m].mean()),
        "reduced_speed_std_m_s": float(r["speed"][m].std()),
    }
    w = max(1, round(GROUSER_MEAN_S / float(f["t"].iloc[1] - f["t"].iloc[0])))
    rv, fv = (x["v_forward"].rolling(w, center=True, min_periods=1).mean() for x in (r, f))
    rs, fs = (x["speed"].rolling(w, center=True, min_periods=1).mean() for x in (r, f))
    out["rmse_v_forward_mean_m_s"] = rmse(rv, fv)
    out["tic_speed_mean"] = tic(rs, fs)
    out["correlation_speed"] = float(np.corrcoef(r["speed"][m], f["speed"][m])[0, 1])
    # what the speed TIC is made of: the difference of the means and of the fluctuations around them
    out["rms_speed_fluctuation_difference_m_s"] = float(
        np.sqrt(
            np.mean(((r["speed"][m] - r["speed"][m].mean()) - (f["speed"][m] - f["speed"][m].mean())) ** 2)
        )
    )
    return out


def _row(label: str, v: dict[str, float]) -> str:
    return (
        f"| {label} | {T_STEADY:g}-{v['t_end']:.4g} s | {v['v_forward']:+.4f} | {v['v_lateral']:+.4f} | "
        f"{v['yaw_rate']:+.3f} | "
        f"{v['slip_left']:+.3f} | {v['slip_right']:+.3f} | {v['icr_x']:+.4f} |"
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs-dir", type=Path, default=Path("/tmp/bunker_element_count"))
    ap.add_argument("--data-dir")
    ap.add_argument("--n", type=int, default=120, help="the finer element count of the full model")
    ap.add_argument("--no-full", action="store_true", help="skip full-model runs not already in --runs-dir")
    ap.add_argument("--json", type=Path, help="also write the tables as JSON")
    a = ap.parse_args(argv)
    data = data_dir(a.data_dir)
    rows: dict[str, dict[str, float]] = {}
    full = {}
    for variant, n in (("as_published", 80), ("corrected", 80), ("corrected", a.n)):
        if a.no_full and not (a.runs_dir / f"fig18_{variant}_{n}" / "signals.csv").is_file():
            continue
        full[(variant, n)] = signals_of("fig18", variant, n, a.runs_dir, data)
        rows[f"full, {variant}, {n} elements"] = steady_means(full[(variant, n)])
    red = {}
    for variant in ("as_published", "corrected"):
        red[variant] = reduced(variant, data, a.runs_dir)
        rows[f"reduced, {variant}"] = steady_means(red[variant])
        rows[f"reduced, {variant}, mirrored input"] = steady_means(
            reduced(variant, data, a.runs_dir, mirror=True)
        )
    from bunker.spec import load_setup

    base = load_setup("fig18")
    for com in COM_OVERRIDES:
        over = (f"vehicle.chassis.com_m={com}",)
        x_cm = load_setup("fig18", overrides=list(over)).vehicle.mass_properties()[1][0]
        rows[f"reduced, as_published, vehicle CoM at x = {x_cm:+.3f} m"] = steady_means(
            reduced("as_published", data, a.runs_dir, overrides=over)
        )
    x0 = base.vehicle.mass_properties()[1][0]
    print(f"fig18 pivot turn, means over t >= {T_STEADY:g} s (vehicle CoM at x = {x0:+.3f} m from A)")
    print(
        "| run | means over | v_forward (drift) [m/s] | v_lateral [m/s] | yaw rate [rad/s] "
        "| slip left | slip right | icr_x [m] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for label, v in rows.items():
        print(_row(label, v))
    cmp = {
        v: reduced_vs_full(red[v], full[(v, 80)]) for v in ("as_published", "corrected") if (v, 80) in full
    }
    print(f"\nreduced against full model on fig18 (whole run; means and biases over t >= {T_STEADY:g} s)")
    keys = list(cmp["as_published"])
    print("| variant | " + " | ".join(keys) + " |")
    print("|---" * (1 + len(keys)) + "|")
    for v, c in cmp.items():
        print(f"| {v} | " + " | ".join(f"{c[k]:.4g}" for k in keys) + " |")
    if a.json:
        a.json.write_text(json.dumps({"steady_means": rows, "reduced_vs_full": cmp}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
