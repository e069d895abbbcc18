"""Structured configs: one frozen-by-validation dataclass per Hydra config group.

The dataclasses are the single source of every default (YAML under ``conf/`` only composes
them or states deltas). Hydra type-checks overrides against them at start-up, so a typo or a
wrong type fails before any work; :func:`load_config` then converts the composed config into
these objects and :meth:`Config.validate` checks the ranges that a type cannot express, with
a one-line message that starts with the offending key.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from uamdac.errors import ConfigError

POLICY_NAMES = ("dynamic", "fixed_split", "fixed_asymmetric", "greedy")
"""Every policy a run can score, in the order the comparison table prints them."""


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


# --------------------------------------------------------------------------- horizon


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


# --------------------------------------------------------------------------- demand


@dataclass
class PeakConfig:
    """One Gaussian bump of a commute profile."""

    time: str = "08:00"
    """Clock time (HH:MM) of the peak's centre."""
    height: float = 0.0
    """Expected aircraft per slot above the base level at the centre."""
    width_minutes: float = 60.0
    """Standard deviation of the bump in minutes."""


@dataclass
class DirectionProfileConfig:
    """Expected demand of one direction: a base level plus Gaussian peaks."""

    base: float = 2.0
    """Expected aircraft per slot away from any peak."""
    peaks: list[PeakConfig] = field(default_factory=list)


@dataclass
class ProfileDemandConfig:
    """``demand=profile``: a parametric commute day with Poisson noise (one draw per slot).

    ``forward`` is each corridor's a→b direction (for the default CC-SV corridor: SV-bound),
    ``reverse`` its b→a direction. The defaults mimic the paper's case study: an SV-bound
    morning peak near 39 aircraft/slot around 08:00, a longer CC-bound afternoon peak near 50
    around 17:00, light counter-flow.
    """

    source: ClassVar[str] = "profile"
    seed: int = 1
    """Seed of the Poisson draws; corridor k of the set draws from (seed, k)."""
    forward: DirectionProfileConfig = field(
        default_factory=lambda: DirectionProfileConfig(
            base=0.6,
            peaks=[
                PeakConfig(time="07:50", height=33.0, width_minutes=80.0),
                PeakConfig(time="17:20", height=6.0, width_minutes=100.0),
            ],
        )
    )
    reverse: DirectionProfileConfig = field(
        default_factory=lambda: DirectionProfileConfig(
            base=0.6,
            peaks=[
                PeakConfig(time="08:00", height=6.0, width_minutes=60.0),
                PeakConfig(time="16:50", height=41.0, width_minutes=120.0),
            ],
        )
    )

    def validate(self, key: str = "demand") -> None:
        for side in ("forward", "reverse"):
            profile: DirectionProfileConfig = getattr(self, side)
            require(profile.base >= 0, f"{key}.{side}.base", f"must be >= 0, got {profile.base}")
            for n, peak in enumerate(profile.peaks):
                where = f"{key}.{side}.peaks[{n}]"
                parse_clock(peak.time, f"{where}.time")
                require(peak.height >= 0, f"{where}.height", f"must be >= 0, got {peak.height}")
                require(
                    peak.width_minutes > 0,
                    f"{where}.width_minutes",
                    f"must be > 0, got {peak.width_minutes}",
                )


@dataclass
class SeriesDemandConfig:
    """``demand=series``: bring your own airspace demand F (CSV or parquet).

    Columns: ``corridor`` (may be omitted when the corridor set has one corridor),
    ``direction`` (``A->B`` or ``B-bound``), ``slot`` (0-based) or ``time`` (HH:MM, floored
    to its slot), ``aircraft`` (a non-negative integer). Rows of the same slot are summed;
    slots without a row have no demand.
    """

    source: ClassVar[str] = "series"
    path: str = MISSING
    """The demand file (.csv or .parquet), relative to the directory the command runs in."""

    def validate(self, key: str = "demand") -> None:
        require(bool(self.path.strip()), f"{key}.path", "must name a .csv or .parquet file")


# --------------------------------------------------------------------------- corridors


