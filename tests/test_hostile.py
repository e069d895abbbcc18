"""The second bad-input matrix (issue 19): inputs that used to give a wrong number with exit 0,
a traceback, or files left behind. One section per class; each case failed on 825739d.

In process where it can be (:func:`uamdac.app.execute`, :func:`uamdac.api.run`, the command
line's :func:`uamdac.__main__.cli`); real subprocesses only where a sweep's launcher, an exit
code or a signal needs a real process."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from conftest import ROOT, compose_cfg

import uamdac
from uamdac.app import execute, typed_config
from uamdac.errors import ConfigError, UamdacError

BAY_AREA = ROOT / "uamdac" / "networks" / "bay_area"
IN_PROCESS = ("hydra/launcher=basic",)
"""A sweep's runs in its own process (Hydra's basic launcher): the sweeper, its records and
figures as always, without the workers' start-up, where the launcher is not what is tested."""


def uamdac_cli(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "uamdac", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=600)  # fmt: skip


def one_line(err: str, *needles: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


# ------------------------------------------------- 1. swept values on corridors with own lanes


@pytest.fixture(scope="module")
def bay_area_sweep(tmp_path_factory) -> Path:
    """``network=bay_area`` (NB-SF has its own 4 lanes) swept over lanes × p_c."""
    sweep = tmp_path_factory.mktemp("bay") / "sweep"
    proc = uamdac_cli("-m", "network=bay_area", "corridor.lanes=2,6", "demand.pc=0.2,0.3",
                      "policy.names=[greedy]", *IN_PROCESS, f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return sweep


@pytest.mark.slow
def test_a_swept_value_is_kept_beside_each_corridors_own(bay_area_sweep):
    from uamdac.plots import sweep_frame

    results = pd.read_parquet(bay_area_sweep / "results.parquet")
    rows = results[results["mode"] == "as_scheduled"]
    assert set(rows["swept.corridor.lanes"]) == {2, 6}
    assert set(rows["swept.demand.pc"]) == {0.2, 0.3}
    nb_sf = rows[rows["corridor"] == "NB-SF"]
    assert set(nb_sf["corridor.lanes"]) == {4}  # its own, whatever was swept
    others = rows[rows["corridor"] != "NB-SF"]
    assert (others["corridor.lanes"] == others["swept.corridor.lanes"]).all()
    frame = sweep_frame(results, "corridor.lanes", "demand.pc", ["served"], "greedy")
    assert sorted(frame["corridor.lanes"].unique()) == [2, 6]  # never NB-SF's own 4
    assert frame.attrs["per_point"] == 1 and frame["n"].eq(1).all()  # nothing replicated
    assert frame["served_ci_low"].isna().all()  # so no band
    assert frame.attrs["own"] == {"corridor.lanes": ["NB-SF"]}
    # each point is one run's five corridors, summed
    one = rows[(rows["swept.corridor.lanes"] == 6) & (rows["swept.demand.pc"] == 0.3)]
    point = frame[(frame["corridor.lanes"] == 6) & (frame["demand.pc"] == 0.3)]
    assert point["served"].item() == one["served"].sum()
    summary = (bay_area_sweep / "heatmap_shortfall.png", bay_area_sweep / "sweep_lines.png")
    assert all(p.is_file() for p in summary)


@pytest.mark.slow
def test_a_point_never_averages_over_a_swept_key_that_is_not_a_replicate(bay_area_sweep):
    from uamdac.plots import sweep_frame

    results = pd.read_parquet(bay_area_sweep / "results.parquet")
    with pytest.raises(ConfigError, match=r"demand\.pc is swept too and is not a replicate"):
        sweep_frame(results, "corridor.lanes", None, ["served"], "greedy")
    chosen = sweep_frame(results, "corridor.lanes", None, ["served"], "greedy",
                         where={"demand.pc": "0.3"})  # fmt: skip
    assert chosen.attrs["per_point"] == 1
    results.attrs["replicate"] = ["demand.pc"]  # declared a replicate: averaged, with a band
    averaged = sweep_frame(results, "corridor.lanes", None, ["served"], "greedy")
    assert averaged.attrs["per_point"] == 2 and averaged["served_ci_low"].notna().all()


# ------------------------------------------------- 2. a resume notices changed input files


@pytest.mark.slow
def test_a_resume_reruns_the_runs_whose_input_files_changed(tmp_path):
    from uamdac import provenance
    from uamdac.sweep import records

    network = tmp_path / "own"  # a network.path folder whose corridor has its own lanes
    shutil.copytree(ROOT / "uamdac" / "networks" / "cc_sv", network)
    (network / "corridors.csv").write_text("corridor,a,b,lanes\nCC-SV,CC,SV,4\n")
    sweep = tmp_path / "sweep"
    args = ("-m", f"network.path={network}", "corridor.lanes=2,6", "policy.names=[greedy]",
            "evaluate.trip_tables=false", *IN_PROCESS, f"hydra.sweep.dir={sweep}")  # fmt: skip
    first = uamdac_cli(*args)
    assert first.returncode == 0, first.stderr
    before = pd.read_parquet(sweep / "results.parquet")
    assert set(before["swept.corridor.lanes"]) == {2, 6}
    assert set(before["corridor.lanes"]) == {4}  # the corridor's own, whatever was swept
    record = json.loads((sweep / "0" / "run.json").read_text())
    assert record["inputs"][str(network / "flows.csv")] == provenance.content_digest(
        network / "flows.csv"
    )
    info = provenance.from_parquet(sweep / "0" / "metrics.parquet")
    assert info["inputs"] == record["inputs"]  # the metadata records them too
    flows = pd.read_csv(network / "flows.csv")
    flows["commuters"] *= 2
    flows.to_csv(network / "flows.csv", index=False)
    again = uamdac_cli(*args)
    assert again.returncode == 0, again.stderr
    assert "[sweep] 2 runs run again: their input files changed since they ran (flows.csv)" in (
        again.stdout
    )
    assert "(2 ok, 0 of them skipped" in again.stdout
    after = pd.read_parquet(sweep / "results.parquet")
    assert after["demand"].sum() > before["demand"].sum()  # the new flows' numbers
    assert not records.changed_inputs(sweep / "0", json.loads(
        (sweep / "0" / "run.json").read_text())["overrides"])  # fmt: skip


def test_a_content_digest_is_the_files_sha256_and_follows_an_edit(tmp_path):
    import hashlib

    from uamdac.files import content_digest

    path = tmp_path / "flows.csv"
    path.write_bytes(b"origin,destination\nCC,SV\n")
    assert content_digest(path) == hashlib.sha256(path.read_bytes()).hexdigest()
    path.write_bytes(b"origin,destination\nSV,CC\n")  # same size: the mtime tells
    assert content_digest(path) == hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_runs_input_files_are_listed_in_one_place(tmp_path):
    from uamdac.provenance import input_digests, input_files

    folder = tmp_path / "trips"
    folder.mkdir()
    for name in ("b.csv", "a.csv", ".hidden"):
        (folder / name).write_text("x\n")
    config = compose_cfg([f"network.path={BAY_AREA}", "demand=replica",
                          f"demand.path={folder}"])  # fmt: skip
    names = [p.name for p in input_files(config)]
    assert names == ["regions.csv", "vertiports.csv", "corridors.csv", "flows.csv", "a.csv",
                     "b.csv"]  # fmt: skip
    digests = input_digests(config)
    assert digests[str(folder)].startswith("listing:")  # an added file counts too
    (folder / "c.csv").write_text("x\n")
    assert input_digests(config)[str(folder)] != digests[str(folder)]
    pattern = compose_cfg(["demand=replica", f"demand.path='{folder}/[ab].csv'"])
    assert [p.name for p in input_files(pattern)][-2:] == ["a.csv", "b.csv"]


# ------------------------------------------------- 6. a key outside the schema


@pytest.mark.parametrize(
    ("override", "needles"),
    [
        ("+corridor.lanz=2", ["corridor.lanz: not a config key", "did you mean corridor.lanes"]),
        ("+foo=1", ["foo: not a config key"]),
        ("+policy.rolling.horizon_slotz=3", ["policy.rolling.horizon_slotz",
                                             "policy.rolling.horizon_slots"]),
    ],
)  # fmt: skip
def test_a_key_outside_the_schema_is_a_one_line_error(tmp_path, capsys, override, needles):
    overrides = ["demand=profile", "policy.names=[greedy]", override]
    code = execute(compose_cfg(overrides), tmp_path / "run")
    one_line(capsys.readouterr().err, "not a config key", *needles)
    assert code == 2 and not list((tmp_path / "run").glob("*.parquet"))
    with pytest.raises(ConfigError, match="not a config key"):
        uamdac.run(overrides)


def test_a_key_outside_the_schema_stops_a_sweep_before_anything_is_written(tmp_path):
    proc = uamdac_cli("-m", "+foo=1", "corridor.lanes=2,3", f"hydra.sweep.dir={tmp_path / 's'}")
    assert proc.returncode == 2
    one_line(proc.stderr, "foo: not a config key")
    assert not (tmp_path / "s").exists()


def test_keys_the_schema_declares_still_pass():
    from uamdac.compose import unknown_key

    assert unknown_key(compose_cfg(["network=bay_area", "demand=replica", "demand.path=x.csv",
                                    "forecast=noisy", "solver=highs"])) is None  # fmt: skip


# ------------------------------------------------- 3. implausible coordinates


def network_copy(tmp_path: Path, name: str = "cc_sv", **tables: pd.DataFrame) -> Path:
    """A copy of a bundled network as a ``network.path`` folder, with ``tables`` replaced."""
    folder = tmp_path / "net"
    shutil.copytree(ROOT / "uamdac" / "networks" / name, folder)
    for table, frame in tables.items():
        frame.to_csv(folder / f"{table}.csv", index=False)
    return folder


def vertiports(edit) -> pd.DataFrame:
    frame = pd.read_csv(ROOT / "uamdac" / "networks" / "cc_sv" / "vertiports.csv")
    edit(frame)
    return frame


def _set(row: int, lat: float, lon: float):
    def edit(frame: pd.DataFrame) -> None:
        frame.loc[row, ["lat", "lon"]] = [lat, lon]

    return edit


def _region_at(region: str, lat: float, lon: float):
    def edit(frame: pd.DataFrame) -> None:
        frame.loc[frame["region"] == region, ["lat", "lon"]] = [lat, lon]

    return edit


COORDINATES = [
    (_set(0, 37.978, 122.0311), ["vertiports.csv row 1: lat, lon (37.978, 122.031) is 9,329 km",
                                 "region CC's other vertiports", "max_region_km=150",
                                 "lon looks like it lost its minus sign"]),
    (_set(1, 0.0, 0.0), ["vertiports.csv row 2: lat, lon (0, 0)", "km from region CC's"]),
    (_set(2, -121.8058, 38.0049), ["vertiports.csv row 3: lat must be in [-90, 90]",
                                   "lat and lon look swapped"]),
    (_set(3, 51.5, -0.12), ["vertiports.csv row 4: lat, lon (51.5, -0.12)",
                            "km from region CC's"]),  # in London
    (_region_at("SV", 48.8566, 2.3522), ["corridors.csv row 1: CC-SV is 8,9",
                                         "km long great-circle from CC to SV",
                                         "max_corridor_km=300"]),
]  # fmt: skip


@pytest.mark.parametrize(("edit", "needles"), COORDINATES)
def test_an_implausible_coordinate_is_a_one_line_error_naming_file_row_and_distance(
    tmp_path, capsys, edit, needles
):
    folder = network_copy(tmp_path, vertiports=vertiports(edit))
    code = execute(compose_cfg([f"network.path={folder}", "network.timezone=UTC"]),
                   tmp_path / "run")  # fmt: skip
    one_line(capsys.readouterr().err, *needles)
    assert code == 2 and not list((tmp_path / "run").glob("*.parquet"))


@pytest.mark.parametrize("name", ["cc_sv", "bay_area", "pair"])
def test_the_bundled_networks_are_plausible_and_the_limits_are_settings(name):
    from uamdac.network import BUNDLED, read_network

    network = read_network(BUNDLED / name)  # the default limits: no error
    assert network.timezone == "America/Los_Angeles"
    with pytest.raises(UamdacError, match=r"vertiports.csv row \d+: .* km from region .* "
                       r"\(network.max_region_km=10\)"):  # fmt: skip
        read_network(BUNDLED / name, max_region_km=10)
    with pytest.raises(UamdacError, match=r"corridors.csv row 1: .* km long .*max_corridor_km=20"):
        read_network(BUNDLED / name, max_corridor_km=20)
    with pytest.raises(ConfigError, match=r"network.max_region_km: must be > 0 km, got -1"):
        typed_config(compose_cfg(["network.max_region_km=-1"]))


# ------------------------------------------------- 5. time zones


def regions(zones: list[str]) -> pd.DataFrame:
    frame = pd.read_csv(ROOT / "uamdac" / "networks" / "cc_sv" / "regions.csv", dtype=str)
    return frame.assign(timezone=zones)


def test_an_unknown_network_timezone_is_a_one_line_error(tmp_path, capsys):
    code = execute(compose_cfg(["network.timezone=Nowhere/City"]), tmp_path / "run")
    one_line(capsys.readouterr().err, "network.timezone: unknown time zone 'Nowhere/City'")
    assert code == 2 and not (tmp_path / "run").exists()


def test_a_network_folder_runs_on_its_own_time_zone(tmp_path, capsys):
    folder = network_copy(tmp_path, regions=regions(["America/Chicago", ""]))
    overrides = [f"network.path={folder}", "policy.names=[greedy]", "evaluate.figures=false",
                 "evaluate.trip_tables=true"]  # fmt: skip
    assert execute(compose_cfg(overrides), tmp_path / "run") == 0
    trips = pd.read_parquet(tmp_path / "run" / "trips.parquet")
    assert trips["start_time"].str.endswith(" America/Chicago").all()
    assert execute(compose_cfg([*overrides, "network.timezone=UTC"]), tmp_path / "utc") == 0
    assert (
        pd.read_parquet(tmp_path / "utc" / "trips.parquet")["start_time"].str.endswith(" UTC").all()
    )  # fmt: skip (set, it wins)


@pytest.mark.parametrize(
    ("zones", "needles"),
    [
        (["America/Chicago", "America/Denver"],
         ["regions.csv row 2: timezone differs from row 1's America/Chicago", "one clock"]),
        (["Nowhere/City", ""], ["regions.csv row 1: timezone is not an IANA time zone",
                                "'Nowhere/City'"]),
    ],
)  # fmt: skip
def test_a_bad_folder_time_zone_is_a_one_line_error(tmp_path, capsys, zones, needles):
    folder = network_copy(tmp_path, regions=regions(zones))
    assert execute(compose_cfg([f"network.path={folder}"]), tmp_path / "run") == 2
    one_line(capsys.readouterr().err, *needles)


def test_a_folder_without_a_zone_and_aware_replica_times_say_which_zone_is_used(tmp_path, caplog):
    from test_bad_input import trips

    from uamdac.network import read_network

    folder = network_copy(tmp_path)
    with caplog.at_level("WARNING"):
        assert read_network(folder).timezone == "America/Los_Angeles"
    assert "has no timezone column: its trips run on America/Los_Angeles time" in caplog.text
    caplog.clear()
    path = tmp_path / "t.csv"
    trips(start_time="2025-04-17 10:32:00 America/New_York").to_csv(path, index=False)
    overrides = ["demand=replica", f"demand.path={path}", "policy.names=[greedy]"]
    with caplog.at_level("WARNING"):
        uamdac.run(overrides)
    assert "start times that carry a time zone are read as America/Los_Angeles" in caplog.text
    caplog.clear()
    with caplog.at_level("WARNING"):
        uamdac.run([*overrides, "demand.timezone=America/Los_Angeles"])  # chosen: no warning
    assert "carry a time zone" not in caplog.text


# ------------------------------------------------- 4. one run (one sweep) per folder


@pytest.mark.slow
def test_a_run_into_a_used_folder_replaces_the_earlier_runs_set(tmp_path, capsys):
    from uamdac.app import RUN_SET

    folder = tmp_path / "X"
    first = ["network=bay_area", "policy.names=[greedy]", "evaluate.figures=true"]
    assert execute(compose_cfg(first), folder) == 0
    assert (folder / "terminals.parquet").is_file() and (folder / "network_map.png").is_file()
    assert execute(compose_cfg(["policy.names=[greedy]"]), folder) == 0  # cc_sv, with figures
    names = sorted(p.name for p in folder.iterdir() if not p.name.startswith("."))
    assert "terminals.parquet" not in names and "airspace_demand_NB-SF.png" not in names
    assert sorted(json.loads((folder / RUN_SET).read_text())) == names
    uamdac.run(["policy.names=[greedy]", "evaluate.figures=false"], outdir=folder)  # the API
    assert not list(folder.glob("*.png"))
    metrics = pd.read_parquet(folder / "metrics.parquet")
    assert set(metrics["network.name"]) == {"cc_sv"}


@pytest.mark.slow
def test_a_sweep_folder_resumed_with_another_grid_holds_only_that_grid(tmp_path):
    sweep = tmp_path / "s"
    base = ("policy.names=[greedy]", "demand=profile", *IN_PROCESS, f"hydra.sweep.dir={sweep}")
    assert uamdac_cli("-m", "corridor.lanes=2,3", "policy.c_s=0.1,0.2", *base).returncode == 0
    assert (sweep / "heatmap_shortfall.png").is_file() and (sweep / "3").is_dir()
    proc = uamdac_cli("-m", "corridor.lanes=4,5", "hydra.sweeper.resume=true", *base)
    assert proc.returncode == 0, proc.stderr
    assert "held another grid: removed its 2 runs this grid does not have" in proc.stdout
    assert sorted(p.name for p in sweep.iterdir() if p.is_dir() and p.name.isdigit()) == [
        "0", "1"]  # fmt: skip
    assert not list(sweep.glob("heatmap_*.png"))  # the old grid's heatmaps went with it
    results = pd.read_parquet(sweep / "results.parquet")
    assert set(results["corridor.lanes"]) == {4, 5}


# ------------------------------------------------- 7. failed points are holes in the figures


@pytest.mark.slow
def test_failed_points_of_a_two_key_sweep_are_holes_and_every_figure_is_drawn(tmp_path):
    from uamdac.plots import sweep_frame

    sweep = tmp_path / "s"
    proc = uamdac_cli("-m", "policy.names=[greedy]", "corridor.lanes=1,2,3", "policy.c_s=0.1,0.2",
                      "corridor.y0=[2,0]", *IN_PROCESS, f"hydra.sweep.dir={sweep}")  # fmt: skip
    assert proc.returncode == 1 and "Traceback" not in proc.stderr + proc.stdout
    assert "sweep: 6 runs (4 ok, 0 of them skipped as already complete, 2 failed)" in proc.stdout
    one_line(proc.stderr, "2 of 6 runs failed (runs 0, 1)")
    drawn = sorted(p.name for p in sweep.glob("*.png"))
    assert drawn == ["heatmap_mean_utilization.png", "heatmap_passengers_served.png",
                     "heatmap_shortfall.png", "heatmap_waste.png", "sweep_lines.png"]  # fmt: skip
    results = pd.read_parquet(sweep / "results.parquet")
    frame = sweep_frame(results, "corridor.lanes", "policy.c_s", ["shortfall"], "greedy")
    holes = frame[frame["corridor.lanes"] == 1]
    assert len(holes) == 2 and holes["shortfall"].isna().all()  # the failed points, empty
    assert frame.loc[frame["corridor.lanes"] > 1, "shortfall"].notna().all()
    assert frame.attrs["failed"] == 2


# ------------------------------------------------- 8. Hydra flag combinations


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["-m", "corridor.lanes=2,3", "--cfg", "job"], ["-m and --cfg cannot be combined"]),
        (["--cfg", "job", "--info"], ["--cfg and --info cannot be combined"]),
        (["-m", "--info"], ["-m and --info cannot be combined"]),
        (["-m", "-sc", "install=bash"], ["-m and --shell-completion cannot be combined"]),
        (["--multirun", "--cfg=job"], ["-m and --cfg cannot be combined"]),
        (["--experimental-rerun", "missing.pickle"],
         ["--experimental-rerun missing.pickle: no such file"]),
    ],
)  # fmt: skip
def test_hydra_flag_combinations_are_one_line_and_exit_2(monkeypatch, capsys, argv, needles):
    from uamdac.__main__ import cli

    monkeypatch.setattr(sys, "argv", ["uamdac", *argv])
    with pytest.raises(SystemExit) as stop:
        cli()
    assert stop.value.code == 2
    one_line(capsys.readouterr().err, "uamdac: error:", *needles)


