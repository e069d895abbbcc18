"""The figures of a sweep, from its results table alone: the four-panel lines against the
swept values, one heatmap per metric over two swept keys, and the extra figures a sweep file
asks for by name (:data:`EXTRA_FIGURES`)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.ticker import MaxNLocator

from uamdac.errors import UamdacError
from uamdac.files import safe_name
from uamdac.plots.base import TITLES, Drawing, annotated_heatmap, draw_all, palette_of, save
from uamdac.plots.uncertainty import risk_frontier_sweep
from uamdac.replicates import t975
from uamdac.results import RESULTS
from uamdac.sweep import SWEPT, swept_column

THROUGHPUT = ("passengers_served", "served")
"""The throughput column of the sensitivity figures: served passengers (the paper's Fig. 8),
or served aircraft when the demand has no passengers (``demand=profile`` or ``series``)."""
SENSITIVITY_METRICS = ("throughput", "shortfall", "mean_utilization", "waste")
"""The paper's four panels (Fig. 8): throughput, shortfall, mean utilization, waste."""


def metric_columns(results: pd.DataFrame, metrics: Sequence[str]) -> list[str]:
    """``metrics`` with ``throughput`` resolved to the first :data:`THROUGHPUT` column that the
    table holds with values."""
    present = [c for c in THROUGHPUT if c in results.columns and results[c].notna().any()]
    return [
        (present[0] if present else THROUGHPUT[-1]) if m == "throughput" else m for m in metrics
    ]


def sweep_frame(
    results: pd.DataFrame,
    x: str,
    y: str | None,
    metrics: Sequence[str],
    policy: str | None,
    where: dict[str, str] | None = None,
) -> pd.DataFrame:
    """The values a sweep figure draws: one row per (x, y) with each metric.

    Rows are the finished runs of ``policy`` (every policy when ``y`` is ``policy``) that
    match ``where``; a swept key is read from its ``swept.<key>`` column (the value each run
    set, not a corridor's own), so points are the grid's points. A run's corridors are summed
    (means and rates averaged), and runs that share (x, y) — the replicates, e.g. several
    seeds — are averaged, with their 95 % confidence interval in ``<metric>_ci_low`` and
    ``<metric>_ci_high`` (Student's t; NaN where a point has one run) and the run count in
    ``n``. Raises :class:`UamdacError` naming the column when the rows are ambiguous (a column
    other than corridor still varies, or a swept key that is not a replicate varies within a
    point)."""
    from uamdac.errors import ConfigError

    rows = results[results["status"] != "failed"]
    if "mode" in rows.columns and "mode" not in (where or {}):
        # both evaluation modes sit side by side; draw the one the runs printed
        shown = rows["evaluate.mode"].iloc[0] if "evaluate.mode" in rows else "as_scheduled"
        where = {**(where or {}), "mode": shown}
    for key in [x, *([y] if y else []), *metrics, *(where or {})]:
        if swept_column(rows, key) not in rows.columns:
            raise ConfigError(f"{key}: not a column of {RESULTS}")
    for key, value in (where or {}).items():
        rows = rows[rows[swept_column(rows, key)].astype(str) == str(value)]
    if policy is not None and y != "policy":
        rows = rows[rows["policy"] == policy]
    if rows.empty:
        raise ConfigError(f"no finished rows for policy={policy} where={where or {}}")
    keys = ["run", *(["policy"] if y == "policy" else []), "corridor"]
    repeated = rows[rows.duplicated(keys, keep=False)]
    if not repeated.empty:
        varying = [c for c in repeated.columns if repeated.groupby(keys)[c].nunique().max() > 1]
        varying.sort(key=lambda c: pd.api.types.is_numeric_dtype(rows[c]))  # labels first
        raise ConfigError(
            f"several rows per run and corridor differ in {', '.join(varying[:3])}: choose one "
            f"with --where {varying[0]}=VALUE"
        )
    axes = [x, *([y] if y else [])]
    group = [swept_column(rows, k) for k in axes]
    replicate = results.attrs.get("replicate", [])
    for key in results.attrs.get("swept", []):
        column = swept_column(rows, key)
        if key in (*axes, *replicate, *(where or {})) or column not in rows.columns:
            continue
        if rows.groupby(group)[column].nunique(dropna=False).max() > 1:
            raise ConfigError(
                f"{key} is swept too and is not a replicate: a point would average over its "
                f"values; choose one with --where {key}=VALUE, or declare it in "
                "hydra.sweeper.replicate"
            )
    # a failed run leaves a gap that makes an integer column nullable (Int64): draw floats, so
    # that a failed point is a hole (NaN), not an object the colour map cannot take
    rows = rows.astype({m: float for m in metrics})
    how = {m: ("mean" if m.startswith("mean_") or m.endswith("_rate") else "sum") for m in metrics}
    per_run = rows.groupby([*dict.fromkeys(["run", *group])], sort=True).agg(how)
    points = per_run.groupby(group, sort=True)[list(metrics)]
    frame = points.mean()
    n = points.count().max(axis=1)
    factor = (n.map(lambda k: t975(k - 1)) / np.sqrt(n)).to_numpy(dtype=float)[:, None]
    half = points.std() * factor
    for metric in metrics:
        frame[f"{metric}_ci_low"] = frame[metric] - half[metric]
        frame[f"{metric}_ci_high"] = frame[metric] + half[metric]
    frame["n"] = n
    failed = results[results["status"] == "failed"]
    for key, value in (where or {}).items():  # a failed run has its swept values, no modes
        column = swept_column(failed, key)
        if column in failed.columns and column.startswith(SWEPT):
            failed = failed[failed[column].astype(str) == str(value)]
    holes = failed[group].dropna().drop_duplicates() if set(group) <= set(failed) else None
    if holes is not None and len(holes):  # a failed grid point is a hole, not a missing tick
        index = pd.MultiIndex.from_frame(holes) if len(group) > 1 else pd.Index(holes[group[0]])
        frame = frame.reindex(frame.index.union(index))
    frame = frame.reset_index().rename(columns=dict(zip(group, axes, strict=True)))
    own = {  # corridors that kept a value of their own whatever the sweep set (a network's)
        key: sorted(set(rows.loc[rows[key].astype(str) != rows[column].astype(str), "corridor"]))
        for key, column in zip(axes, group, strict=True)
        if column != key and key in rows.columns
    }
    frame.attrs = {"runs": int(rows["run"].nunique()), "mode": (where or {}).get("mode"),
                   "per_point": int(rows.groupby(group)["run"].nunique().max()),
                   "own": {k: v for k, v in own.items() if v},
                   "failed": int(failed["run"].nunique()) if holes is not None else 0}  # fmt: skip
    return frame


LABELS = {
    "events.lead_minutes": "announcement lead (min)",
    "events.duration_minutes": "closure length (min)",
    "events.mission_flights": "mission flights per slot",
    "policy.class_weights.medical": "C_u of a medical flight",
    "event_cost": "cost of the event (objective)",
    "diverted": "diverted aircraft",
    "class_shortfall.medical": "medical flights not served",
    "class_shortfall.standard": "standard aircraft not served",
    "risk.weight": "risk weight ω",
    "heldout_objective_mean": "held-out mean objective",
    "heldout_objective_cvar": "held-out CVaR of the objective",
    "corridor.lanes": "lanes L",
    "corridor.tau": "flush time τ (slots)",
    "corridor.aircraft_per_lane": "aircraft per lane per slot K",
    "demand.pc": "capture rate p_c",
    "demand.seed": "demand seed",
    "policy.c_u": "C_u",
    "policy.c_s": "C_s",
    "policy.c_w": "C_w",
    "policy": "policy",
    "served": "served aircraft",
    "passengers_served": "served passengers",
    "person_hours_saved": "person-hours saved",
    "mean_door_to_door_minutes": "mean door-to-door (min)",
    "forecast.sigma0": "forecast error σ0",
    "policy.rolling.horizon_slots": "look-ahead H (slots)",
    "shortfall": "shortfall (aircraft)",
    "shortfall_rate": "shortfall rate (%)",
    "waste": "wasted capacity (aircraft-slots)",
    "mean_utilization": "mean utilization (%)",
    "deactivations": "deactivations",
    "activations": "activations",
    "flush_violations": "flush violations",
    "objective": "objective Z",
}
PERCENT = ("mean_utilization", "shortfall_rate")


UNITS = {
    "served": "aircraft / day",
    "passengers_served": "passengers / day",
    "person_hours_saved": "person-hours / day",
    "mean_door_to_door_minutes": "min",
    "shortfall": "aircraft / day",
    "shortfall_rate": "%",
    "waste": "aircraft-slots / day",
    "mean_utilization": "%",
    "deactivations": "count / day",
    "activations": "count / day",
    "flush_violations": "corridor-slots / day",
    "objective": "weighted (C_u, C_s, C_w)",
}
"""The y-axis label of each metric's panel."""


def label(key: str) -> str:
    return LABELS.get(key, key)


def unit(metric: str) -> str:
    return UNITS.get(metric, label(metric))


def _shown(frame: pd.DataFrame, metric: str) -> pd.Series:
    """A metric as drawn: fractions in percent."""
    return frame[metric] * 100 if metric in PERCENT else frame[metric]


def _tick(value: object) -> str:
    return f"{value:g}" if isinstance(value, float) else TITLES.get(str(value), str(value))


def _whole(values: pd.Series | pd.DataFrame) -> bool:
    """Whether every (non-missing) value is a whole number: counts, not rates."""
    values = np.asarray(values, dtype=float)
    values = values[~np.isnan(values)]
    return bool(values.size) and bool(np.allclose(values, np.round(values)))


CROWDED = 0.08
"""Swept values closer than this share of their range are drawn evenly spaced instead."""


def _x_positions(values: Sequence[object]) -> tuple[dict[object, float], bool]:
    """Where each swept value sits on the x axis, and whether the spacing is even instead of
    proportional: numbers sit at their value unless two are so close that their tick labels
    would collide (``C_s`` = 0, 0.05, 0.1, 0.5, 1); anything else is evenly spaced."""
    numeric = all(isinstance(v, int | float | np.number) and not isinstance(v, bool)
                  for v in values)  # fmt: skip
    if numeric:
        at = np.asarray(values, dtype=float)
        span = at[-1] - at[0] if len(at) > 1 else 0.0
        if len(at) < 3 or np.diff(at).min() >= CROWDED * span:
            return {v: float(v) for v in values}, False
    return {v: float(n) for n, v in enumerate(values)}, True


def sweep_lines(
    frame: pd.DataFrame,
    x: str,
    y: str | None,
    metrics: Sequence[str],
    title: str,
    path: Path,
    paper: dict[str, list[tuple[object, object, float]]] | None = None,
) -> Path:
    """One panel per metric against ``x``, one line per value of ``y`` (the paper's Fig. 8).
    A whole-number metric gets whole-number ticks; ``paper`` (metric -> (y, x, value)) is
    drawn as black-edged diamonds in the line's colour."""
    ncols = 2 if len(metrics) > 1 else 1
    nrows = int(np.ceil(len(metrics) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.2 * ncols, 3.9 * nrows), squeeze=False)
    groups = list(frame.groupby(y, sort=True)) if y else [(None, frame)]
    if y == "policy":
        order = {name: n for n, name in enumerate(TITLES)}
        groups.sort(key=lambda group: order.get(group[0], len(order)))
    palette = palette_of("viridis" if y != "policy" else "deep", len(groups))
    xs = sorted(frame[x].unique())
    position, even = _x_positions(xs)
    colour_of = {value: colour for colour, (value, _) in zip(palette, groups, strict=True)}
    for ax, metric in zip(axes.flat, metrics, strict=False):
        for colour, (value, part) in zip(palette, groups, strict=True):
            part = part.sort_values(x)
            at = part[x].map(position)
            ax.plot(at, _shown(part, metric), marker="o", ms=4, lw=1.6,
                    color=colour, label=_tick(value) if y else None)  # fmt: skip
            low = f"{metric}_ci_low"
            if low in part and part[low].notna().any():  # replicates: their 95 % interval
                scale = 100 if metric in PERCENT else 1
                ax.fill_between(at, scale * part[low], scale * part[f"{metric}_ci_high"],
                                color=colour, alpha=0.18, lw=0)  # fmt: skip
        for at, where, value in (paper or {}).get(metric, []):
            if where in position:
                shown = 100 * value if metric in PERCENT else value
                ax.scatter([position[where]], [shown], marker="D", s=36, zorder=5,
                           color=colour_of.get(at, "white"), edgecolors="black",
                           label="paper" if at is None else None)  # fmt: skip
        ax.set_ylabel(unit(metric))
        ax.set_xticks([position[v] for v in xs], [_tick(v) for v in xs])
        ax.set_xlabel(label(x) + (" (evenly spaced)" if even else ""))
        shown = _shown(frame, metric).dropna()
        if _whole(shown):
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))
            if shown.min() == shown.max():  # a flat line (e.g. no flush violation anywhere)
                ax.set_ylim(shown.min() - 1, shown.max() + 1)
        ax.set_title(label(metric), fontsize=10)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(metrics) :]:
        ax.set_visible(False)
    if y:
        handles, labels = axes.flat[0].get_legend_handles_labels()
        if paper:
            handles.append(plt.Line2D([], [], marker="D", ls="", color="white",
                                      markeredgecolor="black"))  # fmt: skip
            labels.append("paper")
        fig.legend(handles, labels, title=label(y), loc="center left", frameon=False,
                   bbox_to_anchor=(1.0, 0.5))  # fmt: skip
    fig.suptitle(title)
    fig.tight_layout()
    return save(fig, path)


