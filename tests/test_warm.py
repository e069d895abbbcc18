"""The sweep workers' fork server (uamdac.sweep.warm): started for the default launcher's
workers with the environment joblib would give them, only for a command line that will use
them; a server nobody used is ended, and nothing is left behind."""

from __future__ import annotations

import glob
import json
import os
import signal
import subprocess
import sys
import time
import uuid

import pytest
from conftest import CONF, ROOT
from hydra import compose, initialize_config_dir

from uamdac.__main__ import HYDRA_FLAGS
from uamdac.sweep import RECORD, STATE, warm

SMALL = ["-m", "corridor.lanes=2,4", "policy.names=[fixed_split]"]


def test_the_server_is_for_as_many_workers_as_the_default_launcher_starts():
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        cfg = compose(config_name="config", return_hydra_config=True)
    assert cfg.hydra.launcher._target_.endswith("JoblibLauncher")
    assert warm.workers() == cfg.hydra.launcher.n_jobs == 2


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_the_servers_environment_is_the_one_joblib_gives_its_loky_workers(workers, monkeypatch):
    from joblib._parallel_backends import LokyBackend

    assert tuple(LokyBackend.MAX_NUM_THREADS_VARS) == warm.THREAD_LIMITS
    for var in (*warm.THREAD_LIMITS, warm.TBB_IPC):
        monkeypatch.delenv(var, raising=False)
    assert warm.worker_environment(workers) == LokyBackend()._prepare_worker_env(workers)
    monkeypatch.setenv("OMP_NUM_THREADS", "7")  # a limit the user set is kept, as joblib keeps it
    monkeypatch.setenv(warm.TBB_IPC, "0")
    assert warm.worker_environment(workers) == LokyBackend()._prepare_worker_env(workers)
    assert warm.worker_environment(workers)["OMP_NUM_THREADS"] == "7"


def test_the_environment_is_restored_after_the_block(monkeypatch):
    monkeypatch.setenv("UAMDAC_TEST_SET", "before")
    monkeypatch.delenv("UAMDAC_TEST_UNSET", raising=False)
    with warm.environment({"UAMDAC_TEST_SET": "during", "UAMDAC_TEST_UNSET": "during"}):
        assert os.environ["UAMDAC_TEST_SET"] == os.environ["UAMDAC_TEST_UNSET"] == "during"
    assert os.environ["UAMDAC_TEST_SET"] == "before"
    assert "UAMDAC_TEST_UNSET" not in os.environ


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


def test_a_resumed_folder_is_warmed_only_with_runs_left_and_warm_off_never(tmp_path, monkeypatch):
    monkeypatch.delenv("UAMDAC_WARM", raising=False)
    argv = ["-m", "corridor.lanes=2,4", f"hydra.sweep.dir={tmp_path}"]
    quoted = [*argv[:-1], f"hydra.sweep.dir='{tmp_path}'"]
    assert warm.wanted(argv)
    (tmp_path / STATE).write_text("{}")  # a state file without its runs: as ended
    assert not warm.wanted(argv) and not warm.wanted(quoted)
    (tmp_path / STATE).write_text(json.dumps({"runs": 2, "folders": ["0", "1"]}))
    assert warm.wanted(argv)  # interrupted before any run ended
    for name, status in (("0", "ok"), ("1", "failed")):
        (tmp_path / name).mkdir()
        (tmp_path / name / RECORD).write_text(json.dumps({"status": status}))
    assert warm.wanted(argv) and warm.wanted(quoted)  # a failed run runs again
    (tmp_path / "1" / RECORD).write_text("{not json")
    assert warm.wanted(argv)
    (tmp_path / "1" / RECORD).write_text(json.dumps({"status": "ok"}))
    assert not warm.wanted(argv) and not warm.wanted(quoted)  # every run ended ok
    monkeypatch.setenv("UAMDAC_WARM", "0")
    assert not warm.wanted(argv[:-1])


def test_the_flags_that_skip_the_warm_up_are_hydras():
    assert set(warm.OTHER_MODES) <= set(HYDRA_FLAGS)


