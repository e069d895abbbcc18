"""``horizon``: the planning day and its slots."""

from __future__ import annotations

from dataclasses import dataclass

from uamdac.config.checks import parse_clock, require


@dataclass
class HorizonConfig:
    """The planning horizon: ``[start, end)`` cut into equal slots (the paper's T and Δt)."""

    start: str = "04:00"
    """Clock time (HH:MM) at which slot 0 begins."""
    end: str = "24:00"
    """Clock time (HH:MM) at which the last slot ends; 24:00 is midnight."""
    slot_minutes: int = 10
    """Duration Δt of one slot in minutes; (end - start) must be a multiple of it."""

    def validate(self, key: str = "horizon") -> None:
        start = parse_clock(self.start, f"{key}.start")
        end = parse_clock(self.end, f"{key}.end")
        require(end > start, f"{key}.end", f"must be after {key}.start={self.start}")
        require(self.slot_minutes >= 1, f"{key}.slot_minutes", "must be >= 1")
        require(
            (end - start) % self.slot_minutes == 0,
            f"{key}.slot_minutes",
            f"{self.slot_minutes} does not divide the {end - start}-minute horizon",
        )
