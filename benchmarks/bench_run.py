"""One default run end to end, in-process (demand, five policies, both evaluation modes,
passengers), and the same through the command line with its tables and figures."""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

from hydra import compose, initialize_config_dir

from benchmarks import Row, median_seconds
from uamdac import pipeline
from uamdac.app import typed_config
from uamdac.config import register_configs

ROOT = Path(__file__).resolve().parents[1]


def run(repeats: int) -> list[Row]:
    register_configs()
    with initialize_config_dir(version_base="1.3", config_dir=str(ROOT / "uamdac" / "conf")):
        config = typed_config(compose(config_name="config"))

    def command() -> None:
        with tempfile.TemporaryDirectory() as out:
            subprocess.run([sys.executable, "-m", "uamdac", f"hydra.run.dir={out}"], cwd=ROOT,
                           check=True, capture_output=True)  # fmt: skip

    section = "default run"
    cli_repeats = max(1, repeats // 2)
    return [
        Row(
            section,
            "in-process: 5 policies, 2 modes, passengers",
            median_seconds(lambda: pipeline.run(config), repeats),
        ),
        Row(
            section,
            "python -m uamdac (tables + figures)",
            median_seconds(command, cli_repeats, warmup=0),
            note=f"median of {cli_repeats}",
        ),
    ]
