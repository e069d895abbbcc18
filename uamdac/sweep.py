"""Sweep-level work: one job of a multirun, its resume record, shared demand, progress, and the
sweep's one ``results.parquet``.

Before launching, the sweep's parent marks as skipped every job whose folder already holds a
complete run of the same overrides on the same source (:func:`skip_complete`). A launched job
(:func:`run_job`) hashes its composed config and skips itself on a complete run of that hash;
otherwise it runs, writes its tables atomically, and records ``run.json`` (status, config
hash, overrides, source digest, seconds, error). A job that raises
records ``status=failed`` with the error text and re-raises, so Hydra marks it failed while
the other jobs go on. The sweeper then calls :func:`finish`, which gathers every job's
``metrics.parquet`` (and one row per failed run) into ``results.parquet``, draws the sweep
figures and reports the failures.

Only pandas-level imports at module level: Hydra imports this module in the sweep's parent
process to build the :class:`Progress` callback.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import logging
import os
import shutil
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
from hydra.core.utils import JobReturn, JobStatus
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf

from uamdac import provenance
from uamdac.errors import SweepFailed, UamdacError
from uamdac.files import write_parquet

log = logging.getLogger(__name__)

RESULTS = "results.parquet"
RECORD = "run.json"
STATE = ".sweep.json"
PROGRESS = ".progress"
CACHE = ".cache"

RUN_COLUMNS = ("run", "run_dir", "config_hash", "run_seconds", "error")
"""Columns results.parquet adds to each run's metrics rows."""
THROUGHPUT = ("passengers_served", "served")
"""The throughput column of the sensitivity figures: served passengers (the paper's Fig. 8),
or served aircraft when the demand has no passengers (``demand=profile`` or ``series``)."""
SENSITIVITY_METRICS = ("throughput", "shortfall", "mean_utilization", "waste")
"""The paper's four panels (Fig. 8): throughput, shortfall, mean utilization, waste."""
NOT_DEMAND = ("corridor", "policy", "solver", "evaluate")
"""Config groups that shape the policies and their scoring but never the demand F."""


class RunFailed(Exception):
    """A multirun job that failed; the message is the one-line error recorded in run.json."""


# --------------------------------------------------------------------------- one job


ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("uamdac/**/*.py", "hydra_plugins/**/*.py", "uamdac/**/*.yaml", "uamdac/**/*.csv")


@functools.cache
def source_digest() -> str:
    """A digest of the code and config files that turn overrides into tables, so a resumed
    sweep reruns every run after a change instead of keeping results the current source would
    not produce."""
    digest = hashlib.sha256()
    for path in sorted(p for pattern in SOURCES for p in ROOT.glob(pattern)):
        digest.update(f"{path.relative_to(ROOT)}\n".encode() + path.read_bytes())
    return digest.hexdigest()[:16]


def config_hash(cfg: DictConfig) -> str:
    """A digest of a job's composed config (every value resolved, keys sorted) and of the
    source (:func:`source_digest`) that turns it into tables."""
    text = OmegaConf.to_yaml(cfg, resolve=True, sort_keys=True)
    return hashlib.sha256(f"{source_digest()}\n{text}".encode()).hexdigest()[:16]


def read_record(outdir: Path) -> dict[str, Any] | None:
    path = outdir / RECORD
    return json.loads(path.read_text()) if path.is_file() else None


def write_record(outdir: Path, record: dict[str, Any]) -> None:
    """Write ``run.json`` atomically (temporary file, then rename)."""
    tmp = outdir / f".{RECORD}.tmp"
    tmp.write_text(json.dumps(record, indent=1))
    os.replace(tmp, outdir / RECORD)


def is_complete(outdir: Path, digest: str | None = None, overrides: Sequence[str] = ()) -> bool:
    """A finished run whose every output file is still there, of the same config: the same
    composed-config hash ``digest``, or (checked by the sweep's parent, which has no composed
    config) the same overrides on the same source, from which composition is deterministic."""
    record = read_record(outdir)
    if record is None or record.get("status") != "ok":
        return False
    same = (
        record.get("config_hash") == digest
        if digest is not None
        else record.get("overrides") == list(overrides) and record.get("source") == source_digest()
    )
    return same and all((outdir / name).is_file() for name in record.get("files", []))


def demand_key(config: Any, corridors: Sequence[Any]) -> dict[str, Any]:
    """Everything a run's demand depends on: every config group except :data:`NOT_DEMAND`
    (so a later ``dispatch`` group is part of the key without naming it here), and the
    corridors' names and endpoints (never their lanes, capacity or flush time)."""
    key = {
        f.name: getattr(config, f.name)
        for f in dataclasses.fields(config)
        if f.name not in NOT_DEMAND
    }
    key["corridors"] = [(c.name, c.a, c.b) for c in corridors]
    return key


