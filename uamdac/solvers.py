"""The ``auto`` backend and parallel per-corridor solving.

A backend solves one corridor's MILP (1)-(3),(5): ``name`` and
``solve(corridor, F, weights) -> CorridorSolution``, plus ``for_worker()``, a fresh copy with
empty caches and HiGHS on one thread, which is what a worker process receives (a cached Pyomo
instance and its persistent solver do not pickle, and two workers on two cores must not each
start several HiGHS threads).
"""

from __future__ import annotations

import numpy as np
from joblib import Parallel, delayed

from uamdac.corridors import Corridor
from uamdac.dp import DpBackend
from uamdac.model import HighsBackend
from uamdac.results import Backend, CorridorSolution, Weights


class AutoBackend:
    """The DP for every corridor whose state space is within its bound, HiGHS for the rest.

    The served solver is recorded in each :class:`SolveResult` (``dp`` or ``highs``)."""

    name = "auto"

    def __init__(self, dp: DpBackend, highs: HighsBackend):
        self.dp = dp
        self.highs = highs

    def pick(self, corridor: Corridor) -> DpBackend | HighsBackend:
        """The backend that serves ``corridor``."""
        return self.dp if self.dp.accepts(corridor) else self.highs

    def solve(self, corridor: Corridor, F: np.ndarray, weights: Weights) -> CorridorSolution:
        return self.pick(corridor).solve(corridor, F, weights)

    def for_worker(self) -> AutoBackend:
        return AutoBackend(self.dp.for_worker(), self.highs.for_worker())

    def estimate_seconds(self, corridor: Corridor, slots: int) -> float:
        return self.pick(corridor).estimate_seconds(corridor, slots)


def solve_chunk(
    backend: Backend, corridors: list[Corridor], F: dict[str, np.ndarray], weights: Weights
) -> list[CorridorSolution]:
    """What one worker task does: its corridors in order, on its own backend copy."""
    return [backend.solve(c, F[c.name], weights) for c in corridors]


def use_workers(
    backend: Backend,
    corridors: tuple[Corridor, ...],
    F: dict[str, np.ndarray],
    workers: int,
    parallel_min_seconds: float,
) -> bool:
    """Whether :func:`solve_corridors` starts workers: two or more corridors whose estimated
    in-process seconds (from their sizes, never from timings, so a config always takes the same
    path) reach ``parallel_min_seconds``."""
    if workers <= 1 or len(corridors) < 2:
        return False
    estimate = sum(backend.estimate_seconds(c, F[c.name].shape[1]) for c in corridors)
    return estimate >= parallel_min_seconds


def solve_corridors(
    backend: Backend,
    corridors: tuple[Corridor, ...],
    F: dict[str, np.ndarray],
    weights: Weights,
    workers: int = 1,
    parallel_min_seconds: float = 0.0,
) -> dict[str, CorridorSolution]:
    """Solve corridors that share no constraint, in-process or on ``workers`` processes
    (:func:`use_workers` decides). Corridor k goes to worker k mod ``workers``: interleaving
    spreads the costly corridors of a mixed set, and each worker builds its HiGHS instance
    once."""
    if not use_workers(backend, corridors, F, workers, parallel_min_seconds):
        return {c.name: backend.solve(c, F[c.name], weights) for c in corridors}
    chunks = [list(corridors[k::workers]) for k in range(min(workers, len(corridors)))]
    worker = backend.for_worker()
    done = Parallel(n_jobs=len(chunks))(
        delayed(solve_chunk)(worker, chunk, {c.name: F[c.name] for c in chunk}, weights)
        for chunk in chunks
    )
    by_name = {s.corridor: s for part in done for s in part}
    return {c.name: by_name[c.name] for c in corridors}
