"""Spectra of the full model's ripple against the vehicle's frequencies (issue 14, item 2).

Usage:
    python benchmarks/spectra.py run --experiment fig15 --step 2e-3 --stop 7.5 --out DIR
    python benchmarks/spectra.py analyse --runs DIR [--figure spectra.png]
        [--window fig15=5.5:7.5] [--window fig21=3.6:4.6 --window fig21=7.5:9.5]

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
"""

from __future__ import annotations

import argparse
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

OUTPUT_INTERVAL_S = 0.004
"""Output interval of the spectra runs [s]: a multiple of h, h/2 and h/4 (h = 2 ms): 250 Hz."""

PRODUCTION_OUTPUT_S = 0.02
"""The experiments' output interval [s] (params/experiments/*.yaml ``output_interval_s``)."""

RIPPLE_BAND_HZ = (2.0, 125.0)
"""The ripple band [Hz]: above the commanded motion's content (steps filtered by the 50 Hz motor
filter, the vehicle's response within about 0.5 s), up to the 250 Hz output's Nyquist frequency."""

SIGNALS = ("speed", "yaw_rate", "imu_ax", "pitch_rate")
"""The signals.csv columns analysed."""

MEAN_COLUMNS = ("imu_ax",)
"""Columns that are means over the output interval (the integrating IMU); the others are point values."""

DEFAULT_WINDOWS = {"fig15": [(5.5, 7.5)], "fig21": [(3.6, 4.6), (7.5, 9.5)]}
"""Analysis windows [s]: fig15 driving after its input steps at 4.6 s; fig21 on the flat before the step
(driving from 3 s, the front meets the step at about 4.7 s) and after it (pitch back to the flat value
from about 7.1 s)."""


def passing_frequencies(
    v_track: float, track_length: float, n_elements: int, grouser_pitch: float
) -> dict[str, float]:
    """Frequencies the track produces at the track speed ``v_track`` relative to the chassis [Hz].

    Args:
        v_track: track speed along the loop [m/s] (sprocket speed x pitch radius).
        track_length: loop length [m]; n_elements: elements per track [-].
        grouser_pitch: distance between grousers along the track [m].

    Returns:
        ``element``: v / (track_length / n_elements), the element (bushing) passing frequency at every
        roller and at the sprocket (the polygon of the elements wrapping around it); ``grouser``:
        v / grouser_pitch, the grouser passing frequency, which is also the tooth frequency of a
        sprocket engaging one tooth per grouser pitch (the model's sprocket is a smooth no-slip
        cylinder, docs/model.md §7: it has no teeth of its own); ``element_pair``: half the element
        frequency (a grouser pitch is about two element pitches, 38 grousers on 80 elements: the
        grouser pieces ride on element pairs); ``loop``: v / track_length, one
        revolution of the track loop.
    """
    v = abs(float(v_track))
    return {
        "element": v * n_elements / track_length,
        "element_pair": v * n_elements / (2.0 * track_length),
        "grouser": v / grouser_pitch,
        "loop": v / track_length,
    }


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


def spectrum(x: np.ndarray, dt: float, segment_s: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch power spectral density of ``x`` sampled at ``dt`` [s] (linear detrend, Hann
    segments of ``segment_s`` [s], half overlap): frequencies [Hz] and PSD [unit^2/Hz]."""
    from scipy.signal import welch

    x = np.asarray(x, dtype=float)
    nper = min(len(x), max(8, int(round(segment_s / dt))))
    return welch(x, fs=1.0 / dt, nperseg=nper, detrend="linear", scaling="density")


def band_rms(f: np.ndarray, psd: np.ndarray, lo: float, hi: float) -> float:
    """RMS of the part of a signal in [lo, hi] Hz from its one-sided PSD (rectangle rule) [unit]."""
    sel = (f >= lo) & (f <= hi)
    if not np.any(sel):
        return 0.0
    df = float(f[1] - f[0])
    return float(math.sqrt(np.sum(psd[sel]) * df))


def peaks(f: np.ndarray, psd: np.ndarray, lo: float, hi: float, n: int = 3) -> list[tuple[float, float]]:
    """The ``n`` largest local maxima of the PSD in [lo, hi] Hz, as (frequency [Hz], amplitude
    sqrt(psd df) [unit]), largest first."""
    df = float(f[1] - f[0])
    idx = [
        i
        for i in range(1, len(f) - 1)
        if lo <= f[i] <= hi and psd[i] >= psd[i - 1] and psd[i] >= psd[i + 1] and psd[i] > 0
    ]
    idx.sort(key=lambda i: -psd[i])
    return [(float(f[i]), float(math.sqrt(psd[i] * df))) for i in idx[:n]]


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


def run_case(experiment: str, step: float, stop: float, out: Path, data_dir: str | None) -> Path:
    """Run the full model with step ``step`` [s] to ``stop`` [s] at :data:`OUTPUT_INTERVAL_S`; write
    ``<out>/<experiment>_h<step in us>us.csv`` and return its path."""
    sys.exudynFast = True
    import time

    from bunker.atomic import atomic_write_text
    from bunker.published import default_data_dir
    from bunker.sim.run import run
    from bunker.spec import load_setup

    overrides = [f"solver.step_size_s={step!r}", f"experiment.output_interval_s={OUTPUT_INTERVAL_S!r}"]
    setup = load_setup(experiment, overrides=overrides)
    ddir = Path(data_dir) if data_dir else default_data_dir()

    def progress(t, t_end, wall):
        print(f"t = {t:.2f} / {t_end:.2f} s, wall {wall:.0f} s", flush=True)

    w0 = time.perf_counter()
    res = run(setup, ddir, "auto", stop, progress=progress)
    path = out / f"{experiment}_h{round(step * 1e6)}us.csv"
    atomic_write_text(path, res.signals.to_csv(index=False, float_format="%.9g"))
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
            if len(steps) == 1:
                print("  TIC: one step only")
            else:
                print("  TIC against h = " + f"{ref * 1e3:g} ms (window): ", end="")
                print(
                    "; ".join(
                        f"h {h * 1e3:g} ms: "
                        + ", ".join(
                            f"{c} {tic(wins[h][c].to_numpy(), wins[ref][c].to_numpy()):.1e}"
                            for c in ("yaw", "speed", "pitch")
                        )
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
    a = sub.add_parser("analyse", help="spectra of the runs in a directory")
    a.add_argument("--runs", required=True)
    a.add_argument("--figure", default=None)
    a.add_argument("--window", action="append", type=_parse_window, default=[])
    args = ap.parse_args()
    if args.cmd == "run":
        run_case(args.experiment, args.step, args.stop, Path(args.out), args.data_dir)
    else:
        windows: dict[str, list[tuple[float, float]]] = {}
        for name, span in args.window:
            windows.setdefault(name, []).append(span)
        analyse(Path(args.runs), windows, Path(args.figure) if args.figure else None)
    return 0


if __name__ == "__main__":
    sys.exit(main())