# ------------------------------------------------- 9. launchers that cannot start


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["hydra.launcher.n_jobs=0"], "hydra.launcher.n_jobs: must be a worker count >= 1"),
        (["hydra/launcher=slurm"], "hydra/launcher=slurm: no SLURM on this machine"),
    ],
)
def test_a_launcher_that_cannot_start_is_one_line_before_anything_is_written(
    tmp_path, args, needle
):
    sweep = tmp_path / "s"
    proc = uamdac_cli("-m", "corridor.lanes=2,3", *args, f"hydra.sweep.dir={sweep}",
                      cwd=tmp_path)  # fmt: skip
    assert proc.returncode == 2
    one_line(proc.stderr, needle)
    assert not sweep.exists()  # no .jobs/, .sweep.json or multirun.yaml


# ------------------------------------------------- 10. uamdac.run from threads, inside Hydra


def test_uamdac_run_from_four_threads_gives_what_one_thread_gives():
    from concurrent.futures import ThreadPoolExecutor

    cases = [["demand=profile", "policy.names=[greedy,fixed_split]", f"corridor.lanes={n}"]
             for n in (2, 3, 4, 5, 6, 7)]  # fmt: skip
    alone = [uamdac.run(c).summary for c in cases[:2]]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(uamdac.run, cases))
    assert len(together) == len(cases)
    for one, other in zip(alone, together, strict=False):
        pd.testing.assert_frame_equal(one, other.summary)
    lanes = [t.metrics["corridor.lanes"].iloc[0] for t in together]
    assert lanes == list(range(2, 8))


