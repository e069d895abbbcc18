"""The run's fixed geometry: the horizon's slots and the corridor set E, built from the
network's corridors.csv (:mod:`uamdac.network`).

Every stage receives these small frozen objects instead of the raw config. Directions are
indexed 0 (a→b, the paper's i→j) and 1 (b→a, j→i) in every array of shape ``(2, T)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from uamdac.config import Config, HorizonConfig, parse_clock
from uamdac.config.corridor import LANE_KEYS, check_lanes
from uamdac.errors import ConfigError
from uamdac.network import Network, haversine_km, load_network


@dataclass(frozen=True)
class Horizon:
    """T slots of ``slot_minutes`` starting at ``start_minute`` after midnight."""

    start_minute: int
    slot_minutes: int
    slots: int

    @classmethod
    def from_config(cls, horizon: HorizonConfig) -> Horizon:
        start = parse_clock(horizon.start, "horizon.start")
        end = parse_clock(horizon.end, "horizon.end")
        return cls(start, horizon.slot_minutes, (end - start) // horizon.slot_minutes)

    @property
    def end_minute(self) -> int:
        return self.start_minute + self.slots * self.slot_minutes

    def clock(self, slot: np.ndarray | int) -> np.ndarray:
        """``HH:MM`` at which each slot begins."""
        minutes = self.start_minute + np.asarray(slot) * self.slot_minutes
        return np.char.add(
            np.char.zfill((minutes // 60).astype(str), 2),
            np.char.add(":", np.char.zfill((minutes % 60).astype(str), 2)),
        )

    def hours(self, slot: np.ndarray | int) -> np.ndarray:
        """Clock time in decimal hours at which each slot begins (for plotting)."""
        return (self.start_minute + np.asarray(slot) * self.slot_minutes) / 60.0

    def slot_of_minute(self, minute: np.ndarray) -> np.ndarray:
        """The slot that contains each minute after midnight (may fall outside [0, T))."""
        return np.floor_divide(np.asarray(minute) - self.start_minute, self.slot_minutes)


@dataclass(frozen=True)
class Corridor:
    """One bi-directional corridor with its lane parameters (the paper's L, K, τ, y_0, v_k≤0)."""

    name: str
    a: str
    b: str
    lanes: int
    capacity: int
    tau: int
    transit_slots: int = 1
    """δ_e: slots from a flight's entry at one end of the corridor to its arrival at the other
    (where it counts against the destination region's terminal capacity).
    From corridors.csv, else ceil(great-circle km between the two regions' vertiport centroids
    / ``dispatch.cruise_kmh`` in slots), at least 1 (:func:`build_corridors`)."""
    y0: tuple[int, int] = (0, 0)
    history: tuple[int, ...] = ()

    @property
    def directions(self) -> tuple[str, str]:
        """Direction labels, index 0 = a→b and 1 = b→a, e.g. ``("CC->SV", "SV->CC")``."""
        return (f"{self.a}->{self.b}", f"{self.b}->{self.a}")

    def flushing_history(self) -> np.ndarray:
        """Lanes deactivated in each of the tau-1 slots before the horizon (oldest first), the
        only history constraint (2) can see; zero-padded when the given history is shorter."""
        width = max(self.tau - 1, 0)
        recent = np.asarray(self.history[max(0, len(self.history) - width) :] if width else (), int)
        return np.concatenate([np.zeros(width - recent.size, int), recent])


def transit_slots(network: Network, a: str, b: str, cruise_kmh: float, slot_minutes: int) -> int:
    """The default δ_e: the flight between the two regions' vertiport centroids (the corridor's
    ends) at cruise speed, in whole slots rounded up, at least 1."""
    (lat_a, lon_a), (lat_b, lon_b) = network.centroid(a), network.centroid(b)
    minutes = 60.0 * float(haversine_km(lat_a, lon_a, lat_b, lon_b)) / cruise_kmh
    return max(1, math.ceil(minutes / slot_minutes - 1e-9))


def build_corridors(config: Config) -> tuple[Corridor, ...]:
    """The corridor set E: one corridor per row of the network's corridors.csv, each lane
    parameter taken from ``corridor.corridors`` (an override by name), else the table's cell,
    else the shared ``corridor.*`` value; every resolved value is checked, the error naming
    where it came from."""
    network = load_network(config.network)
    shared = config.corridor
    overrides = {spec.name: (n, spec) for n, spec in enumerate(shared.corridors)}
    names = [link.corridor for link in network.corridors]
    for name, (n, _) in overrides.items():
        if name not in names:
            raise ConfigError(
                f"corridor.corridors[{n}].name: no corridor {name!r} in network "
                f"{network.name} ({', '.join(names)})"
            )
    table = network.folder / "corridors.csv"
    slot_minutes = config.horizon.slot_minutes
    out = []
    for row, link in enumerate(network.corridors, 1):
        n, spec = overrides.get(link.corridor, (None, None))
        values = {}
        for key in LANE_KEYS:
            own = getattr(spec, key) if spec is not None else None
            cell = getattr(link, key, None)
            if own is not None:
                values[key] = (own, f"corridor.corridors[{n}].{key}")
            elif cell is not None:
                values[key] = (cell, f"{table} row {row}: {key}")
            else:
                values[key] = (getattr(shared, key), f"corridor.{key}")
        check_lanes(values, config.slots)
        transit = link.transit_slots
        where = f"{table} row {row}: transit_slots"
        if transit is None:
            transit = transit_slots(
                network, link.a, link.b, config.dispatch.cruise_kmh, slot_minutes
            )
            where = (
                f"{table} row {row} (corridor {link.corridor}): the transit at dispatch.cruise_kmh"
            )
        if transit >= config.slots:  # a flight would never arrive inside the horizon
            raise ConfigError(f"{where} is {transit} slots, must be below the horizon's "
                              f"{config.slots} slots")  # fmt: skip
        out.append(
            Corridor(
                name=link.corridor,
                a=link.a,
                b=link.b,
                lanes=int(values["lanes"][0]),
                capacity=int(values["capacity"][0]),
                tau=int(values["tau"][0]),
                transit_slots=int(transit),
                y0=tuple(int(x) for x in values["y0"][0]),
                history=tuple(int(x) for x in values["history"][0]),
            )
        )
    return tuple(out)


def setup(config: Config) -> tuple[Horizon, tuple[Corridor, ...]]:
    """The horizon and the corridor set of a validated config."""
    return Horizon.from_config(config.horizon), build_corridors(config)
