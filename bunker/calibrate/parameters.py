"""The parameters of a fit: their paths, start values, bounds and the scale they are fitted in.

A fitted parameter is a parameter path (the ``--set`` syntax of :mod:`bunker.spec`, e.g.
``terrain.soils.sandy_loam.kphi``) whose start value is the setup's (overrides applied). The optimiser
works on internal coordinates ``u``, one per parameter:

- scale parameters (positive moduli, stiffnesses, densities: every positive parameter that is not
  listed as linear below) in ``u = ln p``: a step in ``u`` is a relative change of ``p``; default
  bounds ``p0 / 10 .. p0 * 10``;
- linear parameters in ``u = (p - lo) / (hi - lo)``: friction coefficients (``mu``, ``mu_*``), the
  sinkage exponent ``n``, cohesion ``c`` (often 0), angles (``*_deg``, ``*_rad``) and any parameter
  whose start is not positive; default bounds from :data:`LINEAR_RANGES`, else ``0 .. 2 p0``
  (``p0 - 1 .. p0 + 1`` for ``p0 = 0``).

docs/calibration.md has the same rules.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from bunker.errors import ArgumentError

__all__ = [
    "LINEAR_RANGES",
    "FitParameter",
    "parse_bounds",
    "resolve_parameters",
]

LINEAR_RANGES: dict[str, tuple[float, float]] = {
    "phi_deg": (0.0, 60.0),
    "mu": (0.05, 2.0),
    "n": (0.2, 1.6),
    "c": (0.0, 5.0e4),
}
"""Default bounds of linear soil keys (last path component): internal friction angle [deg], friction
cap [-], sinkage exponent [-], cohesion [Pa] (covering Wong's tables of agricultural soils)."""

_LINEAR_PREFIXES = ("mu",)
_LINEAR_SUFFIXES = ("_deg", "_rad")


@dataclass(frozen=True)
class FitParameter:
    """One fitted parameter.

    Attributes:
        path: the parameter path (``terrain.soils.sandy_loam.kphi``).
        start: the start value, in the parameter's unit (that of its file).
        lower, upper: bounds, same unit (``lower <= start <= upper``).
        log: fitted in ``ln p`` (scale parameter) or linearly (see the module docstring).
    """

    path: str
    start: float
    lower: float
    upper: float
    log: bool

    @property
    def key(self) -> str:
        """The last component of the path (``kphi``)."""
        return self.path.rsplit(".", 1)[-1].split("[")[0]

    def to_internal(self, p: float) -> float:
        """The optimiser's coordinate of the value ``p``."""
        if self.log:
            return math.log(p)
        return (p - self.lower) / (self.upper - self.lower)

    def from_internal(self, u: float) -> float:
        """The value of the optimiser's coordinate ``u``."""
        if self.log:
            return math.exp(u)
        return self.lower + u * (self.upper - self.lower)

    def dp_du(self, p: float) -> float:
        """d p / d u at the value ``p`` (to convert a Jacobian to parameter units)."""
        return p if self.log else self.upper - self.lower

    def as_dict(self) -> dict:
        """JSON-ready description."""
        return {
            "path": self.path,
            "start": self.start,
            "lower": self.lower,
            "upper": self.upper,
            "scale": "log" if self.log else "linear",
        }


def is_linear_key(key: str) -> bool:
    """Whether a key (last path component) is fitted linearly whatever its value (module docstring)."""
    return key in LINEAR_RANGES or key.startswith(_LINEAR_PREFIXES) or key.endswith(_LINEAR_SUFFIXES)


def parse_bounds(
    items: Sequence[str] | Mapping[str, tuple[float, float]] | None,
) -> dict[str, tuple[float, float]]:
    """Bounds from ``path=lo:hi`` strings (CLI ``--bounds``) or a mapping path -> (lo, hi).

    Raises:
        ArgumentError: a malformed item, a bound that is not a number, ``lo >= hi``.
    """
    out: dict[str, tuple[float, float]] = {}
    if not items:
        return out
    pairs = items.items() if isinstance(items, Mapping) else None
    if pairs is None:
        parsed = []
        for item in items:
            path, eq, rng = str(item).partition("=")
            lo, colon, hi = rng.partition(":")
            if not eq or not colon or not path.strip():
                raise ArgumentError(
                    f"bounds {item!r}: expected PATH=LO:HI (e.g. terrain.soils.sandy_loam.kphi=1e5:1e7)"
                )
            parsed.append((path.strip(), (lo, hi)))
        pairs = parsed
    for path, (lo, hi) in pairs:
        try:
            lo_f, hi_f = float(lo), float(hi)
        except (TypeError, ValueError):
            raise ArgumentError(f"bounds of {path}: {lo!r}:{hi!r} are not numbers") from None
        if not (math.isfinite(lo_f) and math.isfinite(hi_f)) or not lo_f < hi_f:
            raise ArgumentError(f"bounds of {path}: need finite lo < hi, got {lo_f:g}:{hi_f:g}")
        if path in out:
            raise ArgumentError(f"bounds of {path} given twice")
        out[path] = (lo_f, hi_f)
    return out


def _default_bounds(key: str, start: float, log: bool) -> tuple[float, float]:
    if log:
        return start / 10.0, start * 10.0
    if key in LINEAR_RANGES:
        lo, hi = LINEAR_RANGES[key]
        return min(lo, start), max(hi, start)
    if start == 0.0:
        return -1.0, 1.0
    return min(0.0, 2.0 * start), max(0.0, 2.0 * start)


def resolve_parameters(
    paths: Sequence[str],
    start_values: Mapping[str, object],
    bounds: Mapping[str, tuple[float, float]] | None = None,
    scale: Mapping[str, str] | None = None,
) -> list[FitParameter]:
    """The fitted parameters of ``paths``, with their start values, bounds and scale.

    Args:
        paths: parameter paths, each once.
        start_values: path -> the setup's value (:func:`bunker.spec.parameter_value`).
        bounds: path -> (lower, upper) in the parameter's unit; missing: the defaults of the module
            docstring.
        scale: path -> ``"log"`` or ``"linear"`` to choose against the default rule.

    Raises:
        ArgumentError: no path, a path given twice, a start value that is not a finite number, bounds
            for a path that is not fitted, bounds that exclude the start, log scale with a bound or
            start <= 0, an unknown scale.
    """
    bounds = dict(bounds or {})
    scale = dict(scale or {})
    if not paths:
        raise ArgumentError("calibrate: no parameter to fit (give --fit PATH at least once)")
    seen = set()
    out = []
    for path in paths:
        if path in seen:
            raise ArgumentError(f"--fit {path}: given twice")
        seen.add(path)
        value = start_values[path]
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(float(value)):
            raise ArgumentError(
                f"--fit {path}: its value {value!r} is not a finite number; only numbers can be fitted"
            )
        start = float(value)
        key = path.rsplit(".", 1)[-1].split("[")[0]
        choice = scale.get(path)
        if choice not in (None, "log", "linear"):
            raise ArgumentError(f"scale of {path}: {choice!r} is not 'log' or 'linear'")
        log = (choice == "log") if choice is not None else (start > 0.0 and not is_linear_key(key))
        lo, hi = bounds.pop(path) if path in bounds else _default_bounds(key, start, log)
        if log and (lo <= 0.0 or start <= 0.0):
            raise ArgumentError(
                f"{path}: a log-scale parameter needs positive bounds and start; "
                f"bounds {lo:g}:{hi:g}, start {start:g}"
            )
        if not lo <= start <= hi:
            raise ArgumentError(
                f"bounds of {path}: {lo:g}:{hi:g} exclude its start value {start:g} (the setup's value); "
                "widen them or move the start with --set"
            )
        out.append(FitParameter(path, start, float(lo), float(hi), bool(log)))
    if bounds:
        raise ArgumentError(f"bounds given for parameter(s) not fitted: {', '.join(sorted(bounds))}")
    return out


def internal_bounds(params: Sequence[FitParameter]) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the internal coordinates."""
    lo = np.array([p.to_internal(p.lower) for p in params])
    hi = np.array([p.to_internal(p.upper) for p in params])
    return lo, hi