def test_inside_a_users_hydra_app_uamdac_composes_its_own_config(tmp_path):
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from uamdac.api import compose as compose_uamdac

    (tmp_path / "app.yaml").write_text("learning_rate: 0.1\n")
    with initialize_config_dir(version_base="1.3", config_dir=str(tmp_path)):
        cfg = compose_uamdac(["corridor.lanes=4"])
        assert cfg.corridor.lanes == 4 and "learning_rate" not in cfg  # uamdac's, not theirs
        assert GlobalHydra.instance().is_initialized()  # the user's Hydra is put back
        assert compose(config_name="app").learning_rate == 0.1
        tables = uamdac.run(["demand=profile", "policy.names=[greedy]"])
        assert compose(config_name="app").learning_rate == 0.1
    assert set(tables.summary["policy"]) == {"greedy"}


# ------------------------------------------------- 11. API arguments


@pytest.mark.parametrize(
    ("overrides", "needles"),
    [
        ("corridor.lanes=4", ["overrides: takes a list of 'key=value' strings",
                              "got the string 'corridor.lanes=4' (put it in a list)"]),
        ("", ["overrides: takes a list", "got the string ''"]),
        ([5], ["overrides[0]: takes a 'key=value' string, got int 5"]),
        ([{"corridor.lanes": 4}], ["overrides[0]", "got dict", "write it as 'key=value'"]),
        ([b"corridor.lanes=4"], ["overrides[0]", "got bytes", "(decode it)"]),
        (["corridor.lanes=4", ""], ["overrides[1]: takes a 'key=value' string, got an empty"]),
        (["-m"], ["overrides[0]: '-m' is a command-line flag", "python -m uamdac -m"]),
        (["hydra.run.dir=/tmp/x"], ["overrides[0]: 'hydra.run.dir=/tmp/x'", "give outdir="]),
        (5, ["overrides: takes a list", "got int"]),
        ({"corridor.lanes": 4}, ["overrides: takes a list", "got a dict"]),
    ],
)  # fmt: skip
def test_api_arguments_are_one_line_naming_the_argument(overrides, needles):
    with pytest.raises(ConfigError) as err:
        uamdac.run(overrides)
    for needle in needles:
        assert needle in str(err.value)
    assert "\n" not in str(err.value)


