"""Issue 11 item 1: a recorded sprocket-speed input must cover the simulated window."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io

from bunker.sim.inputs import InputError, read_recorded_speeds, select_input
from bunker.spec import load_setup


@pytest.fixture(scope="module")
def fig20():
    """fig20: recorded input Fig_20_speeds.mat, stop time 37.5 s."""
    return load_setup("fig20").experiment


def _write_mat(directory, name, t, speed=5.0):
    t = np.asarray(t, float)
    v = np.where(t > 0.5, speed, 0.0)
    scipy.io.savemat(directory / name, {"t": t[:, None], "speed0": v[:, None], "speed1": v[:, None]})
    return directory / name


def test_short_recording_is_an_error_naming_file_and_span(fig20, tmp_path):
    _write_mat(tmp_path, fig20.recorded_file, np.arange(0.0, 2.0 + 1e-9, 0.02))
    with pytest.raises(InputError) as exc:
        select_input(fig20, tmp_path)
    msg = str(exc.value)
    assert str(tmp_path / "Fig_20_speeds.mat") in msg
    assert "covers t = 0 .. 2 s" in msg and "0 .. 37.5 s" in msg and "allow_short_input" in msg


def test_short_recording_held_on_request_and_said_so(fig20, tmp_path):
    _write_mat(tmp_path, fig20.recorded_file, np.arange(0.0, 2.0 + 1e-9, 0.02))
    sin = select_input(fig20, tmp_path, allow_short_input=True)
    assert sin.source == "recorded"
    assert sin.description == (
        "Fig_20_speeds.mat, t = 0 .. 2 s (101 samples), "
        "held at its last value from 2 s to the stop time 37.5 s"
    )
    assert sin.at(30.0) == (5.0, 5.0)


def test_time_axis_in_milliseconds_is_an_error(fig20, tmp_path):
    _write_mat(tmp_path, fig20.recorded_file, np.arange(0.0, 40000.0, 20.0))  # covers 40 s if read as s
    with pytest.raises(InputError, match=r"Fig_20_speeds.mat: variable 't': .*median step 20 s.*in ms"):
        select_input(fig20, tmp_path)


def test_time_axis_offset_is_an_error(fig20, tmp_path):
    _write_mat(tmp_path, fig20.recorded_file, np.arange(100.0, 140.0, 0.02))
    with pytest.raises(
        InputError, match=r"Fig_20_speeds.mat: variable 't': recording covers t = 100 \.\. .*offset"
    ):
        select_input(fig20, tmp_path)


def test_coverage_tolerance_is_one_sample_step(fig20, tmp_path):
    """The end may fall short of the stop time by up to one median sample interval (20 ms here)."""
    _write_mat(tmp_path, fig20.recorded_file, np.arange(0.0, 37.485, 0.02))  # ends at 37.48 s
    assert select_input(fig20, tmp_path).t[-1] == pytest.approx(37.48)
    _write_mat(tmp_path, fig20.recorded_file, np.arange(0.0, 37.45, 0.02))  # ends at 37.44 s
    with pytest.raises(InputError, match="shorter than the simulated window"):
        select_input(fig20, tmp_path)


def test_t_end_overrides_the_experiment_stop_time(fig20, tmp_path):
    _write_mat(tmp_path, fig20.recorded_file, np.arange(0.0, 10.0 + 1e-9, 0.02))
    assert select_input(fig20, tmp_path, t_end=10.0).t[-1] == pytest.approx(10.0)
    with pytest.raises(InputError, match=r"0 \.\. 12 s"):
        select_input(fig20, tmp_path, t_end=12.0)


def test_commanded_inputs_are_not_checked(fig20, tmp_path):
    assert select_input(fig20, tmp_path).source == "commanded"  # no file: the commanded profile


@pytest.mark.parametrize("name", ["fig15", "fig16", "fig18", "fig20"])
def test_published_inputs_cover_their_full_runs(name, data_dir):
    exp = load_setup(name).experiment
    sin = select_input(exp, data_dir, "recorded")
    assert sin.t[0] == 0.0 and sin.t[-1] >= exp.stop_time
    assert sin.description.startswith(f"{exp.recorded_file}, t = 0 .. ")
    assert "held" not in sin.description


def test_published_input_too_short_for_a_longer_run(data_dir):
    exp = load_setup("fig15").experiment
    with pytest.raises(InputError, match=r"Fig_15_speeds.mat: recording covers t = 0 \.\. 39\.977 s"):
        select_input(exp, data_dir, t_end=60.0)


def test_check_recorded_coverage_direct(data_dir):
    from bunker.sim.inputs import check_recorded_coverage

    sin = read_recorded_speeds(data_dir / "Fig_18_speeds.mat")
    out = check_recorded_coverage(sin, 50.0, allow_short_input=True)
    assert "held at its last value from 38.9776 s to the stop time 50 s" in out.description
    assert np.array_equal(out.t, sin.t) and np.array_equal(out.right, sin.right)


def test_both_runners_check_their_stop_time(tmp_path):
    """run()/prepare() and run_reduced() pass their stop time: a short file fails before simulating.

    The file has a name of its own: under the published name it would fail its checksum first.
    """
    from bunker.reduced import run_reduced
    from bunker.sim.run import prepare

    setup = load_setup("fig20", overrides=["experiment.inputs.recorded.file=short_20.mat"])
    _write_mat(tmp_path, "short_20.mat", np.arange(0.0, 5.0 + 1e-9, 0.02))
    with pytest.raises(InputError, match=r"covers t = 0 \.\. 5 s.*0 \.\. 6 s"):
        prepare(setup, tmp_path, stop_time=6.0)
    with pytest.raises(InputError, match=r"covers t = 0 \.\. 5 s.*0 \.\. 6 s"):
        run_reduced(setup, data_dir=tmp_path, stop_time=6.0)
