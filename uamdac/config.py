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

POLICY_NAMES = ("dynamic", "fixed_split", "fixed_asymmetric", "greedy", "rolling")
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


ASSIGN_RULES = ("county", "radius")
"""How trip ends are put in a region (``demand.assign``)."""


@dataclass
class TripDemandConfig:
    """What the trip-level sources (``synthetic``, ``replica``) share: the market capture rate
    and how trip ends are assigned to the two vertiport regions (CC, SV) of the network."""

    pc: float = 0.3
    """p_c: the fraction of addressable trips captured by UAM, taken as the top p_c by
    travel-time advantage (never a trip with advantage <= 0)."""
    assign: str = "county"
    """How a trip end is put in a region: ``county`` (its block group's 5-digit state+county
    FIPS prefix is in cc_counties or sv_counties) or ``radius`` (its nearest vertiport is
    within radius_km). Either way it then uses the nearest vertiport of that region."""
    cc_counties: list[str] = field(default_factory=lambda: ["06013"])
    """County FIPS prefixes (state + county, 5 digits) of the Contra Costa region."""
    sv_counties: list[str] = field(default_factory=lambda: ["06085"])
    """County FIPS prefixes (state + county, 5 digits) of the Silicon Valley region."""
    radius_km: float = 10.0
    """With assign=radius: the great-circle distance within which a trip end belongs to the
    region of its nearest vertiport."""

    def validate(self, key: str = "demand") -> None:
        require(0 < self.pc <= 1, f"{key}.pc", f"must be in (0, 1], got {self.pc}")
        require(
            self.assign in ASSIGN_RULES,
            f"{key}.assign",
            f"unknown rule {self.assign!r}; choose from {', '.join(ASSIGN_RULES)}",
        )
        for side in ("cc_counties", "sv_counties"):
            prefixes = getattr(self, side)
            require(len(prefixes) >= 1, f"{key}.{side}", "needs at least one county prefix")
            for prefix in prefixes:
                require(
                    len(str(prefix)) == 5 and str(prefix).isdigit(),
                    f"{key}.{side}",
                    f"a county prefix is 5 digits (state + county FIPS), got {prefix!r}",
                )
        overlap = set(self.cc_counties) & set(self.sv_counties)
        require(not overlap, f"{key}.sv_counties", f"{sorted(overlap)} is also in cc_counties")
        require(self.radius_km > 0, f"{key}.radius_km", f"must be > 0, got {self.radius_km}")


@dataclass
class SyntheticDemandConfig(TripDemandConfig):
    """``demand=synthetic``: a seeded weekday of disaggregate trips between Contra Costa and
    Silicon Valley, with the columns of a Replica trip table (the embedded default).

    Commuters make a morning trip to work and an afternoon return; reverse commuters do the
    same the other way; other trips are spread thinly over the day. Drive times are a fixed
    part plus free-flow road time, times a congestion factor that peaks with each direction's
    commute and a trip-to-trip spread. The defaults are calibrated to the paper's case study
    at p_c = 0.3, L = 6 (README).
    """

    source: ClassVar[str] = "synthetic"
    seed: int = 1
    """Seed of the day's trips (the vertiport and zone layout is fixed)."""
    commuters: int = 6000
    """People living in CC and working in SV (two trips each)."""
    reverse_commuters: int = 1200
    """People living in SV and working in CC (two trips each)."""
    other_trips: int = 28500
    """One-way non-commute trips between the regions (business, school, personal), either
    direction, through the day."""
    detour_factor: float = 1.3
    """Road kilometres per great-circle kilometre."""
    free_flow_kmh: float = 115.0
    """Driving speed over road kilometres with no congestion (the distance-proportional part
    of a drive)."""
    drive_fixed_minutes: float = 19.0
    """Minutes of every drive that do not grow with distance (local streets to and from the
    freeway at both ends, parking), before congestion and spread."""
    am_delay: float = 0.19
    """Extra drive time, as a fraction of free-flow time, at the peak of the SV-bound
    morning commute."""
    pm_delay: float = 0.29
    """Extra drive time, as a fraction of free-flow time, at the peak of the CC-bound
    afternoon return."""
    drive_spread: float = 0.22
    """Standard deviation of the log-normal factor that spreads drive times from trip to
    trip."""

    def validate(self, key: str = "demand") -> None:
        super().validate(key)
        for name in ("commuters", "reverse_commuters", "other_trips"):
            value = getattr(self, name)
            require(value >= 0, f"{key}.{name}", f"must be >= 0, got {value}")
        require(
            self.commuters + self.reverse_commuters + self.other_trips > 0,
            f"{key}.commuters",
            "the day needs at least one trip",
        )
        require(
            self.detour_factor >= 1,
            f"{key}.detour_factor",
            f"must be >= 1 (road distance is at least the great circle), got {self.detour_factor}",
        )
        require(
            self.free_flow_kmh > 0, f"{key}.free_flow_kmh", f"must be > 0, got {self.free_flow_kmh}"
        )
        for name in ("drive_fixed_minutes", "am_delay", "pm_delay", "drive_spread"):
            value = getattr(self, name)
            require(value >= 0, f"{key}.{name}", f"must be >= 0, got {value}")


