"""What one Hydra job does: typed config → :func:`uamdac.pipeline.run` → files → a printed table.

No failure escapes as a traceback: every error (and Ctrl-C) becomes one line on stderr and a
non-zero exit code, and because a run's tables and figures are written as one set only after
the whole run succeeded, a failed run leaves no table behind.
"""

from __future__ import annotations

import logging
import os
import shutil
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from omegaconf import DictConfig

from uamdac import interrupts, provenance
from uamdac.compose import typed_config
from uamdac.config import Config
from uamdac.demand import AirspaceDemand
from uamdac.errors import SolveError, UamdacError, one_line
from uamdac.files import staged
from uamdac.geometry import Geometry
from uamdac.passengers import format_passengers
from uamdac.pipeline import Tables, format_summary, run, write_tables
from uamdac.uncertainty import format_scenarios

log = logging.getLogger(__name__)

EXIT_BAD_INPUT = 2
EXIT_FAILED = 1
EXIT_INTERRUPTED = 130
"""Ctrl-C (SIGINT); SIGTERM is 143 (:func:`uamdac.interrupts.exit_code`)."""
RUN_SET = ".uamdac-run.json"
"""The manifest of the files a run wrote into its folder: a later run into the same folder
replaces them as a whole (:func:`uamdac.files.staged`)."""
TRACEBACK_ENV = "UAMDAC_TRACEBACK"
"""Set to ``1`` by :func:`uamdac.__main__.cli` under ``HYDRA_FULL_ERROR=1``: unexpected
errors then keep their traceback."""


def produce(
    config: Config,
    outdir: Path | None,
    sweep: bool,
    demand: AirspaceDemand | None = None,
    geometry: Geometry | None = None,
    inputs: dict[str, str] | None = None,
) -> tuple[Tables, list[Path]]:
    """Run ``config`` and write its tables (and figures) into ``outdir`` (nothing when it is
    ``None``). The command line, a sweep's runs and :func:`uamdac.run` all end here. Figures and the
    trip-level tables default to on for a single run and off in a ``sweep``, and a null
    ``solver.workers`` means two corridor-solving workers in a single run, one in a sweep.
    ``demand``, ``geometry`` and ``inputs`` (:func:`uamdac.provenance.input_digests`) are the
    run's, when the caller has them already."""
    figures = config.evaluate.figures if config.evaluate.figures is not None else not sweep
    trips = config.evaluate.trip_tables if config.evaluate.trip_tables is not None else not sweep
    started, digest = provenance.now(), provenance.config_hash(config)
    if config.solver.workers is None:  # recorded in metrics.parquet as the count used
        solver = replace(config.solver, workers=config.solver.worker_count(sweep))
        config = replace(config, solver=solver)
    tables = run(config, demand=demand, trip_tables=trips or outdir is None, geometry=geometry)
    if outdir is None:
        return tables, []
    if inputs is None:
        inputs = provenance.input_digests(config)
    info = provenance.record(digest, started, inputs=inputs)
    reading = tables.extra["trips"].attrs.get("reading") if "trips" in tables.extra else None
    if reading is not None:  # a Replica day: its files, rows read and kept, dropped
        info["demand_reading"] = reading
    # tables, figures and provenance land together, or none does, and replace an earlier set
    with staged(outdir, replaces=RUN_SET) as stage:
        written = write_tables(tables, stage, trip_tables=trips, metadata=info)
        if figures:
            from uamdac import plots
            from uamdac.network import load_network

            written += plots.write_run_figures(tables, stage, load_network(config.network))
        if config.evaluate.fly:  # BlueSky flies the schedules (uamdac.fly, docs/fly.md)
            from uamdac.fly.run import fly_into

            written += fly_into(config, tables.schedule, stage, outdir / "bluesky", figures)
        written.append(provenance.write(stage, info))
    return tables, [outdir / path.name for path in written]


def execute(cfg: DictConfig | Config, outdir: Path, quiet: bool = False) -> int:
    """Run one job into ``outdir``; return the process exit code: 0, :data:`EXIT_BAD_INPUT`
    for bad input (an unwritable folder included), 1 for any other failure, 130 for Ctrl-C.
    Every failure is one line on stderr and leaves no table in ``outdir`` (a folder made for a
    run refused on bad input holds nothing but its log, and is removed; a run that failed or
    was interrupted while running keeps its log); an unexpected error's traceback is shown
    only under ``HYDRA_FULL_ERROR=1``. ``quiet`` (``--quiet``): errors only, no log lines or
    tables on the console."""
    if quiet:
        for handler in logging.getLogger().handlers:
            if type(handler) is logging.StreamHandler:
                handler.setLevel(logging.ERROR)
    written: list[Path] | None = None
    with interrupts.noting() as seen:
        try:
            config = typed_config(cfg)
            tables, written = produce(config, outdir, sweep=False)
            if seen:  # it landed where it was swallowed (a garbage collection): never lost
                raise KeyboardInterrupt
            if not quiet:
                print(format_summary(tables.summary))
                if passengers := format_passengers(tables.summary):
                    print(passengers)
                if scenarios := format_scenarios(tables.extra, config.evaluate.mode, config.risk):
                    print(scenarios)
        except BaseException as exc:
            code = failure(exc, seen, done=outdir if written is not None else None)
            if code == EXIT_BAD_INPUT:  # its log says no more than the one line did
                discard_if_empty(outdir)
            return code
    if not quiet:
        print(f"outputs: {outdir} ({', '.join(p.name for p in written)})")
    return 0


HYDRA_FILES = frozenset((".hydra", "uamdac.log"))
"""What Hydra puts in a run folder before uamdac's code runs."""


def discard_if_empty(outdir: Path) -> None:
    """Remove a run folder that holds only what Hydra put there for this failed run (its
    ``.hydra/`` and the log): no run's set, nothing of the user's."""
    try:
        names = {p.name for p in outdir.iterdir()}
    except OSError:
        return
    if names <= HYDRA_FILES and not (outdir / RUN_SET).exists():
        shutil.rmtree(outdir, ignore_errors=True)


def failure(exc: BaseException, seen: Sequence[int] = (), done: Path | None = None) -> int:
    """Print the one line of a failed run and return its exit code (``seen``: the signals
    that came while it ran; ``done``: the folder, when its tables were already written)."""
    if seen or isinstance(exc, KeyboardInterrupt):
        interrupts.ignore_more()
        name = interrupts.name_of(signum := interrupts.signal_of(exc, list(seen)))
        told = (f"after the run finished: its tables are complete in {done}" if done
                else "no table was written")  # fmt: skip
        print(f"uamdac: interrupted ({name}); {told}", file=sys.stderr)
        return interrupts.exit_code(signum)
    if isinstance(exc, UamdacError):
        print(f"uamdac: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_FAILED if isinstance(exc, SolveError) else EXIT_BAD_INPUT
    if os.environ.get(TRACEBACK_ENV) == "1" or not isinstance(exc, Exception):
        raise exc  # SystemExit and the like pass through
    print(f"uamdac: error: unexpected {one_line(exc)} (HYDRA_FULL_ERROR=1 shows the traceback)",
          file=sys.stderr)  # fmt: skip
    return EXIT_FAILED
