"""Plain value types shared by the solver stack and every stage that reads its results.

They live apart from :mod:`uamdac.model` so that evaluating, plotting or gathering results
never imports Pyomo or HiGHS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

if TYPE_CHECKING:
    from uamdac.corridors import Corridor

RESULTS = "results.parquet"
"""A sweep's one table of every run (in its folder)."""
SUMMARY = "summary.parquet"
"""A sweep's replication summary: mean, std, n and 95 % interval over the replicate keys."""


@dataclass(frozen=True)
class Weights:
    """(C_u, C_s, C_w) of objective (1)."""

    c_u: float = 1.0
    c_s: float = 0.1
    c_w: float = 0.01


@dataclass(frozen=True)
class SolveResult:
    """What one solve reports, optimal or not (a non-optimal finish is data, not a crash)."""

    solver: str
    status: str
    """optimal | feasible (an incumbent without proof, e.g. at the time limit)."""
    termination: str
    objective: float
    bound: float
    gap: float
    """Relative gap |objective - bound| / |objective| (0 when both are 0)."""
    build_seconds: float
    solve_seconds: float
    component: str = ""
    """The coupled component this solve covered (its finite regions joined by '+'; every
    corridor of it carries the same result); empty for a corridor solved alone."""
    iterations: int = 0
    """Price updates of the decomposition (0 for a direct solve)."""


@dataclass(frozen=True)
class CorridorSolution:
    """A corridor's optimal (or best found) schedule y with the solve that produced it."""

    corridor: str
    y: np.ndarray
    """Active lanes, shape (2, T): row 0 a→b, row 1 b→a."""
    result: SolveResult


class Backend(Protocol):
    name: str

    def solve(self, corridor: Corridor, F: np.ndarray, weights: Weights) -> CorridorSolution: ...

    def for_worker(self) -> Backend: ...

    def estimate_seconds(self, corridor: Corridor, slots: int) -> float: ...


def relative_gap(objective: float, bound: float) -> float:
    """|objective - bound| / |objective|, 0 when they agree to 1e-9."""
    diff = abs(objective - bound)
    if diff <= 1e-9:
        return 0.0
    return diff / abs(objective) if objective != 0 else math.inf