def test_api_outdir_must_be_a_path(tmp_path):
    with pytest.raises(ConfigError, match=r"^outdir: takes a folder path .*got int 3$"):
        uamdac.run(["demand=profile"], outdir=3)
    with pytest.raises(ConfigError, match="outdir: takes a folder path, got an empty string"):
        uamdac.run(["demand=profile"], outdir=" ")


# ------------------------------------------------- 12. signals


def _started(args: list[str]) -> subprocess.Popen:
    from test_sweep import foreground_sigint

    return subprocess.Popen([sys.executable, "-m", "uamdac", *args], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, preexec_fn=foreground_sigint)  # fmt: skip


@pytest.mark.slow
def test_a_double_ctrl_c_on_a_single_run_exits_130_with_one_line(tmp_path):
    import os
    import signal
    import time

    out = tmp_path / "run"
    proc = _started(["network=bay_area", "policy.names=[dynamic,rolling]", "solver=highs",
                     "evaluate.figures=false", f"hydra.run.dir={out}"])  # fmt: skip
    log, deadline = out / "uamdac.log", time.monotonic() + 120
    while time.monotonic() < deadline and "trips: " not in (log.read_text() if log.is_file()
                                                            else ""):  # fmt: skip
        time.sleep(0.05)  # until the demand is read: the solves take seconds more
    time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal sends it, twice
    time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    logged = [line for line in err.strip().splitlines() if not line.startswith("[")]
    assert logged == ["uamdac: interrupted (Ctrl-C); no table was written"], err
    assert not list(out.glob("*.parquet"))


