"""The one error shape of config validation, the clock rule every clock string follows, and
the bounds on numbers that enter the model."""

from __future__ import annotations

import dataclasses
import math
import re
import zoneinfo
from typing import Any

from uamdac.errors import ConfigError

CLOCK = r"(?P<h>\d{1,2}):(?P<m>\d{2})"
"""A clock time ``HH:MM``: hours 0-24 (one or two digits), two-digit minutes 00-59
(``24:00`` only as an end). The one rule for config clocks (:func:`parse_clock`) and the
clock columns of demand files (:func:`uamdac.demand.files.clock_minutes`)."""

MAX_AIRCRAFT_PER_SLOT = 10**6
"""The largest count of aircraft per slot and direction anywhere in the model (a demand file's
row or slot, a profile's expected level, L·K of a corridor): far above any real corridor, and
small enough that a day's sums stay exact in 64-bit integers and floats."""

MAX_TRIPS = 10**7
"""The largest synthetic day (trips), so that a typo cannot exhaust memory."""

MAX_WEIGHT = 1e6
"""The largest objective weight (C_u, C_s, C_w): weights are relative, and a larger one only
risks overflow and a solver's tolerances."""

SEED_LIMIT = 2**63
"""Seeds are ``0 <= seed < 2**63``: numpy's generators take any non-negative integer, but a
seed is recorded in metrics.parquet as a 64-bit integer column."""


def require(ok: bool, key: str, message: str) -> None:
    """Raise a :class:`ConfigError` ``"<key>: <message>"`` unless ``ok``."""
    if not ok:
        raise ConfigError(f"{key}: {message}")


def require_seed(seed: int, key: str) -> None:
    """A seed inside ``[0, 2**63)`` (:data:`SEED_LIMIT`)."""
    require(0 <= seed < SEED_LIMIT, key, f"a seed must be in [0, 2**63), got {seed}")


def parse_clock(text: str, key: str) -> int:
    """Minutes after midnight of an ``HH:MM`` clock time (:data:`CLOCK`; ``24:00`` allowed as
    an end)."""
    match = re.fullmatch(CLOCK, str(text))
    if match is None:
        raise ConfigError(f"{key}: expected a clock time HH:MM, got {text!r}")
    hours, minutes = int(match["h"]), int(match["m"])
    require(hours <= 24 and minutes < 60, key, f"clock time out of range: {text!r}")
    require(hours * 60 + minutes <= 24 * 60, key, f"clock time after 24:00: {text!r}")
    return hours * 60 + minutes


def require_finite(node: Any, key: str) -> None:
    """Every float anywhere in the config tree under ``node`` is finite: ``inf`` and ``nan``
    pass a type check and every ``>= 0`` range (nan fails them silently elsewhere), so they
    are refused here once, naming the key."""
    if isinstance(node, float):
        require(math.isfinite(node), key, f"must be a finite number, got {node}")
    elif dataclasses.is_dataclass(node) and not isinstance(node, type):
        for f in dataclasses.fields(node):
            require_finite(getattr(node, f.name), f"{key}.{f.name}" if key else f.name)
    elif isinstance(node, list | tuple):
        for n, item in enumerate(node):
            require_finite(item, f"{key}[{n}]")


def require_name(name: str, key: str) -> None:
    """A name shown in one-line messages and tables: not empty, no control characters (file
    names are sanitised separately, :func:`uamdac.files.safe_name`)."""
    text = str(name)
    require(bool(text.strip()), key, "must not be empty")
    require(text.isprintable(), key, f"must not hold control characters, got {text!r}")


def is_time_zone(name: str) -> bool:
    """Whether ``name`` is an IANA time zone (``America/Los_Angeles``, ``UTC``)."""
    try:
        zoneinfo.ZoneInfo(name)
    except (zoneinfo.ZoneInfoNotFoundError, ValueError):
        return False
    return True