SERVED = """
import os, sys
from uamdac.sweep import warm
assert warm.start(["-m", "corridor.lanes=2,4"]), "no server"
pid = warm.server_pid()
assert pid is not None and os.environ.get(warm.SERVER) is None  # the server's, not ours
if sys.argv[1] == "used":
    warm.used()
warm.stop()
try:
    os.kill(pid, 0)
    print("alive")
except ProcessLookupError:
    print("ended")
"""


@pytest.mark.parametrize(("how", "expected"), [("unused", "ended"), ("used", "alive")])
def test_a_server_no_launch_used_is_ended_at_once(how, expected):
    env = {k: v for k, v in os.environ.items() if k != "UAMDAC_WARM"}
    done = subprocess.run([sys.executable, "-c", SERVED, how], cwd=ROOT, text=True,
                          capture_output=True, timeout=120, env=env)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == expected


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
def test_the_launcher_runs_the_jobs_on_workers_the_server_forked_and_none_is_left(tmp_path):
    mark = uuid.uuid4().hex
    done = command(*SMALL, f"hydra.sweep.dir={tmp_path / 'warm'}", mark=mark)
    assert done.returncode == 0, done.stderr
    logs = sorted((tmp_path / "warm" / ".jobs").glob("*/uamdac.log"))
    assert len(logs) == 2
    for log in logs:  # both jobs ran in workers forked from the server
        assert "forked from the warm server" in log.read_text()
    assert marked(mark) == []
    # bad input after the server started: one line, exit 2, the unused server ended
    bad = command("-m", "corridor.lanes=abc", f"hydra.sweep.dir={tmp_path / 'bad'}", mark=mark)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1, bad.stderr
    assert "corridor.lanes" in bad.stderr
    assert marked(mark) == []


def children_of(pid: int) -> list[str]:
    """The command lines of the processes whose parent is ``pid``."""
    found = []
    for path in glob.glob("/proc/[0-9]*/stat"):
        try:
            with open(path) as stream:
                ppid = int(stream.read().rsplit(")", 1)[1].split()[1])
            if ppid == pid:
                with open(path.replace("stat", "cmdline"), "rb") as stream:
                    found.append(stream.read().replace(b"\0", b" ").decode())
        except (OSError, ValueError, IndexError):
            continue
    return found


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="reads /proc")
def test_a_ctrl_c_while_the_command_imports_is_one_line_and_leaves_nothing(tmp_path):
    """The terminal sends Ctrl-C to the whole group: the parent still importing Hydra, the fork
    server starting up. Each printed the traceback of its import cut short."""
    mark = uuid.uuid4().hex
    proc = subprocess.Popen([sys.executable, "-m", "uamdac", *SMALL,
                             f"hydra.sweep.dir={tmp_path / 'cut'}"], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            env={**os.environ, "UAMDAC_MARK": mark})  # fmt: skip
    deadline = time.monotonic() + 60
    while not any("multiprocessing.forkserver" in c for c in children_of(proc.pid)):
        assert proc.poll() is None and time.monotonic() < deadline, "no fork server started"
        time.sleep(0.002)
    os.killpg(proc.pid, signal.SIGINT)  # the server has just started: the parent imports
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    lines = err.decode().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uamdac: interrupted"), err.decode()
    deadline = time.monotonic() + 10
    while marked(mark) and time.monotonic() < deadline:  # the server is ended, not left
        time.sleep(0.05)
    assert marked(mark) == []
    assert not (tmp_path / "cut" / "results.parquet").exists()


def test_a_worker_that_fails_before_its_job_is_quiet_once_the_sweep_has_ended(monkeypatch, capsys):
    """A Ctrl-C as the launcher starts the workers ends the parent, which removes the
    semaphores a forked worker is still unpickling: its FileNotFoundError is the sweep's end,
    not an error to print after the sweep's last line. While the parent runs, it is printed."""
    ended = subprocess.Popen([sys.executable, "-c", "pass"])
    ended.wait()
    for parent, shown in ((ended.pid, False), (os.getpid(), True)):
        monkeypatch.setenv(warm.SERVER, str(parent))
        monkeypatch.setattr(warm, "PARENT_GRACE", 0.05)
        try:
            raise FileNotFoundError(2, "No such file or directory")
        except FileNotFoundError:
            warm.quiet_after_the_sweep(*sys.exc_info())
        err = capsys.readouterr().err
        assert ("Traceback" in err and "FileNotFoundError" in err) is shown, err
