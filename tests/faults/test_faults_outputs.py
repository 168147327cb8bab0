"""Issue 11 items 9-13 and 21: outputs are a whole set, checked before the solve, with ordinary permissions.

A run's output set is committed as one change (:mod:`bunker.atomic`): a file of the old set that cannot
be replaced (``chattr +i``, or a rename that fails) leaves the whole old set as it was; a run without
``--scene`` removes the old ``scene.npz``; output-path problems are found before the solve and name the
user's path; every command writes ``0666 & ~umask``; Ctrl-C exits 130 without a traceback.
"""

from __future__ import annotations

import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bunker import atomic
from bunker.atomic import atomic_dir, atomic_files, check_output_dir
from bunker.cli import main
from bunker.sim.output import write_result
from bunker.sim.run import Result

REPO = Path(__file__).resolve().parents[2]


def _old_run(out: Path) -> dict[str, bytes]:
    """An earlier run's output set in ``out``: signals, run.json and a scene."""
    out.mkdir(parents=True, exist_ok=True)
    files = {"signals.csv": b"t,x\n0,1\n", "run.json": b'{"old": true}\n', "scene.npz": b"old scene"}
    for name, data in files.items():
        (out / name).write_bytes(data)
    return files


def _result(scene: bool = False) -> Result:
    sig = pd.DataFrame({"t": [0.0, 0.1], "x": [2.0, 3.0]})
    sc = None
    if scene:
        arr = np.zeros((2, 3))
        sc = {"t": np.array([0.0, 0.1]), "chassis_pos": arr, "chassis_quat_xyzw": np.zeros((2, 4))}
        for k in ("elements_pos", "elements_quat_xyzw", "rollers_pos", "rollers_quat_xyzw"):
            sc[k] = {"left": arr, "right": arr}
    return Result(signals=sig, info={"new": True}, scene=sc)


def _contents(out: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(out.iterdir())}


def _no_temporaries(parent: Path) -> None:
    left = [p.name for p in parent.rglob(".*")]
    assert left == [], f"temporary files or directories left: {left}"


def _chattr(path: Path, flag: str) -> bool:
    if shutil.which("chattr") is None:
        return False
    return subprocess.run(["chattr", flag, str(path)], capture_output=True).returncode == 0


# ----------------------------------------------------------------------------- item 10: whole-run sets


def test_unreplaceable_file_leaves_the_old_run_intact(tmp_path):
    """signals.csv made immutable: the run fails naming it, and run.json (renamed first) is the old one."""
    out = tmp_path / "run"
    old = _old_run(out)
    if not _chattr(out / "signals.csv", "+i"):
        pytest.skip("chattr +i not available here (needs CAP_LINUX_IMMUTABLE)")
    try:
        with pytest.raises(PermissionError) as exc:
            write_result(_result(), out)
    finally:
        _chattr(out / "signals.csv", "-i")
    assert str(out / "signals.csv") in str(exc.value) and ".tmp" not in str(exc.value)
    assert _contents(out) == old
    _no_temporaries(tmp_path)


def test_failed_rename_midway_puts_the_replaced_files_back(tmp_path, monkeypatch):
    """The rollback itself: run.json is replaced, signals.csv's rename then fails; run.json is restored."""
    out = tmp_path / "run"
    old = _old_run(out)
    real = os.replace
    done = []

    def flaky(src, dst):
        if Path(dst).name == "signals.csv" and Path(dst).parent == out:
            raise OSError(28, "No space left on device")
        done.append(Path(dst).name)
        return real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", flaky)
    with pytest.raises(OSError, match=r"run/signals.csv: cannot be replaced \(No space left on device\)"):
        write_result(_result(scene=True), out)
    assert "run.json" in done  # it had been replaced before the failure ...
    assert _contents(out) == old  # ... and is the old one again
    _no_temporaries(tmp_path)


def test_a_directory_in_the_way_changes_nothing(tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "run.json").write_text("old")
    (out / "signals.csv").mkdir()
    with pytest.raises(IsADirectoryError, match=r"run/signals.csv"):
        write_result(_result(), out)
    assert (out / "run.json").read_text() == "old"
    _no_temporaries(tmp_path)


def test_step_outputs_in_several_files_are_one_set(tmp_path):
    """atomic_files (a table and its figure, the summary's four files): a failure keeps every old file."""
    table, fig = tmp_path / "metrics" / "t.csv", tmp_path / "figs" / "t.png"
    for p in (table, fig):
        p.parent.mkdir()
        p.write_text("old")
    with pytest.raises(RuntimeError, match="plot failed"), atomic_files(table, fig) as (t_csv, t_png):
        t_csv.write_text("new")
        raise RuntimeError("plot failed")
    assert table.read_text() == "old" and fig.read_text() == "old"
    with atomic_files(table, fig) as (t_csv, t_png):
        assert t_png.suffix == ".png"
        t_csv.write_text("new table")
        t_png.write_text("new figure")
    assert table.read_text() == "new table" and fig.read_text() == "new figure"
    _no_temporaries(tmp_path)


