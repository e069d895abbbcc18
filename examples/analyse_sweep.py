"""A worked example: analyse a sweep's ``results.parquet`` with pandas and seaborn.

Run a sweep, then point this script at its folder::

    uamdac -m corridor.lanes=2,4,6 demand.pc=0.2,0.3 "policy.names=[dynamic,greedy,fixed_split]"
    python examples/analyse_sweep.py multirun/<date>/<time> --out analysis

It writes three figures into ``--out`` and prints the tables behind them:

* ``heatmap_shortfall.png``: the dynamic policy's shortfall over lanes × capture rate;
* ``lines_by_metric.png``: shortfall, waste, utilization and deactivations against the lane
  count, one panel per metric and capture rate, one line per policy;
* ``policy_comparison.png``: each baseline's waste and deactivations relative to the dynamic
  policy's on the same grid point.

Every row of ``results.parquet`` is one (run, evaluation mode, policy, corridor); the columns
are documented on the docs' "Columns" page, and the file's metadata names the code version
that made it (``uamdac.provenance.from_parquet``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import pandas as pd
import pyarrow.parquet as pq
import seaborn as sns

METRICS = {
    "shortfall": "shortfall (aircraft / day)",
    "waste": "wasted capacity (aircraft-slots / day)",
    "mean_utilization": "mean utilization (%)",
    "deactivations": "deactivations / day",
}


def load(sweep: Path) -> pd.DataFrame:
    """The finished runs in the printed evaluation mode, one row per (run, policy): the
    corridors of a run summed (utilization averaged), utilization in percent."""
    results = pd.read_parquet(sweep / "results.parquet")
    rows = results[results["status"] != "failed"]
    mode = rows["evaluate.mode"].iloc[0]  # the mode the runs printed; both are in the table
    rows = rows[rows["mode"] == mode]
    keys = ["run", "policy", "corridor.lanes", "demand.pc"]
    per_run = rows.groupby(keys, observed=True).agg(
        shortfall=("shortfall", "sum"),
        waste=("waste", "sum"),
        deactivations=("deactivations", "sum"),
        mean_utilization=("mean_utilization", "mean"),
    )
    per_run["mean_utilization"] *= 100
    out = per_run.reset_index()
    out["policy"] = out["policy"].astype(str)
    out.attrs["mode"] = mode
    return out


def provenance(sweep: Path) -> dict:
    """The record uamdac stores in the parquet metadata (code version, libraries, times)."""
    metadata = pq.read_schema(sweep / "results.parquet").metadata or {}
    text = metadata.get(b"uamdac.provenance")
    return json.loads(text) if text else {}


def heatmap(runs: pd.DataFrame, out: Path) -> Path:
    grid = runs[runs["policy"] == "dynamic"].pivot_table(
        index="demand.pc", columns="corridor.lanes", values="shortfall", aggfunc="mean"
    )
    grid = grid.sort_index(ascending=False)
    print("dynamic shortfall (aircraft / day), p_c × L:\n" + grid.to_string() + "\n")
    fig, ax = plt.subplots(figsize=(1.5 + 1.1 * grid.shape[1], 1.3 + 0.6 * grid.shape[0]))
    sns.heatmap(grid, annot=True, fmt=".0f", cmap="rocket_r", linewidths=0.5, ax=ax,
                cbar_kws={"label": "shortfall (aircraft / day)"})  # fmt: skip
    ax.set_xlabel("lanes L")
    ax.set_ylabel("capture rate p_c")
    ax.set_title(f"Dynamic (MILP) shortfall ({runs.attrs['mode']}, {runs['run'].nunique()} runs)")
    fig.tight_layout()
    path = out / "heatmap_shortfall.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def lines(runs: pd.DataFrame, out: Path) -> Path:
    long = runs.melt(
        id_vars=["policy", "corridor.lanes", "demand.pc"],
        value_vars=list(METRICS),
        var_name="metric",
        value_name="value",
    )
    grid = sns.relplot(data=long, x="corridor.lanes", y="value", hue="policy", row="metric",
                       col="demand.pc", kind="line", marker="o", height=2.3, aspect=1.5,
                       facet_kws={"sharey": "row", "margin_titles": True})  # fmt: skip
    for (metric, _), ax in grid.axes_dict.items():
        ax.set_ylabel(METRICS[metric])
    grid.set_axis_labels("lanes L", None)
    grid.set_titles(row_template="", col_template="p_c = {col_name}")
    grid.figure.suptitle(
        f"Every policy against the lane count ({runs.attrs['mode']}, {runs['run'].nunique()} runs)",
        y=1.01,
    )
    path = out / "lines_by_metric.png"
    grid.savefig(path, dpi=110)
    plt.close(grid.figure)
    return path


def policy_comparison(runs: pd.DataFrame, out: Path) -> Path:
    """Each baseline's waste and deactivations divided by the dynamic policy's on the same
    grid point (the paper's headline: several times less waste, far fewer reconfigurations)."""
    point = ["corridor.lanes", "demand.pc"]
    dynamic = runs[runs["policy"] == "dynamic"].set_index(point)[["waste", "deactivations"]]
    others = runs[runs["policy"] != "dynamic"].set_index(point)
    ratios = (
        others[["waste", "deactivations"]]
        .div(dynamic.clip(lower=1))
        .assign(policy=others["policy"])
    )
    long = ratios.reset_index().melt(
        id_vars=["policy", *point], value_vars=["waste", "deactivations"], var_name="metric"
    )
    summary = long.groupby(["metric", "policy"])["value"].describe()[["mean", "min", "max"]]
    print("baseline / dynamic on the same grid point:\n" + summary.round(2).to_string() + "\n")
    fig, ax = plt.subplots(figsize=(7, 3.6))
    sns.barplot(data=long, x="metric", y="value", hue="policy", errorbar=("pi", 100), ax=ax)
    ax.axhline(1, color="black", lw=1, ls="--", label="= dynamic")
    ax.set_xlabel("")
    ax.set_ylabel("baseline / dynamic (ratio)")
    ax.set_title(f"Baselines against the dynamic policy, bar = range over {len(dynamic)} points")
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    path = out / "policy_comparison.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweep", type=Path, help="a sweep folder holding results.parquet")
    parser.add_argument("--out", type=Path, default=Path("analysis"), help="figure folder")
    args = parser.parse_args(argv)
    if not (args.sweep / "results.parquet").is_file():
        print(f"analyse_sweep: error: {args.sweep}: no results.parquet", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    info = provenance(args.sweep)
    print(f"made by uamdac {info.get('uamdac', '?')} at commit {info.get('git_commit', '?')}\n")
    runs = load(args.sweep)
    paths = [heatmap(runs, args.out), lines(runs, args.out), policy_comparison(runs, args.out)]
    print("figures:", ", ".join(str(p) for p in paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
