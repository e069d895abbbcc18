"""``solver=decompose``: Lagrangian relaxation of the terminal rows (DESIGN "Solving it").

With multipliers lambda_r,t >= 0 on the rows of a coupled component, the rows leave the
constraints and each served aircraft x_e,d,t pays the price of its rows: lambda at its
departure region and slot plus lambda at its arrival region, delta_e slots later. What is left
is one paper problem per corridor with a price on each served aircraft, which the exact DP
solves (:func:`uamdac.solve.costs.slot_costs`); the sum of their optima minus sum lambda C is
a lower bound on the coupled optimum for any lambda >= 0.

Every iterate's lanes are scored by the evaluator's served-flight rule
(:func:`uamdac.solve.terminals.max_served`, its linear optimum rounded down: a feasible score that
bounds the exact one), and every ``REPLAN_EVERY``-th iterate also gets a sequential re-plan
(:func:`sequential`: corridor by corridor in a seeded order, each planned by the DP on the
flights that still fit the terminal room the earlier ones left). The relaxed subproblem serves
all or nothing at a price (a tie at the optimal price picks one side for every corridor
alike), so its lanes alone can miss an optimum that gives a terminal's slots to some corridors
only; the re-plan finds those. The best schedule, polished by coordinate descent over the
corridors (:func:`polish`), is scored exactly; when the gap is still open and time is left,
:func:`repair` divides the room of the peaks again (a small MILP per window of slots over
the served flights and lanes there, the rest held), pass after pass while a pass gains, and
the best is the answer.
The first iterate (lambda = 0) is each corridor's own optimum, so the answer is never worse
than planning without the terminals. The priced subproblems of one iterate are solved
together (:meth:`uamdac.solve.dp.DpBackend.solve_many`).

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

from uamdac.classes import classed, fill, total
from uamdac.corridors import Corridor
from uamdac.solve.costs import priced_served
from uamdac.solve.dp import DpBackend
from uamdac.solve.rules import LaneRules
from uamdac.solve.terminals import RegionRows, as_rows, max_served, silent_highs
from uamdac.solve.types import SolveResult, Status, Termination, Weights, relative_gap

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


REPAIR_WINDOW = 3
"""Slots per served-flight MILP of :func:`repair`."""

REPAIR_PASSES = 6
"""Passes of :func:`repair` at most, each with the window boundaries a slot later."""

REPAIR_GAP = 1e-3
"""Relative gap of each of :func:`repair`'s MILPs."""

REPAIR_NODES = 1
"""Branch-and-bound nodes of each of :func:`repair`'s MILPs (a work limit, not a time limit,
so the answer does not depend on the machine's speed)."""


def schedule_objective(
    corridors: tuple[Corridor, ...],
    y: dict[str, np.ndarray],
    x: dict[str, np.ndarray],
    F: dict[str, np.ndarray],
    w: Weights,
) -> float:
    """Objective (1) of lanes y with served x: C_u (F - x) + C_s v + C_w (K y - x); with
    priority classes (F of shape (C, 2, T)) x is filled by descending C_u,k
    (:mod:`uamdac.classes`) and the first term is sum_k C_u,k (F_k - x_k)."""
    value = 0.0
    for c in corridors:
        slots = y[c.name].shape[1]
        _, deactivated = LaneRules.of(c, slots).events(y[c.name])
        demand = classed(F[c.name])
        weights = w.class_weights(demand.shape[0])
        x_k = fill(demand, x[c.name], weights)
        value += float((weights[:, None, None] * (demand - x_k)).sum())
        value += w.c_w * float((c.per_lane(slots) * y[c.name] - x[c.name]).sum())
        value += w.c_s * float(deactivated.sum())
    return value


def fitted(F: np.ndarray, room: np.ndarray, w: Weights) -> np.ndarray:
    """The demand that ``room`` aircraft per direction and slot admit, shape of ``F``: min(F,
    room), with classes the room filled by descending C_u,k."""
    demand = classed(F)
    if demand.shape[0] == 1:
        return np.minimum(np.asarray(F), room)
    return fill(demand, room, w.class_weights(demand.shape[0]))


def served_by(
    rows: RegionRows, y: dict[str, np.ndarray], F: dict[str, np.ndarray], exact: bool = True
) -> dict[str, np.ndarray]:
    """The served-flight rule's x for lanes y of the component (``exact=False``: the quick,
    feasible lower estimate of :func:`max_served`)."""
    upper = {
        c.name: np.minimum(total(F[c.name]), c.per_lane(rows.slots) * y[c.name])
        for c in rows.corridors
    }
    return rows.split(max_served(rows, rows.flat(upper), exact))


