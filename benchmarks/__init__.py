"""``make bench``: every ``benchmarks/bench_*.py`` module contributes rows to one table.

A module exposes ``run(repeats: int) -> list[Row]``. Timings are medians over ``repeats``
measured in this one process, and comparisons are ratios of numbers measured side by side,
because the machine is shared and absolute seconds drift between runs.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Row:
    section: str
    case: str
    value: float | str
    unit: str = "s"
    note: str = ""


def median_seconds(fn: Callable[[], object], repeats: int, warmup: int = 1) -> float:
    """Median wall seconds of ``fn()`` over ``repeats`` calls after ``warmup`` untimed calls."""
    for _ in range(warmup):
        fn()
    samples = []
    for _ in range(repeats):
        started = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - started)
    return statistics.median(samples)
