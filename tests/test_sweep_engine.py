"""The sweep engine's parts in process: configs varied like composition, claimed folders, resume
records against truncated and corrupt files, the progress line, the replication statistics,
public Hydra interfaces only, and what importing the light modules loads."""

from __future__ import annotations

import contextlib
import io
import json
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from conftest import CONF, ROOT
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf, open_dict, read_write

from uamdac.compose import Varied, config_yaml
from uamdac.sweep import folders, job, progress, records
from uamdac.sweep.gather import replicate_keys, summary
from uamdac.sweep.grid import GridError


def test_a_run_config_varied_in_place_is_the_composed_one():
    base = ["corridor.lanes=2", "demand.pc=0.1", "policy.names=[dynamic]", "solver=auto"]
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):

        def composed(overrides):
            return compose(config_name="config", overrides=overrides)

        configs = Varied(composed(base), base, ["demand", "solver", "corridor", "policy"],
                         config_name="config")  # fmt: skip
        for run in (
            ["corridor.lanes=6", "demand.pc=0.1", "policy.names=[dynamic]", "solver=auto"],
            ["corridor.lanes=6", "demand.pc=0.3", "policy.names=[dynamic,greedy]", "solver=auto"],
            ["corridor.lanes=4", "demand.pc=0.3", "policy.names=[dynamic]", "solver=dp"],  # group
            ["corridor.lanes=2", "demand.pc=0.1", "policy.names=[dynamic]", "solver=auto"],
        ):
            varied = OmegaConf.to_yaml(configs(run), resolve=True)
            assert varied == OmegaConf.to_yaml(composed(run), resolve=True), run
            assert records.config_hash(configs(run)) == records.config_hash(composed(run))
        # a run whose values fail half-way (lanes set, then a p_c that is not a number)
        # leaves no trace in the next run's config
        with pytest.raises(Exception, match=r"demand\.pc"):
            configs(["corridor.lanes=9", "demand.pc=x", "policy.names=[dynamic]", "solver=auto"])
        assert OmegaConf.to_yaml(configs(base), resolve=True) == OmegaConf.to_yaml(
            composed(base), resolve=True
        )


def test_a_run_config_text_is_omegaconfs_own():
    """A run's ``.hydra/config.yaml`` (and its identity) is written by libyaml with OmegaConf's
    rule for strings: the text is ``OmegaConf.to_yaml``'s, byte for byte."""
    awkward = "n Off YES 1 1.5 1e3 -2 nan inf null ~ 0x1f 1_000 3. #c it's ünï 'q'".split()
    awkward += ["", " x", "a: b", "yes please", "a\nb"]
    tricky = {"list": awkward, "map": {w or "empty": w for w in awkward}, "none": None,
              "float": 1.0, "mixed": [1, True, None, 2.5]}  # fmt: skip
    tricky = OmegaConf.create(tricky)
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        configs = [compose(config_name="config", overrides=o) for o in
                   ([], ["corridor.lanes=4", "demand.pc=0.25"], ["network=bay_area"])]  # fmt: skip
    for cfg in [tricky, *configs]:
        assert config_yaml(cfg) == OmegaConf.to_yaml(cfg, resolve=True)


