"""Session fixtures: synthetic recordings in the real formats (see synth_recordings.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from synth_recordings import (
    Truth,
    make_truth,
    write_imu_csv,
    write_nmea,
    write_ros1_bag,
    write_ros2_bag,
    write_vicon_csv,
)


@pytest.fixture(scope="session")
def truth() -> Truth:
    return make_truth()


@pytest.fixture(scope="session")
def ros2_sqlite_bag(tmp_path_factory, truth) -> Path:
    return write_ros2_bag(
        tmp_path_factory.mktemp("bags") / "run_sqlite", truth, np.random.default_rng(1), "sqlite3"
    )


@pytest.fixture(scope="session")
def ros2_mcap_bag(tmp_path_factory, truth) -> Path:
    return write_ros2_bag(
        tmp_path_factory.mktemp("bags") / "run_mcap", truth, np.random.default_rng(2), "mcap"
    )


@pytest.fixture(scope="session")
def ros1_bag(tmp_path_factory, truth) -> Path:
    return write_ros1_bag(tmp_path_factory.mktemp("bags") / "run.bag", truth, np.random.default_rng(3))


@pytest.fixture(scope="session")
def vicon_csv(tmp_path_factory, truth) -> Path:
    return write_vicon_csv(tmp_path_factory.mktemp("vicon") / "vicon.csv", truth, np.random.default_rng(4))


@pytest.fixture(scope="session")
def nmea_log(tmp_path_factory, truth) -> Path:
    return write_nmea(tmp_path_factory.mktemp("gnss") / "rover.nmea", truth, np.random.default_rng(5))


@pytest.fixture(scope="session")
def imu_csv(tmp_path_factory, truth) -> Path:
    return write_imu_csv(tmp_path_factory.mktemp("imu") / "imu.csv", truth, np.random.default_rng(6))
