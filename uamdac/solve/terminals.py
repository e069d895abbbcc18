"""The terminal rows, stated once: how terminal capacity couples the corridors of E (DESIGN
"The coupled MILP", "Evaluating a network"), and the evaluator's served-flight rule.

A region r with a finite capacity C_r (aircraft operations per slot: corridor departures plus
arrivals) gives one row per slot t,

    sum_{(e,d) leaving r} x_e,d,t + sum_{(e,d) entering r} x_e,d,t-delta_e <= C_r,

over the served aircraft x. Corridors that meet at such a region are coupled; a connected
component of that relation is one problem, and a corridor that touches no finite region is
alone and uncoupled (the paper's problem, solved as today).

:class:`RegionRows` holds a component's rows as a sparse incidence between the flat served
vector x (corridor k, direction d, slot t at ``(2 k + d) T + t``) and the rows (region i, slot
t at ``i T + t``), which is all the decomposition's prices and subgradients and the
served-flight integer program need. Arrivals of flights that entered before the horizon are
not counted (none is known) and flights arriving after its end use no slot of it.

:class:`TerminalRows` is built once per run from the network's capacities and the corridors;
the MILP's rows (:meth:`RegionRows.members`), the decomposition's prices and subgradients, the
evaluator's served-flight rule and its table of terminal operations all read it.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from uamdac.corridors import Corridor

if TYPE_CHECKING:
    import highspy

DEPARTURE, ARRIVAL = 0, 1
"""The kind of an incidence entry of :class:`RegionRows`."""


def end_regions(corridor: Corridor, d: int) -> tuple[str, str]:
    """(departure region, arrival region) of direction d (0: a→b, 1: b→a)."""
    return (corridor.a, corridor.b) if d == 0 else (corridor.b, corridor.a)


def components(
    corridors: tuple[Corridor, ...], ops_per_slot: dict[str, int]
) -> tuple[list[tuple[Corridor, ...]], tuple[Corridor, ...]]:
    """(coupled components, uncoupled corridors): corridors that share a finite-capacity region
    are in one component (transitively); a corridor touching none is uncoupled. Both keep the
    order of ``corridors``."""
    parent = list(range(len(corridors)))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    first_at: dict[str, int] = {}
    for k, c in enumerate(corridors):
        for region in (c.a, c.b):
            if region in ops_per_slot:
                if region in first_at:
                    parent[root(k)] = root(first_at[region])
                else:
                    first_at[region] = k
    groups: dict[int, list[Corridor]] = {}
    uncoupled = []
    for k, c in enumerate(corridors):
        if c.a in ops_per_slot or c.b in ops_per_slot:
            groups.setdefault(root(k), []).append(c)
        else:
            uncoupled.append(c)
    return [tuple(g) for g in groups.values()], tuple(uncoupled)


def component_name(corridors: tuple[Corridor, ...], ops_per_slot: dict[str, int]) -> str:
    """The finite-capacity regions that hold a component together, joined by '+'."""
    regions = sorted({r for c in corridors for r in (c.a, c.b) if r in ops_per_slot})
    return "+".join(regions)


@dataclass(frozen=True)
class RegionRows:
    """The terminal rows of one component over T slots."""

    corridors: tuple[Corridor, ...]
    slots: int
    regions: tuple[str, ...]
    ops_per_slot: np.ndarray
    """(rows,): C_r of row i T + t (inf for an unlimited region)."""
    column: np.ndarray
    """(nnz,): the flat served index of each incidence entry."""
    row: np.ndarray
    """(nnz,): the row of each incidence entry."""
    kind: np.ndarray
    """(nnz,): :data:`DEPARTURE` or :data:`ARRIVAL` (the flight arrives delta_e slots after it
    entered the corridor)."""

    @property
    def size(self) -> int:
        """Length of the flat served vector: corridors x 2 directions x T."""
        return 2 * len(self.corridors) * self.slots

    def flat(self, arrays: dict[str, np.ndarray]) -> np.ndarray:
        """Per-corridor (2, T) arrays as one flat vector in column order."""
        return np.concatenate([np.asarray(arrays[c.name]).reshape(-1) for c in self.corridors])

    def split(self, vector: np.ndarray) -> dict[str, np.ndarray]:
        """The inverse of :meth:`flat`."""
        width = 2 * self.slots
        return {
            c.name: vector[k * width : (k + 1) * width].reshape(2, self.slots)
            for k, c in enumerate(self.corridors)
        }

    def load(self, x: np.ndarray) -> np.ndarray:
        """(rows,): terminal operations of each row under the flat served vector x."""
        return np.bincount(self.row, weights=x[self.column], minlength=self.ops_per_slot.size)

    def price(self, multipliers: np.ndarray) -> np.ndarray:
        """Flat price of each served aircraft: the sum of the multipliers of its rows."""
        return np.bincount(self.column, weights=multipliers[self.row], minlength=self.size)

    def where(self, column: int) -> tuple[str, int, int]:
        """(corridor, direction index, slot) of a flat served index."""
        k, rest = divmod(int(column), 2 * self.slots)
        d, t = divmod(rest, self.slots)
        return self.corridors[k].name, d, t

    def members(self) -> dict[tuple[str, int], list[tuple[str, int, int]]]:
        """Each finite row (region, slot) with the served aircraft (corridor, direction, slot)
        it counts: the MILP's terminal rows."""
        out: dict[tuple[str, int], list[tuple[str, int, int]]] = {}
        for column, row in zip(self.column, self.row, strict=True):
            region, t = divmod(int(row), self.slots)
            if np.isfinite(self.ops_per_slot[row]):
                out.setdefault((self.regions[region], t), []).append(self.where(column))
        return out