def test_a_job_runs_on_from_its_first_run_and_takes_the_runs_no_job_has_claimed(tmp_path):
    runs = [(n, ["corridor.lanes=2", f"policy.c_s={c_s}", "policy.names=[fixed_split]"])
            for n, c_s in enumerate((0.1, 0.2, 0.3, 0.4, 0.5))]  # fmt: skip
    names = {n: f"run{n}" for n, _ in runs}
    job.write_queue(tmp_path, runs, [0, 2], names)
    progress.reset(tmp_path)  # as the sweeper does before launching
    assert job.claim(tmp_path, 2) and not job.claim(tmp_path, 2)  # job 1 took its first run
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        cfg = compose(config_name="config", overrides=runs[2][1], return_hydra_config=True)
    with open_dict(cfg):
        hydra_cfg = cfg.pop("hydra")
    with read_write(hydra_cfg), open_dict(hydra_cfg):
        hydra_cfg.sweep.dir, hydra_cfg.job.num = str(tmp_path), 1
    # job 1 (whose config Hydra composed for run 2) goes on from 3 to the end of its share,
    # then takes job 0's share from its end backward; it skips run 2, which it had claimed
    outcomes = job.run_job(cfg, hydra_cfg)
    assert [(o.run, o.status) for o in outcomes] == [(n, "ok") for n in (3, 4, 1, 0)]
    assert not (tmp_path / "run2").exists()
    for num, overrides in runs[:2] + runs[3:]:
        record = json.loads((tmp_path / f"run{num}" / "run.json").read_text())
        assert record["job"] == 1 and record["overrides"] == overrides
        config = OmegaConf.load(tmp_path / f"run{num}" / ".hydra" / "config.yaml")
        assert config.policy.c_s == float(overrides[1].split("=")[1])
    assert job.run_job(cfg, hydra_cfg) == []  # every run claimed: the job ends at once
    job.write_queue(tmp_path, runs, [0])  # a new launch clears the claims and the old jobs
    assert job.claim(tmp_path, 2)
    assert sorted(p.name for p in (tmp_path / ".jobs").glob("*.json")) == ["0.json", "runs.json"]


def test_run_folders_are_named_by_the_sweep_subdir_or_refused_in_one_line():
    job_node = OmegaConf.create({"name": "uamdac", "config": {"override_dirname": {
        "kv_sep": "=", "item_sep": ",", "exclude_keys": ["demand.seed"]}}})  # fmt: skip
    runs = [(0, ["demand.seed=1", "corridor.lanes=4", "demand.pc=0.1"]),
            (1, ["demand.seed=1", "corridor.lanes=2", "demand.pc=0.1"])]  # fmt: skip
    assert folders.run_names("${hydra.job.num}", runs, job_node) == {0: "0", 1: "1"}
    assert folders.run_names("${hydra.job.override_dirname}", runs, job_node) == {
        0: "corridor.lanes=4,demand.pc=0.1", 1: "corridor.lanes=2,demand.pc=0.1"}  # fmt: skip
    assert folders.run_names("${hydra.job.name}/${hydra.job.num}", runs, job_node)[1] == "uamdac/1"
    for pattern, message in (
        ("${corridor.lanes}", r"can be named by \$\{hydra.job.num\}, "),
        ("same", r"runs 0 and 1 would share the folder 'same'"),
        ("/tmp/${hydra.job.num}", r"run 0's folder '/tmp/0' is not a plain folder"),
        ("../${hydra.job.num}", r"not a plain folder inside the sweep folder"),
        (".jobs", r"'.jobs' is not a plain folder"),
    ):
        with pytest.raises(GridError, match=message) as err:
            folders.run_names(pattern, runs, job_node)
        assert str(err.value).startswith(f"hydra.sweep.subdir={pattern}: ")
        assert "\n" not in str(err.value)


GRID = {"grid": "abc", "runs": 4, "swept": ["corridor.lanes"]}


def test_two_sweeps_in_the_same_second_take_two_folders(tmp_path):
    stamp = tmp_path / "12-00-00"
    first = folders.claim(stamp, timestamped=True, grid=GRID, resume=False)
    second = folders.claim(stamp, timestamped=True, grid=GRID, resume=False)
    assert (first, second) == (stamp, tmp_path / "12-00-00-2")
    assert json.loads((second / ".sweep.json").read_text())["grid"] == "abc"


