"""The grid of a sweep: every key's values (colon ranges expanded wherever they appear), the
size guard, and the order in which the launched jobs take the runs.

Hydra applies every override that is not a sweep to the typed primary config before any
sweeper exists, so ``corridor.lanes=2:10`` would fail there as "could not be converted to
Integer". Rather than change Hydra, the command line hands a colon value to the sweeper as a
one-value sweep (:func:`defer_range`: ``corridor.lanes=choice(2:10)``); the sweeper, which
holds the typed config, then expands it on a numeric key (:func:`dimension`) and keeps it as
the one string it is on any other key (``horizon.start=05:00`` stays a clock time). The same
expansion covers a range inside a comma list (``corridor.lanes=1:3,7`` → 1, 2, 3, 7) and the
values of a declared sweep's ``hydra.sweeper.params``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import types
import typing
from collections.abc import Iterator, Sequence
from enum import Enum
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from uamdac.config import NOT_DEMAND
from uamdac.errors import ConfigError
from uamdac.sweep import ranges


class GridError(ConfigError):
    """A sweep that cannot start: a malformed range, a grid over the limit, a taken folder."""


class KeyKind(Enum):
    INT = "int"
    FLOAT = "float"
    STRING = "string"
    ABSENT = "absent"
    OTHER = "other"


def _kind_of_value(value: Any) -> tuple[KeyKind, str]:
    if isinstance(value, bool):
        return KeyKind.OTHER, "bool"
    if isinstance(value, int):
        return KeyKind.INT, "int"
    if isinstance(value, float):
        return KeyKind.FLOAT, "float"
    if isinstance(value, str):
        return KeyKind.STRING, "str"
    if OmegaConf.is_list(value) or isinstance(value, list | tuple):
        return KeyKind.OTHER, "list"
    if OmegaConf.is_dict(value) or isinstance(value, dict):
        return KeyKind.OTHER, "dict"
    return KeyKind.OTHER, type(value).__name__


def _kind_of_type(hint: Any) -> tuple[KeyKind, str] | None:
    """The kind a dataclass field's annotation declares (``None`` for ``Any``)."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return _kind_of_type(args[0]) if len(args) == 1 else (KeyKind.OTHER, "union")
    if hint is Any:
        return None
    if hint is bool:
        return KeyKind.OTHER, "bool"
    if hint is int:
        return KeyKind.INT, "int"
    if hint is float:
        return KeyKind.FLOAT, "float"
    if hint in (str, Path):
        return KeyKind.STRING, "str"
    if origin in (list, tuple):
        return KeyKind.OTHER, "list"
    if origin is dict:
        return KeyKind.OTHER, "dict"
    return KeyKind.OTHER, getattr(hint, "__name__", str(hint)).lower()


def key_kind(cfg: DictConfig, key: str) -> tuple[KeyKind, str]:
    """What a config key holds (for the range rules) and a word for it in error messages: the
    type its structured config declares, else the type of its value."""
    parent_key, _, leaf = key.rpartition(".")
    parent = OmegaConf.select(cfg, parent_key, throw_on_missing=False) if parent_key else cfg
    if not isinstance(parent, DictConfig) or leaf not in parent.keys():  # noqa: SIM118 (a ??? value counts)
        return KeyKind.ABSENT, "absent"
    schema = OmegaConf.get_type(parent)
    if dataclasses.is_dataclass(schema):
        hint = typing.get_type_hints(schema).get(leaf)
        kind = _kind_of_type(hint) if hint is not None else None
        if kind is not None:
            return kind
    return _kind_of_value(OmegaConf.select(cfg, key, throw_on_missing=False))


def is_range_for(kind: KeyKind, value: Any) -> bool:
    """Whether ``value`` is a colon range to expand (or reject) on a key of this kind."""
    if not isinstance(value, str):
        return False
    if kind in (KeyKind.INT, KeyKind.FLOAT):
        return ":" in value
    return kind is KeyKind.OTHER and ranges.looks_like_range(value)


def expand_value(key: str, kind: KeyKind, word: str, value: Any) -> list[str] | None:
    """The values of the colon range ``value`` as text, or ``None`` when it is not a range on
    this key. Raises :class:`GridError` naming the key for a malformed range or a range on a key
    that is not numeric."""
    if not is_range_for(kind, value):
        return None
    if kind is KeyKind.OTHER:
        raise GridError(f"{key}: a range needs a numeric key; this one is {word} ({value})")
    try:
        values = ranges.expand(value, integer=kind is KeyKind.INT)
    except ranges.RangeError as exc:
        raise GridError(f"{key}: {exc}") from None
    return [ranges.fmt(v) for v in values]