def sweep_heatmap(frame: pd.DataFrame, x: str, y: str, metric: str, title: str, path: Path) -> Path:
    """``metric`` over the (x, y) grid, each cell annotated, y increasing upward."""
    grid = frame.assign(value=_shown(frame, metric)).pivot(index=y, columns=x, values="value")
    grid = grid.sort_index(ascending=False)
    longest = max(len(line) for line in title.splitlines())  # room for the title and the bar
    width = max(4.5, 1.0 + 0.9 * grid.shape[1], 2.0 + 0.075 * longest)
    fig, ax = plt.subplots(figsize=(width, 1.2 + 0.45 * grid.shape[0]))
    bad = metric in ("shortfall", "shortfall_rate", "waste", "deactivations", "flush_violations")
    # three significant digits, but never in e-notation for values in the hundreds or more
    whole = _whole(grid) or metric in PERCENT or float(np.nanmax(np.abs(grid.to_numpy()))) >= 100
    annotated_heatmap(ax, grid, "magma_r" if bad else "viridis", ".0f" if whole else ".3g",
                      bar=label(metric))  # fmt: skip
    ax.set_xticklabels([_tick(v) for v in grid.columns])
    ax.set_yticklabels([_tick(v) for v in grid.index], rotation=0)
    ax.set_xlabel(label(x))
    ax.set_ylabel(label(y))
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return save(fig, path)


