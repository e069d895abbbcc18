"""``solver=decompose``: Lagrangian relaxation of the terminal rows (DESIGN "Solving it").

With multipliers lambda_r,t >= 0 on the rows of a coupled component, the rows leave the
constraints and each served aircraft x_e,d,t pays the price of its rows: lambda at its
departure region and slot plus lambda at its arrival region, delta_e slots later. What is left
is one paper problem per corridor with a price on each served aircraft, which the exact DP
solves (:func:`uamdac.dp.slot_costs`); the sum of their optima minus sum lambda C is a lower
bound on the coupled optimum for any lambda >= 0.

Every iterate's lanes are scored by the evaluator's served-flight rule
(:func:`uamdac.coupling.max_served`, its linear optimum rounded down: a feasible score that
bounds the exact one), and every ``REPLAN_EVERY``-th iterate also gets a sequential re-plan
(:func:`sequential`: corridor by corridor in a seeded order, each planned by the DP on the
flights that still fit the terminal room the earlier ones left). The relaxed subproblem serves
all or nothing at a price (a tie at the optimal price picks one side for every corridor
alike), so its lanes alone can miss an optimum that gives a terminal's slots to some corridors
only; the re-plan finds those. The best schedule, polished by coordinate descent over the
corridors (:func:`polish`), is the answer, scored exactly at the end. The first iterate
(lambda = 0) is each corridor's own optimum, so the answer is never worse than planning
without the terminals.

Multipliers move by projected subgradient steps with Polyak's step length
theta (Z_best - L(lambda)) / |d|^2 along d = g + ``DEFLECTION`` d_previous, g the subgradient
(row load of the relaxed x minus C);
theta starts at 1 and is halved after ``PATIENCE`` iterations without a better bound. The loop
stops at the relative gap ``gap``, after ``max_iterations`` iterates, or at the time limit;
a gap left is data (status ``feasible``), not an error.
"""

from __future__ import annotations

import math
import time

import numpy as np

from uamdac.corridors import Corridor
from uamdac.coupling import RegionRows, max_served, region_rows
from uamdac.dp import DpBackend, priced_served
from uamdac.evaluate import lane_events
from uamdac.results import SolveResult, Weights, relative_gap

PATIENCE = 5
"""Iterations without a better lower bound before the step factor theta is halved."""

REPLAN_EVERY = 5
"""Iterates that also get a sequential re-plan: the first and every fifth (a re-plan costs a
DP per corridor, as much as the iterate itself)."""

POLISH_SWEEPS = 5
"""Coordinate-descent sweeps over the corridors of the best schedule (:func:`polish`)."""

DEFLECTION = 0.5
"""Weight of the previous direction in the next (a deflected subgradient damps the zig-zag
between rows that bind in turn)."""


def schedule_objective(
    corridors: tuple[Corridor, ...],
    y: dict[str, np.ndarray],
    x: dict[str, np.ndarray],
    F: dict[str, np.ndarray],
    w: Weights,
) -> float:
    """Objective (1) of lanes y with served x: C_u (F - x) + C_s v + C_w (K y - x)."""
    total = 0.0
    for c in corridors:
        _, deactivated = lane_events(y[c.name], c.y0)
        total += w.c_u * float((F[c.name] - x[c.name]).sum())
        total += w.c_w * float((c.capacity * y[c.name] - x[c.name]).sum())
        total += w.c_s * float(deactivated.sum())
    return total


def served_by(
    rows: RegionRows, y: dict[str, np.ndarray], F: dict[str, np.ndarray], exact: bool = True
) -> dict[str, np.ndarray]:
    """The served-flight rule's x for lanes y of the component (``exact=False``: the quick,
    feasible lower estimate of :func:`max_served`)."""
    upper = {c.name: np.minimum(F[c.name], c.capacity * y[c.name]) for c in rows.corridors}
    return rows.split(max_served(rows, rows.flat(upper), exact))


def column_rows(rows: RegionRows) -> np.ndarray:
    """(size, 2): the rows of each served aircraft (its departure and arrival), -1 for none."""
    out = np.full((rows.size, 2), -1, dtype=np.int64)
    order = np.argsort(rows.column, kind="stable")
    column, row = rows.column[order], rows.row[order]
    second = np.zeros(column.size, bool)
    second[1:] = column[1:] == column[:-1]
    out[column[~second], 0] = row[~second]
    out[column[second], 1] = row[second]
    return out


