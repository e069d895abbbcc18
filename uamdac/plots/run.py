"""The figures of one run: airspace demand, capacity against demand, lane schedules, the policy
comparison, terminal operations, and the travel-time figure of a lane sweep (the paper's
Figs. 3 to 7)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from uamdac.files import safe_names
from uamdac.plots.base import TITLES, hour_axis, palette_of, save, shared_legend, slot_edges
from uamdac.plots.events import disruption_timeline
from uamdac.plots.network import network_map
from uamdac.plots.uncertainty import out_of_sample, risk_frontier

if TYPE_CHECKING:  # the figures never load the solver stack
    from uamdac.network import Network
    from uamdac.pipeline import Tables


def policy_panels(
    schedule: pd.DataFrame,
    corridor: str,
    draw: Callable[[plt.Axes, pd.DataFrame, tuple, str, float], None],
    ylabel: str,
    title: str,
    path: Path,
    panel_height: float = 3.4,
) -> Path:
    """One panel per policy (two columns) of a corridor's schedule rows; ``draw(ax, rows of one
    direction, its colour, the direction, a line width)`` fills a panel, the legend is shared.
    The first direction is drawn wider, under the second, so where both hold the same value
    (fixed 50/50 all day) both colours still show."""
    rows = schedule[schedule["corridor"] == corridor]
    policies = list(dict.fromkeys(rows["policy"]))
    directions = list(dict.fromkeys(rows["direction"]))
    palette = dict(zip(directions, palette_of("deep", len(directions)), strict=True))
    widths = {d: 3.0 if n == 0 and len(directions) > 1 else 1.5 for n, d in enumerate(directions)}
    ncols = 2 if len(policies) > 1 else 1
    nrows = int(np.ceil(len(policies) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.5 * ncols, panel_height * nrows),
                             squeeze=False, sharex=True, sharey=True)  # fmt: skip
    for ax, policy in zip(axes.flat, policies, strict=False):
        for direction in directions:
            part = rows[(rows["policy"] == policy) & (rows["direction"] == direction)]
            draw(ax, part, palette[direction], direction, widths[direction])
        ax.set_title(TITLES.get(policy, policy))
        ax.set_ylabel(ylabel)
        hour_axis(ax)
        ax.grid(alpha=0.3)
    shared_legend(fig, axes, len(policies), below=0.04)
    modes = ", ".join(dict.fromkeys(rows["mode"])) if "mode" in rows else ""
    fig.suptitle(f"{title}, corridor {corridor}" + (f" ({modes})" if modes else ""))
    fig.tight_layout()
    return save(fig, path)


def capacity_vs_demand(schedule: pd.DataFrame, corridor: str, path: Path) -> Path:
    """Allocated capacity K·y (solid steps) against demand F (dashed) for each policy: the
    paper's Fig. 4 (which shows the dynamic policy) for every policy scored."""

    def draw(ax: plt.Axes, part: pd.DataFrame, colour: tuple, direction: str, lw: float) -> None:
        edges = slot_edges(part)
        ax.stairs(part["capacity"], edges, color=colour, lw=lw, label=f"capacity {direction}")
        ax.stairs(part["demand"], edges, color=colour, lw=1.0, ls="--",
                  label=f"demand {direction}")  # fmt: skip

    return policy_panels(schedule, corridor, draw, "aircraft / slot",
                         "Allocated capacity against demand", path)  # fmt: skip


def lane_schedules(schedule: pd.DataFrame, corridor: str, path: Path) -> Path:
    """Active lanes per direction over the day for each policy (paper Fig. 6)."""

    def draw(ax: plt.Axes, part: pd.DataFrame, colour: tuple, direction: str, lw: float) -> None:
        ax.stairs(part["lanes"], slot_edges(part), color=colour, lw=lw, label=direction)

    return policy_panels(schedule, corridor, draw, "active lanes", "Lane schedule of each policy",
                         path, panel_height=3.0)  # fmt: skip


