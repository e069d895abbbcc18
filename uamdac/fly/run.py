"""Fly a finished run's schedules: lanes → planned flights → a scenario per mode × policy →
BlueSky → the tables (docs/fly.md).

:func:`fly` takes a config and a schedule table (what a run has in memory, or what
:func:`read_run` reads back from a run folder) and returns :class:`FlyTables`;
:func:`write_fly` writes them. ``python -m uamdac.fly`` and ``evaluate.fly=true`` both end here.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from uamdac.config import EVALUATION_MODES, Config, parse_clock
from uamdac.corridors import Corridor, Horizon
from uamdac.errors import ConfigError, UamdacError
from uamdac.files import safe_name, write_parquet
from uamdac.fly.geometry import Track, build_track, plan_flights
from uamdac.fly.lanes import STATES, assign_lanes
from uamdac.fly.scenario import write_scenario
from uamdac.fly.simulate import Flown
from uamdac.network import Network
from uamdac.solve.rules import LaneRules

log = logging.getLogger(__name__)

KINDS = ("head-on", "in-trail", "adjacent-lane", "crossing")
"""A loss of separation between two aircraft of one lane flying opposite ways (head-on) or the
same way (in-trail), of two lanes of one corridor (adjacent-lane), or of two corridors
(crossing, where corridors meet at a region)."""


class RunFolderError(UamdacError):
    """A folder that is not a finished run folder."""


@dataclass
class FlyTables:
    """What a flight produces: the four tables, the scenario files, and what the figure
    draws."""

    lanes: pd.DataFrame
    flown: pd.DataFrame
    conflicts: pd.DataFrame
    summary: pd.DataFrame
    scenarios: dict[str, str] = field(default_factory=dict)
    """File name → text of each scenario file."""
    samples: dict[tuple[str, str], pd.DataFrame] = field(default_factory=dict)
    """(mode, policy) → positions every 10 s (aircraft, corridor, lane, forward, minute,
    along_m), for the figure."""
    tracks: dict[str, Track] = field(default_factory=dict)
    """Corridor → its lanes' geometry."""


# --------------------------------------------------------------------------- inputs


def read_run(run_dir: Path) -> tuple[Config, pd.DataFrame]:
    """The config and schedule.parquet of a finished run folder (one-line errors)."""
    from omegaconf import OmegaConf

    from uamdac.compose import compose, typed_config

    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunFolderError(f"{run_dir}: no such folder")
    overrides = run_dir / ".hydra" / "overrides.yaml"
    if not overrides.is_file():
        raise RunFolderError(
            f"{run_dir}: not a run folder (no .hydra/overrides.yaml; give the folder a "
            "`python -m uamdac` run wrote)"
        )
    schedule = run_dir / "schedule.parquet"
    if not schedule.is_file():
        raise RunFolderError(f"{run_dir}: no schedule.parquet (the run did not finish)")
    listed = OmegaConf.to_container(OmegaConf.load(overrides))
    config = typed_config(compose([str(o) for o in listed or []]))
    return config, pd.read_parquet(schedule)


def parse_window(text: str | None, horizon: Horizon) -> tuple[float, float]:
    """``HH:MM-HH:MM`` → (start, end) minutes after midnight, inside the horizon; None: the
    whole horizon."""
    if text is None:
        return float(horizon.start_minute), float(horizon.end_minute)
    parts = str(text).split("-")
    if len(parts) != 2:
        raise ConfigError(f"--window: expected HH:MM-HH:MM, got {text!r}")
    start, end = (parse_clock(p.strip(), "--window") for p in parts)
    if end <= start:
        raise ConfigError(f"--window: {text} ends before it starts")
    if start < horizon.start_minute or end > horizon.end_minute:
        raise ConfigError(
            f"--window: {text} is outside the run's horizon "
            f"{_hhmm(horizon.start_minute)}-{_hhmm(horizon.end_minute)}"
        )
    return float(start), float(end)


