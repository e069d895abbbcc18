"""The vertiport dispatch queue on hand-made queues (exact aircraft, loads and spills, the W
boundary), against a passenger-by-passenger reference, and the corridor-entry offset."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest

from uamdac.config import DispatchConfig
from uamdac.corridors import Horizon
from uamdac.demand.dispatch import BOARDED, CLOSED, WAIT, board, entry_minutes


def run_queue(arrivals: list[int], slots: int = 6, cap=4, min_load=3, wait=1):
    """One queue; ``arrivals`` lists each passenger's arrival slot (FIFO in list order)."""
    n = len(arrivals)
    return board(np.zeros(n, int), np.array(arrivals), np.arange(n), 1, slots, cap, min_load, wait)


def test_a_full_and_a_min_load_aircraft():
    b = run_queue([0] * 7)  # 7 = one full aircraft + a remainder of 3 >= MIN_LOAD
    assert list(b.flight_load) == [4, 3] and list(b.flight_slot) == [0, 0]
    assert (b.reason == BOARDED).all() and list(b.flight) == [0, 0, 0, 0, 1, 1, 1]


def test_full_only_sends_only_full_aircraft_and_the_remainder_waits_then_spills():
    rule = DispatchConfig(rule="full_only")
    assert rule.boarding_min_load == rule.cap
    b = run_queue([0] * 7, min_load=rule.boarding_min_load)  # min_load's 4 + 3 becomes 4
    assert list(b.flight_load) == [4]
    assert list(b.reason) == [BOARDED] * 4 + [WAIT] * 3 and list(b.leave_slot[4:]) == [1] * 3
    b = run_queue([0] * 7 + [1], min_load=rule.boarding_min_load)  # 3 + 1 fill the second
    assert list(b.flight_load) == [4, 4] and list(b.flight_slot) == [0, 1]
    assert DispatchConfig().boarding_min_load == 3  # min_load, the default, keeps MIN_LOAD


def test_a_short_remainder_waits_one_slot_and_pools_with_the_next_arrivals():
    b = run_queue([0] * 9 + [1] * 2)  # slot 0: 2 full, 1 waits; slot 1: 1 + 2 = 3 fly
    assert list(b.flight_load) == [4, 4, 3] and list(b.flight_slot) == [0, 0, 1]
    assert (b.reason == BOARDED).all()
    assert b.leave_slot[8] == 1  # the last of slot 0 boards in slot 1


def test_the_w_boundary():
    # W=1: two passengers of slot 0 can still pool with one arriving in slot 1, ...
    assert list(run_queue([0, 0, 1]).flight_load) == [3]
    # ... but not with one arriving in slot 2: they spill at the end of slot 1, and the
    # late one spills at the end of slot 3
    b = run_queue([0, 0, 2])
    assert b.flight_load.size == 0
    assert list(b.reason) == [WAIT] * 3 and list(b.leave_slot) == [1, 1, 3]
    # W=2 lets the three pool in slot 2; W=0 leaves no time to pool at all
    assert list(run_queue([0, 0, 2], wait=2).flight_load) == [3]
    b = run_queue([0, 0, 1], wait=0)
    assert b.flight_load.size == 0 and list(b.leave_slot) == [0, 0, 1]


def test_spills_are_exact_when_the_queue_never_fills():
    b = run_queue([0] * 6)  # one full aircraft, two left who never reach MIN_LOAD
    assert list(b.flight_load) == [4]
    assert list(b.reason) == [BOARDED] * 4 + [WAIT] * 2 and list(b.leave_slot[4:]) == [1, 1]


def test_whoever_is_queued_when_the_horizon_ends_spills_as_closed():
    b = run_queue([2, 3, 3], slots=4)  # 1 + 2 in the last slot still make a flight
    assert list(b.flight_load) == [3]
    b = run_queue([2, 3], slots=4)  # the first has waited W; the second is cut off
    assert b.flight_load.size == 0
    assert list(b.reason) == [WAIT, CLOSED] and list(b.leave_slot) == [3, 3]


def test_fifo_by_priority_within_a_slot_and_queues_are_independent():
    queue = np.array([0, 0, 0, 0, 0, 1, 1, 1])
    slot = np.zeros(8, int)
    priority = np.array([5.0, 1.0, 4.0, 2.0, 3.0, 0.0, 0.0, 0.0])
    b = board(queue, slot, priority, 2, 3, 4, 3, 1)
    assert list(b.reason) == [WAIT, BOARDED, BOARDED, BOARDED, BOARDED, BOARDED, BOARDED, BOARDED]
    assert list(b.flight_queue) == [0, 1] and list(b.flight_load) == [4, 3]


def reference(queue, slot, priority, queues, slots, cap, min_load, wait):
    """Passenger by passenger with one deque per queue, straight from DESIGN §3."""
    leave = np.full(len(queue), -1)
    boarded = np.zeros(len(queue), bool)
    loads = []
    lines = [deque() for _ in range(queues)]
    order = sorted(range(len(queue)), key=lambda i: (slot[i], priority[i], i))
    for t in range(slots):
        for i in order:
            if slot[i] == t:
                lines[queue[i]].append(i)
        for line in lines:
            q = len(line)
            sizes = [cap] * (q // cap) + ([q % cap] if q % cap >= min_load else [])
            for size in sizes:
                loads.append(size)
                for _ in range(size):
                    i = line.popleft()
                    leave[i], boarded[i] = t, True
            while line and (t - slot[line[0]] >= wait or t == slots - 1):
                leave[line.popleft()] = t
    return leave, boarded, sorted(loads)


@pytest.mark.parametrize("seed", range(12))
def test_agrees_with_a_passenger_by_passenger_reference(seed):
    rng = np.random.default_rng(seed)
    queues, slots = int(rng.integers(1, 6)), int(rng.integers(2, 30))
    cap = int(rng.integers(1, 7))
    min_load, wait = int(rng.integers(1, cap + 1)), int(rng.integers(0, 4))
    n = int(rng.integers(0, 200))
    queue, slot = rng.integers(0, queues, n), rng.integers(0, slots, n)
    priority = rng.random(n)
    b = board(queue, slot, priority, queues, slots, cap, min_load, wait)
    leave, boarded, loads = reference(queue, slot, priority, queues, slots, cap, min_load, wait)
    np.testing.assert_array_equal(b.leave_slot, leave)
    np.testing.assert_array_equal(b.reason == BOARDED, boarded)
    assert sorted(b.flight_load) == loads
    # every boarded passenger is on a flight of their own queue and slot, none over CAP
    on = b.flight[boarded]
    np.testing.assert_array_equal(b.flight_queue[on], queue[boarded])
    np.testing.assert_array_equal(b.flight_slot[on], b.leave_slot[boarded])
    np.testing.assert_array_equal(np.bincount(on, minlength=b.flight_load.size), b.flight_load)
    assert ((b.leave_slot - slot)[b.reason == WAIT] == wait).all()


def test_corridor_entry_offset():
    # slot 0 of a 04:00 horizon: mid-slot 04:05, +20 processing, +3 climb, 24 km at 240 km/h
    flight_model = DispatchConfig(processing_minutes=20, climb_minutes=3, cruise_kmh=240)
    minutes = entry_minutes(
        np.array([0, 3]), np.array([24.0, 0.0]), Horizon(240, 10, 120), flight_model
    )
    np.testing.assert_allclose(minutes, [240 + 5 + 20 + 3 + 6, 240 + 35 + 20 + 3])
