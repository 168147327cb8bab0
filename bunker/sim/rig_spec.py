"""Rig parameters: ``params/rigs/<rig>.yaml`` as a frozen, validated :class:`RigSpec`.

A rig is an experiment (STYLE.md): its numbers live in its file, loaded by :func:`load_rig`. Project
frame (z up), SI units. The rigs themselves are in :mod:`bunker.sim.rigs`.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, fields
from pathlib import Path

from bunker.errors import BunkerError
from bunker.spec import default_params_dir
from bunker.spec._reader import Section, SpecError, apply_override, load_yaml

RIGS = ("drawbar", "sinkage", "turning")
"""Rig names (``params/rigs/<name>.yaml``)."""


class RigError(BunkerError, ValueError):
    """A rig argument or parameter is invalid (the message names it, its value and what is allowed)."""


# ---------------------------------------------------------------------------------------------------------
# Rig parameters
# ---------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RigSpec:
    """Parameters of one rig (``params/rigs/<rig>.yaml``; project frame, SI units).

    Attributes:
        rig: rig name; source: file.
        base_experiment: experiment whose vehicle, solver and sprocket-speed input form are used.
        terrain: default terrain name.
        start_xy: initial world (x, y) of the reference point RP [m]; yaw: initial yaw [rad].
        initial_clearance: height of the lowest track point above the ground at t = 0 [m].
        settle_s: time at rest before any motion [s].
        ramp_s: duration of the speed ramp [s] (drawbar, turning; 0 for sinkage).
        transient_s: wait after the ramp before averaging [s] (drawbar, turning; 0 for sinkage).
        window_s: averaging window [s].
        max_relief: largest elevation range allowed under the vehicle's path [m] (drawbar, sinkage).
        sprocket_speed: both sprockets [rad/s] (drawbar).
        slips: default slips [-] (drawbar).
        hitch_height: hitch height above the ground [m] (drawbar).
        sprocket_speeds: default (right, left) [rad/s] (turning).
    """

    rig: str
    source: str
    base_experiment: str
    terrain: str
    start_xy: tuple[float, float]
    yaw: float
    initial_clearance: float
    settle_s: float
    window_s: float
    ramp_s: float = 0.0
    transient_s: float = 0.0
    max_relief: float = math.inf
    sprocket_speed: float = 0.0
    slips: tuple[float, ...] = ()
    hitch_height: float = 0.0
    sprocket_speeds: tuple[float, float] = (0.0, 0.0)

    def as_dict(self) -> dict:
        """The parameters as a JSON-ready dict."""
        out = {}
        for f in fields(self):
            v = getattr(self, f.name)
            out[f.name] = list(v) if isinstance(v, tuple) else (None if v == math.inf else v)
        return out


def check_slips(slips) -> tuple[float, ...]:
    """Validate slips: a non-empty list of numbers with 0 < i <= 1.

    Raises:
        RigError: naming the offending value.
    """
    out = []
    for s in slips:
        if isinstance(s, bool) or not isinstance(s, int | float) or not math.isfinite(float(s)):
            raise RigError(f"slip {s!r} is not a finite number")
        if not 0.0 < float(s) <= 1.0:
            raise RigError(f"slip {s!r} is outside (0, 1] (slip i = 1 - v / (omega r), as a fraction)")
        out.append(float(s))
    if not out:
        raise RigError("at least one slip is needed")
    return tuple(out)


def load_rig(name: str, overrides=(), params_dir: Path | None = None) -> RigSpec:
    """Load and validate ``params/rigs/<name>.yaml``.

    Args:
        name: one of :data:`RIGS`.
        overrides: ``"key=value"`` strings (dotted keys of the rig file, e.g. ``settle_s=0.8``), or
            (key, value) pairs.
        params_dir: the parameter directory (default :func:`bunker.spec.default_params_dir`).

    Raises:
        SpecError: unknown rig, missing file, unknown or missing key, value out of range; the message
            names the file, the key and the value.
    """
    from bunker.spec._reader import parse_scalar

    if name not in RIGS:
        raise SpecError(f"unknown rig {name!r}; valid: {', '.join(RIGS)}")
    path = Path(params_dir or default_params_dir()) / "rigs" / f"{name}.yaml"
    data = copy.deepcopy(load_yaml(path))
    for item in overrides:
        if isinstance(item, str):
            if "=" not in item:
                raise SpecError(f"rig override {item!r} must have the form rig.key=value")
            key, value = item.split("=", 1)
            item = (key.strip(), parse_scalar(value.strip()))
        apply_override(data, item[0], item[1], f"{path} (override)")
    s = Section(data, path)
    rig = s.str("rig", choices=RIGS)
    if rig != name:
        raise SpecError(f"{path}: rig = {rig!r} does not match the file name {name!r}")
    common = dict(
        rig=rig,
        source=str(path),
        base_experiment=s.str("base_experiment"),
        terrain=s.str("terrain"),
        start_xy=s.vector("start_xy_m", 2),
        yaw=s.float("yaw_rad", min=-math.pi, max=math.pi),
        initial_clearance=s.float("initial_clearance_m", min=0.0, max=0.05),
        settle_s=s.float("settle_s", positive=True, max=60.0),
        window_s=s.float("window_s", positive=True, max=600.0),
    )
    if rig in ("drawbar", "turning"):
        common["ramp_s"] = s.float("ramp_s", positive=True, max=60.0)
        common["transient_s"] = s.float("transient_s", min=0.0, max=600.0)
    if rig in ("drawbar", "sinkage"):
        common["max_relief"] = s.float("max_relief_m", positive=True)
    if rig == "drawbar":
        common["sprocket_speed"] = s.float("sprocket_speed_rad_s", positive=True, max=100.0)
        raw = s.raw("slips")
        if not isinstance(raw, list):
            raise SpecError(f"{path}: slips must be a list of numbers in (0, 1], got {raw!r}")
        try:
            common["slips"] = check_slips(raw)
        except RigError as exc:
            raise SpecError(f"{path}: slips: {exc}") from None
        common["hitch_height"] = s.float("hitch_height_m", min=-0.2, max=1.0)
    if rig == "turning":
        sp = s.vector("sprocket_speeds_rad_s", 2)
        for v in sp:
            if abs(v) > 100.0:
                raise SpecError(f"{path}: sprocket_speeds_rad_s = {list(sp)}: |speed| must be <= 100 rad/s")
        common["sprocket_speeds"] = sp
    s.done()
    return RigSpec(**common)