def airspace_demand(demand: pd.DataFrame, corridor: str, ceiling: int, path: Path) -> Path:
    """Aircraft entering the corridor per slot and direction over the day (paper Fig. 3), with
    K·L, what all lanes pointed one way can carry, as a dashed line."""
    rows = demand[demand["corridor"] == corridor]
    if "class" in rows:  # every class of a slot together
        keys = ["direction", "slot", "time"]
        rows = rows.groupby(keys, sort=False, observed=True)["aircraft"].sum().reset_index()
    directions = list(dict.fromkeys(rows["direction"]))
    palette = dict(zip(directions, palette_of("deep", len(directions)), strict=True))
    fig, ax = plt.subplots(figsize=(11, 3.8))
    for direction in directions:
        part = rows[rows["direction"] == direction]
        edges = slot_edges(part)
        aircraft = part["aircraft"].to_numpy()
        label = f"{direction}: {aircraft.sum():,} aircraft, peak {aircraft.max()}/slot"
        ax.stairs(aircraft, edges, color=palette[direction], fill=True, alpha=0.3)
        ax.stairs(aircraft, edges, color=palette[direction], lw=1.4, label=label)
    ax.axhline(ceiling, color="0.3", ls="--", lw=1.0, label=f"K·L = {ceiling}")
    ax.set_ylabel("aircraft / slot")
    hour_axis(ax)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", frameon=False)
    ax.set_title(f"Daily airspace demand, corridor {corridor}")
    fig.tight_layout()
    return save(fig, path)


PAPER_MARK = {"marker": "D", "color": "black", "s": 22, "zorder": 5, "label": "paper"}
"""How the paper's own values are drawn over ours."""


def _headroom(ax: plt.Axes, top: float) -> None:
    """Room above the tallest bar or point for its value label (never on the frame)."""
    ax.set_ylim(0, top * 1.18 if top > 0 else 1)


def comparison_bars(
    summary: pd.DataFrame, path: Path, paper: dict[str, dict[str, float]] | None = None
) -> Path:
    """Shortfall, waste, deactivations and mean utilization per policy (paper Fig. 7), with
    ``paper`` (policy -> metric -> value) drawn as black diamonds where given."""
    panels = [
        ("shortfall", "shortfall", "aircraft"),
        ("waste", "wasted capacity", "aircraft-slots"),
        ("deactivations", "deactivations", "count / day"),
        ("mean_utilization", "mean utilization", "%"),
    ]
    data = summary.assign(
        label=summary["policy"].map(lambda p: TITLES.get(p, p)),
        mean_utilization=100 * summary["mean_utilization"],
    )
    colours = palette_of("deep", len(data))
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.8))
    for ax, (column, title, unit) in zip(axes, panels, strict=True):
        bars = ax.bar(data["label"], data[column], color=colours)
        ax.bar_label(bars, fmt="%.0f", fontsize=8, padding=2)
        top = float(data[column].max())
        if paper:
            scale = 100 if column == "mean_utilization" else 1
            points = [
                (n + 0.3, scale * paper[p][column])
                for n, p in enumerate(data["policy"])
                if column in paper.get(p, {})
            ]  # fmt: skip (beside the bar's label)
            if points:
                ax.scatter(*zip(*points, strict=True), **PAPER_MARK)
                top = max(top, max(v for _, v in points))
        _headroom(ax, top)
        ax.set_title(title, fontsize=10)
        ax.set_ylabel(unit)
        ax.tick_params(axis="x", rotation=30, labelsize=8)
        ax.grid(axis="y", alpha=0.3)
    if paper:
        axes[0].legend(loc="upper left", fontsize=8, frameon=False)
    modes = ", ".join(dict.fromkeys(summary["mode"]))
    fig.suptitle(f"Policy comparison on the same demand (evaluate.mode={modes})")
    fig.tight_layout()
    return save(fig, path)


