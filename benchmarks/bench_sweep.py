"""The paper's 40-point sensitivity sweep end to end, through the real command line (Hydra's
multirun, the joblib launcher on 2 workers, the gather and the sweep figures): wall seconds
against the sum of the runs' solve seconds, and the ratio wall / (sum of solve seconds / 2
workers) — 1 would mean the two workers did nothing but solve.

It runs twice: with the default ``solver=auto`` (the exact DP, ~1 ms a solve, so the ratio
measures Hydra's and the pipeline's overhead against almost nothing) and with
``solver=highs`` (~0.1 s a solve, the ratio the sweep machinery was tuned against). Each
repeat is a whole sweep (20-40 s), so at most 2 per solver.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

from benchmarks import Row

ROOT = Path(__file__).resolve().parents[1]
WORKERS = 2
RUNS = 40


def sweep(args: list[str], folder: Path) -> float:
    started = time.perf_counter()
    command = [sys.executable, "-m", "uamdac", "sweep=sensitivity", *args,
               f"hydra.sweep.dir={folder}"]  # fmt: skip
    subprocess.run(command, cwd=ROOT, check=True, capture_output=True)
    return time.perf_counter() - started


def measure(solver: str, repeats: int) -> list[Row]:
    walls, solves, resumes = [], [], []
    for _ in range(max(1, min(repeats, 2))):
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp) / "sweep"
            walls.append(sweep([f"solver={solver}"], folder))
            results = pd.read_parquet(folder / "results.parquet")
            # both evaluation modes repeat a run's solve seconds: count each run once
            solves.append(
                float(results.loc[results["mode"] == "as_scheduled", "solve_seconds"].sum())
            )
            resumes.append(sweep([f"solver={solver}"], folder))  # every run complete: all skipped
    wall, solve = statistics.median(walls), statistics.median(solves)
    section = f"40-point sweep, solver={solver}"
    return [
        Row(section, "wall seconds", wall, "s", f"median of {len(walls)}, 2 workers"),
        Row(section, "sum of the runs' solve seconds", solve, "s"),
        Row(
            section,
            "wall / (solve sum / 2)",
            wall / (solve / WORKERS),
            "x",
            "1 = both workers only solving",
        ),
        Row(section, "wall per run x 2 workers", wall * WORKERS / RUNS, "s", "cost of one run"),
        Row(
            section,
            "resume of the finished sweep",
            statistics.median(resumes),
            "s",
            "every run skipped",
        ),
    ]


def run(repeats: int) -> list[Row]:
    return [*measure("auto", repeats), *measure("highs", repeats)]