@pytest.mark.slow
def test_sigterm_to_a_sweep_stops_its_workers_within_a_second_and_exits_143(tmp_path):
    import os
    import signal
    import time

    from test_sweep import descendants, running, wait_for_runs

    sweep = tmp_path / "s"
    proc = _started(["-m", "corridor.lanes=2:11", "policy.names=[dynamic,rolling]",
                     f"hydra.sweep.dir={sweep}"])  # fmt: skip
    wait_for_runs(sweep, 1)
    workers = [json.loads(p.read_text())["pid"] for p in (sweep / ".jobs").glob("*.pid")]
    assert len(workers) == 2 and set(workers) <= set(descendants(proc.pid))  # the two jobs'
    assert all(running(p) for p in workers)
    os.kill(proc.pid, signal.SIGTERM)  # the parent only, as kill or a scheduler sends it
    sent = time.monotonic()
    while any(running(p) for p in workers) and time.monotonic() < sent + 5:
        time.sleep(0.02)
    stopped = time.monotonic() - sent
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert stopped < 1.0, f"the workers took {stopped:.2f} s"
    one_line(err, "uamdac: terminated (SIGTERM):",
             f"run the same command with hydra.sweep.dir={sweep} to resume")  # fmt: skip


@pytest.mark.parametrize("compose", [1, 2], ids=["get_mode", "the_config"])
@pytest.mark.parametrize("mode", [[], ["-m"]], ids=["run", "sweep"])
def test_a_ctrl_c_that_a_library_turns_into_its_own_error_is_the_interrupt(mode, compose, tmp_path):
    """Ctrl-C while Hydra composes, turned into another error as OmegaConf did when the
    interrupt left a config half-updated (an AttributeError): in Hydra's first composing (its
    ``get_mode``, which swallows every error) the command ran on as if no Ctrl-C had come; in
    the second it ended with a traceback and exit 1. Now it says it was interrupted, exits 130
    and writes no table or figure."""
    where = tmp_path / "out"
    argv = [*mode, "demand=profile", "policy.names=[greedy]", f"hydra.run.dir={where}",
            f"hydra.sweep.dir={where}"]  # fmt: skip
    script = f"""
import os, runpy, signal, sys
from hydra._internal.config_loader_impl import ConfigLoaderImpl
composing = ConfigLoaderImpl._load_configuration_impl
calls = []
def cut_short(self, *args, **kwargs):
    calls.append(1)
    if len(calls) == {compose}:
        try:
            os.kill(os.getpid(), signal.SIGINT)  # its handler raises here
            for _ in range(10_000):
                pass
        except KeyboardInterrupt:
            raise AttributeError("'NoneType' object has no attribute '_invalidate_flags_cache'")
    return composing(self, *args, **kwargs)
ConfigLoaderImpl._load_configuration_impl = cut_short
sys.argv = ["uamdac", *{argv!r}]
runpy.run_module("uamdac", run_name="__main__", alter_sys=True)
"""
    proc = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.splitlines() == ["uamdac: interrupted (Ctrl-C)"], proc.stderr
    assert not [*where.rglob("*.parquet"), *where.rglob("*.png")]


