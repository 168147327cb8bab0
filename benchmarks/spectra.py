"""Spectra of the full model's ripple against the vehicle's frequencies (issue 14, item 2).

Usage:
    python benchmarks/spectra.py run --experiment fig15 --step 2e-3 --stop 7.5 --out DIR
    python benchmarks/spectra.py analyse --runs DIR [--figure spectra.png]
        [--window fig15=5.5:7.5] [--window fig21=3.6:4.6 --window fig21=7.5:9.5]
    python benchmarks/spectra.py transient --runs DIR [--experiment fig21] [--window 4.6:7.2]
        [--case NAME=FILE ...] [--figure climb.png]

``run`` simulates the full model with the step ``--step`` [s] (``solver.step_size_s``) and the output
interval :data:`OUTPUT_INTERVAL_S` (``experiment.output_interval_s``, a multiple of h, h/2 and h/4 of
the production h = 2 ms) and writes ``DIR/<experiment>_h<step in us>us.csv`` (the signals table).

``analyse`` reads every such file, takes each experiment's window, and per signal (speed, yaw rate,
imu_ax, pitch rate) computes a Welch spectrum (linear detrend), the RMS of the ripple band
(:data:`RIPPLE_BAND_HZ`), the band's largest peaks and whether each peak of the finest step is found
at the same frequency and level with the coarser steps ("stays") or not ("moves"). It marks the
vehicle's frequencies (:func:`passing_frequencies`, :func:`suspension_modes`), prints the TIC of
yaw, speed and pitch of each step against the finest one, repeats the band RMS at the production
output interval (0.02 s: point samples, the IMU as the mean over the interval) and draws the spectra.

``transient`` compares the steps on a transient (fig21's climb, :data:`CLIMB_WINDOW`), where a
stationary spectrum means nothing: the TIC of every step (and of every ``--case``, a run with a lever
under test) against the finest step for :data:`TRANSIENT_SIGNALS` at the 4 ms output and at the
production 20 ms, the largest extremes of each signal with their times (an impact that is physics
keeps its size and its instant as h falls; a numerical spike grows or moves), the band RMS of the
transient's spectrum (one Hann window over the whole window) and a figure of the time series and the
spectra.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bunker.metrics.spectra import band_rms, passing_frequencies, peaks, spectrum

OUTPUT_INTERVAL_S = 0.004
"""Output interval of the spectra runs [s]: a multiple of h, h/2 and h/4 (h = 2 ms): 250 Hz."""

PRODUCTION_OUTPUT_S = 0.02
"""The experiments' output interval [s] (params/experiments/*.yaml ``output_interval_s``)."""

RIPPLE_BAND_HZ = (2.0, 125.0)
"""The ripple band [Hz]: above the commanded motion's content (steps filtered by the 50 Hz motor
filter, the vehicle's response within about 0.5 s), up to the 250 Hz output's Nyquist frequency."""

SIGNALS = ("speed", "yaw_rate", "imu_ax", "pitch_rate")
"""The signals.csv columns analysed."""

MEAN_COLUMNS = ("imu_ax", "imu_ay", "imu_az", "imu_gx", "imu_gy", "imu_gz")
"""Columns that are means over the output interval (the integrating IMU); the others are point values."""

DEFAULT_WINDOWS = {"fig15": [(5.5, 7.5)], "fig21": [(3.6, 4.6), (7.5, 9.5)]}
"""Analysis windows [s]: fig15 driving after its input steps at 4.6 s; fig21 on the flat before the step
(driving from 3 s, the front meets the step at about 4.7 s) and after it (pitch back to the flat value
from about 7.1 s)."""


@dataclass(frozen=True)
class Mode:
    """A suspension mode estimate.

    Attributes:
        name: what moves; springs: which springs restrain it; stiffness: [N/m] or [N m/rad];
        inertia: [kg] or [kg m^2]; damping_ratio: zeta of the estimate [-]; frequency: the undamped
        sqrt(k/m) / 2 pi [Hz]; poles: for zeta > 1 the two real poles' corner frequencies [Hz] (no
        resonance peak), else the damped frequency.
    """

    name: str
    springs: str
    stiffness: float
    inertia: float
    damping_ratio: float
    frequency: float
    poles: tuple[float, ...]


