"""The 40-point sweep end to end, through the real command line (Hydra's multirun, the joblib
launcher on 2 workers, the gather and the sweep figures): wall seconds against the sum of the
runs' solve seconds, and the ratio wall / (sum of solve seconds / 2 workers) — 1 would mean
the two workers did nothing but solve.

The grid is the paper's sensitivity sweep (5 lane counts × p_c 0.1…0.8) once ``demand.pc``
exists (trip-level demand, issue 3); until then 5 lane counts × 8 demand seeds, the same
40-run shape on the profile demand. Each repeat is a whole sweep (~20 s), so at most 3.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from benchmarks import Row
from uamdac.config import register_configs

ROOT = Path(__file__).resolve().parents[1]
SENSITIVITY = ["sweep=sensitivity"]
STAND_IN = ["corridor.lanes=2,4,6,8,10", "demand.seed=1:8", "policy.names=[dynamic]",
            "corridor.tau=2"]  # fmt: skip
WORKERS = 2


def grid() -> tuple[list[str], str]:
    """The sweep's overrides and a note saying which grid it is."""
    register_configs()
    with initialize_config_dir(version_base="1.3", config_dir=str(ROOT / "conf")):
        has_pc = OmegaConf.select(compose(config_name="config"), "demand.pc") is not None
    if has_pc:
        return SENSITIVITY, "sweep=sensitivity (L x p_c)"
    return STAND_IN, "5 lane counts x 8 seeds (no demand.pc yet)"


def sweep(args: list[str], folder: Path) -> float:
    started = time.perf_counter()
    command = [sys.executable, "-m", "uamdac", "-m", *args, f"hydra.sweep.dir={folder}"]
    subprocess.run(command, cwd=ROOT, check=True, capture_output=True)
    return time.perf_counter() - started


def run(repeats: int) -> list[Row]:
    args, note = grid()
    walls, solves, ratios, resumes = [], [], [], []
    for _ in range(max(1, min(repeats, 3))):
        with tempfile.TemporaryDirectory() as tmp:
            folder = Path(tmp) / "sweep"
            wall = sweep(args, folder)
            results = pd.read_parquet(folder / "results.parquet")
            solve = float(results["solve_seconds"].sum())
            walls.append(wall)
            solves.append(solve)
            ratios.append(wall / (solve / WORKERS))
            resumes.append(sweep(args, folder))  # every run complete: all skipped
    section = "40-point sweep (2 workers)"
    return [
        Row(section, "wall seconds", statistics.median(walls), "s", note),
        Row(section, "sum of the runs' solve seconds", statistics.median(solves), "s"),
        Row(
            section,
            "wall / (solve sum / 2)",
            statistics.median(ratios),
            "x",
            "1 = both workers only solving",
        ),
        Row(
            section,
            "resume of the finished sweep",
            statistics.median(resumes),
            "s",
            "every run skipped",
        ),
    ]