def test_compare_variants_failing_figure_keeps_the_old_table(tmp_path, monkeypatch):
    from bunker import steps
    from bunker.viz import figures

    sig = tmp_path / "s.csv"
    pd.DataFrame({"t": np.arange(0, 1, 0.02), "yaw": np.linspace(0, 1, 50)}).to_csv(sig, index=False)
    table, png = tmp_path / "variant_tic.csv", tmp_path / "variant_tic.png"
    table.write_text("old table")

    def broken(*args, **kwargs):
        raise RuntimeError("matplotlib failed")

    monkeypatch.setattr(figures, "plot_metrics_table", broken)
    runs = [("fig15", "a", sig), ("fig15", "b", sig)]
    with pytest.raises(RuntimeError, match="matplotlib failed"):
        steps.compare_variants(runs, "a", table, png, signals=["yaw"])
    assert table.read_text() == "old table" and not png.exists()


# --------------------------------------------------------------------------------- item 11: stale scene


def test_run_without_scene_removes_the_old_scene_and_keeps_other_files(tmp_path):
    out = tmp_path / "run"
    _old_run(out)
    (out / "scores.csv").write_text("scores of another step")
    write_result(_result(scene=False), out)
    assert sorted(p.name for p in out.iterdir()) == ["run.json", "scores.csv", "signals.csv"]
    assert (out / "scores.csv").read_text() == "scores of another step"
    write_result(_result(scene=True), out)
    assert (out / "scene.npz").is_file()


def test_rig_output_set_owns_its_files(tmp_path):
    from bunker.sim.output import rig_files

    assert rig_files("drawbar") == ("summary.json", "series.csv", "slips.csv", "drawbar.png")
    assert rig_files("turning") == ("summary.json", "series.csv", "turning.png")
    out = tmp_path / "rig"
    out.mkdir()
    (out / "elements.csv").write_text("old table")  # a sinkage rig's table, not a drawbar's
    with atomic_dir(out, owns=rig_files("sinkage")) as tmp:
        (tmp / "summary.json").write_text("{}")
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


# ------------------------------------------------------------------------- item 12: output path problems


def _timed_main(argv: list[str]) -> tuple[int, float]:
    t0 = time.perf_counter()
    rc = main(argv)
    return rc, time.perf_counter() - t0