def _mode(name: str, springs: str, k: float, c: float, m: float) -> Mode:
    wn = math.sqrt(k / m)
    zeta = c / (2.0 * math.sqrt(k * m))
    if zeta > 1.0:
        r = math.sqrt(zeta * zeta - 1.0)
        poles = (wn * (zeta - r) / (2 * math.pi), wn * (zeta + r) / (2 * math.pi))
    else:
        poles = (wn * math.sqrt(1.0 - zeta * zeta) / (2 * math.pi),)
    return Mode(name, springs, k, m, zeta, wn / (2 * math.pi), poles)


def _point(v) -> np.ndarray:
    return np.asarray(v, dtype=float)


def suspension_modes(vehicle: dict) -> list[Mode]:
    """sqrt(k/m) estimates of the suspension's modes from the vehicle file's springs and masses.

    Estimates, rigid links, small motions about the layout (docs/model.md §4):

    * heave: the chassis on the two bogie springs. A chassis drop dz turns both bogie arms by
      dz / a (a: horizontal distance of the cart pivots from the bogie pivot) in opposite senses,
      which shortens the bogie spring by 2 b dz / a (b: height of the spring points above the pivot);
      per side k (2 b / a)^2, d (2 b / a)^2. Sprung mass: the chassis plus the sprocket, idlers and
      upper wheel of both sides.
    * chain: a sprocket on its chain (``drive.chain_stiffness_Nm_rad``) against the sprocket's spin
      inertia plus the track's mass at the roller radius (the track moving with the sprocket).

    The chassis's pitch about the bogie pivots is restrained only through the track loop by the
    tensioner springs (sprocket arm, idler bracket) and the ground: no single-spring estimate.

    Args:
        vehicle: the vehicle file's mapping (``params/vehicle/as_published.yaml``).

    Returns:
        the modes, see :class:`Mode`.
    """
    susp = vehicle["suspension"]
    bogie = susp["springs"]["bogie"]
    a = abs(_point(susp["front_cart_pivot"])[0] - _point(susp["bogie_pivot"])[0])
    b = abs(_point(bogie["point_a"])[1] - _point(susp["bogie_pivot"])[1])
    lever = 2.0 * b / a
    k_heave = 2.0 * bogie["stiffness_N_m"] * lever**2
    c_heave = 2.0 * bogie["damping_Ns_m"] * lever**2
    bodies = vehicle["rolling_bodies"]

    def mass(name: str) -> float:
        body = bodies[name]
        return body["density_kg_m3"] * math.pi * (body["diameter_m"] / 2) ** 2 * body["length_m"]

    sprung = vehicle["chassis"]["mass_kg"] + 2.0 * sum(
        mass(n) for n in ("sprocket", "idler_1", "idler_2", "upper_wheel")
    )
    modes = [_mode("heave", "bogie (both sides)", k_heave, c_heave, sprung)]
    sp = bodies["sprocket"]
    m_sp, r_sp, l_sp = mass("sprocket"), sp["diameter_m"] / 2, sp["length_m"]
    j_spin = m_sp * (l_sp**2 + 3 * r_sp**2) / 12.0  # the msl_quirk convention (docs/model.md §4.2)
    track = vehicle["track"]
    g = track["grousers"]
    m_track = track["mass_kg"] + g["count"] * g["mass_kg"]
    j = j_spin + m_track * r_sp**2
    drive = vehicle["drive"]
    modes.append(
        _mode(
            "chain torsion", "drive chain", drive["chain_stiffness_Nm_rad"], drive["chain_damping_Nms_rad"], j
        )
    )
    return modes


def peak_stays(peak: tuple[float, float], f: np.ndarray, others: list[tuple[np.ndarray, np.ndarray]]) -> bool:
    """Whether a peak (frequency, amplitude) of the finest step is at the same frequency (within 1.5
    bins) and level (within a factor 2) in every coarser step's spectrum."""
    f0, a0 = peak
    df = float(f[1] - f[0])
    for fo, po in others:
        sel = np.abs(fo - f0) <= 1.5 * df
        if not np.any(sel):
            return False
        a = math.sqrt(float(np.max(po[sel])) * df)
        if not 0.5 <= a / a0 <= 2.0:
            return False
    return True


