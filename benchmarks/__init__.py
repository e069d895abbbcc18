"""``make bench``: every ``benchmarks/bench_*.py`` module contributes rows to one table.

A module exposes ``run(repeats: int) -> list[Row]``. Timings are medians over ``repeats``
measured in this one process, and comparisons are ratios of numbers measured side by side,
because the machine is shared and absolute seconds drift between runs.
"""

from __future__ import annotations

import compileall
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Row:
    section: str
    case: str
    value: float | str
    unit: str = "s"
    note: str = ""


def compile_sources(root: Path) -> None:
    """Write the bytecode of ``root``'s ``uamdac`` and ``hydra_plugins``, as a user's first run
    writes it: under ``PYTHONDONTWRITEBYTECODE=1`` (set on this machine) every process would
    compile them again, 0.2 s each, and a sweep starts three."""
    for folder in ("uamdac", "hydra_plugins"):
        compileall.compile_dir(root / folder, quiet=1)


def peak_mb() -> float:
    """This process's peak resident memory in MB: ``VmHWM`` (Linux; unlike ``ru_maxrss`` it is
    not inherited from the parent across fork and exec), else ``ru_maxrss``."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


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
