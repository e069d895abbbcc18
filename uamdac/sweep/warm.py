"""A sweep's workers, forked from a server that loaded the run stack while Hydra composed.

A sweep's parent spends about a second importing Hydra, composing the config (twice: once to
learn the mode) and setting the sweep up before its launcher starts a worker. Each worker
Hydra's joblib launcher starts (joblib's loky executor) is a fresh Python, which then spends
about a second importing Hydra and uamdac's run stack before its first run; on two cores the
two workers' imports and the parent's composing take turns. On the default launcher
(``hydra/launcher=two_cores``: Hydra's joblib launcher) :func:`start` instead starts
multiprocessing's *fork server* the moment the command starts, with the run stack
(:data:`PRELOAD`) to import once, and sets loky's start method to ``forkserver``: when the
launcher's ``joblib.Parallel`` asks loky for workers, each is a fork of that server, its
imports done and shared with its sibling, and it is at its first job in milliseconds. The
server starts without being waited for; it imports while the parent composes.

The server's environment is the one joblib gives each loky worker (the thread pools of
OpenMP, BLAS and their kin limited to the cores per worker, unless the environment sets them),
since a forked worker takes the server's. The workers run the jobs exactly as loky's own
would (the same executor, the same pickled calls); a worker knows it was forked from this
server (:func:`forked`), and its job's log says so.

Only the command line starts it (``python -m uamdac`` before it imports Hydra, the ``uamdac`` script
in :func:`uamdac.__main__.entry`), and only for a multirun on the default launcher into a new folder
(or one with runs left), where the platform forks: a command line that names a launcher or any of
its settings (``hydra/launcher=…``, ``hydra.launcher.…``), another config (``-cn``, ``-cp``,
``-cd``), asks Hydra for help or information, or resumes a sweep folder whose every run ended ok
(:func:`resumed`: nothing may be left to run) gets none, and ``UAMDAC_WARM=0`` turns it off. A
folder with runs left (an interrupted sweep, failed runs) is warmed as a new one is: a fresh loky
worker that a Ctrl-C reaches while Python starts prints the traceback of its start-up cut short,
which a worker forked from the server never does. A server no launch used (nothing left to run, bad
input, Ctrl-C before the launch) is ended at once (:func:`stop`); one that served ends with the
parent, as multiprocessing's server always does, its objects frozen so that its teardown does not
walk them (``gc.freeze``, as a sweep's workers do).
"""

from __future__ import annotations

import atexit
import contextlib
import gc
import json
import os
import signal
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from uamdac.sweep import STATE

RUN_STACK = (
    "uamdac.__main__",
    "uamdac.sweep.job",
    "uamdac.app",
    "uamdac.api",
    "uamdac.columns",
    "uamdac.demand.shared",
    "uamdac.demand.synthetic",
    "uamdac.demand.replica",
    "pyarrow.parquet",
)
"""What a sweep's job and run import (its first run would import it otherwise)."""
PRELOAD = (
    "uamdac.sweep.warm",  # first: the server ignores Ctrl-C while it imports the rest
    *RUN_STACK,
    "hydra_plugins.hydra_joblib_launcher._core",
    "joblib.externals.loky.process_executor",
)
"""What the fork server imports for its workers: this module, the run stack, and what a worker
needs to take a job from the launcher (loky's worker loop, the launcher's job function)."""
THREAD_LIMITS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                 "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMBA_NUM_THREADS",
                 "NUMEXPR_NUM_THREADS")  # fmt: skip
"""The thread-pool limits joblib's loky backend sets in each worker's environment."""
TBB_IPC = "ENABLE_IPC"
"""TBB's inter-process coordination, which joblib turns on in each worker's environment."""
SERVER = "UAMDAC_WARM_SERVER"
"""Set in the fork server's environment (the parent's process id), so in its workers'."""
IMPORTING = "UAMDAC_WARM_IMPORTING"
"""Set for the fork server alone: importing this module first, it ignores Ctrl-C."""
LAUNCHER = Path(__file__).resolve().parents[1] / "conf" / "hydra" / "launcher" / "two_cores.yaml"
"""The default launcher's settings (``n_jobs``) on top of Hydra's joblib launcher's."""
NOT_WARMED = ("hydra/launcher", "hydra.launcher.", "+hydra.launcher.", "++hydra.launcher.")
"""Overrides that change the launcher: no warm-up (it would guess the launcher's arguments)."""
OTHER_MODES = ("-cn", "--config-name", "-cp", "--config-path", "-cd", "--config-dir", "--help",
               "-h", "--hydra-help", "--info", "-i", "--cfg", "-c", "-sc",
               "--shell-completion", "--experimental-rerun")  # fmt: skip

