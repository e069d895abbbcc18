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


def metrics_of(tables, mode="as_scheduled"):
    return tables.metrics[tables.metrics["mode"] == mode]


def test_dynamic_objective_equals_its_evaluated_score(default_tables):
    m = metrics_of(default_tables).set_index("policy").loc["dynamic"]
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
    assert len(sched) == 2 * 5 * 2 * 120  # modes x policies x directions x slots
    assert (sched["served"] + sched["shortfall"] == sched["demand"]).all()
    assert (sched["served"] + sched["waste"] == sched["capacity"]).all()
    demand_total = default_tables.demand["aircraft"].sum()
    for _, part in sched.groupby(["mode", "policy"]):
        assert part["demand"].sum() == demand_total
    metrics = default_tables.metrics
    for column in ("corridor.aircraft_per_lane", "corridor.tau", "corridor.lanes", "policy.c_u",
                   "solver", "status", "gap", "build_seconds", "solve_seconds"):  # fmt: skip
        assert column in metrics.columns
    policies = ["dynamic", "fixed_split", "fixed_asymmetric", "greedy", "rolling"]
    assert list(metrics["policy"]) == policies * 2
    assert list(metrics["mode"]) == ["as_scheduled"] * 5 + ["flush_enforced"] * 5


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
    tables = run(typed_config(compose_cfg(["demand=profile", "network=pair"])))
    metrics = metrics_of(tables)
    dyn = metrics[metrics["policy"] == "dynamic"].set_index("corridor")
    assert set(dyn.index) == {"CC-SV", "TV-SF"}
    assert (dyn["status"] == "optimal").all()
    np.testing.assert_allclose(dyn["objective"], dyn["solver_objective"], atol=1e-6)
    assert dyn.loc["TV-SF", "corridor.lanes"] == 4 and dyn.loc["TV-SF", "corridor.tau"] == 1
    assert "lanes" not in dyn.columns  # one column per value: no `lanes` beside corridor.lanes


def test_enforcement_leaves_flush_feasible_schedules_and_corrects_the_flush_blind(default_tables):
    sched = default_tables.schedule
    columns = [c for c in sched.columns if c != "mode"]

    def rows(mode, policy):
        part = sched[(sched["mode"] == mode) & (sched["policy"] == policy)]
        return part[columns].reset_index(drop=True)

    for policy in ("dynamic", "rolling", "fixed_split"):  # they respect (2): unchanged
        pd.testing.assert_frame_equal(rows("flush_enforced", policy), rows("as_scheduled", policy))
    metrics = default_tables.metrics.set_index(["mode", "policy"])
    assert (metrics.loc["flush_enforced", "flush_violations"] == 0).all()
    for policy in ("greedy", "fixed_asymmetric"):  # flush-blind: lanes go dark, service drops
        enforced, written = (
            metrics.loc[("flush_enforced", policy)],
            metrics.loc[("as_scheduled", policy)],
        )
        assert written["flush_violations"] > 0
        assert enforced["served"] < written["served"]
        assert enforced["shortfall"] > written["shortfall"]
        assert (
            rows("flush_enforced", policy)["lanes"] <= rows("as_scheduled", policy)["lanes"]
        ).all()


def test_evaluate_mode_picks_the_printed_table():
    from uamdac.pipeline import format_summary

    config = typed_config(compose_cfg(["evaluate.mode=flush_enforced", "policy.names=[greedy]"]))
    tables = run(config)
    assert set(tables.metrics["mode"]) == {"as_scheduled", "flush_enforced"}  # both written
    assert list(tables.summary["mode"]) == ["flush_enforced"]
    assert tables.summary["flush_violations"].iloc[0] == 0
    printed = format_summary(tables.summary)
    assert printed.startswith("evaluate.mode=flush_enforced: lanes reversed inside")


