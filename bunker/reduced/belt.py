"""Belt paths of the reduced model: the closed path each track's elements move along, in the chassis frame.

Two sources (``params/reduced/default.yaml`` key ``belt_path``):

* ``layout``: the full model's initial element layout (``params/vehicle/track_layout_80.yaml``), i.e.
  the unloaded, pre-stretched track. Cheap; the lower run is flat only between x = -0.22 and 0.20 m.
* ``settled``: the element poses of the FULL model resting on the rigid floor (the set-up of the
  experiment ``settle_experiment``, fig15, at zero sprocket speed) after ``settle_time_s``, relative
  to its chassis. It carries the suspension deflection, the track's sag and the loaded contact patch
  (under load the lower run reaches from the sprocket to the front idler, x = -0.41 to 0.32 m, 10-20 mm
  below the layout at the rear), which is what the rigid-track model needs to turn like the full
  model. Computing it costs one short full-model run (~10 s); the result is cached in
  ``$BUNKER_CACHE_DIR`` (default ``~/.cache/bunker``) ``/reduced/belt_<key>.npz``, the key being the
  SHA-256 of the vehicle parameter files, the vehicle overrides, the settle time, the package version
  and the settling experiment's name, or written where the caller says (the workflow keeps it in
  ``results/reduced/``).

  The roller-track friction (:data:`SETTLE_FIXED`) is settled at the parameter files' values whatever
  the overrides: the rest shape is a static equilibrium, and the regularised friction of
  docs/model.md §7.2 (mu(0) = 0) carries no force at zero sliding speed, so it only shapes the
  transient towards it. At the finite settle time that transient leaves residues (1.1 um of element
  position, 3.7e-5 rad of angle for mu_k + 0.2 %, measured on fig20's vehicle) that made the reduced
  model, which has no roller-track contact, depend on a parameter it does not model (and cost a
  full-model settle per value). With the files' values the reduced model's signals do not depend on
  the roller friction at all (:mod:`bunker.reduced.inputs`).
"""

from __future__ import annotations

import hashlib
import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bunker.atomic import atomic_path


@dataclass(frozen=True)
class BeltPath:
    """Slot poses of both tracks in C (sides in :data:`bunker.spec.SIDES` order).

    Attributes:
        p: frame_a position of each slot [m] (2, n, 3).
        th: element angle about +y_C [rad] (2, n).
        source: "layout" or the file it was read from.
        dz: height of the chassis frame at rest above its initial height [m] (0 for the layout).
        R_rel: chassis attitude at rest relative to the initial one, R0^T R [-] (3, 3) (identity for
            the layout). The reduced model starts from this pose, in which the belt path is loaded.
    """

    p: np.ndarray
    th: np.ndarray
    source: str
    dz: float = 0.0
    R_rel: np.ndarray = field(default_factory=lambda: np.eye(3))


def layout_path(vehicle) -> BeltPath:
    """The initial element layout of the full model."""
    from bunker.spec import SIDES

    tr = vehicle.track
    p = np.zeros((2, tr.n, 3))
    th = np.zeros((2, tr.n))
    for s, side in enumerate(SIDES):
        p[s, :, 0] = tr.layout_xz[:, 0]
        p[s, :, 1] = vehicle.side_offset(side)
        p[s, :, 2] = tr.layout_xz[:, 1]
        th[s] = tr.layout_pitch
    return BeltPath(p, th, "layout")


SETTLE_FIXED: tuple[str, ...] = ("vehicle.roller_contact.friction.",)
"""Path prefixes whose overrides the settled belt path ignores (module docstring): they shape only the
transient of the rest run, not its equilibrium."""


def _vehicle_overrides(overrides) -> list[str]:
    """The overrides the settled belt path depends on: the vehicle's, but for :data:`SETTLE_FIXED`."""
    out = []
    for o in overrides:
        path = o.strip().split("=", 1)[0].strip()
        if path.startswith("vehicle.") and not path.startswith(SETTLE_FIXED):
            out.append(o)
    return out


_KEYS: dict[tuple, tuple[tuple, str]] = {}
"""In-process memo of :func:`cache_key`: (variant, vehicle overrides, time) -> (file stamps, key)."""


def _stamps(files) -> tuple:
    out = []
    for f in files:
        st = Path(f).stat()
        out.append((str(f), st.st_mtime_ns, st.st_size))
    return tuple(out)


def cache_key(setup, settle_time: float) -> str:
    """SHA-256 of what the settled path depends on: vehicle files and overrides, time, version, experiment.

    Finding the vehicle files parses the parameter files; a caller in a loop (a controller calling
    ``run_reduced`` every few seconds of plan) gets the key from an in-process memo while none of those
    files has changed (modification time and size).
    """
    import bunker
    from bunker.spec import experiment_files

    overrides = _vehicle_overrides(setup.overrides)
    settle_experiment = setup.reduced.settle_experiment
    memo = (setup.vehicle.variant, tuple(overrides), float(settle_time), settle_experiment)
    hit = _KEYS.get(memo)
    if hit is not None:
        stamps, key = hit
        try:
            if _stamps([s[0] for s in stamps]) == stamps:
                return key
        except OSError:
            pass
    h = hashlib.sha256()
    files = sorted(
        f
        for f in experiment_files(settle_experiment, setup.vehicle.variant, setup.layers or None)
        if "vehicle" in Path(f).parts
    )
    stamps = _stamps(files)
    for f in files:
        h.update(Path(f).name.encode())
        h.update(Path(f).read_bytes())
    h.update(json.dumps(overrides).encode())
    h.update(f"{settle_time:.9g}|{bunker.__version__}|{settle_experiment}".encode())
    key = h.hexdigest()[:16]
    _KEYS[memo] = (stamps, key)
    return key


