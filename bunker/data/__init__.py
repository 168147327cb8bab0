"""Measurement readers and preprocessing: raw recordings -> tidy tables in the project's columns.

Readers return :class:`~bunker.data.recording.Recording` objects (a table with ``t`` on the source clock
plus a :class:`~bunker.data.recording.SourceInfo`); :func:`~bunker.data.preprocess.preprocess` aligns,
merges and resamples them into ``measured.csv`` (call it as ``bunker.data.preprocess.preprocess``; the
package does not re-export it, so that ``bunker.data.preprocess`` stays the module). Nothing here knows
the simulator.
"""

from bunker.data.detect import DetectedSource, detect_source
from bunker.data.imu_csv import read_imu_csv
from bunker.data.manifest import ManifestEntry, load_measurement_manifest, verify_manifest_entry
from bunker.data.nmea import read_nmea
from bunker.data.preprocess import PreprocessOptions, load_options, read_source
from bunker.data.recording import Gap, Recording, SourceInfo
from bunker.data.rosbag import BagContents, BagOptions, bag_topics, read_bag, read_bag_topic
from bunker.data.vicon_csv import read_vicon_csv

__all__ = [
    "BagContents",
    "BagOptions",
    "DetectedSource",
    "Gap",
    "ManifestEntry",
    "PreprocessOptions",
    "Recording",
    "SourceInfo",
    "bag_topics",
    "detect_source",
    "load_measurement_manifest",
    "load_options",
    "read_bag",
    "read_bag_topic",
    "read_imu_csv",
    "read_nmea",
    "read_source",
    "read_vicon_csv",
    "verify_manifest_entry",
]
