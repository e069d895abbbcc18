"""The passenger level (DESIGN §5; the paper's person-hours and mean travel time, Fig. 5).

After the evaluator has scored a policy, every slot with shortfall s (aircraft the lanes could
not take, or the terminal capacity turned away) rejects s of the flights that were to enter
the corridor in it, and their passengers drive. The paper does not say which; here the
corridor admits flights first come, first served, so the s flights with the **latest entry
minutes in the slot** are rejected (equal minutes: the higher flight id first): the latest
lane-shortfall ones at the corridor (the lanes were full), the next terminal-shortfall ones
at the terminal (lanes had room, the region's terminal did not). Served passengers take their
UAM door-to-door time plus ``slot_minutes`` for every slot they waited beyond their arrival
slot; spilled passengers (at dispatch, the corridor or the terminal) take their drive time,
plus the minutes between reaching the vertiport and the end of the slot they gave up in
when ``dispatch.spill_counts_wait`` is set; trips that were not captured keep their drive
time.

Two populations are reported. The paper's Fig. 5 averages over the passengers offered UAM
(its "14,241 total addressable passengers": captured at p_c, each of whom flies or drives);
its person-hours (≈4,610 saved at L = 10) and the fall in the mean (89.9 → 70.5 minutes)
only agree over that population (4,610 h × 60 / 19.4 min ≈ 14,260 people). So
``mean_door_to_door_minutes`` is over the captured passengers, and
``mean_door_to_door_minutes_all_trips`` over every addressable trip between the regions.
Person-hours saved are the same over both (a trip not captured saves nothing).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from uamdac.config import DispatchConfig
from uamdac.corridors import Horizon
from uamdac.demand import Itinerary

OUTCOMES = ("not_captured", "served", "spilled_dispatch", "spilled_corridor", "spilled_terminal")
TEXT = pd.Series([""]).dtype
"""pandas' default text dtype (the one a column of Python strings gets)."""
NOT_CAPTURED, SERVED, SPILLED_DISPATCH, SPILLED_CORRIDOR, SPILLED_TERMINAL = range(5)


SPILL_REASONS = ("", "wait", "closed", "corridor", "terminal")
"""Why a passenger drove ('' when not spilled): the dispatch reasons, then the corridor's and
the terminal's."""
CORRIDOR_REASON = SPILL_REASONS.index("corridor")
TERMINAL_REASON = SPILL_REASONS.index("terminal")

AT_CORRIDOR, AT_TERMINAL = 1, 2
"""Codes of :func:`rejected_flights` (0: the flight flies)."""


def labels(
    vocabulary: tuple[str, ...] | list[str], codes: np.ndarray
) -> pd.api.extensions.ExtensionArray:
    """A text column from codes into a small vocabulary: taken from one short text array, so a
    table of millions of rows converts a handful of strings, not millions."""
    return pd.Series(list(vocabulary), dtype=TEXT).array.take(codes)


def mean(values: np.ndarray) -> float:
    """The mean, NaN (without a warning) when nobody was captured."""
    return float(values.mean()) if values.size else float("nan")


def rejected_flights(flights: pd.DataFrame, schedule: pd.DataFrame) -> pd.DataFrame:
    """mode × policy × flight_id → rejected (0 flies, :data:`AT_CORRIDOR`, :data:`AT_TERMINAL`),
    by the first-come-first-served rule: in each corridor, direction and slot the
    lane_shortfall flights entering last are turned away at the corridor, the
    terminal_shortfall before them at the terminal."""
    ordered = flights.sort_values(
        ["corridor", "direction", "entry_slot", "entry_minute", "flight_id"], kind="stable"
    )
    from_end = ordered.groupby(["corridor", "direction", "entry_slot"]).cumcount(ascending=False)
    ordered = ordered.assign(from_end=from_end.to_numpy())
    shortfall = schedule[
        ["mode", "policy", "corridor", "direction", "slot", "lane_shortfall", "shortfall"]
    ].rename(columns={"slot": "entry_slot"})
    joined = shortfall.merge(ordered, on=["corridor", "direction", "entry_slot"])
    joined["rejected"] = np.select(
        [joined["from_end"] < joined["lane_shortfall"], joined["from_end"] < joined["shortfall"]],
        [AT_CORRIDOR, AT_TERMINAL],
        0,
    )
    return joined[["mode", "policy", "flight_id", "rejected"]]


def passenger_metrics(
    captured: np.ndarray,
    positive: np.ndarray,
    outcome: np.ndarray,
    drive: np.ndarray,
    minutes: np.ndarray,
) -> dict[str, float | int]:
    """The passenger metrics of a set of addressable trips (one corridor's, or the network's)."""
    return {
        "addressable_trips": int(captured.size),
        "positive_advantage_trips": int(positive.sum()),
        "passengers_captured": int(captured.sum()),
        "passengers_spilled_dispatch": int((outcome == SPILLED_DISPATCH).sum()),
        "passengers_spilled_corridor": int((outcome == SPILLED_CORRIDOR).sum()),
        "passengers_spilled_terminal": int((outcome == SPILLED_TERMINAL).sum()),
        "passengers_served": int((outcome == SERVED).sum()),
        "person_hours_saved": float((drive - minutes).sum() / 60.0),
        "mean_door_to_door_minutes": mean(minutes[captured]),
        "mean_door_to_door_minutes_no_uam": mean(drive[captured]),
        "mean_door_to_door_minutes_all_trips": mean(minutes),
        "mean_door_to_door_minutes_all_trips_no_uam": mean(drive),
    }