def choose(asked: list[str] | None, scored: list[str], what: str) -> list[str]:
    """The policies or modes to fly: all of the run's, or those asked, each checked."""
    if not asked:
        return scored
    for name in asked:
        if name not in scored:
            raise ConfigError(
                f"--{what}: unknown {what} {name!r}; the run scored: {', '.join(scored)}"
            )
    return list(dict.fromkeys(asked))


def geometry_of(config: Config) -> tuple[Horizon, tuple[Corridor, ...], Network]:
    """The run's horizon, corridor set and network, as the run itself built them."""
    from uamdac.geometry import setup

    geometry = setup(config)
    return geometry.horizon, geometry.corridors, geometry.network


# --------------------------------------------------------------------------- flying


def fly(
    config: Config,
    schedule: pd.DataFrame,
    workdir: Path,
    policies: list[str] | None = None,
    modes: list[str] | None = None,
    window: str | None = None,
) -> FlyTables:
    """Fly the schedules of ``policies`` × ``modes`` (default: every one the schedule holds)
    over ``window`` (``HH:MM-HH:MM``, default the horizon) in BlueSky, with BlueSky's working
    folder ``workdir``. Every argument is checked before BlueSky starts."""
    from uamdac.fly.simulate import start as start_bluesky

    config.airspace.validate()
    horizon, corridors, network = geometry_of(config)
    policies = choose(policies, [str(p) for p in pd.unique(schedule["policy"])], "policy")
    scored = set(schedule["mode"].astype(str))
    modes = choose(modes, [m for m in EVALUATION_MODES if m in scored], "mode")
    window_minutes = parse_window(window, horizon)
    start_bluesky(workdir)  # before any other BlueSky import: it reads its settings once
    tracks = {c.name: build_track(network, c, config.airspace) for c in corridors}
    out = FlyTables(pd.DataFrame(), pd.DataFrame(), pd.DataFrame(), pd.DataFrame(), tracks=tracks)
    parts: dict[str, list] = {"lanes": [], "flown": [], "conflicts": [], "summary": []}
    flights: dict[str, tuple[Flown, str]] = {}  # a scenario's commands -> what flew them
    for mode in modes:
        for policy in policies:
            mine = schedule[(schedule["mode"] == mode) & (schedule["policy"] == policy)]
            lanes, plan, counts = _plan(mode, policy, mine, config, horizon, corridors, tracks,
                                        window_minutes)  # fmt: skip
            name, origin = _write_plan(mode, policy, plan, config, workdir, window_minutes)
            text = (workdir / "scenario" / name).read_text()
            out.scenarios[name] = text
            commands = _commands(text)
            if commands in flights:  # the same commands flown before: BlueSky flies them alike
                flown, first = flights[commands]
                flown = dataclasses.replace(flown, wall_seconds=0.0)  # its time is first's
                log.info("%s (%s): the same scenario as %s, flown once", policy, mode, first)
            else:
                flown = _fly_plan(mode, policy, plan, workdir, name, origin)
                flights[commands] = (flown, f"{policy} ({mode})")
            table = _flown_table(mode, policy, plan, flown, origin)
            losses = _conflict_table(mode, policy, plan, flown, origin, tracks)
            parts["lanes"].append(lanes)
            parts["flown"].append(table)
            parts["conflicts"].append(losses)
            parts["summary"].append(
                _summary_row(mode, policy, table, losses, counts, window_minutes, flown)
            )
            out.samples[(mode, policy)] = _samples(plan, flown, tracks, origin, corridors)
    out.lanes, out.flown, out.conflicts = (
        pd.concat(parts[k], ignore_index=True) for k in ("lanes", "flown", "conflicts")
    )
    out.summary = pd.DataFrame(parts["summary"])
    return out


