"""The real command line, in a subprocess: files, columns, help, and bad input."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pytest
from conftest import ROOT

SCHEDULE_COLUMNS = set(
    "policy corridor direction slot time lanes activated deactivated capacity demand served "
    "shortfall waste".split()
)
METRIC_COLUMNS = set(
    "policy corridor lanes capacity tau shortfall shortfall_rate waste deactivations "
    "mean_utilization served flush_violations objective solver status termination "
    "solver_objective bound gap build_seconds solve_seconds".split()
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
    for policy in ("dynamic", "fixed_split", "fixed_asymmetric", "greedy"):
        assert policy in proc.stdout
    assert "shortfall" in proc.stdout and "utilization" in proc.stdout
    for name in ("demand.parquet", "schedule.parquet", "metrics.parquet",
                 "capacity_vs_demand.png", "comparison.png", ".hydra/config.yaml"):  # fmt: skip
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
    assert set(pd.read_parquet(out / "schedule.parquet").columns) >= SCHEDULE_COLUMNS
    metrics = pd.read_parquet(out / "metrics.parquet")
    assert set(metrics.columns) >= METRIC_COLUMNS
    assert len(metrics) == 4
    assert set(pd.read_parquet(out / "demand.parquet").columns) >= {
        "corridor",
        "direction",
        "slot",
        "aircraft",
    }
    assert not list(out.glob(".*.tmp*"))


def test_overrides_reach_the_model(tmp_path):
    out = tmp_path / "run"
    proc = uamdac("corridor.lanes=8", "corridor.tau=3", "corridor.capacity=5",
                  "evaluate.figures=false", f"hydra.run.dir={out}")  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    metrics = pd.read_parquet(out / "metrics.parquet")
    assert (
        set(metrics["lanes"]) == {8}
        and set(metrics["tau"]) == {3}
        and set(metrics["capacity"]) == {5}
    )
    assert not list(out.glob("*.png"))


def test_help_lists_groups_and_examples():
    proc = uamdac("--help")
    assert proc.returncode == 0
    for text in ("demand: profile, replica, series, synthetic", "dispatch: default", "corridor:",
                 "policy:", "solver: highs", "Examples"):  # fmt: skip
        assert text in proc.stdout


def test_cfg_job_prints_the_resolved_config():
    proc = uamdac("--cfg", "job")
    assert proc.returncode == 0
    assert "lanes: 6" in proc.stdout and "c_s: 0.1" in proc.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["corridor.lanes=0"], "uamdac: error: corridor.lanes: must be an integer >= 1, got 0"),
        (["corridor.lanes=2.5"], "uamdac: error: corridor.lanes: Value '2.5' of type 'float'"),
        (["corridor.lane=3"], "uamdac: error: corridor.lane: Key 'lane' not in 'CorridorConfig'"),
        (["demand=series", "demand.path=missing.csv"], "demand.path: file not found: missing.csv"),
        (
            ["demand=nope"],
            "Could not find 'demand/nope' (available: profile, replica, series, synthetic)",
        ),
    ],
)
def test_bad_input_is_one_line_nonzero_and_writes_no_table(tmp_path, args, message):
    out = tmp_path / "run"
    proc = uamdac(*args, f"hydra.run.dir={out}")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert not list(out.glob("*.parquet")) if out.exists() else True
