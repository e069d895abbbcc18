"""The real command line, in a subprocess: files, columns, help, and bad input."""

from __future__ import annotations

import re
import subprocess
import sys

import pandas as pd
import pytest
from conftest import ROOT

SCHEDULE_COLUMNS = set(
    "mode policy corridor direction slot time lanes activated deactivated capacity demand served "
    "shortfall waste".split()
)
METRIC_COLUMNS = set(
    "mode policy corridor corridor.lanes corridor.aircraft_per_lane corridor.tau shortfall "
    "shortfall_rate waste deactivations mean_utilization served flush_violations objective "
    "solver status termination solver_objective bound gap build_seconds solve_seconds".split()
)

PASSENGER_METRICS = set(
    "passengers_captured passengers_spilled_dispatch passengers_spilled_corridor "
    "passengers_served person_hours_saved mean_door_to_door_minutes "
    "mean_door_to_door_minutes_no_uam".split()
)
PASSENGER_COLUMNS = set(
    "policy passenger_id captured origin_vertiport destination_vertiport arrival_slot flight_id "
    "outcome spill_reason door_to_door_minutes".split()
)


def uamdac(*args: str, cwd=ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "uamdac", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.slow
def test_default_run_writes_the_run_folder(tmp_path):
    out = tmp_path / "run"
    proc = uamdac(f"hydra.run.dir={out}")
    assert proc.returncode == 0, proc.stderr
    for policy in ("dynamic", "fixed_split", "fixed_asymmetric", "greedy", "rolling"):
        assert policy in proc.stdout
    assert "evaluate.mode=as_scheduled" in proc.stdout
    assert "shortfall" in proc.stdout and "utilization" in proc.stdout
    for column in ("captured", "spilled at dispatch", "spilled at corridor", "person-h saved",
                   "door-to-door min", "no-UAM min"):  # fmt: skip
        assert column in proc.stdout
    for name in ("demand.parquet", "schedule.parquet", "metrics.parquet", "trips.parquet",
                 "flights.parquet", "passengers.parquet", "airspace_demand.png",
                 "capacity_vs_demand.png", "comparison.png", ".hydra/config.yaml"):  # fmt: skip
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
    assert set(pd.read_parquet(out / "schedule.parquet").columns) >= SCHEDULE_COLUMNS
    metrics = pd.read_parquet(out / "metrics.parquet")
    assert set(metrics.columns) >= METRIC_COLUMNS | PASSENGER_METRICS
    assert len(metrics) == 2 * 5  # both evaluation modes x five policies
    assert set(metrics["mode"]) == {"as_scheduled", "flush_enforced"}
    passengers = pd.read_parquet(out / "passengers.parquet")
    assert set(passengers.columns) >= PASSENGER_COLUMNS
    assert len(passengers) == 2 * 5 * len(pd.read_parquet(out / "trips.parquet"))
    assert set(pd.read_parquet(out / "demand.parquet").columns) >= {
        "corridor",
        "direction",
        "slot",
        "aircraft",
    }
    assert not list(out.glob(".*.tmp*"))


def test_overrides_reach_the_model(tmp_path):
    out = tmp_path / "run"
    proc = uamdac("corridor.lanes=8", "corridor.tau=3", "corridor.aircraft_per_lane=5",
                  "evaluate.figures=false", f"hydra.run.dir={out}")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    metrics = pd.read_parquet(out / "metrics.parquet")
    assert (
        set(metrics["corridor.lanes"]) == {8}
        and set(metrics["corridor.tau"]) == {3}
        and set(metrics["corridor.aircraft_per_lane"]) == {5}
    )
    assert not list(out.glob("*.png"))


def test_help_lists_groups_and_examples():
    proc = uamdac("--help")
    assert proc.returncode == 0
    for text in ("demand: profile, replica, series, synthetic", "dispatch: default", "corridor:",
                 "policy:", "solver: auto,", "forecast:", "Examples"):  # fmt: skip
        assert text in proc.stdout
    sweeps = ", ".join(sorted(p.stem for p in (ROOT / "uamdac" / "sweeps").glob("*.yaml")))
    assert f"sweep: {sweeps}\n" in proc.stdout


def test_cfg_job_prints_the_resolved_config():
    proc = uamdac("--cfg", "job")
    assert proc.returncode == 0
    assert "lanes: 6" in proc.stdout and "c_s: 0.1" in proc.stdout


def test_a_replica_file_without_trips_on_a_corridor_writes_no_table(tmp_path):
    trips = tmp_path / "trips.csv"
    pd.DataFrame(
        {
            "trip_start_time": ["2025-04-17 08:00:00 America/Los_Angeles"],
            "trip_duration_minutes": [30],
            "origin_bgrp_fips_2020": ["60133200001"],
            "destination_bgrp_fips_2020": ["60133300001"],
            "origin_bgrp_lat_2020": [37.97],
            "origin_bgrp_lng_2020": [-122.03],
            "destination_bgrp_lat_2020": [37.91],
            "destination_bgrp_lng_2020": [-122.06],
        }
    ).to_csv(trips, index=False)
    out = tmp_path / "run"
    proc = uamdac("demand=replica", f"demand.path={trips}", f"hydra.run.dir={out}")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("uamdac: error")]
    assert (
        errors
        == [proc.stderr.strip().splitlines()[-1]]
        == [  # the reading's log line above
            f"uamdac: error: {trips}: no trip is on a corridor of network cc_sv among 1 trips "
            "(0 outside network, 1 within region, 0 no corridor; demand.assign=county)"
        ]
    )
    assert not list(out.glob("*.parquet")) and not list(out.glob("*.png"))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["corridor.lanes=0"], "uamdac: error: corridor.lanes: must be an integer >= 1, got 0"),
        (["corridor.lanes=2.5"], "uamdac: error: corridor.lanes: Value '2.5' of type 'float'"),
        (["corridor.lane=3"], "uamdac: error: corridor.lane: Key 'lane' not in 'CorridorConfig'"),
        (["demand=series", "demand.path=missing.csv"], "demand.path: file not found: missing.csv"),
        (["demand=nope"],
         "Could not find 'demand/nope' (available: profile, replica, series, synthetic)"),
        (
            ["solver=dp", "solver.max_transitions=100"],
            "uamdac: error: solver.max_transitions: corridor CC-SV (L=6, tau=2) needs 2352",
        ),
        (["policy.rolling.replan_slots=0"], "uamdac: error: policy.rolling.replan_slots: must be"),
        (["policy.rolling.horizon_slots=2", "policy.rolling.replan_slots=3"],
         "uamdac: error: policy.rolling.horizon_slots: must be >= policy.rolling.replan_slots=3"),
        (["forecast.sigma0=-1"], "uamdac: error: forecast.sigma0: must be >= 0, got -1.0"),
        (["forecast=nope"], "Could not find 'forecast/nope' (available: noisy, oracle, profile)"),
        (["demand=series", "demand.path={today}", "forecast=profile", "forecast.path={short}"],
         "uamdac: error: forecast.path: short.csv does not match the horizon (120 slots from "
         "04:00): CC-SV CC->SV: 24 of the 120 slots have no row (first: slot 96)"),
        (["demand=replica", "demand.path=missing.csv"], "demand.path: file not found: missing.csv"),
        (["dispatch.min_load=5"], "uamdac: error: dispatch.min_load: must be in [1, cap=4], got 5"),
        (["demand.pc=0"], "uamdac: error: demand.pc: must be in (0, 1], got 0"),
        (["corridor.corridors=[{name: A-B, lanes: 2}]"],
         "uamdac: error: corridor.corridors[0].name: no corridor 'A-B' in network cc_sv (CC-SV)"),
        (["network=nope"],
         "Could not find 'network/nope' (available: bay_area, cc_sv, pair)"),
        (["network.path=nowhere"], "uamdac: error: network.path: no such folder: nowhere"),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_nonzero_and_writes_no_table(tmp_path, args, message):
    for name, slots in (("today", 120), ("short", 96)):  # demand files: a full day and 96 slots
        rows = [(d, s, 3) for d in ("CC->SV", "SV->CC") for s in range(slots)]
        frame = pd.DataFrame(rows, columns=["direction", "slot", "aircraft"])
        frame.to_csv(tmp_path / f"{name}.csv", index=False)
    out = tmp_path / "run"
    args = [a.replace("{today}", "today.csv").replace("{short}", "short.csv") for a in args]
    proc = uamdac(*args, f"hydra.run.dir={out}", cwd=tmp_path)
    assert proc.returncode == 2
    logged = re.compile(r"^\[\d\d:\d\d:\d\d\] ")  # the run's log lines are on stderr too
    lines = [line for line in proc.stderr.strip().splitlines() if not logged.match(line)]
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert not list(out.glob("*.parquet")) if out.exists() else True


