"""``make paper`` end to end: the real runs, REPORT.md with ours / paper / ratio, the figures."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from conftest import ROOT


@pytest.mark.slow
def test_the_report_compares_every_results_number_and_regenerates_the_figures(tmp_path):
    out = tmp_path / "paper"
    proc = subprocess.run([sys.executable, "-m", "uamdac.report", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=900)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    report = (out / "REPORT.md").read_text()
    # every quoted number of the paper sits beside ours with a ratio
    for row in (
        r"\| Dynamic \(MILP\) \| shortfall \(aircraft\) \| [\d,]+ \| 299 \| [\d.]+ \|",
        r"\| Greedy reactive \| deactivations \| [\d,]+ \| 75 \| [\d.]+ \|",
        r"\| captured passengers / day \| [\d,]+ \| 14,241 \| [\d.]+ \|",
        r"\| spilled at dispatch \| [\d,]+ \| 5,113 \| [\d.]+ \|",
        r"\| 10 \| [\d,]+ \| 4,610 \| [\d.]+ \|",  # Fig. 5 person-hours at L = 10
        r"\| served passengers \| 0.8 \| 10 \| [\d,]+ \| 22,572 \| [\d.]+ \|",
        r"\| Greedy reactive \| [\d,]+ \| [\d,]+ \| [1-9]\d* \|",
        r"\| no-UAM mean trip minutes \| \d+\.\d \| 89\.9 \| [\d.]+ \|",  # minutes keep a decimal
        r"\| dynamic_uncoupled \| [\d,]+ \| [\d,]+ \| [1-9][\d,]* \|",  # terminal shortfall > 0
    ):  # flush-enforced table
        assert re.search(row, report), row  # fmt: skip
    assert "missing" not in report and "Failed" not in report
    for figure in ("fig3_demand", "fig4_dynamic_capacity", "fig5_person_hours", "fig6_schedules",
                   "fig7_comparison", "fig8_sensitivity", "lanes_aircraft"):  # fmt: skip
        assert f"figures/{figure}.png" in report
        assert (out / "figures" / f"{figure}.png").stat().st_size > 10_000, figure
    for sweep in ("lanes", "sensitivity"):
        assert (out / sweep / "results.parquet").is_file()
