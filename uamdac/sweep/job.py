"""One launched job of a sweep: runs, one after another, in this process.

The sweeper hands the launcher one job per worker and writes the runs, in the order the jobs
take them (runs that share demand next to each other), to ``<sweep>/.jobs/runs.json``, and
each job's first run to ``<sweep>/.jobs/<job>.json`` (:func:`uamdac.sweep.grid.queue`). A job
runs its share from its first run, then the runs left from the end of the share before it
backward (:func:`uamdac.sweep.grid.job_order`), and claims each run before running it
(``.jobs/claims/<run>``, created exclusively): a run another job has claimed is skipped, so
every run runs once and a worker whose share is done takes over the runs left.

Hydra composes the job's config once, for its first run; every other run's config is that
config with the run's own values set (:class:`uamdac.compose.Varied`, the one composer's
sweep side), which is exactly what composing it would give for plain ``key=value`` overrides,
and a real composition for anything else (a group choice, ``+key``, ``~key``). Each run then
ends in
:func:`uamdac.app.produce` — the command line's and the Python API's function — and writes its
folder (``<sweep>/<run>``, or as ``hydra.sweep.subdir`` names it) as a single run would:
``.hydra/config.yaml`` and ``overrides.yaml``, its log ``uamdac.log``, its tables, and its
record ``run.json``.

A run that fails for any reason (bad input, a failed solve, an unwritable folder) is recorded
as failed (:class:`uamdac.sweep.records.Outcome`) and the job goes on with the next. The job
stops within a second when the sweep's parent process is gone (killed), so no worker keeps
running queued runs.
"""

from __future__ import annotations

import atexit
import contextlib
import gc
import json
import logging
import os
import shutil
import signal
import socket
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from omegaconf import DictConfig

from uamdac import interrupts, provenance
from uamdac.compose import Varied
from uamdac.errors import UamdacError
from uamdac.sweep import JOBS, RECORD, progress, records
from uamdac.sweep.folders import alive
from uamdac.sweep.grid import Run, job_order
from uamdac.sweep.records import Outcome

if TYPE_CHECKING:
    from uamdac.demand.shared import SharedDemand

log = logging.getLogger(__name__)

ORPHANED_EXIT = 3
"""The exit code of a worker whose sweep's parent is gone."""
_watched: set[int] = set()
_spared: list[bool] = []


QUEUE = "runs.json"
CLAIMS = "claims"


def manifest_path(sweep_dir: Path, job: int) -> Path:
    return sweep_dir / JOBS / f"{job}.json"


def _write_json(path: Path, body: Any) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(json.dumps(body), encoding="utf-8")
    os.replace(tmp, path)


def write_queue(sweep_dir: Path, runs: Sequence[Run], starts: Sequence[int],
                names: dict[int, str] | None = None) -> None:  # fmt: skip
    """The runs in the order the jobs take them with their folders (``names``, default the
    run's number), each job's first run, the process that waits for them, and no claim left
    from an earlier launch into this folder."""
    folder = sweep_dir / JOBS
    folder.mkdir(parents=True, exist_ok=True)
    shutil.rmtree(folder / CLAIMS, ignore_errors=True)
    (folder / CLAIMS).mkdir()
    for stale in [*folder.glob("[0-9]*.json"), *folder.glob("[0-9]*.pid")]:  # an earlier launch's
        stale.unlink()
    names = names or {}
    _write_json(folder / QUEUE, {"runs": [[n, list(o), names.get(n, str(n))] for n, o in runs],
                                 "starts": list(starts)})  # fmt: skip
    for job, start in enumerate(starts):
        _write_json(manifest_path(sweep_dir, job), {"start": start, "parent": os.getpid(),
                                                    "host": socket.gethostname()})  # fmt: skip


def claim(sweep_dir: Path, num: int) -> bool:
    """Take run ``num`` for this job: ``False`` when another job has taken it."""
    try:
        os.close(os.open(sweep_dir / JOBS / CLAIMS / str(num), os.O_CREAT | os.O_EXCL))
    except FileExistsError:
        return False
    return True


def watch_parent(pid: int, host: str, every: float = 0.25) -> None:
    """End this process when ``pid`` (the sweep's parent, on this host) is gone. Started once
    per process; a job on another host (a cluster task) is left to its scheduler."""
    if host != socket.gethostname() or pid == os.getpid() or pid in _watched:
        return
    _watched.add(pid)

    def loop() -> None:
        while True:
            time.sleep(every)
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                os._exit(ORPHANED_EXIT)
            except PermissionError:
                pass

    threading.Thread(target=loop, name="sweep-parent-watch", daemon=True).start()