def _plan(mode, policy, mine, config, horizon, corridors, tracks, window):
    """One schedule's lane identities (lanes.parquet rows), its planned flights overlapping the
    window (sorted by entry: aircraft ``U<row>``), and its (early reversals, reversals) in the
    window's slots."""
    lanes, plans, early, reversals = [], [], 0, 0
    inside = _in_window(horizon, *window)
    for corridor in corridors:
        y, served = _counts(mine, corridor, horizon)
        rules = LaneRules.of(corridor, horizon.slots)  # L, tau, y0 and history, as solved
        assignment = assign_lanes(y, rules.lanes, rules.tau, tuple(rules.y0), rules.history)
        lanes.append(_lane_rows(mode, policy, corridor, assignment, horizon))
        early += int(assignment.early[:, inside].sum())
        reversals += int(assignment.reversal[:, inside].sum())
        plans.append(plan_flights(corridor, tracks[corridor.name], assignment, served, horizon,
                                  config.dispatch.cruise_kmh))  # fmt: skip
    plan = pd.concat(plans, ignore_index=True)
    start, end = window
    plan = plan[(plan["planned_exit_minute"] > start) & (plan["planned_entry_minute"] < end)]
    plan = plan.sort_values("planned_entry_minute", kind="stable", ignore_index=True)
    return pd.concat(lanes, ignore_index=True), plan, (early, reversals)


def _write_plan(mode, policy, plan, config, workdir, window):
    """Write the plan's scenario into BlueSky's scenario folder; return the file's name and the
    clock minute of the scenario's time 0."""
    start, end = window
    origin = float(np.floor(plan["planned_entry_minute"].min())) if len(plan) else start
    name = f"fly_{safe_name(mode)}_{safe_name(policy)}.scn"
    path = workdir / "scenario" / name
    path.parent.mkdir(parents=True, exist_ok=True)
    title = f"{policy} ({mode}), {config.network.name}, {_hhmm(start)}-{_hhmm(end)}"
    write_scenario(path, plan, origin, config.airspace, config.dispatch.cruise_kmh, title)
    return name, origin


def _commands(scenario: str) -> str:
    """What BlueSky reads of a scenario file: its lines but the comments (the title names the
    mode and policy). Two plans of the same commands are one flight: a schedule the flush rule
    leaves as it is (the dynamic plan's, a fixed split's) is the same in both modes."""
    return "\n".join(line for line in scenario.splitlines() if not line.lstrip().startswith("#"))


def _fly_plan(mode, policy, plan, workdir, name, origin) -> Flown:
    """Fly the scenario ``name`` the plan's :func:`_write_plan` wrote: what BlueSky flew."""
    from uamdac.fly.simulate import fly as simulate

    last_exit = float(plan["planned_exit_minute"].max()) if len(plan) else origin
    flown = simulate(
        workdir / "scenario" / name, len(plan), (last_exit - origin) * 60.0 + 120.0,
        plan[["entry_lat", "entry_lon", "exit_lat", "exit_lon"]].to_numpy(), workdir,
    )  # fmt: skip
    log.info("flew %s (%s): %d aircraft in %.1f s", policy, mode, len(plan), flown.wall_seconds)
    return flown


def _hhmm(minute: float) -> str:
    return f"{int(minute) // 60:02d}:{int(minute) % 60:02d}"


def _in_window(horizon: Horizon, start: float, end: float) -> np.ndarray:
    """The slots that overlap [start, end)."""
    begins = horizon.start_minute + np.arange(horizon.slots) * horizon.slot_minutes
    return (begins < end) & (begins + horizon.slot_minutes > start)


def _counts(mine: pd.DataFrame, corridor: Corridor, horizon: Horizon):
    """(lanes, served) of one corridor, shape (2, T) each, from schedule rows."""
    y = np.zeros((2, horizon.slots), dtype=np.int64)
    served = np.zeros((2, horizon.slots), dtype=np.int64)
    rows = mine[mine["corridor"] == corridor.name]
    for d, label in enumerate(corridor.directions):
        part = rows[rows["direction"] == label]
        y[d, part["slot"].to_numpy()] = part["lanes"].to_numpy()
        served[d, part["slot"].to_numpy()] = part["served"].to_numpy()
    return y, served


