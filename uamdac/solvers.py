"""The ``auto`` backend, parallel per-corridor solving, and the solve of a network whose
terminal capacities couple some corridors (:func:`solve_network`).

A backend solves one corridor's MILP (1)-(3),(5): ``name`` and
``solve(corridor, F, weights) -> CorridorSolution``, plus ``for_worker()``, a fresh copy with
empty caches and HiGHS on one thread, which is what a worker process receives (a cached Pyomo
instance and its persistent solver do not pickle, and two workers on two cores must not each
start several HiGHS threads).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from joblib import Parallel, delayed

from uamdac.corridors import Corridor
from uamdac.coupling import component_name, components
from uamdac.decompose import decompose
from uamdac.dp import DpBackend
from uamdac.model import HighsBackend, solve_joint
from uamdac.results import Backend, CorridorSolution, SolveResult, Weights

log = logging.getLogger(__name__)

COUPLED_METHODS = {"highs": "highs", "decompose": "decompose", "dp": "decompose", "auto": "auto"}
"""How each ``solver`` option solves a coupled component (``dp`` has no joint model: its exact
DP is the decomposition's subproblem solver)."""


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


@dataclass(frozen=True)
class CoupledSolver:
    """How coupled components are solved: ``method`` highs (joint), decompose, or auto."""

    method: str
    gap: float
    max_iterations: int
    time_limit_seconds: float
    dp: DpBackend
    threads: int = 1

    def pick(self, component: tuple[Corridor, ...]) -> tuple[str, str]:
        """(method, why) for one component."""
        if self.method != "auto":
            return self.method, f"solver={self.method}"
        # measured (make bench, section network): on generated networks of 10-100 corridors
        # the joint solve reaches solver.gap=0.005 while the decomposition's Lagrangian bound
        # stays 0.5-2 % below its best schedule, so the joint solve reaches the gap first
        return "highs", (
            "the joint HiGHS solve reaches solver.gap first on coupled components "
            "(the decomposition's Lagrangian bound stalls above it)"
        )

    def solve(
        self,
        component: tuple[Corridor, ...],
        F: dict[str, np.ndarray],
        weights: Weights,
        capacity: dict[str, int],
    ) -> tuple[dict[str, np.ndarray], SolveResult]:
        """The lanes of every corridor of the component and the component's solve record."""
        name = component_name(component, capacity)
        method, why = self.pick(component)
        log.info("component %s (%d corridors): %s, because %s", name, len(component), method, why)
        if method == "highs":
            return solve_joint(component, F, weights, capacity, self.gap,
                               self.time_limit_seconds, self.threads, name)  # fmt: skip
        return decompose(component, F, weights, capacity, self.dp, self.gap,
                         self.max_iterations, self.time_limit_seconds, name)  # fmt: skip


def solve_network(
    backend: Backend,
    corridors: tuple[Corridor, ...],
    F: dict[str, np.ndarray],
    weights: Weights,
    capacity: dict[str, int],
    coupled: CoupledSolver | None,
    workers: int = 1,
    parallel_min_seconds: float = 0.0,
) -> dict[str, CorridorSolution]:
    """Every corridor's schedule: corridors that no finite capacity touches one by one
    (:func:`solve_corridors`, as without terminals), each coupled component by ``coupled``;
    every corridor of a component carries the component's solve record."""
    groups, alone = components(corridors, capacity) if capacity else ([], corridors)
    if groups and coupled is None:
        raise ValueError("coupled corridors need a CoupledSolver")
    solutions = solve_corridors(backend, alone, F, weights, workers, parallel_min_seconds)
    for component in groups:
        y, result = coupled.solve(component, F, weights, capacity)
        for c in component:
            solutions[c.name] = CorridorSolution(corridor=c.name, y=y[c.name], result=result)
    return {c.name: solutions[c.name] for c in corridors}
