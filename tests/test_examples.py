"""The worked example in examples/ runs on a small real sweep and draws its figures."""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import ROOT


@pytest.mark.slow
def test_the_sweep_analysis_example_runs_on_a_real_sweep(tmp_path):
    sweep = tmp_path / "sweep"
    proc = subprocess.run(
        [sys.executable, "-m", "uamdac", "-m", "corridor.lanes=2,4", "demand.pc=0.2,0.3",
         "policy.names=[dynamic,greedy,fixed_split]",
         f"hydra.sweep.dir={sweep}"],
        cwd=tmp_path, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    out = tmp_path / "analysis"
    script = ROOT / "examples" / "analyse_sweep.py"
    proc = subprocess.run([sys.executable, str(script), str(sweep), "--out", str(out)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "made by uamdac" in proc.stdout and "commit" in proc.stdout
    assert "dynamic shortfall (aircraft / day)" in proc.stdout
    assert "baseline / dynamic on the same grid point" in proc.stdout
    for name in ("heatmap_shortfall.png", "lines_by_metric.png", "policy_comparison.png"):
        assert (out / name).stat().st_size > 10_000, name
