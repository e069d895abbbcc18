"""``hydra/sweeper=uamdac``: the sweep engine's Hydra Sweeper, on Hydra's public plugin
interfaces only (``hydra.plugins.sweeper.Sweeper``, the configured Launcher, the override
parser and the config loader).

It expands colon ranges wherever they appear (:mod:`uamdac.sweep.grid`), refuses a grid over
``max_runs`` before anything launches, claims the sweep folder (:mod:`uamdac.sweep.folders`),
skips runs already complete, queues the rest for one job per worker, runs that share demand
together (:func:`uamdac.sweep.grid.queue`), hands the jobs to the launcher (joblib, submitit, …),
shows done/total with an ETA while they run, and then gathers ``results.parquet`` (failed runs
included), ``summary.parquet`` over replicate keys, and the sweep figures
(:mod:`uamdac.sweep.gather`). Unlike Hydra's basic sweeper it never stops at a failed run.

Hydra imports this module in every process it starts, so it imports nothing heavy.
"""

import contextlib
import copy
import functools
import importlib
import logging
import os
import shutil
import signal
import threading
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.plugins import Plugins
from hydra.plugins.sweeper import Sweeper
from hydra.types import HydraContext, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from uamdac import interrupts
from uamdac.errors import UamdacError, one_line
from uamdac.sweep import JOBS, grid

TARGET = "hydra_plugins.uamdac_sweeper.sweeper.UamdacSweeper"
LAUNCHER_LOGGERS = ("hydra_plugins.hydra_joblib_launcher", "hydra_plugins.hydra_submitit_launcher")
"""Loggers that list every launched job's overrides (shown with ``verbose``)."""


class SweepInterrupted(UamdacError):
    """Ctrl-C (or SIGTERM) on a sweep; the message says how far it got and how to resume."""

    def __init__(self, message: str, signum: int) -> None:
        super().__init__(message)
        self.signum = signum


class SweepLaunchFailed(UamdacError):
    """The launcher could not run the jobs (a cluster that refused them, …)."""


@dataclass
class FiguresConf:
    """How the sweep figures are drawn (each ``null`` is inferred from the swept keys)."""

    x: str | None = None
    """Horizontal axis (heatmap columns, line x); default: the first swept key."""
    y: str | None = None
    """Heatmap rows and one line per value; default: the second swept key. ``policy`` draws
    one line per policy."""
    metrics: list[str] | None = None
    """Columns of results.parquet drawn; default: served, shortfall, mean_utilization, waste."""
    policy: str | None = None
    """The policy whose rows are drawn; default: dynamic when present."""
    where: dict[str, str] = field(default_factory=dict)
    """Keep only rows whose column equals the value (e.g. ``{mode: flush_enforced}``); the
    ``mode`` shown defaults to the runs' ``evaluate.mode``."""
    extra: list[str] = field(default_factory=list)
    """Further figures drawn from the table, by name (``uamdac.plots.EXTRA_FIGURES``), e.g.
    ``forecast_degradation`` for the forecast sweep."""


@dataclass
class UamdacSweeperConf:
    _target_: str = TARGET
    params: dict[str, str] | None = None
    """``key: value`` sweeps declared in a config (a sweep file); the command line adds to
    them and wins on the same key."""
    figures: FiguresConf = field(default_factory=FiguresConf)
    max_runs: int = 10_000
    """A grid with more runs is refused before anything launches (a mistyped step)."""
    runs_per_job: int | None = None
    """Runs that make one launched job's share (a job whose share is done takes over runs no
    job has started); ``null``: one job per worker (``hydra.launcher.n_jobs``)."""
    resume: bool = False
    """Run into a ``hydra.sweep.dir`` that holds a different grid, keeping the runs whose
    overrides match (a folder holding the same grid is always resumed)."""
    replicate: list[str] | None = None
    """Swept keys averaged into ``summary.parquet`` (mean, std, n, 95 % CI); ``null``: every
    swept seed (a key named ``seed``)."""
    quiet: bool = False
    """Print nothing but errors (``--quiet``)."""
    verbose: bool = False
    """List every run's overrides as it launches, and the launcher's own lines (``--verbose``)."""