def window(df, t0: float, t1: float):
    """The rows of a signals table with t0 <= t <= t1 [s]."""
    return df[(df["t"] >= t0 - 1e-9) & (df["t"] <= t1 + 1e-9)].reset_index(drop=True)


def production_sampling(df, column: str, n: int) -> np.ndarray:
    """A column at n times the output interval: point values every n-th sample, or (for the mean
    columns, :data:`MEAN_COLUMNS`) the mean of each block of n (the mean over the longer interval)."""
    x = df[column].to_numpy()
    if column in MEAN_COLUMNS:
        m = (len(x) - 1) // n
        return x[1 : 1 + m * n].reshape(m, n).mean(axis=1)
    return x[::n]


def run_case(
    experiment: str, step: float, stop: float, out: Path, data_dir: str | None, extra: tuple[str, ...] = ()
) -> Path:
    """Run the full model with step ``step`` [s] to ``stop`` [s] at :data:`OUTPUT_INTERVAL_S`; write
    ``<out>/<experiment>_h<step in us>us.csv`` (and beside it ``.json``: steps, Newton iterations,
    Jacobians, RTF, overrides of the run) and return its path.

    Args:
        experiment: the experiment's name.
        step: ``solver.step_size_s`` [s].
        stop: simulated time [s].
        out: the directory of the runs.
        data_dir: the published inputs (None: the default).
        extra: further ``--set`` overrides (a lever under test; write such runs to their own ``out``).
    """
    sys.exudynFast = True
    import time

    from bunker.atomic import atomic_write_text
    from bunker.published import default_data_dir
    from bunker.sim.run import run
    from bunker.spec import load_setup

    overrides = [
        f"solver.step_size_s={step!r}",
        f"experiment.output_interval_s={OUTPUT_INTERVAL_S!r}",
        *extra,
    ]
    setup = load_setup(experiment, overrides=overrides)
    ddir = Path(data_dir) if data_dir else default_data_dir()

    def progress(t, t_end, wall):
        print(f"t = {t:.2f} / {t_end:.2f} s, wall {wall:.0f} s", flush=True)

    w0 = time.perf_counter()
    res = run(setup, ddir, "auto", stop, progress=progress)
    path = out / f"{experiment}_h{round(step * 1e6)}us.csv"
    atomic_write_text(path, res.signals.to_csv(index=False, float_format="%.9g"))
    keep = ("steps", "newton_iterations", "jacobians", "real_time_factor", "wall_time_solve_s", "overrides")
    atomic_write_text(path.with_suffix(".json"), json.dumps({k: res.info.get(k) for k in keep}, indent=1))
    print(f"wrote {path}: wall {time.perf_counter() - w0:.0f} s, RTF {res.info['real_time_factor']:.2f}")
    return path


def _vehicle() -> dict:
    from bunker.yamlio import read_yaml

    return read_yaml(Path(__file__).resolve().parents[1] / "params" / "vehicle" / "as_published.yaml")