def spare_the_exit() -> None:
    """Freeze every object still alive when this process exits (``gc.freeze``, registered once
    per process), so the interpreter's teardown does not walk them all in search of cycles: a
    sweep's parent waits for its workers to end, 0.2 s of teardown each, 0.04 s with it."""
    if not _spared:
        _spared.append(True)
        atexit.register(gc.freeze)


@contextlib.contextmanager
def run_log(outdir: Path) -> Iterator[None]:
    """Everything logged while the run runs also goes to ``<run>/uamdac.log``."""
    handler = logging.FileHandler(outdir / "uamdac.log", mode="w", encoding="utf-8")
    handler.setFormatter(logging.Formatter("[%(asctime)s] %(message)s", "%H:%M:%S"))
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        yield
    finally:
        root.removeHandler(handler)
        handler.close()


def quiet_console() -> None:
    """The console shows the sweep's progress and its last line; each run's log
    (``<run>/uamdac.log``) holds everything else, its warnings and errors included."""
    for handler in logging.getLogger().handlers:
        if type(handler) is logging.StreamHandler:
            handler.setLevel(logging.CRITICAL + 1)


def run_one(num: int, overrides: Sequence[str], cfg: DictConfig, sweep_dir: Path,
            shared: SharedDemand, job: int = 0, name: str | None = None) -> Outcome:  # fmt: skip
    """One run of the grid into ``<sweep>/<name>`` (default ``<sweep>/<num>``) by launched job
    ``job``: ``ok``, ``skipped`` (complete already) or ``failed`` (recorded, never raised)."""
    from uamdac.app import produce
    from uamdac.compose import config_yaml, flat_values, typed_config
    from uamdac.geometry import setup
    from uamdac.pipeline import format_summary

    outdir = sweep_dir / (name or str(num))
    started = time.perf_counter()
    try:
        text = config_yaml(cfg)
    except Exception as exc:  # e.g. an interpolation that does not resolve
        return progress.mark(sweep_dir, Outcome.failed(num, exc))
    try:
        inputs = provenance.input_digests(cfg)
    except Exception:  # a path setting that is not set: the run fails on it below
        inputs = {}
    digest = records.config_hash(text, inputs)
    if records.is_complete(outdir, digest):
        return progress.mark(sweep_dir, Outcome(num, "skipped"))
    try:
        outdir.mkdir(parents=True, exist_ok=True)
        (outdir / RECORD).unlink(missing_ok=True)
        (outdir / ".hydra").mkdir(exist_ok=True)
        (outdir / ".hydra" / "config.yaml").write_text(text, encoding="utf-8")
        (outdir / ".hydra" / "overrides.yaml").write_text(
            yaml.safe_dump(list(overrides), default_flow_style=False), encoding="utf-8"
        )
    except OSError as exc:
        message = f"{outdir}: cannot write the run's folder ({exc.strerror or exc})"
        log.error("run %d failed: %s", num, message)
        return progress.mark(sweep_dir, Outcome.failed(num, message))
    with run_log(outdir):
        log.info("run %d: %s", num, " ".join(overrides))
        try:
            config = typed_config(cfg)
            geometry = setup(config)
            demand, was_shared = shared(config, geometry.horizon, geometry.corridors,
                                        geometry.network)  # fmt: skip
            tables, written = produce(config, outdir, sweep=True, demand=demand,
                                      geometry=geometry, inputs=inputs or None)  # fmt: skip
            files = {p.name: records.file_digest(p) for p in written}
        except Exception as exc:
            failed = Outcome.failed(num, exc, time.perf_counter() - started)
            log.error("run failed: %s", failed.error, exc_info=not isinstance(exc, UamdacError))
            with contextlib.suppress(OSError):
                records.write_record(outdir, {**failed.head(), "config_hash": digest,
                                              "overrides": list(overrides),
                                              "config": flat_values(cfg)})  # fmt: skip
            return progress.mark(sweep_dir, failed)
        done = Outcome(num, "ok", seconds=time.perf_counter() - started, metrics=tables.metrics)
        try:
            records.write_record(outdir, {
                **done.head(), "config_hash": digest, "files": files,
                "overrides": list(overrides), "source": records.source_digest(), "inputs": inputs,
                "demand": "shared" if was_shared else "loaded", "job": job})  # fmt: skip
        except OSError as exc:
            message = f"{outdir / RECORD}: cannot be written ({exc.strerror or exc})"
            log.error("run failed: %s", message)
            return progress.mark(sweep_dir, Outcome.failed(num, message, done.seconds))
        log.info("finished in %.2f s:\n%s", done.seconds, format_summary(tables.summary))
    # the launcher hands the metrics back to the sweep's parent, which then need not read them
    return progress.mark(sweep_dir, done)


