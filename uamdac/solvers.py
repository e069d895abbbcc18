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
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from joblib import Parallel, delayed

from uamdac.corridors import Corridor
from uamdac.coupling import component_name, components
from uamdac.decompose import decompose
from uamdac.dp import DpBackend
from uamdac.results import Backend, CorridorSolution, SolveResult, Weights

if TYPE_CHECKING:  # the module that imports Pyomo is loaded only when HiGHS is called
    from uamdac.model import HighsBackend

log = logging.getLogger(__name__)

AUTO_DECOMPOSE_SECONDS = 2.0
"""``solver=auto`` on a coupled component: the decomposition's budget before the joint HiGHS
solve takes over (a component the decomposition certifies is done in well under it)."""

COUPLED_METHODS = {"highs": "highs", "decompose": "decompose", "dp": "decompose", "auto": "auto"}
"""How each ``solver`` option solves a coupled component (``dp`` has no joint model: its exact
DP is the decomposition's subproblem solver)."""


class LazyHighs:
    """A :class:`uamdac.model.HighsBackend` built when a corridor first needs it. Importing
    Pyomo takes about 0.3 s, which a run (or a sweep's worker) whose every corridor the DP
    serves then never pays."""

    name = "highs"

    def __init__(
        self, time_limit_seconds: float = 60.0, mip_rel_gap: float = 0.0, threads: int = 1
    ):
        self.settings = (time_limit_seconds, mip_rel_gap, threads)
        self._backend: HighsBackend | None = None

    @property
    def backend(self) -> HighsBackend:
        if self._backend is None:
            from uamdac.model import HighsBackend

            self._backend = HighsBackend(*self.settings)
        return self._backend

    def solve(self, corridor: Corridor, F: np.ndarray, weights: Weights) -> CorridorSolution:
        return self.backend.solve(corridor, F, weights)

    def for_worker(self) -> LazyHighs:
        time_limit_seconds, mip_rel_gap, _ = self.settings
        return LazyHighs(time_limit_seconds, mip_rel_gap, threads=1)

    def estimate_seconds(self, corridor: Corridor, slots: int) -> float:
        return self.backend.estimate_seconds(corridor, slots)


class AutoBackend:
    """The DP for every corridor whose state space is within its bound, HiGHS for the rest.

    The served solver is recorded in each :class:`SolveResult` (``dp`` or ``highs``)."""

    name = "auto"

    def __init__(self, dp: DpBackend, highs: HighsBackend | LazyHighs):
        self.dp = dp
        self.highs = highs

    def pick(self, corridor: Corridor) -> DpBackend | HighsBackend | LazyHighs:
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

    def solve(
        self,
        component: tuple[Corridor, ...],
        F: dict[str, np.ndarray],
        weights: Weights,
        capacity: dict[str, int],
    ) -> tuple[dict[str, np.ndarray], SolveResult]:
        """The lanes of every corridor of the component and the component's solve record
        (its ``solver`` says which method produced them)."""
        name = component_name(component, capacity)
        size = f"component {name} ({len(component)} corridors)"
        started = time.perf_counter()
        method = self.method
        if method == "auto":
            if not all(self.dp.accepts(c) for c in component):
                log.info("%s: highs, because a corridor is above solver.max_transitions", size)
                method = "highs"
            else:
                # whichever reaches solver.gap first: the decomposition is tried for a short
                # budget (make bench, bench_coupled: on bay_area it certifies 0.5 % in ~0.3 s
                # against ~2 s for the joint solve; on generated networks of 10-100 corridors
                # its gap is still 0.5-1.1 % after 10 s and the joint solve gets there first)
                budget = min(AUTO_DECOMPOSE_SECONDS, self.time_limit_seconds)
                y, result = decompose(component, F, weights, capacity, self.dp, self.gap,
                                      self.max_iterations, budget, name)  # fmt: skip
                if result.gap <= self.gap:
                    log.info("%s: decompose, because it reached gap %.2g <= solver.gap in %d "
                             "iterations", size, result.gap, result.iterations)  # fmt: skip
                    return y, result
                log.info("%s: highs, because the decomposition stopped at gap %.2g > "
                         "solver.gap=%g within %g s", size, result.gap, self.gap,
                         budget)  # fmt: skip
                method = "highs"
        else:
            log.info("%s: %s, because solver=%s", size, method, self.method)
        remaining = max(self.time_limit_seconds - (time.perf_counter() - started), 1.0)
        if method == "highs":
            from uamdac.model import solve_joint

            return solve_joint(component, F, weights, capacity, self.gap, remaining,
                               self.threads, name)  # fmt: skip
        y, result = decompose(component, F, weights, capacity, self.dp, self.gap,
                              self.max_iterations, remaining, name)  # fmt: skip
        if result.status != "optimal":
            log.warning("%s: the decomposition stopped after %d iterations with gap %.3g "
                        "(solver.gap=%g); keeping its best schedule", size, result.iterations,
                        result.gap, self.gap)  # fmt: skip
        return y, result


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
