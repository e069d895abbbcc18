"""``dispatch``: the UAM service between the vertiports (queue and flight model)."""

from __future__ import annotations

from dataclasses import dataclass

from uamdac.config.checks import require


@dataclass
class DispatchConfig:
    """The UAM service between the vertiports: the boarding queue and the flight model.

    Used by the trip-level demand sources (synthetic, replica); profile and series demand
    already are aircraft and ignore it.
    """

    cap: int = 4
    """CAP: seats per aircraft."""
    min_load: int = 3
    """MIN_LOAD: the fewest passengers a partly filled aircraft leaves with."""
    max_wait_slots: int = 1
    """W: a passenger not boarded within W slots after the arrival slot spills to driving."""
    cruise_kmh: float = 240.0
    """Cruise speed of the aircraft (great-circle distance between vertiports)."""
    climb_minutes: float = 3.0
    """Take-off and climb to cruise; also the start of the vertiport-to-corridor offset."""
    descent_minutes: float = 3.0
    """Descent and landing."""
    processing_minutes: float = 20.0
    """Check-in, security and boarding at the origin vertiport."""
    access_kmh: float = 30.0
    """First- and last-mile (ride-hail) speed in great-circle km per hour, road detour and
    pick-up included."""
    spill_counts_wait: bool = False
    """Spilled passengers drive; true adds the minutes they spent at the vertiport before
    giving up (or before their flight was rejected) to their door-to-door time."""

    def validate(self, key: str = "dispatch") -> None:
        require(self.cap >= 1, f"{key}.cap", f"must be an integer >= 1, got {self.cap}")
        require(
            1 <= self.min_load <= self.cap,
            f"{key}.min_load",
            f"must be in [1, cap={self.cap}], got {self.min_load}",
        )
        require(
            self.max_wait_slots >= 0,
            f"{key}.max_wait_slots",
            f"must be >= 0, got {self.max_wait_slots}",
        )
        for name in ("cruise_kmh", "access_kmh"):
            value = getattr(self, name)
            require(value > 0, f"{key}.{name}", f"must be > 0, got {value}")
        for name in ("climb_minutes", "descent_minutes", "processing_minutes"):
            value = getattr(self, name)
            require(value >= 0, f"{key}.{name}", f"must be >= 0, got {value}")
