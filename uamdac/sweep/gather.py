"""The sweep's tables: ``results.parquet`` (every run's metrics rows, one ``status=failed`` row
per failed run), ``summary.parquet`` when a replicate key was swept (mean, standard deviation,
n and a 95 % confidence interval per grid point × mode × policy × corridor × metric), and the
call that draws the sweep figures (:func:`uamdac.plots.write_sweep_figures`)."""

from __future__ import annotations

import functools
import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from uamdac import provenance
from uamdac.errors import SweepFailed, one_line
from uamdac.files import drop_set, staged, write_parquet
from uamdac.results import RESULTS, SUMMARY
from uamdac.sweep import FIGURE_SET, SWEPT, records, swept_column
from uamdac.sweep.grid import Run, key_of
from uamdac.sweep.records import Outcome

RUN_COLUMNS = ("run", "run_dir", "config_hash", "run_seconds", "error")
"""Columns results.parquet adds to each run's metrics rows."""
NOT_SUMMARISED = ("run", "run_seconds", "lanes", "capacity", "tau", "solver_objective", "bound",
                  "gap", "build_seconds", "solve_seconds")  # fmt: skip
"""Numeric columns of results.parquet that are settings, identifiers or timings, not outcomes
(config columns, ``group.key``, are left out by their dot)."""


def typed_concat(frames: list[pd.DataFrame]) -> pd.DataFrame:
    """``pd.concat`` that keeps integer columns integer where failed rows leave gaps
    (nullable ``Int64`` instead of float)."""
    return with_int_gaps(pd.concat(frames, ignore_index=True), frames)


def with_int_gaps(out: pd.DataFrame, frames: Sequence[pd.DataFrame]) -> pd.DataFrame:
    """``out`` (``frames`` stacked) with every column that is integer in each of ``frames``
    that has a value, and has a gap in ``out``, as nullable ``Int64`` instead of float."""
    for column in out.columns[out.isna().any().to_numpy()]:  # only a gap can need the fix
        if _integer_where_set(column, frames):
            out[column] = out[column].astype("Int64")
    return out


def _integer_where_set(column: str, frames: Sequence[pd.DataFrame]) -> bool:
    """Whether ``column`` is integer in every frame where it holds a value, and in one at
    least (an integer column has no missing value: a row is a value)."""
    seen = False
    for frame in frames:
        if column not in frame:
            continue
        values = frame[column]
        if values.dtype.kind == "i":
            seen = seen or len(values) > 0
        elif values.notna().any():
            return False
    return seen


def override_columns(overrides: Sequence[str]) -> dict[str, Any]:
    """A run's swept values (and a failed run's config when it never composed): ``key=value``
    as typed by Hydra's parser."""
    out: dict[str, Any] = {}
    for text in overrides:
        parsed = _parsed(text)
        if parsed is not None:
            out[parsed[0]] = parsed[1]
    return out