def admit(want: np.ndarray, pair: np.ndarray, room: np.ndarray) -> np.ndarray:
    """One corridor's served aircraft (flat, 2 T) within the rows' remaining ``room``, which it
    uses up: each aircraft at most the room of its rows, then any row that the corridor's two
    directions overfill together (departures and arrivals at one end in one slot) cut from its
    last aircraft. A feasible, greedy x, not the served-flight rule's maximum."""
    limit = np.where(pair >= 0, room[np.maximum(pair, 0)], np.inf).min(axis=1)
    x = np.minimum(want, np.floor(limit))
    held = pair >= 0
    load = np.bincount(pair[held], weights=np.broadcast_to(x[:, None], pair.shape)[held],
                       minlength=room.size)  # fmt: skip
    for r in np.flatnonzero(load > room + 1e-9):
        excess = load[r] - room[r]
        for j in np.flatnonzero((pair == r).any(axis=1))[::-1]:
            cut = min(excess, x[j])
            x[j] -= cut
            load[pair[j][pair[j] >= 0]] -= cut
            excess -= cut
            if excess <= 0:
                break
    room -= load
    return x


def sequential(
    rows: RegionRows,
    pair: np.ndarray,
    order: np.ndarray,
    F: dict[str, np.ndarray],
    w: Weights,
    dp: DpBackend,
    y: dict[str, np.ndarray] | None = None,
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """A feasible schedule and served x, corridor by corridor in ``order``: each takes the
    terminal room the earlier ones left. With lanes ``y`` the lanes are kept and only the
    flights are admitted; without, each corridor is re-planned by the DP on the flights that
    still fit (so no lane is opened for a flight the terminal would turn away)."""
    room = rows.capacity.copy()
    width = 2 * rows.slots
    lanes, served = {}, {}
    for k in order:
        c = rows.corridors[k]
        part = pair[k * width : (k + 1) * width]
        if y is None:
            limit = np.where(part >= 0, room[np.maximum(part, 0)], np.inf).min(axis=1)
            fits = np.minimum(F[c.name].reshape(-1), np.floor(limit)).reshape(2, rows.slots)
            lanes[c.name] = dp.solve(c, fits, w).y
        else:
            lanes[c.name] = y[c.name]
        want = np.minimum(F[c.name], c.capacity * lanes[c.name]).reshape(-1).astype(float)
        served[c.name] = admit(want, part, room).reshape(2, rows.slots)
    return lanes, served


def polish(
    rows: RegionRows,
    pair: np.ndarray,
    y: dict[str, np.ndarray],
    F: dict[str, np.ndarray],
    w: Weights,
    dp: DpBackend,
) -> dict[str, np.ndarray]:
    """Coordinate descent from lanes y: each corridor in turn is re-planned by the DP on the
    flights that fit the terminal room the others leave (their served x held), and keeps the
    new lanes only if its own cost (1) falls; sweeps until one changes nothing, at most
    ``POLISH_SWEEPS``. Never worse than y."""
    served = served_by(rows, y, F)
    width = 2 * rows.slots
    lanes = dict(y)
    held = pair >= 0
    for _ in range(POLISH_SWEEPS):
        room = rows.capacity - rows.load(rows.flat(served))
        changed = False
        for k, c in enumerate(rows.corridors):
            part = pair[k * width : (k + 1) * width]
            own = np.bincount(part[held[k * width : (k + 1) * width]],
                              weights=np.broadcast_to(served[c.name].reshape(-1)[:, None],
                                                      part.shape)[part >= 0],
                              minlength=room.size)  # fmt: skip
            room += own
            limit = np.where(part >= 0, room[np.maximum(part, 0)], np.inf).min(axis=1)
            fits = np.minimum(F[c.name].reshape(-1), np.floor(limit)).reshape(2, rows.slots)
            trial = dp.solve(c, fits, w).y
            want = np.minimum(F[c.name], c.capacity * trial).reshape(-1).astype(float)
            spare = room.copy()
            x = admit(want, part, spare).reshape(2, rows.slots)
            one = (c,)
            before = schedule_objective(one, {c.name: lanes[c.name]}, served, F, w)
            after = schedule_objective(one, {c.name: trial}, {c.name: x}, F, w)
            if after < before - 1e-9:
                lanes[c.name], served[c.name], room, changed = trial, x, spare, True
            else:
                room -= own
        if not changed:
            break
    return lanes


def decompose(
    corridors: tuple[Corridor, ...],
    F: dict[str, np.ndarray],
    weights: Weights,
    capacity: dict[str, int],
    dp: DpBackend,
    gap: float,
    max_iterations: int,
    time_limit_seconds: float,
    component: str = "",
) -> tuple[dict[str, np.ndarray], SolveResult]:
    """The best lanes found for a coupled component and the solve's record: objective (the
    best scored iterate), bound (the best Lagrangian value), gap, iterations, seconds."""
    started = time.perf_counter()
    slots = F[corridors[0].name].shape[1]
    rows = region_rows(corridors, capacity, slots)
    pair = column_rows(rows)
    built = time.perf_counter()
    multipliers = np.zeros(rows.capacity.size)
    direction = np.zeros(rows.capacity.size)
    best_y: dict[str, np.ndarray] = {}
    best, bound, theta, stale = math.inf, -math.inf, 1.0, 0
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        prices = rows.split(rows.price(multipliers))
        y, relaxed, value = {}, {}, -float(multipliers @ rows.capacity)
        solved = dp.solve_many(corridors, [F[c.name] for c in corridors], weights,
                               [prices[c.name] for c in corridors])  # fmt: skip
        for c, (lanes, objective) in zip(corridors, solved, strict=True):
            y[c.name] = lanes
            relaxed[c.name] = priced_served(F[c.name], lanes, c.capacity, weights,
                                            prices[c.name])  # fmt: skip
            value += objective
        if value > bound + 1e-9:
            bound, stale = value, 0
        else:
            stale += 1
        order = np.arange(len(corridors))
        if iterations > 1:
            order = np.random.default_rng(iterations).permutation(len(corridors))
        # the first iterate (each corridor's own optimum) is scored exactly, so the answer is
        # never worse than planning without the terminals, as the evaluator scores that plan
        candidates = [(y, served_by(rows, y, F, exact=iterations == 1))]
        if iterations % REPLAN_EVERY == 1 or REPLAN_EVERY == 1:
            candidates.append(sequential(rows, pair, order, F, weights, dp))
        for candidate, served in candidates:
            score = schedule_objective(corridors, candidate, served, F, weights)
            if score < best - 1e-9:
                best, best_y = score, candidate
        if relative_gap(best, bound) <= gap or time.perf_counter() - started > time_limit_seconds:
            break
        subgradient = rows.load(rows.flat(relaxed)) - rows.capacity
        subgradient[(multipliers <= 0) & (subgradient < 0)] = 0.0  # the projection on lambda >= 0
        direction = subgradient + DEFLECTION * direction
        norm = float(direction @ direction)
        if norm == 0.0:  # the relaxed optimum is feasible and complementary: it is optimal
            break
        if stale >= PATIENCE:
            theta, stale = theta / 2, 0
        step = theta * max(best - value, 1e-6 * abs(best)) / norm
        multipliers = np.maximum(multipliers + step * direction, 0.0)
    # the greedy admission of the re-plans and the polish only bound the objective of their
    # lanes (the served-flight rule admits at least as much); score the answer exactly
    best_y = polish(rows, pair, best_y, F, weights, dp)
    best = schedule_objective(corridors, best_y, served_by(rows, best_y, F), F, weights)
    solved = time.perf_counter()
    bound = min(bound, best)  # equal up to rounding when the relaxed optimum was feasible
    result_gap = relative_gap(best, bound)
    status = "optimal" if result_gap <= gap else "feasible"
    result = SolveResult(
        solver="decompose",
        status=status,
        termination="gap" if status == "optimal" else "iteration_or_time_limit",
        objective=best,
        bound=bound,
        gap=result_gap,
        build_seconds=built - started,
        solve_seconds=solved - built,
        component=component,
        iterations=iterations,
    )
    return best_y, result