def travel_time_vs_lanes(
    rows: pd.DataFrame, path: Path, paper: dict[int, float] | None = None
) -> Path:
    """Person-hours saved and mean door-to-door minutes against the lane count (paper Fig. 5),
    from one policy's sweep rows, with the no-UAM day as a separate point at L = 0 (not
    joined to L = 2: it is another system, not a lane count) and a dashed reference;
    ``paper`` (L -> person-hours) is drawn as black diamonds."""
    rows = rows.sort_values("corridor.lanes")
    lanes = rows["corridor.lanes"].to_numpy()
    no_uam = float(rows["mean_door_to_door_minutes_no_uam"].iloc[0])
    blue, orange = palette_of("deep", 2)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 3.9))
    left.plot(lanes, rows["person_hours_saved"].to_numpy(float), marker="o", color=blue,
              label="ours")  # fmt: skip
    left.scatter([0], [0.0], marker="s", color="grey", zorder=4, label="no UAM")
    if paper:
        left.scatter(list(paper), list(paper.values()), **PAPER_MARK)
    left.set_ylabel("person-hours saved / day")
    left.legend(frameon=False, fontsize=8, loc="lower right")
    right.plot(lanes, rows["mean_door_to_door_minutes"].to_numpy(float), marker="o",
               color=orange, label="ours")  # fmt: skip
    right.scatter([0], [no_uam], marker="s", color="grey", zorder=4)
    right.axhline(no_uam, color="black", ls="--", lw=1, label=f"no UAM ({no_uam:.1f} min)")
    right.set_ylabel("mean door-to-door (min)")
    right.legend(frameon=False, fontsize=8)
    for ax in (left, right):
        ax.set_xticks([0, *lanes])
        ax.set_xlabel("lanes L (0 = no UAM)")
        ax.grid(alpha=0.3)
    mode = ", ".join(dict.fromkeys(rows["mode"])) if "mode" in rows else "as_scheduled"
    runs = rows["run"].nunique() if "run" in rows else len(rows)
    fig.suptitle(
        "Travel-time impact of the lane count (captured passengers, dynamic policy, "
        f"{mode}, {runs} runs)"
    )
    fig.tight_layout()
    return save(fig, path)


def terminal_operations(terminals: pd.DataFrame, path: Path) -> Path:
    """Terminal operations (departures + arrivals served) per slot against each region's
    ops_per_slot (dashed), one panel per policy; regions without a finite capacity are left
    out (nothing limits them)."""
    rows = terminals[terminals["ops_per_slot"].notna()]
    policies = list(dict.fromkeys(rows["policy"]))
    regions = list(dict.fromkeys(rows["region"]))
    palette = dict(zip(regions, palette_of("deep", len(regions)), strict=True))
    ncols = 2 if len(policies) > 1 else 1
    nrows = int(np.ceil(len(policies) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.5 * ncols, 3.4 * nrows), squeeze=False,
                             sharex=True, sharey=True)  # fmt: skip
    top = 1.1 * float(np.nanmax(rows[["operations", "ops_per_slot"]].to_numpy()))
    for ax, policy in zip(axes.flat, policies, strict=False):
        ax.set_ylim(0, top)
        for region in regions:
            part = rows[(rows["policy"] == policy) & (rows["region"] == region)]
            edges = slot_edges(part)
            ax.stairs(part["operations"], edges, color=palette[region], lw=1.5,
                      label=f"operations {region}")  # fmt: skip
            ax.stairs(part["ops_per_slot"], edges, color=palette[region], lw=1.0, ls="--",
                      label=f"capacity {region}")  # fmt: skip
        ax.set_title(TITLES.get(policy, policy))
        ax.set_ylabel("operations / slot")
        hour_axis(ax)
        ax.grid(alpha=0.3)
    shared_legend(fig, axes, len(policies), below=0.06)
    modes = ", ".join(dict.fromkeys(rows["mode"]))
    fig.suptitle(f"Terminal operations against capacity per region ({modes})")
    fig.tight_layout()
    return save(fig, path)