def passenger_outcomes(
    itinerary: Itinerary,
    schedule: pd.DataFrame,
    horizon: Horizon,
    dispatch: DispatchConfig,
) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame]:
    """The ``passengers.parquet`` table (one row per evaluation mode × policy × addressable
    trip), the passenger metrics per mode × policy × corridor (every corridor of the network,
    fed or not) and the network's totals per mode × policy."""
    trips, boarding = itinerary.trips, itinerary.passengers
    n = len(trips)
    captured = trips["captured"].to_numpy(bool)
    drive = trips["duration_minutes"].to_numpy(float)
    uam = trips["uam_minutes"].to_numpy(float)
    who = boarding["passenger_id"].to_numpy()
    flight = np.full(n, -1)
    flight[who] = boarding["flight_id"].to_numpy()
    arrival_slot = np.full(n, -1)
    arrival_slot[who] = boarding["arrival_slot"].to_numpy()
    waited = np.zeros(n)
    waited[who] = (boarding["leave_slot"] - boarding["arrival_slot"]).to_numpy()
    lost = np.zeros(n)
    if dispatch.spill_counts_wait:
        gave_up_at = horizon.start_minute + (boarding["leave_slot"] + 1) * horizon.slot_minutes
        lost[who] = (gave_up_at - boarding["arrival_minute"]).to_numpy()
    dispatch_reason = np.zeros(n, np.int64)  # codes into SPILL_REASONS
    dispatch_reason[who] = pd.Index(SPILL_REASONS).get_indexer(boarding["spill_reason"])

    direction = (trips["origin_region"] + "->" + trips["destination_region"]).array
    corridor = trips["corridor"].to_numpy()
    positive = (trips["advantage_minutes"] > 0).to_numpy()
    on = {name: corridor == name for name in itinerary.corridors}

    rejections = rejected_flights(itinerary.flights, schedule)
    frames, rows, totals = [], [], []
    for mode, policy in schedule[["mode", "policy"]].drop_duplicates().itertuples(index=False):
        mine = rejections[(rejections["mode"] == mode) & (rejections["policy"] == policy)]
        rejected = np.zeros(len(itinerary.flights) + 1, np.int64)  # index -1: no flight
        rejected[mine["flight_id"].to_numpy()] = mine["rejected"].to_numpy()
        outcome = np.select(
            [
                ~captured,
                flight < 0,
                rejected[flight] == AT_CORRIDOR,
                rejected[flight] == AT_TERMINAL,
            ],
            [NOT_CAPTURED, SPILLED_DISPATCH, SPILLED_CORRIDOR, SPILLED_TERMINAL],
            SERVED,
        )
        minutes = np.where(
            outcome == SERVED,
            uam + waited * horizon.slot_minutes,
            drive + np.where(outcome == NOT_CAPTURED, 0.0, lost),
        )
        reason = np.select(
            [outcome == SPILLED_CORRIDOR, outcome == SPILLED_TERMINAL],
            [CORRIDOR_REASON, TERMINAL_REASON],
            dispatch_reason,
        )
        frames.append(
            pd.DataFrame(
                {
                    "mode": mode,
                    "policy": policy,
                    "passenger_id": trips["passenger_id"].to_numpy(),
                    "captured": captured,
                    "corridor": trips["corridor"].array,
                    "direction": direction,
                    "origin_vertiport": trips["origin_vertiport"].array,
                    "destination_vertiport": trips["destination_vertiport"].array,
                    "arrival_slot": arrival_slot,
                    "flight_id": flight,
                    "outcome": labels(OUTCOMES, outcome),
                    "spill_reason": labels(SPILL_REASONS, reason),
                    "drive_minutes": drive,
                    "door_to_door_minutes": minutes,
                }
            )
        )
        key = {"mode": mode, "policy": policy}
        for name, mine in on.items():
            rows.append(
                key
                | {"corridor": name}
                | passenger_metrics(
                    captured[mine], positive[mine], outcome[mine], drive[mine], minutes[mine]
                )
            )
        totals.append(key | passenger_metrics(captured, positive, outcome, drive, minutes))
    table = pd.concat(frames, ignore_index=True)
    for column in ("arrival_slot", "flight_id"):  # -1: none
        table[column] = table[column].astype("Int64").mask(table[column] < 0)
    table["spill_reason"] = table["spill_reason"].astype("string").mask(table["spill_reason"] == "")
    return table, pd.DataFrame(rows), pd.DataFrame(totals)


def format_passengers(summary: pd.DataFrame) -> str:
    """The passenger-level comparison printed under the policy table ('' without trips)."""
    if "passengers_captured" not in summary:
        return ""
    view = pd.DataFrame(
        {
            "policy": summary["policy"],
            "captured": summary["passengers_captured"].astype(int),
            "spilled at dispatch": summary["passengers_spilled_dispatch"].astype(int),
            "spilled at corridor": summary["passengers_spilled_corridor"].astype(int),
            "served": summary["passengers_served"].astype(int),
            "person-h saved": summary["person_hours_saved"].round().astype(int),
            "door-to-door min": summary["mean_door_to_door_minutes"].round(1),
            "no-UAM min": summary["mean_door_to_door_minutes_no_uam"].round(1),
        }
    )
    if summary["passengers_spilled_terminal"].sum() > 0:  # only a finite terminal turns any away
        view.insert(4, "spilled at terminal", summary["passengers_spilled_terminal"].astype(int))
    return view.to_string(index=False)
