"""What one Hydra job does: typed config → :func:`uamdac.pipeline.run` → files → a printed table.

Bad input never escapes as a traceback: every :class:`UamdacError` becomes one line on stderr
and a non-zero exit code, and because tables are only written after the whole run succeeded,
a failed run leaves no table behind.
"""

from __future__ import annotations

import logging
import sys
from dataclasses import replace
from pathlib import Path

from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from uamdac.config import Config, load_config
from uamdac.demand import AirspaceDemand
from uamdac.errors import ConfigError, UamdacError
from uamdac.passengers import format_passengers
from uamdac.pipeline import Tables, format_summary, run, write_tables

log = logging.getLogger(__name__)

EXIT_BAD_INPUT = 2


def error_key(exc: BaseException) -> str | None:
    """The config key a Hydra or OmegaConf error names, if any."""
    cause = exc.__cause__ if isinstance(exc.__cause__, OmegaConfBaseException) else None
    return getattr(cause or exc, "full_key", None) or None


def one_line(exc: BaseException) -> str:
    """One line for a Hydra or OmegaConf error: the key, the reason, and what the user typed."""
    cause = exc.__cause__ if isinstance(exc.__cause__, OmegaConfBaseException) else None
    source = cause or exc
    lines = [line.strip() for line in str(source).strip().splitlines() if line.strip()]
    reason = lines[0] if lines else type(source).__name__
    key = getattr(source, "full_key", None)
    if "Available options" in str(exc):
        options = str(exc).split("Available options", 1)[1].split("Config search path")[0]
        names = [w.strip() for w in options.splitlines()[1:] if w.strip()]
        reason += f" (available: {', '.join(names)})"
    if cause is not None:
        typed = str(exc).strip().splitlines()[0]
        reason += f" ({typed[0].lower() + typed[1:]})" if typed else ""
    return f"{key}: {reason}" if key else reason


def typed_config(cfg: DictConfig | Config) -> Config:
    """:func:`load_config` with OmegaConf's own errors (e.g. a missing mandatory value) turned
    into one-line :class:`ConfigError` messages naming the key."""
    try:
        return load_config(cfg)
    except OmegaConfBaseException as exc:
        key = getattr(exc, "full_key", None) or "config"
        message = str(exc).strip().splitlines()[0]
        raise ConfigError(f"{key}: {message}") from None


def produce(
    config: Config, outdir: Path | None, sweep: bool, demand: AirspaceDemand | None = None
) -> tuple[Tables, list[Path]]:
    """Run ``config`` and write its tables (and figures) into ``outdir`` (nothing when it is
    ``None``). The command line, a sweep's runs and :func:`uamdac.run` all end here. Figures and the
    trip-level tables default to on for a single run and off in a ``sweep``, and a null
    ``solver.workers`` means two corridor-solving workers in a single run, one in a sweep."""
    figures = config.evaluate.figures if config.evaluate.figures is not None else not sweep
    trips = config.evaluate.trip_tables if config.evaluate.trip_tables is not None else not sweep
    if config.solver.workers is None:  # recorded in metrics.parquet as the count used
        solver = replace(config.solver, workers=config.solver.worker_count(sweep))
        config = replace(config, solver=solver)
    tables = run(config, demand=demand, trip_tables=trips or outdir is None)
    if outdir is None:
        return tables, []
    written = write_tables(tables, outdir, trip_tables=trips)
    if figures:
        from uamdac import plots

        written += plots.write_run_figures(tables, outdir)
    return tables, written


def execute(cfg: DictConfig | Config, outdir: Path) -> int:
    """Run one job into ``outdir``; return the process exit code."""
    try:
        config = typed_config(cfg)
        tables, written = produce(config, outdir, sweep=False)
    except UamdacError as exc:
        print(f"uamdac: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(format_summary(tables.summary))
    if passengers := format_passengers(tables.summary):
        print(passengers)
    print(f"outputs: {outdir} ({', '.join(p.name for p in written)})")
    return 0
