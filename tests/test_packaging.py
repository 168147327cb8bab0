"""Packaging: every package and parameter file goes into the wheel; an installed wheel runs from anywhere."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SETUPTOOLS = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]


def _package_data_files(package: str) -> set[str]:
    """Files under the package's source directory that its package-data globs select."""
    src = REPO / SETUPTOOLS["package-dir"][package]
    return {
        p.relative_to(src).as_posix()
        for pattern in SETUPTOOLS["package-data"][package]
        for p in src.glob(pattern)
        if p.is_file()
    }


def test_every_package_of_bunker_is_listed():
    found = sorted(".".join(p.parent.relative_to(REPO).parts) for p in (REPO / "bunker").rglob("__init__.py"))
    listed = [p for p in SETUPTOOLS["packages"] if p not in SETUPTOOLS["package-dir"]]
    assert sorted(listed) == found, "add the new package to [tool.setuptools] packages in pyproject.toml"


def test_every_parameter_file_is_package_data():
    params = REPO / "params"
    every = {
        p.relative_to(params).as_posix()
        for p in params.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"
    }
    assert _package_data_files("bunker.params") == every
    assert _package_data_files("bunker.raw_data") == {"manifest.yaml", "README.md"}


def _run(cmd: list[str], cwd: Path, env: dict, timeout: float = 900) -> subprocess.CompletedProcess:
    out = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout, check=False)
    assert out.returncode == 0, f"{' '.join(cmd)} failed:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
    return out


@pytest.mark.slow
def test_a_built_wheel_runs_from_an_empty_directory(tmp_path):
    """Build the wheel, install it (no deps: they come from this interpreter) and run it elsewhere."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "BUNKER_PARAMS_DIR")}
    whl_dir = tmp_path / "whl"
    _run(
        [sys.executable, "-m", "pip", "wheel", str(REPO), "--no-deps", "-q", "-w", str(whl_dir)],
        tmp_path,
        env,
    )
    (wheel,) = whl_dir.glob("bunker-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {"bunker/params/experiments/fig15.yaml", "bunker/params/terrain/hill.csv"} <= names
    assert "bunker/raw_data/manifest.yaml" in names and not any("published/" in n for n in names)
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], tmp_path, env)
    py, bunker = venv / "bin" / "python", venv / "bin" / "bunker"
    _run([str(py), "-m", "pip", "install", "--no-deps", "-q", str(wheel)], tmp_path, env)
    work = tmp_path / "empty"
    work.mkdir()
    probe = (
        "import json, bunker, bunker.published as pub, bunker.spec as s, bunker.version as v;"
        "print(json.dumps([bunker.__file__, str(s.packaged_params_dir()), str(pub.MANIFEST),"
        " s.list_experiments(), v.provenance()]))"
    )
    where, pdir, manifest, exps, prov = json.loads(_run([str(py), "-c", probe], work, env).stdout)
    site = str(venv / "lib")
    assert where.startswith(site) and pdir.startswith(site) and manifest.startswith(site)
    assert exps == ["fig15", "fig16", "fig18", "fig20", "fig21"]
    assert prov["commit"] is None and prov["dirty"] is None
    described = json.loads(_run([str(bunker), "describe"], work, env).stdout)
    assert described["variant"] == "as_published" and described["track_elements_per_side"] == 80
    # a user experiment in a user parameter directory, run with the reduced model by the CLI
    user = work / "mine"
    (user / "experiments").mkdir(parents=True)
    exp = (REPO / "params" / "experiments" / "fig20.yaml").read_text()
    (user / "experiments" / "my_run.yaml").write_text(exp.replace("name: fig20", "name: my_run"))
    uenv = {**env, "BUNKER_PARAMS_DIR": str(user)}
    cmd = [str(bunker), "simulate", "my_run", "--model", "reduced", "--stop-time", "1", "--out", "out"]
    _run([*cmd, "--set", "reduced.belt_path=layout"], work, uenv)
    info = json.loads((work / "out" / "run.json").read_text())
    assert info["versions"]["bunker_commit"] is None
    assert (work / "out" / "signals.csv").is_file()
