"""One run: demand → policies → evaluate → tidy tables, as a plain function of a config.

:func:`run` computes every table in memory and touches no file; :func:`write_tables` then
writes them atomically, so a run that fails leaves no partial table behind.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from uamdac.config import Config, HighsConfig
from uamdac.corridors import setup
from uamdac.demand import AirspaceDemand, load_demand
from uamdac.evaluate import aggregate, slot_table
from uamdac.files import write_parquet
from uamdac.model import HighsBackend
from uamdac.policies import plan, weights_of

log = logging.getLogger(__name__)

SOLVE_COLUMNS = (
    "solver", "status", "termination", "solver_objective", "bound", "gap",
    "build_seconds", "solve_seconds",
)  # fmt: skip


@dataclass(frozen=True)
class Tables:
    """Everything a run produces, as tidy frames keyed by the file they are written to."""

    demand: pd.DataFrame
    schedule: pd.DataFrame
    metrics: pd.DataFrame
    summary: pd.DataFrame
    """Network-level totals per policy (the printed comparison; not written)."""
    extra: dict[str, pd.DataFrame] = field(default_factory=dict)

    def files(self) -> dict[str, pd.DataFrame]:
        return {
            "demand": self.demand,
            "schedule": self.schedule,
            "metrics": self.metrics,
            **self.extra,
        }


def make_backend(solver: Any) -> HighsBackend:
    """The MILP backend selected by the ``solver`` group."""
    if isinstance(solver, HighsConfig):
        return HighsBackend(solver.time_limit_seconds, solver.mip_rel_gap, solver.threads)
    raise TypeError(f"no backend for solver config {type(solver).__name__}")


def config_columns(config: Config) -> dict[str, Any]:
    """Every scalar config value as ``group.key`` -> value (the columns a sweep pivots on)."""
    flat: dict[str, Any] = {
        "demand.source": type(config.demand).source,
        "solver.name": type(config.solver).name,
    }

    def walk(prefix: str, node: Any) -> None:
        for f in dataclasses.fields(node):
            value = getattr(node, f.name)
            key = f"{prefix}.{f.name}"
            if dataclasses.is_dataclass(value):
                walk(key, value)
            elif isinstance(value, bool | int | float | str):
                flat[key] = value

    for group in ("demand", "corridor", "policy", "solver", "evaluate", "horizon"):
        walk(group, getattr(config, group))
    return flat


def run(
    config: Config, backend: HighsBackend | None = None, demand: AirspaceDemand | None = None
) -> Tables:
    """Score every configured policy on the same demand. Pure: writes nothing. ``demand``
    skips loading it (a sweep passes the demand it shares between runs)."""
    horizon, corridors = setup(config)
    if demand is None:
        demand = load_demand(config, horizon, corridors)
    backend = backend or make_backend(config.solver)
    outcomes = [
        plan(name, demand.F, corridors, horizon, config, backend) for name in config.policy.names
    ]
    schedule = pd.concat(
        [slot_table(o.policy, o.y, demand.F, corridors, horizon) for o in outcomes],
        ignore_index=True,
    )
    weights = weights_of(config)
    metrics = aggregate(schedule, ["policy", "corridor"], weights)

    by_name = {c.name: c for c in corridors}
    for column in ("lanes", "capacity", "tau"):
        metrics.insert(
            2, column, metrics["corridor"].map(lambda n, c=column: getattr(by_name[n], c))
        )
    solves = {(o.policy, e): r for o in outcomes for e, r in o.solves.items()}
    rows = [solves.get((p, e)) for p, e in zip(metrics["policy"], metrics["corridor"], strict=True)]
    metrics["solver"] = [r.solver if r else "none" for r in rows]
    metrics["status"] = [r.status if r else "ok" for r in rows]
    metrics["termination"] = [r.termination if r else "n/a" for r in rows]
    for column, attr in (
        ("solver_objective", "objective"),
        ("bound", "bound"),
        ("gap", "gap"),
        ("build_seconds", "build_seconds"),
        ("solve_seconds", "solve_seconds"),
    ):
        metrics[column] = [getattr(r, attr) if r else np.nan for r in rows]
    for key, value in config_columns(config).items():
        metrics[key] = value
    order = {name: n for n, name in enumerate(config.policy.names)}
    metrics = metrics.sort_values("policy", key=lambda s: s.map(order), kind="stable")

    summary = aggregate(schedule, ["policy"], weights)
    seconds = metrics.groupby("policy")[["build_seconds", "solve_seconds"]].sum(min_count=1)
    summary = summary.merge(seconds, on="policy", how="left")
    summary = summary.sort_values("policy", key=lambda s: s.map(order), kind="stable")

    return Tables(
        demand=demand.frame(corridors, horizon),
        schedule=schedule,
        metrics=metrics.reset_index(drop=True),
        summary=summary.reset_index(drop=True),
        extra=demand.tables,
    )


def write_tables(tables: Tables, outdir: Path) -> list[Path]:
    """Write every table of a run as ``<name>.parquet`` under ``outdir``."""
    outdir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, frame in tables.files().items():
        path = outdir / f"{name}.parquet"
        write_parquet(frame, path)
        written.append(path)
    return written


def format_summary(summary: pd.DataFrame) -> str:
    """The compact comparison table printed at the end of a run."""
    view = pd.DataFrame(
        {
            "policy": summary["policy"],
            "shortfall": summary["shortfall"].round().astype(int),
            "shortfall %": (100 * summary["shortfall_rate"]).round(1),
            "waste": summary["waste"].round().astype(int),
            "deactivations": summary["deactivations"].astype(int),
            "utilization %": (100 * summary["mean_utilization"]).round(1),
            "served": summary["served"].round().astype(int),
            "flush viol.": summary["flush_violations"].astype(int),
            "objective": summary["objective"].round(2),
            "solve s": summary["solve_seconds"].round(3),
        }
    )
    return view.to_string(index=False, na_rep="-")