def test_an_interrupt_swallowed_by_a_garbage_collection_is_not_lost(tmp_path):
    script = f"""
import gc, os, signal, sys
sys.path.insert(0, {str(ROOT / "tests")!r})
from conftest import compose_cfg
from uamdac.app import execute
cfg = compose_cfg(["demand=profile", "policy.names=[greedy]", "evaluate.figures=false"])
fired = []
def callback(phase, info):  # a Ctrl-C whose KeyboardInterrupt a gc callback swallows
    if phase == "stop" and not fired:
        fired.append(1)
        os.kill(os.getpid(), signal.SIGINT)
gc.callbacks.append(callback)
code = execute(cfg, __import__("pathlib").Path({str(tmp_path / "run")!r}))
gc.callbacks.remove(callback)
print("fired", bool(fired), "code", code)
"""
    proc = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert proc.stdout.strip().splitlines()[-1] == "fired True code 130", proc.stderr
    assert "uamdac: interrupted (Ctrl-C)" in proc.stderr


# ------------------------------------------------- rough edges


@pytest.mark.slow
def test_quiet_single_run_prints_nothing_and_logs_go_to_stderr(tmp_path):
    loud = uamdac_cli(
        "policy.names=[greedy]", "evaluate.figures=false", f"hydra.run.dir={tmp_path / 'loud'}"
    )
    assert loud.returncode == 0, loud.stderr
    assert loud.stdout.startswith("evaluate.mode=as_scheduled")  # the tables, on stdout
    assert "] trips: " not in loud.stdout and "] trips: " in loud.stderr  # the log, on stderr
    quiet = uamdac_cli(
        "--quiet",
        "policy.names=[greedy]",
        "evaluate.figures=false",
        f"hydra.run.dir={tmp_path / 'q'}",
    )
    assert quiet.returncode == 0 and quiet.stdout == "" and quiet.stderr == ""
    assert (tmp_path / "q" / "metrics.parquet").is_file()
    failed = uamdac_cli("corridor.lanes=0", f"hydra.run.dir={tmp_path / 'failed'}")
    assert failed.returncode == 2 and not (tmp_path / "failed").exists()  # no folder of a log


