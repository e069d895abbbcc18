"""One run: demand → policies → evaluate → passengers → tidy tables, as a plain function of a
config.

:func:`run` computes every table in memory and touches no file; :func:`write_tables` then
writes them atomically, so a run that fails leaves no partial table behind.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from uamdac.config import (
    EVALUATION_MODES,
    AutoConfig,
    Config,
    DpConfig,
    HighsConfig,
    config_columns,
)
from uamdac.corridors import setup
from uamdac.demand import AirspaceDemand, load_demand
from uamdac.dp import DpBackend
from uamdac.evaluate import aggregate, slot_table
from uamdac.files import write_parquet
from uamdac.model import HighsBackend
from uamdac.passengers import passenger_outcomes
from uamdac.policies import plan, weights_of
from uamdac.solvers import AutoBackend, Backend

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
    """Network-level totals per policy in ``evaluate.mode`` (the printed comparison; not
    written)."""
    extra: dict[str, pd.DataFrame] = field(default_factory=dict)

    def files(self) -> dict[str, pd.DataFrame]:
        return {
            "demand": self.demand,
            "schedule": self.schedule,
            "metrics": self.metrics,
            **self.extra,
        }


def make_backend(solver: Any) -> Backend:
    """The MILP backend selected by the ``solver`` group."""
    # AutoConfig is both a HighsConfig and a DpConfig, so it is matched first
    if isinstance(solver, AutoConfig):
        return AutoBackend(
            DpBackend(solver.max_transitions),
            HighsBackend(solver.time_limit_seconds, solver.mip_rel_gap, solver.threads),
        )
    if isinstance(solver, DpConfig):
        return DpBackend(solver.max_transitions)
    if isinstance(solver, HighsConfig):
        return HighsBackend(solver.time_limit_seconds, solver.mip_rel_gap, solver.threads)
    raise TypeError(f"no backend for solver config {type(solver).__name__}")


def run(
    config: Config,
    backend: Backend | None = None,
    demand: AirspaceDemand | None = None,
    trip_tables: bool = True,
) -> Tables:
    """Score every configured policy on the same demand. Pure: writes nothing. ``demand``
    skips loading it (a sweep passes the demand it shares between runs); without
    ``trip_tables`` the per-passenger table is not built (its metrics are)."""
    horizon, corridors = setup(config)
    if demand is None:
        demand = load_demand(config, horizon, corridors)
    backend = backend or make_backend(config.solver)
    outcomes = [
        plan(name, demand.F, corridors, horizon, config, backend) for name in config.policy.names
    ]
    schedule = pd.concat(
        [
            slot_table(o.policy, o.y, demand.F, corridors, horizon, mode)
            for mode in EVALUATION_MODES
            for o in outcomes
        ],
        ignore_index=True,
    )
    weights = weights_of(config)
    metrics = aggregate(schedule, ["mode", "policy", "corridor"], weights)

    by_name = {c.name: c for c in corridors}
    for column in ("lanes", "capacity", "tau"):
        metrics.insert(
            3, column, metrics["corridor"].map(lambda n, c=column: getattr(by_name[n], c))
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
    extra = dict(demand.tables)
    if demand.itinerary is not None:
        passengers, per_policy = passenger_outcomes(
            demand.itinerary, schedule, horizon, config.dispatch, table=trip_tables
        )
        if passengers is not None:
            extra["passengers"] = passengers
        metrics = metrics.merge(per_policy, on=["mode", "policy", "corridor"], how="left")
    for key, value in config_columns(config).items():
        metrics[key] = value
    order = {name: n for n, name in enumerate((*EVALUATION_MODES, *config.policy.names))}
    metrics = metrics.sort_values(["mode", "policy"], key=lambda s: s.map(order), kind="stable")

    shown = schedule[schedule["mode"] == config.evaluate.mode]
    summary = aggregate(shown, ["mode", "policy"], weights)
    seconds = (
        metrics[metrics["mode"] == config.evaluate.mode]
        .groupby("policy")[["build_seconds", "solve_seconds"]]
        .sum(min_count=1)
    )
    summary = summary.merge(seconds, on="policy", how="left")
    if demand.itinerary is not None:
        summary = summary.merge(
            per_policy.drop(columns="corridor"), on=["mode", "policy"], how="left"
        )
    summary = summary.sort_values("policy", key=lambda s: s.map(order), kind="stable")

    return Tables(
        demand=demand.frame(corridors, horizon),
        schedule=schedule,
        metrics=metrics.reset_index(drop=True),
        summary=summary.reset_index(drop=True),
        extra=extra,
    )


TRIP_TABLES = ("trips", "flights", "passengers")
"""The trip-level tables, written only when ``evaluate.trip_tables`` allows."""


def write_tables(tables: Tables, outdir: Path, trip_tables: bool = True) -> list[Path]:
    """Write every table of a run as ``<name>.parquet`` under ``outdir`` (without
    :data:`TRIP_TABLES` unless ``trip_tables``)."""
    outdir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, frame in tables.files().items():
        if name in TRIP_TABLES and not trip_tables:
            continue
        path = outdir / f"{name}.parquet"
        write_parquet(frame, path)
        written.append(path)
    return written


def format_summary(summary: pd.DataFrame) -> str:
    """The compact comparison table printed at the end of a run, under a line naming its mode
    (metrics.parquet holds both)."""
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
    mode = summary["mode"].iloc[0]
    note = {
        "as_scheduled": "schedules scored as written",
        "flush_enforced": "lanes reversed inside the flush window stay dark until it ends",
    }[mode]
    return f"evaluate.mode={mode}: {note}\n{view.to_string(index=False, na_rep='-')}"
