"""The declared forecast sweep: its figure draws from a gathered results table, and the sweep
file asks for it by a name the plots module knows."""

from __future__ import annotations

import pandas as pd
import yaml
from conftest import ROOT, compose_cfg

from uamdac import plots
from uamdac.app import typed_config
from uamdac.pipeline import run


def test_the_sweep_file_asks_for_the_forecast_figure():
    spec = yaml.safe_load((ROOT / "uamdac" / "sweeps" / "forecast.yaml").read_text())["hydra"][
        "sweeper"
    ]
    assert spec["figures"]["extra"] == ["forecast_degradation"]
    assert set(spec["figures"]["extra"]) <= set(plots.EXTRA_FIGURES)
    assert set(spec["params"]) == {
        "forecast.sigma0",
        "policy.rolling.horizon_slots",
        "forecast.seed",
    }


def test_the_figure_draws_from_a_gathered_results_table(tmp_path):
    # A 2 x 2 grid with two seeds on a four-hour profile day, gathered like results.parquet.
    frames = []
    for sigma in (0, 0.5):
        for horizon in (3, 6):
            for seed in (1, 2):
                cfg = compose_cfg(["demand=profile", "horizon.end=08:00",
                                   "policy.names=[dynamic,rolling]", f"forecast.sigma0={sigma}",
                                   f"policy.rolling.horizon_slots={horizon}",
                                   f"forecast.seed={seed}"])  # fmt: skip
                frames.append(run(typed_config(cfg)).metrics)
    results = pd.concat(frames, ignore_index=True)
    path = plots.forecast_degradation(results, tmp_path / "forecast_degradation.png")
    assert path.is_file() and path.stat().st_size > 10_000
    assert not list(tmp_path.glob(".*tmp*"))