def test_runs_of_a_process_share_demand_until_an_input_file_changes(tmp_path):
    import os

    from uamdac.compose import compose, typed_config
    from uamdac.demand.shared import SharedDemand
    from uamdac.geometry import setup

    path = tmp_path / "series.csv"
    path.write_text("corridor,direction,slot,aircraft\nCC-SV,CC->SV,3,5\n")
    shared = SharedDemand()

    def demand(*overrides):
        config = typed_config(compose(["demand=series", f"demand.path={path}", *overrides]))
        geometry = setup(config)
        return shared(config, geometry.horizon, geometry.corridors, geometry.network)

    first, was_shared = demand()
    assert not was_shared and first.F["CC-SV"][0, 3] == 5
    assert demand("corridor.lanes=8", "policy.c_s=0.2")[0] is first  # lanes, weights: shared
    path.write_text("corridor,direction,slot,aircraft\nCC-SV,CC->SV,3,7\n")
    os.utime(path, ns=(1, 1))  # another version even within the clock's resolution
    again, was_shared = demand()
    assert not was_shared and again.F["CC-SV"][0, 3] == 7
    assert shared.loaded == 2


def test_runs_sharing_a_demand_get_its_tables_conformed_and_an_edit_stays_the_callers():
    import uamdac

    first = uamdac.run(["corridor.lanes=4", "policy.names=[greedy]"])
    trips = first.extra["trips"]
    assert isinstance(trips["corridor"].dtype, pd.CategoricalDtype)  # as the file holds it
    trips["captured"] = False  # the caller's own frame
    second = uamdac.run(["corridor.lanes=6", "policy.names=[greedy]"])
    assert second.extra["trips"] is not trips and second.extra["trips"]["captured"].any()
    assert second.extra["trips"]["passenger_id"].equals(trips["passenger_id"])


def test_a_table_converts_to_the_arrow_table_pyarrow_makes_of_it(default_tables):
    """``uamdac.files.arrow_table`` builds a column layout it has seen twice column by column:
    every table of a run and a frame of every dtype it builds itself (nulls in floats, a
    categorical and text) give pyarrow's own table, on the first two frames of a layout (the
    second with other values: the one checked) and on later ones, empty too; a dtype it does
    not build (``Int64``) and a frame with ``attrs`` (which pyarrow writes into the pandas
    metadata) stay with pyarrow."""
    import pyarrow as pa

    from uamdac import files
    from uamdac.columns import conform

    edge = pd.DataFrame(
        {
            "x": [1.5, np.nan, 3.0],
            "f32": np.array([0.5, 1.0, np.nan], np.float32),
            "n": np.array([1, 2, 3], np.int32),
            "u": np.array([7, 8, 9], np.uint16),
            "b": [True, False, True],
            "policy": pd.Categorical(["a", None, "b"]),
            "text": pd.array(["p", None, "q"], dtype="str"),
        }
    )
    frames = {
        **default_tables.files(),
        "edge": edge,
        "Int64": edge.assign(gap=pd.array([1, None, 3], "Int64")),
    }
    for name, frame in frames.items():
        frame = conform(frame)
        for values in (frame, frame.iloc[::-1].reset_index(drop=True), frame, frame.head(0)):
            reference = pa.Table.from_pandas(values, preserve_index=False)
            assert files.arrow_table(values).equals(reference, check_metadata=True), name
    for name in ("metrics", "schedule", "demand", "trips", "edge"):  # the fast path is taken
        assert isinstance(files._layouts[files._layout(conform(frames[name]))], pa.Schema), name
    assert files._layout(conform(frames["Int64"])) is None
    other = conform(edge.assign(policy=pd.Categorical(["d", "c", None])))  # other categories
    assert files._layout(other) == files._layout(conform(edge))  # as many: the layout's schema
    reference = pa.Table.from_pandas(other, preserve_index=False)
    assert files.arrow_table(other).equals(reference, check_metadata=True)
    for attrs in ({"swept": ["corridor.lanes"]}, {"swept": []}):  # one layout, other attrs
        tagged = edge.copy()
        tagged.attrs = attrs
        reference = pa.Table.from_pandas(tagged, preserve_index=False)
        assert files.arrow_table(tagged).equals(reference, check_metadata=True), attrs
