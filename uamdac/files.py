"""Atomic file writes (a temporary file in the same folder, then a rename), kept free of the
solver stack so a sweep's parent process can write its results without importing Pyomo."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd


def write_parquet(frame: pd.DataFrame, path: Path) -> None:
    """Write atomically: a temporary file in the same folder, then a rename."""
    tmp = path.with_name(f".{path.name}.tmp")
    frame.to_parquet(tmp, index=False)
    os.replace(tmp, path)