PARENT_GRACE = 1.0
"""Seconds a worker that failed before its job waits for the sweep's parent to end."""


def quiet_after_the_sweep(kind: type[BaseException], value: BaseException, tb: Any) -> None:
    """``sys.excepthook`` of the server and of the workers it forks, for an error before a job
    (multiprocessing prints it as the worker ends): none when the sweep's parent has ended, or
    ends within :data:`PARENT_GRACE` seconds. A Ctrl-C that lands as the launcher starts the
    workers ends the parent, which removes the semaphores a worker is still unpickling
    (``SemLock._rebuild``: a ``FileNotFoundError`` traceback after the sweep's last line); an
    error while the sweep goes on is printed as Python would."""
    from uamdac.sweep.folders import alive

    parent = os.environ.get(SERVER, "")
    deadline = time.monotonic() + PARENT_GRACE
    while parent.isdigit() and alive(int(parent)) and time.monotonic() < deadline:
        time.sleep(0.02)
    if parent.isdigit() and not alive(int(parent)):
        return
    sys.__excepthook__(kind, value, tb)


_started: list[int] = []
_used: list[bool] = []

if os.environ.pop(IMPORTING, None) == "1":
    # the fork server, about to import the run stack: a Ctrl-C (sent to the whole process
    # group) ends the sweep's parent, which ends this server; it never prints a traceback of
    # an import cut short. Its workers keep this disposition; a job handles Ctrl-C itself
    # (uamdac.sweep.job.run_job) and the parent stops idle workers.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):  # started with Ctrl-C held back (deaf_children)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    # it ends when the parent does (multiprocessing's server reads the end of its pipe); with
    # every object frozen its teardown takes 0.05 s, not 0.25 s, and it holds the parent's
    # stdout until it has ended (``python -m uamdac -m … | tee`` waits for it)
    atexit.register(gc.freeze)
    sys.excepthook = quiet_after_the_sweep  # what a worker it forks raises before its job


def forked() -> bool:
    """Whether this process is a worker forked from :func:`start`'s server (or the server)."""
    return SERVER in os.environ


def resumed(argv: Sequence[str]) -> bool:
    """``hydra.sweep.dir`` names a folder holding a sweep whose every run ended ok
    (:func:`ended_ok`): a resume that may have nothing to run should not start workers first."""
    for arg in argv:
        key, _, value = arg.partition("=")
        folder = Path(value.strip("'\""))
        if key.lstrip("+") == "hydra.sweep.dir" and value and (folder / STATE).exists():
            return ended_ok(folder)
    return False


def ended_ok(folder: Path) -> bool:
    """Every run folder the sweep's state file (:data:`~uamdac.sweep.STATE`) lists holds a run
    record (:data:`~uamdac.sweep.RECORD`) of status ``ok``; a state file that cannot be read
    counts as ended (the sweeper names what is wrong with it). Whether each run is complete
    for the grid typed now (the same config, intact files) is the sweeper's to decide; this
    only tells a resume with runs left from one that may have none."""
    from uamdac.sweep.records import read_record

    try:
        names = json.loads((folder / STATE).read_text(encoding="utf-8"))["folders"]
        listed = [folder / name for name in names if isinstance(name, str)]
    except (OSError, ValueError, KeyError, TypeError):
        return True
    return all((read_record(run) or {}).get("status") == "ok" for run in listed)


def wanted(argv: Sequence[str]) -> bool:
    """A multirun on the default launcher into a new folder or one with runs left
    (:func:`resumed`), as typed (before :func:`uamdac.__main__.prepare`); ``UAMDAC_WARM=0``
    turns the warm-up off."""
    multirun = any(a in ("-m", "--multirun") for a in argv)
    return (
        multirun
        and not any(a.split("=", 1)[0] in OTHER_MODES for a in argv)
        and not any(a.startswith(NOT_WARMED) for a in argv)
        and os.environ.get("UAMDAC_WARM", "1") != "0"
        and not resumed(argv)
    )


