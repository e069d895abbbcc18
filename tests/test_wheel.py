"""The built wheel runs anywhere: installed into a fresh virtual environment, ``uamdac`` runs
the default day and a sweep from an empty folder (the configs and sweeps ship as package
data), ``--version`` and ``python -m uamdac.report --help`` answer, and provenance says the
code is not a git checkout.

The wheel is installed without its dependencies, which the fresh environment takes from this
one's site-packages (a path line in a ``.pth`` file: that folder's own ``.pth`` files, this
checkout's editable install among them, are not run, so ``uamdac`` and its Hydra plugin can come
from the wheel alone). That the dependencies pyproject.toml declares install and resolve is
what ``make install`` (CI's first step) does from the same list; installing them again here
took 48 s of this test's 82 s."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
import tomllib
from pathlib import Path

import pytest
from conftest import ROOT


def run(*args, cwd, timeout=600):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    proc = subprocess.run([str(a) for a in args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)  # fmt: skip
    assert proc.returncode == 0, f"{args}: {proc.stderr[-2000:]}"
    return proc


@pytest.mark.slow
def test_the_wheel_installs_and_runs_from_an_empty_folder(tmp_path):
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    run(sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", tmp_path / "dist", ROOT,
        cwd=tmp_path)  # fmt: skip
    (wheel,) = (tmp_path / "dist").glob("uamdac-*.whl")
    env = tmp_path / "env"
    run(sys.executable, "-m", "venv", "--without-pip", env, cwd=tmp_path)
    python = env / "bin" / "python"
    run(sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "-q", wheel,
        cwd=tmp_path)  # fmt: skip
    site = run(python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])",
               cwd=tmp_path).stdout.strip()  # fmt: skip
    ours = dict.fromkeys(sysconfig.get_paths()[k] for k in ("purelib", "platlib"))
    (Path(site) / "uamdac-test-dependencies.pth").write_text("".join(f"{p}\n" for p in ours))
    work = tmp_path / "empty"
    work.mkdir()
    uamdac = env / "bin" / "uamdac"
    where = "import uamdac, hydra_plugins.uamdac_sweeper as s; print(uamdac.__file__, s.__file__)"
    for path in run(python, "-c", where, cwd=work).stdout.split():
        assert Path(path).is_relative_to(env), path  # the wheel's, never this checkout's

    assert run(uamdac, "--version", cwd=work).stdout.strip() == f"uamdac {version}"
    assert "usage: python -m uamdac.report" in run(env / "bin" / "python", "-m", "uamdac.report",
                                                   "--help", cwd=work).stdout  # fmt: skip
    help_text = run(uamdac, "--help", cwd=work).stdout
    sweeps = ", ".join(sorted(p.stem for p in (ROOT / "uamdac" / "sweeps").glob("*.yaml")))
    assert f"sweep: {sweeps}" in help_text  # the declared sweeps ship as package data

    run(uamdac, "evaluate.figures=false", cwd=work)
    (folder,) = (work / "outputs" / "runs").glob("*/*")
    assert (folder / "metrics.parquet").is_file() and (folder / "passengers.parquet").is_file()
    info = json.loads((folder / "provenance.json").read_text())
    assert info["uamdac"] == version and info["git_commit"] == "unknown"

    proc = run(uamdac, "-m", "corridor.lanes=2,4", "demand.pc=0.2,0.3", cwd=work)
    assert "sweep: 4 runs (4 ok" in proc.stdout
    (sweep,) = (work / "outputs" / "multirun").glob("*/*")
    assert (sweep / "results.parquet").is_file() and (sweep / "provenance.json").is_file()
    assert not (work / "conf").exists() and not (work / "sweeps").exists()
