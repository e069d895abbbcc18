"""Flying a plan (uamdac.fly): the geometry and the planned flights against their own rules,
the bad inputs as one line, the VertiSim export against the run's served flights; and, with
real BlueSky headless in this process (slow), the scenario files' settings as BlueSky reads
them, the in-trail spacing of K aircraft per slot, and the default day's morning peak:
greedy's flush violations fly into head-on losses, dynamic and every flush_enforced schedule
have none."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import ROOT, compose_cfg

from uamdac import columns
from uamdac.app import produce, typed_config
from uamdac.config import AirspaceConfig
from uamdac.corridors import Horizon
from uamdac.errors import ConfigError, NetworkError
from uamdac.fly.__main__ import main
from uamdac.fly.extra import BlueSkyMissing, require_bluesky
from uamdac.fly.geometry import build_track, plan_flights
from uamdac.fly.lanes import assign_lanes
from uamdac.fly.run import _commands, fly, geometry_of, parse_window, read_run
from uamdac.fly.vertisim import COLUMNS, flight_schedule
from uamdac.network import haversine_km

RUN = ["policy.names=[dynamic,greedy]"]


@pytest.fixture(scope="module", autouse=True)
def one_navigation_cache(tmp_path_factory):
    """The module's flights share one BlueSky navigation cache (``UAMDAC_CACHE_DIR``, as
    docs/fly.md advises for flying many runs): in each flight's own working folder BlueSky
    would build it again from its text files, 10 to 20 s a flight on this machine. The
    subprocess test below gives its own."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("UAMDAC_CACHE_DIR", str(tmp_path_factory.mktemp("uamdac-cache")))
        yield


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    """A finished run of the default day (dynamic and greedy), laid out as Hydra does."""
    out = tmp_path_factory.mktemp("run")
    produce(typed_config(compose_cfg(RUN)), out, sweep=False)
    (out / ".hydra").mkdir()
    (out / ".hydra" / "overrides.yaml").write_text("".join(f"- {o}\n" for o in RUN))
    return out


@pytest.fixture(scope="module")
def run(run_dir):
    return read_run(run_dir)


# --------------------------------------------------------------------------- geometry


def test_lanes_are_parallel_tracks_a_spacing_apart_between_the_corridor_ends(run):
    config, _ = run
    _, (corridor,), network = geometry_of(config)
    track = build_track(network, corridor, config.airspace)
    (lat_a, lon_a), (lat_b, lon_b) = network.centroid("CC"), network.centroid("SV")
    assert track.length_m == pytest.approx(haversine_km(lat_a, lon_a, lat_b, lon_b) * 1000, 1e-3)
    starts = np.array([track.lane_ends(ln, 0)[0] for ln in range(corridor.lanes)])
    gaps = np.linalg.norm(np.diff(starts, axis=0), axis=1)
    assert gaps == pytest.approx(config.airspace.lane_spacing_m)
    for ln in range(corridor.lanes):  # reverse flies the same lane the other way
        start, end = track.lane_ends(ln, 0)
        back = track.lane_ends(ln, 1)
        assert np.allclose(back[0], end) and np.allclose(back[1], start)
        assert np.linalg.norm(end - start) == pytest.approx(track.length_m)
    # lane 0 is on the right of a->b (CC->SV flies south: right is west)
    assert track.lane_ends(0, 0)[0][0] < track.lane_ends(corridor.lanes - 1, 0)[0][0]


