"""The colon range: exact values and types, every error, ranges inside lists and on the command
line, the sweep files that use it, the grid guard and the queue of runs."""

from __future__ import annotations

from decimal import Decimal

import pytest
from conftest import CONF, ROOT
from hydra import compose, initialize_config_dir
from hydra._internal.config_search_path_impl import ConfigSearchPathImpl
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import ConfigCompositionException

from hydra_plugins.uamdac_sweeper.sweeps_source import SweepsConfigSource, SweepsSearchPath
from uamdac.sweep import grid, ranges
from uamdac.sweep.grid import GridError

SWEEPS = sorted(p.stem for p in (ROOT / "uamdac" / "sweeps").glob("*.yaml"))


@pytest.mark.parametrize(
    ("text", "values"),
    [
        ("0.1:0.8", ["0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8"]),
        ("2:10", [str(n) for n in range(2, 11)]),
        ("2:10:2", ["2", "4", "6", "8", "10"]),
        ("0.1:0.3:0.05", ["0.1", "0.15", "0.2", "0.25", "0.3"]),
        ("0.10:0.13", ["0.1", "0.11", "0.12", "0.13"]),  # the finest place written: 0.01
        ("-1:1", ["-1", "0", "1"]),
        ("0:1:0.3", ["0", "0.3", "0.6", "0.9"]),  # stops at the last value below stop
        ("5:5", ["5"]),
        ("2.0:4.0:1", ["2", "3", "4"]),
    ],
)
def test_expansion_gives_exact_decimals(text, values):
    expanded = ranges.expand(text)
    assert [ranges.fmt(v) for v in expanded] == values
    assert all(isinstance(v, Decimal) for v in expanded)


@pytest.fixture(scope="module")
def primary():
    """The composed primary config of a multirun (with its hydra node), as the sweeper sees it."""
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        return compose(config_name="config", return_hydra_config=True)


def expand(text: str, cfg) -> str:
    """One argument as the sweeper expands it, written back as one comma list."""
    (override,) = OverridesParser.create().parse_overrides([text])
    texts = grid.dimension(override, cfg)
    return texts[0].split("=", 1)[0] + "=" + ",".join(t.split("=", 1)[1] for t in texts)


def swept_values(text: str, cfg) -> list:
    """The typed values Hydra hands the runs for one argument: each run's ``key=value``."""
    (override,) = OverridesParser.create().parse_overrides([text])
    runs = OverridesParser.create().parse_overrides(grid.dimension(override, cfg))
    return [o.value() for o in runs]


def test_integer_keys_get_integers_and_float_keys_exact_floats(primary):
    assert expand("corridor.lanes=2:10:2", primary) == "corridor.lanes=2,4,6,8,10"
    lanes = swept_values("corridor.lanes=2:10:2", primary)
    assert lanes == [2, 4, 6, 8, 10] and all(type(v) is int for v in lanes)
    weights = swept_values("policy.c_s=0.1:0.3:0.1", primary)
    assert weights == [0.1, 0.2, 0.3] and all(type(v) is float for v in weights)
    assert 0.1 + 0.2 != 0.3 and weights[2] == 0.3  # no float drift
    assert swept_values("policy.c_w=0:0.02", primary) == [0, 0.01, 0.02]
    assert expand("+corridor.lanes=2:3", primary) == "+corridor.lanes=2,3"  # prefix kept


def test_other_values_and_sweep_syntax_pass_through(primary):
    for text in ("corridor.lanes=2,4", "policy.c_s=0.5", "horizon.start=05:00",
                 "policy.names=[dynamic]"):  # fmt: skip
        assert expand(text, primary) == text
    assert swept_values("corridor.lanes=range(2,5)", primary) == [2, 3, 4]
    assert swept_values("policy.c_s=choice(0,1)", primary) == [0, 1]
    assert swept_values("horizon.start=05:00,06:30", primary) == ["05:00", "06:30"]