def region_rows(
    corridors: tuple[Corridor, ...],
    ops_per_slot: dict[str, int],
    slots: int,
    every_region: bool = False,
) -> RegionRows:
    """The rows of the finite regions that ``corridors`` touch (``every_region``: of every
    region they touch, an unlimited one with capacity inf). The one statement of which flight
    counts where: a departure in its entry slot at its origin, an arrival delta_e slots later
    at its destination."""
    touched = {r for c in corridors for r in (c.a, c.b)}
    regions = tuple(sorted(r for r in touched if every_region or r in ops_per_slot))
    index = {r: i for i, r in enumerate(regions)}
    t = np.arange(slots)
    columns, rows, kinds = [], [], []
    for k, c in enumerate(corridors):
        for d in (0, 1):
            base = (2 * k + d) * slots
            departs, arrives = end_regions(c, d)
            if departs in index:
                columns.append(base + t)
                rows.append(index[departs] * slots + t)
                kinds.append(np.full(slots, DEPARTURE))
            if arrives in index:
                inside = t[t + c.transit_slots < slots]
                columns.append(base + inside)
                rows.append(index[arrives] * slots + inside + c.transit_slots)
                kinds.append(np.full(inside.size, ARRIVAL))
    empty = np.zeros(0, np.int64)
    return RegionRows(
        corridors=corridors,
        slots=slots,
        regions=regions,
        ops_per_slot=np.repeat([float(ops_per_slot.get(r, np.inf)) for r in regions], slots),
        column=np.concatenate(columns).astype(np.int64) if columns else empty,
        row=np.concatenate(rows).astype(np.int64) if rows else empty,
        kind=np.concatenate(kinds).astype(np.int64) if kinds else empty,
    )


def as_rows(
    corridors: tuple[Corridor, ...], rows: RegionRows | dict[str, int], F: dict[str, np.ndarray]
) -> RegionRows:
    """A component's terminal rows, built from its finite capacities where those are given."""
    if isinstance(rows, RegionRows):
        return rows
    return region_rows(tuple(corridors), rows, np.shape(F[corridors[0].name])[-1])


def max_served(rows: RegionRows, upper: np.ndarray, exact: bool = True) -> np.ndarray:
    """The served-flight rule: integer x with 0 <= x <= ``upper`` (flat min(F, K y), a fraction
    of an aircraft rounded down) and every row within capacity, of the largest total; exact.

    A served aircraft none of whose rows ``upper`` overloads keeps its upper bound: its rows
    hold every aircraft at its bound, so no solution gains by serving fewer. The others form a
    small integer program (the peaks of the day), solved through HiGHS as a linear program
    first (its optimum is usually integral, and then it is the integer optimum) and by branch
    and bound otherwise. Among equal totals the one HiGHS returns is kept (deterministic for
    the same input). ``exact=False`` rounds a fractional linear optimum down instead (still
    feasible, at most one aircraft short per fractional value: the decomposition's quick score
    of an iterate)."""
    upper = np.floor(np.asarray(upper, dtype=np.float64))
    over = rows.load(upper) > rows.ops_per_slot + 1e-9
    if not over.any():
        return upper
    free = np.zeros(rows.size, bool)
    free[rows.column[over[rows.row]]] = True
    held = np.flatnonzero(free)
    x = upper.copy()
    # the fixed aircraft use capacity in the rows the program shares with them
    fixed = ~free[rows.column]
    room = rows.ops_per_slot - np.bincount(
        rows.row[fixed], weights=upper[rows.column[fixed]], minlength=rows.ops_per_slot.size
    )
    entry = free[rows.column]
    local = np.searchsorted(held, rows.column[entry])
    used_rows, row_index = np.unique(rows.row[entry], return_inverse=True)
    n, m = held.size, used_rows.size
    order = np.lexsort((row_index, local))  # column-major entries
    starts = np.searchsorted(local[order], np.arange(n + 1)).astype(np.int32)
    import highspy  # only where a terminal is over capacity: a run without loads none

    lp = highspy.HighsLp()
    lp.num_col_ = n
    lp.num_row_ = m
    lp.sense_ = highspy.ObjSense.kMaximize
    lp.col_cost_ = np.ones(n)
    lp.col_lower_ = np.zeros(n)
    lp.col_upper_ = upper[held]
    lp.row_lower_ = np.full(m, -highspy.kHighsInf)
    lp.row_upper_ = np.maximum(room[used_rows], 0.0)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = starts
    lp.a_matrix_.index_ = row_index[order].astype(np.int32)
    lp.a_matrix_.value_ = np.ones(order.size)
    value = run_program(lp)
    if not exact:
        value = np.floor(value + 1e-7)
    elif np.abs(value - np.rint(value)).max(initial=0.0) > 1e-7:
        lp.integrality_ = [highspy.HighsVarType.kInteger] * n
        value = run_program(lp)
    x[held] = np.rint(value)
    return x


