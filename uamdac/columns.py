"""The column dictionary of every parquet table uamdac writes, and the one conform step
applied to a table as it is written (:func:`conform`, called by
:func:`uamdac.files.write_parquet`).

Conventions:

* **Categorical** dtype for the low-cardinality text columns (:data:`CATEGORICAL`, and every
  text-valued config column ``group.key``), with the categories in order of first appearance,
  so the policies keep the order the run scored them in.
* **One string dtype** (pandas' ``str``, missing values NaN) for every other text column.
* **No duplicated columns**: a config value appears once, as ``group.key``; in metrics rows
  ``corridor.lanes``, ``corridor.aircraft_per_lane`` and ``corridor.tau`` are the row's
  corridor's own values (its override, else the shared one).
* **Fractions** (``shortfall_rate``, ``mean_utilization``, ``gap``, a terminal's
  ``utilization``) are stored as fractions in
  [0, 1]; the printed tables, figures and REPORT.md show them as percentages.

The docs page "Columns" is generated from :data:`COLUMNS` by :func:`markdown`; a test fails on
a column a run or sweep writes that is not documented here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd


@dataclass(frozen=True)
class Column:
    tables: tuple[str, ...]
    unit: str
    description: str


TABLES = {
    "demand": "aircraft demand F per corridor, direction and slot",
    "schedule": "every policy's lane schedule, scored per corridor, direction and slot",
    "metrics": "per evaluation mode, policy and corridor: totals, solves and the config",
    "results": "a sweep's metrics rows of every run, with the run's number and status",
    "trips": "trip-level demand: every addressable trip and its UAM alternative (the trips that "
    "reach the network: on a corridor, at a vertiport inside the horizon; never the rest of a "
    "Replica export, which is counted per reason in the log and provenance.json)",
    "flights": "trip-level demand: every dispatched aircraft",
    "passengers": "trip-level demand: every trip's outcome under each policy and mode",
    "terminals": "terminal operations per mode, policy, region and slot (finite terminals)",
    "summary": "a replicated sweep: per grid point, mode, policy, corridor and metric, the "
    "statistics over the replicates",
    "classes": "per mode, policy, corridor, direction and priority class (a run with more than "
    "one class): the day's demand, service and passengers",
    "events": "per mode, policy and event (a run with events; event=all: every event): what "
    "the event cost and did inside its window",
    "event_rows": "the events table as read (a run with events), in slots",
    "scenario_scores": "a run with scenarios: per mode, policy and held-out scenario, the "
    "network totals of the policy's lanes on that scenario's demand",
    "scenario_summary": "a run with scenarios: per mode, policy, metric and statistic, the "
    "statistic of the held-out distribution with its 95 % interval",
    "value_of_information": "a run with scenarios: per scenario set (planning, held_out), the "
    "values of stochastic planning WS, RP, EEV, EVPI and VSS",
    "risk_frontier": "a run with risk.frontier: per omega and scenario set, the stochastic "
    "plan's expected objective and CVaR",
    "lanes": "python -m uamdac.fly: per mode, policy, corridor, physical lane and slot, the "
    "lane's identity",
    "flown": "python -m uamdac.fly: every aircraft BlueSky flew, planned against flown",
    "conflicts": "python -m uamdac.fly: every pair of aircraft in loss of separation, once per "
    "loss",
    "fly_summary": "python -m uamdac.fly: per mode and policy flown, the counts and delays",
}
"""Table name (``<name>.parquet``) -> what one row holds."""

_S, _M = ("schedule",), ("metrics", "results")
_SM = ("schedule", "metrics", "results")
_SMC = (*_SM, "classes")
_TM = ("terminals",)
_SS, _SU, _VI = ("scenario_scores",), ("scenario_summary",), ("value_of_information",)
_T, _F, _P = ("trips",), ("flights",), ("passengers",)
_L, _FL, _C, _FS = ("lanes",), ("flown",), ("conflicts",), ("fly_summary",)
_FLY = ("lanes", "flown", "conflicts", "fly_summary")

COLUMNS: dict[str, Column] = {
    # keys
    "mode": Column(
        (
            "schedule",
            "metrics",
            "results",
            "passengers",
            "trips",
            "terminals",
            "summary",
            "classes",
            "events",
            *_FLY,
        ),
        "category",
        "evaluation mode: as_scheduled (schedules scored as written, the paper's convention) "
        "or flush_enforced (reversed lanes stay dark for their flush). In trips.parquet: the "
        "source's travel mode (e.g. PRIVATE_AUTO).",
    ),
    "policy": Column(
        (
            "schedule",
            "metrics",
            "results",
            "passengers",
            "terminals",
            "summary",
            "classes",
            "events",
            *_FLY,
        ),
        "category",
        "dynamic, dynamic_uncoupled, dynamic_dayahead, fixed_split, fixed_asymmetric, greedy or "
        "rolling.",
    ),
    "corridor": Column(
        (
            "demand",
            "schedule",
            "metrics",
            "results",
            "flights",
            "summary",
            "classes",
            "event_rows",
            *_L,
            *_FL,
            *_C,
        ),
        "category",
        "corridor name (conflicts.parquet: `A|B` for a loss between two corridors).",
    ),
    "direction": Column(
        ("demand", "schedule", "flights", "passengers", "classes", "event_rows", *_FL),
        "category",
        "direction of travel, e.g. CC->SV.",
    ),
    "slot": Column(
        ("demand", "schedule", "terminals", *_L, *_FL),
        "slot",
        "slot index from horizon.start, 0-based.",
    ),
    "time": Column(
        ("demand", "schedule", "terminals", *_L), "HH:MM", "clock time at which the slot starts."
    ),
    # demand and schedule
    "aircraft": Column(("demand",), "aircraft / slot", "aircraft demand F of the slot."),
    "lanes": Column(_S, "lanes", "active lanes y in this direction and slot."),
    "activated": Column(_S, "lanes", "lanes switched on at this slot (max(0, y_t − y_t−1))."),
    "deactivated": Column(_S, "lanes", "lanes switched off at this slot (max(0, y_t−1 − y_t))."),
    "capacity": Column(_S, "aircraft / slot", "capacity K·y of the slot."),
    "demand": Column(_SMC, "aircraft", "demand F (per slot, or summed over the day)."),
    "served": Column(
        (*_SMC, *_SS), "aircraft", "aircraft served: min(F, K·y), per slot or summed."
    ),
    "shortfall": Column(
        (*_SMC, *_SS),
        "aircraft",
        "demand not served: lane_shortfall + terminal_shortfall + diverted.",
    ),
    "lane_shortfall": Column(_SM, "aircraft", "demand the lanes could not carry: max(0, F − K·y)."),
    "terminal_shortfall": Column(
        _SM, "aircraft", "flights the lanes could carry but a full terminal turned away."
    ),
    "available": Column(_S, "lanes", "lanes usable in the slot: L, unless a closure leaves fewer."),
    "diverted": Column(
        (*_SM, "classes", "events"),
        "aircraft",
        "aircraft that entered a lane an event then cut (policy.preemption): they leave the "
        "corridor, so they count as shortfall; in schedule rows at their entry slot.",
    ),
    "event_cost": Column(
        _M,
        "weighted",
        "objective (1) of the policy on the day with its events minus the same policy on the "
        "same day without them (the corridor's share).",
    ),
    "passengers_diverted": Column(_M, "passengers", "passengers on flights an event diverted."),
    "passengers_spilled": Column(
        ("classes",), "passengers", "captured passengers of the class who did not fly."
    ),
    "event": Column(("events", "event_rows"), "category", "the event's name (all: every event)."),
    "kind": Column(
        ("events", "event_rows", *_C),
        "category",
        "events: closure, capacity, surge or mission; conflicts.parquet: the loss's kind, "
        "head-on (one lane, opposite ways), in-trail (one lane, the same way), adjacent-lane "
        "(two lanes of a corridor) or crossing (two corridors).",
    ),
    "corridors": Column(("events",), "text", "the event's corridors, space-separated."),
    "cost": Column(
        ("events",),
        "weighted",
        "objective (1) with the event minus the same policy's on the day without events.",
    ),
    "start": Column(("events", "event_rows"), "HH:MM", "the window's first slot's start."),
    "end": Column(("events", "event_rows"), "HH:MM", "the window's end (exclusive)."),
    "start_slot": Column(("event_rows",), "slot", "the window's first slot."),
    "end_slot": Column(("event_rows",), "slot", "the slot after the window's last."),
    "announced_slot": Column(
        ("events", "event_rows"),
        "slot",
        "the first slot whose plan may use the event (-1: known before the day).",
    ),
    "shortfall_in_window": Column(
        ("events",), "aircraft", "shortfall on the event's corridors inside its window."
    ),
    "missions": Column(("events",), "aircraft", "the event's mission flights."),
    "missions_served": Column(("events",), "aircraft", "mission flights served in their slot."),
    "recovery_slots": Column(
        ("events",),
        "slots",
        "from the event's end until the shortfall rate is within one point of the undisturbed "
        "day's.",
    ),
    "waste": Column((*_SM, *_SS), "aircraft-slots", "unused capacity: max(0, K·y − F)."),
    "flushing": Column(_S, "lanes", "lanes of the corridor inside their flush window."),
    "flush_excess": Column(
        _S, "lanes", "by how much the slot breaks the flush budget (2); 0 when it holds."
    ),
    # metrics
    "region_a": Column(_M, "category", "the corridor's endpoint a (its a→b direction first)."),
    "region_b": Column(_M, "category", "the corridor's endpoint b."),
    "transit_slots": Column(
        _M, "slots", "slots from a flight's entry at one end of the corridor to its arrival."
    ),
    "activations": Column(_M, "count", "lane activations over the day."),
    "deactivations": Column((*_M, *_SS), "count", "lane deactivations over the day."),
    "shortfall_rate": Column(_M, "fraction (0–1)", "shortfall / demand."),
    "mean_utilization": Column(
        _M, "fraction (0–1)", "mean of served / (K·y) over the slots with y > 0."
    ),
    "flush_violations": Column(_M, "count", "corridor-slots that break the flush budget (2)."),
    "objective": Column(
        (*_M, *_SS),
        "weighted",
        "c_u·shortfall + c_s·deactivations + c_w·waste, as the evaluator scores.",
    ),
    "solver": Column(_M, "category", "dp, highs, or none (a rule-based policy)."),
    "status": Column(
        _M,
        "category",
        "solve status (optimal, feasible, ok for a rule); in results, failed for a failed run.",
    ),
    "termination": Column(_M, "category", "the solver's termination condition."),
    "component": Column(
        _M, "text", "the coupled component (corridors sharing a finite terminal) solved together."
    ),
    "iterations": Column(_M, "count", "decomposition iterations of the corridor's solve."),
    "solver_objective": Column(_M, "weighted", "the objective the solver reported."),
    "bound": Column(_M, "weighted", "the solver's dual bound."),
    "gap": Column(_M, "fraction (0–1)", "relative gap |objective − bound| / |objective|."),
    "build_seconds": Column(_M, "s", "model build time of the corridor's solves."),
    "solve_seconds": Column(_M, "s", "solver time of the corridor's solves."),
    "addressable_trips": Column(_M, "trips", "trips between the regions (trip-level demand)."),
    "positive_advantage_trips": Column(_M, "trips", "addressable trips that gain from UAM."),
    "passengers_captured": Column(_M, "passengers", "trips the market capture p_c takes."),
    "passengers_spilled_dispatch": Column(
        _M, "passengers", "captured passengers who waited W slots at the vertiport and drove."
    ),
    "passengers_spilled_corridor": Column(
        _M, "passengers", "dispatched passengers whose flight found no corridor capacity."
    ),
    "passengers_spilled_terminal": Column(
        _M, "passengers", "dispatched passengers whose flight a full terminal turned away."
    ),
    "passengers_served": Column(_M, "passengers", "passengers who flew."),
    "person_hours_saved": Column(
        _M, "person-hours / day", "driving time minus door-to-door time, summed over trips."
    ),
    "mean_door_to_door_minutes": Column(
        _M, "min", "mean door-to-door time of the captured passengers."
    ),
    "mean_door_to_door_minutes_no_uam": Column(
        _M, "min", "mean driving time of the captured passengers (no UAM)."
    ),
    "mean_door_to_door_minutes_all_trips": Column(
        _M, "min", "mean door-to-door time over every addressable trip."
    ),
    "mean_door_to_door_minutes_all_trips_no_uam": Column(
        _M, "min", "mean driving time over every addressable trip."
    ),
    # terminals
    "region": Column(_TM, "category", "the terminal's region."),
    "departures": Column(_TM, "aircraft / slot", "served departures from the region."),
    "arrivals": Column(_TM, "aircraft / slot", "served arrivals (entered transit_slots before)."),
    "operations": Column(_TM, "aircraft / slot", "departures + arrivals."),
    "ops_per_slot": Column(_TM, "aircraft / slot", "the terminal's capacity (missing: unlimited)."),
    "utilization": Column(_TM, "fraction (0–1)", "operations / ops_per_slot."),
    # summary (replicated sweeps)
    "metric": Column(
        ("summary", *_SU),
        "category",
        "the metrics.parquet column summarised (scenario_summary: the scenario_scores column).",
    ),
    "statistic": Column(_SU, "category", "mean, std, p90, p95 or cvar (CVaR at risk.alpha)."),
    "value": Column(
        (*_SU, "event_rows"),
        "as the metric",
        "in scenario_summary: the statistic over the held-out scenarios; in event_rows: the "
        "event's usable lanes, K, or aircraft per slot (see Events).",
    ),
    "mean": Column(("summary",), "as the metric", "mean over the replicates."),
    "std": Column(("summary",), "as the metric", "sample standard deviation."),
    "n": Column(
        ("summary", *_SU), "count", "replicates that finished (scenario_summary: scenarios)."
    ),
    "ci_low": Column(
        ("summary", *_SU),
        "as the metric",
        "lower end of the 95 % interval: Student's t for a mean, the percentile bootstrap "
        "(1,000 resamples of the scenarios) for std, p90, p95 and cvar.",
    ),
    "ci_high": Column(("summary", *_SU), "as the metric", "upper end of the 95 % interval."),
    # scenarios (docs/uncertainty.md)
    "scenario": Column(_SS, "index", "the held-out scenario's index in its draw."),
    "served_passengers": Column(
        _SS,
        "passengers",
        "served aircraft × the scenario's passengers per aircraft (the mean load of the "
        "flights behind it, per corridor and direction; missing for aircraft-level demand).",
    ),
    "heldout_objective_mean": Column(
        _M, "weighted", "the corridor's objective (1) averaged over the held-out scenarios."
    ),
    "heldout_objective_cvar": Column(
        _M,
        "weighted",
        "CVaR at risk.alpha of the corridor's own objective over the held-out scenarios (the "
        "network's is in scenario_summary; a sweep figure summing corridors adds CVaRs).",
    ),
    "planning_objective_mean": Column(
        _M, "weighted", "the corridor's objective (1) averaged over the planning scenarios."
    ),
    "planning_objective_cvar": Column(
        _M, "weighted", "CVaR at risk.alpha of the corridor's objective over the planning set."
    ),
    "omega": Column(("risk_frontier",), "fraction (0–1)", "risk.weight of the frontier point."),
    "expected": Column(("risk_frontier",), "weighted", "the plan's expected objective on the set."),
    "cvar": Column(("risk_frontier",), "weighted", "the plan's CVaR at risk.alpha on the set."),
    "set": Column(
        (*_VI, "risk_frontier"),
        "category",
        "planning (the set the plans were made on) or held_out.",
    ),
    "scenarios": Column(_VI, "count", "scenarios in the set."),
    "ws": Column(_VI, "weighted", "wait-and-see: the mean of each scenario's own optimum."),
    "rp": Column(_VI, "weighted", "the stochastic plan's expected objective."),
    "eev": Column(
        _VI, "weighted", "the expected plan's (made on the mean scenario) expected objective."
    ),
    "evpi": Column(_VI, "weighted", "expected value of perfect information: rp − ws."),
    "vss": Column(_VI, "weighted", "value of the stochastic solution: eev − rp."),
    # results (sweeps)
    "run": Column(("results",), "index", "the run's job number in the sweep."),
    "run_dir": Column(("results",), "path", "the run's folder, relative to the sweep folder."),
    "config_hash": Column(("results",), "hex", "digest of the run's config and source (resume)."),
    "run_seconds": Column(("results",), "s", "wall time of the run."),
    "error": Column(("results",), "text", "the one-line error of a failed run, else missing."),
    # trips (trip-level demand)
    "passenger_id": Column(("trips", "passengers"), "id", "the trip's index in trips.parquet."),
    "activity_id": Column(_T, "id", "the trip's id in the source."),
    "person_id": Column(_T, "id", "the traveller's id in the source."),
    "travel_purpose": Column(_T, "category", "the trip's purpose (Replica's names)."),
    "start_time": Column(_T, "text", "local start time with its time zone, as in the source."),
    "start_minute": Column(_T, "min", "start time in minutes after midnight."),
    "duration_minutes": Column(_T, "min", "driving time (door to door without UAM)."),
    "distance_miles": Column(_T, "mi", "driving distance."),
    "origin_bgrp": Column(_T, "id", "origin census block group (12-digit FIPS)."),
    "origin_bgrp_lat": Column(_T, "°", "origin block-group latitude."),
    "origin_bgrp_lng": Column(_T, "°", "origin block-group longitude."),
    "destination_bgrp": Column(_T, "id", "destination census block group (12-digit FIPS)."),
    "destination_bgrp_lat": Column(_T, "°", "destination block-group latitude."),
    "destination_bgrp_lng": Column(_T, "°", "destination block-group longitude."),
    "origin_region": Column(_T, "category", "region of the trip's origin."),
    "destination_region": Column(_T, "category", "region of the trip's destination."),
    "origin_vertiport": Column(
        ("trips", "flights", "passengers"), "category", "the vertiport the trip flies from."
    ),
    "destination_vertiport": Column(
        ("trips", "flights", "passengers"), "category", "the vertiport the trip flies to."
    ),
    "first_mile_minutes": Column(_T, "min", "access time to the origin vertiport."),
    "flight_minutes": Column(_T, "min", "processing, climb, cruise and descent."),
    "last_mile_minutes": Column(_T, "min", "egress time from the destination vertiport."),
    "uam_minutes": Column(_T, "min", "door-to-door time with UAM (no waiting)."),
    "advantage_minutes": Column(_T, "min", "duration_minutes − uam_minutes."),
    "capture_rank": Column(_T, "rank", "order in which the capture rule takes trips."),
    "captured": Column(("trips", "passengers"), "bool", "taken by the market capture p_c."),
    "class": Column(
        ("demand", "trips", "flights", "passengers", "classes", "event_rows"),
        "category",
        "priority class (policy.class_weights; standard unless a table or demand.class_shares "
        "says otherwise); an aircraft carries one class. Empty in trips.parquet for a trip "
        "not captured that the input gives no class.",
    ),
    # flights
    "flight_id": Column(("flights", "passengers"), "id", "the flight's index in flights.parquet."),
    "dispatch_slot": Column(_F, "slot", "slot in which the aircraft left the vertiport."),
    "entry_minute": Column(_F, "min", "minute after midnight it enters the corridor."),
    "entry_slot": Column(_F, "slot", "slot in which it enters the corridor (its demand slot)."),
    "passengers": Column(_F, "passengers", "passengers on board."),
    # passengers
    "arrival_slot": Column(_P, "slot", "slot of arrival at the vertiport (captured only)."),
    "outcome": Column(
        _P,
        "category",
        "not_captured, served, spilled_dispatch, spilled_corridor, spilled_terminal or "
        "spilled_diverted.",
    ),
    "spill_reason": Column(_P, "category", "why a spilled passenger drove (wait, closed, …)."),
    "drive_minutes": Column(_P, "min", "the trip's driving time."),
    "door_to_door_minutes": Column(_P, "min", "the trip's door-to-door time under the policy."),
    # flying a plan (uamdac.fly)
    "lane": Column(
        (*_L, *_FL),
        "lane",
        "physical lane, 0 … L−1 across the corridor; lane 0 is on the "
        "right of a→b, lane L−1 on the right of b→a.",
    ),
    "state": Column(
        _L,
        "category",
        "forward (a→b), reverse (b→a), flushing (stopped carrying a direction "
        "less than tau slots ago) or idle.",
    ),
    "early": Column(
        _L,
        "bool",
        "the lane carries a direction before its flush from the opposite one ended "
        "(an early reversal: the schedule breaks (2) here).",
    ),
    "reversal": Column(
        _L, "bool", "the lane starts carrying the opposite of the direction it last carried."
    ),
    "aircraft_id": Column(_FL, "id", "BlueSky callsign, U0, U1, … in order of planned entry."),
    "planned_entry_minute": Column(
        _FL, "min", "minute after midnight the plan has it enter its lane."
    ),
    "planned_exit_minute": Column(
        _FL, "min", "planned entry + the lane's length at dispatch.cruise_kmh."
    ),
    "flown_entry_minute": Column(_FL, "min", "minute BlueSky had it at its lane's entry."),
    "flown_exit_minute": Column(
        _FL, "min", "minute BlueSky had it at its lane's end (NaN: never got there)."
    ),
    "delay_s": Column(_FL, "s", "flown_exit_minute − planned_exit_minute, in seconds."),
    "aircraft_a": Column(_C, "id", "one aircraft of the pair (flown.parquet's aircraft_id)."),
    "aircraft_b": Column(_C, "id", "the other aircraft of the pair."),
    "lane_a": Column(_C, "lane", "aircraft_a's lane."),
    "lane_b": Column(_C, "lane", "aircraft_b's lane."),
    "direction_a": Column(_C, "category", "aircraft_a's direction of travel."),
    "direction_b": Column(_C, "category", "aircraft_b's direction of travel."),
    "loss_start_minute": Column(_C, "min", "minute after midnight the loss began."),
    "loss_end_minute": Column(_C, "min", "minute it ended."),
    "min_distance_m": Column(_C, "m", "closest horizontal distance of the pair in the loss."),
    "along_km": Column(_C, "km", "where along the corridor (from its a end) the pair was closest."),
    "window": Column(_FS, "HH:MM-HH:MM", "the clock window flown (--window)."),
    "flights": Column(_FS, "count", "aircraft planned in the window (flown.parquet rows)."),
    "arrived": Column(_FS, "count", "aircraft that reached their lane's end."),
    "losses": Column(_FS, "count", "pairs in loss of separation (conflicts.parquet rows)."),
    "head_on": Column(_FS, "count", "losses of kind head-on."),
    "in_trail": Column(_FS, "count", "losses of kind in-trail."),
    "adjacent_lane": Column(_FS, "count", "losses of kind adjacent-lane."),
    "crossing": Column(_FS, "count", "losses of kind crossing."),
    "early_reversals": Column(
        _FS, "count", "lanes reversed before their flush ended, in the window's slots."
    ),
    "reversals": Column(_FS, "count", "lane reversals in the window's slots."),
    "mean_delay_s": Column(_FS, "s", "mean of delay_s."),
    "max_delay_s": Column(_FS, "s", "largest absolute delay_s."),
    "wall_seconds": Column(
        _FS,
        "s",
        "wall time BlueSky took to fly the scenario; 0 where "
        "an earlier row's scenario had the same commands (flown once).",
    ),
}
"""Column name -> the tables that hold it, its unit and its meaning."""

CONFIG_PREFIXES = (
    "demand.", "dispatch.", "corridor.", "policy.", "forecast.", "solver.", "evaluate.",
    "horizon.", "network.", "events.", "scenarios.", "risk.", "airspace.",
)  # fmt: skip
"""Config columns ``group.key`` (metrics and results): every scalar config value of the run
(see the configuration reference), plus ``demand.source``, ``forecast.name`` and
``solver.name``, the options chosen for those groups."""

SWEPT_PREFIX = "swept."
"""Swept-value columns ``swept.<key>`` (results): the value each run's override set on a
swept key, beside the config column ``<key>`` with what the run used."""

CATEGORICAL = frozenset(name for name, column in COLUMNS.items() if column.unit == "category")
"""Low-cardinality text columns, written as categoricals."""


STR = pd.StringDtype(na_value=np.nan)
"""pandas' one string dtype (``str``: missing values are NaN)."""