def test_planned_flights_are_the_served_aircraft_evenly_spaced_at_most_k_a_lane(run):
    config, schedule = run
    horizon, (corridor,), network = geometry_of(config)
    mine = schedule[(schedule["mode"] == "as_scheduled") & (schedule["policy"] == "dynamic")]
    y = np.zeros((2, horizon.slots), int)
    served = np.zeros((2, horizon.slots), int)
    for d, label in enumerate(corridor.directions):
        part = mine[mine["direction"] == label]
        y[d, part["slot"]] = part["lanes"]
        served[d, part["slot"]] = part["served"]
    a = assign_lanes(y, corridor.lanes, corridor.tau)
    track = build_track(network, corridor, config.airspace)
    plan = plan_flights(corridor, track, a, served, horizon, 240.0)
    assert len(plan) == served.sum()
    per = plan.groupby(["direction", "slot"]).size()
    for d, label in enumerate(corridor.directions):
        for t in np.flatnonzero(served[d]):
            assert per[(label, t)] == served[d, t]
    lanes_slot = plan.groupby(["lane", "slot"]).size()
    assert lanes_slot.max() <= corridor.aircraft_per_lane
    # each aircraft flies a lane its direction holds in that slot
    for row in plan.itertuples():
        assert a.state[row.lane, row.slot] == corridor.directions.index(row.direction)
    # in one lane, consecutive entries are at least slot/K apart
    for _, lane in plan.groupby("lane"):
        gaps = np.diff(np.sort(lane["planned_entry_minute"].to_numpy()))
        assert gaps.min() >= horizon.slot_minutes / corridor.aircraft_per_lane - 1e-9
    transit = track.length_m / (240 / 3.6) / 60
    assert (plan["planned_exit_minute"] - plan["planned_entry_minute"]).to_numpy() == (
        pytest.approx(transit)
    )


def test_corridor_end_columns_move_the_track(tmp_path):
    src = ROOT / "uamdac" / "networks" / "cc_sv"
    for name in ("regions.csv", "vertiports.csv", "flows.csv"):
        (tmp_path / name).write_text((src / name).read_text())
    (tmp_path / "corridors.csv").write_text(
        "corridor,a,b,a_lat,a_lon,b_lat,b_lon\nCC-SV,CC,SV,37.9,-122.0,37.4,-122.0\n"
    )
    config = typed_config(compose_cfg([f"network.path={tmp_path}"]))
    _, (corridor,), network = geometry_of(config)
    track = build_track(network, corridor, AirspaceConfig())
    assert track.length_m == pytest.approx(haversine_km(37.9, -122.0, 37.4, -122.0) * 1000, 1e-3)
    (tmp_path / "corridors.csv").write_text("corridor,a,b,a_lat,a_lon\nCC-SV,CC,SV,37.9,-122\n")
    with pytest.raises(NetworkError, match=r"corridors.csv row 1: b_lat is empty"):
        geometry_of(typed_config(compose_cfg([f"network.path={tmp_path}"])))


# --------------------------------------------------------------------------- bad input


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    return err


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--policy", "nope"], "--policy: unknown policy 'nope'; the run scored: dynamic, greedy"),
        (["--mode", "flown"], "--mode: unknown mode 'flown'"),
        (["--window", "10:00-07:00"], "--window: 10:00-07:00 ends before it starts"),
        (["--window", "02:00-05:00"], "--window: 02:00-05:00 is outside the run's horizon"),
        (["--window", "7-8"], "--window: expected a clock time HH:MM, got '7'"),
    ],
)  # fmt: skip
def test_bad_arguments_are_one_line(run_dir, capsys, args, needle):
    before = sorted(p.name for p in run_dir.iterdir())
    assert main([str(run_dir), *args]) == 2
    assert needle in one_line(capsys)
    assert sorted(p.name for p in run_dir.iterdir()) == before  # nothing written


def test_a_folder_that_is_not_a_finished_run_is_one_line(tmp_path, capsys, run_dir):
    assert main([str(tmp_path / "missing")]) == 2
    assert "no such folder" in one_line(capsys)
    assert main([str(tmp_path)]) == 2
    assert "not a run folder (no .hydra/overrides.yaml" in one_line(capsys)
    (tmp_path / ".hydra").mkdir()
    (tmp_path / ".hydra" / "overrides.yaml").write_text("[]\n")
    assert main([str(tmp_path)]) == 2
    assert "no schedule.parquet" in one_line(capsys)
    assert main([str(tmp_path), "--export", "vertisim"]) == 2
    assert "no schedule.parquet" in one_line(capsys)