def test_an_unknown_option_is_one_line_and_hydras_flags_pass():
    from uamdac.__main__ import HYDRA_FLAGS, option_error

    assert option_error(["--foo"]).startswith("unknown option --foo (")
    assert option_error(["-m", "corridor.lanes=2,4", "--quiet", "-x"]).startswith(
        "unknown option -x (")  # fmt: skip
    assert option_error(["--info", "corridor.lanes=2"]) == (
        "--info corridor.lanes=2: --info takes one of all, config, defaults, defaults-tree, "
        "plugins, searchpath (put overrides before it)")  # fmt: skip
    assert option_error(["-c", "jobs"]) == "-c jobs: -c takes one of job, hydra, all"
    for fine in (["--cfg", "job"], ["--cfg=job", "--resolve"], ["-cjob"], ["-c", "hydra"],
                 ["--info"], ["--info", "plugins"], ["--info", "-m"], ["-sc", "install=bash"],
                 ["-m", "corridor.lanes=-1,2", "~demand.seed", "--verbose"],
                 ["--config-dir", "-weird-dir-name"]):  # fmt: skip
        assert option_error(fine) is None, fine
    proc = uamdac("corridor.lanes=2", "--lanes", "4")
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.strip() == ("uamdac: error: unknown option --lanes (uamdac's own: "
                                   "--quiet, --verbose, --version; uamdac --hydra-help lists "
                                   "Hydra's)")  # fmt: skip
    # every flag Hydra lists is known here, and nothing else: an upgrade that adds one fails
    listed = uamdac("--hydra-help").stdout.split("== Flags ==")[1].split("Overrides :")[0]
    flags = {f for line in listed.splitlines() if " : " in line and line.startswith("--")
             for f in line.split(" : ")[0].split(",")}  # fmt: skip
    assert flags == set(HYDRA_FLAGS)


