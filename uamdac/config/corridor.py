"""``corridor``: the corridor set E and the lane parameters its corridors share."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from uamdac.config.checks import MAX_AIRCRAFT_PER_SLOT, require, require_name


@dataclass
class CorridorSpec:
    """One corridor of the set; unset (null) fields take the ``corridor.*`` value."""

    name: str = "CC-SV"
    a: str = "CC"
    """Endpoint i. The a→b direction is 'forward' (for CC-SV: SV-bound)."""
    b: str = "SV"
    """Endpoint j. The b→a direction is 'reverse' (for CC-SV: CC-bound)."""
    lanes: int | None = None
    capacity: int | None = None
    tau: int | None = None
    y0: list[int] | None = None
    history: list[int] | None = None


@dataclass
class CorridorConfig:
    """The corridor set E and the lane parameters every corridor shares unless overridden."""

    lanes: int = 6
    """L: physical lanes shared by both directions of a corridor."""
    capacity: int = 6
    """K: aircraft one active lane carries per slot."""
    tau: int = 2
    """Flush time in slots: a lane deactivated at slot t is unusable at t, ..., t+tau-1."""
    y0: list[int] = field(default_factory=lambda: [0, 0])
    """Active lanes [a→b, b→a] in the slot before the horizon opens (the paper's y_0)."""
    history: list[int] = field(default_factory=list)
    """Lanes deactivated (both directions summed) in the slots just before the horizon, most
    recent last; only the last tau-1 entries can matter to constraint (2)."""
    corridors: list[CorridorSpec] = field(default_factory=lambda: [CorridorSpec()])

    def resolved(self, n: int, name: str, key: str = "corridor") -> tuple[Any, str]:
        """Corridor ``n``'s value of ``name`` (its own override, else the shared value) and the
        key a user would set it under."""
        own = getattr(self.corridors[n], name)
        if own is None:
            return getattr(self, name), f"{key}.{name}"
        return own, f"{key}.corridors[{n}].{name}"

    def validate(self, slots: int, key: str = "corridor") -> None:
        require(len(self.corridors) >= 1, f"{key}.corridors", "needs at least one corridor")
        names = [spec.name for spec in self.corridors]
        require(len(set(names)) == len(names), f"{key}.corridors", f"duplicate names {names}")
        for n, spec in enumerate(self.corridors):
            for part in ("name", "a", "b"):
                require_name(getattr(spec, part), f"{key}.corridors[{n}].{part}")
            require(
                spec.a != spec.b,
                f"{key}.corridors[{n}].b",
                f"endpoints must differ, both are {spec.a!r}",
            )
            lanes, lanes_key = self.resolved(n, "lanes", key)
            require(lanes >= 1, lanes_key, f"must be an integer >= 1, got {lanes}")
            capacity, capacity_key = self.resolved(n, "capacity", key)
            require(capacity >= 1, capacity_key, f"must be an integer >= 1 (K > 0), got {capacity}")
            require(
                lanes * capacity <= MAX_AIRCRAFT_PER_SLOT,
                lanes_key,
                f"L={lanes} lanes of K={capacity} carry more than {MAX_AIRCRAFT_PER_SLOT} "
                "aircraft per slot (the model's bound)",
            )
            tau, tau_key = self.resolved(n, "tau", key)
            require(
                0 <= tau < slots, tau_key, f"must be in [0, {slots - 1}] (T={slots}), got {tau}"
            )
            y0, y0_key = self.resolved(n, "y0", key)
            require(len(y0) == 2, y0_key, f"needs two entries [a->b, b->a], got {list(y0)}")
            require(min(y0) >= 0, y0_key, f"lanes must be >= 0, got {list(y0)}")
            require(sum(y0) <= lanes, y0_key, f"{list(y0)} puts more than L={lanes} lanes in use")
            history, history_key = self.resolved(n, "history", key)
            require(
                all(0 <= h <= lanes for h in history),
                history_key,
                f"entries must be in [0, L={lanes}], got {list(history)}",
            )
            flushing = list(history)[max(0, len(history) - tau + 1) :] if tau > 1 else []
            require(
                sum(y0) + sum(flushing) <= lanes,
                history_key,
                f"y0 {list(y0)} plus lanes still flushing {flushing} exceed L={lanes}",
            )
