"""bunker.cli: one module per command; BunkerError and OSError end a command with a message and status 2."""

from __future__ import annotations

import subprocess
import sys

import pytest

from bunker import cli
from bunker.errors import ArgumentError, BunkerError, ConfigError, DataError, data_errors
from bunker.sim.inputs import InputError
from bunker.sim.rigs import RigError
from bunker.sim.run import SimulationError
from bunker.spec import SpecError


def test_every_project_error_is_a_bunker_error_and_keeps_its_builtin_base():
    for cls, base in (
        (SpecError, ValueError),
        (InputError, ValueError),
        (RigError, ValueError),
        (ConfigError, ValueError),
        (ArgumentError, ValueError),
        (DataError, ValueError),
        (SimulationError, RuntimeError),
    ):
        assert issubclass(cls, BunkerError) and issubclass(cls, base), cls


def test_data_errors_wraps_the_readers_builtin_errors():
    with pytest.raises(DataError, match="^bad.csv: no time column$"), data_errors():
        raise ValueError("bad.csv: no time column")
    with pytest.raises(DataError, match="^imu_source = 'x' matches no imu stream$"), data_errors():
        raise KeyError("imu_source = 'x' matches no imu stream")
    with pytest.raises(SpecError), data_errors():  # already a project error: as it is
        raise SpecError("params/x.yaml: bad")
    with pytest.raises(TypeError), data_errors():  # a bug is not a data error
        raise TypeError("unsupported operand")


@pytest.mark.parametrize(
    ("exc", "message"),
    [
        (SimulationError("solver failed at t = 1 s"), "solver failed"),
        (PermissionError("out: denied"), "denied"),
    ],
)
def test_main_reports_project_and_file_errors(monkeypatch, capsys, exc, message):
    def fail(args):
        raise exc

    monkeypatch.setattr(cli.simulate, "run", fail)
    assert cli.main(["simulate", "fig15", "--out", "x"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bunker simulate: error: ") and message in err and err.count("\n") == 1


def test_main_lets_a_bug_show_its_traceback(monkeypatch):
    def fail(args):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(cli.describe, "run", fail)
    with pytest.raises(ZeroDivisionError):
        cli.main(["describe"])


def test_rig_errors_name_the_rig(capsys):
    assert cli.main(["rig", "sinkage", "--set", "nosection.key=1", "--out", "x"]) == 2
    assert capsys.readouterr().err.startswith("bunker rig sinkage: error: --set 'nosection.key=1'")


def test_every_command_has_a_module_and_the_old_entry_points_work():
    assert set(cli.COMMANDS) == {
        "simulate",
        "describe",
        "fetch-data",
        "preprocess",
        "rig",
        "init",
        "calibrate",
        "twin",
    }
    for args in (
        ["-m", "bunker.cli", "rig", "--help"],
        ["-m", "bunker.rigs_cli", "rig", "turning", "--help"],
    ):
        p = subprocess.run([sys.executable, *args], capture_output=True, text=True, check=False)
        assert p.returncode == 0 and "usage: bunker rig" in p.stdout, p.stderr
