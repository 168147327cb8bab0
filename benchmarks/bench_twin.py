"""The synthetic twin benchmark (issue 13, item 4): does a calibration find moved parameters again?

1. **Twin**: the full model runs fig20 (fitted) and fig18 (held out: the same sandy loam, a turn on the
   spot) with the sandy loam's ``kphi`` x 0.6, ``K`` x 1.8 and the roller-track kinetic friction
   ``mu_k`` x 1.3; the sensor models read the runs with noise (IMU white noise and bias random walk,
   RTK GNSS fixes at 5 Hz, the encoders), written as ROS 2 bags (:func:`bunker.calibrate.twin.make_twin`).
2. **Preprocess** each bag as a field recording (its ``preprocess.yaml``): ``measured.csv``.
3. **Calibrate** from the defaults on fig20 alone (:func:`bunker.calibrate.calibrate`), by default
   ``reduced-then-full``: the reduced model (one evaluation of a 15 s window costs 1-3 s of CPU) fits
   kphi and K (it does not read ``mu_k``: rule ``not_in_model``), then ``2 (p + 1) + 1`` full-model
   evaluations (75-100 s of CPU each on an idle core) refine all three from its optimum, which carries
   the reduced model's own difference to the full model (rule ``model_dependent`` where the two optima
   differ by more than their robust standard errors allow). ``--model reduced`` is the cheap route.
4. **Re-score** with the full model at the defaults and at the fitted values on fig20 and fig18 (each
   over its measurement's span), TIC as the pipeline scores it (:mod:`bunker.steps.calibration`), and
   the noise floor: the TIC of the twin's own noise-free run against its measurement.

Prints the recovered values against the truth with their robust and iid standard errors, which the
fit reports as determined or not (and by which rule), TIC before / after on the fitted experiment
(worst signal) and the held-out one (sum of TIC^2 over its meaningful signals, those whose noise
floor is below :data:`bunker.calibrate.twin.MEANINGFUL_FLOOR`; docs/calibration.md). ``--work DIR``
keeps every step, and a step whose outputs are there is not run again (the full-model runs are the
slow part: RTF 5 on an idle machine, 40-80 on a loaded one).

    python benchmarks/bench_twin.py --work /tmp/twin_bench            # 15 s windows, reduced-then-full
    python benchmarks/bench_twin.py --work /tmp/tb --stop-time 10 --model reduced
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
    p.add_argument("--model", default="reduced-then-full", choices=("reduced", "full", "reduced-then-full"))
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
    floor = {e: _floor(work, e, measured[e]) for e in (FITTED, HELD_OUT)}
    return _report(cal, truth, table, floor, args, time.perf_counter() - t_start, load0)


def _floor(work: Path, experiment: str, measured: Path) -> dict[str, float]:
    """signal -> TIC of the twin's noise-free run against its measurement (what the noise alone costs)."""
    from bunker.steps.metrics import score_experiment

    truth = work / "twin_full" / "truth" / experiment
    table = score_experiment(
        truth / "signals.csv", work / "floor" / experiment / "scores.csv", experiment, "truth",
        measured_csv=measured, signals=SIGNALS,
    )  # fmt: skip
    return dict(zip(table.signal, table.tic.astype(float), strict=True))