def run_job(cfg: DictConfig, hydra_cfg: Any) -> list[Outcome]:
    """The launched job ``hydra.job.num``: from its first run on, every run no other job has
    claimed (see the module docstring), each in turn. A Ctrl-C (which the terminal sends the
    workers too) stops the job; a second one is ignored while the worker exits, so it never
    prints a traceback from the launcher's own code."""
    with interrupts.noting(signals=(signal.SIGINT,)) as seen:
        try:
            return _run_job(cfg, hydra_cfg)
        except KeyboardInterrupt:
            interrupts.ignore_more()
            raise
        finally:
            if seen:
                interrupts.ignore_more()


def pid_path(sweep_dir: Path, job: int) -> Path:
    return sweep_dir / JOBS / f"{job}.pid"


def stop_workers(sweep_dir: Path, grace: float = 0.5) -> int:
    """End the worker processes of this host that run the sweep's jobs (each wrote its
    ``.jobs/<job>.pid``): SIGTERM, then SIGKILL after ``grace`` seconds. The sweep's parent
    calls it on Ctrl-C or SIGTERM, so no worker outlives it or keeps it waiting; a run cut off
    is not recorded and runs again on resume. Returns how many were signalled."""
    pids = []
    for path in (sweep_dir / JOBS).glob("*.pid"):
        try:
            body = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        pid = body.get("pid") if isinstance(body, dict) else None
        if isinstance(pid, int) and body.get("host") == socket.gethostname() and pid != os.getpid():
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGTERM)
                pids.append(pid)
    deadline = time.monotonic() + grace
    while pids and time.monotonic() < deadline:
        pids = [p for p in pids if alive(p)]
        time.sleep(0.02)
    for pid in pids:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, signal.SIGKILL)
    return len(pids)


def _run_job(cfg: DictConfig, hydra_cfg: Any) -> list[Outcome]:
    sweep_dir, job = Path(hydra_cfg.sweep.dir), int(hydra_cfg.job.num)
    manifest = json.loads(manifest_path(sweep_dir, job).read_text())
    watch_parent(int(manifest["parent"]), str(manifest["host"]))
    if int(manifest["parent"]) != os.getpid():  # a worker process: the parent may stop it
        _write_json(pid_path(sweep_dir, job), {"pid": os.getpid(), "host": socket.gethostname()})
        spare_the_exit()
    quiet_console()
    from uamdac.sweep.warm import forked

    how = ", forked from the warm server (uamdac.sweep.warm)" if forked() else ""
    log.info("job %d in process %d%s", job, os.getpid(), how)  # the job's log, not the console
    queue = json.loads((sweep_dir / JOBS / QUEUE).read_text())
    runs: list[Run] = [(int(n), list(o)) for n, o, _ in queue["runs"]]
    names = {int(n): str(name) for n, _, name in queue["runs"]}
    start = int(manifest["start"])
    groups = list(hydra_cfg.runtime.choices.keys())
    configs = Varied(cfg, runs[start][1], groups, hydra_cfg.job.config_name)
    from uamdac.demand.shared import SHARED as shared  # the process's shared demand

    outcomes = []
    order = job_order(len(runs), [int(s) for s in queue.get("starts", [])], start)
    for num, overrides in (runs[k] for k in order):
        if not claim(sweep_dir, num):
            continue
        try:
            run_cfg = configs(overrides)
        except Exception as exc:  # a combination that only fails together
            failed = Outcome.failed(num, exc)
            with contextlib.suppress(OSError):
                progress.mark(sweep_dir, failed)
            outcomes.append(failed)
            continue
        outcomes.append(run_one(num, overrides, run_cfg, sweep_dir, shared, job, names[num]))
    return outcomes
