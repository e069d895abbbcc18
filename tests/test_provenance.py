"""Provenance on every result, and the parquet conventions: one conform step, one column
dictionary."""

from __future__ import annotations

import subprocess

import numpy as np
import pandas as pd
import pytest
from conftest import ROOT

from uamdac import __version__, columns, provenance
from uamdac.app import produce, typed_config


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """The default synthetic day (trip tables on), written by the real run path."""
    from conftest import compose_cfg

    out = tmp_path_factory.mktemp("run")
    config = typed_config(compose_cfg(["evaluate.trip_tables=true", "evaluate.figures=false"]))
    produce(config, out, sweep=False)
    return out


def test_every_run_folder_holds_its_provenance(run_dir):
    info = provenance.read(run_dir)
    expected = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"],
                              capture_output=True, text=True).stdout.strip()  # fmt: skip
    assert info["uamdac"] == __version__
    assert info["git_commit"] == (expected or "unknown")
    for key in ("python", "hydra", "pyomo", "highs", "pandas", "config_hash", "started",
                "ended", "cpu_count"):  # fmt: skip
        assert info[key], key
    assert info["started"] <= info["ended"]
    assert info["highs"].split(".")[0] == "1"  # highspy's version is HiGHS's
    for path in run_dir.glob("*.parquet"):  # the same record in every table's metadata
        assert provenance.from_parquet(path) == info, path.name


def test_git_commit_is_unknown_outside_a_checkout(tmp_path):
    assert provenance.git_commit(tmp_path) == "unknown"


def test_the_config_hash_is_stable_and_sees_every_group(typed):
    base = typed()
    assert provenance.config_hash(base) == provenance.config_hash(typed())
    for override in ("demand.pc=0.31", "dispatch.cap=5", "demand=profile",
                     "policy.fixed_asymmetric.blocks.0.forward=4"):  # fmt: skip
        assert provenance.config_hash(typed([override])) != provenance.config_hash(base), override


def test_every_written_column_is_documented_and_conformed(run_dir):
    for path in run_dir.glob("*.parquet"):
        frame = pd.read_parquet(path)
        undocumented = [c for c in frame.columns if not columns.documented(c)]
        assert not undocumented, f"{path.name}: {undocumented} missing from uamdac/columns.py"
        assert path.stem in columns.TABLES
        for name in frame.columns:
            dtype = frame[name].dtype
            assert str(dtype) != "object", f"{path.name}:{name} is object"
            if name in columns.CATEGORICAL:
                assert isinstance(dtype, pd.CategoricalDtype), f"{path.name}:{name} is {dtype}"
            elif pd.api.types.is_string_dtype(dtype):
                assert dtype == pd.StringDtype(na_value=np.nan), f"{path.name}:{name}: {dtype}"
    metrics = pd.read_parquet(run_dir / "metrics.parquet")
    assert not {"lanes", "capacity", "tau"} & set(metrics.columns)
    assert list(metrics["policy"].cat.categories[:2]) == ["dynamic", "fixed_split"]  # run order


def test_conform_changes_dtypes_never_values():
    frame = pd.DataFrame(
        {
            "policy": ["greedy", "dynamic", "greedy"],
            "spill_reason": pd.array(["wait", None, "closed"], dtype="string"),
            "error": [None, "boom", None],
            "served": [1, 2, 3],
        }
    )
    frame.attrs["swept"] = ["served"]
    out = columns.conform(frame)
    assert list(out["policy"].cat.categories) == ["greedy", "dynamic"]
    assert isinstance(out["spill_reason"].dtype, pd.CategoricalDtype)
    assert out["error"].dtype == pd.StringDtype(na_value=np.nan)
    assert out.attrs == {"swept": ["served"]}
    for name in frame.columns:
        assert list(out[name].astype(object).where(out[name].notna(), None)) == list(
            frame[name].astype(object).where(frame[name].notna(), None)
        )


def test_the_column_page_lists_every_table():
    page = columns.markdown()
    for table in columns.TABLES:
        assert f"## `{table}.parquet`" in page
    assert "| `mean_utilization` | fraction (0–1) |" in page
