"""``make paper`` end to end: the real runs, REPORT.md with ours / paper / ratio, the figures."""

from __future__ import annotations

import subprocess
import sys

import pytest
from conftest import ROOT

from uamdac.report import has_trip_demand


@pytest.mark.slow
def test_the_report_compares_every_results_number_and_regenerates_the_figures(tmp_path):
    out = tmp_path / "paper"
    proc = subprocess.run([sys.executable, "-m", "uamdac.report", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=900)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    report = (out / "REPORT.md").read_text()
    assert "| Dynamic (MILP) | shortfall (aircraft) |" in report and "| 299 |" in report
    assert "| Greedy reactive | deactivations |" in report and "| 75 |" in report
    assert "| aircraft demand / day | 2,305 | ≈2,280 | 1.01 |" in report
    for figure in ("fig3_demand", "fig4_dynamic_capacity", "fig6_schedules", "fig7_comparison",
                   "lanes_aircraft"):  # fmt: skip
        assert f"figures/{figure}.png" in report
        assert (out / "figures" / f"{figure}.png").stat().st_size > 10_000, figure
    if not has_trip_demand():  # says so instead of guessing
        assert "Fig. 5 is not regenerated" in report and "Fig. 8 is not regenerated" in report
        assert "which has not landed" in report
    assert (out / "lanes" / "results.parquet").is_file()