def analyse(runs: Path, windows: dict[str, list[tuple[float, float]]], figure: Path | None) -> dict:
    """Spectra of every run file in ``runs`` in each of its experiment's windows (``windows``, default
    :data:`DEFAULT_WINDOWS`); prints the tables and returns them per "<experiment> <t0>-<t1> s"."""
    import pandas as pd

    from bunker.metrics import tic

    vehicle = _vehicle()
    track = vehicle["track"]
    # track speed = sprocket speed x the element centre line's radius (docs/model.md §10.1)
    pitch_r = vehicle["rolling_bodies"]["sprocket"]["diameter_m"] / 2 + track["thickness_m"] / 2
    modes = suspension_modes(vehicle)
    print("suspension modes (sqrt(k/m) estimates, params/vehicle/as_published.yaml):")
    for m in modes:
        print(
            f"  {m.name:14s} springs: {m.springs:20s} k {m.stiffness:.4g}  m/J {m.inertia:.4g}  "
            f"f_n {m.frequency:.1f} Hz  zeta {m.damping_ratio:.2f}  poles "
            + ", ".join(f"{p:.1f}" for p in m.poles)
            + " Hz"
        )
    files: dict[str, dict[float, Path]] = {}
    for p in sorted(runs.glob("*_h*us.csv")):
        mt = re.fullmatch(r"(.+)_h(\d+)us\.csv", p.name)
        if mt:
            files.setdefault(mt.group(1), {})[int(mt.group(2)) * 1e-6] = p
    if not files:
        raise SystemExit(f"{runs}: no <experiment>_h<step in us>us.csv (spectra.py run writes them)")
    results: dict = {}
    for exp, by_h in files.items():
        for t0, t1 in windows.get(exp, DEFAULT_WINDOWS.get(exp, [(0.0, math.inf)])):
            steps = sorted(by_h, reverse=True)
            data = {h: pd.read_csv(by_h[h]) for h in steps}
            if math.isinf(t1):  # an experiment without a window: the common span of its runs
                t1 = min(float(d["t"].iloc[-1]) for d in data.values())
            full = {h: d for h, d in data.items() if d["t"].iloc[-1] >= t1 - 1e-6}
            steps = [h for h in steps if h in full]
            if not steps:
                print(f"\n{exp}: no run reaches the window end {t1} s")
                continue
            wins = {h: window(full[h], t0, t1) for h in steps}
            dt = float(np.median(np.diff(wins[steps[0]]["t"])))
            v_r = np.mean(np.abs(wins[steps[-1]]["sprocket_right"])) * pitch_r
            v_l = np.mean(np.abs(wins[steps[-1]]["sprocket_left"])) * pitch_r
            freqs = {
                side: passing_frequencies(
                    v, track["total_length_m"], track["n_elements"], track["grousers"]["pitch_m"]
                )
                for side, v in (("right", v_r), ("left", v_l))
            }
            print(
                f"\n{exp}: window {t0}-{t1} s, output {dt * 1e3:.0f} ms, steps "
                + ", ".join(f"{h * 1e3:g} ms" for h in steps)
            )
            print(f"  track speed right {v_r:.3f} m/s, left {v_l:.3f} m/s (sprocket speed x {pitch_r:.4g} m)")
            for side, fr in freqs.items():
                print(f"  {side:5s}: " + ", ".join(f"{k} {v:.2f} Hz" for k, v in fr.items()))
            ref = steps[-1]
            tics = {
                h: {
                    c: float(tic(wins[h][c].to_numpy(), wins[ref][c].to_numpy()))
                    for c in ("yaw", "speed", "pitch")
                }
                for h in steps[:-1]
            }
            if len(steps) == 1:
                print("  TIC: one step only")
            else:
                print(
                    f"  TIC against h = {ref * 1e3:g} ms (window): "
                    + "; ".join(
                        f"h {h * 1e3:g} ms: " + ", ".join(f"{c} {v:.1e}" for c, v in tics[h].items())
                        for h in steps[:-1]
                    )
                )
            rows = {}
            n_prod = int(round(PRODUCTION_OUTPUT_S / dt))
            for c in SIGNALS:
                spec = {h: spectrum(wins[h][c].to_numpy(), dt) for h in steps}
                f_ref, p_ref = spec[ref]
                pk = peaks(f_ref, p_ref, *RIPPLE_BAND_HZ, n=4)
                others = [spec[h] for h in steps[:-1]]
                row = {
                    "band_rms": {h: band_rms(*spec[h], *RIPPLE_BAND_HZ) for h in steps},
                    "band_rms_50Hz": {
                        h: band_rms(
                            *spectrum(production_sampling(wins[h], c, n_prod), dt * n_prod),
                            RIPPLE_BAND_HZ[0],
                            25.0,
                        )
                        for h in steps
                    },
                    "std": {h: float(np.std(wins[h][c].to_numpy())) for h in steps},
                    "peaks": {h: peaks(*spec[h], *RIPPLE_BAND_HZ, n=4) for h in steps},
                    "stays": [(p, peak_stays(p, f_ref, others)) for p in pk],
                    "spec": spec,
                }
                rows[c] = row
                print(f"  {c}:")
                for h in steps:
                    lo, hi = RIPPLE_BAND_HZ
                    print(
                        f"    h {h * 1e3:5.2f} ms: std {row['std'][h]:.3g}, band {lo:g}-{hi:g} Hz RMS "
                        f"{row['band_rms'][h]:.3g} (50 Hz output, 2-25 Hz: {row['band_rms_50Hz'][h]:.3g}); "
                        "peaks " + ", ".join(f"{fp:.0f} Hz ({a:.2g})" for fp, a in row["peaks"][h])
                    )
                marks = {f"{k} {side}": v for side, fr in freqs.items() for k, v in fr.items() if k != "loop"}
                marks.update(
                    {
                        f"{n} x element {side}": n * fr["element"]
                        for side, fr in freqs.items()
                        for n in (2, 3, 4)
                    }
                )
                marks.update(
                    {
                        f"{n} x element_pair {side}": n * fr["element_pair"]
                        for side, fr in freqs.items()
                        for n in (3, 5)
                    }
                )
                marks.update(
                    {f"{n} x grouser {side}": n * fr["grouser"] for side, fr in freqs.items() for n in (2, 3)}
                )
                marks.update({f"{m.name} pole": fp for m in modes for fp in m.poles})
                marks.update({f"{m.name} undamped": m.frequency for m in modes})
                df_bin = float(f_ref[1] - f_ref[0])
                verdicts = []
                for p, stays in row["stays"]:
                    near = [k for k, v in marks.items() if abs(v - p[0]) <= 1.5 * df_bin]
                    verdict = ("stays" if stays else "MOVES") if others else "one step only"
                    verdicts.append(f"{p[0]:.0f} Hz {verdict} ({', '.join(near) or 'no vehicle frequency'})")
                row["verdicts"] = verdicts
                print(f"    peaks of h {ref * 1e3:g} ms vs the coarser steps: " + "; ".join(verdicts))
            results[f"{exp} {t0:g}-{t1:g} s"] = {
                "window": (t0, t1),
                "steps": steps,
                "freqs": freqs,
                "rows": rows,
                "tic": tics,
            }
    if figure is not None and results:
        _figure(results, modes, figure)
        print(f"\nwrote {figure}")
    return results