def settle(setup, settle_time: float) -> BeltPath:
    """Run the full model at rest on the rigid floor and return its element poses relative to the chassis."""
    from bunker.sim.run import run
    from bunker.spec import SIDES, load_setup

    if not (settle_time > 0 and math.isfinite(settle_time)):
        raise ValueError(f"belt path: settle_time_s must be positive, got {settle_time!r}")
    name = setup.reduced.settle_experiment
    # a rest run from the layout (the settling itself: no settled start before it)
    over = [*_vehicle_overrides(setup.overrides), "experiment.initial_state=layout"]
    s = load_setup(name, setup.vehicle.variant, over, setup.layers or None)
    if float(s.experiment.commanded.V[1, 0]) < settle_time:
        raise ValueError(
            f"belt path: settle_time_s = {settle_time} s is longer than the rest phase of "
            f"{name} ({s.experiment.commanded.V[1, 0]} s)"
        )
    res = run(s, None, "commanded", settle_time, record_scene=True)
    sc = res.scene
    cp = sc["chassis_pos"][-1]
    R = _quat_matrix(sc["chassis_quat_xyzw"][-1])
    cp0 = sc["chassis_pos"][0]
    R0 = _quat_matrix(sc["chassis_quat_xyzw"][0])
    n = s.vehicle.track.n
    p = np.zeros((2, n, 3))
    th = np.zeros((2, n))
    for k, side in enumerate(SIDES):
        pe = sc["elements_pos"][side][-1]
        qe = sc["elements_quat_xyzw"][side][-1]
        p[k] = (pe - cp) @ R
        for i in range(n):
            M = R.T @ _quat_matrix(qe[i])
            th[k, i] = math.atan2(M[0, 2], M[0, 0])
    return BeltPath(p, th, "settled", float(cp[2] - cp0[2]), R0.T @ R)


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = (float(v) for v in q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def save(path: BeltPath, file: Path, key: str = "") -> Path:
    """Write a belt path atomically (npz: p, th, key)."""
    file = Path(file)
    with atomic_path(file) as tmp:
        np.savez(tmp, p=path.p, th=path.th, dz=np.array(path.dz), R_rel=path.R_rel, key=np.array(key))
    return file


def load(file: Path, vehicle) -> BeltPath:
    """Read a belt path file and check it against the vehicle (sides, element count, finiteness)."""
    file = Path(file)
    if not file.is_file():
        raise FileNotFoundError(f"belt path file {file} not found")
    try:
        with np.load(file) as d:
            p = np.asarray(d["p"], float)
            th = np.asarray(d["th"], float)
            dz = float(d["dz"])
            R_rel = np.asarray(d["R_rel"], float)
    except (KeyError, ValueError, OSError) as exc:
        raise ValueError(f"belt path file {file}: not a belt path (arrays p, th): {exc}") from None
    n = vehicle.track.n
    if p.shape != (2, n, 3) or th.shape != (2, n):
        raise ValueError(
            f"belt path file {file}: p has shape {p.shape}, th {th.shape}; "
            f"the vehicle needs (2, {n}, 3), (2, {n})"
        )
    if R_rel.shape != (3, 3) or not np.allclose(R_rel @ R_rel.T, np.eye(3), atol=1e-6):
        raise ValueError(f"belt path file {file}: R_rel is not a rotation matrix")
    if not (np.all(np.isfinite(p)) and np.all(np.isfinite(th)) and math.isfinite(dz)):
        raise ValueError(f"belt path file {file}: non-finite values")
    return BeltPath(p, th, str(file), dz, R_rel)


def cache_dir() -> Path:
    """Where the belt paths are cached: ``reduced/`` in :func:`bunker.sim.settle.cache_root`."""
    from bunker.sim.settle import cache_root

    return cache_root() / "reduced"


def belt_path(setup, file: Path | None = None) -> BeltPath:
    """The belt path the reduced model's settings ask for (``setup.reduced.belt_path``).

    Args:
        file: for ``settled``: read this file if it exists, else compute and write it (default: the
            cache file of :func:`cache_key`).
    """
    cfg = setup.reduced
    if cfg.belt_path == "layout":
        return layout_path(setup.vehicle)
    key = cache_key(setup, cfg.settle_time)
    target = Path(file) if file is not None else cache_dir() / f"belt_{key}.npz"
    if target.is_file():
        try:
            with np.load(target) as d:
                stored = str(d["key"]) if "key" in d else ""
            if stored == key:
                return load(target, setup.vehicle)
        except Exception as exc:  # truncated or foreign (zipfile, numpy, OS errors): settle again
            warnings.warn(
                f"belt path: cache file {target} unreadable ({type(exc).__name__}: {exc}); recomputing",
                stacklevel=2,
            )
    bp = settle(setup, cfg.settle_time)
    save(bp, target, key)
    return BeltPath(bp.p, bp.th, str(target), bp.dz, bp.R_rel)
