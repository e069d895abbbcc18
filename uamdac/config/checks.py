"""The one error shape of config validation, and the clock parser every group uses."""

from __future__ import annotations

from uamdac.errors import ConfigError


def require(ok: bool, key: str, message: str) -> None:
    """Raise a :class:`ConfigError` ``"<key>: <message>"`` unless ``ok``."""
    if not ok:
        raise ConfigError(f"{key}: {message}")


def parse_clock(text: str, key: str) -> int:
    """Minutes after midnight of an ``HH:MM`` clock time (``24:00`` allowed as an end)."""
    try:
        hours, minutes = (int(part) for part in str(text).split(":"))
    except ValueError:
        raise ConfigError(f"{key}: expected a clock time HH:MM, got {text!r}") from None
    require(0 <= hours <= 24 and 0 <= minutes < 60, key, f"clock time out of range: {text!r}")
    require(hours * 60 + minutes <= 24 * 60, key, f"clock time after 24:00: {text!r}")
    return hours * 60 + minutes