@dataclass
class CorridorSpec:
    """One corridor of the set; unset (null) fields take the ``corridor.*`` value."""

    name: str = "CC-SV"
    a: str = "CC"
    """Endpoint i. The a→b direction is 'forward' (for CC-SV: SV-bound)."""
    b: str = "SV"
    """Endpoint j. The b→a direction is 'reverse' (for CC-SV: CC-bound)."""
    lanes: int | None = None
    capacity: int | None = None
    tau: int | None = None
    y0: list[int] | None = None
    history: list[int] | None = None


@dataclass
class CorridorConfig:
    """The corridor set E and the lane parameters every corridor shares unless overridden."""

    lanes: int = 6
    """L: physical lanes shared by both directions of a corridor."""
    capacity: int = 6
    """K: aircraft one active lane carries per slot."""
    tau: int = 2
    """Flush time in slots: a lane deactivated at slot t is unusable at t, ..., t+tau-1."""
    y0: list[int] = field(default_factory=lambda: [0, 0])
    """Active lanes [a→b, b→a] in the slot before the horizon opens (the paper's y_0)."""
    history: list[int] = field(default_factory=list)
    """Lanes deactivated (both directions summed) in the slots just before the horizon, most
    recent last; only the last tau-1 entries can matter to constraint (2)."""
    corridors: list[CorridorSpec] = field(default_factory=lambda: [CorridorSpec()])

    def resolved(self, n: int, name: str, key: str = "corridor") -> tuple[Any, str]:
        """Corridor ``n``'s value of ``name`` (its own override, else the shared value) and the
        key a user would set it under."""
        own = getattr(self.corridors[n], name)
        if own is None:
            return getattr(self, name), f"{key}.{name}"
        return own, f"{key}.corridors[{n}].{name}"

    def validate(self, slots: int, key: str = "corridor") -> None:
        require(len(self.corridors) >= 1, f"{key}.corridors", "needs at least one corridor")
        names = [spec.name for spec in self.corridors]
        require(len(set(names)) == len(names), f"{key}.corridors", f"duplicate names {names}")
        for n, spec in enumerate(self.corridors):
            require(
                spec.a != spec.b,
                f"{key}.corridors[{n}].b",
                f"endpoints must differ, both are {spec.a!r}",
            )
            lanes, lanes_key = self.resolved(n, "lanes", key)
            require(lanes >= 1, lanes_key, f"must be an integer >= 1, got {lanes}")
            capacity, capacity_key = self.resolved(n, "capacity", key)
            require(capacity >= 1, capacity_key, f"must be an integer >= 1 (K > 0), got {capacity}")
            tau, tau_key = self.resolved(n, "tau", key)
            require(
                0 <= tau < slots, tau_key, f"must be in [0, {slots - 1}] (T={slots}), got {tau}"
            )
            y0, y0_key = self.resolved(n, "y0", key)
            require(len(y0) == 2, y0_key, f"needs two entries [a->b, b->a], got {list(y0)}")
            require(min(y0) >= 0, y0_key, f"lanes must be >= 0, got {list(y0)}")
            require(sum(y0) <= lanes, y0_key, f"{list(y0)} puts more than L={lanes} lanes in use")
            history, history_key = self.resolved(n, "history", key)
            require(
                all(0 <= h <= lanes for h in history),
                history_key,
                f"entries must be in [0, L={lanes}], got {list(history)}",
            )
            flushing = list(history)[max(0, len(history) - tau + 1) :] if tau > 1 else []
            require(
                sum(y0) + sum(flushing) <= lanes,
                history_key,
                f"y0 {list(y0)} plus lanes still flushing {flushing} exceed L={lanes}",
            )


# --------------------------------------------------------------------------- policies


@dataclass
class BlockConfig:
    """One time-of-day block of the fixed asymmetric schedule."""

    start: str = "04:00"
    end: str = "12:00"
    forward: int = 3
    """Lanes a→b (for CC-SV: SV-bound) during the block."""
    reverse: int = 3
    """Lanes b→a (for CC-SV: CC-bound) during the block."""


