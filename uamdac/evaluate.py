"""The common, policy-agnostic evaluator (paper §"Evaluation Metrics", DESIGN §5).

It never trusts a policy's own numbers: everything is recomputed from the schedule y and the
demand F. Per corridor, direction and slot: capacity K·y, served x by the one served-flight
rule of every policy (:func:`uamdac.coupling.served_flights`: min(F, K·y) where no terminal
capacity is finite, else the largest total the terminal rows admit within it), shortfall
F − x split into lane shortfall max(0, F − K·y) and terminal shortfall min(F, K·y) − x,
waste K·y − x, activations and deactivations against the previous
slot (y0 before the first), and per corridor and slot the lanes still flushing and by how much
the slot breaks the flush budget (2). Mean utilization is the mean of served/(K·y) over slots
with y > 0, i.e. the paper's F/(K·y) capped at 1.

Every schedule is scored in two modes: ``as_scheduled`` (the paper's convention) and
``flush_enforced`` (first made physically realizable by :func:`enforce_flush`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from uamdac.config import EVALUATION_MODES
from uamdac.corridors import Corridor, Horizon
from uamdac.coupling import served_flights
from uamdac.results import Weights

SLOT_COLUMNS = (
    "mode", "policy", "corridor", "direction", "slot", "time", "lanes", "activated",
    "deactivated", "capacity", "demand", "served", "shortfall", "lane_shortfall",
    "terminal_shortfall", "waste", "flushing", "flush_excess",
)  # fmt: skip


def lane_events(y: np.ndarray, y0: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(activated, deactivated), shape (2, T): max(0, y_t - y_{t-1}) and max(0, y_{t-1} - y_t)
    with y0 before the first slot (the paper's evaluator recovers v this way)."""
    y = np.asarray(y, dtype=np.int64)
    previous = np.concatenate([np.asarray(y0, np.int64)[:, None], y[:, :-1]], axis=1)
    return np.maximum(y - previous, 0), np.maximum(previous - y, 0)


def flushing_lanes(deactivated_total: np.ndarray, corridor: Corridor) -> np.ndarray:
    """Lanes inside their flush window at each slot: sum_{k=t-tau+1}^{t} (v_ij,k + v_ji,k),
    with the corridor's history standing in for k <= 0."""
    if corridor.tau == 0:
        return np.zeros_like(deactivated_total)
    series = np.concatenate([corridor.flushing_history(), deactivated_total])
    cumulative = np.concatenate([[0], np.cumsum(series)])
    end = np.arange(deactivated_total.size) + corridor.tau  # exclusive end in `series`
    return cumulative[end] - cumulative[end - corridor.tau]


def split_room(requested: np.ndarray, room: int) -> np.ndarray:
    """Lanes granted to each direction's request when only ``room`` lanes are free: all of them
    if they fit, else shares of ``room`` proportional to the requests by largest remainder (a
    tie goes to the larger request, then to a→b)."""
    if requested.sum() <= room:
        return requested
    exact = requested * room / requested.sum()
    granted = np.floor(exact).astype(np.int64)
    order = np.lexsort((-requested, -(exact - granted)))
    granted[order[: room - granted.sum()]] += 1
    return granted


def enforce_flush(y: np.ndarray, corridor: Corridor) -> np.ndarray:
    """The lanes a schedule can really put in service, shape (2, T): ``flush_enforced`` mode.

    The paper is silent on a schedule that breaks (2); the decision taken, slot by slot:
    a lane in service that the schedule keeps stays in service; a lane in service that the
    schedule withdraws is deactivated and flushes for tau slots (v in (2)); a lane the schedule
    adds enters service only if y_ij + y_ji + flushing <= L leaves room for it, else it stays
    dark until a flush ends (when both directions add lanes into too little room, the room is
    shared by :func:`split_room`). The result is the largest counts <= y that respect (2), with
    the corridor's y0 and history before the first slot. A lane that never entered service
    needs no flush when the schedule withdraws it (an idle lane holds no aircraft), so the
    deactivations are those of the realized lanes; for a schedule that respects (2) nothing is
    dark and the result is y itself."""
    y = np.asarray(y, dtype=np.int64)
    realized = np.zeros_like(y)
    # realized deactivations, both directions summed, behind the tau-1 history slots; the flush
    # window of slot t is the tau entries ending at offset + t
    deactivated = np.concatenate([corridor.flushing_history(), np.zeros(y.shape[1], np.int64)])
    offset = deactivated.size - y.shape[1]
    previous = np.asarray(corridor.y0, np.int64)
    for t in range(y.shape[1]):
        kept = np.minimum(y[:, t], previous)
        deactivated[offset + t] = (previous - kept).sum()
        flushing = deactivated[offset + t - corridor.tau + 1 : offset + t + 1].sum()
        room = corridor.lanes - flushing - kept.sum()
        realized[:, t] = kept + split_room(y[:, t] - kept, room)
        previous = realized[:, t]
    return realized


