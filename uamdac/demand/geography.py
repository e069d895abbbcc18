"""Trip-end geography on a network (:mod:`uamdac.network`): the nearest vertiport of a point,
each vertiport's offset to its region's corridor end, and the synthetic day's zones.

The paper does not say where a corridor's ends are; here each end is its region's centroid
(the mean of the region's vertiport coordinates), shared by every corridor that meets there,
and a flight's vertiport-to-corridor offset is flown from its origin vertiport to that point.
The synthetic weekday also needs census-tract-like zones around each vertiport; their layout
is fixed (its own seed), so changing ``demand.seed`` redraws the day's trips, not the map.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from uamdac.network import Network, haversine_km

__all__ = ["haversine_km", "nearest_vertiport", "offset_km", "zones"]

ZONES_PER_VERTIPORT = 15
ZONE_LAYOUT_SEED = 20250417
"""Seed of the fixed zone layout (the paper's representative Thursday, 17 April 2025)."""


def offset_km(network: Network) -> np.ndarray:
    """Each vertiport's great-circle distance to its region's corridor end (the centroid)."""
    ends = np.array([network.centroid(r) for r in network.port_region])
    return haversine_km(network.port_lat, network.port_lon, ends[:, 0], ends[:, 1])


def nearest_vertiport(
    network: Network, lat: np.ndarray, lng: np.ndarray, region: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """For each point, the index (into ``network.vertiports``) of the nearest vertiport and its
    great-circle distance in km. With ``region`` (one index into ``network.region_ids`` per
    point; -1: any) only that region's vertiports count; a point whose region has none (or
    without coordinates) gets index -1 and NaN.

    Trip ends sit on block-group centroids, so each distinct (lat, lng, region) is computed
    once: a day of trips has thousands of distinct ends, not millions."""
    lat, lng = np.asarray(lat, float), np.asarray(lng, float)
    codes = np.full(lat.size, -1) if region is None else np.asarray(region, np.int64)
    points = pd.DataFrame({"lat": lat, "lng": lng, "region": codes})
    distinct = points.groupby(list(points), dropna=False, sort=False).ngroup().to_numpy()
    first = np.unique(distinct, return_index=True)[1]
    km = haversine_km(lat[first, None], lng[first, None], network.port_lat, network.port_lon)
    mine = codes[first, None]
    ours = (mine < 0) | (mine == network.port_region_index)
    km = np.where(ours & ~np.isnan(km), km, np.inf)
    index = km.argmin(axis=1) if first.size else np.zeros(0, int)
    distance = km[np.arange(first.size), index]
    missing = ~np.isfinite(distance)
    return np.where(missing, -1, index)[distinct], np.where(missing, np.nan, distance)[distinct]


def zones(network: Network) -> pd.DataFrame:
    """The synthetic day's zones: ``ZONES_PER_VERTIPORT`` census-tract-like block groups
    scattered uniformly over a disc of the vertiport's ``radius_km``, with log-normal weights
    scaled by its catchment ``weight``. Columns: bgrp (12-digit FIPS in the vertiport's
    county), lat, lng, region, weight (sums to 1 within a region).

    Vertiport v of region number r (0-based, regions.csv order) numbers its zones' tracts from
    (3000 + 2000 r + 20 v) mod 10000 (so the two cc_sv regions keep their 3000s and 5000s);
    v is unique, so within a county every block group is."""
    rng = np.random.default_rng(ZONE_LAYOUT_SEED)
    region_number = {region: r for r, region in enumerate(network.region_ids)}
    rows = []
    for v, port in enumerate(network.vertiports):
        n = ZONES_PER_VERTIPORT
        km = port.radius_km * np.sqrt(rng.uniform(0.02, 1.0, n))
        bearing = rng.uniform(0.0, 2 * np.pi, n)
        lat = port.lat + km * np.cos(bearing) / 111.2
        lng = port.lon + km * np.sin(bearing) / (111.2 * np.cos(np.radians(port.lat)))
        tract = (3000 + 2000 * region_number[port.region] + 20 * v + np.arange(n)) % 10000
        rows.append(
            pd.DataFrame(
                {
                    "bgrp": [f"{port.county}{t:04d}001" for t in tract],
                    "lat": lat.round(6),
                    "lng": lng.round(6),
                    "region": port.region,
                    "weight": port.weight * rng.lognormal(0.0, 0.5, n),
                }
            )
        )
    table = pd.concat(rows, ignore_index=True)
    table["weight"] /= table.groupby("region")["weight"].transform("sum")
    return table