def dimension(override: Any, cfg: DictConfig) -> list[str]:
    """One override as the ``key=value`` texts it sweeps (one text for a plain value)."""
    name, key = override.key_or_group, override.get_key_element()
    kind, word = key_kind(cfg, name)
    if override.is_sweep_override():
        if not override.is_discrete_sweep():
            raise GridError(
                f"{name}: a {override.value_type.name.lower()} cannot be swept here; use a "
                "comma list, range() or a colon range"
            )
        texts: list[str] = []
        pairs = zip(override.sweep_iterator(), override.sweep_string_iterator(), strict=True)
        for value, text in pairs:
            expanded = expand_value(name, kind, word, value)
            texts += [f"{key}={v}" for v in expanded] if expanded else [f"{key}={text}"]
        return texts
    if override.is_delete():
        return [override.input_line]
    expanded = expand_value(name, kind, word, override.value())
    return [f"{key}={v}" for v in expanded] if expanded else [override.input_line]


@dataclasses.dataclass(frozen=True)
class Grid:
    """The cartesian product of every key's values, walked lazily."""

    keys: tuple[str, ...]
    dims: tuple[tuple[str, ...], ...]

    @property
    def size(self) -> int:
        return math.prod(len(d) for d in self.dims)

    @property
    def swept(self) -> list[str]:
        """The keys with more than one value (Hydra's own keys excluded)."""
        return [k for k, d in zip(self.keys, self.dims, strict=True)
                if len(d) > 1 and not k.startswith("hydra.")]  # fmt: skip

    def points(self) -> Iterator[list[str]]:
        return (list(p) for p in itertools.product(*self.dims))

    def digest(self) -> str:
        """The grid's identity: every key's values in order."""
        return hashlib.sha256(json.dumps(self.dims).encode()).hexdigest()[:16]


def build(overrides: Sequence[Any], cfg: DictConfig, max_runs: int) -> Grid:
    """The grid of ``overrides`` (declared params first, the command line after: a later value
    of the same key wins). Raises :class:`GridError` before anything launches when the grid has
    more than ``max_runs`` runs; its size is counted, never enumerated."""
    dims: dict[str, tuple[str, ...]] = {}
    names: dict[str, str] = {}
    if max_runs < 1:
        raise GridError(f"hydra.sweeper.max_runs: must be >= 1, got {max_runs}")
    for override in overrides:
        # a value given twice (lanes=2,2:3) is one run, not two with the same config
        dims[override.get_key_element()] = tuple(dict.fromkeys(dimension(override, cfg)))
        names[override.get_key_element()] = override.key_or_group
    grid = Grid(tuple(names.values()), tuple(dims.values()))
    if grid.size > max_runs:
        shape = " × ".join(f"{len(d)} {k}" for k, d in zip(grid.keys, grid.dims, strict=True)
                           if len(d) > 1)  # fmt: skip
        raise GridError(
            f"the grid has {grid.size:,} runs ({shape}), more than hydra.sweeper.max_runs="
            f"{max_runs:,}; narrow it, or raise the limit with hydra.sweeper.max_runs=N"
        )
    return grid


def plain(override: Any, groups: Sequence[str]) -> bool:
    """Whether an override only sets one existing config value, so that applying it to a
    composed config (``OmegaConf.update``) is what composing with it would give; group
    choices, additions, deletions, packages and dict values need a real composition."""
    return (
        not override.is_sweep_override()
        and not (override.is_add() or override.is_force_add() or override.is_delete())
        and override.package is None
        and override.key_or_group not in groups
        and not override.key_or_group.startswith("hydra.")
        and not isinstance(override.value(), dict)
    )


def key_of(text: str) -> str:
    """The config key (or group) of a ``key=value`` text, without ``+``/``~`` or ``@package``."""
    return text.split("=", 1)[0].lstrip("+~").split("@", 1)[0]


def demand_group(overrides: Sequence[str]) -> tuple[str, ...]:
    """The overrides of a run that can change its demand (every key outside
    :data:`NOT_DEMAND`): runs with the same tuple share one demand."""
    out = []
    for text in overrides:
        key = key_of(text)
        top = key.split(".", 1)[0]
        if top not in NOT_DEMAND or key == "corridor":
            out.append(text)
    return tuple(out)


