"""Reading a user's demand file (CSV or parquet) with one-line errors naming the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from uamdac.errors import DemandError


def read_table(path: Path, key: str = "demand.path", text: bool = False) -> pd.DataFrame:
    """Read a CSV or parquet file, with a one-line error for a missing or unreadable file.
    ``text`` reads every CSV cell as a string (so codes such as FIPS keep their digits)."""
    if not path.is_file():
        raise DemandError(f"{key}: file not found: {path}")
    suffix = path.suffix.lower()
    try:
        if suffix == ".parquet":
            return pd.read_parquet(path)
        if suffix in (".csv", ".txt"):
            return pd.read_csv(path, skipinitialspace=True, dtype=str if text else None)
    except Exception as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DemandError(f"{key}: cannot read {path}: {reason}") from None
    raise DemandError(f"{key}: {path} is neither .csv nor .parquet")


def show(value: object) -> str:
    """A cell as a user wrote it: strings quoted, numbers plain."""
    if isinstance(value, str):
        return repr(value)
    return str(value.item() if isinstance(value, np.generic) else value)


def first_bad(mask: np.ndarray) -> int:
    """1-based row number of the first True in ``mask``."""
    return int(np.flatnonzero(mask)[0]) + 1