@dataclass
class FixedAsymmetricConfig:
    """The operator's time-of-day schedule (the paper's Fixed Asymmetric baseline)."""

    blocks: list[BlockConfig] = field(
        default_factory=lambda: [
            BlockConfig(start="04:00", end="12:00", forward=5, reverse=1),
            BlockConfig(start="12:00", end="19:00", forward=1, reverse=5),
            BlockConfig(start="19:00", end="24:00", forward=3, reverse=3),
        ]
    )
    reference_lanes: int | None = 6
    """The lane count the blocks are written for. A corridor with another L gets the blocks
    scaled by L/reference_lanes (largest remainder, never above L), so a sweep over lanes keeps
    the operator's proportions. null: the blocks are absolute lane counts and must fit every
    corridor's L."""

    def validate(self, horizon: HorizonConfig, lanes: list[int], key: str) -> None:
        """Blocks in clock order, back to back, covering the horizon, each within L."""
        require(len(self.blocks) >= 1, f"{key}.blocks", "needs at least one block")
        require(
            self.reference_lanes is None or self.reference_lanes >= 1,
            f"{key}.reference_lanes",
            f"must be >= 1 or null, got {self.reference_lanes}",
        )
        edge = parse_clock(horizon.start, "horizon.start")
        first = parse_clock(self.blocks[0].start, f"{key}.blocks[0].start")
        require(
            first <= edge,
            f"{key}.blocks[0].start",
            f"{self.blocks[0].start} leaves a gap after horizon.start={horizon.start}",
        )
        for n, block in enumerate(self.blocks):
            where = f"{key}.blocks[{n}]"
            start = parse_clock(block.start, f"{where}.start")
            end = parse_clock(block.end, f"{where}.end")
            require(end > start, f"{where}.end", f"{block.end} is not after start {block.start}")
            if n > 0:
                require(
                    start == edge,
                    f"{where}.start",
                    f"{block.start} does not meet the previous block's end "
                    f"{self.blocks[n - 1].end} (a gap or an overlap)",
                )
            edge = end
            require(
                block.forward >= 0 and block.reverse >= 0,
                where,
                f"lane counts must be >= 0, got forward={block.forward} reverse={block.reverse}",
            )
            limit = [self.reference_lanes] if self.reference_lanes is not None else lanes
            for cap in limit:
                require(
                    block.forward + block.reverse <= cap,
                    where,
                    f"forward={block.forward} + reverse={block.reverse} exceeds "
                    + (
                        f"{key}.reference_lanes={cap}"
                        if self.reference_lanes is not None
                        else f"L={cap} of a corridor"
                    ),
                )
        require(
            edge >= parse_clock(horizon.end, "horizon.end"),
            f"{key}.blocks[{len(self.blocks) - 1}].end",
            f"{self.blocks[-1].end} leaves a gap before horizon.end={horizon.end}",
        )


@dataclass
class PolicyConfig:
    """Which policies a run scores, the objective weights (1), and the baselines' settings."""

    names: list[str] = field(default_factory=lambda: list(POLICY_NAMES))
    """Policies scored on the same demand; any of dynamic, fixed_split, fixed_asymmetric,
    greedy."""
    c_u: float = 1.0
    """C_u: weight of unserved demand (shortfall, aircraft)."""
    c_s: float = 0.1
    """C_s: weight of a lane deactivation (switching friction)."""
    c_w: float = 0.01
    """C_w: weight of wasted capacity (aircraft-slots)."""
    fixed_asymmetric: FixedAsymmetricConfig = field(default_factory=FixedAsymmetricConfig)

    def validate(self, key: str = "policy") -> None:
        require(len(self.names) >= 1, f"{key}.names", "needs at least one policy")
        for name in self.names:
            require(
                name in POLICY_NAMES,
                f"{key}.names",
                f"unknown policy {name!r}; choose from {', '.join(POLICY_NAMES)}",
            )
        require(len(set(self.names)) == len(self.names), f"{key}.names", "lists a policy twice")
        for weight in ("c_u", "c_s", "c_w"):
            value = getattr(self, weight)
            require(value >= 0, f"{key}.{weight}", f"weights must be >= 0, got {value}")