PER_CLASS = {
    "class_shortfall.": (_M, "shortfall of the class named after the dot (a run with classes)."),
    "shortfall_in_window.": (("events",), "shortfall_in_window of the class after the dot."),
}
"""Columns with one entry per priority class: prefix -> (tables, meaning)."""


def documented(name: str) -> bool:
    """Whether ``name`` has an entry (a config column or a column per class is documented by
    its prefix)."""
    return name in COLUMNS or name.startswith((*CONFIG_PREFIXES, SWEPT_PREFIX, *PER_CLASS))


def _is_text(series: pd.Series) -> bool:
    if isinstance(series.dtype, pd.CategoricalDtype):
        return False
    if pd.api.types.is_string_dtype(series.dtype):
        return True
    if series.dtype == object:
        values = series.dropna()
        return len(values) > 0 and values.map(type).eq(str).all()
    return False


def conform(frame: pd.DataFrame) -> pd.DataFrame:
    """A copy of ``frame`` with uamdac's dtype conventions: :data:`CATEGORICAL` columns and
    text-valued config columns as categoricals (categories in order of first appearance),
    every other text column as pandas' one ``str`` dtype. Values are never changed."""
    out = frame.copy(deep=False)
    for name, dtype in frame.dtypes.items():
        if isinstance(dtype, pd.CategoricalDtype) or not (
            pd.api.types.is_object_dtype(dtype) or pd.api.types.is_string_dtype(dtype)
        ):
            continue  # only text is converted
        series = out[name]
        categorical = name in CATEGORICAL or name.startswith((*CONFIG_PREFIXES, SWEPT_PREFIX))
        if not _is_text(series):
            continue
        if categorical:
            # object text is factorized as it is (cheaper than through the string dtype);
            # pd.NA strings go through the one string dtype first
            if series.dtype == object:
                series = series.to_numpy()
            elif series.dtype != STR:
                series = series.astype(STR)
            codes, first = pd.factorize(series)  # categories in order of first appearance
            kind = pd.CategoricalDtype(pd.Index(first, dtype=STR))
            out[name] = pd.Categorical.from_codes(codes, dtype=kind)
        elif series.dtype != STR:
            out[name] = series.astype(STR)
    out.attrs = dict(frame.attrs)
    return out


