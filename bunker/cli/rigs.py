"""``bunker rig drawbar | sinkage | turning``: run a test rig, write summary.json, CSV, PNG; print the result.

Outputs are written as one set (:func:`bunker.sim.output.write_rig_result`: a temporary directory beside
``--out``, committed as a whole only when complete); bad arguments and an output directory that cannot
be written are rejected before anything runs and nothing is written. The figures are
:mod:`bunker.viz.rig_plots`.

``--set`` takes ``path=value`` with a parameter path of docs/parameters.md (``vehicle.``, ``terrain.``
with ``terrain.soils.<soil>.<key>``, ``solver.``, ``experiment.``, passed to
:func:`bunker.spec.load_setup` after the rig's own overrides) or ``rig.<key>`` (a key of
``params/rigs/<rig>.yaml``, e.g. ``rig.settle_s=0.8``). ``--set-file FILE`` reads such paths from a YAML
file (applied before every ``--set``, which wins).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from bunker.cli._args import add_data_dir, add_output, add_overrides

SECTIONS = ("vehicle", "terrain", "solver", "experiment", "rig")
"""Sections ``--set`` takes here: the rig's own file (``rig.``) and the parts of the base experiment's setup
that a rig run depends on (the rigs command the sprockets: no ``firmware.``; full model: no ``reduced.``;
no sensors)."""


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


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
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
        add_overrides(q, "sections vehicle, terrain, solver, experiment, rig")
        add_data_dir(q, "passed through; the rigs use commanded inputs")
        add_output(q)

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


def _split(overrides: list[str], files: list[str] = ()) -> tuple[list[str], list[str]]:
    """(the setup's overrides, the rig file's ``key=value``): each ``--set-file`` first, then ``--set``."""
    from bunker.spec import SpecError, read_override_file

    items = [o for f in files for o in read_override_file(f).overrides()] + list(overrides)
    setup, rig = [], []
    for item in items:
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


def run(args: argparse.Namespace) -> int:
    """Run the rig named by ``args.rig``, write its outputs and print the comparison."""
    from bunker.atomic import check_output_dir
    from bunker.published import default_data_dir
    from bunker.sim import rigs
    from bunker.sim.exudyn_module import select_exudyn
    from bunker.sim.output import rig_files, write_rig_result
    from bunker.spec import load_setup, load_terrain
    from bunker.viz.rig_plots import PLOTS

    setup_over, rig_over = _split(args.overrides, args.override_files)
    rig = rigs.load_rig(args.rig, rig_over)
    if args.terrain is not None:
        load_terrain(args.terrain)  # named error listing the valid terrains before anything runs
    data_dir = Path(args.data_dir) if args.data_dir else default_data_dir()
    if args.data_dir and not data_dir.is_dir():
        raise FileNotFoundError(f"--data-dir {args.data_dir!r} is not a directory")
    check_output_dir(args.out, rig_files(args.rig), "--out")  # before the solve, naming the user's path
    # the solver choice (fast module) is known from the base experiment with the user's overrides
    select_exudyn(load_setup(rig.base_experiment, None, setup_over).solver.exudyn_fast)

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
    write_rig_result(res, Path(args.out), PLOTS[res.rig])
    print(format_summary(res))
    print(f"  -> {args.out}")
    return 0