@dataclass
class ReplicaDemandConfig(TripDemandConfig):
    """``demand=replica``: a Replica trip export (CSV or parquet), one row per trip.

    Reads start_time, duration_minutes, origin_bgrp / destination_bgrp and their _lat / _lng
    (or the Studio aliases, README); trips not between the two regions are dropped and counted.
    """

    source: ClassVar[str] = "replica"
    path: str = MISSING
    """The trip file (.csv or .parquet), relative to the directory the command runs in."""

    def validate(self, key: str = "demand") -> None:
        super().validate(key)
        require(bool(self.path.strip()), f"{key}.path", "must name a .csv or .parquet file")


# --------------------------------------------------------------------------- dispatch


@dataclass
class DispatchConfig:
    """The UAM service between the vertiports: the boarding queue and the flight model.

    Used by the trip-level demand sources (synthetic, replica); profile and series demand
    already are aircraft and ignore it.
    """

    cap: int = 4
    """CAP: seats per aircraft."""
    min_load: int = 3
    """MIN_LOAD: the fewest passengers a partly filled aircraft leaves with."""
    max_wait_slots: int = 1
    """W: a passenger not boarded within W slots after the arrival slot spills to driving."""
    cruise_kmh: float = 240.0
    """Cruise speed of the aircraft (great-circle distance between vertiports)."""
    climb_minutes: float = 3.0
    """Take-off and climb to cruise; also the start of the vertiport-to-corridor offset."""
    descent_minutes: float = 3.0
    """Descent and landing."""
    processing_minutes: float = 20.0
    """Check-in, security and boarding at the origin vertiport."""
    access_kmh: float = 30.0
    """First- and last-mile (ride-hail) speed in great-circle km per hour, road detour and
    pick-up included."""
    spill_counts_wait: bool = False
    """Spilled passengers drive; true adds the minutes they spent at the vertiport before
    giving up (or before their flight was rejected) to their door-to-door time."""

    def validate(self, key: str = "dispatch") -> None:
        require(self.cap >= 1, f"{key}.cap", f"must be an integer >= 1, got {self.cap}")
        require(
            1 <= self.min_load <= self.cap,
            f"{key}.min_load",
            f"must be in [1, cap={self.cap}], got {self.min_load}",
        )
        require(
            self.max_wait_slots >= 0,
            f"{key}.max_wait_slots",
            f"must be >= 0, got {self.max_wait_slots}",
        )
        for name in ("cruise_kmh", "access_kmh"):
            value = getattr(self, name)
            require(value > 0, f"{key}.{name}", f"must be > 0, got {value}")
        for name in ("climb_minutes", "descent_minutes", "processing_minutes"):
            value = getattr(self, name)
            require(value >= 0, f"{key}.{name}", f"must be >= 0, got {value}")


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
class RollingConfig:
    """The rolling-horizon policy: re-solve the MILP on a forecast every R slots over the next
    H slots, commit the first R, carry the lanes and the flush state into the next solve."""

    replan_slots: int = 1
    """R: slots committed per solve (1 = re-plan every slot, ~T solves a day)."""
    horizon_slots: int = 18
    """H: look-ahead of each solve in slots (18 = 3 h of 10-minute slots); a window that would
    run past the day's end is clipped to it, so H >= T plans the rest of the day each time."""

    def validate(self, key: str = "policy.rolling") -> None:
        require(
            self.replan_slots >= 1,
            f"{key}.replan_slots",
            f"must be an integer >= 1, got {self.replan_slots}",
        )
        require(
            self.horizon_slots >= self.replan_slots,
            f"{key}.horizon_slots",
            f"must be >= {key}.replan_slots={self.replan_slots} (a solve commits R of its H "
            f"slots), got {self.horizon_slots}",
        )


