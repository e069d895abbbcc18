"""Trip-level demand: a trip table → regions and vertiports → capture → dispatch → corridor
entry → F (DESIGN §1-3). Shared by ``demand=synthetic`` and ``demand=replica``.

The input is a trip table with Replica's columns plus ``start_minute`` (minutes after the
day's first midnight). Decisions where the paper is silent:

* **Regions.** ``demand.assign=county``: a trip end is in CC or SV when its block group's
  state+county FIPS prefix is in ``demand.cc_counties`` / ``demand.sv_counties``;
  ``assign=radius``: when its nearest vertiport is within ``demand.radius_km``. Either way it
  uses the nearest vertiport of its region (great circle from the block-group centroid).
  Trips not from one region to the other are dropped and counted.
* **Addressable** trips are those between the regions whose vertiport arrival (start + first
  mile) falls inside the horizon, when the vertiports operate; the others are counted as
  ``outside_horizon``. Capture ranks the addressable trips.
* **Corridor set.** Trips feed the one corridor whose endpoints are the regions CC and SV (in
  either order; its a→b direction is whichever region is ``a``). Every other corridor of the
  set gets no trip-level demand (all-zero F); a set without exactly one CC-SV corridor is an
  error naming ``corridor.corridors``.
* **Flights after hours.** A flight whose corridor entry would fall after the horizon does not
  fly; its passengers spill with reason ``closed``, like those still queued at the end.
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from uamdac.config import DispatchConfig, TripDemandConfig
from uamdac.corridors import Corridor, Horizon
from uamdac.demand import AirspaceDemand, Itinerary
from uamdac.demand.capture import select, uam_minutes
from uamdac.demand.dispatch import BOARDED, CLOSED, REASONS, board, entry_minutes
from uamdac.demand.geography import (
    REGIONS,
    VERTIPORT_LAT,
    VERTIPORT_LNG,
    VERTIPORT_NAMES,
    VERTIPORT_REGION,
    haversine_km,
    nearest_vertiport,
    offset_km,
)
from uamdac.errors import ConfigError, DemandError

log = logging.getLogger(__name__)

PORTS = len(VERTIPORT_NAMES)


def trip_corridor(corridors: tuple[Corridor, ...]) -> Corridor:
    """The one corridor of the set that joins the regions CC and SV."""
    joins = [c for c in corridors if {c.a, c.b} == set(REGIONS)]
    if len(joins) != 1:
        names = ", ".join(f"{c.name} ({c.a}-{c.b})" for c in corridors)
        raise ConfigError(
            "corridor.corridors: trip-level demand feeds exactly one corridor joining CC and "
            f"SV; the set has {len(joins)} such corridors: {names}"
        )
    return joins[0]


def trip_ends(
    bgrp: pd.Series, lat: np.ndarray, lng: np.ndarray, demand: TripDemandConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Region code ('' when in neither), nearest vertiport of that region (-1) and the
    great-circle km to it, for one end of every trip."""
    n = len(lat)
    region = np.full(n, "", dtype=object)
    if demand.assign == "county":
        prefix = bgrp.astype("string").str[:5]
        region[prefix.isin(demand.cc_counties).to_numpy(bool)] = "CC"
        region[prefix.isin(demand.sv_counties).to_numpy(bool)] = "SV"
        known = np.flatnonzero(region != "")
        index = np.full(n, -1)
        km = np.full(n, np.nan)
        index[known], km[known] = nearest_vertiport(lat[known], lng[known], region[known])
    else:
        index, km = nearest_vertiport(lat, lng)
        region = np.where((index >= 0) & (km <= demand.radius_km), VERTIPORT_REGION[index], "")
    region = np.where(index >= 0, region, "")
    return region.astype(str), index, km