def column_per_lane(rows: RegionRows) -> np.ndarray:
    """K of every flat column (corridor, direction, slot) of the component, shape (size,)."""
    return np.concatenate([
        np.tile(np.broadcast_to(c.per_lane(rows.slots), (rows.slots,)), 2) for c in rows.corridors
    ]).astype(float)  # fmt: skip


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
    room = rows.ops_per_slot.copy()
    width = 2 * rows.slots
    lanes, served = {}, {}
    for k in order:
        c = rows.corridors[k]
        part = pair[k * width : (k + 1) * width]
        demand = total(F[c.name])
        if y is None:
            limit = np.where(part >= 0, room[np.maximum(part, 0)], np.inf).min(axis=1)
            fits = np.minimum(demand.reshape(-1), np.floor(limit)).reshape(2, rows.slots)
            lanes[c.name] = dp.solve(c, fitted(F[c.name], fits, w), w).y
        else:
            lanes[c.name] = y[c.name]
        supplied = c.per_lane(rows.slots) * lanes[c.name]
        want = np.minimum(demand, supplied).reshape(-1).astype(float)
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
        room = rows.ops_per_slot - rows.load(rows.flat(served))
        changed = False
        for k, c in enumerate(rows.corridors):
            part = pair[k * width : (k + 1) * width]
            own = np.bincount(part[held[k * width : (k + 1) * width]],
                              weights=np.broadcast_to(served[c.name].reshape(-1)[:, None],
                                                      part.shape)[part >= 0],
                              minlength=room.size)  # fmt: skip
            room += own
            limit = np.where(part >= 0, room[np.maximum(part, 0)], np.inf).min(axis=1)
            demand = total(F[c.name])
            fits = np.minimum(demand.reshape(-1), np.floor(limit)).reshape(2, rows.slots)
            trial = dp.solve(c, fitted(F[c.name], fits, w), w).y
            want = np.minimum(demand, c.per_lane(rows.slots) * trial).reshape(-1).astype(float)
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