def _demand(key: dict[str, Any], config: Any, horizon: Any, corridors: Any) -> Any:
    from uamdac.demand import load_demand

    return load_demand(config, horizon, corridors)


def memoised_demand(cache_dir: Path) -> Callable[[Any, Any, Any], Any]:
    """``load_demand`` memoised on disk by :func:`demand_key`: the runs of a sweep that differ
    only in corridor, policy, solver or evaluation settings share one demand."""
    import joblib

    cached = joblib.Memory(cache_dir, verbose=0).cache(_demand, ignore=["config", "corridors"])
    return lambda config, horizon, corridors: cached(
        demand_key(config, corridors), config, horizon, corridors
    )


def one_line(exc: BaseException) -> str:
    """A user-facing error line: a :class:`UamdacError`'s message, else type and message."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return text if isinstance(exc, UamdacError) else f"{type(exc).__name__}: {text}"


def run_job(cfg: DictConfig, outdir: Path, sweep_dir: Path, overrides: Sequence[str]) -> str:
    """One multirun job: ``"skipped"`` when ``outdir`` already holds it, else ``"ok"``; raises
    :class:`RunFailed` (after recording it) when the run fails for any reason."""
    from uamdac.app import produce, typed_config
    from uamdac.corridors import setup
    from uamdac.pipeline import format_summary

    for handler in logging.getLogger().handlers:  # the console shows progress; the log all
        if type(handler) is logging.StreamHandler:
            handler.setLevel(logging.WARNING)
    digest = config_hash(cfg)
    if is_complete(outdir, digest):
        log.info("complete with the same config (hash %s): skipped", digest)
        return "skipped"
    (outdir / RECORD).unlink(missing_ok=True)
    started = time.perf_counter()
    try:
        config = typed_config(cfg)
        horizon, corridors = setup(config)
        demand = memoised_demand(sweep_dir / CACHE)(config, horizon, corridors)
        tables, written = produce(config, outdir, sweep=True, demand=demand)
    except Exception as exc:
        message = one_line(exc)
        log.error("run failed: %s", message, exc_info=not isinstance(exc, UamdacError))
        write_record(outdir, {"status": "failed", "config_hash": digest, "error": message,
                              "seconds": time.perf_counter() - started})  # fmt: skip
        raise RunFailed(message) from None
    write_record(outdir, {"status": "ok", "config_hash": digest, "error": None,
                          "seconds": time.perf_counter() - started,
                          "files": [p.name for p in written], "overrides": list(overrides),
                          "source": source_digest()})  # fmt: skip
    log.info("finished:\n%s", format_summary(tables.summary))
    return "ok"


# --------------------------------------------------------------------------- progress


def start(sweep_dir: Path, total: int) -> None:
    """Reset the progress of a sweep about to launch ``total`` jobs."""
    shutil.rmtree(sweep_dir / PROGRESS, ignore_errors=True)
    (sweep_dir / PROGRESS).mkdir(parents=True)
    (sweep_dir / STATE).write_text(json.dumps({"total": total, "started": time.time()}))


def clock(seconds: float) -> str:
    minutes, seconds = divmod(round(seconds), 60)
    return f"{minutes // 60}:{minutes % 60:02d}:{seconds:02d}"


def skip_complete(sweep_dir: Path, jobs: Sequence[Sequence[str]], first: int) -> list[int]:
    """The positions in ``jobs`` (job numbers ``first``, ``first + 1``, …) still to launch.

    A job whose folder ``<sweep>/<number>`` already holds a complete run of the same overrides
    on the same source is marked skipped without launching it: launching costs Hydra's
    per-job set-up (~0.2 s) even for a run that then skips itself."""
    todo = []
    for position, overrides in enumerate(jobs):
        num = first + position
        if is_complete(sweep_dir / str(num), overrides=overrides):
            (sweep_dir / PROGRESS / str(num)).write_text("skipped")
        else:
            todo.append(position)
    return todo


def finished(sweep_dir: Path) -> dict[int, str]:
    """Job number -> ok | skipped | failed, for every job of this sweep that has ended."""
    folder = sweep_dir / PROGRESS
    return {int(p.name): p.read_text() for p in folder.iterdir()} if folder.is_dir() else {}


class Progress(Callback):
    """Marks each multirun job's end in ``.progress/<job number>`` of the sweep folder.

    It runs in the job's own process (a joblib worker, a submitit or SLURM job), so each job
    writes its own file (safe on a cluster's shared file system) and :func:`watch`, in the
    sweep's parent, prints the count."""

    def on_job_end(self, config: DictConfig, job_return: JobReturn, **kwargs: Any) -> None:
        if str(getattr(config.hydra.mode, "name", config.hydra.mode)) != "MULTIRUN":
            return
        folder = Path(config.hydra.sweep.dir) / PROGRESS
        if not folder.is_dir():
            return
        if job_return.status == JobStatus.FAILED:
            status = "failed"
        else:
            status = "skipped" if job_return.return_value == "skipped" else "ok"
        tmp = folder / f".{config.hydra.job.num}"
        tmp.write_text(status)
        os.replace(tmp, folder / str(config.hydra.job.num))


@contextlib.contextmanager
def watch(sweep_dir: Path, total: int, every: float = 0.25) -> Iterator[None]:
    """While the jobs run, print ``[sweep] finished/total, failed, skipped, elapsed`` as each
    job ends (the launcher only returns when all have)."""
    started = json.loads((sweep_dir / STATE).read_text())["started"]
    shown: set[int] = set()
    stop = threading.Event()

    def report() -> None:
        ended = finished(sweep_dir)
        new = sorted(set(ended) - shown)
        if not new:
            return
        shown.update(new)
        statuses = [ended[n] for n in shown]
        which = (
            ", ".join(f"run {n}: {ended[n]}" for n in new)
            if len(new) <= 3
            else f"runs {new[0]}…{new[-1]}: {len(new)} ended"
        )
        print(f"[sweep] {len(shown)}/{total} finished, {statuses.count('failed')} failed, "
              f"{statuses.count('skipped')} skipped, {clock(time.time() - started)} elapsed "
              f"({which})", flush=True)  # fmt: skip

    def loop() -> None:
        while not stop.wait(every):
            report()

    thread = threading.Thread(target=loop, name="sweep-progress", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
        report()


# --------------------------------------------------------------------------- results


def flatten(cfg: DictConfig) -> dict[str, Any]:
    """Every scalar of a composed config as ``group.key`` -> value (lists are left out)."""
    flat: dict[str, Any] = {}

    def walk(prefix: str, node: Any) -> None:
        for key, value in node.items():
            if isinstance(value, dict):
                walk(f"{prefix}{key}.", value)
            elif isinstance(value, bool | int | float | str):
                flat[f"{prefix}{key}"] = value

    walk("", OmegaConf.to_container(cfg, resolve=True))
    return flat


def typed_concat(frames: list[pd.DataFrame]) -> pd.DataFrame:
    """``pd.concat`` that keeps integer columns integer where failed rows leave gaps
    (nullable ``Int64`` instead of float)."""
    out = pd.concat(frames, ignore_index=True)
    for column in out.columns:
        kinds = {f[column].dtype.kind for f in frames if column in f and f[column].notna().any()}
        if kinds == {"i"} and out[column].isna().any():
            out[column] = out[column].astype("Int64")
    return out


def gather(
    sweep_dir: Path, jobs: int, returns: Sequence[JobReturn], swept: Sequence[str]
) -> pd.DataFrame:
    """One table of jobs ``0 … jobs-1``: each run's metrics rows, or one ``status=failed`` row
    with its error and config values. Jobs the parent skipped have no return: their folder
    ``<sweep>/<number>`` holds their complete run."""
    by_num = {int(ret.hydra_cfg.hydra.job.num): ret for ret in returns}
    frames = []
    for num in range(jobs):
        ret = by_num.get(num)
        outdir = Path(ret.hydra_cfg.hydra.runtime.output_dir) if ret else sweep_dir / str(num)
        record = read_record(outdir) or {}
        run = {
            "run": num,
            "run_dir": os.path.relpath(outdir, sweep_dir),
            "config_hash": record.get("config_hash"),
            "run_seconds": record.get("seconds"),
        }
        if record.get("status") == "ok" and (ret is None or ret.status == JobStatus.COMPLETED):
            frames.append(pd.read_parquet(outdir / "metrics.parquet").assign(**run, error=None))
            continue
        cfg = ret.cfg if ret else OmegaConf.load(outdir / ".hydra" / "config.yaml")
        error = record.get("error") or one_line(getattr(ret, "_return_value", None) or
                                                RunFailed("the job left no record"))  # fmt: skip
        run["config_hash"] = run["config_hash"] or config_hash(cfg)
        frames.append(pd.DataFrame([{**flatten(cfg), **run, "status": "failed", "error": error}]))
    results = typed_concat(frames).sort_values("run", kind="stable").reset_index(drop=True)
    ordered = ["run", *[c for c in results.columns if c not in RUN_COLUMNS], *RUN_COLUMNS[1:]]
    results = results[ordered]
    results.attrs["swept"] = [key for key in swept if key in results.columns]
    return results


def finish(
    sweep_dir: Path,
    jobs: int,
    returns: Sequence[JobReturn],
    swept: Sequence[str],
    figures: dict[str, Any],
) -> pd.DataFrame:
    """Write ``results.parquet`` and the sweep figures, print where they are, and raise
    :class:`SweepFailed` (after writing everything) when any run failed."""
    results = gather(sweep_dir, jobs, returns, swept)
    results.attrs["figures"] = {k: v for k, v in figures.items() if v is not None}
    state = json.loads((sweep_dir / STATE).read_text())
    info = provenance.sweep_record(results, state["started"])
    write_parquet(results, sweep_dir / RESULTS, info)
    provenance.write(sweep_dir, info)
    runs = results.drop_duplicates("run").set_index("run")
    failed = runs.index[runs["status"] == "failed"].tolist()
    skipped = list(finished(sweep_dir).values()).count("skipped")
    print(f"sweep: {len(runs)} runs ({len(runs) - len(failed)} ok, {skipped} of "
          f"them skipped as already complete, {len(failed)} failed) in "
          f"{clock(time.time() - state['started'])}")  # fmt: skip
    print(f"results: {sweep_dir / RESULTS} ({len(results)} rows)")
    if len(failed) < len(runs) and results.attrs["swept"]:
        from uamdac import plots

        try:
            paths = plots.write_sweep_figures(results, sweep_dir)
            print(f"figures: {sweep_dir} ({', '.join(p.name for p in paths)})")
        except UamdacError as exc:
            print(f"figures: not drawn: {exc}")
    if failed:
        logs = [str(sweep_dir / runs.loc[n, "run_dir"] / "uamdac.log") for n in failed[:5]]
        more = f" and {len(failed) - 5} more" if len(failed) > 5 else ""
        raise SweepFailed(
            f"{len(failed)} of {len(runs)} runs failed (runs {', '.join(map(str, failed))}); "
            f"logs: {', '.join(logs)}{more}; their errors are in {RESULTS} (column error)"
        )
    return results


# --------------------------------------------------------------------------- figures' data


def metric_columns(results: pd.DataFrame, metrics: Sequence[str]) -> list[str]:
    """``metrics`` with ``throughput`` resolved to the first :data:`THROUGHPUT` column that the
    table holds with values."""
    present = [c for c in THROUGHPUT if c in results.columns and results[c].notna().any()]
    return [
        (present[0] if present else THROUGHPUT[-1]) if m == "throughput" else m for m in metrics
    ]


def sweep_frame(
    results: pd.DataFrame,
    x: str,
    y: str | None,
    metrics: Sequence[str],
    policy: str | None,
    where: dict[str, str] | None = None,
) -> pd.DataFrame:
    """The values a sweep figure draws: one row per (x, y) with each metric.

    Rows are the finished runs of ``policy`` (every policy when ``y`` is ``policy``) that
    match ``where``; a run's corridors are summed (means and rates averaged), and runs that
    share (x, y) — e.g. several seeds — are averaged. Raises :class:`UamdacError` naming the
    column when the rows are ambiguous (a column other than corridor still varies)."""
    from uamdac.errors import ConfigError

    rows = results[results["status"] != "failed"]
    if "mode" in rows.columns and "mode" not in (where or {}):
        # both evaluation modes sit side by side; draw the one the runs printed
        shown = rows["evaluate.mode"].iloc[0] if "evaluate.mode" in rows else "as_scheduled"
        where = {**(where or {}), "mode": shown}
    for key in [x, *([y] if y else []), *metrics]:
        if key not in rows.columns:
            raise ConfigError(f"{key}: not a column of {RESULTS}")
    for key, value in (where or {}).items():
        if key not in rows.columns:
            raise ConfigError(f"{key}: not a column of {RESULTS}")
        rows = rows[rows[key].astype(str) == str(value)]
    if policy is not None and y != "policy":
        rows = rows[rows["policy"] == policy]
    if rows.empty:
        raise ConfigError(f"no finished rows for policy={policy} where={where or {}}")
    keys = ["run", *(["policy"] if y == "policy" else []), "corridor"]
    repeated = rows[rows.duplicated(keys, keep=False)]
    if not repeated.empty:
        varying = [c for c in repeated.columns if repeated.groupby(keys)[c].nunique().max() > 1]
        varying.sort(key=lambda c: pd.api.types.is_numeric_dtype(rows[c]))  # labels first
        raise ConfigError(
            f"several rows per run and corridor differ in {', '.join(varying[:3])}: choose one "
            f"with --where {varying[0]}=VALUE"
        )
    group = [x, *([y] if y else [])]
    how = {m: ("mean" if m.startswith("mean_") or m.endswith("_rate") else "sum") for m in metrics}
    per_run = rows.groupby([*dict.fromkeys(["run", *group])], sort=True).agg(how)
    frame = per_run.groupby(group, sort=True)[list(metrics)].mean().reset_index()
    frame.attrs = {"runs": int(rows["run"].nunique()), "mode": (where or {}).get("mode"),
                   "per_point": int(rows.groupby(group)["run"].nunique().max())}  # fmt: skip
    return frame