def build(
    trips: pd.DataFrame,
    demand: TripDemandConfig,
    dispatch: DispatchConfig,
    horizon: Horizon,
    corridors: tuple[Corridor, ...],
    source: str,
    where: str = "demand",
) -> AirspaceDemand:
    """Turn a trip table into F for the CC-SV corridor, with the itinerary behind it.
    ``where`` names the input in the error raised when no trip joins the two regions."""
    corridor = trip_corridor(corridors)
    counts = {"trips_read": len(trips)}
    o_region, o_port, first_km = trip_ends(
        trips["origin_bgrp"],
        trips["origin_bgrp_lat"].to_numpy(float),
        trips["origin_bgrp_lng"].to_numpy(float),
        demand,
    )
    d_region, d_port, last_km = trip_ends(
        trips["destination_bgrp"],
        trips["destination_bgrp_lat"].to_numpy(float),
        trips["destination_bgrp_lng"].to_numpy(float),
        demand,
    )
    between = (o_region != "") & (d_region != "") & (o_region != d_region)
    counts["between_regions"] = int(between.sum())
    if not between.any():
        raise DemandError(
            f"{where}: no trip between the regions CC and SV among {len(trips)} trips "
            f"(demand.assign={demand.assign})"
        )

    flight_km = haversine_km(
        VERTIPORT_LAT[o_port[between]],
        VERTIPORT_LNG[o_port[between]],
        VERTIPORT_LAT[d_port[between]],
        VERTIPORT_LNG[d_port[between]],
    )
    legs = uam_minutes(first_km[between], flight_km, last_km[between], dispatch)
    table = trips.loc[between].copy()
    table["origin_region"] = o_region[between]
    table["destination_region"] = d_region[between]
    table["origin_vertiport"] = VERTIPORT_NAMES[o_port[between]]
    table["destination_vertiport"] = VERTIPORT_NAMES[d_port[between]]
    for leg in ("first_mile", "flight", "last_mile", "uam"):
        table[f"{leg}_minutes"] = legs[leg]
    table["advantage_minutes"] = table["duration_minutes"].to_numpy(float) - legs["uam"]
    ports = np.stack([o_port[between], d_port[between]], axis=1)

    arrival = table["start_minute"].to_numpy(float) + legs["first_mile"]
    inside = (arrival >= horizon.start_minute) & (arrival < horizon.end_minute)
    counts["outside_horizon"] = int((~inside).sum())
    order = np.flatnonzero(inside)[
        np.argsort(table["start_minute"].to_numpy()[inside], kind="stable")
    ]
    table = table.iloc[order].reset_index(drop=True)
    ports, arrival = ports[order], arrival[order]
    table.insert(0, "passenger_id", np.arange(len(table)))
    counts["addressable"] = len(table)
    if table.empty:
        raise DemandError(
            f"{where}: no trip between the regions CC and SV reaches a vertiport inside the "
            f"horizon {horizon.clock(0)}-{horizon.clock(horizon.slots)}"
        )

    captured, rank = select(table["advantage_minutes"].to_numpy(), demand.pc)
    table["capture_rank"] = rank
    table["captured"] = captured
    counts["positive_advantage"] = int((table["advantage_minutes"] > 0).sum())
    counts["captured"] = int(captured.sum())

    passengers, flights = dispatch_captured(
        np.flatnonzero(captured), ports, arrival, corridor, horizon, dispatch
    )
    F = {c.name: np.zeros((2, horizon.slots), np.int64) for c in corridors}
    for other in corridors:
        if other is not corridor:
            log.warning("corridor %s: trip-level demand feeds %s only; %s gets none",
                        other.name, corridor.name, other.name)  # fmt: skip
    reverse = (flights["direction"] == corridor.directions[1]).to_numpy().astype(np.int64)
    np.add.at(F[corridor.name], (reverse, flights["entry_slot"].to_numpy()), 1)
    log.info(
        "trips: %d read, %d between the regions, %d addressable (%d gain from UAM), "
        "%d captured (p_c=%g), %d spilled at dispatch, %d flights",
        counts["trips_read"], counts["between_regions"], counts["addressable"],
        counts["positive_advantage"], counts["captured"], demand.pc,
        int((passengers["flight_id"] < 0).sum()), len(flights),
    )  # fmt: skip
    itinerary = Itinerary(
        corridor=corridor.name,
        trips=table,
        passengers=passengers,
        flights=flights,
        counts=counts,
    )
    return AirspaceDemand(
        F=F, source=source, tables={"trips": table, "flights": flights}, itinerary=itinerary
    )


def dispatch_captured(
    captured: np.ndarray,
    ports: np.ndarray,
    arrival: np.ndarray,
    corridor: Corridor,
    horizon: Horizon,
    dispatch: DispatchConfig,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Queue the captured passengers (indices into the addressable trips, with every trip's
    (origin, destination) vertiport and vertiport-arrival minute), fly the flights into the
    corridor, and return the passengers' and the flights' tables."""
    queue = ports[captured, 0] * PORTS + ports[captured, 1]
    slot = horizon.slot_of_minute(arrival[captured]).astype(np.int64)
    result = board(
        queue, slot, arrival[captured], PORTS * PORTS, horizon.slots,
        dispatch.cap, dispatch.boarding_min_load, dispatch.max_wait_slots,
    )  # fmt: skip
    origin, destination = np.divmod(result.flight_queue, PORTS)
    entry = entry_minutes(result.flight_slot, offset_km()[origin], horizon, dispatch)
    entry_slot = horizon.slot_of_minute(entry).astype(np.int64)
    flies = entry_slot < horizon.slots

    # number the flights that fly by dispatch slot, then queue, then boarding order
    kept = np.flatnonzero(flies)
    kept = kept[np.lexsort((kept, result.flight_slot[kept]))]
    new_id = np.full(flies.size + 1, -1)  # index -1 (not boarded) maps to -1
    new_id[kept] = np.arange(kept.size)
    flight_id = new_id[result.flight]
    reason = np.where((result.reason == BOARDED) & (flight_id < 0), CLOSED, result.reason)

    direction = np.where(VERTIPORT_REGION[origin[kept]] == corridor.a, 0, 1)
    flights = pd.DataFrame(
        {
            "flight_id": np.arange(kept.size),
            "corridor": corridor.name,
            "direction": np.array(corridor.directions)[direction],
            "origin_vertiport": VERTIPORT_NAMES[origin[kept]],
            "destination_vertiport": VERTIPORT_NAMES[destination[kept]],
            "dispatch_slot": result.flight_slot[kept],
            "entry_minute": entry[kept],
            "entry_slot": entry_slot[kept],
            "passengers": result.flight_load[kept],
        }
    )
    passengers = pd.DataFrame(
        {
            "passenger_id": captured,
            "arrival_minute": arrival[captured],
            "arrival_slot": slot,
            "leave_slot": result.leave_slot,
            "flight_id": flight_id,
            "spill_reason": REASONS[reason],
        }
    )
    return passengers, flights
