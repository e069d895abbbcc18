"""The Bay Area UAM network of the paper's case study: two vertiport clusters, 10 in Contra
Costa (CC) and 8 in Silicon Valley (SV), joined by the CC-SV corridor.

Vertiports sit at real town centres. The paper does not say where the corridor's ends are;
here each end is its cluster's centroid (the mean of the cluster's vertiport coordinates), and
a flight's vertiport-to-corridor offset is flown from its origin vertiport to that point.
The synthetic weekday also needs census-tract-like zones around each vertiport; their layout
is fixed (its own seed), so changing ``demand.seed`` redraws the day's trips, not the map.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

EARTH_RADIUS_KM = 6371.0088
REGIONS = ("CC", "SV")
"""Region codes; a trip-level corridor joins these two (its a and b)."""
ANY = "*"
"""Region code that lets a point use any vertiport (``nearest_vertiport``)."""
COUNTY_FIPS = {"CC": "06013", "SV": "06085"}
"""State + county FIPS of each region (Contra Costa; Santa Clara), as the synthetic zones use."""


@dataclass(frozen=True)
class Vertiport:
    name: str
    region: str
    lat: float
    lng: float
    weight: float
    """Relative size of its catchment: resident workers in CC, jobs in SV (synthetic day)."""
    radius_km: float
    """Radius of the disc its synthetic zones are scattered over."""


VERTIPORTS: tuple[Vertiport, ...] = (
    Vertiport("Concord", "CC", 37.9780, -122.0311, 1.4, 5.0),
    Vertiport("Walnut Creek", "CC", 37.9101, -122.0652, 1.0, 4.0),
    Vertiport("Antioch", "CC", 38.0049, -121.8058, 1.3, 5.5),
    Vertiport("Pittsburg", "CC", 38.0280, -121.8847, 0.8, 4.5),
    Vertiport("Brentwood", "CC", 37.9319, -121.6958, 0.9, 6.0),
    Vertiport("San Ramon", "CC", 37.7799, -121.9780, 1.1, 4.5),
    Vertiport("Danville", "CC", 37.8216, -121.9999, 0.6, 4.0),
    Vertiport("Martinez", "CC", 38.0194, -122.1341, 0.4, 4.0),
    Vertiport("Pleasant Hill", "CC", 37.9480, -122.0608, 0.5, 3.0),
    Vertiport("Pinole", "CC", 38.0044, -122.2989, 0.25, 4.0),
    Vertiport("Downtown San Jose", "SV", 37.3337, -121.8907, 1.3, 4.0),
    Vertiport("North San Jose", "SV", 37.4030, -121.9380, 1.3, 3.5),
    Vertiport("Santa Clara", "SV", 37.3541, -121.9552, 1.1, 3.5),
    Vertiport("Sunnyvale", "SV", 37.3688, -122.0363, 1.0, 3.5),
    Vertiport("Mountain View", "SV", 37.3861, -122.0839, 1.0, 3.5),
    Vertiport("Palo Alto", "SV", 37.4419, -122.1430, 0.8, 3.5),
    Vertiport("Cupertino", "SV", 37.3230, -122.0322, 0.5, 3.0),
    Vertiport("Milpitas", "SV", 37.4323, -121.8996, 0.4, 3.0),
)

VERTIPORT_NAMES = np.array([v.name for v in VERTIPORTS])
VERTIPORT_REGION = np.array([v.region for v in VERTIPORTS])
VERTIPORT_LAT = np.array([v.lat for v in VERTIPORTS])
VERTIPORT_LNG = np.array([v.lng for v in VERTIPORTS])

ZONES_PER_VERTIPORT = 15
ZONE_LAYOUT_SEED = 20250417
"""Seed of the fixed zone layout (the paper's representative Thursday, 17 April 2025)."""


def haversine_km(lat1, lng1, lat2, lng2) -> np.ndarray:
    """Great-circle distance in km between points given in decimal degrees (broadcasting)."""
    p1, p2 = np.radians(lat1), np.radians(lat2)
    dp, dl = p2 - p1, np.radians(np.asarray(lng2) - np.asarray(lng1))
    h = np.sin(dp / 2) ** 2 + np.cos(p1) * np.cos(p2) * np.sin(dl / 2) ** 2
    return 2 * EARTH_RADIUS_KM * np.arcsin(np.sqrt(np.clip(h, 0.0, 1.0)))


def endpoint(region: str) -> tuple[float, float]:
    """The corridor's end in ``region``: the centroid of its vertiport cluster."""
    mine = region == VERTIPORT_REGION
    return float(VERTIPORT_LAT[mine].mean()), float(VERTIPORT_LNG[mine].mean())


def offset_km() -> np.ndarray:
    """Each vertiport's great-circle distance to its cluster's corridor end."""
    ends = np.array([endpoint(r) for r in VERTIPORT_REGION])
    return haversine_km(VERTIPORT_LAT, VERTIPORT_LNG, ends[:, 0], ends[:, 1])


def nearest_vertiport(
    lat: np.ndarray, lng: np.ndarray, region: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """For each point, the index (into :data:`VERTIPORTS`) of the nearest vertiport and its
    great-circle distance in km. With ``region`` (one code per point) only that region's
    vertiports count; a point whose region is not a known code gets index -1 and NaN.

    Trip ends sit on block-group centroids, so each distinct (lat, lng, region) is computed
    once: a day of trips has thousands of distinct ends, not millions."""
    lat, lng = np.asarray(lat, float), np.asarray(lng, float)
    codes = np.full(lat.size, ANY, object) if region is None else np.asarray(region, object)
    points = pd.DataFrame({"lat": lat, "lng": lng, "region": codes})
    distinct = points.groupby(list(points), dropna=False, sort=False).ngroup().to_numpy()
    first = np.unique(distinct, return_index=True)[1]
    km = haversine_km(lat[first, None], lng[first, None], VERTIPORT_LAT, VERTIPORT_LNG)
    mine = codes[first, None]
    km = np.where(((mine == ANY) | (mine == VERTIPORT_REGION)) & ~np.isnan(km), km, np.inf)
    index = km.argmin(axis=1)
    distance = km[np.arange(first.size), index]
    missing = ~np.isfinite(distance)
    return np.where(missing, -1, index)[distinct], np.where(missing, np.nan, distance)[distinct]


def zones() -> pd.DataFrame:
    """The synthetic day's zones: ``ZONES_PER_VERTIPORT`` census-tract-like block groups
    scattered uniformly over a disc around each vertiport, with log-normal weights scaled by
    the vertiport's catchment weight. Columns: bgrp (12-digit FIPS), lat, lng, region, weight
    (sums to 1 within a region)."""
    rng = np.random.default_rng(ZONE_LAYOUT_SEED)
    rows = []
    for v, port in enumerate(VERTIPORTS):
        n = ZONES_PER_VERTIPORT
        km = port.radius_km * np.sqrt(rng.uniform(0.02, 1.0, n))
        bearing = rng.uniform(0.0, 2 * np.pi, n)
        lat = port.lat + km * np.cos(bearing) / 111.2
        lng = port.lng + km * np.sin(bearing) / (111.2 * np.cos(np.radians(port.lat)))
        tract = (3000 if port.region == "CC" else 5000) + 20 * v + np.arange(n)
        rows.append(
            pd.DataFrame(
                {
                    "bgrp": [f"{COUNTY_FIPS[port.region]}{t:04d}001" for t in tract],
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
