"""One default run end to end, and the dynamic policy's solve on the default corridor-day."""

from __future__ import annotations

from pathlib import Path

from hydra import compose, initialize_config_dir

from benchmarks import Row, median_seconds
from uamdac import pipeline
from uamdac.app import typed_config
from uamdac.config import register_configs
from uamdac.corridors import setup
from uamdac.demand import load_demand
from uamdac.model import HighsBackend
from uamdac.policies import weights_of

CONF = Path(__file__).resolve().parents[1] / "conf"


def run(repeats: int) -> list[Row]:
    register_configs()
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        config = typed_config(compose(config_name="config"))
    horizon, corridors = setup(config)
    F = load_demand(config, horizon, corridors).F
    weights = weights_of(config)
    (corridor,) = corridors

    def fresh() -> None:
        HighsBackend().solve(corridor, F[corridor.name], weights)

    reused = HighsBackend()

    def warm() -> None:
        reused.solve(corridor, F[corridor.name], weights)

    whole = median_seconds(lambda: pipeline.run(config), repeats)
    return [
        Row(
            "dynamic solve (T=120, L=6)",
            "HiGHS via Pyomo, fresh build",
            median_seconds(fresh, repeats),
        ),
        Row(
            "dynamic solve (T=120, L=6)",
            "HiGHS via Pyomo, reused instance",
            median_seconds(warm, repeats),
        ),
        Row("default run (in-process)", "demand + 5 policies + evaluate (2 modes)", whole),
    ]
