"""The built VehicleSpec of both variants against a golden copy recorded before build_vehicle was split.

``tests/spec/golden/vehicle_<variant>.json`` holds every field of ``load_vehicle(variant)`` (recorded at
82dd875, 2026-12-18, the one-function build_vehicle). Strings, integers, booleans, shapes and dtypes
must match exactly, floats to 1e-12 relative (last-bit differences between numpy builds aside). After a
deliberate change of a vehicle parameter or derivation, rewrite the copies with
``python tests/spec/test_vehicle_golden.py --write`` and say why in the commit.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from bunker.spec import load_vehicle

GOLDEN = Path(__file__).parent / "golden"
VARIANTS = ("as_published", "corrected")


def canonical(x):
    """A JSON-ready tree of a spec: dataclasses by field, arrays with dtype and shape, floats exact."""
    if dataclasses.is_dataclass(x):
        return {
            "__class__": type(x).__name__,
            **{f.name: canonical(getattr(x, f.name)) for f in dataclasses.fields(x)},
        }
    if isinstance(x, np.ndarray):
        return {"__ndarray__": str(x.dtype), "shape": list(x.shape), "data": canonical(x.tolist())}
    if isinstance(x, dict):
        return {str(k): canonical(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [canonical(v) for v in x]
    if isinstance(x, np.generic):
        x = x.item()
    if isinstance(x, bool | int | float | str) or x is None:
        return x
    raise TypeError(f"no canonical form for {type(x).__name__}: {x!r}")


def _spec_tree(variant: str) -> dict:
    tree = canonical(load_vehicle(variant))
    tree["source"] = Path(tree["source"]).name  # the checkout's location is not part of the spec
    return tree


def _differences(want, got, path="", out=None, rel=1e-12) -> list[str]:
    out = [] if out is None else out
    if isinstance(want, float):
        if not isinstance(got, float) or not (
            want == got or math.isclose(want, got, rel_tol=rel, abs_tol=0.0)
        ):
            out.append(f"{path}: {want!r} != {got!r}")
    elif isinstance(want, dict):
        if not isinstance(got, dict) or set(want) != set(got):
            out.append(f"{path}: keys {sorted(want)} != {sorted(got) if isinstance(got, dict) else got!r}")
        else:
            for k in want:
                _differences(want[k], got[k], f"{path}.{k}" if path else k, out, rel)
    elif isinstance(want, list):
        if not isinstance(got, list) or len(want) != len(got):
            out.append(f"{path}: length {len(want)} != {len(got) if isinstance(got, list) else got!r}")
        else:
            for i, (a, b) in enumerate(zip(want, got, strict=True)):
                _differences(a, b, f"{path}[{i}]", out, rel)
    elif want != got or type(want) is not type(got):
        out.append(f"{path}: {want!r} != {got!r}")
    return out


@pytest.mark.parametrize("variant", VARIANTS)
def test_built_vehicle_equals_the_golden_copy(variant):
    want = json.loads((GOLDEN / f"vehicle_{variant}.json").read_text())
    diffs = _differences(want, _spec_tree(variant))
    assert not diffs, f"{len(diffs)} differences, first ones:\n" + "\n".join(diffs[:20])


def test_the_comparison_sees_a_changed_number():
    want = json.loads((GOLDEN / "vehicle_as_published.json").read_text())
    got = _spec_tree("as_published")
    got["track"]["element_mass"]["data"][7] *= 1 + 1e-9
    got["rollers"][2]["contact"] = "road_wheel"
    diffs = _differences(want, got)
    assert len(diffs) == 2
    assert any(d.startswith("track.element_mass.data[7]:") for d in diffs)
    assert any(d.startswith("rollers[2].contact: 'idler' != 'road_wheel'") for d in diffs)


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/spec/test_vehicle_golden.py --write  (rewrites the golden copies)")
    GOLDEN.mkdir(exist_ok=True)
    for v in VARIANTS:
        (GOLDEN / f"vehicle_{v}.json").write_text(json.dumps(_spec_tree(v), indent=1, sort_keys=True) + "\n")