def _figure(results: dict, modes: list[Mode], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bunker.atomic import atomic_path

    exps = list(results)
    fig, axes = plt.subplots(
        len(exps), len(SIGNALS), figsize=(4.2 * len(SIGNALS), 3.3 * len(exps)), squeeze=False
    )
    for i, exp in enumerate(exps):
        res = results[exp]
        for j, c in enumerate(SIGNALS):
            ax = axes[i][j]
            for h in res["steps"]:
                f, p = res["rows"][c]["spec"][h]
                ax.semilogy(f[1:], p[1:], lw=0.9, label=f"h {h * 1e3:g} ms")
            styles = {
                "element": ("tab:red", "--"),
                "grouser": ("tab:green", ":"),
                "element_pair": ("tab:purple", ":"),
            }
            for side, fr in res["freqs"].items():
                for k, (col, ls) in styles.items():
                    ax.axvline(fr[k], color=col, ls=ls, lw=0.8, label=f"{k} {side}" if j == 0 else None)
                for n in (2, 3, 4):
                    ax.axvline(n * fr["element"], color="tab:red", ls="--", lw=0.5, alpha=0.4)
            for m in modes:
                for n, fp in enumerate(m.poles):
                    if fp < 125:
                        label = f"{m.name} pole(s)" if j == 0 and n == 0 else None
                        ax.axvline(fp, color="0.5", ls="-.", lw=0.7, label=label)
            ax.axvline(25.0, color="k", lw=0.6, alpha=0.4)
            ax.set_xlim(0, 125)
            title = f"{exp}: {c} (light: element x 2-4)"
            ax.set_title(title, fontsize=8)
            ax.set_xlabel("f [Hz]")
            if j == 0:
                ax.set_ylabel("PSD [unit²/Hz]")
                ax.legend(fontsize=6)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=80, format="png")
    plt.close(fig)


CLIMB_WINDOW = (4.6, 7.2)
"""fig21's climb [s]: the front meets the step at about 4.7 s, the pitch is back at its flat value from
about 7.1 s."""

TRANSIENT_SIGNALS = ("pitch", "pitch_rate", "speed", "yaw", "imu_ax", "imu_az")
"""The signals.csv columns compared on a transient."""


