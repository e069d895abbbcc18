"""The sweep's workers started early (uamdac.sweep.warm): the arguments joblib is asked for are
the launcher's own, so the launcher gets those workers; a command line that may not use them
starts none; workers nobody used are ended, never left behind."""

from __future__ import annotations

import glob
import os
import subprocess
import sys
import uuid

import pytest
from conftest import CONF, ROOT
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from uamdac.__main__ import HYDRA_FLAGS
from uamdac.sweep import STATE, warm

SMALL = ["-m", "corridor.lanes=2,4", "policy.names=[fixed_split]"]


def test_the_warm_up_asks_joblib_for_what_the_default_launcher_asks():
    from hydra_plugins.hydra_joblib_launcher._core import process_joblib_cfg

    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        cfg = compose(config_name="config", return_hydra_config=True)
    launcher = OmegaConf.to_container(cfg.hydra.launcher)
    assert launcher.pop("_target_").endswith("JoblibLauncher")
    launcher["backend"] = "loky"  # as the launcher sets it (_core.launch)
    process_joblib_cfg(launcher)
    ours = warm.launcher_arguments()
    process_joblib_cfg(ours)
    assert ours == launcher
    assert ours["n_jobs"] == 2


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["-m", "corridor.lanes=2,4"], True),
        (["--multirun", "sweep=lanes"], True),
        (["corridor.lanes=2"], False),  # a single run
        (["-m", "hydra/launcher=slurm_local"], False),
        (["-m", "hydra.launcher.n_jobs=1"], False),
        (["-m", "++hydra.launcher.n_jobs=3"], False),
        (["-m", "--cfg", "job"], False),
        (["-m", "-cn", "other"], False),
        (["-m", "--help"], False),
    ],
)
def test_only_a_multirun_on_the_default_launcher_is_warmed(argv, expected, monkeypatch):
    monkeypatch.delenv("UAMDAC_WARM", raising=False)
    assert warm.wanted(argv) is expected


def test_a_resumed_folder_or_warm_off_is_not_warmed(tmp_path, monkeypatch):
    monkeypatch.delenv("UAMDAC_WARM", raising=False)
    argv = ["-m", "corridor.lanes=2,4", f"hydra.sweep.dir={tmp_path}"]
    assert warm.wanted(argv)
    (tmp_path / STATE).write_text("{}")  # a sweep ran into it: its runs may all be complete
    assert not warm.wanted(argv)
    assert not warm.wanted([*argv[:-1], f"hydra.sweep.dir='{tmp_path}'"])
    monkeypatch.setenv("UAMDAC_WARM", "0")
    assert not warm.wanted(argv[:-1])


def test_the_flags_that_skip_the_warm_up_are_hydras():
    assert set(warm.OTHER_MODES) <= set(HYDRA_FLAGS)


def test_a_warmed_process_knows_it(monkeypatch):
    monkeypatch.setattr(warm, "_warmed", [])
    assert not warm.warmed()  # this process: no warm-up ran in it
    assert warm.warm_up() == os.getpid()
    assert warm.warmed()
    assert all(name in sys.modules for name in warm.RUN_STACK)


def marked(mark: str) -> list[str]:
    """Processes alive with ``mark`` in their environment (the command's, its workers')."""
    pids = []
    for path in glob.glob("/proc/[0-9]*/environ"):
        try:
            with open(path, "rb") as stream:
                if mark.encode() in stream.read():
                    pids.append(path.split("/")[2])
        except OSError:
            continue
    return pids


def command(*args: str, mark: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uamdac", *args], cwd=ROOT, text=True,
                          capture_output=True, timeout=300,
                          env={**os.environ, "UAMDAC_MARK": mark, **env})  # fmt: skip


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads /proc")
def test_the_launcher_runs_the_jobs_on_the_warm_workers_and_none_is_left(tmp_path):
    mark = uuid.uuid4().hex
    done = command(*SMALL, f"hydra.sweep.dir={tmp_path / 'warm'}", mark=mark)
    assert done.returncode == 0, done.stderr
    logs = sorted((tmp_path / "warm" / ".jobs").glob("*/uamdac.log"))
    assert len(logs) == 2
    for log in logs:  # both jobs ran in the processes warm_up warmed
        assert "a worker started early" in log.read_text()
    assert marked(mark) == []
    # bad input after the workers started: one line, exit 2, the unused workers ended
    bad = command("-m", "corridor.lanes=abc", f"hydra.sweep.dir={tmp_path / 'bad'}", mark=mark)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1, bad.stderr
    assert "corridor.lanes" in bad.stderr
    assert marked(mark) == []