@pytest.mark.parametrize("model", ["full", "reduced"])
def test_out_is_a_file_is_found_before_the_solve(tmp_path, capsys, model):
    target = tmp_path / "results.txt"
    target.write_text("not a directory")
    rc, wall = _timed_main(["simulate", "fig21", "--model", model, "--out", str(target), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert f"error: output directory {target} is a file, not a directory" in err and ".tmp" not in err
    assert wall < 20.0  # no solve (fig21 is 12 s of simulated time)
    assert target.read_text() == "not a directory"


def test_out_below_a_file_and_a_directory_in_the_way(tmp_path, capsys):
    (tmp_path / "f").write_text("x")
    assert main(["simulate", "fig21", "--out", str(tmp_path / "f" / "run"), "--quiet"]) == 2
    assert f"cannot be created: {tmp_path / 'f'} is a file" in capsys.readouterr().err
    (tmp_path / "run" / "signals.csv").mkdir(parents=True)
    assert main(["simulate", "fig21", "--out", str(tmp_path / "run"), "--quiet"]) == 2
    assert "a directory is in the way of the output file signals.csv" in capsys.readouterr().err
    assert main(["preprocess", "--source", "x.csv", "--out", str(tmp_path / "f")]) == 2
    assert f"--out {tmp_path / 'f'} is a file" in capsys.readouterr().err


def test_rig_out_is_a_file_is_found_before_the_solve(tmp_path, capsys):
    target = tmp_path / "rig.txt"
    target.write_text("x")
    rc, wall = _timed_main(["rig", "sinkage", "--out", str(target), "--quiet"])
    assert rc == 2 and wall < 20.0
    assert f"bunker rig sinkage: error: --out {target} is a file, not a directory" in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_unwritable_out_is_found_before_the_solve(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        with pytest.raises(PermissionError, match=r"no write permission in .*ro"):
            check_output_dir(ro / "run")
        assert main(["simulate", "fig21", "--out", str(ro / "run"), "--quiet"]) == 2
    finally:
        ro.chmod(0o755)


def test_writer_errors_name_the_target_not_the_temporary(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(OSError) as exc, atomic_dir(out) as tmp:
        open(tmp / "missing" / "signals.csv", "w")  # noqa: SIM115 (a writer that fails inside the set)
    assert str(out / "missing" / "signals.csv") in str(exc.value) and ".tmp" not in str(exc.value)
    assert not out.exists()
    _no_temporaries(tmp_path)


# ---------------------------------------------------------------------------------- item 13: permissions


@pytest.fixture
def umask_022():
    old = os.umask(0o022)
    yield
    os.umask(old)


def _mode(p: Path) -> int:
    return stat.S_IMODE(p.stat().st_mode)


def test_fetch_data_and_inputs_json_honour_the_umask(tmp_path, data_dir, umask_022):
    from bunker import steps

    assert main(["fetch-data", "--dest", str(tmp_path / "pub"), "--source-dir", str(data_dir)]) == 0
    files = sorted((tmp_path / "pub").iterdir())
    assert files and {_mode(f) for f in files} == {0o644} and _mode(tmp_path / "pub") == 0o755
    steps.provide_published(tmp_path / "res", source_dir=data_dir, download=False)
    assert {_mode(f) for f in (tmp_path / "res").iterdir()} == {0o644}
    os.umask(0o077)
    steps.provide_published(tmp_path / "private", source_dir=data_dir, download=False)
    assert {_mode(f) for f in (tmp_path / "private").iterdir()} == {0o600}


def test_preprocess_outputs_honour_the_umask(tmp_path, umask_022, vicon_csv):
    src = vicon_csv(tmp_path / "v.csv", duration=3.0, rate=100)
    assert main(["preprocess", "--source", str(src), "--out", str(tmp_path / "m")]) == 0
    assert {p.name: _mode(p) for p in (tmp_path / "m").iterdir()} == {
        "measured.csv": 0o644,
        "preprocess.json": 0o644,
    }


def test_run_outputs_honour_the_umask(tmp_path, umask_022):
    write_result(_result(scene=True), tmp_path / "run")
    assert {_mode(p) for p in (tmp_path / "run").iterdir()} == {0o644}


# ------------------------------------------------------------------------ item 21: a failed fetch-data


def test_failed_fetch_leaves_no_directory(tmp_path, data_dir, capsys):
    mirror = tmp_path / "mirror"
    mirror.mkdir()
    for f in data_dir.iterdir():
        if f.name != "chassis.stl":  # the last file of the manifest is missing
            (mirror / f.name).write_bytes(f.read_bytes())
    dest = tmp_path / "raw_data" / "published"
    assert main(["fetch-data", "--dest", str(dest), "--source-dir", str(mirror)]) == 2
    assert "chassis.stl: published file not found in the source directory" in capsys.readouterr().err
    assert not (tmp_path / "raw_data").exists()  # neither the directory nor its parent is left behind
    # an existing directory keeps its good files and gets none of the new ones
    dest.mkdir(parents=True)
    (dest / "Fig_15_speeds.mat").write_bytes((data_dir / "Fig_15_speeds.mat").read_bytes())
    assert main(["fetch-data", "--dest", str(dest), "--source-dir", str(mirror)]) == 2
    assert sorted(p.name for p in dest.iterdir()) == ["Fig_15_speeds.mat"]
    _no_temporaries(tmp_path / "raw_data")


# ------------------------------------------------------------------------------------ item 9: Ctrl-C


def test_ctrl_c_during_a_solve_exits_130_quietly_with_the_old_results(tmp_path):
    out = tmp_path / "run"
    old = _old_run(out)
    env = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    cmd = [sys.executable, "-m", "bunker.cli", "simulate", "fig21", "--stop-time", "5", "--out", str(out)]
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        # a background job of a shell without job control starts with SIGINT ignored (POSIX), and
        # Python then installs no KeyboardInterrupt handler: give the command the terminal's default
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    try:
        lines = []
        deadline = time.monotonic() + 400
        while time.monotonic() < deadline:  # the first progress line: the solve is running
            line = proc.stderr.readline()
            if not line:
                break
            lines.append(line)
            if " t = " in line:
                break
        assert any(" t = " in ln for ln in lines), f"no progress line: {lines}"
        proc.send_signal(signal.SIGINT)
        stdout, rest = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, rest
    assert "Traceback" not in rest and "KeyboardInterrupt" not in rest
    assert rest.strip().splitlines()[-1] == "bunker simulate: interrupted; earlier results are untouched"
    assert _contents(out) == old
    _no_temporaries(tmp_path)