@dataclass
class PolicyConfig:
    """Which policies a run scores, the objective weights (1), and the baselines' settings."""

    names: list[str] = field(default_factory=lambda: list(POLICY_NAMES))
    """Policies scored on the same demand; any of dynamic, fixed_split, fixed_asymmetric,
    greedy, rolling."""
    c_u: float = 1.0
    """C_u: weight of unserved demand (shortfall, aircraft)."""
    c_s: float = 0.1
    """C_s: weight of a lane deactivation (switching friction)."""
    c_w: float = 0.01
    """C_w: weight of wasted capacity (aircraft-slots)."""
    fixed_asymmetric: FixedAsymmetricConfig = field(default_factory=FixedAsymmetricConfig)
    rolling: RollingConfig = field(default_factory=RollingConfig)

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
        self.rolling.validate(f"{key}.rolling")


# --------------------------------------------------------------------------- forecasts


@dataclass
class OracleForecastConfig:
    """``forecast=oracle``: the rolling policy sees the realized demand (perfect foresight
    inside its window; with H >= T it reproduces ``dynamic``)."""

    name: ClassVar[str] = "oracle"

    def validate(self, key: str = "forecast") -> None:
        """Nothing to check: the oracle has no parameters."""


@dataclass
class NoisyForecastConfig:
    """``forecast=noisy``: realized demand times seeded lognormal noise whose spread grows with
    lead time, rounded to aircraft.

    A solve issued at slot t0 sees slot t (lead l = t - t0 slots, 0 for the slot it commits)
    as round(F_t exp(sigma z - sigma^2/2)) with z ~ N(0, 1) and
    sigma = sigma0 + growth_per_hour * l * slot_minutes / 60. The -sigma^2/2 makes the forecast
    unbiased before rounding. A slot with no realized demand is forecast as empty."""

    name: ClassVar[str] = "noisy"
    sigma0: float = 0.1
    """Log-scale spread of the forecast of the slot being committed (lead 0)."""
    growth_per_hour: float = 0.1
    """Added to sigma per hour of lead time (0.1: sigma0 + 0.3 three hours ahead)."""
    seed: int = 1
    """Seed of the noise; the draw of a solve depends on (seed, corridor index, issue slot)
    only, so runs that differ in H see the same forecast errors."""

    def validate(self, key: str = "forecast") -> None:
        require(self.sigma0 >= 0, f"{key}.sigma0", f"must be >= 0, got {self.sigma0}")
        require(
            self.growth_per_hour >= 0,
            f"{key}.growth_per_hour",
            f"must be >= 0, got {self.growth_per_hour}",
        )
        require(self.seed >= 0, f"{key}.seed", f"must be >= 0, got {self.seed}")


@dataclass
class ProfileForecastConfig:
    """``forecast=profile``: plan on another day ("yesterday"). For a seeded demand source
    (``demand=profile``) it is the same generator drawn with seed ``demand.seed + seed_offset``;
    with ``demand=series`` (or whenever ``path`` is set) it is a second demand file."""

    name: ClassVar[str] = "profile"
    seed_offset: int = 1
    """The forecast day's profile seed is demand.seed + seed_offset (0 would be the realized
    day itself)."""
    path: str | None = None
    """A demand=series file (same columns) with exactly one row per corridor, direction and
    slot of the horizon; required with demand=series."""

    def validate(self, key: str = "forecast") -> None:
        require(
            self.seed_offset >= 1,
            f"{key}.seed_offset",
            f"must be >= 1 (0 is the realized day: use forecast=oracle), got {self.seed_offset}",
        )
        require(
            self.path is None or bool(self.path.strip()),
            f"{key}.path",
            "must name a .csv or .parquet file (or be null)",
        )


# --------------------------------------------------------------------------- solver


@dataclass
class ParallelSolveConfig:
    """What every solver option shares: how independent corridors are spread over workers."""

    workers: int | None = None
    """Worker processes (joblib) that solve corridors in parallel, HiGHS on one thread each;
    1 keeps every solve in the run's own process. null: 2 in a single run, 1 in each job of a
    sweep (its launcher already runs two jobs on the two cores, and a pool per job would put
    four processes on them)."""
    parallel_min_seconds: float = 1.5
    """Workers start only when the corridors' estimated in-process solve time reaches this
    many seconds (an estimate from each corridor's size, so the choice is reproducible).
    Starting two workers was measured at 0.5-0.7 s, and halving the work pays for that only
    above about twice as much; a single corridor is always solved in-process."""

    def validate(self, key: str = "solver") -> None:
        require(
            self.workers is None or self.workers >= 1,
            f"{key}.workers",
            f"must be >= 1 or null, got {self.workers}",
        )
        require(
            self.parallel_min_seconds >= 0,
            f"{key}.parallel_min_seconds",
            f"must be >= 0, got {self.parallel_min_seconds}",
        )

    def worker_count(self, sweep: bool = False) -> int:
        """``workers``, with null resolved for a single run or a job of a sweep."""
        if self.workers is not None:
            return self.workers
        return 1 if sweep else 2


