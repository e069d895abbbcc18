"""``hydra/sweeper=uamdac``: Hydra's basic sweeper plus the colon range, failure isolation and
one results table per sweep.

The sweeper expands every ``key=start:stop[:step]`` (on the command line or in
``hydra.sweeper.params``) into Hydra's own comma list before the basic sweeper's cartesian
product, so ``multirun.yaml`` keeps what the user typed and every other Hydra sweep syntax
(comma lists, ``range()``, ``choice()``, ``glob()``) works unchanged. A malformed range is one
:class:`~hydra.errors.HydraException` line before any job starts.

Unlike the basic sweeper it does not stop at the first failed job: every job runs, and
:func:`uamdac.sweep.finish` then gathers ``results.parquet`` (failed runs included, as rows
with ``status=failed``), draws the sweep figures and reports the failures.

Why :func:`_defer_ranges` exists: Hydra applies every override that is not a sweep to the
typed primary config *before* it creates any sweeper, so ``corridor.lanes=2:10`` would fail
there as "could not be converted to Integer". Hydra has no hook for new sweep syntax, so this
module wraps the one function that applies overrides: while *this* sweeper is selected and the
run is a multirun, a colon value on a numeric key is left for the sweeper, exactly as Hydra
leaves ``corridor.lanes=2,4`` alone. Every other override, app, sweeper and run mode is
untouched (``horizon.start=05:00`` on a string key stays a clock time).
"""

import functools
import logging
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Any

from hydra._internal.config_loader_impl import ConfigLoaderImpl
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override, ValueType
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf import nodes as omegaconf_nodes
from omegaconf._impl import select_node

from hydra_plugins.uamdac_sweeper import ranges

log = logging.getLogger(__name__)

TARGET = "hydra_plugins.uamdac_sweeper.sweeper.UamdacSweeper"


@dataclass
class FiguresConf:
    """How the sweep figures are drawn (each ``null`` is inferred from the swept keys)."""

    x: str | None = None
    """Horizontal axis (heatmap columns, line x); default: the first swept key."""
    y: str | None = None
    """Heatmap rows and one line per value; default: the second swept key. ``policy`` draws
    one line per policy."""
    metrics: list[str] | None = None
    """Columns of results.parquet drawn; default: served, shortfall, mean_utilization, waste."""
    policy: str | None = None
    """The policy whose rows are drawn; default: dynamic when present."""
    where: dict[str, str] = field(default_factory=dict)
    """Keep only rows whose column equals the value (e.g. ``{mode: flush_enforced}``); the
    ``mode`` shown defaults to the runs' ``evaluate.mode``."""
    extra: list[str] = field(default_factory=list)
    """Further figures drawn from the table, by name (``uamdac.plots.EXTRA_FIGURES``), e.g.
    ``forecast_degradation`` for the forecast sweep."""


@dataclass
class UamdacSweeperConf:
    _target_: str = TARGET
    max_batch_size: int | None = None
    params: dict[str, str] | None = None
    """``key: value`` sweeps declared in a config (a sweep file); the command line adds to
    them and wins on the same key."""
    figures: FiguresConf = field(default_factory=FiguresConf)


ConfigStore.instance().store(
    group="hydra/sweeper", name="uamdac", node=UamdacSweeperConf, provider="uamdac"
)


class KeyKind(Enum):
    INT = "int"
    FLOAT = "float"
    STRING = "string"
    ABSENT = "absent"
    OTHER = "other"


def key_kind(cfg: DictConfig, key: str) -> tuple[KeyKind, str]:
    """What a config key holds (for the range rules) and a word for it in error messages."""
    node = select_node(cfg, key, throw_on_missing=False)
    if node is None:
        return KeyKind.ABSENT, "absent"
    if isinstance(node, omegaconf_nodes.IntegerNode):
        return KeyKind.INT, "int"
    if isinstance(node, omegaconf_nodes.FloatNode):
        return KeyKind.FLOAT, "float"
    if isinstance(node, omegaconf_nodes.StringNode | omegaconf_nodes.PathNode):
        return KeyKind.STRING, "str"
    if isinstance(node, omegaconf_nodes.AnyNode):
        value = node._value()
        if isinstance(value, bool):
            return KeyKind.OTHER, "bool"
        if isinstance(value, int):
            return KeyKind.INT, "int"
        if isinstance(value, float):
            return KeyKind.FLOAT, "float"
        if isinstance(value, str):
            return KeyKind.STRING, "str"
        return KeyKind.OTHER, type(value).__name__
    if isinstance(node, omegaconf_nodes.BooleanNode):
        return KeyKind.OTHER, "bool"
    return KeyKind.OTHER, type(node).__name__.removesuffix("Config").lower() or "node"


def is_range_for(kind: KeyKind, value: Any) -> bool:
    """Whether ``value`` is a colon range the sweeper must expand (or reject) on this key."""
    if not isinstance(value, str):
        return False
    if kind in (KeyKind.INT, KeyKind.FLOAT):
        return ":" in value
    return kind is KeyKind.OTHER and ranges.looks_like_range(value)


