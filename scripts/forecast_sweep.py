"""Run the grid of ``sweeps/forecast.yaml`` in-process and draw its figure.

``python scripts/forecast_sweep.py [--out DIR]`` composes the default config, applies the
sweep file's deltas, and runs :func:`uamdac.pipeline.run` on every point of its
``hydra.sweeper.params`` grid (comma lists only) with one shared backend. It writes
``results.parquet`` (every run's metrics rows; the swept keys are among their config columns)
and ``forecast_degradation.png`` into DIR. Until ``python -m uamdac -m sweep=forecast`` is
wired up (the sweep machinery), this is how the README's figure is produced.
"""

from __future__ import annotations

import argparse
import copy
import itertools
import logging
import time
from collections.abc import Iterator
from pathlib import Path

import pandas as pd
from hydra import compose, initialize_config_dir
from omegaconf import DictConfig, OmegaConf

from uamdac import plots
from uamdac.app import typed_config
from uamdac.config import Config, register_configs
from uamdac.model import HighsBackend
from uamdac.pipeline import run, write_parquet

ROOT = Path(__file__).resolve().parents[1]
log = logging.getLogger("forecast_sweep")


def grid(sweep: Path) -> tuple[dict, list[dict[str, str]]]:
    """The sweep file's deltas and every point of its parameter grid (key -> value text)."""
    spec = OmegaConf.load(sweep)
    params = OmegaConf.to_container(spec.hydra.sweeper.params)
    deltas = OmegaConf.to_container(spec)
    deltas.pop("hydra")
    axes = [[(key, v.strip()) for v in str(values).split(",")] for key, values in params.items()]
    return deltas, [dict(point) for point in itertools.product(*axes)]


def configs(base: DictConfig, points: list[dict[str, str]]) -> Iterator[tuple[dict, Config]]:
    """Each grid point applied to the composed config (values are text, converted by the
    structured config), as a validated :class:`Config`."""
    for point in points:
        cfg = copy.deepcopy(base)
        for key, value in point.items():
            OmegaConf.update(cfg, key, value)
        yield point, typed_config(cfg)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "outputs" / "sweeps" / "forecast")
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="[%(asctime)s] %(message)s", datefmt="%H:%M:%S")
    logging.getLogger("uamdac").setLevel(logging.WARNING)  # one line per run, not per quarter
    register_configs()
    deltas, points = grid(ROOT / "sweeps" / "forecast.yaml")
    with initialize_config_dir(version_base="1.3", config_dir=str(ROOT / "conf")):
        base = OmegaConf.merge(compose(config_name="config"), deltas)
    backend = HighsBackend()
    frames = []
    started = time.perf_counter()
    for n, (point, config) in enumerate(configs(base, points), 1):
        metrics = run(config, backend).metrics
        rolling = metrics[(metrics["policy"] == "rolling") & (metrics["mode"] == "as_scheduled")]
        log.info(
            "run %d/%d %s: rolling shortfall %d, deactivations %d (%.0fs so far)",
            n, len(points), " ".join(f"{k}={v}" for k, v in point.items()),
            rolling["shortfall"].sum(), rolling["deactivations"].sum(),
            time.perf_counter() - started,
        )  # fmt: skip
        frames.append(metrics)
    args.out.mkdir(parents=True, exist_ok=True)
    results = pd.concat(frames, ignore_index=True)
    write_parquet(results, args.out / "results.parquet")
    figure = plots.forecast_degradation(results, args.out / "forecast_degradation.png")
    log.info("wrote %s and %s", args.out / "results.parquet", figure)


if __name__ == "__main__":
    main()