def markdown() -> str:
    """The docs page: one table per parquet file, then the config columns."""
    lines = [
        "# Columns",
        "",
        "Generated from `uamdac/columns.py` (do not edit here). Every table is written with "
        "one dtype convention: categorical for the low-cardinality text columns, pandas' "
        "`str` for other text; fractions are stored in [0, 1] and shown as percentages in "
        "the printed tables, figures and REPORT.md.",
        "",
    ]
    for table, what in TABLES.items():
        lines += [f"## `{table}.parquet`", "", f"One row: {what}.", ""]
        lines += ["| column | unit | meaning |", "|---|---|---|"]
        for name, column in COLUMNS.items():
            if table in column.tables:
                lines.append(f"| `{name}` | {column.unit} | {column.description} |")
        for prefix, (tables, meaning) in PER_CLASS.items():
            if table in tables:
                lines.append(f"| `{prefix}<class>` | aircraft | {meaning} |")
        if table in ("metrics", "results"):
            lines.append(
                "| `group.key` | as configured | every scalar config value of the run, e.g. "
                "`corridor.lanes`, `demand.pc`; `demand.source`, `forecast.name` and "
                "`solver.name` name the options chosen. In metrics rows, `corridor.lanes`, "
                "`corridor.aircraft_per_lane` and `corridor.tau` are the row's corridor's own "
                "values. |"
            )
        if table == "results":
            lines.append(
                "| `swept.<key>` | as configured | a sweep's value of each swept key as its "
                "override set it (`swept.corridor.lanes`, `swept.network`), whatever the run "
                "used: on a network whose corridor has its own lanes, `corridor.lanes` holds "
                "the corridor's own value and `swept.corridor.lanes` the swept one. The sweep "
                "figures and summary.parquet group by these values (summary.parquet names "
                "them by their key). |"
            )
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    print(markdown())
