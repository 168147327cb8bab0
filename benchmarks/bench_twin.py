"""The synthetic twin benchmark (issue 13, item 4): does a calibration find moved parameters again?

1. **Twin**: the full model runs fig20 (fitted) and fig18 (held out: the same sandy loam, a turn on the
   spot) with the sandy loam's ``kphi`` x 0.6, ``K`` x 1.8 and the roller-track kinetic friction
   ``mu_k`` x 1.3; the sensor models read the runs with noise (IMU white noise and bias random walk,
   RTK GNSS fixes at 5 Hz, the encoders), written as ROS 2 bags (:func:`bunker.calibrate.twin.make_twin`).
2. **Preprocess** each bag as a field recording (its ``preprocess.yaml``): ``measured.csv``.
3. **Calibrate** from the defaults on fig20 alone (:func:`bunker.calibrate.calibrate`, default the
   reduced model: one evaluation of a 15 s window costs about 1-3 s of CPU against 2-10 min for the
   full model on this machine, so a 3-parameter fit of 20-60 evaluations is minutes instead of hours;
   the reduced model has no roller-track contacts, so ``mu_k`` is expected to come out "poorly
   determined", and its kphi and K carry the reduced model's own bias against the full model).
4. **Re-score** with the full model at the defaults and at the fitted values on fig20 and fig18 (each
   over its measurement's span), TIC as the pipeline scores it (:mod:`bunker.steps.calibration`).

Prints the recovered values against the truth, which the fit reports as determined or not, and TIC
before / after on the fitted and the held-out experiment; ``--work DIR`` keeps every step, and a step
whose outputs are there is not run again (the full-model runs are the slow part: RTF 5 on an idle
machine, 40-80 on a loaded one).

    python benchmarks/bench_twin.py --work /tmp/twin_bench            # 15 s windows (defaults)
    python benchmarks/bench_twin.py --work /tmp/tb --stop-time 10 --model reduced-then-full
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

FITTED, HELD_OUT = "fig20", "fig18"
MOVED = {
    "terrain.soils.sandy_loam.kphi": "x0.6",
    "terrain.soils.sandy_loam.K": "x1.8",
    "vehicle.roller_contact.friction.mu_k": "x1.3",
}
SIGNALS = ["yaw_rate", "speed", "vx", "vy"]  # what IMU + GNSS measure (no heading source: no yaw)
RECOVERY = 0.15  # item 4: a determined parameter within 15 %
FIT_OVERRIDES = ["reduced.min_step_size_s=1.25e-3"]
"""Over bunker.calibrate's fixed 10 ms reduced step: the step may halve where Newton fails (on this soft
soil the fixed step fails at kphi x 0.6 with the default K, so the truth itself would be a penalty)."""


def _log(msg: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def _twin(work: Path, experiment: str, args) -> dict:
    from bunker.calibrate.twin import make_twin, read_twin

    d = work / "twin_full" / experiment
    if (d / "twin.json").is_file() and (work / "twin_full" / "truth" / experiment / "signals.csv").is_file():
        _log(f"twin {experiment}: kept ({d})")
        return read_twin(d)
    _log(f"twin {experiment}: the {args.twin_model} model, {args.stop_time:g} s ...")
    t0 = time.perf_counter()
    doc = make_twin(
        experiment,
        MOVED,
        out_dir=work / "twin_full",
        model=args.twin_model,
        seed=args.seed,
        stop_time=args.stop_time,
        data_dir=args.data_dir,
    )
    _log(f"twin {experiment}: {time.perf_counter() - t0:.0f} s")
    return doc


def _measured(work: Path, experiment: str) -> Path:
    from bunker.data.preprocess import load_options, preprocess

    out = work / "measured" / experiment
    if not (out / "measured.csv").is_file():
        twin = work / "twin_full" / experiment
        preprocess([twin / f"{experiment}_twin"], out, load_options(twin / "preprocess.yaml"))
    return out / "measured.csv"


def _run(work: Path, stage: str, experiment: str, measured: Path, fitted: Path | None, args) -> Path:
    from bunker.steps.calibration import measured_span, simulate_calibrated

    d = work / stage / experiment
    if (d / "run.json").is_file():
        info = json.loads((d / "run.json").read_text())
        if info["stop_time_s"] >= measured_span(measured) - 1e-9 and info.get("model", "full") == "full":
            _log(f"{stage} {experiment}: kept ({d})")
            return d / "signals.csv"
    _log(f"{stage} {experiment}: the full model ...")
    t0 = time.perf_counter()
    simulate_calibrated(
        experiment, d, measured, model="full", variant=None, fitted_yaml=fitted, data_dir=args.data_dir
    )
    _log(f"{stage} {experiment}: {time.perf_counter() - t0:.0f} s")
    return d / "signals.csv"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--work", type=Path, default=Path("/tmp/bunker_bench_twin"), help="work directory")
    p.add_argument("--stop-time", type=float, default=15.0, help="simulated window of both twins [s]")
    p.add_argument("--model", default="reduced", choices=("reduced", "full", "reduced-then-full"))
    p.add_argument("--twin-model", default="full", choices=("full", "reduced"))
    p.add_argument("--seed", type=int, default=1, help="seed of the sensor noise")
    p.add_argument("--workers", type=int, default=None, help="processes of the fit (default: every core)")
    p.add_argument("--data-dir", default=os.environ.get("BUNKER_DATA_DIR"), help="published files")
    args = p.parse_args(argv)

    from bunker.calibrate import calibrate
    from bunker.steps.calibration import calibration_summary
    from bunker.steps.metrics import score_experiment

    work = args.work
    work.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    load0 = os.getloadavg()[0]
    truth = {}
    for e in (FITTED, HELD_OUT):
        doc = _twin(work, e, args)
        truth.update({m["path"]: m for m in doc["moved"]})
    measured = {e: _measured(work, e) for e in (FITTED, HELD_OUT)}

    fit_dir = work / f"fit_{args.model}"
    if not (fit_dir / "calibration.json").is_file():
        _log(f"calibrate {FITTED} with the {args.model} model ...")
        t0 = time.perf_counter()
        calibrate(
            [FITTED],
            [measured[FITTED]],
            list(MOVED),
            model=args.model,
            signals=SIGNALS,
            overrides=FIT_OVERRIDES,
            out=fit_dir,
            data_dir=args.data_dir,
            workers=args.workers,
            progress=lambda r: print(
                f"  {r['model']}: {r['evaluations']} evaluations, best {r['best']:.4g}, "
                f"{r['elapsed_s']:.0f} s",
                flush=True,
            ),
        )
        _log(f"calibrate: {time.perf_counter() - t0:.0f} s")
    cal = json.loads((fit_dir / "calibration.json").read_text())

    scores: dict[str, list[Path]] = {"default": [], "fitted": []}
    for stage, fitted in (("default", None), ("fitted", fit_dir / "fitted.yaml")):
        for e in (FITTED, HELD_OUT):
            sig = _run(
                work, f"{stage}_{args.model}" if stage == "fitted" else stage, e, measured[e], fitted, args
            )
            out = sig.parent / "scores.csv"
            score_experiment(sig, out, e, stage, measured_csv=measured[e], signals=SIGNALS)
            scores[stage].append(out)
    table = calibration_summary(
        scores["default"],
        scores["fitted"],
        {FITTED: "fitted", HELD_OUT: "held_out"},
        fit_dir / "calibration.json",
        work / f"summary_{args.model}.csv",
        work / f"summary_{args.model}.png",
    )
    return _report(cal, truth, table, args, time.perf_counter() - t_start, load0)


def _report(cal: dict, truth: dict, table, args, wall: float, load0: float) -> int:
    """Print the figures of item 4 and whether each criterion holds; 0 when all hold."""
    optimum = cal.get("optimum") or {}
    poorly = _poorly_determined(cal)
    print(
        f"\nSynthetic twin: {args.twin_model} model, {args.stop_time:g} s, "
        "noisy IMU + RTK GNSS (5 Hz) + encoders;"
    )
    print(f"fit of {FITTED} with the {args.model} model from the defaults; held out: {HELD_OUT}.\n")
    print(f"{'parameter':40s} {'default':>11s} {'truth':>11s} {'fitted':>11s} {'error':>8s}  determined")
    ok = True
    for path, m in truth.items():
        got = float(optimum.get(path, float("nan")))
        err = got / m["value"] - 1.0
        det = path not in poorly
        flag = "yes" if det else f"no ({poorly[path]})"
        print(f"{path:40s} {m['default']:11.5g} {m['value']:11.5g} {got:11.5g} {100 * err:+7.1f}%  {flag}")
        if det and not abs(err) <= RECOVERY:
            ok = False
    print()
    cols = ["experiment", "role", "signal", "paper_tic", "tic_before", "tic_after", "improvement"]
    print(table[cols].to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    fitted = table[table.role == "fitted"]
    held = table[table.role == "held_out"]
    worst_before, worst_after = fitted.tic_before.max(), fitted.tic_after.max()
    ratio = worst_before / worst_after
    # fig18 turns on the spot (0.02 m/s): its speed, vx, vy are the GNSS noise; the yaw rate is the signal
    held = held[held.signal == "yaw_rate"]
    held_gain = held.tic_before.sum() > held.tic_after.sum()
    print(
        f"\nworst TIC of {FITTED}: {worst_before:.4f} -> {worst_after:.4f} ({ratio:.1f}x; item 4 asks >= 3x)"
    )
    print(
        f"held-out {HELD_OUT}: TIC of the yaw rate {held.tic_before.sum():.4f} -> {held.tic_after.sum():.4f} "
        f"({'improved' if held_gain else 'NOT improved'})"
    )
    print(f"determined parameters within {100 * RECOVERY:.0f} %: {'yes' if ok else 'NO'}")
    print(
        f"wall time {wall:.0f} s (steps kept from --work not counted), load average {load0:.1f} at the start"
    )
    return 0 if ok and ratio >= 3.0 and held_gain else 1


def _poorly_determined(cal: dict) -> dict[str, str]:
    """path -> the rule that flags it, from ``calibration.json``'s uncertainty of the last stage."""
    stages = cal.get("stages") or [{}]
    warnings = stages[-1].get("determination_warnings") or []
    return {w["parameter"]: w["rule"] for w in warnings if w.get("parameter")}


if __name__ == "__main__":
    sys.exit(main())
