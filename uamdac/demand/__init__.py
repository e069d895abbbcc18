"""Demand sources: each turns its config into the airspace demand F[e, d, t] of a run.

A source returns an :class:`AirspaceDemand`: one ``(2, T)`` integer array per corridor
(row 0 a→b, row 1 b→a) plus any tables of its own that the run should write.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from uamdac.config import Config
from uamdac.corridors import Corridor, Horizon
from uamdac.errors import ConfigError


@dataclass(frozen=True)
class AirspaceDemand:
    """F per corridor (aircraft entering the corridor per slot and direction)."""

    F: dict[str, np.ndarray]
    source: str
    tables: dict[str, pd.DataFrame] = field(default_factory=dict)
    """Extra tidy tables a source wants written beside demand.parquet (name -> frame)."""

    def frame(self, corridors: tuple[Corridor, ...], horizon: Horizon) -> pd.DataFrame:
        """The tidy ``demand.parquet`` table: corridor, direction, slot, time, aircraft."""
        parts = []
        slots = np.arange(horizon.slots)
        for corridor in corridors:
            for d, label in enumerate(corridor.directions):
                parts.append(
                    pd.DataFrame(
                        {
                            "corridor": corridor.name,
                            "direction": label,
                            "slot": slots,
                            "time": horizon.clock(slots),
                            "aircraft": self.F[corridor.name][d],
                        }
                    )
                )
        return pd.concat(parts, ignore_index=True)


def load_demand(
    config: Config, horizon: Horizon, corridors: tuple[Corridor, ...]
) -> AirspaceDemand:
    """Dispatch on the ``demand`` group's option."""
    from uamdac.demand import profile, series

    sources = {"profile": profile.generate, "series": series.load}
    source = type(config.demand).source
    if source not in sources:
        raise ConfigError(f"demand: unknown source {source!r}; choose from {', '.join(sources)}")
    return sources[source](config.demand, horizon, corridors)