@dataclass
class HighsConfig(ParallelSolveConfig):
    """``solver=highs``: the MILP through Pyomo's HiGHS interface."""

    name: ClassVar[str] = "highs"
    time_limit_seconds: float = 60.0
    """Wall-clock limit per corridor solve; at the limit the incumbent is kept, flagged."""
    mip_rel_gap: float = 0.0
    """Relative MIP gap at which HiGHS stops; 0 asks for a proven optimum."""
    threads: int = 1
    """HiGHS threads per solve in-process (parallel workers always use one each)."""

    def validate(self, key: str = "solver") -> None:
        super().validate(key)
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


@dataclass
class DpConfig(ParallelSolveConfig):
    """``solver=dp``: the exact dynamic program (``uamdac/dp.py``) for every corridor."""

    name: ClassVar[str] = "dp"
    max_transitions: int = 500_000
    """Bound on the DP's states x decisions, C(L+tau+1, tau+1) * (L+1)(L+2)/2 for tau >= 1
    (2,352 for L=6, tau=2; 528,528 for L=10, tau=5). Near it the DP takes about as long as
    HiGHS on a corridor-day and its memory grows as T x states. Under ``dp`` a corridor above
    it is an error; under ``auto`` it goes to HiGHS."""

    def validate(self, key: str = "solver") -> None:
        super().validate(key)
        require(
            self.max_transitions >= 1,
            f"{key}.max_transitions",
            f"must be an integer >= 1, got {self.max_transitions}",
        )


@dataclass
class AutoConfig(HighsConfig, DpConfig):
    """``solver=auto`` (the default): the DP for each corridor within ``max_transitions``,
    HiGHS (with the ``highs`` settings) for the others."""

    name: ClassVar[str] = "auto"


# --------------------------------------------------------------------------- evaluate


EVALUATION_MODES = ("as_scheduled", "flush_enforced")
"""Every schedule is scored in both modes (the ``mode`` column of the tables)."""


@dataclass
class EvaluateConfig:
    """The common evaluator (DESIGN §5) and the run's outputs."""

    mode: str = "as_scheduled"
    """The mode the printed comparison and the run's figures show; the tables hold both.
    as_scheduled: each schedule as written (the paper's convention). flush_enforced: lanes a
    schedule reverses inside the flush window stay dark until the flush ends."""
    figures: bool | None = None
    """Write the run's PNG figures (capacity against demand, comparison bars); null: yes for a
    single run, no in a multirun (the sweep figures are the point there)."""
    trip_tables: bool | None = None
    """Write trips, flights and passengers.parquet (trip-level demand); null: yes for a single
    run, no in a multirun, where they would repeat ~6 MB of the same trips in every run folder
    (metrics.parquet, and so results.parquet, still carries every passenger total)."""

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
    dispatch: DispatchConfig = MISSING
    corridor: CorridorConfig = MISSING
    policy: PolicyConfig = MISSING
    forecast: Any = MISSING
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
        self.dispatch.validate()
        self.corridor.validate(self.slots)
        self.policy.validate()
        if "fixed_asymmetric" in self.policy.names:
            lanes = [
                self.corridor.resolved(n, "lanes")[0] for n in range(len(self.corridor.corridors))
            ]
            self.policy.fixed_asymmetric.validate(
                self.horizon, lanes, key="policy.fixed_asymmetric"
            )
        self.forecast.validate()
        if isinstance(self.forecast, ProfileForecastConfig) and self.forecast.path is None:
            require(
                hasattr(self.demand, "seed"),
                "forecast.path",
                f"forecast=profile needs a second demand file here: demand="
                f"{type(self.demand).source} has no seed to draw another day from",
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
    cs.store(group="demand", name="synthetic", node=SyntheticDemandConfig)
    cs.store(group="demand", name="replica", node=ReplicaDemandConfig)
    cs.store(group="dispatch", name="default", node=DispatchConfig)
    cs.store(group="corridor", name="cc_sv", node=CorridorConfig)
    cs.store(group="policy", name="default", node=PolicyConfig)
    cs.store(group="forecast", name="oracle", node=OracleForecastConfig)
    cs.store(group="forecast", name="noisy", node=NoisyForecastConfig)
    cs.store(group="forecast", name="profile", node=ProfileForecastConfig)
    cs.store(group="solver", name="highs", node=HighsConfig)
    cs.store(group="solver", name="dp", node=DpConfig)
    cs.store(group="solver", name="auto", node=AutoConfig)
    cs.store(group="evaluate", name="default", node=EvaluateConfig)