def window_program(
    rows: RegionRows,
    held: np.ndarray,
    y: np.ndarray,
    x: np.ndarray,
    F: np.ndarray,
    w: Weights,
) -> tuple[np.ndarray, np.ndarray] | None:
    """The served x and lanes z of the ``held`` flat columns (the others fixed at y, x) that
    minimise (1), by a small MILP over them: min sum -(C_u + C_w) x + C_w K z + C_s v subject
    to the terminal rows on the room the fixed columns leave, x <= F, x <= K z, z <= L,
    v >= z_{t-1} - z_t (eq. 3, v also at the fixed column after a held one) and eq. (2) at
    every corridor slot a variable enters. Warm-started from (x, y), so never worse than them;
    None if HiGHS ends without a solution."""
    corridors, slots = rows.corridors, rows.slots
    width = 2 * slots
    n = held.size
    pos = np.full(rows.size, -1)
    pos[held] = np.arange(n)
    k_of = held // width
    per_lane = column_per_lane(rows)
    lanes = np.array([c.lanes for c in corridors], float)
    start = np.concatenate([np.repeat(c.y0, slots) for c in corridors]).astype(float)
    fixed = pos[rows.column] < 0
    room = rows.ops_per_slot - np.bincount(rows.row[fixed], weights=x[rows.column[fixed]],
                                       minlength=rows.ops_per_slot.size)  # fmt: skip
    t_of = np.arange(rows.size) % slots
    # v variables: at every held column and at the fixed column right after one
    after = held + 1
    after = after[(t_of[held] < slots - 1) & (pos[np.minimum(after, rows.size - 1)] < 0)]
    v_cols = np.union1d(held, after)
    v_pos = np.full(rows.size, -1)
    v_pos[v_cols] = 2 * n + np.arange(v_cols.size)
    count = 2 * n + v_cols.size

    def lane(j: int) -> tuple[int, float]:
        """(variable or -1, constant) of z at flat column j."""
        return (n + pos[j], 0.0) if pos[j] >= 0 else (-1, float(y[j]))

    def previous(j: int) -> tuple[int, float]:
        return lane(j - 1) if t_of[j] > 0 else (-1, start[j])

    entries: list[tuple[list[int], list[float], float, float]] = []
    local = np.searchsorted(held, rows.column)
    inside = pos[rows.column] >= 0
    for r in np.unique(rows.row[inside]):
        members = local[inside & (rows.row == r)]
        entries.append((list(members), [1.0] * members.size, -np.inf, max(room[r], 0.0)))
    for a in range(n):  # x <= K z
        entries.append(([a, n + a], [1.0, -per_lane[held[a]]], -np.inf, 0.0))
    for j in v_cols:  # v_j - z_{j-1} + z_j >= 0
        index, value, constant = [int(v_pos[j])], [1.0], 0.0
        for (var, const), sign in ((previous(j), -1.0), (lane(j), 1.0)):
            if var >= 0:
                index.append(var)
                value.append(sign)
            else:
                constant -= sign * const
        entries.append((index, value, constant, np.inf))
    touched = set()
    for j in v_cols:
        e, t = divmod(int(j), width)[0], int(t_of[j])
        tau = corridors[e].tau
        touched.update((e, u) for u in range(t, min(t + max(tau, 1), slots)))
    rules = [LaneRules.of(c, slots) for c in corridors]
    for e, t in sorted(touched):  # eq. (2), as LaneRules states it
        rule = rules[e]
        index, value = [], []
        constant = float(sum(rule.history_at(k) for k in rule.window(t) if k < 0))
        for d in (0, 1):
            base = e * width + d * slots
            var, const = lane(base + t)
            if var >= 0:
                index.append(var)
                value.append(1.0)
            constant += const
            for k in rule.window(t):
                if k < 0:
                    continue
                if v_pos[base + k] >= 0:
                    index.append(int(v_pos[base + k]))
                    value.append(1.0)
                else:  # a deactivation outside the program: today's
                    constant += max(0.0, previous(base + k)[1] - lane(base + k)[1])
        entries.append((index, value, -np.inf, float(rule.available[t]) - constant))
    import highspy  # only a repair's window program: the DP path of a run loads none

    h = silent_highs()
    h.setOptionValue("threads", 1)
    h.setOptionValue("mip_rel_gap", REPAIR_GAP)
    h.setOptionValue("mip_max_nodes", REPAIR_NODES)
    cost = np.concatenate([np.full(n, -(w.c_u + w.c_w)), w.c_w * per_lane[held],
                           np.full(v_cols.size, w.c_s)])  # fmt: skip
    upper = np.concatenate([F[held], lanes[k_of], np.full(v_cols.size, highspy.kHighsInf)])
    h.addVars(count, np.zeros(count), upper)
    h.changeColsCost(count, np.arange(count, dtype=np.int32), cost)
    h.changeColsIntegrality(2 * n, np.arange(2 * n, dtype=np.int32),
                            np.full(2 * n, highspy.HighsVarType.kInteger))  # fmt: skip
    starts = np.cumsum([0] + [len(e[0]) for e in entries]).astype(np.int32)
    inf = highspy.kHighsInf
    h.addRows(len(entries), np.array([max(e[2], -inf) for e in entries]),
              np.array([min(e[3], inf) for e in entries]), int(starts[-1]), starts[:-1],
              np.concatenate([e[0] for e in entries]).astype(np.int32),
              np.concatenate([e[1] for e in entries]))  # fmt: skip
    guess = highspy.HighsSolution()  # today's x, lanes and their deactivations
    before = np.where(t_of[v_cols] > 0, y[np.maximum(v_cols - 1, 0)], start[v_cols])
    guess.col_value = list(np.concatenate([x[held], y[held], np.maximum(before - y[v_cols], 0)]))
    h.setSolution(guess)
    h.run()
    if h.getInfo().primal_solution_status != 2:
        return None
    value = np.rint(np.asarray(h.getSolution().col_value))
    return value[:n], value[n : 2 * n]


