"""The colon range ``start:stop[:step]``: an inclusive range of exact decimals.

Without a step, the step is one unit of the finest decimal place written (``0.1:0.8`` steps by
0.1, ``0.10:0.8`` by 0.01, ``2:10`` by 1). Arithmetic is in :class:`decimal.Decimal`, so
``0.1:0.3:0.05`` gives 0.1, 0.15, 0.2, 0.25, 0.3 and never 0.30000000000000004; values are
written back as the shortest decimal text, which Hydra then types by the key (an int key gets
ints, a float key floats). The range is inclusive of ``stop`` when the steps land on it and
stops at the last value below it otherwise (``0:1:0.3`` → 0, 0.3, 0.6, 0.9).
"""

from __future__ import annotations

import re
from decimal import Decimal

NUMBER = re.compile(r"^[+-]?(\d+(\.\d*)?|\.\d+)$")
RANGE_SHAPE = re.compile(r"^[^:,\s]+:[^:,\s]+(:[^:,\s]+)?$")
"""Two or three colon-separated fields: what a user writing a range types (``a:b`` included,
so a malformed range is reported as one rather than passed on as a string)."""
MAX_VALUES = 10_000
"""A guard against a mistyped step turning one key into millions of jobs."""


class RangeError(ValueError):
    """A malformed colon range; the message is one line without the key (the caller adds it)."""


def looks_like_range(text: str) -> bool:
    """Whether ``text`` has the shape of a colon range (two or three fields, no commas)."""
    return bool(RANGE_SHAPE.match(text.strip()))


def _decimal(field: str, text: str) -> Decimal:
    if not NUMBER.match(field):
        raise RangeError(f"{field!r} is not a number in the range {text!r}")
    return Decimal(field)


def _places(field: str) -> int:
    """Decimal places written in ``field`` (``0.10`` has 2, ``3`` has 0)."""
    return len(field.split(".", 1)[1]) if "." in field else 0


def expand(text: str, integer: bool = False) -> list[Decimal]:
    """The values of the range ``text``; ``integer`` requires every value to be whole.

    Raises :class:`RangeError` for the wrong number of fields, a field that is not a number,
    a step of zero or below, a stop below the start, a non-whole value on an integer key, or
    more than :data:`MAX_VALUES` values."""
    fields = text.strip().split(":")
    if len(fields) not in (2, 3):
        raise RangeError(f"a range is start:stop or start:stop:step, got {text!r}")
    start, stop = (_decimal(f, text) for f in fields[:2])
    if len(fields) == 3:
        step = _decimal(fields[2], text)
        if step <= 0:
            raise RangeError(f"the step must be > 0, got {fields[2]} in the range {text!r}")
    else:
        step = Decimal(1).scaleb(-max(_places(fields[0]), _places(fields[1])))
    if stop < start:
        raise RangeError(
            f"stop {fields[1]} is below start {fields[0]} in the range {text!r} "
            "(ranges count upward)"
        )
    count = int((stop - start) // step) + 1
    if count > MAX_VALUES:
        raise RangeError(f"the range {text!r} gives {count} values (more than {MAX_VALUES})")
    values = [start + k * step for k in range(count)]
    if integer:
        bad = next((v for v in values if v != v.to_integral_value()), None)
        if bad is not None:
            raise RangeError(f"the range {text!r} gives {fmt(bad)} on an integer key")
    return values


def fmt(value: Decimal) -> str:
    """The shortest plain decimal text of ``value`` (``0.20`` → ``0.2``, ``1E+1`` → ``10``)."""
    text = format(value.normalize(), "f")
    return "0" if text in ("-0", "+0") else text