def check_figure_options(
    finished: pd.DataFrame, x: str, y: str | None, metrics: Sequence[str], policy: str | None
) -> None:
    """Refuse option combinations that cannot draw one figure, in one line naming them: the
    same column on two axes or as a metric, a metric that is not a number, a policy that did
    not run, ``--policy`` beside ``--y policy`` (which draws every policy)."""
    if y is not None and y == x:
        raise UamdacError(f"--x and --y are both {x!r}: choose two different columns")
    for metric in metrics:
        if metric in (x, y):
            raise UamdacError(f"--metric {metric!r} is also the {'--x' if metric == x else '--y'} "
                              "axis: a metric is drawn against other columns")  # fmt: skip
        if metric in finished.columns and not pd.api.types.is_numeric_dtype(finished[metric]):
            raise UamdacError(f"--metric {metric!r}: not a numeric column of {RESULTS}")
    if y == "policy" and policy is not None:
        raise UamdacError(f"--policy {policy!r} with --y policy: the lines are every policy")
    ran = list(dict.fromkeys(finished["policy"]))
    if policy is not None and policy not in ran:
        raise UamdacError(f"--policy {policy!r} did not run in this sweep (ran: {', '.join(ran)})")


def write_sweep_figures(
    results: pd.DataFrame,
    outdir: Path,
    x: str | None = None,
    y: str | None = None,
    metrics: Sequence[str] | None = None,
    policy: str | None = None,
    where: dict[str, str] | None = None,
    workers: int = 1,
) -> list[Path]:
    """The sweep figures of a results table: the four-panel lines (``sweep_lines.png``) and,
    over two swept keys, one heatmap per metric (``heatmap_<metric>.png``), drawn on up to
    ``workers`` processes (:func:`draw_all`).

    Unset options (``where`` included) come from the sweep's ``hydra.sweeper.figures``
    (stored in the table), else
    from the swept keys in the order they were typed: x the first, y the second (or one line
    per policy when only one key was swept and several policies ran)."""
    spec = results.attrs.get("figures", {})
    swept = list(results.attrs.get("swept", []))
    x = x or spec.get("x") or (swept[0] if swept else None)
    if x is None:
        raise UamdacError("no swept key to draw against: choose one with --x")
    finished = results[results["status"] != "failed"]
    if finished.empty:
        raise UamdacError(f"no finished run in {RESULTS}: every run failed")
    several = finished["policy"].nunique() > 1
    replicate = results.attrs.get("replicate", [])  # averaged over, never an axis by default
    rest = [k for k in swept if k != x and k not in replicate]
    y = y or spec.get("y") or (rest[0] if rest else ("policy" if several else None))
    metrics = metric_columns(results, metrics or spec.get("metrics") or SENSITIVITY_METRICS)
    policy = policy or spec.get("policy")
    where = where or spec.get("where")
    check_figure_options(finished, x, y, metrics, policy)
    if policy is None and y != "policy":
        policy = "dynamic" if "dynamic" in set(finished["policy"]) else finished["policy"].iloc[0]
    frame = sweep_frame(results, x, y, metrics, policy, where)
    who = "Every policy" if y == "policy" else TITLES.get(policy, policy)
    over = label(x) + (f" × {label(y)}" if y and y != "policy" else "")
    points = frame.attrs["per_point"]
    mean = f", mean and 95 % CI of {points} runs per point" if points > 1 else ""
    filters = "".join(f", {k}={v}" for k, v in (where or {}).items() if k != "mode")
    failed = f", {frame.attrs['failed']} failed: holes" if frame.attrs["failed"] else ""
    shown = f" ({frame.attrs['mode'] or 'one mode'}, {frame.attrs['runs']} runs{failed})"
    for key, corridors in frame.attrs["own"].items():
        shown += (
            f"\n{', '.join(corridors)} kept {'its' if len(corridors) == 1 else 'their'} own {key}"
        )
    lines = outdir / "sweep_lines.png"
    title = f"{who}, sweep over {over}{filters}{mean}{shown}"
    # the costs order the two drawing processes' queue (draw_all): the four-panel lines, about
    # three heatmaps on the card sweep (0.6 s against 0.19 s), are taken first
    drawings = [Drawing(lines, 3.2, lambda: sweep_lines(frame, x, y, metrics, title, lines))]
    if y and y != "policy" and frame[y].nunique() > 1:
        for metric in metrics:
            title_m = f"{who}: {label(metric)}{filters}{mean}{shown}"
            path = outdir / f"heatmap_{safe_name(metric)}.png"
            drawings.append(Drawing(path, 1.0, lambda m=metric, t=title_m, p=path:
                                    sweep_heatmap(frame, x, y, m, t, p)))  # fmt: skip
    for name in spec.get("extra", []):
        if name not in EXTRA_FIGURES:
            raise UamdacError(
                f"hydra.sweeper.figures.extra: unknown figure {name!r}; "
                f"choose from {', '.join(EXTRA_FIGURES)}"
            )
        path = outdir / f"{name}.png"
        drawings.append(Drawing(path, 2.0, lambda n=name, p=path: EXTRA_FIGURES[n](results, p)))
    return draw_all(drawings, workers)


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
    shade = dict(zip(horizons, palette_of("viridis", len(horizons)), strict=True))
    slot_minutes = rows["horizon.slot_minutes"].iloc[0] if "horizon.slot_minutes" in rows else 0
    span = float(rolling[error].max() - rolling[error].min()) or 1.0
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    panels = [("shortfall", "shortfall (aircraft)"), ("deactivations", "deactivations")]
    for ax, (column, title) in zip(axes, panels, strict=True):
        ax.set_ylabel(unit(column))
        for n, h in enumerate(horizons):
            stats = rolling[rolling[lines] == h].groupby(error)[column].agg(["mean", "min", "max"])
            x = stats.index.to_numpy(float) + (n - (len(horizons) - 1) / 2) * 0.012 * span
            hours = f" ({h * slot_minutes / 60:g} h)" if slot_minutes else ""
            ax.errorbar(
                x, stats["mean"], yerr=[stats["mean"] - stats["min"], stats["max"] - stats["mean"]],
                fmt="o-", ms=4, capsize=3, color=shade[h], label=f"rolling, H = {h}{hours}",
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
    count = rows["run"].nunique() if "run" in rows else len(runs.drop_duplicates(keys))
    fig.suptitle(f"Rolling horizon under forecast error{more} (mean over seeds, bar = range; "
                 f"as_scheduled, {count} runs)")  # fmt: skip
    fig.tight_layout()
    return save(fig, path)


def policy_heatmaps(results: pd.DataFrame, path: Path) -> Path:
    """One heatmap per policy (columns) and per figure metric (rows, the sweep's first two)
    over its x and y swept keys, each metric on one colour scale (``sweep=warning``: what
    warning is worth to each policy; ``sweep=priority``: each policy's shortfall by class)."""
    spec = results.attrs.get("figures", {})
    x, y = spec["x"], spec["y"]
    metrics = metric_columns(results, spec.get("metrics") or ["objective"])[:2]
    finished = results[results["status"] != "failed"]
    policies = list(dict.fromkeys(finished["policy"]))
    first = None
    fig = None
    for row, metric in enumerate(metrics):
        grids = {}
        for policy in policies:
            frame = sweep_frame(results, x, y, [metric], policy, spec.get("where"))
            values = frame.assign(value=_shown(frame, metric))
            grids[policy] = values.pivot(index=y, columns=x, values="value").sort_index(
                ascending=False
            )
        if fig is None:
            first = next(iter(grids.values()))
            size = (1.2 + (0.9 * first.shape[1] + 0.8) * len(policies),
                    0.6 + (1.0 + 0.45 * first.shape[0]) * len(metrics))  # fmt: skip
            fig, axes = plt.subplots(len(metrics), len(policies), figsize=size, squeeze=False,
                                     sharey=True)  # fmt: skip
        numbers = np.concatenate([g.to_numpy().ravel() for g in grids.values()])
        low, high = float(np.nanmin(numbers)), float(np.nanmax(numbers))
        whole = all(_whole(g) for g in grids.values()) or max(abs(low), abs(high)) >= 100
        for n, (ax, (policy, grid)) in enumerate(zip(axes[row], grids.items(), strict=True)):
            last = n == len(policies) - 1
            annotated_heatmap(
                ax,
                grid,
                "magma_r",
                ".0f" if whole else ".3g",
                bar=label(metric) if last else None,
                vmin=low,
                vmax=high,
            )
            ax.set_xticklabels([_tick(v) for v in grid.columns])
            ax.set_yticklabels([_tick(v) for v in grid.index], rotation=0)
            ax.set_xlabel(label(x) if row == len(metrics) - 1 else "")
            ax.set_ylabel(label(y) if n == 0 else "")
            ax.set_title(f"{TITLES.get(policy, policy)}: {label(metric)}", fontsize=8)
    mode = finished["evaluate.mode"].iloc[0] if "evaluate.mode" in finished else "as_scheduled"
    fig.suptitle(f"Per policy ({mode}, {finished['run'].nunique()} runs)", fontsize=10)
    fig.tight_layout()
    return save(fig, path)


EXTRA_FIGURES = {
    "forecast_degradation": forecast_degradation,
    "policy_heatmaps": policy_heatmaps,
    "risk_frontier": risk_frontier_sweep,
}
"""Figures a sweep file can ask for by name in ``hydra.sweeper.figures.extra``."""
