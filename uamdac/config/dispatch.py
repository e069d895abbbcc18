"""``dispatch``: the UAM service between the vertiports (queue and flight model)."""

from __future__ import annotations

from dataclasses import dataclass

from uamdac.config.checks import require

DISPATCH_RULES = ("min_load", "full_only")
"""The two readings of the paper's dispatch rule (``dispatch.rule``)."""


@dataclass
class DispatchConfig:
    """The UAM service between the vertiports: the boarding queue and the flight model.

    Used by the trip-level demand sources (synthetic, replica); profile and series demand
    already are aircraft and ignore it.
    """

    rule: str = "min_load"
    """How a queue dispatches (the paper states both readings): ``min_load`` sends every full
    aircraft plus one partly filled aircraft when MIN_LOAD or more passengers remain ("at
    least 75 % full"); ``full_only`` sends full aircraft only, the rest wait ("as many
    fully-loaded aircraft as the queue allows", which its own 9,128 passengers on ≈2,282
    aircraft, 4.00 each, imply). ``min_load`` is the default: it reproduces more of the
    paper's numbers on the calibrated synthetic day (see the calibration page)."""
    cap: int = 4
    """CAP: seats per aircraft."""
    min_load: int = 3
    """MIN_LOAD: the fewest passengers a partly filled aircraft leaves with (rule=min_load)."""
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

    @property
    def boarding_min_load(self) -> int:
        """The partly-filled threshold the queue applies: ``min_load``, or ``cap`` under
        ``full_only`` (a remainder is always below CAP, so only full aircraft leave)."""
        return self.cap if self.rule == "full_only" else self.min_load

    def validate(self, key: str = "dispatch") -> None:
        require(
            self.rule in DISPATCH_RULES,
            f"{key}.rule",
            f"must be one of {', '.join(DISPATCH_RULES)}, got {self.rule!r}",
        )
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