def test_the_bare_command_runs_the_default_day(tmp_path):
    # `make run` is `python -m uamdac` with no argument at all: every check of the command
    # line must accept an empty one (a zip over it once raised before Hydra started)
    from uamdac.__main__ import mode_error, option_error

    assert mode_error([]) is None and option_error([]) is None
    proc = subprocess.run([sys.executable, "-m", "uamdac"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "evaluate.mode=as_scheduled" in proc.stdout
    (run,) = (tmp_path / "outputs" / "runs").glob("*/*")
    assert (run / "metrics.parquet").is_file()


def test_the_command_exits_with_its_code_and_its_objects_frozen(tmp_path):
    """``entry`` (the ``uamdac`` script, ``python -m uamdac``) freezes what is alive at exit, so
    the teardown skips its garbage collections; the exit code and the exit hooks are as usual
    (a hook registered before it runs after it)."""
    program = (
        "import atexit, gc, sys\n"
        "atexit.register(lambda: print('frozen at exit:', gc.get_freeze_count() > 0))\n"
        "from uamdac.__main__ import entry\n"
        "sys.argv = ['uamdac', 'corridor.lanes=-3']\n"
        "entry()\n"
    )
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)  # fmt: skip
    assert done.returncode == 2
    assert done.stdout == "frozen at exit: True\n"
    assert done.stderr.startswith("uamdac: error: corridor.lanes: must be an integer >= 1")


def test_a_sweep_worker_freezes_at_exit_once():
    program = (
        "import atexit, gc\n"
        "atexit.register(lambda: print(gc.get_freeze_count() > 0))\n"
        "from uamdac.sweep.job import spare_the_exit\n"
        "spare_the_exit(); spare_the_exit()\n"
        "print(len(__import__('uamdac.sweep.job').sweep.job._spared))\n"
    )
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                          cwd=ROOT, timeout=60, check=True)  # fmt: skip
    assert done.stdout.split() == ["1", "True"]


def test_the_console_sends_what_a_closed_pipe_cannot_take_to_devnull():
    import io
    import os

    from uamdac.__main__ import Console

    read, write = os.pipe()
    stream = io.TextIOWrapper(io.FileIO(write, "w"), line_buffering=True)
    console = Console(stream)
    console.write("first line\n")
    assert os.read(read, 100) == b"first line\n" and not console.reader_gone
    os.close(read)  # the reader stops (| head -1)
    print("second line", file=console, flush=True)  # no BrokenPipeError
    console.write("and more\n")
    console.flush()
    assert console.reader_gone and os.path.samefile(f"/proc/self/fd/{write}", os.devnull)
    assert console.isatty() is False and console.fileno() == write  # the rest: the stream's own
    stream.close()


@pytest.mark.slow
def test_a_sweep_piped_into_a_reader_that_stops_early_still_finishes(tmp_path):
    """``uamdac -m … | head -1``: the sweep's later lines find the pipe closed; it writes its
    results and figures all the same and exits 0, with no traceback."""
    sweep = tmp_path / "piped"
    proc = subprocess.Popen(
        [sys.executable, "-m", "uamdac", "-m", "corridor.lanes=2,4", "policy.names=[dynamic]",
         f"hydra.sweep.dir={sweep}"], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip
    assert proc.stdout.readline().startswith(b"[sweep] 2 runs")
    proc.stdout.close()  # the reader is gone before the progress lines and the last ones
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=300) == 0, err
    assert "Traceback" not in err and "Broken pipe" not in err, err
    assert (sweep / "results.parquet").is_file() and (sweep / "sweep_lines.png").is_file()
