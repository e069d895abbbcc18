"""The run's fixed geometry: the horizon's slots and the corridor set E.

Every stage receives these small frozen objects instead of the raw config. Directions are
indexed 0 (a→b, the paper's i→j) and 1 (b→a, j→i) in every array of shape ``(2, T)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uamdac.config import Config, CorridorConfig, HorizonConfig, parse_clock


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
    end, where it counts against the destination region's terminal capacity."""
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


def build_corridors(corridor: CorridorConfig) -> tuple[Corridor, ...]:
    """The corridor set E with every per-corridor override applied."""
    out = []
    for n, spec in enumerate(corridor.corridors):
        value = {name: corridor.resolved(n, name)[0] for name in ("lanes", "capacity", "tau")}
        out.append(
            Corridor(
                name=spec.name,
                a=spec.a,
                b=spec.b,
                y0=tuple(int(x) for x in corridor.resolved(n, "y0")[0]),
                history=tuple(int(x) for x in corridor.resolved(n, "history")[0]),
                **value,
            )
        )
    return tuple(out)


def setup(config: Config) -> tuple[Horizon, tuple[Corridor, ...]]:
    """The horizon and the corridor set of a validated config."""
    return Horizon.from_config(config.horizon), build_corridors(config.corridor)
