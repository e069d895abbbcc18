"""``make paper`` end to end, run once: the real runs, REPORT.md, calibration.json with every
check pinned to its tolerance, and the regenerated figures."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pyarrow.parquet as pq
import pytest
from conftest import ROOT

from uamdac import report


@pytest.fixture(scope="module")
def paper(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "paper"
    proc = subprocess.run([sys.executable, "-m", "uamdac.report", "--out", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=1200)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return out


@pytest.mark.slow
def test_every_calibration_check_sits_on_its_side_of_its_tolerance(paper):
    records = {r["key"]: r for r in json.loads((paper / "calibration.json").read_text())}
    assert set(records) == {c.key for c in report.CHECKS}  # every check has a value
    for key, record in records.items():
        assert record["ours"] is not None, key
        expected = key not in report.CAUSES  # a listed cause means a known miss
        assert record["passed"] is expected, (
            f"{key}: ours {record['ours']}, paper {record['paper']} ({record['tolerance']}): "
            + ("now passes; drop its cause from report.CAUSES" if record["passed"]
               else "misses; fix it or add its cause to report.CAUSES")
        )  # fmt: skip
        assert (record["cause"] is None) is expected
    assert set(report.CAUSES) <= set(records)


@pytest.mark.slow
def test_the_report_states_provenance_both_readings_and_the_misses(paper):
    text = (paper / "REPORT.md").read_text()
    head = text.split("## ")[0]
    assert "git commit `" in head and "HiGHS" in head and "pandas" in head
    assert "checks pass" in head
    assert "## The dispatch rule: both readings" in text
    assert "`min_load` stays the default because it reproduces more of the paper" in text
    for key, cause in report.CAUSES.items():
        assert cause in text, key  # every miss is listed with its cause
    assert "not yet explained" not in text and "missing" not in text and "Failed" not in text
    assert "no ratio or check" in text  # the paper's solve time is not compared
    for folder in ("comparison", "comparison_full_only", "lanes", "sensitivity"):
        assert (paper / folder / "provenance.json").is_file(), folder
    assert "## Coupled network (beyond the paper)" in text
    assert re.search(r"\| dynamic_uncoupled \| [\d,]+ \| [\d,]+ \| [1-9][\d,]* \|", text)
    for figure in ("fig3_demand", "fig4_dynamic_capacity", "fig5_person_hours", "fig6_schedules",
                   "fig7_comparison", "fig8_sensitivity", "lanes_aircraft"):  # fmt: skip
        assert f"figures/{figure}.png" in text
        assert (paper / "figures" / f"{figure}.png").stat().st_size > 10_000, figure


@pytest.mark.slow
def test_every_table_of_the_paper_runs_is_documented_and_carries_provenance(paper):
    from uamdac import columns, provenance

    for path in paper.rglob("*.parquet"):  # the coupled run adds terminals.parquet
        assert path.stem in columns.TABLES, path
        undocumented = [c for c in pq.read_schema(path).names if not columns.documented(c)]
        assert not undocumented, f"{path}: {undocumented} missing from uamdac/columns.py"
        assert provenance.from_parquet(path)["uamdac"], path


def test_a_tolerance_reads_both_sides_and_ranges():
    assert report.VOLUME.passes(120, 100) and not report.VOLUME.passes(121, 100)
    assert report.VOLUME.passes(80, 100) and not report.VOLUME.passes(79, 100)
    assert report.FRACTION.passes(0.53, (0.36, 0.48)) and not report.FRACTION.passes(
        0.54, (0.36, 0.48)
    )
    assert report.EXACT.passes(6, 6) and not report.EXACT.passes(8, 10)


def test_first_zero_needs_zero_at_every_larger_lane_count():
    import pandas as pd

    assert report.first_zero(pd.Series({2: 5, 4: 0, 6: 0})) == 4
    assert report.first_zero(pd.Series({2: 0, 4: 3, 6: 0})) == 6  # a zero at 2 alone is not it
    assert report.first_zero(pd.Series({2: 5, 4: 1})) == report.NONE
