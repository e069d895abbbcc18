"""The three baselines on hand-made demand."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import corridor, demand

from uamdac.config import FixedAsymmetricConfig
from uamdac.corridors import Horizon
from uamdac.policies import block_lanes, fixed_asymmetric, fixed_split, greedy

DAY = Horizon(start_minute=240, slot_minutes=10, slots=120)


def test_fixed_split_is_floor_half_each_way():
    F = demand([1, 2], [3, 4])
    np.testing.assert_array_equal(fixed_split(F, corridor(lanes=5)), [[2, 2], [2, 2]])


def test_greedy_rounds_half_up_and_holds_through_empty_slots():
    F = demand([0, 3, 0, 1, 0], [0, 1, 0, 1, 5])
    y = greedy(F, corridor(lanes=6, y0=(2, 1)))
    # t0 empty: hold y0; t1 6*3/4 = 4.5 -> 5; t2 empty: hold; t3 3 each; t4 all b->a
    np.testing.assert_array_equal(y, [[2, 5, 5, 3, 0], [1, 1, 1, 3, 6]])


def test_fixed_asymmetric_uses_the_papers_blocks():
    y = fixed_asymmetric(np.zeros((2, 120), int), corridor(lanes=6), DAY, FixedAsymmetricConfig())
    slot = {clock: (clock - 240) // 10 for clock in (240, 719, 720, 1139, 1140, 1430)}
    assert tuple(y[:, slot[240]]) == (5, 1)
    assert tuple(y[:, slot[719]]) == (5, 1)
    assert tuple(y[:, slot[720]]) == (1, 5)
    assert tuple(y[:, slot[1139]]) == (1, 5)
    assert tuple(y[:, slot[1140]]) == (3, 3)
    assert tuple(y[:, slot[1430]]) == (3, 3)


@pytest.mark.parametrize(
    ("lanes", "expected"),
    [
        (6, [(5, 1), (1, 5), (3, 3)]),
        (2, [(2, 0), (0, 2), (1, 1)]),
        (4, [(3, 1), (1, 3), (2, 2)]),
        (10, [(8, 2), (2, 8), (5, 5)]),
        (3, [(3, 0), (0, 3), (2, 1)]),
    ],
)
def test_blocks_scale_with_the_lane_count(lanes, expected):
    got = [(f, r) for _, _, f, r in block_lanes(FixedAsymmetricConfig(), lanes)]
    assert got == expected
    assert all(f + r <= lanes for f, r in got)


def test_absolute_blocks_are_kept_as_written():
    blocks = FixedAsymmetricConfig(reference_lanes=None)
    assert [(f, r) for _, _, f, r in block_lanes(blocks, 8)] == [(5, 1), (1, 5), (3, 3)]