def _report(cal: dict, truth: dict, table, floor: dict, args, wall: float, load0: float) -> int:
    """Print the figures of item 4 and whether each criterion holds; 0 when all hold."""
    from bunker.calibrate.twin import MEANINGFUL_FLOOR, held_out_improvement

    optimum = cal.get("optimum") or {}
    poorly = _poorly_determined(cal)
    stages = cal.get("stages") or []
    print(
        f"\nSynthetic twin: {args.twin_model} model, {args.stop_time:g} s, "
        "noisy IMU + RTK GNSS (5 Hz) + encoders;"
    )
    print(f"fit of {FITTED} with the {args.model} model from the defaults; held out: {HELD_OUT}.\n")
    print(
        f"{'parameter':38s} {'default':>9s} {'truth':>9s} {'fitted':>9s} {'error':>7s} "
        f"{'SE robust':>9s} {'SE iid':>9s}  determined"
    )
    ok = True
    for path, m in truth.items():
        got = float(optimum.get(path, float("nan")))
        err = got / m["value"] - 1.0
        se = stages[-1].get("standard_error", {}).get(path) if stages else None
        se_iid = (stages[-1].get("standard_error_iid") or {}).get(path) if stages else None
        det = path not in poorly
        flag = "yes" if det else f"no ({', '.join(poorly[path])})"
        print(
            f"{path:38s} {m['default']:9.4g} {m['value']:9.4g} {got:9.4g} {100 * err:+6.1f}% "
            f"{_pct(se, got):>9s} {_pct(se_iid, got):>9s}  {flag}"
        )
        if det and not abs(err) <= RECOVERY:
            ok = False
    for st in stages[:-1]:  # the reduced stage of reduced-then-full
        print(f"\n{st['model']} stage: " + ", ".join(
            f"{path.rsplit('.', 1)[-1]} {v:.4g} (SE {_pct((st.get('standard_error') or {}).get(path), v)})"
            for path, v in st["optimum"].items()
        ))  # fmt: skip
    for row in (cal.get("comparison") or {}).get("parameters", []):
        if row.get("model_dependent"):
            print(f"  {row['path']}: model_dependent ({row['difference_in_se']:+.1f} combined SE apart)")
    print()
    cols = ["experiment", "role", "signal", "paper_tic", "tic_before", "tic_after", "improvement"]
    shown = table[cols].copy()
    shown["noise_floor"] = [floor[e][c] for e, c in zip(table.experiment, table.signal, strict=True)]
    print(shown.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
    fitted = table[table.role == "fitted"]
    worst_before, worst_after = fitted.tic_before.max(), fitted.tic_after.max()
    ratio = worst_before / worst_after
    held = table[table.role == "held_out"]
    verdict = held_out_improvement(
        dict(zip(held.signal, held.tic_before, strict=True)),
        dict(zip(held.signal, held.tic_after, strict=True)),
        floor[HELD_OUT],
    )
    meaningful, held_gain = verdict["meaningful"], verdict["improved"]
    before2, after2 = verdict["sum_tic2_before"], verdict["sum_tic2_after"]
    print(
        f"\nworst TIC of {FITTED}: {worst_before:.4f} -> {worst_after:.4f} ({ratio:.1f}x; item 4 asks >= 3x)"
    )
    print(
        f"held-out {HELD_OUT}: sum of TIC^2 over its meaningful signals ({', '.join(meaningful) or 'none'}; "
        f"noise floor < {MEANINGFUL_FLOOR:g}) {before2:.3g} -> {after2:.3g} "
        f"({'improved' if held_gain else 'NOT improved'})"
    )
    print(f"determined parameters within {100 * RECOVERY:.0f} %: {'yes' if ok else 'NO'}")
    print(
        f"fit: {cal.get('evaluations')} evaluations ({cal.get('simulated')} simulated), "
        f"{cal.get('wall_time_s', float('nan')):.0f} s wall"
    )
    print(
        f"wall time {wall:.0f} s (steps kept from --work not counted), load average {load0:.1f} at the start"
    )
    return 0 if ok and ratio >= 3.0 and held_gain else 1


def _pct(se: float | None, value: float) -> str:
    """A standard error as a percentage of the value ('-' when undefined)."""
    return "-" if se is None or not value else f"{100 * se / abs(value):.2f}%"


def _poorly_determined(cal: dict) -> dict[str, list[str]]:
    """path -> the rules that flag it: the last stage's determination and ``model_dependent``."""
    stages = cal.get("stages") or [{}]
    out: dict[str, list[str]] = {}
    for w in stages[-1].get("determination_warnings") or []:
        if w.get("parameter"):
            out.setdefault(w["parameter"], []).append(w["rule"])
    for row in (cal.get("comparison") or {}).get("parameters", []):
        if row.get("model_dependent"):
            out.setdefault(row["path"], []).append("model_dependent")
    return out


if __name__ == "__main__":
    sys.exit(main())