ConfigStore.instance().store(
    group="hydra/sweeper", name="uamdac", node=UamdacSweeperConf, provider="uamdac"
)


def _preload(sweep_dir: Path, workers: int, patience: float = 10.0) -> None:
    """Import the table and figure stack (pandas, pyarrow, matplotlib: ~1 s) once the first
    ``workers`` jobs have started (each writes its ``.jobs/<job>.pid``), or after ``patience``
    seconds. Started earlier, its imports hold the parent's interpreter lock while the
    launcher's threads start the workers, and they start 0.25 s later."""
    deadline = time.monotonic() + patience
    while len(list((sweep_dir / JOBS).glob("*.pid"))) < workers and time.monotonic() < deadline:
        time.sleep(0.05)
    with contextlib.suppress(Exception):
        importlib.import_module("uamdac.sweep.gather")
        importlib.import_module("uamdac.plots")


def _quote(text: str) -> str:
    """``text`` as one quoted override value."""
    return "'" + text.replace("\\", "\\\\").replace("'", "\\'") + "'"


class UamdacSweeper(Sweeper):
    """Colon ranges, a guarded grid, one claimed folder, queued runs, all of them run, one
    results table."""

    def __init__(
        self,
        params: dict[str, str] | None = None,
        figures: Any = None,
        max_runs: int = 10_000,
        runs_per_job: int | None = None,
        resume: bool = False,
        replicate: Any = None,
        quiet: bool = False,
        verbose: bool = False,
    ) -> None:
        def plain(value: Any) -> Any:
            return OmegaConf.to_container(value) if OmegaConf.is_config(value) else value

        self.params = dict(plain(params) or {})
        self.figures = dict(plain(figures) or {})
        self.max_runs, self.runs_per_job, self.resume = max_runs, runs_per_job, resume
        self.replicate = plain(replicate)
        self.quiet, self.verbose = quiet, verbose
        self.hydra_context: HydraContext | None = None
        self.config: DictConfig | None = None
        self.launcher: Any = None

    def setup(self, *, hydra_context: HydraContext, task_function: TaskFunction,
              config: DictConfig) -> None:  # fmt: skip
        self.hydra_context, self.config = hydra_context, config
        self.launcher = Plugins.instance().instantiate_launcher(
            hydra_context=hydra_context, task_function=task_function, config=config
        )

    def say(self, text: str) -> None:
        if not self.quiet:
            print(text, flush=True)

    def workers(self) -> int:
        """How many jobs the launcher runs at once."""
        assert self.config is not None
        for key in ("n_jobs", "array_parallelism"):
            value = OmegaConf.select(self.config, f"hydra.launcher.{key}")
            if isinstance(value, int):
                return value if value > 0 else os.cpu_count() or 1
        return 1

    def check_launcher(self) -> None:
        """Refuse, before anything is written, a launcher that cannot start: a worker count of
        0, or the SLURM launcher where there is no SLURM (no ``srun``)."""
        assert self.config is not None
        target = str(OmegaConf.select(self.config, "hydra.launcher._target_", default=""))
        for key in ("n_jobs", "array_parallelism"):
            value = OmegaConf.select(self.config, f"hydra.launcher.{key}", default=None)
            if isinstance(value, int) and not isinstance(value, bool) and value == 0:
                raise grid.GridError(f"hydra.launcher.{key}: must be a worker count >= 1 (or "
                                     "-1: every core), got 0")  # fmt: skip
        if target.endswith("SlurmLauncher") and shutil.which("srun") is None:
            raise grid.GridError(
                "hydra/launcher=slurm: no SLURM on this machine (srun is not on the PATH); "
                "launch from the cluster's login node, or try hydra/launcher=slurm_local here"
            )

    def validate(self, the_grid: grid.Grid, parser: OverridesParser) -> None:
        """Every value of the grid composes before anything launches: a plain value is set on a
        copy of the composed config (a typo'd key or a wrong type fails there, in
        milliseconds); a group choice or an addition is composed by the config loader. A
        combination that only fails together fails as its own run, recorded in
        results.parquet."""
        from uamdac.compose import unknown_key

        assert self.config is not None and self.hydra_context is not None
        probe = copy.deepcopy(self.config)
        groups = list(self.config.hydra.runtime.choices.keys())
        for dim in the_grid.dims:
            for override in parser.parse_overrides(list(dim)):
                if not grid.plain(override, groups):
                    composed = self.hydra_context.config_loader.load_sweep_config(
                        self.config, [override.input_line]
                    )
                    with read_write(composed), open_dict(composed):
                        composed.pop("hydra", None)
                    if (wrong := unknown_key(composed)) is not None:
                        raise grid.GridError(wrong)
                    continue
                try:
                    with read_write(probe):
                        OmegaConf.update(probe, override.key_or_group, override.value(),
                                         merge=True)  # fmt: skip
                except Exception as exc:
                    reason = str(exc).strip().splitlines()[0]
                    raise grid.GridError(f"{override.input_line}: {reason}") from None

    def folder(self, the_grid: grid.Grid, names: dict[int, str]) -> Path:
        """The claimed sweep folder; one resumed with another grid drops the earlier grid's
        runs that this one does not reuse, and says so."""
        from uamdac.sweep import folders

        assert self.config is not None
        configured = OmegaConf.to_container(self.config.hydra.sweep, resolve=False)["dir"]
        timestamped = "${now:" in str(configured)
        identity = {"grid": the_grid.digest(), "runs": the_grid.size, "swept": the_grid.swept,
                    "folders": [names[n] for n in sorted(names)]}  # fmt: skip
        asked = Path(self.config.hydra.sweep.dir)
        before = None if timestamped else folders.read_state(asked)
        folder = folders.claim(asked, timestamped, identity, self.resume)
        if before and before.get("grid") != identity["grid"]:
            removed = folders.drop_runs(folder, before, identity["folders"])
            if removed:
                self.say(f"[sweep] {folder} held another grid: removed its {len(removed)} runs "
                         "this grid does not have")  # fmt: skip
        return folder

    def sweep(self, arguments: list[str]) -> Any:
        from uamdac.sweep import folders, progress, records  # gather (pandas) waits: _preload
        from uamdac.sweep.job import write_queue

        assert self.config is not None and self.hydra_context is not None
        interrupts.started()  # a Ctrl-C lost while Hydra composed: before the folder is claimed
        started = time.monotonic()
        for name in LAUNCHER_LOGGERS:
            logging.getLogger(name).setLevel(logging.INFO if self.verbose else logging.WARNING)
        if self.runs_per_job is not None and self.runs_per_job < 1:
            raise grid.GridError(
                f"hydra.sweeper.runs_per_job: must be >= 1 or null, got {self.runs_per_job}"
            )
        self.check_launcher()
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        texts = [f"{k}={v}" for k, v in self.params.items()] + list(arguments)
        the_grid = grid.build(parser.parse_overrides(texts), self.config, self.max_runs)
        self.validate(the_grid, parser)
        runs = list(enumerate(the_grid.points()))
        pattern = OmegaConf.to_container(self.config.hydra.sweep, resolve=False)["subdir"]
        names = folders.run_names(str(pattern), runs, self.config.hydra.job)
        sweep_dir = self.folder(the_grid, names)
        try:
            moved = [] if sweep_dir == Path(self.config.hydra.sweep.dir) else [
                f"hydra.sweep.dir={_quote(str(sweep_dir))}"]  # fmt: skip
            with read_write(self.config), open_dict(self.config):
                self.config.hydra.sweep.dir = str(sweep_dir)
            OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
            progress.reset(sweep_dir)
            todo, changed = [], {}
            for num, overrides in runs:
                if records.is_complete(sweep_dir / names[num], overrides=overrides):
                    progress.mark(sweep_dir, records.Outcome(num, "skipped"))
                else:
                    todo.append((num, overrides))
                    for name in records.changed_inputs(sweep_dir / names[num], overrides):
                        changed.setdefault(name, []).append(num)
            if changed:
                rerun = sorted({n for nums in changed.values() for n in nums})
                files = ", ".join(Path(name).name or name for name in list(changed)[:3])
                more = f" and {len(changed) - 3} more" if len(changed) > 3 else ""
                self.say(f"[sweep] {len(rerun)} runs run again: their input files changed "
                         f"since they ran ({files}{more})")  # fmt: skip
            queued, starts = grid.queue(todo, self.workers(), self.runs_per_job)
            write_queue(sweep_dir, queued, starts, names)
            # each run writes its own .hydra folder (uamdac.sweep.job.run_one); a job's own
            # (its first run's config again, Hydra's settings) would cost the job 40 ms
            launched = [[*queued[start][1], *moved, f"hydra.sweep.subdir={JOBS}/{k}",
                         "hydra.output_subdir=null"] for k, start in enumerate(starts)]  # fmt: skip
            if self.verbose:
                for num, overrides in todo:
                    self.say(f"#{num} : {' '.join(overrides)}")
            where = f" into {sweep_dir}" if moved else ""
            self.say(f"[sweep] {len(runs)} runs ({len(runs) - len(todo)} complete already) in "
                     f"{len(starts)} jobs on {self.workers()} workers{where}")  # fmt: skip
            mode = progress.mode_for(self.quiet)
            # the parent only waits while the jobs run: load what gathering and drawing need
            started_first = min(len(starts), self.workers())
            threading.Thread(target=_preload, args=(sweep_dir, started_first), daemon=True,
                             name="sweep-preload").start()  # fmt: skip
            from uamdac.sweep.job import stop_workers

            stop = functools.partial(stop_workers, sweep_dir, grace=0.0)
            # on Ctrl-C loky ends its workers' trees with pgrep, which the same Ctrl-C (sent to
            # the whole process group) can end first: its warning says nothing, the parent
            # has ended them itself (stop)
            warnings.filterwarnings("ignore", "Failed to kill subprocesses", UserWarning)
            from uamdac.sweep import warm

            if launched:  # the launcher's workers are forked from the warm server (warm.start)
                warm.used()
            else:
                warm.stop()
            with progress.watch(sweep_dir, len(runs), mode), interrupts.on_signal(stop):
                try:
                    returns = self.launcher.launch(launched, initial_job_idx=0) if launched else []
                except (UamdacError, KeyboardInterrupt):
                    raise
                except Exception as exc:  # the launcher itself (its jobs' errors are returned)
                    raise SweepLaunchFailed(
                        f"hydra/launcher: the launcher failed: {one_line(exc)}; nothing ran "
                        f"(resume with hydra.sweep.dir={sweep_dir})"
                    ) from None
            outcomes = progress.ended(sweep_dir)
            lost: str | None = None
            for ret in returns:
                try:
                    for outcome in ret.return_value or []:
                        outcomes[outcome.run] = outcome
                except Exception as exc:  # the whole job failed (e.g. its config)
                    lost = lost or one_line(exc)
            for num, _ in todo if lost else ():  # runs no job ran: the failed job's reason
                outcomes.setdefault(num, records.Outcome.failed(num, lost))
            from uamdac.sweep import gather

            return gather.finish(sweep_dir, runs, names, outcomes, the_grid.swept, self.figures,
                                 self.replicate, time.monotonic() - started,
                                 say=self.say)  # fmt: skip
        except KeyboardInterrupt as exc:  # Ctrl-C, or SIGTERM (uamdac.interrupts.Terminated)
            interrupts.ignore_more()
            from uamdac.sweep.job import stop_workers

            stop_workers(sweep_dir)  # within a second, and none keeps this process waiting
            done = len(progress.ended(sweep_dir))
            signum = signal.SIGTERM if isinstance(exc, interrupts.Terminated) else signal.SIGINT
            what = "terminated (SIGTERM)" if signum == signal.SIGTERM else "interrupted"
            raise SweepInterrupted(
                f"{what}: {done} of {len(runs)} runs ended in {sweep_dir}; run the same "
                f"command with hydra.sweep.dir={sweep_dir} to resume",
                signum,
            ) from None
        finally:
            folders.release(sweep_dir)