def test_a_named_folder_resumes_its_own_grid_and_refuses_another(tmp_path):
    folder = tmp_path / "named"
    assert folders.claim(folder, False, GRID, resume=False) == folder
    with pytest.raises(GridError, match=r"in use by a running sweep \(pid \d+ on "):
        folders.claim(folder, False, GRID, resume=False)  # this process holds it
    folders.release(folder)
    assert folders.claim(folder, False, GRID, resume=False) == folder  # same grid: resumed
    folders.release(folder)
    other = {**GRID, "grid": "def"}
    with pytest.raises(GridError) as err:
        folders.claim(folder, False, other, resume=False)
    assert str(err.value) == (
        f"hydra.sweep.dir={folder}: holds a different sweep (4 runs over corridor.lanes); "
        "choose another folder, or add hydra.sweeper.resume=true to run this grid into it "
        "(runs with the same overrides are kept)"
    )
    assert folders.claim(folder, False, other, resume=True) == folder
    folders.release(folder)
    # a lock left by a sweep that is gone is taken over
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    (folder / ".sweep.lock").write_text(json.dumps({"pid": int(dead.stdout), "host": folders.HOST}))
    assert folders.claim(folder, False, other, resume=False) == folder


def finished_run(outdir, digest="h1"):
    outdir.mkdir(parents=True)
    pd.DataFrame({"a": range(100)}).to_parquet(outdir / "metrics.parquet")
    files = {"metrics.parquet": records.file_digest(outdir / "metrics.parquet")}
    record = {"status": "ok", "config_hash": digest, "files": files, "overrides": ["x=1"],
              "source": records.source_digest()}  # fmt: skip
    records.write_record(outdir, record)


