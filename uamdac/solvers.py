"""The ``auto`` backend and parallel per-corridor solving.

A backend solves one corridor's MILP (1)-(3),(5): ``name`` and
``solve(corridor, F, weights) -> CorridorSolution``, plus ``for_worker()``, a fresh copy with
empty caches and HiGHS on one thread, which is what a worker process receives (a cached Pyomo
instance and its persistent solver do not pickle, and two workers on two cores must not each
start several HiGHS threads).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from joblib import Parallel, delayed

from uamdac.corridors import Corridor
from uamdac.dp import DpBackend
from uamdac.model import CorridorSolution, HighsBackend, Weights


class Backend(Protocol):
    name: str

    def solve(self, corridor: Corridor, F: np.ndarray, weights: Weights) -> CorridorSolution: ...

    def for_worker(self) -> Backend: ...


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


def solve_chunk(
    backend: Backend, corridors: list[Corridor], F: dict[str, np.ndarray], weights: Weights
) -> list[CorridorSolution]:
    """What one worker task does: its corridors in order, on its own backend copy."""
    return [backend.solve(c, F[c.name], weights) for c in corridors]


def solve_corridors(
    backend: Backend,
    corridors: tuple[Corridor, ...],
    F: dict[str, np.ndarray],
    weights: Weights,
    workers: int = 1,
    parallel_min_corridors: int = 2,
) -> dict[str, CorridorSolution]:
    """Solve corridors that share no constraint, in-process or on ``workers`` processes.

    Workers start only for at least ``parallel_min_corridors`` corridors (never for one).
    Corridor k goes to task k mod (4 x workers): interleaving spreads expensive corridors of a
    set over the tasks, and a fixed assignment keeps every run of a config reproducible (each
    task solves its corridors in order on one fresh backend copy)."""
    if workers <= 1 or len(corridors) < max(parallel_min_corridors, 2):
        return {c.name: backend.solve(c, F[c.name], weights) for c in corridors}
    tasks = min(len(corridors), 4 * workers)
    chunks = [list(corridors[k::tasks]) for k in range(tasks)]
    worker = backend.for_worker()
    done = Parallel(n_jobs=workers)(
        delayed(solve_chunk)(worker, chunk, {c.name: F[c.name] for c in chunk}, weights)
        for chunk in chunks
    )
    by_name = {s.corridor: s for part in done for s in part}
    return {c.name: by_name[c.name] for c in corridors}
