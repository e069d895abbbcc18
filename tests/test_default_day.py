"""The default day pinned: ``python -m uamdac`` (network=cc_sv, demand=synthetic, seed 1).

The numbers were measured on main before the network work (issue 10) began; the network
tables must reproduce them exactly, trip for trip. A deliberate recalibration elsewhere updates
this pin and says so in its commit.
"""

from __future__ import annotations

import hashlib

import pandas as pd
import pytest
from conftest import compose_cfg

from uamdac.app import typed_config
from uamdac.pipeline import Tables, run

PINNED = {
    # policy: (shortfall, waste, deactivations, served, flush violations, passengers served)
    ("as_scheduled", "dynamic"): (287, 469, 16, 2213, 0, 7630),
    ("as_scheduled", "fixed_split"): (710, 2530, 0, 1790, 0, 6117),
    ("as_scheduled", "fixed_asymmetric"): (326, 2146, 6, 2174, 4, 7494),
    ("as_scheduled", "greedy"): (281, 1777, 75, 2219, 74, 7647),
    ("as_scheduled", "rolling"): (293, 487, 20, 2207, 0, 7611),
    ("flush_enforced", "dynamic"): (287, 469, 16, 2213, 0, 7630),
    ("flush_enforced", "fixed_split"): (710, 2530, 0, 1790, 0, 6117),
    ("flush_enforced", "fixed_asymmetric"): (331, 2079, 6, 2169, 0, 7479),
    ("flush_enforced", "greedy"): (364, 1404, 38, 2136, 0, 7374),
    ("flush_enforced", "rolling"): (293, 487, 20, 2207, 0, 7611),
}
DIGESTS = {
    # table: (columns, digest of their values as text, row by row)
    "trips": (
        ("activity_id", "person_id", "start_minute", "duration_minutes", "origin_bgrp",
         "destination_bgrp", "origin_region", "destination_region", "origin_vertiport",
         "destination_vertiport", "uam_minutes", "advantage_minutes", "capture_rank",
         "captured"),
        "6b4a2856991d2cf0",
    ),
    "flights": (
        ("flight_id", "corridor", "direction", "origin_vertiport", "destination_vertiport",
         "dispatch_slot", "entry_minute", "entry_slot", "passengers"),
        "c1c81fb2269d8616",
    ),
    "passengers": (
        ("mode", "policy", "passenger_id", "outcome", "spill_reason", "door_to_door_minutes"),
        "90ce868c0cb2680b",
    ),
    "schedule": (
        ("mode", "policy", "corridor", "direction", "slot", "lanes", "capacity", "demand",
         "served", "shortfall", "waste"),
        "f977cf57d0b2aa34",
    ),
    "demand": (("corridor", "direction", "slot", "aircraft"), "8b1476c9659b4982"),
}  # fmt: skip


def digest(frame: pd.DataFrame, columns: tuple[str, ...]) -> str:
    """The first 16 hex digits of a hash of the columns' values as text, row by row."""
    text = frame[list(columns)].astype(str)
    rows = pd.util.hash_pandas_object(text, index=False).to_numpy()
    return hashlib.sha256(rows.tobytes()).hexdigest()[:16]


@pytest.fixture(scope="module")
def default_day() -> Tables:
    return run(typed_config(compose_cfg([])))


def test_the_default_day_scores_as_pinned(default_day):
    metrics = default_day.metrics.set_index(["mode", "policy"])
    for key, (shortfall, waste, deactivations, served, violations, flown) in PINNED.items():
        row = metrics.loc[key]
        got = (row["shortfall"], row["waste"], row["deactivations"], row["served"],
               row["flush_violations"], row["passengers_served"])  # fmt: skip
        assert got == (shortfall, waste, deactivations, served, violations, flown), key
    row = metrics.loc[("as_scheduled", "dynamic")]
    assert row["corridor"] == "CC-SV"
    assert row["addressable_trips"] == 42900
    assert row["positive_advantage_trips"] == 37383
    assert row["passengers_captured"] == 12870
    assert row["passengers_spilled_dispatch"] == 4225
    assert row["person_hours_saved"] == pytest.approx(4951.164756, abs=1e-5)
    assert row["mean_door_to_door_minutes_no_uam"] == pytest.approx(94.005128, abs=1e-5)


def test_the_default_day_demand_is_as_pinned(default_day):
    by_direction = default_day.demand.groupby("direction")["aircraft"].agg(["sum", "max"])
    assert by_direction.loc["CC->SV"].tolist() == [1014, 36]
    assert by_direction.loc["SV->CC"].tolist() == [1486, 51]
    assert len(default_day.extra["trips"]) == 42900
    assert len(default_day.extra["flights"]) == 2500


def test_the_default_day_tables_are_row_for_row_as_pinned(default_day):
    tables = {**default_day.files(), "schedule": default_day.schedule}
    for name, (columns, expected) in DIGESTS.items():
        assert digest(tables[name], columns) == expected, name
