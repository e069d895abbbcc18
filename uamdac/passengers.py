"""The passenger level (DESIGN §5; the paper's person-hours and mean travel time, Fig. 5).

After the evaluator has scored a policy, every slot with shortfall s (aircraft the lanes could
not take) rejects s of the flights that were to enter the corridor in it, and their
passengers drive. The paper does not say which; here the corridor admits flights first come,
first served, so the s flights with the **latest entry minutes in the slot** are rejected
(equal minutes: the higher flight id first). Served passengers take their UAM door-to-door
time plus ``slot_minutes`` for every slot they waited beyond their arrival slot; spilled
passengers (at dispatch or at the corridor) take their drive time, plus the minutes between
reaching the vertiport and the end of the slot they gave up in when ``dispatch.spill_counts_wait``
is set; trips that were not captured keep their drive time.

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

OUTCOMES = ("not_captured", "served", "spilled_dispatch", "spilled_corridor")
NOT_CAPTURED, SERVED, SPILLED_DISPATCH, SPILLED_CORRIDOR = range(4)


def mean(values: np.ndarray) -> float:
    """The mean, NaN (without a warning) when nobody was captured."""
    return float(values.mean()) if values.size else float("nan")


def rejected_flights(flights: pd.DataFrame, schedule: pd.DataFrame) -> pd.DataFrame:
    """mode × policy × flight_id → rejected, by the first-come-first-served rule: in each
    corridor, direction and slot with shortfall s the s flights entering last are turned away."""
    ordered = flights.sort_values(
        ["corridor", "direction", "entry_slot", "entry_minute", "flight_id"], kind="stable"
    )
    from_end = ordered.groupby(["corridor", "direction", "entry_slot"]).cumcount(ascending=False)
    ordered = ordered.assign(from_end=from_end.to_numpy())
    shortfall = schedule[["mode", "policy", "corridor", "direction", "slot", "shortfall"]].rename(
        columns={"slot": "entry_slot"}
    )
    joined = shortfall.merge(ordered, on=["corridor", "direction", "entry_slot"])
    joined["rejected"] = joined["from_end"] < joined["shortfall"]
    return joined[["mode", "policy", "flight_id", "rejected"]]


def passenger_outcomes(
    itinerary: Itinerary,
    schedule: pd.DataFrame,
    horizon: Horizon,
    dispatch: DispatchConfig,
    table: bool = True,
) -> tuple[pd.DataFrame | None, pd.DataFrame]:
    """The ``passengers.parquet`` table (one row per evaluation mode × policy × addressable
    trip; ``None`` unless ``table``, e.g. in a sweep, which does not write it) and the
    passenger metrics (one row per mode × policy, with the itinerary's corridor)."""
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
    if table:  # the per-passenger columns, built only for the table
        dispatch_reason = np.full(n, "", dtype=object)
        dispatch_reason[who] = boarding["spill_reason"].to_numpy()
        direction = (trips["origin_region"] + "->" + trips["destination_region"]).to_numpy()

    rejections = rejected_flights(itinerary.flights, schedule)
    frames, rows = [], []
    for mode, policy in schedule[["mode", "policy"]].drop_duplicates().itertuples(index=False):
        mine = rejections[(rejections["mode"] == mode) & (rejections["policy"] == policy)]
        rejected = np.zeros(len(itinerary.flights) + 1, bool)  # index -1: no flight
        rejected[mine["flight_id"].to_numpy()] = mine["rejected"].to_numpy()
        outcome = np.select(
            [~captured, flight < 0, rejected[flight]],
            [NOT_CAPTURED, SPILLED_DISPATCH, SPILLED_CORRIDOR],
            SERVED,
        )
        minutes = np.where(
            outcome == SERVED,
            uam + waited * horizon.slot_minutes,
            drive + np.where(outcome == NOT_CAPTURED, 0.0, lost),
        )
        if table:
            reason = np.where(outcome == SPILLED_CORRIDOR, "corridor", dispatch_reason)
            frames.append(
                pd.DataFrame(
                    {
                        "mode": mode,
                        "policy": policy,
                        "passenger_id": trips["passenger_id"].to_numpy(),
                        "captured": captured,
                        "direction": direction,
                        "origin_vertiport": trips["origin_vertiport"].to_numpy(),
                        "destination_vertiport": trips["destination_vertiport"].to_numpy(),
                        "arrival_slot": arrival_slot,
                        "flight_id": flight,
                        "outcome": np.array(OUTCOMES)[outcome],
                        "spill_reason": reason,
                        "drive_minutes": drive,
                        "door_to_door_minutes": minutes,
                    }
                )
            )
        rows.append(
            {
                "mode": mode,
                "policy": policy,
                "corridor": itinerary.corridor,
                "addressable_trips": n,
                "positive_advantage_trips": itinerary.counts["positive_advantage"],
                "passengers_captured": int(captured.sum()),
                "passengers_spilled_dispatch": int((outcome == SPILLED_DISPATCH).sum()),
                "passengers_spilled_corridor": int((outcome == SPILLED_CORRIDOR).sum()),
                "passengers_served": int((outcome == SERVED).sum()),
                "person_hours_saved": float((drive - minutes).sum() / 60.0),
                "mean_door_to_door_minutes": mean(minutes[captured]),
                "mean_door_to_door_minutes_no_uam": mean(drive[captured]),
                "mean_door_to_door_minutes_all_trips": float(minutes.mean()),
                "mean_door_to_door_minutes_all_trips_no_uam": float(drive.mean()),
            }
        )
    if not table:
        return None, pd.DataFrame(rows)
    out = pd.concat(frames, ignore_index=True)
    for column in ("arrival_slot", "flight_id"):  # -1: none
        out[column] = out[column].astype("Int64").mask(out[column] < 0)
    out["spill_reason"] = out["spill_reason"].astype("string").mask(out["spill_reason"] == "")
    return out, pd.DataFrame(rows)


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
    return view.to_string(index=False)
