"""Measurement readers and preprocessing: raw recordings -> tidy tables in the project's columns.

Readers return :class:`~bunker.data.recording.Recording` objects (a table with ``t`` on the source clock
plus a :class:`~bunker.data.recording.SourceInfo`); :func:`~bunker.data.preprocess.preprocess` aligns,
merges and resamples them into ``measured.csv`` (call it as ``bunker.data.preprocess.preprocess``; the
package does not re-export it, so that ``bunker.data.preprocess`` stays the module). Nothing here knows
the simulator.

The names below are imported when first used (PEP 562): ``import bunker.data.bag_out`` or
``bunker.data.recording`` does not load every reader (rosbags, scipy, the preprocessing) with it.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "BagContents": "rosbag",
    "BagOptions": "rosbag",
    "DetectedSource": "detect",
    "Gap": "recording",
    "ManifestEntry": "manifest",
    "PreprocessOptions": "preprocess",
    "Recording": "recording",
    "SourceInfo": "recording",
    "bag_topics": "rosbag",
    "detect_source": "detect",
    "load_measurement_manifest": "manifest",
    "load_options": "preprocess",
    "read_bag": "rosbag",
    "read_bag_topic": "rosbag",
    "read_imu_csv": "imu_csv",
    "read_nmea": "nmea",
    "read_source": "preprocess",
    "read_vicon_csv": "vicon_csv",
    "verify_manifest_entry": "manifest",
}
"""Each public name and the submodule of :mod:`bunker.data` that defines it."""

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    """The public name ``name`` from its submodule, or the submodule ``bunker.data.<name>``."""
    module = _EXPORTS.get(name)
    if module is not None:
        value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
        globals()[name] = value
        return value
    try:
        return importlib.import_module(f"{__name__}.{name}")
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})