def workers() -> int | None:
    """The default launcher's ``n_jobs`` (``two_cores.yaml``; a test keeps it the composed
    ``hydra.launcher.n_jobs``), read without Hydra, which is not imported yet."""
    import yaml

    try:
        n_jobs = (yaml.safe_load(LAUNCHER.read_text(encoding="utf-8")) or {}).get("n_jobs")
    except (OSError, ValueError, AttributeError):
        return None
    return n_jobs if isinstance(n_jobs, int) and not isinstance(n_jobs, bool) else None


def cores() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def worker_environment(workers: int) -> dict[str, str]:
    """The environment joblib's loky backend gives each of ``workers`` workers: every limit of
    :data:`THREAD_LIMITS` at the cores per worker, unless this environment sets it (a test
    keeps it joblib's own), read before joblib is imported."""
    threads = str(max(cores() // workers, 1))
    env = {var: os.environ.get(var, threads) for var in THREAD_LIMITS}
    if TBB_IPC not in os.environ:
        env[TBB_IPC] = "1"
    return env


def quiet_tracker() -> str:
    """``PYTHONWARNINGS`` with multiprocessing's resource tracker quiet: a Ctrl-C stops the
    workers mid-run, and the tracker would warn on the sweep's console of the semaphores they
    held, which it cleans up."""
    warnings = os.environ.get("PYTHONWARNINGS")
    quiet = "ignore:resource_tracker:UserWarning"
    return f"{warnings},{quiet}" if warnings else quiet


@contextlib.contextmanager
def environment(extra: dict[str, str]) -> Iterator[None]:
    """``os.environ`` with ``extra`` while the block runs (a process started in it inherits
    them), as it was afterwards."""
    saved = {key: os.environ.get(key) for key in extra}
    os.environ.update(extra)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


@contextlib.contextmanager
def deaf_children() -> Iterator[None]:
    """Ctrl-C held back while the block runs, so that a process it starts (the fork server)
    begins with it blocked and takes none before it ignores it (:data:`IMPORTING`: a Ctrl-C
    that reached the server in its start-up printed the traceback of an import cut short);
    this process takes a Ctrl-C held back when the block ends (multiprocessing's resource
    tracker starts the same way)."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, held)


def start(argv: Sequence[str]) -> bool:
    """Start the fork server of the default launcher's workers, without waiting for it, when
    ``argv`` (the command line as typed) is a multirun on that launcher; whether it was."""
    if _started or not wanted(argv):
        return False
    n_jobs = workers()
    if n_jobs is None or n_jobs < 2:
        return False
    import multiprocessing
    from multiprocessing import forkserver, resource_tracker

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return False
    multiprocessing.get_context("forkserver").set_forkserver_preload(list(PRELOAD))
    # the tracker of the workers' semaphores starts here too (uamdac.__main__.prepare sets the
    # same filter for what starts later)
    extra = {**worker_environment(n_jobs), SERVER: str(os.getpid()), IMPORTING: "1",
             "PYTHONWARNINGS": quiet_tracker()}  # fmt: skip
    try:
        with environment(extra):
            resource_tracker.ensure_running()  # first: it unblocks Ctrl-C as it starts
            with deaf_children():
                forkserver.ensure_running()  # spawns the server; it imports PRELOAD on its own
        from joblib.externals.loky.backend.context import set_start_method

        set_start_method("forkserver", force=True)
    except Exception:  # no server (or loky cannot use it): the launcher starts its own workers
        _started.append(os.getpid())
        stop()
        return False
    _started.append(os.getpid())
    atexit.register(stop)  # an exit before the launch (a Ctrl-C while Hydra loads) ends it too
    return True


def used() -> None:
    """The launcher is about to run the sweep's jobs (on workers the server forks)."""
    _used.append(True)


def server_pid() -> int | None:
    """The fork server's process id (multiprocessing keeps it on its server object)."""
    from multiprocessing import forkserver

    pid = getattr(getattr(forkserver, "_forkserver", None), "_forkserver_pid", None)
    return pid if isinstance(pid, int) else None


def stop() -> None:
    """A server no launch used (nothing to run, bad input, Ctrl-C before the launch) is ended
    at once rather than left to finish its imports; one that served ends with this process."""
    if not _started or _used or _started[0] != os.getpid():
        return
    _started.clear()
    pid = server_pid()
    if pid is not None:
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