def test_a_lane_spacing_below_the_separation_is_one_line(run):
    with pytest.raises(ConfigError, match=r"^airspace.lane_spacing_m: 300 m is below "
                       r"airspace.separation_m=555.6 m"):  # fmt: skip
        typed_config(compose_cfg(["airspace.lane_spacing_m=300"]))
    config, schedule = run
    config.airspace.separation_m = 2000.0  # the flight checks again what it is handed
    try:
        with pytest.raises(ConfigError, match=r"airspace.lane_spacing_m: 1000 m is below"):
            fly(config, schedule, Path("unused"))
    finally:
        config.airspace.separation_m = AirspaceConfig().separation_m


def test_without_bluesky_flying_is_one_line_naming_the_extra(run_dir, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "bluesky", None)  # what an environment without it sees
    with pytest.raises(BlueSkyMissing):
        require_bluesky()
    assert main([str(run_dir), "--window", "07:00-08:00"]) == 2
    assert "pip install 'uamdac[fly]'" in one_line(capsys)
    assert main([]) == 2  # bare `python -m uamdac.fly`: the extra, not a usage complaint
    assert one_line(capsys) == (
        "uamdac.fly: error: flying a plan needs BlueSky: pip install 'uamdac[fly]' "
        "(bluesky-simulator)"
    )
    assert main([str(run_dir), "--export", "vertisim"]) == 0  # the export needs no BlueSky
    with pytest.raises(ConfigError, match=r"^evaluate.fly: flying a plan needs BlueSky"):
        typed_config(compose_cfg(["evaluate.fly=true"]))


def test_parse_window():
    horizon = Horizon(240, 10, 120)
    assert parse_window(None, horizon) == (240.0, 1440.0)
    assert parse_window("07:00-10:00", horizon) == (420.0, 600.0)


# --------------------------------------------------------------------------- VertiSim


def test_the_vertisim_export_is_the_policys_served_flights(run_dir, capsys):
    assert main([str(run_dir), "--export", "vertisim", "--policy", "greedy"]) == 0
    table = pd.read_csv(run_dir / "flight_schedule.csv")
    assert tuple(table.columns) == COLUMNS
    metrics = pd.read_parquet(run_dir / "metrics.parquet")
    served = metrics[(metrics["mode"] == "as_scheduled") & (metrics["policy"] == "greedy")]
    assert len(table) == served["served"].sum()  # one row per served aircraft
    assert table["aircraft_pushback_time"].is_monotonic_increasing
    assert table["tail_number"].is_unique and (table["soc"] == 100).all()
    flights = pd.read_parquet(run_dir / "flights.parquet").set_index("flight_id")
    config, _ = read_run(run_dir)
    # pushback: take-off, the corridor entry less the climb and the flight to the corridor
    entry = flights.loc[table["tail_number"].str[3:].astype(int), "entry_minute"].to_numpy()
    start = Horizon.from_config(config.horizon).start_minute
    pushback = start + table["aircraft_pushback_time"].to_numpy() / 60
    climb = config.dispatch.climb_minutes
    assert (pushback + climb <= entry + 1e-6).all()
    assert (entry - pushback - climb < 15).all()
    assert main([str(run_dir), "--export", "vertisim", "--policy", "dynamic,greedy"]) == 2
    assert "writes one policy's flights" in one_line(capsys)


def test_flight_schedule_of_a_policy_without_served_flights_is_empty(run):
    config, _ = run
    flights = pd.DataFrame(
        {"flight_id": [0], "origin_vertiport": ["A"], "destination_vertiport": ["B"],
         "dispatch_slot": [3]}
    )  # fmt: skip
    passengers = pd.DataFrame(
        {"policy": ["dynamic"], "mode": ["as_scheduled"], "outcome": ["spilled_corridor"],
         "flight_id": [0]}
    )  # fmt: skip
    horizon = Horizon.from_config(config.horizon)
    assert flight_schedule(flights, passengers, "dynamic", "as_scheduled", horizon,
                           config.dispatch).empty  # fmt: skip