def extremes(t: np.ndarray, x: np.ndarray, n: int = 3, separation: float = 0.15) -> list[tuple[float, float]]:
    """The ``n`` largest local extremes of ``x`` (by |x - median|), at least ``separation`` [s] apart.

    Args:
        t: sample times [s].
        x: the signal [unit].
        n: how many.
        separation: the shortest time between two reported extremes [s].

    Returns:
        (time [s], value [unit]) pairs, in time order.
    """
    dev = np.abs(x - np.median(x))
    chosen: list[int] = []
    for i in np.argsort(-dev):
        if all(abs(t[i] - t[j]) >= separation for j in chosen):
            chosen.append(int(i))
        if len(chosen) == n:
            break
    return [(float(t[i]), float(x[i])) for i in sorted(chosen)]


def _tic(a, b) -> float:
    """TIC of two series (:func:`bunker.metrics.tic`), NaN where both are identically zero."""
    from bunker.metrics import tic

    a, b = np.asarray(a, float), np.asarray(b, float)
    return math.nan if not (np.any(a) or np.any(b)) else float(tic(a, b))


def _downsample(df, n: int):
    """A signals window at n times its output interval: point columns every n-th sample, the IMU as the
    mean of each block of n (:func:`production_sampling`), on the blocks' end times."""
    import pandas as pd

    m = (len(df) - 1) // n
    out = {"t": df["t"].to_numpy()[n : 1 + m * n : n]}
    for c in TRANSIENT_SIGNALS:
        x = production_sampling(df, c, n)
        out[c] = x if c in MEAN_COLUMNS else x[1 : m + 1]
    return pd.DataFrame(out)


def transient(
    runs: Path,
    experiment: str,
    span: tuple[float, float],
    cases: dict[str, Path],
    figure: Path | None,
) -> dict:
    """Compare the steps of ``experiment``'s runs in ``runs`` (and the ``cases``) on a transient.

    Args:
        runs: directory of ``<experiment>_h<step in us>us.csv`` files (:func:`run_case`).
        experiment: the experiment.
        span: the window (t0, t1) [s].
        cases: name -> signals file of a further run (a lever under test), compared like the steps.
        figure: where to draw the figure (None: no figure).

    Returns:
        ``{"window", "reference", "tic": {case: {output: {signal: TIC}}}, "extremes": {case: {signal:
        [(t, value)]}}, "band_rms": {case: {signal: RMS}}}``; cases are ``"h <ms> ms"`` and the names.
    """
    import pandas as pd

    by_h = {}
    for p in sorted(runs.glob(f"{experiment}_h*us.csv")):
        mt = re.fullmatch(re.escape(experiment) + r"_h(\d+)us\.csv", p.name)
        if mt:
            by_h[int(mt.group(1)) * 1e-6] = p
    if not by_h:
        raise SystemExit(f"{runs}: no {experiment}_h<step in us>us.csv (spectra.py run writes them)")
    t0, t1 = span
    steps = sorted(by_h, reverse=True)
    files = {f"h {h * 1e3:g} ms": by_h[h] for h in steps} | dict(cases)
    wins = {}
    for name, path in files.items():
        df = pd.read_csv(path)
        if df["t"].iloc[-1] < t1 - 1e-6:
            raise SystemExit(f"{path}: ends at {df['t'].iloc[-1]:g} s, before the window's end {t1:g} s")
        wins[name] = window(df, t0, t1)
    ref = f"h {steps[-1] * 1e3:g} ms"
    dt = float(np.median(np.diff(wins[ref]["t"])))
    n_prod = int(round(PRODUCTION_OUTPUT_S / dt))
    prod = {name: _downsample(w, n_prod) for name, w in wins.items()}
    out: dict = {"window": span, "reference": ref, "tic": {}, "extremes": {}, "band_rms": {}}
    print(f"{experiment}: window {t0:g}-{t1:g} s, output {dt * 1e3:.0f} ms; TIC against {ref}")
    for name in files:
        out["tic"][name] = {
            f"{dt * 1e3:.0f} ms": {c: _tic(wins[name][c], wins[ref][c]) for c in TRANSIENT_SIGNALS},
            f"{dt * n_prod * 1e3:.0f} ms": {c: _tic(prod[name][c], prod[ref][c]) for c in TRANSIENT_SIGNALS},
        }
        out["extremes"][name] = {
            c: extremes(wins[name]["t"].to_numpy(), wins[name][c].to_numpy()) for c in TRANSIENT_SIGNALS
        }
        out["band_rms"][name] = {
            c: band_rms(*spectrum(wins[name][c].to_numpy(), dt, segment_s=t1 - t0), *RIPPLE_BAND_HZ)
            for c in TRANSIENT_SIGNALS
        }
    for name in files:
        if name == ref:
            continue
        for o, row in out["tic"][name].items():
            print(f"  {name:>14s} ({o} output): " + ", ".join(f"{c} {v:.2g}" for c, v in row.items()))
    print("  largest extremes (t [s], value), 4 ms output:")
    for c in TRANSIENT_SIGNALS:
        for name in files:
            ex = out["extremes"][name][c]
            print(f"    {c:10s} {name:>14s}: " + ", ".join(f"{tt:.3f} s {v:+.3g}" for tt, v in ex))
    print(f"  band RMS {RIPPLE_BAND_HZ[0]:g}-{RIPPLE_BAND_HZ[1]:g} Hz of the window (one Hann window):")
    for name in files:
        print(f"    {name:>14s}: " + ", ".join(f"{c} {v:.3g}" for c, v in out["band_rms"][name].items()))
    if figure is not None:
        _transient_figure(experiment, wins, prod, dt, t1 - t0, figure)
        print(f"wrote {figure}")
    return out


