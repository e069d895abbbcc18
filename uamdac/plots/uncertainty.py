"""The figures of planning under uncertainty (docs/uncertainty.md): every policy's held-out
distribution (``out_of_sample.png``) and the stochastic plan's risk frontier
(``risk_frontier.png``, of a run's ``risk.frontier`` or of ``sweep=risk``)."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from uamdac.plots.base import TITLES, palette_of, save
from uamdac.risk import cvar


def out_of_sample(
    scores: pd.DataFrame, alpha: float, path: Path, realized: dict[str, float] | None = None
) -> Path:
    """The held-out distribution of every policy's objective (one mode's rows of
    ``scenario_scores``): a box per policy (quartiles, whiskers at P5 and P95, the scenarios
    beyond them as dots), its mean (diamond) and CVaR_alpha (triangle), and where given the
    policy's objective on the realized day (cross)."""
    policies = list(dict.fromkeys(scores["policy"]))
    data = [scores.loc[scores["policy"] == p, "objective"].to_numpy(float) for p in policies]
    fig, ax = plt.subplots(figsize=(9, 0.55 * len(policies) + 1.8))
    colours = palette_of("deep", len(policies))
    rows = np.arange(len(policies))[::-1]
    boxes = ax.boxplot(data, positions=rows, orientation="horizontal", whis=(5, 95), widths=0.55,
                       patch_artist=True, flierprops={"marker": ".", "ms": 3, "alpha": 0.5},
                       medianprops={"color": "black"})  # fmt: skip
    for box, colour in zip(boxes["boxes"], colours, strict=True):
        box.set_facecolor((*colour, 0.35))
    tail = [cvar(values, alpha) for values in data]
    for row, values in zip(rows, data, strict=True):
        ax.scatter(values.mean(), row, marker="D", color="black", s=26, zorder=5,
                   label="mean" if row == rows[0] else None)  # fmt: skip
    ax.scatter(tail, rows, marker="^", color="firebrick", s=40, zorder=5,
               label=f"CVaR {alpha:g} (mean of the worst {1 - alpha:.0%})")  # fmt: skip
    if realized:
        known = [(realized[p], r) for p, r in zip(policies, rows, strict=True) if p in realized]
        ax.scatter(*zip(*known, strict=True), marker="x", color="tab:blue", s=40, zorder=6,
                   label="the realized day")  # fmt: skip
    ax.set_yticks(rows, [TITLES.get(p, p) for p in policies])
    ax.set_xlabel("objective (1) on a held-out scenario (weighted)")
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, frameon=False)
    mode = scores["mode"].iloc[0] if "mode" in scores else ""
    count = len(data[0])
    ax.set_title(f"Out of sample: every policy's lanes on {count} held-out scenarios "
                 f"({mode}; box = quartiles, whiskers P5-P95)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    return save(fig, path)


def risk_frontier(
    points: pd.DataFrame,
    alpha: float,
    path: Path,
    lines: str | None = None,
    title: str = "",
    heading: str = "",
) -> Path:
    """Expected objective against CVaR_alpha of the stochastic plan as omega goes 0 -> 1
    (``points``: omega, expected, cvar; one line per value of ``lines`` if given), each point
    labelled with its omega (``heading`` names ``lines`` in the panel titles). Down and to the
    left is better; a point's slope to its neighbour is the price of tail risk in expected
    cost."""
    groups = [(None, points)] if lines is None else list(points.groupby(lines, sort=True))
    fig, axes = plt.subplots(1, len(groups), figsize=(5.2 * len(groups) + 1.0, 4.4), squeeze=False)
    colours = palette_of("viridis", len(groups) + 1)
    for ax, colour, (key, frame) in zip(axes[0], colours, groups, strict=False):
        frame = frame.sort_values("omega")
        ax.plot(frame["cvar"], frame["expected"], "o-", color=colour, ms=5)
        for n, (omega, x, y) in enumerate(
            zip(frame["omega"], frame["cvar"], frame["expected"], strict=True)
        ):  # alternate sides, so close points keep readable labels
            ax.annotate(f"ω={omega:g}", (x, y), textcoords="offset points",
                        xytext=(6, 4) if n % 2 == 0 else (-30, -11), fontsize=7)  # fmt: skip
        ax.set_xlabel(f"CVaR {alpha:g} of objective (1): the mean of the worst {1 - alpha:.0%}")
        ax.set_ylabel("expected objective (1)")
        ax.grid(alpha=0.3)
        ax.margins(0.15)
        ax.ticklabel_format(useOffset=False, style="plain")
        if key is not None:
            ax.set_title(f"{heading or lines}: {key}", fontsize=9)
    fig.suptitle(title or "Risk frontier of the stochastic plan", fontsize=10)
    fig.tight_layout()
    return save(fig, path)


def risk_frontier_sweep(results: pd.DataFrame, path: Path) -> Path:
    """``sweep=risk``'s frontier: the stochastic plan's held-out expected objective against
    its held-out CVaR per run (corridors summed: exact for one corridor, an upper bound of the
    network's CVaR for several), averaged over any other swept key, one panel per forecast
    sigma0 and a point per risk.weight."""
    rows = results[(results["status"] != "failed") & (results["policy"] == "stochastic")]
    rows = rows[rows["mode"] == "as_scheduled"]
    per_run = rows.groupby(["run", "risk.weight", "forecast.sigma0"], sort=True)[
        ["heldout_objective_mean", "heldout_objective_cvar"]
    ].sum()
    points = per_run.groupby(["risk.weight", "forecast.sigma0"]).mean().reset_index()
    points = points.rename(columns={"risk.weight": "omega", "heldout_objective_mean": "expected",
                                    "heldout_objective_cvar": "cvar"})  # fmt: skip
    alpha = float(rows["risk.alpha"].iloc[0])
    count = rows["run"].nunique()
    return risk_frontier(points, alpha, path, "forecast.sigma0",
                         f"Risk frontier of the stochastic plan on held-out scenarios "
                         f"({count} runs)", "forecast error σ0")  # fmt: skip
