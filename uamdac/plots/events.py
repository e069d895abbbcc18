"""The figure of a disrupted day (DESIGN "Round 3", Events): each policy's lanes against the
lanes the events leave usable, the demand by class, the events' windows shaded."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.ticker import MaxNLocator

from uamdac.plots.base import TITLES, hour_axis, palette_of, save, slot_edges

EVENT_COLOURS = {"closure": "tab:gray", "capacity": "tab:orange", "surge": "tab:purple",
                 "mission": "tab:red"}  # fmt: skip
"""The shade of each kind of event's window."""


def _event_windows(ax: plt.Axes, events: pd.DataFrame, label: bool) -> None:
    """Shade each event's window [start, end) (``events``: rows of events.frame, with clock
    ``start`` and ``end``); ``label`` names them once, above the panel."""
    for row in events.itertuples():
        begin, end = (int(t[:2]) + int(t[3:]) / 60.0 for t in (row.start, row.end))
        ax.axvspan(begin, end, color=EVENT_COLOURS[row.kind], alpha=0.18, lw=0)
        if label:
            ax.annotate(row.event, (begin, 1.0), xycoords=("data", "axes fraction"),
                        xytext=(1, 2), textcoords="offset points", fontsize=7,
                        rotation=90, va="bottom", ha="left", color="0.25")  # fmt: skip


def disruption_timeline(
    schedule: pd.DataFrame,
    demand: pd.DataFrame,
    events: pd.DataFrame,
    corridor: str,
    path: Path,
) -> Path:
    """A disrupted day of one corridor: the demand by class per direction (a→b up, b→a down,
    stacked by class) over one panel per policy of its lanes per direction (a→b up, b→a down)
    against the lanes the events leave usable (dashed), every event's window shaded by kind.

    ``schedule`` holds the rows of one evaluation mode (with ``available``), ``demand`` the
    realized day per corridor, direction, class and slot (events' aircraft included) and
    ``events`` the events table as read (:meth:`uamdac.events.Events.frame`)."""
    rows = schedule[schedule["corridor"] == corridor]
    policies = list(dict.fromkeys(rows["policy"]))
    directions = list(dict.fromkeys(rows["direction"]))
    mine = events[events["corridor"] == corridor] if len(events) else events
    sign = {d: 1 if n == 0 else -1 for n, d in enumerate(directions)}
    colours = dict(zip(directions, palette_of("deep", 2), strict=True))
    ratios = [1.4] + [1] * len(policies)
    size = (11, 2.0 + 1.9 * len(policies))
    fig, axes = plt.subplots(len(ratios), 1, figsize=size, sharex=True, squeeze=False,
                             gridspec_kw={"height_ratios": ratios})  # fmt: skip
    axes = axes[:, 0]
    day = demand[demand["corridor"] == corridor]
    classes = list(dict.fromkeys(day["class"]))
    shades = dict(zip(classes, palette_of("muted", len(classes)), strict=True))
    ax = axes[0]
    for direction in directions:
        base = None
        for klass in classes:
            part = day[(day["direction"] == direction) & (day["class"] == klass)]
            if part.empty or not part["aircraft"].any():
                continue
            edges = slot_edges(part)
            values = sign[direction] * part["aircraft"].to_numpy(float)
            low = np.zeros_like(values) if base is None else base
            first = direction == directions[0]
            ax.stairs(low + values, edges, baseline=low, fill=True, color=shades[klass],
                      alpha=0.85, label=klass if first else None)  # fmt: skip
            base = low + values
    ax.axhline(0, color="0.2", lw=0.6)
    ax.set_ylabel(f"aircraft / slot\n↑ {directions[0]}  ↓ {directions[-1]}", fontsize=8)
    ax.legend(loc="upper left", frameon=False, fontsize=8, title="demand by class",
              title_fontsize=8)  # fmt: skip
    _event_windows(ax, mine, label=True)
    ax.grid(alpha=0.3)
    for ax, policy in zip(axes[1:], policies, strict=True):
        for direction in directions:
            part = rows[(rows["policy"] == policy) & (rows["direction"] == direction)]
            edges = slot_edges(part)
            ax.stairs(sign[direction] * part["lanes"].to_numpy(), edges, color=colours[direction],
                      lw=1.6, label=f"lanes {direction}")  # fmt: skip
            if "available" in part:
                ax.stairs(sign[direction] * part["available"].to_numpy(), edges, color="0.3",
                          lw=0.9, ls="--",
                          label="usable lanes (both directions together)"
                          if direction == directions[0] else None)  # fmt: skip
        ax.axhline(0, color="0.2", lw=0.6)
        _event_windows(ax, mine, label=False)
        ax.set_ylabel("lanes", fontsize=8)
        ax.set_title(TITLES.get(policy, policy), fontsize=9, loc="left")
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))
        ax.grid(alpha=0.3)
    hour_axis(axes[-1])
    handles, labels = axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, frameon=False, fontsize=8,
               bbox_to_anchor=(0.5, -0.02))  # fmt: skip
    shaded = dict.fromkeys(mine["kind"]) if len(mine) else {}
    kinds = ", ".join(f"{k} {EVENT_COLOURS[k].replace('tab:', '')}" for k in shaded) or "none"
    modes = ", ".join(dict.fromkeys(rows["mode"])) if "mode" in rows else ""
    fig.suptitle(f"Disrupted day, corridor {corridor} ({modes}; shaded: {kinds})", fontsize=10)
    fig.tight_layout()
    return save(fig, path)