@functools.lru_cache(maxsize=4096)
def _parsed(text: str) -> tuple[str, Any] | None:
    """``(key, value)`` of one override as Hydra's parser reads it (a grid's runs repeat each
    value: parsed once), ``None`` when it does not parse or its value is not a scalar."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        (override,) = OverridesParser.create().parse_overrides([text])
        value = override.value()
    except Exception:
        return None
    return (key_of(text), value) if isinstance(value, bool | int | float | str) else None


def with_columns(frame: pd.DataFrame, values: dict[str, Any]) -> pd.DataFrame:
    """``frame.assign(**values)`` (each value on every row, as its own column at the end), in
    one step rather than one column at a time: the same table, in a third of the time."""
    if frame.columns.isin(list(values)).any():
        return frame.assign(**values)
    extra = pd.DataFrame({k: [v] * len(frame) for k, v in values.items()}, index=frame.index)
    return pd.concat([frame, extra], axis=1)


def stacked(pieces: Sequence[tuple[pd.DataFrame, dict[str, Any]]]) -> pd.DataFrame | None:
    """What :func:`typed_concat` gives of every piece's ``with_columns(frame, values)``, in two
    steps rather than one per piece: the frames stacked, then each value's column built once
    (the card sweep's 40 runs: 0.03 s against 0.12 s). ``None`` where that need not be the same
    table: the frames' columns differ, a frame is empty, a value is named like a column, or a
    key's values differ in type from piece to piece (each piece's column would take a dtype of
    its own)."""
    if not pieces:
        return None
    columns, keys = list(pieces[0][0].columns), list(pieces[0][1])
    types = {k: type(v) for k, v in pieces[0][1].items()}
    if set(columns) & set(keys):
        return None
    for frame, values in pieces:
        if frame.empty or list(frame.columns) != columns or list(values) != keys:
            return None
        if any(type(v) is not types[k] for k, v in values.items()):
            return None
    frames = [frame for frame, _ in pieces]
    out = pd.concat(frames, ignore_index=True)
    extra = pd.DataFrame({k: [values[k] for frame, values in pieces for _ in range(len(frame))]
                          for k in keys}, index=out.index)  # fmt: skip
    return with_int_gaps(pd.concat([out, extra], axis=1), frames)


def gather(sweep_dir: Path, runs: Sequence[Run], names: dict[int, str],
           outcomes: dict[int, Outcome], swept: Sequence[str]) -> pd.DataFrame:  # fmt: skip
    """One table of every run of the grid: each complete run's metrics rows (as its job
    returned them, else read from its folder ``names[run]``), or one ``status=failed`` row with
    its error and config values; every run's rows carry its swept values (:data:`SWEPT`)."""
    parts: list[tuple[pd.DataFrame, dict[str, Any]] | pd.DataFrame] = []  # one per run, in order
    sweeps = set(swept)
    for num, overrides in runs:
        values = {f"{SWEPT}{k}": v for k, v in override_columns(overrides).items() if k in sweeps}
        outdir = sweep_dir / names[num]
        record = records.read_record(outdir) or {}
        run = {
            "run": num,
            "run_dir": os.path.relpath(outdir, sweep_dir),
            "config_hash": record.get("config_hash"),
            "run_seconds": record.get("seconds"),
        }
        outcome = outcomes.get(num)
        error = (outcome.error if outcome else None) or record.get("error")
        if record.get("status") == "ok" and records.files_intact(outdir, record.get("files")):
            try:
                metrics = outcome.metrics if outcome else None
                if metrics is None:  # a run skipped as complete, or from a file-based launcher
                    metrics = pd.read_parquet(outdir / "metrics.parquet")
                parts.append((metrics, {**values, **run, "error": None}))  # stacked below
                continue
            except Exception as exc:  # a file changed after its digest was taken
                error = f"metrics.parquet unreadable ({type(exc).__name__}); run it again"
        config = record.get("config") or override_columns(overrides)
        error = error or "the run left no record (its job ended before it)"
        parts.append(pd.DataFrame([{**config, **values, **run, "status": "failed",
                                    "error": error}]))  # fmt: skip
    finished = [part for part in parts if isinstance(part, tuple)]
    every = stacked(finished) if len(finished) == len(parts) else None
    if every is None:  # a failed run's row among them, or runs of different columns
        every = typed_concat([with_columns(*p) if isinstance(p, tuple) else p for p in parts])
    results = every.sort_values("run", kind="stable").reset_index(drop=True)
    ordered = ["run", *[c for c in results.columns if c not in RUN_COLUMNS], *RUN_COLUMNS[1:]]
    results = results[ordered]
    results.attrs["swept"] = [k for k in swept if f"{SWEPT}{k}" in results or k in results]
    return results


def replicate_keys(swept: Sequence[str], declared: Sequence[str] | None) -> list[str]:
    """The swept keys that are replications: ``declared`` (``hydra.sweeper.replicate``), else
    every swept seed (a key named ``seed``)."""
    if declared is not None:
        return [k for k in declared if k in swept]
    return [k for k in swept if k.rsplit(".", 1)[-1] == "seed"]


