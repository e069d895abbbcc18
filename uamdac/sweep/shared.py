"""Demand shared by the runs of a job that have the same demand keys.

The queue puts runs differing only in corridor, policy, solver or evaluation settings next
to each other (:func:`uamdac.sweep.grid.queue`), so a job takes them in turn; the job loads their
demand once and hands it to each run. The key is computed from the run's typed config, so the
grouping is an optimisation and never decides what a run gets.
"""

from __future__ import annotations

import dataclasses
from collections import OrderedDict
from collections.abc import Sequence
from typing import Any

from uamdac.sweep.grid import NOT_DEMAND


def demand_key(config: Any, corridors: Sequence[Any]) -> str:
    """Everything a run's demand depends on: every config group except :data:`NOT_DEMAND` (so
    a config group added later is part of the key without naming it here), and the corridors'
    names and endpoints (never their lanes, capacity or flush time)."""
    key = {
        f.name: getattr(config, f.name)
        for f in dataclasses.fields(config)
        if f.name not in NOT_DEMAND
    }
    key["corridors"] = [(c.name, c.a, c.b) for c in corridors]
    return repr(key)


class SharedDemand:
    """``load_demand`` memoised in memory on :func:`demand_key` (the last ``keep`` demands)."""

    def __init__(self, keep: int = 2) -> None:
        self.keep = keep
        self.demands: OrderedDict[str, Any] = OrderedDict()
        self.loaded = 0

    def __call__(self, config: Any, horizon: Any, corridors: Sequence[Any]) -> tuple[Any, bool]:
        """The run's demand and whether it was shared (loaded by an earlier run)."""
        from uamdac.demand import load_demand

        key = demand_key(config, corridors)
        if key in self.demands:
            self.demands.move_to_end(key)
            return self.demands[key], True
        demand = load_demand(config, horizon, corridors)
        self.loaded += 1
        self.demands[key] = demand
        while len(self.demands) > self.keep:
            self.demands.popitem(last=False)
        return demand, False