def _lane_rows(mode, policy, corridor, assignment, horizon) -> pd.DataFrame:
    lanes, slots = assignment.state.shape
    return pd.DataFrame(
        {
            "mode": mode,
            "policy": policy,
            "corridor": corridor.name,
            "lane": np.repeat(np.arange(lanes), slots),
            "slot": np.tile(np.arange(slots), lanes),
            "time": np.tile(horizon.clock(np.arange(slots)), lanes),
            "state": np.asarray(STATES)[assignment.state.ravel()],
            "early": assignment.early.ravel(),
            "reversal": assignment.reversal.ravel(),
        }
    )


def _flown_table(mode, policy, plan, flown, origin) -> pd.DataFrame:
    table = plan[["corridor", "lane", "direction", "slot", "planned_entry_minute",
                  "planned_exit_minute"]].copy()  # fmt: skip
    table.insert(0, "aircraft_id", [f"U{n}" for n in range(len(plan))])
    table.insert(0, "policy", policy)
    table.insert(0, "mode", mode)
    table["flown_entry_minute"] = origin + flown.entry_s / 60.0
    table["flown_exit_minute"] = origin + flown.exit_s / 60.0
    table["delay_s"] = (table["flown_exit_minute"] - table["planned_exit_minute"]) * 60.0
    return table


