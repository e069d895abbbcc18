"""The network map: vertiports, regions and corridors on lon/lat axes, drawn from the network's
tables alone (no map tiles)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from uamdac.plots.base import palette_of, save

if TYPE_CHECKING:
    from uamdac.network import Network


LABEL_AT = (0.5, 0.35, 0.65, 0.25, 0.75)
"""Where along a corridor (from its a end) the map may write its label, in order of
preference: the first spot at least ``LABEL_GAP`` degrees from every label already written."""
LABEL_GAP = 0.15


def network_map(
    network: Network,
    demand: pd.DataFrame,
    path: Path,
    utilization: dict[str, float] | None = None,
    policy: str = "",
) -> Path:
    """The network on lon/lat axes: vertiports as points (one colour per region), each
    corridor a line between its regions' vertiport centroids whose width is the day's demand
    (aircraft, both directions), labelled with its name and that count. No map tiles: the
    points are the geography. With ``utilization`` (region -> peak terminal operations /
    ops_per_slot under ``policy``) each finite region's centroid is a larger square coloured
    by it and labelled with the percentage."""
    fig, ax = plt.subplots(figsize=(8.5, 8.0))
    palette = dict(zip(network.region_ids, palette_of("deep", len(network.regions)),
                       strict=True))  # fmt: skip
    daily = demand.groupby("corridor")["aircraft"].sum()
    most = max(float(daily.max()) if len(daily) else 0.0, 1.0)
    placed: list[tuple[float, float]] = []
    for link in network.corridors:
        (lat_a, lon_a), (lat_b, lon_b) = network.centroid(link.a), network.centroid(link.b)
        aircraft = int(daily.get(link.corridor, 0))
        ax.plot([lon_a, lon_b], [lat_a, lat_b], color="0.35", alpha=0.55, solid_capstyle="round",
                lw=1.0 + 14.0 * aircraft / most, zorder=1)  # fmt: skip
        spots = [(lon_a + f * (lon_b - lon_a), lat_a + f * (lat_b - lat_a)) for f in LABEL_AT]
        at = max(spots, key=lambda p: min((np.hypot(p[0] - q[0], p[1] - q[1]) for q in placed),
                                          default=np.inf) > LABEL_GAP)  # fmt: skip
        placed.append(at)
        ax.annotate(f"{link.corridor}\n{aircraft:,} aircraft/day", at, ha="center", va="center",
                    fontsize=8, zorder=4, bbox={"boxstyle": "round,pad=0.25", "fc": "white",
                                                "ec": "0.6", "alpha": 0.9})  # fmt: skip
    for region in network.regions:
        mine = network.port_region == region.region
        legend = f"{region.region}: {region.name} ({int(mine.sum())} vertiports)"
        ax.scatter(network.port_lon[mine], network.port_lat[mine], s=28, zorder=3,
                   color=palette[region.region], edgecolor="white", linewidth=0.6,
                   label=legend)  # fmt: skip
        lat, lon = network.centroid(region.region)
        ax.scatter([lon], [lat], marker="s", s=60, color=palette[region.region], zorder=2,
                   edgecolor="black", linewidth=0.8)  # fmt: skip
        if utilization and region.region in utilization:
            peak = utilization[region.region]
            shown = ax.scatter([lon], [lat], marker="s", s=260, c=[peak], cmap="OrRd", vmin=0,
                               vmax=1, zorder=5, edgecolor="black", linewidth=1.0)  # fmt: skip
            ax.annotate(f"peak {peak:.0%}", (lon, lat), xytext=(0, -16), textcoords="offset points",
                        ha="center", fontsize=8, zorder=6)  # fmt: skip
    ax.set_aspect(1.0 / np.cos(np.radians(float(network.port_lat.mean()))))
    ax.margins(0.08)
    ax.set_xlabel("longitude (°)")
    ax.set_ylabel("latitude (°)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8, frameon=True, title="regions (square: corridor end)",
              title_fontsize=8)  # fmt: skip
    title = f"Network {network.name}: corridors drawn as wide as the day's demand"
    if utilization:
        fig.colorbar(shown, ax=ax, shrink=0.5, label=f"peak terminal utilization ({policy})")
        title += "\nlarge squares: peak terminal operations / ops_per_slot"
    ax.set_title(title)
    fig.tight_layout()
    return save(fig, path)