def test_a_range_inside_a_comma_list_expands_in_place(primary):
    assert swept_values("corridor.lanes=1:3,7", primary) == [1, 2, 3, 7]
    assert swept_values("policy.c_s=0,0.1:0.3", primary) == [0, 0.1, 0.2, 0.3]
    # the command line hands a lone range to the sweeper as a one-value sweep
    parser = OverridesParser.create()
    deferred = grid.defer_range("demand.pc=0.1:0.3", parser)
    assert deferred == "demand.pc=choice(0.1:0.3)"
    assert swept_values(deferred, primary) == [0.1, 0.2, 0.3]
    assert swept_values(grid.defer_range("horizon.start=05:00", parser), primary) == ["05:00"]
    for text in ("corridor.lanes=2,4", "hydra.sweep.dir=a:b", "policy.names=[a:b]", "-m"):
        assert grid.defer_range(text, parser) == text


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("demand.seed=8:1", r"^demand.seed: stop 1 is below start 8 in the range '8:1'"),
        ("policy.c_s=0.8:0.1", r"^policy.c_s: stop 0.1 is below start 0.8"),
        ("demand.seed=a:b", r"^demand.seed: 'a' is not a number in the range 'a:b'$"),
        ("policy.c_s=0.1:x", r"^policy.c_s: 'x' is not a number"),
        ("policy.c_s=0:1:0", r"^policy.c_s: the step must be > 0, got 0 "),
        ("policy.c_s=0:1:-0.5", r"^policy.c_s: the step must be > 0, got -0.5 "),
        ("demand.seed=1:2:3:4", r"^demand.seed: a range is start:stop or start:stop:step"),
        ("demand.seed=1:", r"^demand.seed: '' is not a number"),
        ("corridor.lanes=2:10:0.5", r"^corridor.lanes: the range '2:10:0.5' gives 2.5 on an "
                                    r"integer key$"),
        ("corridor.lanes=0:100000", r"^corridor.lanes: the range '0:100000' gives 100001 values"),
        ("evaluate.figures=0:1", r"^evaluate.figures: a range needs a numeric key; this one is "
                                 r"bool"),
        ("corridor.y0=0:2", r"^corridor.y0: a range needs a numeric key; this one is list"),
    ],
)  # fmt: skip
def test_malformed_ranges_are_one_line_errors_naming_the_key(primary, text, message):
    with pytest.raises(GridError, match=message) as err:
        expand(text, primary)
    assert "\n" not in str(err.value)


def test_a_single_run_rejects_a_range_saying_to_add_dash_m_and_keeps_clock_times():
    import uamdac.api
    from uamdac.errors import ConfigError

    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        with pytest.raises(ConfigCompositionException):
            compose(config_name="config", overrides=["corridor.lanes=2:4"])
        cfg = compose(config_name="config", overrides=["horizon.start=05:00"])
    assert cfg.horizon.start == "05:00"
    with pytest.raises(ConfigError) as err:
        uamdac.api.compose(["demand.pc=0.1:0.3"])
    assert str(err.value) == (
        "demand.pc=0.1:0.3: a colon range sweeps several runs; add -m "
        "(python -m uamdac -m demand.pc=0.1:0.3 ...)"
    )


def test_sweep_files_keep_unquoted_ranges_as_ranges(tmp_path):
    (tmp_path / "t.yaml").write_text(
        "# @package _global_\nhydra:\n  sweeper:\n    params:\n      corridor.lanes: 2:10\n"
        "corridor:\n  tau: 3\n"
    )
    source = SweepsConfigSource(provider="test", path=f"uamdac-sweeps://{tmp_path}")
    loaded = source.load_config("sweep/t")
    assert loaded.config.hydra.sweeper.params["corridor.lanes"] == "2:10"  # YAML 1.1 says 130
    assert loaded.config.corridor.tau == 3 and loaded.header["package"] == "_global_"
    assert source.list("sweep", None) == ["t"] and source.is_group("sweep")


def test_the_sweep_group_joins_uamdacs_search_path_only(tmp_path):
    """The plugin, not config.yaml, adds the group, so --help (which lists groups before the
    primary config is read) shows it; another app's search path stays as it was."""
    ours, other = ConfigSearchPathImpl(), ConfigSearchPathImpl()
    ours.append("main", str(CONF))
    other.append("main", str(tmp_path))
    for search_path in (ours, other):
        SweepsSearchPath().manipulate_search_path(search_path)
    assert [e.path for e in ours.get_path()] == [str(CONF), "uamdac-sweeps://sweeps"]
    assert [e.path for e in other.get_path()] == [str(tmp_path)]


@pytest.mark.parametrize("name", SWEEPS)
def test_every_sweep_file_composes_as_the_group_sweep(name):
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        cfg = compose(config_name="config", overrides=[f"sweep={name}"], return_hydra_config=True)
    params = cfg.hydra.sweeper.params
    assert params and all(isinstance(v, str) for v in params.values())
    assert str(cfg.hydra.mode) == "RunMode.MULTIRUN"