# --------------------------------------------------------------------------- BlueSky


def _one_lane_schedule(config, served: int) -> pd.DataFrame:
    """One forward lane carrying ``served`` aircraft in slot 18 (07:00), nothing else."""
    horizon, (corridor,), _ = geometry_of(config)
    rows = []
    for d, label in enumerate(corridor.directions):
        for t in range(horizon.slots):
            on = d == 0 and t == 18
            rows.append(("as_scheduled", "probe", corridor.name, label, t, int(on),
                         served if on else 0))  # fmt: skip
    return pd.DataFrame(rows, columns=["mode", "policy", "corridor", "direction", "slot",
                                       "lanes", "served"])  # fmt: skip


@pytest.mark.slow
def test_k_aircraft_per_slot_in_trail_keep_separation_below_the_bound(tmp_path):
    """In-trail spacing is slot·v/K: 10 min at 240 km/h over K aircraft against 0.3 NM keeps
    separation for K < 72 and loses it above."""
    pytest.importorskip("bluesky.simulation")
    losses = {}
    for k in (66, 78):
        config = typed_config(compose_cfg([f"corridor.aircraft_per_lane={k}"]))
        tables = fly(config, _one_lane_schedule(config, k), tmp_path / "bluesky",
                     window="07:00-07:10")  # fmt: skip
        summary = tables.summary.iloc[0]
        assert summary["flights"] == summary["arrived"] == k
        losses[k] = (summary["losses"], summary["in_trail"])
        if k == 78:
            gaps = tables.conflicts["min_distance_m"]
            spacing = 600 / k * 240 / 3.6  # 513 m: the planned spacing, not one of the step
            assert gaps.to_numpy() == pytest.approx(spacing, abs=1.0)
    assert losses[66] == (0, 0)
    assert losses[78] == (77, 77)  # every consecutive pair of the slot


@pytest.mark.slow
def test_the_scenario_file_loads_in_bluesky_with_its_settings(run, tmp_path):
    pytest.importorskip("bluesky.simulation")
    import bluesky as bs
    from bluesky.traffic.asas import ConflictDetection

    config, schedule = run
    tables = fly(config, schedule, tmp_path / "bluesky", ["dynamic"], ["as_scheduled"],
                 "07:00-07:10")  # fmt: skip
    (name,) = tables.scenarios
    path = tmp_path / name
    path.write_text(tables.scenarios[name])
    bs.stack.stack(f"IC {path}")
    bs.sim.step()
    while bs.traf.ntraf == 0:
        bs.sim.step()
    assert bs.sim.simdt == config.airspace.step_seconds
    assert ConflictDetection.selected().__name__ == "StateBased"
    assert bs.traf.cd.rpz_def == pytest.approx(config.airspace.separation_m, rel=1e-4)
    assert bs.traf.cd.hpz_def == pytest.approx(config.airspace.vertical_ft * 0.3048)
    assert bs.traf.tas[0] == pytest.approx(240 / 3.6, rel=1e-3)  # cruise as a true airspeed
    assert bs.traf.alt[0] == pytest.approx(config.airspace.altitude_ft * 0.3048)
    bs.sim.reset()


@pytest.mark.slow
def test_a_scenario_of_the_same_commands_is_flown_once_and_as_flying_it_again_gives(run, tmp_path):
    pytest.importorskip("bluesky.simulation")
    config, schedule = run
    both = fly(config, schedule, tmp_path / "both", ["dynamic"], None, "07:30-07:40")
    first, second = both.scenarios.values()  # as_scheduled, flush_enforced: the flush rule kept
    assert first != second and _commands(first) == _commands(second)  # only the titles differ
    summary = both.summary.set_index("mode")
    assert summary.loc["as_scheduled", "wall_seconds"] > 0
    assert summary.loc["flush_enforced", "wall_seconds"] == 0  # not flown again
    alone = fly(config, schedule, tmp_path / "alone", ["dynamic"], ["flush_enforced"],
                "07:30-07:40")  # fmt: skip
    assert alone.summary["wall_seconds"].iloc[0] > 0  # flown
    for table in ("flown", "conflicts", "lanes"):
        reused = getattr(both, table)
        reused = reused[reused["mode"] == "flush_enforced"].reset_index(drop=True)
        pd.testing.assert_frame_equal(reused, getattr(alone, table))
    assert summary.loc["flush_enforced", "flights"] > 20  # a real stretch of the peak
    kept = ["flights", "arrived", "losses", "mean_delay_s", "max_delay_s"]
    assert (alone.summary[kept].iloc[0] == summary.loc["flush_enforced", kept]).all()
    pd.testing.assert_frame_equal(both.samples[("flush_enforced", "dynamic")],
                                  alone.samples[("flush_enforced", "dynamic")])  # fmt: skip