def expand_argument(text: str, override: Override, cfg: DictConfig) -> str:
    """``key=start:stop[:step]`` → ``key=v1,v2,...`` (Hydra's comma list); anything else as is.

    Raises a one-line :class:`HydraException` naming the key for a malformed range or a range
    on a key that is not numeric."""
    if override.value_type is not ValueType.ELEMENT or override.is_delete():
        return text
    key = override.key_or_group
    kind, word = key_kind(cfg, key)
    value = override.value()
    if not is_range_for(kind, value):
        return text
    if kind is KeyKind.OTHER:
        raise HydraException(f"{key}: a range needs a numeric key; this one is {word} ({text})")
    try:
        values = ranges.expand(value, integer=kind is KeyKind.INT)
    except ranges.RangeError as exc:
        raise HydraException(f"{key}: {exc}") from None
    left = text.split("=", 1)[0]
    return f"{left}={','.join(ranges.fmt(v) for v in values)}"


def _mode(overrides: list[Override], cfg: DictConfig) -> str:
    for override in reversed(overrides):
        if override.key_or_group == "hydra.mode":
            return str(override.value())
    mode = OmegaConf.select(cfg, "hydra.mode")
    return str(getattr(mode, "name", mode))


def _defer_ranges(apply: Any) -> Any:
    """Wrap ``ConfigLoaderImpl._apply_overrides_to_config`` (see the module docstring)."""

    @functools.wraps(apply)
    def wrapper(overrides: list[Override], cfg: DictConfig) -> None:
        if OmegaConf.select(cfg, "hydra.sweeper._target_") == TARGET and (
            _mode(overrides, cfg) == "MULTIRUN"
        ):
            overrides = [
                o
                for o in overrides
                if o.is_delete() or not is_range_for(key_kind(cfg, o.key_or_group)[0], o.value())
            ]
        apply(overrides, cfg)

    wrapper.uamdac_defers_ranges = True
    return wrapper


if not getattr(ConfigLoaderImpl._apply_overrides_to_config, "uamdac_defers_ranges", False):
    ConfigLoaderImpl._apply_overrides_to_config = staticmethod(
        _defer_ranges(ConfigLoaderImpl._apply_overrides_to_config)
    )


class UamdacSweeper(BasicSweeper):
    """The basic sweeper with colon ranges, all jobs run, and a gathered results table."""

    def __init__(
        self,
        max_batch_size: int | None,
        params: dict[str, str] | None = None,
        figures: dict[str, Any] | None = None,
    ) -> None:
        super().__init__(max_batch_size=max_batch_size, params=params)
        figures = OmegaConf.to_container(figures) if OmegaConf.is_config(figures) else figures
        self.figures = dict(figures or {})

    def expanded_arguments(self, arguments: list[str]) -> list[str]:
        """``hydra.sweeper.params`` then the command line, colon ranges expanded."""
        assert self.hydra_context is not None and self.config is not None
        texts = [*self._parse_config(), *arguments]
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        parsed = parser.parse_overrides(texts)
        return [expand_argument(t, o, self.config) for t, o in zip(texts, parsed, strict=True)]

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        """Compose, before launching, the fewest jobs that between them hold every
        ``key=value`` of the batch (for a 5 × 8 grid: 12 jobs, not 40).

        The basic sweeper composes every job serially here (~0.1 s each, repeated by the job
        itself), which was the largest serial cost of a sweep. A typo'd key, a wrong type or an
        unknown option in any swept value still fails before any job starts; a combination
        that only fails together fails as its own run, recorded in results.parquet."""
        seen: set[str] = set()
        covering = []
        for job in batch:
            if not seen.issuperset(job):
                covering.append(job)
                seen.update(job)
        super().validate_batch_is_legal(covering)

    def sweep(self, arguments: list[str]) -> Any:
        assert self.config is not None and self.launcher is not None
        assert self.hydra_context is not None
        from uamdac import sweep as sweep_module

        texts = self.expanded_arguments(arguments)
        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        overrides = parser.parse_overrides(texts)
        swept = [
            o.key_or_group
            for o in overrides
            if o.is_sweep_override()
            and not o.is_hydra_override()
            and len(list(o.sweep_string_iterator())) > 1
        ]
        self.overrides = self.split_arguments(overrides, self.max_batch_size)
        total = sum(len(batch) for batch in self.overrides)

        sweep_dir = Path(self.config.hydra.sweep.dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        sweep_module.start(sweep_dir, total)

        # The parent can find a job's folder only when it is named by the job number.
        by_number = OmegaConf.to_container(self.config.hydra.sweep)["subdir"] == (
            "${hydra.job.num}"
        )
        returns: list[Any] = []
        initial_job_idx = 0
        with sweep_module.watch(sweep_dir, total):
            while not self.is_done():
                batch = self.get_job_batch()
                self.validate_batch_is_legal(batch)
                todo = (
                    sweep_module.skip_complete(sweep_dir, batch, initial_job_idx)
                    if by_number
                    else list(range(len(batch)))
                )
                for first, last in runs_of(todo):  # each job keeps its own number (folder)
                    jobs = batch[first : last + 1]
                    returns += self.launcher.launch(jobs, initial_job_idx=initial_job_idx + first)
                initial_job_idx += len(batch)
        sweep_module.finish(sweep_dir, total, returns, swept, self.figures)
        return returns


def runs_of(positions: list[int]) -> list[tuple[int, int]]:
    """Maximal runs of consecutive positions as (first, last): [0, 1, 2, 5, 6] → (0, 2), (5, 6)."""
    out: list[tuple[int, int]] = []
    for p in positions:
        if out and out[-1][1] == p - 1:
            out[-1] = (out[-1][0], p)
        else:
            out.append((p, p))
    return out