def test_the_declared_sweeps_are_the_papers():
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):

        def params(name):
            cfg = compose(config_name="config", overrides=[f"sweep={name}"],
                          return_hydra_config=True)  # fmt: skip
            return dict(cfg.hydra.sweeper.params), cfg

        sensitivity, cfg = params("sensitivity")
        lanes, _ = params("lanes")
        flush, _ = params("flush")
    assert sensitivity == {"corridor.lanes": "2,4,6,8,10", "demand.pc": "0.1:0.8"}
    assert list(cfg.policy.names) == ["dynamic"] and cfg.corridor.tau == 2
    assert [ranges.fmt(v) for v in ranges.expand(lanes["corridor.lanes"])] == [
        str(n) for n in range(2, 11)
    ]
    assert flush == {"corridor.tau": "0:4"}


def test_a_grid_over_the_limit_is_refused_with_its_count_without_enumerating_it(primary):
    parser = OverridesParser.create()
    overrides = parser.parse_overrides(
        ["demand.seed=1:1000", "policy.c_s=0:99", "corridor.lanes=1:1000"]
    )
    with pytest.raises(GridError) as err:
        grid.build(overrides, primary, max_runs=10_000)
    assert str(err.value).startswith(
        "the grid has 100,000,000 runs (1000 demand.seed × 100 policy.c_s × 1000 "
        "corridor.lanes), more than hydra.sweeper.max_runs=10,000"
    )
    texts = ["corridor.lanes=2,4", "demand.pc=0.1:0.3", "policy.names=[dynamic]"]
    small = grid.build(parser.parse_overrides(texts), primary, 10_000)
    assert small.size == 6 and small.swept == ["corridor.lanes", "demand.pc"]
    first = ["corridor.lanes=2", "demand.pc=0.1", "policy.names=[dynamic]"]
    assert next(small.points()) == first


def test_the_queue_keeps_runs_that_share_demand_together_and_starts_a_job_per_worker():
    # 5 lane counts x 8 capture rates, interleaved: demand depends on p_c only
    runs = [(n, [f"corridor.lanes={lanes}", f"demand.pc={pc}"])
            for n, (lanes, pc) in enumerate((lanes, pc) for lanes in range(5)
                                            for pc in range(8))]  # fmt: skip
    ordered, starts = grid.queue(runs, workers=2, runs_per_job=None)
    assert sorted(n for n, _ in ordered) == list(range(40)) and starts == [0, 20]
    groups = [grid.demand_group(o) for _, o in ordered]
    assert [groups[k] for k in range(0, 40, 5)] == [(f"demand.pc={pc}",) for pc in range(8)]
    assert all(groups[k] == groups[k - k % 5] for k in range(40))  # each group's 5 runs together
    # a job starts at a demand group's first run when one is within half a share
    assert grid.queue(runs, workers=3, runs_per_job=None)[1] == [0, 15, 25]
    # one demand for every run: even starts, so that both workers have work
    same = [(n, [f"corridor.lanes={n}"]) for n in range(5)]
    assert grid.queue(same, 2, None) == (same, [0, 2])
    assert grid.queue(runs, 2, runs_per_job=10)[1] == [0, 10, 20, 30]
    assert grid.queue(runs[:1], 2, None)[1] == [0] and grid.queue([], 2, None) == ([], [])
    assert grid.demand_group(["corridor=pair", "corridor.lanes=2", "dispatch.cap=3"]) == (
        "corridor=pair", "dispatch.cap=3")  # fmt: skip


def test_a_job_runs_its_share_then_takes_the_share_before_its_own_from_the_end():
    assert grid.job_order(6, [0, 3], 0) == [0, 1, 2, 5, 4, 3]
    assert grid.job_order(6, [0, 3], 3) == [3, 4, 5, 2, 1, 0]
    assert grid.job_order(9, [0, 3, 6], 3) == [3, 4, 5, 2, 1, 0, 8, 7, 6]
    assert grid.job_order(4, [1], 2) == [2, 3, 0, 1]  # a start the queue does not list
    assert grid.job_order(1, [0], 0) == [0]
    for count, workers in ((40, 2), (40, 3), (7, 4), (12, 5)):  # every run, once, for any job
        starts = grid.queue([(n, [f"demand.pc={n}"]) for n in range(count)], workers, None)[1]
        for start in starts:
            assert sorted(grid.job_order(count, starts, start)) == list(range(count))