def _transient_figure(experiment: str, wins: dict, prod: dict, dt: float, length: float, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bunker.atomic import atomic_path

    shown = ("pitch", "pitch_rate", "speed", "imu_ax", "imu_az")
    fig, axes = plt.subplots(3, len(shown), figsize=(4.0 * len(shown), 8.5), squeeze=False)
    for j, c in enumerate(shown):
        for name, w in wins.items():
            axes[0][j].plot(w["t"], w[c], lw=0.8, label=name)
            axes[1][j].plot(prod[name]["t"], prod[name][c], lw=0.8, label=name)
            f, p = spectrum(w[c].to_numpy(), dt, segment_s=length)
            axes[2][j].semilogy(f[1:], np.maximum(p[1:], 1e-30), lw=0.8, label=name)
        axes[0][j].set_title(f"{experiment} {c}: {dt * 1e3:.0f} ms output", fontsize=8)
        axes[1][j].set_title(f"{c}: 20 ms output (IMU: 20 ms mean)", fontsize=8)
        axes[2][j].set_title(f"{c}: spectrum of the window", fontsize=8)
        axes[2][j].set_xlim(0, 125)
        axes[2][j].set_xlabel("f [Hz]")
        for i in (0, 1):
            axes[i][j].set_xlabel("t [s]")
    axes[0][0].legend(fontsize=6)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=80, format="png")
    plt.close(fig)


def record_analysis(results: dict, conditions: str, path: Path | None = None) -> Path:
    """Write the h-convergence of :func:`analyse` into the fidelity file (``fidelity_data.py``,
    section ``h_convergence``): per window and coarser step, the TIC of yaw, speed and pitch against the
    finest step and the band RMS of imu_ax at every step.

    Args:
        results: :func:`analyse`'s return value.
        conditions: how the runs were made.
        path: the fidelity file (default ``benchmarks/fidelity.json``).
    """
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import fidelity_data

    rows = []
    for name, res in results.items():
        ref = res["steps"][-1]
        rms = res["rows"]["imu_ax"]["band_rms"]
        for h, t in res["tic"].items():
            rows.append(
                [name, f"{h * 1e3:g} vs {ref * 1e3:g} ms", t["speed"], t["pitch"], t["yaw"], rms[h], rms[ref]]
            )
    cols = ["window", "h", "TIC speed", "TIC pitch", "TIC yaw", "imu_ax ripple RMS at h", "at finest h"]
    note = (
        "The ripple windows (stationary driving): TIC < 0.01 at the production h = 2 ms; the ripple's RMS "
        "(2-125 Hz, 4 ms output, m/s^2) the same at every h. fig21's yaw is a numerical zero (a straight "
        "run of a symmetric vehicle, 1e-4 rad): its TIC measures nothing."
    )
    return fidelity_data.record(
        "h_convergence",
        "h-convergence of the ripple windows",
        cols,
        rows,
        conditions,
        note,
        path,
    )


