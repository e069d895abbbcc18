"""Figures. The only module that imports matplotlib/seaborn; every figure is drawn from the
tidy tables alone, and saved atomically (temporary file, then rename)."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import seaborn as sns

from uamdac.pipeline import Tables

TITLES = {
    "dynamic": "Dynamic (MILP)",
    "fixed_split": "Fixed 50/50",
    "fixed_asymmetric": "Fixed asymmetric",
    "greedy": "Greedy reactive",
    "rolling": "Rolling horizon (forecast)",
}


def save(fig: plt.Figure, path: Path) -> Path:
    """Save a figure atomically and close it."""
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    fig.savefig(tmp, dpi=130, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)
    return path


def clock_hours(frame: pd.DataFrame) -> np.ndarray:
    """Decimal clock hours of each row's slot start."""
    hours, minutes = frame["time"].str.split(":", expand=True).astype(int).T.to_numpy()
    return hours + minutes / 60.0


def slot_edges(frame: pd.DataFrame) -> np.ndarray:
    """Stair edges in clock hours: each row's slot start, then the last slot's end."""
    hours = clock_hours(frame)
    return np.append(hours, hours[-1] + (hours[1] - hours[0] if len(hours) > 1 else 1 / 6))


def _hour_axis(ax: plt.Axes) -> None:
    ax.set_xticks(range(4, 25, 2))
    ax.set_xlim(4, 24)
    ax.set_xlabel("time of day (h)")


def capacity_vs_demand(schedule: pd.DataFrame, corridor: str, path: Path) -> Path:
    """Allocated capacity K·y (solid steps) against demand F (dashed) per policy (paper Fig. 6)."""
    rows = schedule[schedule["corridor"] == corridor]
    policies = list(dict.fromkeys(rows["policy"]))
    directions = list(dict.fromkeys(rows["direction"]))
    palette = dict(zip(directions, sns.color_palette("deep", len(directions)), strict=True))
    ncols = 2 if len(policies) > 1 else 1
    nrows = int(np.ceil(len(policies) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.5 * ncols, 3.4 * nrows), squeeze=False,
                             sharex=True, sharey=True)  # fmt: skip
    for ax, policy in zip(axes.flat, policies, strict=False):
        for direction in directions:
            part = rows[(rows["policy"] == policy) & (rows["direction"] == direction)]
            edges = slot_edges(part)
            colour = palette[direction]
            ax.stairs(part["capacity"], edges, color=colour, lw=1.8, label=f"capacity {direction}")
            ax.stairs(
                part["demand"], edges, color=colour, lw=1.0, ls="--", label=f"demand {direction}"
            )
        ax.set_title(TITLES.get(policy, policy))
        ax.set_ylabel("aircraft / slot")
        _hour_axis(ax)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(policies) :]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(
        handles, labels, loc="lower center", ncol=4, frameon=False, bbox_to_anchor=(0.5, -0.04)
    )
    modes = ", ".join(dict.fromkeys(rows["mode"]))
    fig.suptitle(f"Allocated capacity against demand, corridor {corridor} ({modes})")
    fig.tight_layout()
    return save(fig, path)


def airspace_demand(demand: pd.DataFrame, corridor: str, ceiling: int, path: Path) -> Path:
    """Aircraft entering the corridor per slot and direction over the day (paper Fig. 4), with
    K·L, what all lanes pointed one way can carry, as a dashed line."""
    rows = demand[demand["corridor"] == corridor]
    directions = list(dict.fromkeys(rows["direction"]))
    palette = dict(zip(directions, sns.color_palette("deep", len(directions)), strict=True))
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
    _hour_axis(ax)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", frameon=False)
    ax.set_title(f"Daily airspace demand, corridor {corridor}")
    fig.tight_layout()
    return save(fig, path)


