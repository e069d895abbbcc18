"""The common evaluator: balances, flush accounting on hand-made schedules, and an independent
loop-based recount."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import corridor, demand

from uamdac.corridors import Horizon
from uamdac.evaluate import aggregate, flushing_lanes, slot_table
from uamdac.model import Weights


def table(y, F, c):
    return slot_table("p", {c.name: np.asarray(y)}, {c.name: F}, (c,), Horizon(0, 10, F.shape[1]))


@pytest.mark.parametrize("seed", range(10))
def test_totals_balance_on_random_schedules(seed):
    rng = np.random.default_rng(seed)
    c = corridor(lanes=6, capacity=int(rng.integers(1, 8)), tau=int(rng.integers(0, 4)))
    F = rng.integers(0, 40, size=(2, 50))
    y = rng.integers(0, 4, size=(2, 50))
    rows = table(y, F, c)
    assert (rows["served"] + rows["shortfall"] == rows["demand"]).all()
    assert (rows["served"] + rows["waste"] == rows["capacity"]).all()
    assert (rows["capacity"] == c.capacity * rows["lanes"]).all()
    # lane evolution (3) holds with the recovered events
    for d in (0, 1):
        part = rows.iloc[d * 50 : (d + 1) * 50]
        prev = np.concatenate([[c.y0[d]], part["lanes"].to_numpy()[:-1]])
        np.testing.assert_array_equal(prev - part["deactivated"] + part["activated"], part["lanes"])


@pytest.mark.parametrize("seed", range(10))
def test_flushing_matches_a_direct_recount(seed):
    rng = np.random.default_rng(seed)
    tau = int(rng.integers(0, 5))
    history = tuple(int(x) for x in rng.integers(0, 3, size=int(rng.integers(0, 5))))
    c = corridor(lanes=6, tau=tau, history=history)
    v = rng.integers(0, 3, size=30)
    got = flushing_lanes(v, c)
    padded = list(history)
    for t in range(30):
        want = sum(
            v[k] if k >= 0 else (padded[k] if -k <= len(padded) else 0)
            for k in range(t - tau + 1, t + 1)
        )
        assert got[t] == want


def test_a_reversal_inside_the_flush_window_is_flagged_for_exactly_tau_slots():
    # L=2, tau=2: both lanes a->b at slot 0, both b->a at slot 1. Deactivating 2 lanes at slot 1
    # keeps them flushing at slots 1 and 2; with 2 lanes active the corridor holds 4 > L there.
    c = corridor(lanes=2, capacity=1, tau=2)
    y = [[2, 0, 0, 0], [0, 2, 2, 2]]
    rows = table(y, demand([2, 0, 0, 0], [0, 2, 2, 2]), c)
    first = rows[rows["direction"] == "X->Y"]
    np.testing.assert_array_equal(first["flushing"], [0, 2, 2, 0])
    np.testing.assert_array_equal(first["flush_excess"], [0, 2, 2, 0])
    totals = aggregate(rows, ["policy"], Weights())
    assert totals["flush_violations"].iloc[0] == 2
    assert totals["deactivations"].iloc[0] == 2
    assert totals["activations"].iloc[0] == 4


def test_aggregates_on_a_hand_scored_schedule():
    c = corridor(lanes=2, capacity=3, tau=1)
    F = demand([5, 1, 0], [0, 0, 4])
    y = [[2, 1, 0], [0, 0, 1]]
    totals = aggregate(table(y, F, c), ["policy"], Weights(1.0, 0.1, 0.01))
    row = totals.iloc[0]
    # capacities a->b 6, 3, 0; b->a 0, 0, 3
    assert row["served"] == 5 + 1 + 3
    assert row["shortfall"] == 1
    assert row["waste"] == 1 + 2
    assert row["deactivations"] == 2
    assert row["shortfall_rate"] == pytest.approx(1 / 10)
    # utilization over active (direction, slot): 5/6, 1/3, 3/3
    assert row["mean_utilization"] == pytest.approx((5 / 6 + 1 / 3 + 1) / 3)
    assert row["objective"] == pytest.approx(1 + 0.2 + 0.03)
    assert row["flush_violations"] == 0