def test_a_comma_list_without_dash_m_hints_at_it():
    from uamdac.api import compose

    hint = r"corridor.lanes=2,4: a comma list sweeps several runs; add -m \(python -m uamdac -m"
    with pytest.raises(ConfigError, match=hint):
        compose(["corridor.lanes=2,4"])


def test_a_semicolon_delimited_table_is_named_as_such(tmp_path, capsys):
    series = tmp_path / "d.csv"
    series.write_text("direction;slot;aircraft\nCC->SV;0;3\n")
    assert execute(compose_cfg(["demand=series", f"demand.path={series}"]), tmp_path / "a") == 2
    one_line(capsys.readouterr().err, "d.csv looks ';'-delimited", "write it comma-separated")
    folder = network_copy(tmp_path)
    (folder / "corridors.csv").write_text("corridor;a;b\nCC-SV;CC;SV\n")
    assert execute(compose_cfg([f"network.path={folder}"]), tmp_path / "b") == 2
    one_line(capsys.readouterr().err, "corridors.csv: looks ';'-delimited")


def test_a_value_given_twice_is_one_run_and_max_runs_must_be_a_limit():
    from hydra import compose, initialize_config_dir
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from uamdac.sweep import grid

    with initialize_config_dir(version_base="1.3", config_dir=str(ROOT / "uamdac" / "conf")):
        primary = compose(config_name="config", return_hydra_config=True)
    overrides = OverridesParser.create().parse_overrides(["corridor.lanes=2,2:3"])
    assert grid.build(overrides, primary, 10_000).dims == (("corridor.lanes=2",
                                                            "corridor.lanes=3"),)  # fmt: skip
    for limit in (0, -5):
        with pytest.raises(grid.GridError, match=f"hydra.sweeper.max_runs: must be >= 1, got "
                           f"{limit}"):  # fmt: skip
            grid.build(overrides, primary, limit)


