"""The lane-allocation MILP of the paper, eqs. (1)-(3) and (5), as a Pyomo AbstractModel.

Sets: E (corridors), D = {ij, ji} (the two directions of each corridor: a→b and b→a),
T = {1, ..., |T|} (slots) and H = {1-n_H, ..., 0} (slots before the horizon whose
deactivations may still be flushing). Parameters: L, K, tau per corridor; F per corridor,
direction and slot; the initial lanes y0 and the deactivation history v_hist; the weights
C_u, C_s, C_w. Variables: y, v, a integer >= 0; s, w continuous >= 0.

The model is built once (module level, it is only a recipe) and instantiated from data;
:class:`HighsBackend` keeps one instance and one persistent HiGHS per shape (T, tau, n_H) and
only pushes new data into it when a later corridor or run has the same shape.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np
import pyomo.environ as pyo
from pyomo.contrib.solver.common.results import SolutionStatus, TerminationCondition
from pyomo.contrib.solver.solvers.highs import Highs

from uamdac.corridors import Corridor
from uamdac.errors import SolveError
from uamdac.results import CorridorSolution, SolveResult, Weights

log = logging.getLogger(__name__)

DIRECTIONS = ("ij", "ji")
"""The model's direction labels: ij is a corridor's a→b direction (array row 0), ji its b→a."""


# --------------------------------------------------------------------------- model families


def define_sets(m: pyo.AbstractModel) -> None:
    """E, D, T = {1..|T|} and the history slots H = {1-n_H..0}."""
    m.E = pyo.Set(doc="corridors")
    m.D = pyo.Set(initialize=DIRECTIONS, ordered=True, doc="directions ij (a->b), ji (b->a)")
    m.nT = pyo.Param(within=pyo.PositiveIntegers, doc="number of slots |T|")
    m.T = pyo.RangeSet(1, m.nT, doc="slots")
    m.nH = pyo.Param(within=pyo.NonNegativeIntegers, default=0, doc="history slots n_H")
    m.H = pyo.Set(
        initialize=lambda m: range(1 - pyo.value(m.nH), 1),
        ordered=True,
        doc="slots before the horizon, k <= 0",
    )


def define_parameters(m: pyo.AbstractModel) -> None:
    """L, K, tau per corridor; F per (e, d, t); y0 per (e, d); v_hist per (e, k in H); weights."""
    m.L = pyo.Param(m.E, within=pyo.PositiveIntegers, mutable=True, doc="physical lanes L")
    m.K = pyo.Param(m.E, within=pyo.PositiveIntegers, mutable=True, doc="aircraft/lane/slot K")
    m.tau = pyo.Param(m.E, within=pyo.NonNegativeIntegers, doc="flush time in slots")
    m.F = pyo.Param(m.E, m.D, m.T, within=pyo.NonNegativeReals, mutable=True, default=0)
    m.y0 = pyo.Param(m.E, m.D, within=pyo.NonNegativeIntegers, mutable=True, default=0)
    m.v_hist = pyo.Param(m.E, m.H, within=pyo.NonNegativeIntegers, mutable=True, default=0)
    m.C_u = pyo.Param(within=pyo.NonNegativeReals, mutable=True, default=1.0)
    m.C_s = pyo.Param(within=pyo.NonNegativeReals, mutable=True, default=0.1)
    m.C_w = pyo.Param(within=pyo.NonNegativeReals, mutable=True, default=0.01)


def define_variables(m: pyo.AbstractModel) -> None:
    """y (active lanes), v (deactivated), a (activated) integer; s (shortfall), w (waste) >= 0."""

    def lane_bounds(m, e, d, t):
        return (0, m.L[e])

    m.y = pyo.Var(m.E, m.D, m.T, within=pyo.NonNegativeIntegers, bounds=lane_bounds)
    m.v = pyo.Var(m.E, m.D, m.T, within=pyo.NonNegativeIntegers, bounds=lane_bounds)
    m.a = pyo.Var(m.E, m.D, m.T, within=pyo.NonNegativeIntegers, bounds=lane_bounds)
    m.s = pyo.Var(m.E, m.D, m.T, within=pyo.NonNegativeReals)
    m.w = pyo.Var(m.E, m.D, m.T, within=pyo.NonNegativeReals)


def add_physical_capacity(m: pyo.AbstractModel) -> None:
    """Eq. (2), over E x T: y_ij,t + y_ji,t + sum_{k=t-tau+1}^{t} (v_ij,k + v_ji,k) <= L.

    Terms with k <= 0 come from the known history v_hist (both directions summed)."""

    def rule(m, e, t):
        window = range(t - pyo.value(m.tau[e]) + 1, t + 1)
        flushing = sum(m.v[e, d, k] for d in m.D for k in window if k >= 1)
        flushing += sum(m.v_hist[e, k] for k in window if k <= 0 and k in m.H)
        return sum(m.y[e, d, t] for d in m.D) + flushing <= m.L[e]

    m.physical_capacity = pyo.Constraint(m.E, m.T, rule=rule, doc="eq. (2) with flush window")


def add_lane_evolution(m: pyo.AbstractModel) -> None:
    """Eq. (3), over E x D x T: y_t = y_{t-1} - v_t + a_t, with y_0 the known initial lanes."""

    def rule(m, e, d, t):
        previous = m.y0[e, d] if t == 1 else m.y[e, d, t - 1]
        return m.y[e, d, t] == previous - m.v[e, d, t] + m.a[e, d, t]

    m.lane_evolution = pyo.Constraint(m.E, m.D, m.T, rule=rule, doc="eq. (3)")


def add_goal_programming(m: pyo.AbstractModel) -> None:
    """Eq. (5), over E x D x T: K y_t - F_t = w_t - s_t (replaces the pair of inequalities (4))."""

    def rule(m, e, d, t):
        return m.K[e] * m.y[e, d, t] - m.F[e, d, t] == m.w[e, d, t] - m.s[e, d, t]

    m.goal_programming = pyo.Constraint(m.E, m.D, m.T, rule=rule, doc="eq. (5)")


def add_objective(m: pyo.AbstractModel) -> None:
    """Eq. (1): min Z = sum_t [C_u (s_ij + s_ji) + C_s (v_ij + v_ji) + C_w (w_ij + w_ji)]."""

    def rule(m):
        return sum(
            m.C_u * m.s[e, d, t] + m.C_s * m.v[e, d, t] + m.C_w * m.w[e, d, t]
            for e in m.E
            for d in m.D
            for t in m.T
        )

    m.Z = pyo.Objective(rule=rule, sense=pyo.minimize, doc="eq. (1)")


def create_model() -> pyo.AbstractModel:
    """The abstract lane-allocation MILP: sets, parameters, variables, (2), (3), (5), (1)."""
    m = pyo.AbstractModel(name="uamdac_lane_allocation")
    define_sets(m)
    define_parameters(m)
    define_variables(m)
    add_physical_capacity(m)
    add_lane_evolution(m)
    add_goal_programming(m)
    add_objective(m)
    return m


MODEL = create_model()


# --------------------------------------------------------------------------- data


def instance_data(corridors: list[Corridor], F: dict[str, np.ndarray], weights: Weights) -> dict:
    """The data dict of ``create_instance`` for a corridor subset E."""
    slots = F[corridors[0].name].shape[1]
    n_hist = max(max(c.tau - 1, 0) for c in corridors)
    data: dict = {
        "E": {None: [c.name for c in corridors]},
        "nT": {None: slots},
        "nH": {None: n_hist},
        "L": {c.name: c.lanes for c in corridors},
        "K": {c.name: c.capacity for c in corridors},
        "tau": {c.name: c.tau for c in corridors},
        "C_u": {None: weights.c_u},
        "C_s": {None: weights.c_s},
        "C_w": {None: weights.c_w},
        "F": {},
        "y0": {},
        "v_hist": {},
    }
    for c in corridors:
        for d_index, d in enumerate(DIRECTIONS):
            data["y0"][c.name, d] = c.y0[d_index]
            for t in range(slots):
                data["F"][c.name, d, t + 1] = float(F[c.name][d_index, t])
        history = c.flushing_history()
        for offset, lanes in enumerate(history[::-1]):
            data["v_hist"][c.name, -offset] = int(lanes)
    return {None: data}


# --------------------------------------------------------------------------- solving


def relative_gap(objective: float, bound: float) -> float:
    """|objective - bound| / |objective|, 0 when they agree to 1e-9."""
    diff = abs(objective - bound)
    if diff <= 1e-9:
        return 0.0
    return diff / abs(objective) if objective != 0 else math.inf


def persistent_highs() -> Highs:
    """A persistent HiGHS that, on a re-solve, only pushes changed mutable parameters.

    A cached instance is never restructured (only its mutable L, K, F, y0, v_hist and weights
    change), so Pyomo's scans for added or removed components and its re-reading of every
    constraint, variable and objective are pure overhead on each solve."""
    opt = Highs()
    updates = opt.config.auto_updates
    for check in ("check_for_new_or_removed_constraints", "check_for_new_or_removed_vars",
                  "check_for_new_or_removed_params", "check_for_new_objective",
                  "update_constraints", "update_vars", "update_named_expressions",
                  "update_objective"):  # fmt: skip
        setattr(updates, check, False)
    return opt


class HighsBackend:
    """Solve single-corridor instances with HiGHS through Pyomo's persistent interface.

    Corridors share no constraint, so each is its own instance with E = {e}: the joint model
    gives the same optimum far slower. One instance per shape (T, tau, n_H) is kept and reused
    with new mutable data, so later corridors and sweep points skip the model build. At most
    ``MAX_SHAPES`` are kept, least recently used dropped first: a rolling day that plans the
    rest of the day every slot meets 120 window lengths, ~2.5 MB of Pyomo model each.
    """

    name = "highs"
    MAX_SHAPES = 32

    def __init__(
        self, time_limit_seconds: float = 60.0, mip_rel_gap: float = 0.0, threads: int = 1
    ):
        self.time_limit_seconds = time_limit_seconds
        self.mip_rel_gap = mip_rel_gap
        self.threads = threads
        self._cache: dict[tuple[int, int], tuple[pyo.ConcreteModel, Highs]] = {}

    def for_worker(self) -> HighsBackend:
        """A copy for a worker process: no cached instance (it does not pickle) and one HiGHS
        thread, so parallel workers never oversubscribe the cores."""
        return HighsBackend(self.time_limit_seconds, self.mip_rel_gap, threads=1)

    @staticmethod
    def estimate_seconds(corridor: Corridor, slots: int) -> float:
        """Expected solve seconds: about 0.7 ms per slot, as measured for L=6 commute days on
        this project's 2-core machine (used only to decide whether parallel workers pay off)."""
        return 7e-4 * slots

    def _instance(
        self, corridor: Corridor, F: np.ndarray, weights: Weights
    ) -> tuple[pyo.ConcreteModel, Highs]:
        shape = (F.shape[1], corridor.tau)
        if shape not in self._cache:
            if len(self._cache) >= self.MAX_SHAPES:
                del self._cache[next(iter(self._cache))]
            instance = MODEL.create_instance(instance_data([corridor], {corridor.name: F}, weights))
            self._cache[shape] = (instance, persistent_highs())
            return self._cache[shape]
        instance, opt = self._cache.pop(shape)  # re-inserted last: the most recently used
        self._cache[shape] = (instance, opt)
        self._load(instance, corridor, F, weights)
        return instance, opt

    @staticmethod
    def _load(instance: pyo.ConcreteModel, corridor: Corridor, F: np.ndarray, w: Weights) -> None:
        """Push a same-shape corridor's data into a cached instance (its single E member is
        renamed by the caller's view: the cache is keyed by shape, not by corridor name)."""
        (e,) = list(instance.E)
        instance.L[e] = corridor.lanes
        instance.K[e] = corridor.capacity
        instance.C_u = w.c_u
        instance.C_s = w.c_s
        instance.C_w = w.c_w
        for d_index, d in enumerate(DIRECTIONS):
            instance.y0[e, d] = corridor.y0[d_index]
            for t in range(F.shape[1]):
                instance.F[e, d, t + 1] = float(F[d_index, t])
        history = corridor.flushing_history()
        for k in instance.H:
            instance.v_hist[e, k] = int(history[len(history) - 1 + k]) if history.size else 0

    def solve(self, corridor: Corridor, F: np.ndarray, weights: Weights) -> CorridorSolution:
        """Solve one corridor; raise :class:`SolveError` only when no schedule exists."""
        started = time.perf_counter()
        instance, opt = self._instance(corridor, F, weights)
        built = time.perf_counter()
        results = opt.solve(
            instance,
            time_limit=self.time_limit_seconds,
            threads=self.threads,
            solver_options={"mip_rel_gap": self.mip_rel_gap, "output_flag": False},
            load_solutions=False,
            raise_exception_on_nonoptimal_result=False,
        )
        solved = time.perf_counter()
        termination = results.termination_condition
        if results.solution_status not in (SolutionStatus.optimal, SolutionStatus.feasible):
            reason = {
                TerminationCondition.maxTimeLimit: (
                    f"no schedule found within solver.time_limit_seconds={self.time_limit_seconds}"
                ),
                TerminationCondition.provenInfeasible: "the MILP is infeasible",
            }.get(termination, f"HiGHS stopped with {termination.name}")
            raise SolveError(f"corridor {corridor.name}: {reason}")
        (e,) = list(instance.E)
        lanes = [[instance.y[e, d, t + 1] for t in range(F.shape[1])] for d in DIRECTIONS]
        # only y is needed: reading the other 3/5 of the columns back costs more than the rest
        primal = results.solution_loader.get_vars([var for row in lanes for var in row])
        y = np.array([[round(primal[var]) for var in row] for row in lanes], dtype=np.int64)
        objective = float(results.incumbent_objective)
        bound = float(results.objective_bound) if results.objective_bound is not None else objective
        status = "optimal" if results.solution_status == SolutionStatus.optimal else "feasible"
        if status != "optimal":
            log.warning(
                "corridor %s: HiGHS stopped at %s with gap %.3g; keeping the incumbent",
                corridor.name,
                termination.name,
                relative_gap(objective, bound),
            )
        result = SolveResult(
            solver=self.name,
            status=status,
            termination=termination.name,
            objective=objective,
            bound=bound,
            gap=relative_gap(objective, bound),
            build_seconds=built - started,
            solve_seconds=solved - built,
        )
        return CorridorSolution(corridor=corridor.name, y=y, result=result)