def repair(
    rows: RegionRows,
    y: dict[str, np.ndarray],
    F: dict[str, np.ndarray],
    w: Weights,
    deadline: float = math.inf,
    offset: int = 0,
) -> dict[str, np.ndarray]:
    """Lanes from y with the room of the peaks divided again: the columns in rows that
    min(F, K y) overloads, ``REPAIR_WINDOW`` slots at a time from slot ``offset`` on (the
    slots before it one window; the most overloaded window first, none started after
    ``deadline``, a ``time.perf_counter`` value), each by
    :func:`window_program` with the others held. Each window keeps (2) and the terminal rows,
    so the lanes stay feasible; each is never worse than before it."""
    if time.perf_counter() > deadline:
        return y
    lanes = rows.flat(y).astype(float)
    demand = rows.flat({name: total(f) for name, f in F.items()}).astype(float)
    served = rows.flat(served_by(rows, y, F)).astype(float)
    per_lane = column_per_lane(rows)
    upper = np.minimum(demand, per_lane * lanes)
    over = rows.load(upper) > rows.ops_per_slot + 1e-9
    free = np.zeros(rows.size, bool)
    free[rows.column[over[rows.row]]] = True
    t_of = np.arange(rows.size) % rows.slots
    excess = np.maximum(rows.load(upper) - rows.ops_per_slot, 0.0).reshape(-1, rows.slots).sum(0)
    firsts = np.unique(np.concatenate([[0], np.arange(offset, rows.slots, REPAIR_WINDOW)]))
    weight = np.add.reduceat(excess, firsts)
    ends = np.append(firsts[1:], rows.slots)
    for k in np.argsort(-weight, kind="stable"):
        held = np.flatnonzero(free & (t_of >= firsts[k]) & (t_of < ends[k]))
        if held.size == 0 or time.perf_counter() > deadline:
            continue
        solved = window_program(rows, held, lanes, served, demand, w)
        if solved is not None:
            served[held], lanes[held] = solved
    return {name: part.astype(np.int64) for name, part in rows.split(lanes).items()}


def decompose(
    corridors: tuple[Corridor, ...],
    F: dict[str, np.ndarray],
    weights: Weights,
    rows: RegionRows | dict[str, int],
    dp: DpBackend,
    gap: float,
    max_iterations: int,
    time_limit_seconds: float,
    component: str = "",
) -> tuple[dict[str, np.ndarray], SolveResult]:
    """The best lanes found for a coupled component (its terminal ``rows``, or the finite
    capacities they are built from) and the solve's record: objective (the best scored
    iterate), bound (the best Lagrangian value), gap, iterations, seconds."""
    started = time.perf_counter()
    rows = as_rows(corridors, rows, F)
    pair = column_rows(rows)
    built = time.perf_counter()
    multipliers = np.zeros(rows.ops_per_slot.size)
    direction = np.zeros(rows.ops_per_slot.size)
    best_y: dict[str, np.ndarray] = {}
    best, bound, theta, stale = math.inf, -math.inf, 1.0, 0
    iterations = 0
    while iterations < max_iterations:
        iterations += 1
        prices = rows.split(rows.price(multipliers))
        y, relaxed, value = {}, {}, -float(multipliers @ rows.ops_per_slot)
        solved = dp.solve_many(corridors, [F[c.name] for c in corridors], weights,
                               [prices[c.name] for c in corridors])  # fmt: skip
        for c, (lanes, objective) in zip(corridors, solved, strict=True):
            y[c.name] = lanes
            relaxed[c.name] = priced_served(F[c.name], lanes, c.per_lane(rows.slots), weights,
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
        elapsed = time.perf_counter() - started
        if relative_gap(best, bound) <= gap or elapsed > time_limit_seconds:
            break
        subgradient = rows.load(rows.flat(relaxed)) - rows.ops_per_slot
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
    deadline = started + time_limit_seconds
    passes = 0
    while relative_gap(best, bound) > gap and time.perf_counter() < deadline:
        # each pass moves the windows' boundaries by a slot; stop at one that gains nothing
        offset = passes % REPAIR_WINDOW
        repaired = repair(rows, best_y, F, weights, deadline, offset)
        score = schedule_objective(corridors, repaired, served_by(rows, repaired, F), F, weights)
        passes += 1
        if score >= best - 1e-9 or passes >= REPAIR_PASSES:
            if score < best - 1e-9:
                best, best_y = score, repaired
            break
        best, best_y = score, repaired
    solved = time.perf_counter()
    bound = min(bound, best)  # equal up to rounding when the relaxed optimum was feasible
    result_gap = relative_gap(best, bound)
    status = Status.OPTIMAL if result_gap <= gap else Status.FEASIBLE
    if status == Status.OPTIMAL:
        termination = Termination.GAP
    elif iterations >= max_iterations:
        termination = Termination.ITERATION_LIMIT
    else:
        termination = Termination.TIME_LIMIT
    result = SolveResult(
        solver="decompose",
        status=status,
        termination=termination,
        objective=best,
        bound=bound,
        gap=result_gap,
        build_seconds=built - started,
        solve_seconds=solved - built,
        component=component,
        iterations=iterations,
    )
    return best_y, result