def _kind(plan: pd.DataFrame, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    corridor, lane = plan["corridor"].to_numpy(), plan["lane"].to_numpy()
    direction = plan["direction"].to_numpy()
    same_corridor = corridor[a] == corridor[b]
    same_lane = same_corridor & (lane[a] == lane[b])
    return np.select(
        [same_lane & (direction[a] != direction[b]), same_lane, same_corridor],
        ["head-on", "in-trail", "adjacent-lane"],
        "crossing",
    )


def _conflict_table(mode, policy, plan, flown, origin, tracks) -> pd.DataFrame:
    losses = flown.losses
    a, b = losses["a"].to_numpy(int), losses["b"].to_numpy(int)
    corridor = plan["corridor"].to_numpy().astype(str)
    lane = plan["lane"].to_numpy()
    both = np.where(corridor[a] == corridor[b], corridor[a], np.char.add(
        np.char.add(corridor[a], "|"), corridor[b]))  # fmt: skip
    return pd.DataFrame(
        {
            "mode": mode,
            "policy": policy,
            "aircraft_a": [f"U{n}" for n in a],
            "aircraft_b": [f"U{n}" for n in b],
            "corridor": both,
            "lane_a": lane[a],
            "lane_b": lane[b],
            "direction_a": plan["direction"].to_numpy()[a],
            "direction_b": plan["direction"].to_numpy()[b],
            "kind": _kind(plan, a, b),
            "loss_start_minute": origin + losses["start_s"].to_numpy() / 60.0,
            "loss_end_minute": origin + losses["end_s"].to_numpy() / 60.0,
            "min_distance_m": losses["min_distance_m"].to_numpy(),
            "along_km": [
                tracks[c].along(np.array([la]), np.array([lo]))[0] / 1000 if c in tracks else np.nan
                for c, la, lo in zip(both, losses["lat"], losses["lon"], strict=True)
            ],
        }
    )


def _summary_row(mode, policy, flown, losses, counts, window, sim) -> dict:
    (early, reversals), (start, end) = counts, window
    kinds = losses["kind"].value_counts()
    delay = flown["delay_s"].dropna()
    return {
        "mode": mode,
        "policy": policy,
        "window": f"{_hhmm(start)}-{_hhmm(end)}",
        "flights": len(flown),
        "arrived": int(flown["flown_exit_minute"].notna().sum()),
        "losses": len(losses),
        **{kind.replace("-", "_"): int(kinds.get(kind, 0)) for kind in KINDS},
        "early_reversals": early,
        "reversals": reversals,
        "mean_delay_s": float(delay.mean()) if len(delay) else float("nan"),
        "max_delay_s": float(delay.abs().max()) if len(delay) else float("nan"),
        "wall_seconds": sim.wall_seconds,
    }


def _samples(plan, flown, tracks, origin, corridors) -> pd.DataFrame:
    """The positions sampled in flight, with each aircraft's corridor, lane, direction (True:
    forward) and the distance along its corridor from the a end."""
    s = flown.samples
    ids = s["aircraft"].to_numpy(int)
    corridor = plan["corridor"].to_numpy()[ids]
    forward_label = {c.name: c.directions[0] for c in corridors}
    along = np.zeros(len(s))
    for name, track in tracks.items():
        mine = corridor == name
        along[mine] = track.along(s["lat"].to_numpy()[mine], s["lon"].to_numpy()[mine])
    direction = plan["direction"].to_numpy()[ids]
    return pd.DataFrame(
        {
            "aircraft": ids,
            "corridor": corridor,
            "lane": plan["lane"].to_numpy()[ids],
            "forward": direction == np.array([forward_label[c] for c in corridor], dtype=object),
            "minute": origin + s["time_s"].to_numpy() / 60.0,
            "along_m": along,
        }
    )


# --------------------------------------------------------------------------- writing

SUMMARY_FILE = "fly_summary.parquet"
FLY_SET = ".uamdac-fly.json"
"""The manifest of the files ``python -m uamdac.fly`` last wrote into a run folder."""


def write_fly(tables: FlyTables, outdir: Path, figure: bool = True) -> list[Path]:
    """Write lanes, flown, conflicts and fly_summary.parquet, the scenario files and
    flown.png into ``outdir`` (a staging folder); return the paths written."""
    written = []
    for name, frame in (
        ("lanes.parquet", tables.lanes),
        ("flown.parquet", tables.flown),
        ("conflicts.parquet", tables.conflicts),
        (SUMMARY_FILE, tables.summary),
    ):
        write_parquet(frame, outdir / name)
        written.append(outdir / name)
    for name, text in tables.scenarios.items():
        (outdir / name).write_text(text)
        written.append(outdir / name)
    if figure:
        from uamdac.fly.figure import draw_flown

        written.append(draw_flown(tables, outdir / "flown.png"))
    return written


def format_summary(summary: pd.DataFrame) -> str:
    """The printed table of a flight: losses and delays per mode and policy."""
    columns = ["mode", "policy", "window", "flights", "arrived", "losses", "head_on",
               "in_trail", "adjacent_lane", "crossing", "early_reversals", "mean_delay_s",
               "max_delay_s", "wall_seconds"]  # fmt: skip
    shown = summary[columns].copy()
    for name in ("mean_delay_s", "max_delay_s", "wall_seconds"):
        shown[name] = shown[name].map(lambda v: f"{v:.1f}")
    return shown.to_string(index=False)


def fly_folder(
    run_dir: Path,
    policies: list[str] | None = None,
    modes: list[str] | None = None,
    window: str | None = None,
) -> tuple[pd.DataFrame, list[Path]]:
    """``python -m uamdac.fly``: fly a run folder's schedules and write the tables into it,
    all together or none (:func:`uamdac.files.staged`)."""
    from uamdac.files import staged

    run_dir = Path(run_dir)
    config, schedule = read_run(run_dir)
    tables = fly(config, schedule, run_dir / "bluesky", policies, modes, window)
    with staged(run_dir, replaces=FLY_SET) as stage:  # replaces an earlier flight's set
        written = write_fly(tables, stage)
    return tables.summary, [run_dir / p.name for p in written]


def fly_into(
    config: Config, schedule: pd.DataFrame, stage: Path, workdir: Path, figure: bool
) -> list[Path]:
    """``evaluate.fly=true``: fly every policy of the run in ``evaluate.mode`` over the whole
    horizon and write the tables into the run's staging folder ``stage``."""
    tables = fly(config, schedule, workdir, modes=[config.evaluate.mode])
    return write_fly(tables, stage, figure=figure)
