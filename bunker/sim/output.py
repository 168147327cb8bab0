"""Write a run's outputs atomically: nothing already computed is overwritten by a failed run."""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from bunker.sim.run import Result


def write_result(result: Result, out_dir: Path) -> Path:
    """Write ``signals.csv`` and ``run.json`` into ``out_dir`` (replaced only once both are complete).

    Files are written into a temporary directory beside ``out_dir`` and moved into place at the end;
    other files already in ``out_dir`` are kept.
    """
    out_dir = Path(out_dir)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    try:
        result.signals.to_csv(tmp / "signals.csv", index=False, float_format="%.9g")
        (tmp / "run.json").write_text(json.dumps(result.info, indent=2, sort_keys=True) + "\n")
        if result.scene is not None:
            import numpy as np

            flat = {
                "t": result.scene["t"],
                "chassis_pos": result.scene["chassis_pos"],
                "chassis_quat_xyzw": result.scene["chassis_quat_xyzw"],
            }
            for key in ("elements_pos", "elements_quat_xyzw", "rollers_pos", "rollers_quat_xyzw"):
                for side, arr in result.scene[key].items():
                    flat[f"{key}__{side}"] = arr
            np.savez_compressed(tmp / "scene.npz", **flat)
        out_dir.mkdir(parents=True, exist_ok=True)
        for f in sorted(tmp.iterdir()):
            os.replace(f, out_dir / f.name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out_dir
