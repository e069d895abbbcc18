"""A whole run in-process on the seeded default day: the paper's structure and its invariants."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from conftest import compose_cfg

from uamdac.app import typed_config
from uamdac.pipeline import run

TIMING = ["build_seconds", "solve_seconds"]


@pytest.fixture(scope="module")
def default_tables():
    return run(typed_config(compose_cfg()))


def by_policy(tables):
    return tables.summary.set_index("policy")


def test_dynamic_objective_equals_its_evaluated_score(default_tables):
    m = default_tables.metrics.set_index("policy").loc["dynamic"]
    assert m["status"] == "optimal" and m["gap"] == 0
    assert m["objective"] == pytest.approx(m["solver_objective"], abs=1e-6)
    assert m["objective"] == pytest.approx(
        m["shortfall"] + 0.1 * m["deactivations"] + 0.01 * m["waste"]
    )
    assert m["flush_violations"] == 0


def test_dynamic_beats_every_baseline_as_the_paper_reports(default_tables):
    s = by_policy(default_tables)
    dyn = s.loc["dynamic"]
    for baseline in ("fixed_split", "fixed_asymmetric", "greedy"):
        assert dyn["waste"] < s.loc[baseline, "waste"] / 2.5  # several times less waste
        assert dyn["objective"] <= s.loc[baseline, "objective"] + 1e-9
        assert dyn["mean_utilization"] > s.loc[baseline, "mean_utilization"]
    assert dyn["deactivations"] < s.loc["greedy", "deactivations"] / 3
    # dynamic and greedy are close on shortfall; fixed 50/50 is far behind
    assert abs(dyn["shortfall"] - s.loc["greedy", "shortfall"]) <= 0.25 * dyn["shortfall"]
    assert s.loc["fixed_split", "shortfall"] > 2 * dyn["shortfall"]


def test_fixed_baselines_are_scored_exactly(default_tables):
    s = by_policy(default_tables)
    assert s.loc["fixed_split", "deactivations"] == 0
    # 04-12 5/1 -> 12-19 1/5 -> 19-24 3/3: 4 then 2 lanes deactivated
    assert s.loc["fixed_asymmetric", "deactivations"] == 6
    # each reversal breaks the tau=2 flush budget for two slots
    assert s.loc["fixed_asymmetric", "flush_violations"] == 4


def test_tables_are_tidy_and_balanced(default_tables):
    sched = default_tables.schedule
    assert len(sched) == 4 * 2 * 120
    assert (sched["served"] + sched["shortfall"] == sched["demand"]).all()
    assert (sched["served"] + sched["waste"] == sched["capacity"]).all()
    demand_total = default_tables.demand["aircraft"].sum()
    for _, part in sched.groupby("policy"):
        assert part["demand"].sum() == demand_total
    metrics = default_tables.metrics
    for column in ("lanes", "capacity", "tau", "corridor.lanes", "policy.c_u", "demand.seed",
                   "solver", "status", "gap", "build_seconds", "solve_seconds"):  # fmt: skip
        assert column in metrics.columns
    assert list(metrics["policy"]) == ["dynamic", "fixed_split", "fixed_asymmetric", "greedy"]


def test_the_same_config_gives_the_same_tables(default_tables):
    again = run(typed_config(compose_cfg()))
    for name in ("demand", "schedule"):
        pd.testing.assert_frame_equal(getattr(default_tables, name), getattr(again, name))
    pd.testing.assert_frame_equal(
        default_tables.metrics.drop(columns=TIMING), again.metrics.drop(columns=TIMING)
    )


@pytest.mark.parametrize("seed", range(6))
def test_milp_never_above_a_flush_feasible_baseline(seed):
    # Baselines that respect (2) are feasible MILP schedules, so the optimum can't be worse.
    cfg = compose_cfg(
        [f"demand.seed={seed}", f"corridor.lanes={4 + seed % 4}", f"corridor.tau={seed % 4}"]
    )
    s = run(typed_config(cfg)).summary.set_index("policy")
    for baseline, row in s.drop(index="dynamic").iterrows():
        if row["flush_violations"] == 0:
            assert s.loc["dynamic", "objective"] <= row["objective"] + 1e-9, baseline
    assert s.loc["fixed_split", "flush_violations"] == 0


def test_a_corridor_set_solves_each_corridor():
    # the profile day gives every corridor of the set its own demand
    tables = run(typed_config(compose_cfg(["demand=profile", "corridor=pair"])))
    dyn = tables.metrics[tables.metrics["policy"] == "dynamic"].set_index("corridor")
    assert set(dyn.index) == {"CC-SV", "TV-SF"}
    assert (dyn["status"] == "optimal").all()
    np.testing.assert_allclose(dyn["objective"], dyn["solver_objective"], atol=1e-6)
    assert dyn.loc["TV-SF", "lanes"] == 4 and dyn.loc["TV-SF", "tau"] == 1