def score_corridor(
    y: np.ndarray, F: np.ndarray, corridor: Corridor, served: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """Per-slot arrays for one corridor; direction-level arrays have shape (2, T). ``served``
    is the served-flight rule's x (default min(F, K y): no finite terminal capacity)."""
    y = np.asarray(y, dtype=np.int64)
    capacity = corridor.capacity * y
    lane_served = np.minimum(F, capacity)
    served = lane_served if served is None else served
    activated, deactivated = lane_events(y, corridor.y0)
    flushing = flushing_lanes(deactivated.sum(axis=0), corridor)
    return {
        "lanes": y,
        "activated": activated,
        "deactivated": deactivated,
        "capacity": capacity,
        "demand": F,
        "served": served,
        "shortfall": F - served,
        "lane_shortfall": F - lane_served,
        "terminal_shortfall": lane_served - served,
        "waste": capacity - served,
        "flushing": np.broadcast_to(flushing, y.shape),
        "flush_excess": np.broadcast_to(
            np.maximum(y.sum(axis=0) + flushing - corridor.lanes, 0), y.shape
        ),
    }


def slot_table(
    policy: str,
    y: dict[str, np.ndarray],
    F: dict[str, np.ndarray],
    corridors: tuple[Corridor, ...],
    horizon: Horizon,
    mode: str = "as_scheduled",
    capacity: dict[str, int] | None = None,
) -> pd.DataFrame:
    """The tidy per-slot table of one policy in one evaluation mode (rows of
    ``schedule.parquet``): ``as_scheduled`` scores y as written (the paper), ``flush_enforced``
    scores :func:`enforce_flush` of y; ``capacity`` holds the finite terminal capacities
    (region -> operations per slot) that the served-flight rule respects."""
    if mode not in EVALUATION_MODES:
        raise ValueError(f"unknown evaluation mode {mode!r}")
    slots = np.arange(horizon.slots)
    clock = horizon.clock(slots)
    lanes = {c.name: np.asarray(y[c.name], dtype=np.int64) for c in corridors}
    if mode == "flush_enforced":
        lanes = {c.name: enforce_flush(lanes[c.name], c) for c in corridors}
    served = served_flights(corridors, lanes, F, capacity) if capacity else {}
    parts = []
    for corridor in corridors:
        scored = score_corridor(
            lanes[corridor.name], F[corridor.name], corridor, served.get(corridor.name)
        )
        for d, label in enumerate(corridor.directions):
            parts.append(
                pd.DataFrame(
                    {
                        "mode": mode,
                        "policy": policy,
                        "corridor": corridor.name,
                        "direction": label,
                        "slot": slots,
                        "time": clock,
                        **{name: values[d] for name, values in scored.items()},
                    }
                )
            )
    return pd.concat(parts, ignore_index=True)[list(SLOT_COLUMNS)]


def aggregate(slots: pd.DataFrame, by: list[str], weights: Weights) -> pd.DataFrame:
    """Totals per group: demand, served, shortfall (lane_shortfall + terminal_shortfall),
    shortfall_rate, waste, activations, deactivations, mean_utilization, flush_violations
    (corridor-slots over budget), objective."""
    active = slots[slots["lanes"] > 0]
    utilization = (active["served"] / active["capacity"]).groupby([active[c] for c in by]).mean()
    over = slots[slots["flush_excess"] > 0].drop_duplicates([*by, "corridor", "slot"])
    sums = slots.groupby(by)[
        ["demand", "served", "shortfall", "lane_shortfall", "terminal_shortfall", "waste",
         "activated", "deactivated"]
    ].sum()  # fmt: skip
    out = sums.rename(columns={"activated": "activations", "deactivated": "deactivations"})
    out["shortfall_rate"] = (out["shortfall"] / out["demand"].replace(0, np.nan)).fillna(0.0)
    out["mean_utilization"] = utilization.reindex(out.index)
    out["flush_violations"] = over.groupby(by).size().reindex(out.index, fill_value=0)
    out["objective"] = (
        weights.c_u * out["shortfall"]
        + weights.c_s * out["deactivations"]
        + weights.c_w * out["waste"]
    )
    return out.reset_index()


def terminal_table(
    schedule: pd.DataFrame, corridors: tuple[Corridor, ...], capacity: dict[str, int]
) -> pd.DataFrame:
    """Terminal operations per mode, policy, region and slot (``terminals.parquet``): served
    departures in the slot plus served arrivals of flights that entered delta_e slots before,
    against the region's capacity (NaN where unlimited), for every region a corridor touches.
    The rows of a finite region are exactly the terminal rows of the MILP."""
    slots = int(schedule["slot"].max()) + 1
    parts = []
    keys = ["mode", "policy"]
    for (mode, policy), frame in schedule.groupby(keys, sort=False):
        served = frame.set_index(["corridor", "direction"])["served"]
        departures: dict[str, np.ndarray] = {}
        arrivals: dict[str, np.ndarray] = {}
        for c in corridors:
            for d, label in enumerate(c.directions):
                x = served.loc[(c.name, label)].to_numpy(dtype=float)
                origin, destination = (c.a, c.b) if d == 0 else (c.b, c.a)
                departures[origin] = departures.get(origin, np.zeros(slots)) + x
                late = np.zeros(slots)
                late[c.transit_slots :] = x[: max(slots - c.transit_slots, 0)]
                arrivals[destination] = arrivals.get(destination, np.zeros(slots)) + late
        for region in sorted(set(departures) | set(arrivals)):
            out = departures.get(region, np.zeros(slots))
            into = arrivals.get(region, np.zeros(slots))
            parts.append(
                pd.DataFrame(
                    {
                        "mode": mode,
                        "policy": policy,
                        "region": region,
                        "slot": np.arange(slots),
                        "time": frame["time"].to_numpy()[:slots],
                        "departures": out,
                        "arrivals": into,
                        "operations": out + into,
                        "ops_per_slot": float(capacity[region]) if region in capacity else np.nan,
                    }
                )
            )
    table = pd.concat(parts, ignore_index=True)
    table["utilization"] = table["operations"] / table["ops_per_slot"]
    return table