def comparison_bars(summary: pd.DataFrame, path: Path) -> Path:
    """Shortfall, waste, deactivations and mean utilization per policy (paper Fig. 7)."""
    panels = [
        ("shortfall", "shortfall (aircraft)"),
        ("waste", "wasted capacity (aircraft-slots)"),
        ("deactivations", "deactivations"),
        ("mean_utilization", "mean utilization (%)"),
    ]
    data = summary.assign(
        label=summary["policy"].map(lambda p: TITLES.get(p, p)),
        mean_utilization=100 * summary["mean_utilization"],
    )
    colours = sns.color_palette("deep", len(data))
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.8))
    for ax, (column, title) in zip(axes, panels, strict=True):
        bars = ax.bar(data["label"], data[column], color=colours)
        ax.bar_label(bars, fmt="%.0f", fontsize=8)
        ax.set_title(title, fontsize=10)
        ax.tick_params(axis="x", rotation=30, labelsize=8)
        ax.grid(axis="y", alpha=0.3)
    fig.suptitle(f"Policy comparison on the same demand ({', '.join(summary['mode'].unique())})")
    fig.tight_layout()
    return save(fig, path)


def write_run_figures(tables: Tables, outdir: Path) -> list[Path]:
    """The per-run figures in the printed mode (``evaluate.mode``): airspace demand, capacity
    against demand per corridor, and the comparison bars."""
    schedule = tables.schedule[tables.schedule["mode"] == tables.summary["mode"].iloc[0]]
    corridors = list(dict.fromkeys(schedule["corridor"]))
    ceiling = tables.metrics.groupby("corridor")[["lanes", "capacity"]].first().prod(axis=1)
    written = []
    for corridor in corridors:
        suffix = "" if len(corridors) == 1 else f"_{corridor}"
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
    written.append(comparison_bars(tables.summary, outdir / "comparison.png"))
    return written


def forecast_degradation(
    results: pd.DataFrame,
    path: Path,
    error: str = "forecast.sigma0",
    lines: str = "policy.rolling.horizon_slots",
) -> Path:
    """The forecast sweep: rolling's shortfall and deactivations against forecast error (one
    line per look-ahead H), with dynamic's perfect-foresight day as a dashed reference.

    ``results`` is a sweep's gathered metrics rows (``results.parquet``). Rows are taken in
    the ``as_scheduled`` mode (rolling respects (2), so both modes agree), summed over the
    corridors of each run, and averaged over every other key that varies between runs (noise
    seeds): a point is the mean, its bar the range. Lines are nudged apart along x so that
    equal values stay visible."""
    rows = results[results["mode"] == "as_scheduled"]
    varying = [c for c in rows.columns if "." in c and rows[c].nunique(dropna=False) > 1]
    keys = list(dict.fromkeys([error, lines, *varying]))
    runs = (
        rows.groupby(["policy", *keys], dropna=False)[["shortfall", "deactivations"]]
        .sum()
        .reset_index()
    )
    rolling = runs[runs["policy"] == "rolling"]
    dynamic = runs[runs["policy"] == "dynamic"]
    horizons = sorted(rolling[lines].unique())
    colours = dict(zip(horizons, sns.color_palette("viridis", len(horizons)), strict=True))
    slot_minutes = rows["horizon.slot_minutes"].iloc[0] if "horizon.slot_minutes" in rows else 0
    span = float(rolling[error].max() - rolling[error].min()) or 1.0
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    panels = [("shortfall", "shortfall (aircraft)"), ("deactivations", "deactivations")]
    for ax, (column, title) in zip(axes, panels, strict=True):
        for n, h in enumerate(horizons):
            stats = rolling[rolling[lines] == h].groupby(error)[column].agg(["mean", "min", "max"])
            x = stats.index.to_numpy(float) + (n - (len(horizons) - 1) / 2) * 0.012 * span
            hours = f" ({h * slot_minutes / 60:g} h)" if slot_minutes else ""
            ax.errorbar(
                x, stats["mean"], yerr=[stats["mean"] - stats["min"], stats["max"] - stats["mean"]],
                fmt="o-", ms=4, capsize=3, color=colours[h], label=f"rolling, H = {h}{hours}",
            )  # fmt: skip
        if not dynamic.empty:
            ax.axhline(dynamic[column].mean(), color="black", ls="--", lw=1,
                       label="dynamic (whole day known)")  # fmt: skip
        ax.set_xlabel(f"forecast error {error} (log-scale spread at lead 0)")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    growth = "forecast.growth_per_hour"
    constant = growth in rows and rows[growth].nunique() == 1
    more = f"; sigma grows by {rows[growth].iloc[0]:g} per hour of lead" if constant else ""
    fig.suptitle(f"Rolling horizon under forecast error{more} (mean over seeds, bar = range)")
    fig.tight_layout()
    return save(fig, path)
