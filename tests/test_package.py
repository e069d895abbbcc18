"""The installed package: the ``uamdac`` console script, its version and shell completion."""

from __future__ import annotations

import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from conftest import ROOT

import uamdac

SCRIPT = Path(sys.executable).with_name("uamdac")


def pyproject_version() -> str:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]


def test_the_package_version_is_the_one_in_pyproject():
    assert uamdac.__version__ == pyproject_version()


@pytest.mark.skipif(not SCRIPT.exists(), reason="the uamdac console script is not installed")
@pytest.mark.parametrize("flag", ["--version", "-V"])
def test_version_flag_prints_uamdac_version_not_hydras(tmp_path, flag):
    proc = subprocess.run([SCRIPT, flag], cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"uamdac {pyproject_version()}"
    assert not any(tmp_path.iterdir())  # no outputs/ folder for a version query


@pytest.mark.skipif(not SCRIPT.exists(), reason="the uamdac console script is not installed")
def test_shell_completion_completes_keys_and_groups_of_the_console_script(tmp_path):
    env = {**os.environ, "COMP_LINE": "uamdac corridor.la", "COMP_POINT": "18"}
    proc = subprocess.run(
        [SCRIPT, "-sc", "query=bash"], cwd=tmp_path, env=env, capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["corridor.lanes="]
    install = subprocess.run(
        [SCRIPT, "-sc", "install=bash"], cwd=tmp_path, capture_output=True, text=True
    )
    assert install.returncode == 0, install.stderr
    assert "complete -o nospace -o default -F hydra_bash_completion uamdac" in install.stdout
