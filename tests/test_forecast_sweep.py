"""The declared forecast sweep: its keys and values are real config, and its figure draws from
a gathered results table."""

from __future__ import annotations

import importlib.util

import pandas as pd
from conftest import ROOT, compose_cfg
from omegaconf import OmegaConf

from uamdac import plots
from uamdac.model import HighsBackend
from uamdac.pipeline import run

spec = importlib.util.spec_from_file_location(
    "forecast_sweep", ROOT / "scripts" / "forecast_sweep.py"
)
forecast_sweep = importlib.util.module_from_spec(spec)
spec.loader.exec_module(forecast_sweep)


def sweep(overrides=()):
    """The sweep file's deltas on the default config (plus ``overrides``) and its grid."""
    deltas, points = forecast_sweep.grid(ROOT / "sweeps" / "forecast.yaml")
    return OmegaConf.merge(compose_cfg(list(overrides)), deltas), points


def test_every_point_of_the_sweep_is_a_valid_config():
    base, points = sweep()
    assert len(points) == 5 * 3 * 5
    for point, config in forecast_sweep.configs(base, points):
        assert config.policy.names == ["dynamic", "rolling"]
        assert config.forecast.sigma0 == float(point["forecast.sigma0"])
        assert config.policy.rolling.horizon_slots == int(point["policy.rolling.horizon_slots"])


def test_the_figure_draws_from_a_gathered_results_table(tmp_path):
    # A 2 x 2 grid with two seeds on a four-hour day, gathered like a sweep's results.parquet.
    base, _ = sweep(["horizon.end=08:00"])
    points = [
        {"forecast.sigma0": s, "policy.rolling.horizon_slots": h, "forecast.seed": seed}
        for s in ("0", "0.5")
        for h in ("3", "6")
        for seed in ("1", "2")
    ]
    backend = HighsBackend()
    results = pd.concat(
        [run(config, backend).metrics for _, config in forecast_sweep.configs(base, points)],
        ignore_index=True,
    )
    path = plots.forecast_degradation(results, tmp_path / "forecast_degradation.png")
    assert path.is_file() and path.stat().st_size > 10_000
    assert not list(tmp_path.glob(".*tmp*"))