@pytest.mark.parametrize(
    ("overrides", "files", "needles"),
    [
        (["demand=series", "demand.path={tmp}/d.csv"],
         {"d.csv": "direction,slot,time,aircraft\nCC->SV,0,05:00,3\n"},
         ["d.csv: has both 'slot' and 'time': keep one"]),
        (["forecast.sigma0=1000"], {}, ["forecast.sigma0: must be <= 3, got 1000",
                                        "nearly every slot rounds to 0"]),
        (["forecast.growth_per_hour=50"], {}, ["forecast.growth_per_hour: must be <= 3"]),
    ],
)  # fmt: skip
def test_inputs_that_were_taken_silently(tmp_path, capsys, overrides, files, needles):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    cfg = compose_cfg([o.replace("{tmp}", str(tmp_path)) for o in overrides])
    assert execute(cfg, tmp_path / "run") == 2
    one_line(capsys.readouterr().err, *needles)


def test_a_terminal_capacity_above_the_count_bound_is_refused(tmp_path, capsys):
    frame = pd.read_csv(ROOT / "uamdac" / "networks" / "cc_sv" / "regions.csv", dtype=str)
    folder = network_copy(tmp_path, regions=frame.assign(ops_per_slot=["1e20", ""]))
    assert execute(compose_cfg([f"network.path={folder}"]), tmp_path / "run") == 2
    one_line(capsys.readouterr().err, "regions.csv row 1: ops_per_slot must be at most 1,000,000")


def test_api_frames_have_the_dtypes_of_the_files(tmp_path):
    tables = uamdac.run(["demand=profile", "policy.names=[greedy,fixed_split]",
                         "evaluate.figures=false"], outdir=tmp_path)  # fmt: skip
    for name in ("metrics", "schedule", "demand"):
        written = pd.read_parquet(tmp_path / f"{name}.parquet")
        frame = getattr(tables, name)
        assert dict(frame.dtypes) == dict(written.dtypes), name
    assert isinstance(tables.metrics["policy"].dtype, pd.CategoricalDtype)


def test_an_unwritable_parquet_file_leaves_no_temporary_file(tmp_path):
    from uamdac.files import write_parquet

    target = tmp_path / "results.parquet"
    target.mkdir()  # a folder where the file should go: the rename fails
    with pytest.raises(OSError):
        write_parquet(pd.DataFrame({"a": [1]}), target)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.parquet"]


# ------------------------------------------------- one composer, one failure record (issue 18)


def test_the_command_line_the_api_and_a_sweep_job_compose_one_config():
    import yaml
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from uamdac.api import compose as compose_api
    from uamdac.compose import Varied

    overrides = ["network=bay_area", "corridor.lanes=4", "demand.pc=0.2", "solver=dp"]
    printed = uamdac_cli("--cfg", "job", *overrides)  # what the command line composes
    assert printed.returncode == 0, printed.stderr
    api = OmegaConf.to_container(compose_api(overrides), resolve=True)
    assert yaml.safe_load(printed.stdout) == api
    first = ["network=bay_area", "corridor.lanes=2", "demand.pc=0.3", "solver=auto"]
    with initialize_config_dir(version_base="1.3", config_dir=str(ROOT / "uamdac" / "conf")):
        varied = Varied(compose(config_name="config", overrides=first), first,
                        ["network", "demand", "solver"], config_name="config")  # fmt: skip
        assert OmegaConf.to_container(varied(overrides), resolve=True) == api


def test_a_failure_is_one_record_type_with_one_line(tmp_path):
    from uamdac.errors import one_line as line_of
    from uamdac.sweep import progress
    from uamdac.sweep.records import Outcome

    progress.reset(tmp_path)
    failed = Outcome.failed(3, ValueError("bad\nsecond line"), seconds=1.5)
    assert failed == Outcome(3, "failed", "ValueError: bad", 1.5)
    assert Outcome.failed(4, ConfigError("corridor.lanes: must be >= 1")).error == (
        "corridor.lanes: must be >= 1"
    )
    assert line_of(KeyboardInterrupt()) == "interrupted (Ctrl-C)"
    progress.mark(tmp_path, failed)
    progress.mark(tmp_path, Outcome(5, "skipped"))
    assert progress.ended(tmp_path) == {3: failed, 5: Outcome(5, "skipped")}
    with pytest.raises(AssertionError):
        Outcome(1, "done")  # a status outside ok, skipped, failed


@pytest.mark.slow
def test_a_double_ctrl_c_on_a_sweep_exits_130_with_the_resume_line(tmp_path):
    import os
    import signal
    import time

    from test_sweep import wait_for_runs

    sweep = tmp_path / "s"
    proc = _started(["-m", "corridor.lanes=2:11", "policy.names=[dynamic,rolling]",
                     f"hydra.sweep.dir={sweep}"])  # fmt: skip
    wait_for_runs(sweep, 1)
    os.killpg(proc.pid, signal.SIGINT)  # the terminal's Ctrl-C reaches the workers too
    time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    one_line(err, "uamdac: interrupted:", f"hydra.sweep.dir={sweep} to resume")