def record_transient(out: dict, conditions: str, path: Path | None = None) -> Path:
    """Write :func:`transient`'s TIC table into the fidelity file (section ``climb``).

    Args:
        out: :func:`transient`'s return value.
        conditions: how the runs were made.
        path: the fidelity file (default ``benchmarks/fidelity.json``).
    """
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import fidelity_data

    rows = []
    for name, by_output in out["tic"].items():
        if name == out["reference"]:
            continue
        for o, row in by_output.items():
            rows.append([f"{name} vs {out['reference']}", o, *(row[c] for c in TRANSIENT_SIGNALS)])
    t0, t1 = out["window"]
    note = (
        f"fig21's climb, {t0:g}-{t1:g} s. The impacts (imu_ax, imu_az +-20-30 m/s^2) keep their size at "
        "every h; benchmarks/README.md 'The climb' says which are physics and what the production step does."
    )
    return fidelity_data.record(
        "climb",
        "h-convergence of fig21's climb (TIC against the finest step)",
        ["case", "output", *(f"TIC {c}" for c in TRANSIENT_SIGNALS)],
        rows,
        conditions,
        note,
        path,
    )


def _parse_window(text: str) -> tuple[str, tuple[float, float]]:
    try:
        name, span = text.split("=")
        a, b = span.split(":")
        return name, (float(a), float(b))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--window {text!r}: expected EXPERIMENT=T0:T1 (seconds)") from None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="simulate one case")
    r.add_argument("--experiment", required=True)
    r.add_argument("--step", type=float, required=True, help="step size [s]")
    r.add_argument("--stop", type=float, required=True, help="stop time [s]")
    r.add_argument("--out", required=True)
    r.add_argument("--data-dir", default=None)
    r.add_argument("--set", action="append", default=[], help="a further override PATH=VALUE")
    a = sub.add_parser("analyse", help="spectra of the runs in a directory")
    a.add_argument("--runs", required=True)
    a.add_argument("--figure", default=None)
    a.add_argument("--window", action="append", type=_parse_window, default=[])
    a.add_argument("--fidelity", default=None, help="write the TIC table into this fidelity file")
    a.add_argument("--conditions", default="", help="how the runs were made (for --fidelity)")
    tr = sub.add_parser("transient", help="the steps compared on a transient (fig21's climb)")
    tr.add_argument("--runs", required=True)
    tr.add_argument("--experiment", default="fig21")
    tr.add_argument("--window", default=f"{CLIMB_WINDOW[0]}:{CLIMB_WINDOW[1]}", help="T0:T1 [s]")
    tr.add_argument("--case", action="append", default=[], help="NAME=FILE: a further run to compare")
    tr.add_argument("--figure", default=None)
    tr.add_argument("--fidelity", default=None, help="write the TIC table into this fidelity file")
    tr.add_argument("--conditions", default="", help="how the runs were made (for --fidelity)")
    args = ap.parse_args()
    if args.cmd == "transient":
        try:
            span = tuple(float(v) for v in args.window.split(":"))
            cases = dict(c.split("=", 1) for c in args.case)
        except ValueError:
            raise SystemExit(f"--window {args.window!r} (T0:T1) or --case {args.case} (NAME=FILE)") from None
        out = transient(
            Path(args.runs),
            args.experiment,
            span,
            {k: Path(v) for k, v in cases.items()},
            Path(args.figure) if args.figure else None,
        )
        if args.fidelity:
            print(f"wrote {record_transient(out, args.conditions, Path(args.fidelity))}")
    elif args.cmd == "run":
        run_case(args.experiment, args.step, args.stop, Path(args.out), args.data_dir, tuple(args.set))
    else:
        windows: dict[str, list[tuple[float, float]]] = {}
        for name, span in args.window:
            windows.setdefault(name, []).append(span)
        results = analyse(Path(args.runs), windows, Path(args.figure) if args.figure else None)
        if args.fidelity:
            print(f"wrote {record_analysis(results, args.conditions, Path(args.fidelity))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