def test_a_truncated_or_corrupt_run_file_is_never_complete_and_never_crashes(tmp_path):
    run = tmp_path / "0"
    finished_run(run)
    assert records.is_complete(run, "h1") and records.is_complete(run, overrides=["x=1"])
    assert not records.is_complete(run, "h2") and not records.is_complete(run, overrides=["x=2"])
    table = run / "metrics.parquet"
    whole = table.read_bytes()
    table.write_bytes(whole[: len(whole) // 2])  # truncated
    assert not records.is_complete(run, "h1")
    table.write_bytes(whole[:-9] + b"corrupt!!")  # same size, other bytes
    assert not records.is_complete(run, "h1")
    table.write_bytes(whole)
    record = (run / "run.json").read_text()
    for broken in (record[: len(record) // 2], "\x00\xff garbage", "[1, 2]", ""):
        (run / "run.json").write_text(broken, encoding="latin-1")
        assert records.read_record(run) is None and not records.is_complete(run, "h1")
    (run / "run.json").unlink()
    assert not records.is_complete(run, "h1")


def test_the_progress_line_counts_and_estimates_from_the_runs_that_ran():
    out = io.StringIO()
    display = progress.Display(total=10, before=2, mode="lines", out=out)
    display.started = time.monotonic() - 30  # 30 s in, 2 runs skipped before the launch
    assert display.text(["skipped", "skipped", "ok", "ok", "failed"]) == (
        "5/10 runs, 1 failed, 2 skipped, 0:00:30 elapsed, ETA 0:00:50"
    )  # 3 runs in 30 s: 5 more take 50 s
    display.saw(12.0)  # ...but the first run began 12 s ago: 30 s included the start-up
    assert display.text(["skipped", "skipped", "ok", "ok", "failed"]).endswith("ETA 0:00:20")
    for done in range(1, 11):
        display.show(["ok"] * done)
    lines = out.getvalue().splitlines()
    assert len(lines) == 10 and lines[-1].startswith("[sweep] 10/10 runs, ")
    assert lines[-1].endswith("ETA 0:00:00")
    bar = io.StringIO()
    progress.Display(total=4, before=0, mode="bar", out=bar).show(["ok", "ok"], final=True)
    assert bar.getvalue().startswith("\r[sweep] [############------------] 2/4 runs")
    quiet = io.StringIO()
    progress.Display(4, 0, "quiet", quiet).show(["ok"], final=True)
    assert quiet.getvalue() == "" and progress.mode_for(quiet=True) == "quiet"


def test_t_quantiles_match_the_table_and_the_expansion_beyond_it():
    from uamdac.replicates import t975

    assert t975(1) == 12.7062 and t975(9) == 2.2622 and t975(30) == 2.0423
    for df, exact in ((40, 2.0211), (60, 2.0003), (120, 1.9799), (1e9, 1.9600)):
        assert abs(t975(df) - exact) < 2e-4, df
    assert np.isnan(t975(0))


def test_the_replication_summary_is_mean_std_n_and_a_t_interval():
    rows = []
    for run, (lanes, seed, served) in enumerate(
        [(2, 1, 10.0), (2, 2, 12.0), (2, 3, 17.0), (4, 1, 20.0), (4, 2, 20.0), (4, 3, 20.0)]
    ):
        rows.append({"run": run, "corridor.lanes": lanes, "demand.seed": seed, "mode": "m",
                     "policy": "dynamic", "corridor": "A-B", "status": "optimal",
                     "served": served, "solve_seconds": 0.1})  # fmt: skip
    results = pd.DataFrame(rows)
    results.attrs["swept"] = ["corridor.lanes", "demand.seed"]
    assert replicate_keys(results.attrs["swept"], None) == ["demand.seed"]
    assert replicate_keys(results.attrs["swept"], ["corridor.lanes"]) == ["corridor.lanes"]
    table = summary(results, ["demand.seed"])
    assert list(table.columns) == ["corridor.lanes", "mode", "policy", "corridor", "metric",
                                   "mean", "std", "n", "ci_low", "ci_high"]  # fmt: skip
    assert set(table["metric"]) == {"served"}  # timings and settings are not outcomes
    two = table[table["corridor.lanes"] == 2].iloc[0]
    std = np.std([10, 12, 17], ddof=1)  # 3.6056
    assert two["mean"] == 13 and two["n"] == 3 and two["std"] == pytest.approx(std)
    half = 4.3027 * std / np.sqrt(3)  # t(0.975, 2) = 4.3027
    assert (two["ci_low"], two["ci_high"]) == pytest.approx((13 - half, 13 + half))
    four = table[table["corridor.lanes"] == 4].iloc[0]
    assert four["std"] == 0 and four["ci_low"] == four["ci_high"] == 20


FORBIDDEN = [
    (re.compile(r"\bhydra\._internal\b"), "a private Hydra module"),
    (re.compile(r"\bomegaconf\._\w"), "a private OmegaConf module"),
    (re.compile(r"^\s*(?:hydra|omegaconf|OmegaConf|ConfigLoaderImpl|HydraConfig|GlobalHydra|"
                r"ConfigStore|DictConfig|ListConfig|Override|OverridesParser)\b[\w.]*\.\w+\s*=[^=]"),
     "an assignment to a Hydra or OmegaConf attribute"),
    (re.compile(r"\bsetattr\(\s*(?:hydra|omegaconf|OmegaConf|ConfigLoaderImpl)"),
     "a setattr on Hydra or OmegaConf"),
]  # fmt: skip


def test_the_package_and_its_plugins_use_public_hydra_and_omegaconf_only():
    offences = []
    for path in sorted([*(ROOT / "uamdac").rglob("*.py"), *(ROOT / "hydra_plugins").rglob("*.py")]):
        for number, line in enumerate(path.read_text().splitlines(), 1):
            offences += [f"{path.relative_to(ROOT)}:{number}: {what}: {line.strip()}"
                         for pattern, what in FORBIDDEN if pattern.search(line)]  # fmt: skip
    assert offences == []
    assert FORBIDDEN[2][0].search("ConfigLoaderImpl._apply_overrides_to_config = x")  # can fail


def test_importing_the_light_modules_loads_neither_pyomo_nor_matplotlib():
    code = (
        "import sys, uamdac\n"
        "light = sorted(m for m in sys.modules if m.split('.')[0] in "
        "('pandas', 'hydra', 'pyomo', 'matplotlib'))\n"
        "import uamdac.evaluate, uamdac.demand, uamdac.plots, uamdac.sweep.gather, "
        "uamdac.sweep.job, uamdac.sweep.grid, hydra_plugins.uamdac_sweeper.sweeper, "
        "uamdac.pipeline, uamdac.app, uamdac.solve, uamdac.solve.strategies\n"
        "print(light, any(m.split('.')[0] == 'pyomo' for m in sys.modules))\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'seaborn', 'scipy'}))\n"
        "uamdac.run([])  # the DP serves every corridor of the default day: HiGHS is not loaded\n"
        "print(any(m.split('.')[0] in ('pyomo', 'highspy') for m in sys.modules))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, check=True)  # fmt: skip
    # import uamdac loads none; the figures load seaborn (and scipy) only for its own palettes
    assert proc.stdout.splitlines() == ["[] False", "[]", "False"]
    code = "import sys, uamdac.sweep.gather, uamdac.sweep.job; print('matplotlib' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, check=True)  # fmt: skip
    assert proc.stdout.strip() == "False"
    # what the sweep's parent imports before it launches leaves pandas to load while jobs run
    code = ("import sys, hydra_plugins.uamdac_sweeper.sweeper\n"
            "from uamdac.sweep import folders, progress, records\n"
            "from uamdac.sweep.job import write_queue, stop_workers\n"
            "print('pandas' in sys.modules)")  # fmt: skip
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, check=True)  # fmt: skip
    assert proc.stdout.strip() == "False"


def test_figures_drawn_on_two_processes_are_all_written_and_a_failed_share_is_redrawn(tmp_path):
    import os

    from uamdac.plots import Drawing, draw_all

    parent = os.getpid()

    def figure(name, fail_in_copy=False, hang_in_copy=False, seconds=0.0):
        path = tmp_path / name

        def draw():
            if os.getpid() != parent and fail_in_copy:
                raise RuntimeError("only the forked copy fails")
            if os.getpid() != parent and hang_in_copy:
                time.sleep(60)
            time.sleep(seconds)
            path.write_text(f"{name} by {'parent' if os.getpid() == parent else 'copy'}")

        return Drawing(path, 1.0, draw)

    names = [f"f{k}.txt" for k in range(5)]
    assert draw_all([figure(n) for n in names], workers=2) == [tmp_path / n for n in names]
    assert all((tmp_path / n).read_text().startswith(f"{n} by ") for n in names)
    # the two take the figures one at a time from one queue: figures that each take a while
    # are shared out, whichever process is free taking the next
    slow = [figure(n, seconds=0.5) for n in names[:4]]
    assert draw_all(slow, workers=2) == [tmp_path / n for n in names[:4]]
    by = [(tmp_path / n).read_text().split(" by ")[1] for n in names[:4]]
    assert 1 <= by.count("copy") <= 3 and 1 <= by.count("parent") <= 3, by
    # the copy's share failed (or hung past the timeout): this process draws it again
    for broken in ({"fail_in_copy": True}, {"hang_in_copy": True}):
        for n in names:
            (tmp_path / n).unlink()
        drawings = [figure(n, **broken) for n in names]
        assert draw_all(drawings, workers=2, timeout=1.0) == [tmp_path / n for n in names]
        assert {(tmp_path / n).read_text().split(" by ")[1] for n in names} == {"parent"}

    # a figure that fails here raises here, and the copy is stopped and reaped
    def children() -> set[int]:  # zombies included: a child not reaped is still listed
        out = set()
        for stat in Path("/proc").glob("[0-9]*/stat"):
            with contextlib.suppress(OSError, IndexError, ValueError):
                if int(stat.read_text().rsplit(")", 1)[1].split()[1]) == parent:
                    out.add(int(stat.parent.name))
        return out

    before = children()
    bad = [figure(n) for n in names[:2]] + [Drawing(tmp_path / "x", 9.0, lambda: 1 / 0)]
    with pytest.raises(ZeroDivisionError):
        draw_all(bad, workers=2)
    assert children() == before  # the copy was stopped and reaped
    assert draw_all([figure("alone.txt")], workers=2) == [tmp_path / "alone.txt"]
    assert (tmp_path / "alone.txt").read_text() == "alone.txt by parent"


def test_the_sweep_heatmap_is_seaborns_on_matplotlib_alone(tmp_path):
    """The sweep figures' palettes and annotated heatmaps need no seaborn: viridis sampled as
    seaborn samples it, each cell annotated in the colour that reads on it, a missing value
    left empty."""
    import matplotlib.pyplot as plt
    import seaborn as sns

    from uamdac.plots.base import annotated_heatmap, palette_of

    assert np.allclose(palette_of("viridis", 5), sns.color_palette("viridis", 5))
    assert palette_of("deep", 3) == [tuple(c) for c in sns.color_palette("deep", 3)]
    grid = pd.DataFrame([[1.0, 50.0], [np.nan, 100.0]], index=[0.2, 0.1], columns=[2, 4])
    fig, ax = plt.subplots()
    annotated_heatmap(ax, grid, "viridis", ".0f", bar="served")
    texts = {t.get_text(): t.get_color() for t in ax.texts}
    assert texts == {"1": "white", "50": "white", "100": "black"}  # dark violet, light yellow
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0.2", "0.1"]  # first row on top
    assert ax.get_ylim() == (2.0, 0.0) and len(fig.axes) == 2  # the colour bar
    plt.close(fig)


def test_a_runs_columns_added_in_one_step_are_assigns_own():
    from uamdac.sweep.gather import with_columns

    frame = pd.DataFrame({"policy": pd.Categorical(["a", "b"]), "served": [1, 2],
                          "rate": [0.5, 0.25]})  # fmt: skip
    values = {"swept.corridor.lanes": 4, "swept.demand.pc": 0.3, "swept.network": "pair",
              "swept.flag": True, "run": 7, "run_dir": "7", "config_hash": None,
              "run_seconds": 0.2, "error": None}  # fmt: skip
    ours, theirs = with_columns(frame, values), frame.assign(**values)
    pd.testing.assert_frame_equal(ours, theirs)
    assert list(ours.dtypes.astype(str)) == list(theirs.dtypes.astype(str))
    clash = with_columns(frame, {"served": 0, "run": 1})  # a metric's own name: assign's answer
    pd.testing.assert_frame_equal(clash, frame.assign(served=0, run=1))


def test_runs_stacked_in_two_steps_are_the_one_step_table():
    from uamdac.sweep.gather import stacked, typed_concat, with_columns

    def run(num: int, served: list[float], lanes: object, seconds: float | None) -> tuple:
        policy = pd.Categorical(["a", "b"][: len(served)], categories=["a", "b"])
        frame = pd.DataFrame({"policy": policy,
                              "served": served, "gap": [1, 2][: len(served)]})  # fmt: skip
        if num == 1:  # a metric missing in one run: its integers get a gap
            frame["gap"] = np.nan
        values = {"swept.corridor.lanes": lanes, "run": num, "run_dir": str(num),
                  "config_hash": f"h{num}", "run_seconds": seconds, "error": None}  # fmt: skip
        return frame, values

    pieces = [run(0, [1.0, 2.0], 2, 0.5), run(1, [3.0, 4.0], 4, 0.25), run(2, [5.0], 6, 1.0)]
    ours = stacked(pieces)
    theirs = typed_concat([with_columns(*p) for p in pieces])
    pd.testing.assert_frame_equal(ours, theirs)
    assert list(ours.dtypes.astype(str)) == list(theirs.dtypes.astype(str))
    assert ours["gap"].dtype == "Int64" and ours["policy"].dtype == "category"
    # where each run's column would take its own dtype, the long way is left to the caller
    assert stacked([*pieces[:2], run(2, [5.0], 6.5, 1.0)]) is None  # 2, 4, then a float
    assert stacked([*pieces[:2], run(2, [5.0], 6, None)]) is None  # a run without seconds
    assert stacked([(pieces[0][0], {"served": 1})]) is None  # a value named like a metric
    assert stacked([pieces[0], (pieces[1][0].drop(columns="gap"), pieces[1][1])]) is None
    assert stacked([]) is None
