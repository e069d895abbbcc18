"""Capture (DESIGN §2, the paper's capture-rate filter): UAM door-to-door time, the advantage
over driving, and the top-p_c selection."""

from __future__ import annotations

import numpy as np

from uamdac.config import DispatchConfig


def uam_minutes(
    first_km: np.ndarray, flight_km: np.ndarray, last_km: np.ndarray, dispatch: DispatchConfig
) -> dict[str, np.ndarray]:
    """The legs of a UAM door-to-door trip in minutes: first mile (great-circle km to the
    origin vertiport at ``access_kmh``), processing, flight (climb + great-circle km between
    the vertiports at ``cruise_kmh`` + descent, the simplified flight mechanics the paper
    cites) and last mile; ``uam`` is their sum."""
    first = 60.0 * np.asarray(first_km) / dispatch.access_kmh
    flight = (
        dispatch.climb_minutes
        + 60.0 * np.asarray(flight_km) / dispatch.cruise_kmh
        + dispatch.descent_minutes
    )
    last = 60.0 * np.asarray(last_km) / dispatch.access_kmh
    return {
        "first_mile": first,
        "flight": flight,
        "last_mile": last,
        "uam": first + dispatch.processing_minutes + flight + last,
    }


def select(advantage: np.ndarray, pc: float) -> tuple[np.ndarray, np.ndarray]:
    """The capture-rate filter: keep the top ``round(pc * N)`` of the N addressable trips
    ranked by advantage (drive minus UAM minutes, largest first), and never one whose
    advantage is <= 0, so fewer are captured when fewer than that many gain anything.

    Ties go to the earlier trip in the given order (callers pass trips sorted by start time,
    so an equal advantage favours the earlier departure). Returns (captured mask, 1-based
    rank)."""
    advantage = np.asarray(advantage, float)
    n = advantage.size
    order = np.argsort(-advantage, kind="stable")  # ties: the earlier trip first
    rank = np.empty(n, np.int64)
    rank[order] = np.arange(1, n + 1)
    target = int(np.floor(pc * n + 0.5))
    return (rank <= target) & (advantage > 0), rank