Run = tuple[int, list[str]]
"""A run of the grid: its number (its folder ``<sweep>/<number>``) and its overrides."""


def queue(
    runs: Sequence[Run], workers: int, runs_per_job: int | None
) -> tuple[list[Run], list[int]]:
    """The runs in the order the launched jobs take them, runs that share demand next to each
    other, and each job's first run (its index in that order).

    A job runs its share from its first run, then the runs left from the end of the share
    before its own backward (:func:`job_order`), and skips every run another job has taken
    (:func:`uamdac.sweep.job.run_job` claims a run before running it): each job's
    config is composed once and no worker idles while a run is left. ``runs_per_job`` unset
    gives one job per worker; set, one job per that many runs (e.g. to spread a cluster's
    start-ups). A job starts at the start of a demand group when one is within half a share of
    its even start, so a demand is seldom loaded by two jobs."""
    groups: dict[tuple[str, ...], list[Run]] = {}
    for run in runs:
        groups.setdefault(demand_group(run[1]), []).append(run)
    ordered = [run for group in groups.values() for run in group]
    if not ordered:
        return [], []
    share = runs_per_job or math.ceil(len(ordered) / max(1, workers))
    jobs = math.ceil(len(ordered) / share)
    bounds = [0, *itertools.accumulate(len(g) for g in groups.values())][:-1]
    starts: list[int] = []
    for k in range(jobs):
        even = round(k * len(ordered) / jobs)
        near = min(bounds, key=lambda b, e=even: (abs(b - e), b))
        start = near if abs(near - even) <= share / 2 else even
        starts.append(start if not starts or start > starts[-1] else even)
    return ordered, sorted(set(starts))


def job_order(count: int, starts: Sequence[int], start: int) -> list[int]:
    """The queue's indices in the order the job whose first run is ``start`` tries them: its
    own share forward (up to the next job's first run), then every other run backward from the
    one before its own first, wrapping round. A job whose share is done so takes the runs left
    from the end of the share before it, the runs its owner would reach last: the two meet in
    the middle of a demand group both have loaded, and the sweep's last runs are cheap ones (a
    job that went forward instead reached the owner's next run, loaded its demand again and
    was, as often as not, the run the other worker waited for). A ``start`` that is not in
    ``starts``: forward from it, wrapping round."""
    if start not in starts:  # a queue written without its jobs' first runs
        return [*range(start, count), *range(start)]
    end = min([s for s in starts if s > start], default=count)
    return [*range(start, end), *range(start - 1, -1, -1), *range(count - 1, end - 1, -1)]


def defer_range(text: str, parser: Any) -> str:
    """A command-line ``key=a:b[:c]`` of a multirun as the one-value sweep
    ``key=choice(a:b[:c])``, so Hydra leaves it to the sweeper (see the module docstring);
    any other override as it is."""
    if "=" not in text or ":" not in text or text.startswith("-"):
        return text
    try:
        (override,) = parser.parse_overrides([text])
    except Exception:  # Hydra reports its own parse errors when it parses the line itself
        return text
    if (
        override.is_sweep_override()
        or override.is_hydra_override()
        or not isinstance(override.value(), str)
        or not ranges.looks_like_range(override.value())
    ):
        return text
    left, _, value = text.partition("=")
    return f"{left}=choice({value})"


def range_in_single_run(overrides: Sequence[str], key: str | None,
                        error: str = "") -> str | None:  # fmt: skip
    """The error line for a colon range (or a comma list: Hydra's ``error`` says "Ambiguous
    value") given to a single run on ``key`` (the key Hydra could not convert), or ``None``
    when the failure is something else."""
    if error.startswith("Ambiguous value for argument"):
        text = error.split("'", 2)[1] if error.count("'") >= 2 else ""
        if "=" in text:
            return (f"{text}: a comma list sweeps several runs; add -m "
                    f"(python -m uamdac -m {text} ...)")  # fmt: skip
    for text in overrides:
        left, _, value = text.partition("=")
        if key_of(left) == key and ranges.looks_like_range(value):
            return (
                f"{key}={value}: a colon range sweeps several runs; add -m "
                f"(python -m uamdac -m {key}={value} ...)"
            )
    return None
