"""Dispatch (DESIGN §3, the paper's rule-based vertiport dispatch) and corridor entry.

One FIFO queue per (origin vertiport, destination vertiport). A passenger joins the queue in
the slot of arrival at the vertiport. In every slot, after that slot's arrivals have joined,
the queue of q passengers sends floor(q / CAP) full aircraft plus one more if the remainder
is >= MIN_LOAD (``dispatch.rule=min_load``; under ``full_only`` only the full aircraft leave,
which is the same recursion with MIN_LOAD = CAP), boarding the longest-waiting passengers
first. A passenger who arrived in
slot a and is not boarded in slots a, ..., a + W spills to driving at the end of slot a + W;
whoever is still queued when the horizon ends spills too (reason ``closed``).

Because boarding takes the front of the queue and the spilled are then the oldest left, every
passenger leaves the queue in FIFO order. The recursion over slots therefore only tracks how
many passengers of each age wait in each queue (one small array per slot, vectorised over
queues), and passengers are matched to flights afterwards by their position in the queue.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uamdac.config import DispatchConfig
from uamdac.corridors import Horizon

BOARDED, WAIT, CLOSED = 0, 1, 2
"""How a passenger left the queue: on a flight, after waiting W slots, or at the horizon end."""
REASONS = np.array(["", "wait", "closed"])


@dataclass(frozen=True)
class Boarding:
    """The outcome of the queues: per passenger (in the order given) and per flight."""

    leave_slot: np.ndarray
    """Slot in which the passenger boarded or gave up."""
    reason: np.ndarray
    """BOARDED, WAIT or CLOSED."""
    flight: np.ndarray
    """Flight index (into the flight arrays), -1 unless boarded."""
    flight_queue: np.ndarray
    flight_slot: np.ndarray
    flight_load: np.ndarray


def board(
    queue: np.ndarray,
    arrival_slot: np.ndarray,
    priority: np.ndarray,
    queues: int,
    slots: int,
    cap: int,
    min_load: int,
    max_wait_slots: int,
) -> Boarding:
    """Run every queue over ``slots`` slots.

    ``queue`` (0 .. queues-1) and ``arrival_slot`` (0 .. slots-1) per passenger; within a queue
    and slot, a lower ``priority`` (e.g. the arrival minute) stands further forward, ties by
    input order. Flights are numbered by queue, then slot, then boarding order."""
    queue = np.asarray(queue, np.int64)
    arrival_slot = np.asarray(arrival_slot, np.int64)
    n, width = queue.size, max_wait_slots + 1
    order = np.lexsort((np.arange(n), priority, arrival_slot, queue))
    arrivals = np.bincount(queue * slots + arrival_slot, minlength=queues * slots)
    arrivals = arrivals.reshape(queues, slots)

    waiting = np.zeros((queues, width), np.int64)  # column k: arrived k slots ago
    boarded = np.zeros((queues, slots), np.int64)
    aircraft = np.zeros((queues, slots), np.int64)
    spilled = np.zeros((queues, slots), np.int64)
    for t in range(slots):
        waiting[:, 1:] = waiting[:, :-1]
        waiting[:, 0] = arrivals[:, t]
        q = waiting.sum(axis=1)
        full, rest = np.divmod(q, cap)
        extra = rest >= min_load
        aircraft[:, t] = full + extra
        boarded[:, t] = full * cap + np.where(extra, rest, 0)
        # board the oldest first: take boarded[:, t] off the front of the age histogram
        oldest_first = np.cumsum(waiting[:, ::-1], axis=1)
        left = np.maximum(oldest_first - boarded[:, t, None], 0)
        waiting = np.diff(left, axis=1, prepend=0)[:, ::-1].copy()
        spilled[:, t] = waiting[:, -1]
        waiting[:, -1] = 0
    closed = np.zeros((queues, slots), np.int64)
    closed[:, -1] = waiting.sum(axis=1)

    # Leaving order is queue order: per (queue, slot) the boarded, then the spilled, then (last
    # slot only) the closed. Lay these segments end to end and read off each position's.
    lengths = np.stack([boarded, spilled, closed], axis=-1).ravel()
    segment = np.repeat(np.arange(lengths.size), lengths)
    start = np.concatenate([[0], np.cumsum(lengths)[:-1]])
    position = np.arange(n) - start[segment]
    cell, kind = np.divmod(segment, 3)
    first_flight = np.concatenate([[0], np.cumsum(aircraft.ravel())[:-1]])
    flight_sorted = np.where(kind == BOARDED, first_flight[cell] + position // cap, -1)

    leave_slot = np.empty(n, np.int64)
    reason = np.empty(n, np.int64)
    flight = np.empty(n, np.int64)
    leave_slot[order] = cell % slots
    reason[order] = kind
    flight[order] = flight_sorted

    per_cell = aircraft.ravel()
    cells = np.repeat(np.arange(per_cell.size), per_cell)
    load = np.full(cells.size, cap, np.int64)
    last = first_flight[per_cell > 0] + per_cell[per_cell > 0] - 1
    load[last] = boarded.ravel()[per_cell > 0] - cap * (per_cell[per_cell > 0] - 1)
    return Boarding(
        leave_slot=leave_slot,
        reason=reason,
        flight=flight,
        flight_queue=cells // slots,
        flight_slot=cells % slots,
        flight_load=load,
    )


def entry_minutes(
    dispatch_slot: np.ndarray, offset_km: np.ndarray, horizon: Horizon, dispatch: DispatchConfig
) -> np.ndarray:
    """Minute (after midnight) at which each flight enters the corridor.

    The paper shifts dispatched aircraft "to align with their entry into the corridor" without
    a formula. Here a flight of dispatch slot t takes off ``processing_minutes`` after the
    slot's midpoint (its passengers arrive on average mid-slot and board after processing),
    climbs for ``climb_minutes`` and flies the great-circle ``offset_km`` from its vertiport
    to the corridor's end at ``cruise_kmh``."""
    takeoff = (
        horizon.start_minute
        + (np.asarray(dispatch_slot) + 0.5) * horizon.slot_minutes
        + dispatch.processing_minutes
    )
    return takeoff + dispatch.climb_minutes + 60.0 * np.asarray(offset_km) / dispatch.cruise_kmh