def summary(results: pd.DataFrame, replicate: Sequence[str]) -> pd.DataFrame:
    """Mean, std, n and 95 % interval of every outcome over the ``replicate`` keys, per grid
    point (the other swept keys) × mode × policy × corridor × metric."""
    from uamdac.replicates import summarise

    rows = results[results["status"] != "failed"]
    point = [swept_column(results, k) for k in results.attrs.get("swept", []) if k not in replicate]
    by = [*point, *[c for c in ("mode", "policy", "corridor") if c in rows.columns]]
    metrics = [
        c for c in rows.columns
        if "." not in c and c not in NOT_SUMMARISED and c not in by
        and pd.api.types.is_numeric_dtype(rows[c]) and not pd.api.types.is_bool_dtype(rows[c])
    ]  # fmt: skip
    out = summarise(rows, by, metrics)
    out = out.rename(columns={c: c.removeprefix(SWEPT) for c in point})  # a point: its values
    out.attrs["replicate"] = list(replicate)
    return out


def finish(
    sweep_dir: Path,
    runs: Sequence[Run],
    names: dict[int, str],
    outcomes: dict[int, Outcome],
    swept: Sequence[str],
    figures: dict[str, Any],
    replicate: Sequence[str] | None,
    seconds: float,
    say: Any = print,
) -> pd.DataFrame:
    """Write ``results.parquet`` (and ``summary.parquet``) and the sweep figures, say where
    they are, and raise :class:`SweepFailed` (after writing everything) when any run failed."""
    from uamdac.sweep.progress import clock

    results = gather(sweep_dir, runs, names, outcomes, swept)
    results.attrs["figures"] = {k: v for k, v in figures.items() if v is not None}
    reps = replicate_keys(results.attrs["swept"], replicate)
    results.attrs["replicate"] = reps
    info = provenance.sweep_record(results, time.time() - seconds)
    write_parquet(results, sweep_dir / RESULTS, info)
    provenance.write(sweep_dir, info)
    by_run = results.drop_duplicates("run").set_index("run")
    failed = by_run.index[by_run["status"] == "failed"].tolist()
    skipped = sum(1 for o in outcomes.values() if o.status == "skipped")
    say(f"sweep: {len(by_run)} runs ({len(by_run) - len(failed)} ok, {skipped} of them skipped "
        f"as already complete, {len(failed)} failed) in {clock(seconds)}")  # fmt: skip
    say(f"results: {sweep_dir / RESULTS} ({len(results)} rows)")
    if reps and len(failed) < len(by_run):
        table = summary(results, reps)
        write_parquet(table, sweep_dir / SUMMARY, info)
        say(f"summary: {sweep_dir / SUMMARY} (mean, std, n, 95 % CI over {', '.join(reps)})")
    else:  # an earlier grid's summary is not this one's
        (sweep_dir / SUMMARY).unlink(missing_ok=True)
    drawn = False
    if len(failed) < len(by_run) and results.attrs["swept"]:
        from uamdac import plots

        try:  # the figures are one set: they replace an earlier grid's
            with staged(sweep_dir, replaces=FIGURE_SET) as stage:
                paths = plots.write_sweep_figures(results, stage, workers=plots.processes())
            drawn = True
            say(f"figures: {sweep_dir} ({', '.join(p.name for p in paths)})")
        except Exception as exc:  # the tables are written: a figure never ends the sweep
            say(f"figures: not drawn: {one_line(exc)}")
    if not drawn:
        drop_set(sweep_dir, FIGURE_SET)
    if failed:
        logs = [str(sweep_dir / by_run.loc[n, "run_dir"] / "uamdac.log") for n in failed[:5]]
        more = f" and {len(failed) - 5} more" if len(failed) > 5 else ""
        raise SweepFailed(
            f"{len(failed)} of {len(by_run)} runs failed (runs {', '.join(map(str, failed))}); "
            f"logs: {', '.join(logs)}{more}; their errors are in {RESULTS} (column error)"
        )
    return results
