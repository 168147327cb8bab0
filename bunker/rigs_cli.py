"""``bunker rig drawbar | sinkage | turning``: run a test rig, write summary.json, CSV, PNG; print the result.

Hooked into :mod:`bunker.cli` with :func:`add_rig_parser` and :func:`rig_cli`; also runnable alone as
``python -m bunker.rigs_cli rig drawbar ...``. Outputs are written into a temporary directory beside
``--out`` and moved into place only when complete; bad arguments are rejected before anything runs and
nothing is written.

``--set`` takes ``section.key=value`` with section ``vehicle``, ``terrain``, ``solver``, ``experiment``
(passed to :func:`bunker.spec.load_setup` after the rig's own overrides) or ``rig`` (a key of
``params/rigs/<rig>.yaml``, e.g. ``rig.settle_s=0.8``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
from pathlib import Path

SECTIONS = ("vehicle", "terrain", "solver", "experiment", "rig")


def _floats(text: str, what: str, n: int | None = None) -> list[float]:
    parts = [p.strip() for p in text.split(",")]
    out = []
    for p in parts:
        try:
            v = float(p)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what}: {p!r} is not a number (got {text!r})") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{what}: {p!r} is not finite (got {text!r})")
        out.append(v)
    if n is not None and len(out) != n:
        raise argparse.ArgumentTypeError(
            f"{what}: expected {n} comma-separated numbers, got {len(out)} in {text!r}"
        )
    return out


def _slips(text: str) -> list[float]:
    vals = _floats(text, "slips")
    for v in vals:
        if not 0.0 < v <= 1.0:
            raise argparse.ArgumentTypeError(
                f"slip {v:g} is outside (0, 1] (a fraction: 0.1 = 10 %), got {text!r}"
            )
    return vals


def _speeds(text: str) -> list[float]:
    vals = _floats(text, "sprocket speeds RIGHT,LEFT", 2)
    for v in vals:
        if abs(v) > 100.0:
            raise argparse.ArgumentTypeError(
                f"sprocket speed {v:g} rad/s: |speed| must be <= 100 rad/s, got {text!r}"
            )
    return vals


def add_rig_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``rig`` with its sub-commands ``drawbar``, ``sinkage``, ``turning`` to a sub-parser set."""
    p = subparsers.add_parser(
        "rig",
        help="test rigs: drawbar pull, static sinkage, steady turning (vs theory)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    rs = p.add_subparsers(dest="rig", required=True, metavar="RIG")

    def common(q: argparse.ArgumentParser) -> None:
        q.add_argument(
            "--terrain", default=None, help="terrain name (params/terrain/<name>.yaml; default: the rig's)"
        )
        q.add_argument(
            "--set",
            dest="overrides",
            action="append",
            default=[],
            metavar="SECTION.KEY=VALUE",
            help="override a parameter; sections vehicle, terrain, solver, experiment, rig (repeatable)",
        )
        q.add_argument(
            "--data-dir",
            default=None,
            help="directory of the published files (passed through; the rigs use commanded inputs)",
        )
        q.add_argument("--out", required=True, help="output directory")
        q.add_argument("--quiet", action="store_true", help="no progress output")

    d = rs.add_parser("drawbar", help="drawbar pull / W at prescribed slips beside Wong's tractive effort")
    common(d)
    d.add_argument(
        "--no-grousers", action="store_true", help="remove the grousers (track on its rubber surface)"
    )
    d.add_argument(
        "--slips",
        type=_slips,
        default=None,
        metavar="I1,I2,...",
        help="slips as fractions, e.g. 0.02,0.05,0.1,0.2,0.3,0.5 (default: params/rigs/drawbar.yaml)",
    )
    s = rs.add_parser("sinkage", help="static sinkage at rest beside Bekker's z0")
    common(s)
    s.add_argument(
        "--no-grousers", action="store_true", help="remove the grousers (track on its rubber surface)"
    )
    t = rs.add_parser("turning", help="steady turning at fixed sprocket speeds beside the no-slip kinematics")
    common(t)
    t.add_argument(
        "--sprocket-speeds",
        type=_speeds,
        default=None,
        metavar="RIGHT,LEFT",
        help="sprocket speeds in rad/s, positive forward (default: params/rigs/turning.yaml)",
    )
    return p


def _split(overrides: list[str]) -> tuple[list[str], list[str]]:
    from bunker.spec import SpecError

    setup, rig = [], []
    for item in overrides:
        key = item.split("=", 1)[0].strip()
        section = key.partition(".")[0]
        if "=" not in item or section not in SECTIONS or "." not in key:
            raise SpecError(
                f"--set {item!r}: expected SECTION.KEY=VALUE with SECTION one of {', '.join(SECTIONS)}"
            )
        if section == "rig":
            rig.append(item.split(".", 1)[1])
        else:
            setup.append(item)
    return setup, rig


def _json_default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _clean(o):
    """Replace non-finite floats by None (strict JSON)."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_clean(v) for v in o]
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def write_outputs(result, out_dir: Path) -> Path:
    """Write summary.json, the CSV(s) and the PNG of a :class:`bunker.sim.rigs.RigResult` atomically."""
    import numpy as np

    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    try:
        summary = {**result.summary, "info": result.info}
        text = json.dumps(
            _clean(json.loads(json.dumps(summary, default=_json_default))), indent=2, allow_nan=False
        )
        (tmp / "summary.json").write_text(text + "\n")
        result.series.to_csv(tmp / "series.csv", index=False, float_format="%.9g")
        if result.table is not None:
            name = {"drawbar": "slips.csv", "sinkage": "elements.csv"}[result.rig]
            result.table.replace([np.inf, -np.inf], np.nan).to_csv(
                tmp / name, index=False, float_format="%.9g"
            )
        PLOTS[result.rig](result, tmp / f"{result.rig}.png")
        out_dir.mkdir(parents=True, exist_ok=True)
        for f in sorted(tmp.iterdir()):
            os.replace(f, out_dir / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out_dir


# ---------------------------------------------------------------------------------------------------------
# Figures (matplotlib Figure without pyplot: no global state)
# ---------------------------------------------------------------------------------------------------------

_MODEL = {"color": (0.80, 0.10, 0.10), "zorder": 3}
_THEORY = {"color": "k", "linestyle": "--", "linewidth": 1.2, "zorder": 2}


def _figure(ncols: int, width: float = 11.0, height: float = 4.2):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=110)
    axes = [fig.add_subplot(1, ncols, k + 1) for k in range(ncols)]
    return fig, axes


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, format="png", metadata={"Software": None})


def plot_drawbar(result, path: Path) -> None:
    """DP/W vs slip (model) with Wong's curve and the soil limit; DP/W time series per slip."""
    import numpy as np

    from bunker.forces.closed_form import wong_tractive_effort

    sm, tab = result.summary, result.table
    fig, (a, b) = _figure(2)
    soil = sm["soil"]
    W = sm["weight_n"]
    L = float(np.mean(sm["contact_length_m"]))
    A = float(tab.contact_area_m2.mean())
    ii = np.linspace(0.005, max(1.0, max(sm["slip"])), 200)
    a.plot(
        ii,
        [wong_tractive_effort(i, W, A, L, soil["c"], soil["tanphi"], soil["K"], soil["mu"]) / W for i in ii],
        label=f"Wong, uniform pressure (L = {L:.3f} m)",
        **_THEORY,
    )
    a.axhline(
        float(np.mean(sm["soil_limit_over_w"])),
        color="0.5",
        linestyle=":",
        label="soil limit (A c + W tan phi)/W",
    )
    a.errorbar(
        tab.slip,
        tab.dp_over_w,
        yerr=tab.dp_std_over_w,
        marker="o",
        linestyle="-",
        label="model DP/W",
        **_MODEL,
    )
    a.set_xlabel("slip i [-]")
    a.set_ylabel("drawbar pull / weight [-]")
    a.set_title(f"drawbar pull, {sm['terrain']}, grousers {'on' if sm['grousers'] else 'off'}")
    a.grid(alpha=0.3)
    a.legend(fontsize=8)
    ser = result.series
    t0, t1 = sm["window_s"]
    for i, g in ser.groupby("slip"):
        b.plot(g.t, g.dp_over_w, linewidth=0.8, label=f"i = {i:g}")
    b.axvspan(t0, t1, color="0.9", zorder=0, label="window")
    b.set_ylim(-0.2, max(0.5, float(np.nanmax(tab.dp_over_w)) * 1.5))
    b.set_xlabel("t [s]")
    b.set_ylabel("DP / W [-]")
    b.grid(alpha=0.3)
    b.legend(fontsize=7, ncol=2)
    _save(fig, path)


def plot_sinkage(result, path: Path) -> None:
    """Per-element sinkage along the track (both sides) with Bekker's z0; mean sinkage vs time."""
    sm, tab = result.summary, result.table
    fig, (a, b) = _figure(2)
    for side, style in (
        ("left", {"marker": "o", "markersize": 7, "markerfacecolor": "none"}),
        ("right", {"marker": "x", "markersize": 5}),
    ):
        g = tab[(tab.side == side) & (tab.contact_fraction > 0)]
        a.plot(
            g.x_chassis_m,
            1e3 * g.sinkage_m,
            linestyle="none",
            label=f"model, {side} track",
            color=_MODEL["color"],
            **style,
        )
    a.axhline(1e3 * sm["mean_sinkage_m"], color=_MODEL["color"], linewidth=1.0, label="model, track average")
    a.axhline(
        1e3 * sm["bekker_sinkage_m"], label=f"Bekker z0 at p = {sm['mean_pressure_pa']:.0f} Pa", **_THEORY
    )
    a.set_xlabel("element position, chassis x [m]")
    a.set_ylabel("soil sinkage [mm]")
    a.set_title(f"sinkage at rest, {sm['terrain']}, grousers {'on' if sm['grousers'] else 'off'}")
    a.grid(alpha=0.3)
    a.legend(fontsize=8)
    ser = result.series
    b.plot(ser.t, 1e3 * ser.mean_sinkage_m, label="model, track average", **_MODEL)
    b.axhline(1e3 * sm["bekker_sinkage_m"], label="Bekker z0", **_THEORY)
    b.axvspan(*sm["window_s"], color="0.9", zorder=0, label="window")
    b.set_xlabel("t [s]")
    b.set_ylabel("sinkage [mm]")
    b.grid(alpha=0.3)
    b.legend(fontsize=8)
    _save(fig, path)


def plot_turning(result, path: Path) -> None:
    """RP path with the no-slip circle; yaw rate vs time with the no-slip value."""
    import numpy as np

    sm, ser = result.summary, result.series
    fig, (a, b) = _figure(2)
    a.plot(ser.x, ser.y, label="model (RP)", **_MODEL)
    t0, t1 = sm["window_s"]
    w = ser[(ser.t >= t0) & (ser.t <= t1)]
    R = sm["no_slip_radius_m"]
    if R is not None and len(w) and abs(R) < 50:
        # no-slip circle through the window's first point, tangent to the heading there
        p, yaw = w.iloc[0], float(w.iloc[0].yaw)
        cx, cy = p.x - R * np.sin(yaw), p.y + R * np.cos(yaw)
        th = np.linspace(0, 2 * np.pi, 200)
        a.plot(
            cx + abs(R) * np.cos(th),
            cy + abs(R) * np.sin(th),
            label=f"no-slip circle R = {R:.3f} m",
            **_THEORY,
        )
    a.set_aspect("equal", adjustable="datalim")
    a.set_xlabel("x [m]")
    a.set_ylabel("y [m]")
    a.set_title(
        f"turning, {sm['terrain']}, sprockets R {sm['sprocket_speeds_rad_s'][0]:g}, "
        f"L {sm['sprocket_speeds_rad_s'][1]:g} rad/s",
        fontsize=9,
    )
    a.grid(alpha=0.3)
    a.legend(fontsize=8)
    b.plot(ser.t, ser.yaw_rate, label="model yaw rate", **_MODEL)
    b.axhline(sm["no_slip_yaw_rate"], label="no-slip yaw rate", **_THEORY)
    b.axhline(
        sm["yaw_rate"], color=_MODEL["color"], linestyle=":", label=f"window mean {sm['yaw_rate']:.3f} rad/s"
    )
    b.axvspan(t0, t1, color="0.9", zorder=0, label="window")
    b.set_xlabel("t [s]")
    b.set_ylabel("yaw rate [rad/s]")
    b.grid(alpha=0.3)
    b.legend(fontsize=8)
    _save(fig, path)


PLOTS = {"drawbar": plot_drawbar, "sinkage": plot_sinkage, "turning": plot_turning}


# ---------------------------------------------------------------------------------------------------------
# Printing
# ---------------------------------------------------------------------------------------------------------


def format_summary(result) -> str:
    """The comparison as a short text table."""
    sm = result.summary
    gr = "on" if sm.get("grousers") else "off"
    lines = []
    if result.rig == "drawbar":
        lines.append(f"drawbar on {sm['terrain']} (soil {sm['soil']['name']}), grousers {gr}, ")
        lines[-1] += f"W = {sm['weight_n']:.1f} N, omega = {sm['sprocket_speed_rad_s']:.4g} rad/s"
        head = ("slip", "DP/W", "+-", "Wong/W", "limit/W", "L [m]", "i_meas", "wall [s]")
        lines.append(" ".join(f"{h:>8}" for h in head))
        cols = (
            "slip",
            "dp_over_w",
            "dp_std_over_w",
            "wong_over_w",
            "soil_limit_over_w",
            "contact_length_m",
            "slip_measured",
            "wall_time_s",
        )
        for _, r in result.table.iterrows():
            lines.append(" ".join(f"{r[c]:8.1f}" if c == "wall_time_s" else f"{r[c]:8.4f}" for c in cols))
    elif result.rig == "sinkage":
        mm = {
            k: 1e3 * sm[k]
            for k in ("mean_sinkage_m", "bekker_sinkage_m", "max_sinkage_m", "bekker_sinkage_bearing_area_m")
        }
        lines += [
            f"sinkage at rest on {sm['terrain']} (soil {sm['soil']['name']}), grousers {gr}, "
            f"W = {sm['weight_n']:.1f} N",
            f"  elements in contact {sm['n_elements_in_contact']:.1f}, "
            f"footprint {sm['contact_area_m2']:.4f} m^2, mean pressure {sm['mean_pressure_pa']:.1f} Pa",
            f"  mean sinkage {mm['mean_sinkage_m']:.3f} mm   Bekker z0 {mm['bekker_sinkage_m']:.3f} mm   "
            f"(max {mm['max_sinkage_m']:.3f} mm)",
            f"  bearing area {sm['bearing_area_m2']:.4f} m^2: Bekker z0 "
            f"{mm['bekker_sinkage_bearing_area_m']:.3f} mm",
        ]
        parts = [(k, sm.get(f"mean_{k.replace(' ', '_')}_sinkage_m")) for k in ("base", "grouser tip")]
        lines.append(
            "  loaded points: " + ", ".join(f"{k} {1e3 * v:.3f} mm" for k, v in parts if v is not None)
        )
    else:

        def f(x, fmt):
            return "n/a" if x is None else format(x, fmt)

        sp = sm["sprocket_speeds_rad_s"]
        lines += [
            f"turning on {sm['terrain']}, sprockets right {sp[0]:g}, left {sp[1]:g} rad/s",
            f"  yaw rate {sm['yaw_rate']:.4f} rad/s   no-slip {sm['no_slip_yaw_rate']:.4f} rad/s   "
            f"ratio {f(sm['yaw_rate_ratio'], '.3f')}",
            f"  speed {sm['forward_speed_m_s']:.4f} m/s   no-slip {sm['no_slip_speed_m_s']:.4f} m/s",
            f"  radius {f(sm['radius_m'], '.4f')} m   no-slip {f(sm['no_slip_radius_m'], '.4f')} m   "
            f"circle fit {f(sm['radius_circle_fit_m'], '.4f')} m",
            f"  side slip {sm['side_slip_m_s']:.4f} m/s   track slips right "
            f"{f(sm['track_slip_right'], '.3f')}, left {f(sm['track_slip_left'], '.3f')}",
        ]
    rtf = sm.get("real_time_factor")
    lines.append(f"  wall time {sm['wall_time_s']:.1f} s" + (f" (RTF {rtf:.2f})" if rtf else ""))
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------------------
# Dispatch
# ---------------------------------------------------------------------------------------------------------


def _fast_exudyn(enabled: bool) -> None:
    """Select Exudyn's fast module before it is first imported (as ``bunker simulate`` does)."""
    import contextlib

    if enabled and "exudyn" not in sys.modules:
        sys.exudynFast = True
    with contextlib.redirect_stdout(sys.stderr):  # exudyn announces its module on stdout
        import exudyn  # noqa: F401


def _run(args) -> int:
    from bunker.published import default_data_dir
    from bunker.sim import rigs
    from bunker.spec import load_setup, load_terrain

    setup_over, rig_over = _split(args.overrides)
    rig = rigs.load_rig(args.rig, rig_over)
    if args.terrain is not None:
        load_terrain(args.terrain)  # named error listing the valid terrains before anything runs
    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    if args.data_dir and not data_dir.is_dir():
        raise FileNotFoundError(f"--data-dir {args.data_dir!r} is not a directory")
    # the solver choice (fast module) is known from the base experiment with the user's overrides
    _fast_exudyn(load_setup(rig.base_experiment, None, setup_over).solver.exudyn_fast)

    def progress(label, t, t_end, wall):
        print(f"  {label}: t = {t:6.3f} / {t_end:g} s   wall {wall:6.1f} s", file=sys.stderr, flush=True)

    prog = None if args.quiet else progress
    if args.rig == "drawbar":
        res = rigs.run_drawbar(
            rig, args.terrain, not args.no_grousers, args.slips, setup_over, data_dir, prog
        )
    elif args.rig == "sinkage":
        res = rigs.run_sinkage(rig, args.terrain, not args.no_grousers, setup_over, data_dir, prog)
    else:
        speeds = tuple(args.sprocket_speeds) if args.sprocket_speeds is not None else None
        res = rigs.run_turning(rig, args.terrain, speeds, setup_over, data_dir, prog)
    write_outputs(res, Path(args.out))
    print(format_summary(res))
    print(f"  -> {args.out}")
    return 0


def rig_cli(args) -> int:
    """Run the rig named by ``args.rig``; 0 on success, 2 and a message on stderr for bad input or failure."""
    from bunker.sim.inputs import InputError
    from bunker.sim.rigs import RigError
    from bunker.sim.run import SimulationError
    from bunker.spec import SpecError

    try:
        return _run(args)
    except (
        RigError,
        SpecError,
        InputError,
        SimulationError,
        ValueError,
        FileNotFoundError,
        KeyError,
        OSError,
    ) as exc:
        print(f"bunker rig {args.rig}: error: {exc}", file=sys.stderr)
        return 2


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point: ``python -m bunker.rigs_cli rig drawbar ...``."""
    parser = argparse.ArgumentParser(prog="bunker")
    sub = parser.add_subparsers(dest="command", required=True)
    add_rig_parser(sub)
    return rig_cli(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