# --------------------------------------------------------------------------- solver


@dataclass
class HighsConfig:
    """``solver=highs``: the MILP through Pyomo's HiGHS interface."""

    name: ClassVar[str] = "highs"
    time_limit_seconds: float = 60.0
    """Wall-clock limit per corridor solve; at the limit the incumbent is kept, flagged."""
    mip_rel_gap: float = 0.0
    """Relative MIP gap at which HiGHS stops; 0 asks for a proven optimum."""
    threads: int = 1
    """HiGHS threads per solve (sweeps already run one job per core)."""

    def validate(self, key: str = "solver") -> None:
        require(
            self.time_limit_seconds > 0,
            f"{key}.time_limit_seconds",
            f"must be > 0, got {self.time_limit_seconds}",
        )
        require(
            0 <= self.mip_rel_gap < 1,
            f"{key}.mip_rel_gap",
            f"must be in [0, 1), got {self.mip_rel_gap}",
        )
        require(self.threads >= 1, f"{key}.threads", f"must be >= 1, got {self.threads}")


# --------------------------------------------------------------------------- evaluate


EVALUATION_MODES = ("as_scheduled",)


@dataclass
class EvaluateConfig:
    """The common evaluator (DESIGN §5) and the run's outputs."""

    mode: str = "as_scheduled"
    """as_scheduled: score each schedule as written (the paper's convention)."""
    figures: bool | None = None
    """Write the run's PNG figures (capacity against demand, comparison bars); null: yes for a
    single run, no in a multirun (the sweep figures are the point there)."""

    def validate(self, key: str = "evaluate") -> None:
        require(
            self.mode in EVALUATION_MODES,
            f"{key}.mode",
            f"unknown mode {self.mode!r}; choose from {', '.join(EVALUATION_MODES)}",
        )


# --------------------------------------------------------------------------- root


@dataclass
class Config:
    """The composed configuration of one run."""

    demand: Any = MISSING
    corridor: CorridorConfig = MISSING
    policy: PolicyConfig = MISSING
    solver: Any = MISSING
    evaluate: EvaluateConfig = MISSING
    horizon: HorizonConfig = field(default_factory=HorizonConfig)

    @property
    def slots(self) -> int:
        """T, the number of slots in the horizon."""
        start = parse_clock(self.horizon.start, "horizon.start")
        end = parse_clock(self.horizon.end, "horizon.end")
        return (end - start) // self.horizon.slot_minutes

    def validate(self) -> None:
        """Check every range a type cannot express; raise :class:`ConfigError` on the first."""
        self.horizon.validate()
        self.demand.validate()
        self.corridor.validate(self.slots)
        self.policy.validate()
        if "fixed_asymmetric" in self.policy.names:
            lanes = [
                self.corridor.resolved(n, "lanes")[0] for n in range(len(self.corridor.corridors))
            ]
            self.policy.fixed_asymmetric.validate(
                self.horizon, lanes, key="policy.fixed_asymmetric"
            )
        self.solver.validate()
        self.evaluate.validate()


def load_config(cfg: DictConfig | Config) -> Config:
    """Turn a composed Hydra config into validated :class:`Config` objects."""
    config = cfg if isinstance(cfg, Config) else OmegaConf.to_object(cfg)
    if not isinstance(config, Config):
        raise ConfigError(
            f"config: the primary config must build on 'uamdac_schema'; got {type(config).__name__}"
        )
    config.validate()
    return config


def register_configs() -> None:
    """Store every schema and group option in Hydra's ConfigStore (idempotent)."""
    cs = ConfigStore.instance()
    cs.store(name="uamdac_schema", node=Config)
    cs.store(group="demand", name="profile", node=ProfileDemandConfig)
    cs.store(group="demand", name="series", node=SeriesDemandConfig)
    cs.store(group="corridor", name="cc_sv", node=CorridorConfig)
    cs.store(group="policy", name="default", node=PolicyConfig)
    cs.store(group="solver", name="highs", node=HighsConfig)
    cs.store(group="evaluate", name="default", node=EvaluateConfig)