@pytest.mark.slow
def test_the_morning_peak_flown_greedy_head_on_dynamic_and_flush_enforced_clean(run, tmp_path):
    pytest.importorskip("bluesky.simulation")
    config, schedule = run
    tables = fly(config, schedule, tmp_path / "bluesky", window="07:00-08:00")
    summary = tables.summary.set_index(["mode", "policy"])
    assert set(summary.index) == {(m, p) for m in ("as_scheduled", "flush_enforced")
                                  for p in ("dynamic", "greedy")}  # fmt: skip
    assert (summary["flights"] == summary["arrived"]).all() and (summary["flights"] > 200).all()
    assert (summary["max_delay_s"] < 5).all()
    greedy = summary.loc[("as_scheduled", "greedy")]
    # the seeded default day's hour (docs/fly.md): two lanes handed over inside their flush
    assert (greedy["flights"], greedy["early_reversals"], greedy["head_on"]) == (223, 2, 64)
    assert summary.loc[("as_scheduled", "dynamic"), "flights"] == 225
    assert greedy["losses"] == greedy["head_on"]  # in-trail and adjacent lanes keep separation
    for clean in [("as_scheduled", "dynamic"), ("flush_enforced", "dynamic"),
                  ("flush_enforced", "greedy")]:  # fmt: skip
        assert summary.loc[clean, "losses"] == 0 and summary.loc[clean, "early_reversals"] == 0
    # every head-on loss is in a lane the schedule reversed before its flush ended
    lanes = tables.lanes
    early = lanes[(lanes["mode"] == "as_scheduled") & (lanes["policy"] == "greedy")
                  & lanes["early"]]  # fmt: skip
    losses = tables.conflicts
    assert set(losses["lane_a"]) <= set(early["lane"])
    assert (losses["lane_a"] == losses["lane_b"]).all()
    assert (losses["min_distance_m"] < 1.0).all()  # the same line, opposite ways
    for frame in (tables.lanes, tables.flown, tables.conflicts, tables.summary):
        assert [c for c in frame.columns if not columns.documented(c)] == []


@pytest.mark.slow
def test_nothing_lands_in_home_and_the_cache_goes_where_uamdac_says(run_dir, tmp_path):
    pytest.importorskip("bluesky.simulation")
    home, cache, mpl = tmp_path / "home", tmp_path / "cache", tmp_path / "mpl"
    home.mkdir()
    env = dict(os.environ, HOME=str(home), MPLCONFIGDIR=str(mpl), UAMDAC_CACHE_DIR=str(cache))
    proc = subprocess.run(
        [sys.executable, "-m", "uamdac.fly", str(run_dir), "--policy", "dynamic", "--mode",
         "as_scheduled", "--window", "07:00-07:10"],
        capture_output=True, text=True, env=env, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert list(home.rglob("*")) == []
    assert (cache / "bluesky" / "navdata.p").is_file()
    assert (run_dir / "bluesky" / "settings.cfg").is_file()
    for name in ("lanes", "flown", "conflicts", "fly_summary"):
        assert (run_dir / f"{name}.parquet").is_file()
    assert (run_dir / "fly_as_scheduled_dynamic.scn").is_file()
    assert (run_dir / "flown.png").is_file()
