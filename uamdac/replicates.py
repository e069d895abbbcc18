"""Replications: the mean of repeated runs with a 95 % confidence interval.

Used by the sweep's ``summary.parquet`` and by the sweep figures (kept apart from both so
neither imports the other). The interval is Student's t: mean ± t(0.975, n−1)·s/√n, with
``s`` the sample standard deviation (``ddof=1``); one run has no interval (NaN).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

Z975 = 1.959963984540054
T975 = (12.7062, 4.3027, 3.1824, 2.7764, 2.5706, 2.4469, 2.3646, 2.3060, 2.2622, 2.2281,
        2.2010, 2.1788, 2.1604, 2.1448, 2.1314, 2.1199, 2.1098, 2.1009, 2.0930, 2.0860,
        2.0796, 2.0739, 2.0687, 2.0639, 2.0595, 2.0555, 2.0518, 2.0484, 2.0452, 2.0423)  # fmt: skip
"""t(0.975, df) for df = 1 … 30 (the standard table)."""


def t975(df: float) -> float:
    """Student's t quantile at 0.975 for ``df`` degrees of freedom: the table up to 30, the
    Cornish–Fisher expansion beyond (error below 1e-4 there); NaN below 1."""
    if not df >= 1:
        return math.nan
    if df <= len(T975) and float(df).is_integer():
        return T975[int(df) - 1]
    z = Z975
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)


def summarise(frame: pd.DataFrame, by: Sequence[str], metrics: Sequence[str]) -> pd.DataFrame:
    """Per group of ``by`` and per metric: ``mean``, ``std``, ``n``, ``ci_low``, ``ci_high``
    (one row per group × metric, the metric's name in column ``metric``)."""
    long = frame.melt(id_vars=list(by), value_vars=list(metrics), var_name="metric")
    long = long.dropna(subset=["value"])
    long["value"] = long["value"].astype(float)
    stats = (
        long.groupby([*by, "metric"], sort=True, observed=True)["value"]
        .agg(mean="mean", std="std", n="count")
        .reset_index()
    )
    half = stats["n"].map(lambda n: t975(n - 1)) * stats["std"] / np.sqrt(stats["n"])
    stats["ci_low"] = stats["mean"] - half
    stats["ci_high"] = stats["mean"] + half
    return stats
