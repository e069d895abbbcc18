"""The common, policy-agnostic evaluator (paper §"Evaluation Metrics", DESIGN §5).

It never trusts a policy's own numbers: everything is recomputed from the schedule y and the
demand F. Per corridor, direction and slot: capacity K·y, served min(F, K·y), shortfall
max(0, F − K·y), waste max(0, K·y − F), activations and deactivations against the previous
slot (y0 before the first), and per corridor and slot the lanes still flushing and by how much
the slot breaks the flush budget (2). Mean utilization is the mean of served/(K·y) over slots
with y > 0, i.e. the paper's F/(K·y) capped at 1.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from uamdac.corridors import Corridor, Horizon
from uamdac.model import Weights

SLOT_COLUMNS = (
    "policy", "corridor", "direction", "slot", "time", "lanes", "activated", "deactivated",
    "capacity", "demand", "served", "shortfall", "waste", "flushing", "flush_excess",
)  # fmt: skip


def flushing_lanes(deactivated_total: np.ndarray, corridor: Corridor) -> np.ndarray:
    """Lanes inside their flush window at each slot: sum_{k=t-tau+1}^{t} (v_ij,k + v_ji,k),
    with the corridor's history standing in for k <= 0."""
    if corridor.tau == 0:
        return np.zeros_like(deactivated_total)
    series = np.concatenate([corridor.flushing_history(), deactivated_total])
    cumulative = np.concatenate([[0], np.cumsum(series)])
    end = np.arange(deactivated_total.size) + corridor.tau  # exclusive end in `series`
    return cumulative[end] - cumulative[end - corridor.tau]


def score_corridor(y: np.ndarray, F: np.ndarray, corridor: Corridor) -> dict[str, np.ndarray]:
    """Per-slot arrays for one corridor; direction-level arrays have shape (2, T)."""
    y = np.asarray(y, dtype=np.int64)
    capacity = corridor.capacity * y
    previous = np.concatenate([np.asarray(corridor.y0, np.int64)[:, None], y[:, :-1]], axis=1)
    deactivated = np.maximum(previous - y, 0)
    flushing = flushing_lanes(deactivated.sum(axis=0), corridor)
    return {
        "lanes": y,
        "activated": np.maximum(y - previous, 0),
        "deactivated": deactivated,
        "capacity": capacity,
        "demand": F,
        "served": np.minimum(F, capacity),
        "shortfall": np.maximum(F - capacity, 0),
        "waste": np.maximum(capacity - F, 0),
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
) -> pd.DataFrame:
    """The tidy per-slot table of one policy (the rows of ``schedule.parquet``)."""
    slots = np.arange(horizon.slots)
    clock = horizon.clock(slots)
    parts = []
    for corridor in corridors:
        scored = score_corridor(y[corridor.name], F[corridor.name], corridor)
        for d, label in enumerate(corridor.directions):
            parts.append(
                pd.DataFrame(
                    {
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
    """Totals per group: demand, served, shortfall, shortfall_rate, waste, activations,
    deactivations, mean_utilization, flush_violations (corridor-slots over budget), objective."""
    active = slots[slots["lanes"] > 0]
    utilization = (active["served"] / active["capacity"]).groupby([active[c] for c in by]).mean()
    over = slots[slots["flush_excess"] > 0].drop_duplicates([*by, "corridor", "slot"])
    sums = slots.groupby(by)[
        ["demand", "served", "shortfall", "waste", "activated", "deactivated"]
    ].sum()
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