def peak_utilization(
    terminals: pd.DataFrame | None, summary: pd.DataFrame
) -> tuple[dict[str, float] | None, str]:
    """Peak terminal utilization per finite region in the printed mode, under ``dynamic``
    (else the first policy), and that policy; (None, '') without a finite capacity."""
    if terminals is None or not terminals["ops_per_slot"].notna().any():
        return None, ""
    rows = terminals[(terminals["mode"] == summary["mode"].iloc[0])
                     & terminals["ops_per_slot"].notna()]  # fmt: skip
    policy = "dynamic" if "dynamic" in set(rows["policy"]) else rows["policy"].iloc[0]
    peak = rows[rows["policy"] == policy].groupby("region")["utilization"].max()
    return {str(k): float(v) for k, v in peak.items()}, policy


def write_run_figures(tables: Tables, outdir: Path, network: Network | None = None) -> list[Path]:
    """The per-run figures in the printed mode (``evaluate.mode``): the network map (with the
    run's ``network``), airspace demand, capacity against demand per corridor (and, with
    events, the disruption timeline), the comparison bars, and terminal operations against
    capacity where a terminal capacity is finite."""
    schedule = tables.schedule[tables.schedule["mode"] == tables.summary["mode"].iloc[0]]
    corridors = list(dict.fromkeys(schedule["corridor"]))
    ceiling = (
        tables.metrics.groupby("corridor")[["corridor.lanes", "corridor.aircraft_per_lane"]]
        .first()
        .prod(axis=1)
    )
    written = []
    terminals = tables.extra.get("terminals")
    if network is not None:
        peak, policy = peak_utilization(terminals, tables.summary)
        written.append(network_map(network, tables.demand, outdir / "network_map.png", peak,
                                   policy))  # fmt: skip
    for corridor, name in zip(corridors, safe_names(corridors), strict=True):
        suffix = "" if len(corridors) == 1 else f"_{name}"  # the real name stays in the titles
        written.append(
            airspace_demand(
                tables.demand,
                corridor,
                int(ceiling[corridor]),
                outdir / f"airspace_demand{suffix}.png",
            )
        )
        written.append(
            capacity_vs_demand(schedule, corridor, outdir / f"capacity_vs_demand{suffix}.png")
        )
        if "event_rows" in tables.extra and tables.day_demand is not None:
            path = outdir / f"disruption_timeline{suffix}.png"
            events = tables.extra["event_rows"]
            written.append(disruption_timeline(schedule, tables.day_demand, events, corridor,
                                               path))  # fmt: skip
    written.append(comparison_bars(tables.summary, outdir / "comparison.png"))
    if terminals is not None and terminals["ops_per_slot"].notna().any():
        shown = terminals[terminals["mode"] == tables.summary["mode"].iloc[0]]
        written.append(terminal_operations(shown, outdir / "terminal_operations.png"))
    return written + uncertainty_figures(tables, outdir)


def uncertainty_figures(tables: Tables, outdir: Path) -> list[Path]:
    """A run with scenarios: the held-out distribution per policy, and the risk frontier of
    ``risk.frontier`` (:mod:`uamdac.plots.uncertainty`)."""
    written = []
    mode = tables.summary["mode"].iloc[0]
    scores = tables.extra.get("scenario_scores")
    frontier = tables.extra.get("risk_frontier")
    if scores is not None or frontier is not None:
        alpha = float(tables.metrics["risk.alpha"].iloc[0])
    if scores is not None:
        realized = dict(zip(tables.summary["policy"], tables.summary["objective"], strict=True))
        written.append(out_of_sample(scores[scores["mode"] == mode], alpha,
                                     outdir / "out_of_sample.png", realized))  # fmt: skip
    if frontier is not None:
        written.append(risk_frontier(frontier, alpha, outdir / "risk_frontier.png", "set",
                                     "Risk frontier of the stochastic plan",
                                     "scenario set"))  # fmt: skip
    return written