def silent_highs() -> highspy.Highs:
    """A HiGHS with its output off; the banner it prints on its first construction in a process
    goes to /dev/null (Pyomo's interface captures it the same way), not into the run's log."""
    import highspy

    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            h = highspy.Highs()
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    h.setOptionValue("output_flag", False)
    return h


def run_program(lp: highspy.HighsLp) -> np.ndarray:
    """Solve a served-flight program (a fresh HiGHS: re-running one whose integrality changed
    after a solve was seen to return a wrong solution) and return its column values."""
    import highspy

    h = silent_highs()
    h.setOptionValue("threads", 1)
    h.setOptionValue("mip_rel_gap", 0.0)
    h.passModel(lp)
    h.run()
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        raise RuntimeError(
            f"served-flight rule: HiGHS stopped with {h.modelStatusToString(h.getModelStatus())}"
        )
    return np.asarray(h.getSolution().col_value)


@dataclass(frozen=True, eq=False)
class TerminalRows:
    """The run's terminal rows: every finite capacity (region -> operations per slot) over the
    corridor set, built once per run (:func:`uamdac.geometry.setup`)."""

    corridors: tuple[Corridor, ...]
    ops_per_slot: dict[str, int]
    """The finite terminal capacities C_r (aircraft operations per slot); a region not in it is
    unlimited."""
    _rows: dict = field(default_factory=dict, repr=False)

    @property
    def finite(self) -> bool:
        """Whether any capacity is finite (else the corridors are the paper's, one by one)."""
        return bool(self.ops_per_slot)

    def components(self) -> tuple[list[tuple[Corridor, ...]], tuple[Corridor, ...]]:
        """(coupled components, uncoupled corridors) of the corridor set."""
        if not self.ops_per_slot:
            return [], self.corridors
        return components(self.corridors, self.ops_per_slot)

    def without(self) -> TerminalRows:
        """The same corridors with every terminal unlimited (``dynamic_uncoupled``'s plan)."""
        return TerminalRows(self.corridors, {})

    def rows(self, component: tuple[Corridor, ...], slots: int) -> RegionRows:
        """The rows of a component over ``slots`` slots (built once per component and T)."""
        key = (tuple(c.name for c in component), slots, False)
        if key not in self._rows:
            self._rows[key] = region_rows(component, self.ops_per_slot, slots)
        return self._rows[key]

    def every_region(self, slots: int) -> RegionRows:
        """The incidence of every region a corridor touches, unlimited ones at capacity inf
        (the evaluator's table of terminal operations)."""
        key = (tuple(c.name for c in self.corridors), slots, True)
        if key not in self._rows:
            self._rows[key] = region_rows(
                self.corridors, self.ops_per_slot, slots, every_region=True
            )
        return self._rows[key]

    def name(self, component: tuple[Corridor, ...]) -> str:
        return component_name(component, self.ops_per_slot)

    def served(
        self,
        corridors: tuple[Corridor, ...],
        lanes: dict[str, np.ndarray],
        F: dict[str, np.ndarray],
    ) -> dict[str, np.ndarray]:
        """The served-flight rule: x per corridor, shape (2, T), for lanes y: min(F, K y) on
        every uncoupled corridor, :func:`max_served` over each coupled component."""
        served = {
            c.name: np.minimum(
                np.asarray(F[c.name]),
                c.per_lane(np.shape(F[c.name])[-1]) * np.asarray(lanes[c.name]),
            )
            for c in corridors
        }
        if not self.ops_per_slot:
            return served
        for component in components(corridors, self.ops_per_slot)[0]:
            rows = self.rows(component, served[component[0].name].shape[1])
            x = rows.split(max_served(rows, rows.flat(served)))
            served.update({name: x[name].astype(served[name].dtype) for name in x})
        return served
