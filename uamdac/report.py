"""``make paper`` (``python -m uamdac.report``): the paper's Results section in one command.

Runs, through the real command line, the four-policy comparison (L = 6, K = 6, τ = 2,
p_c = 0.3), the ``lanes`` sweep and the ``sensitivity`` sweep into ``outputs/paper/``, then
writes ``REPORT.md``: every number the Results section quotes beside ours with the ratio,
and every data figure of the paper regenerated under ``figures/``. The paper's numbers are
compared with the paper's own convention (``mode = as_scheduled``); a short table adds what
flush enforcement changes. A number whose column is missing from the tables (e.g. passengers
on an aircraft-only demand) is reported as missing, never stood in for.

The sweeps run into fixed folders, so running ``make paper`` again resumes them (finished runs
whose config and code are unchanged are skipped); delete ``outputs/paper`` for a fresh run.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd

from uamdac.errors import OneLineParser
from uamdac.files import unwritable

PAPER_MODE = "as_scheduled"
"""The evaluation mode of the paper's numbers (flush-blind baselines scored as written)."""
PASSENGERS_SERVED = "passengers_served"
PERSON_HOURS_SAVED = "person_hours_saved"
MEAN_TRIP_MINUTES = "mean_door_to_door_minutes"
NO_UAM_MINUTES = "mean_door_to_door_minutes_no_uam"
PAPER_PASSENGERS = {
    # column of the dynamic row of metrics.parquet -> (what, paper value); DESIGN Calibration
    "passengers_captured": ("captured passengers / day", 14241),
    "passengers_spilled_dispatch": ("spilled at dispatch", 5113),
    NO_UAM_MINUTES: ("no-UAM mean trip minutes", 89.9),
}

POLICIES = ("dynamic", "greedy", "fixed_asymmetric", "fixed_split")
BASELINE_WASTE = (2334, 2757)
BASELINE_UTILIZATION = (0.36, 0.48)
PAPER_COMPARISON = {
    # §Comparison with Baselines and Fig. 7; the paper gives the baselines' waste and
    # utilization as one range over the three of them.
    "dynamic": {
        "shortfall": 299,
        "shortfall_rate": 0.131,
        "waste": 477,
        "deactivations": 22,
        "mean_utilization": 0.67,
        "served": 1983,
    },
    "greedy": {
        "shortfall": 296,
        "shortfall_rate": 0.130,
        "waste": BASELINE_WASTE,
        "deactivations": 75,
        "mean_utilization": BASELINE_UTILIZATION,
        "served": 1986,
    },
    "fixed_asymmetric": {
        "shortfall": 346,
        "shortfall_rate": 0.152,
        "waste": BASELINE_WASTE,
        "deactivations": 6,
        "mean_utilization": BASELINE_UTILIZATION,
        "served": 1936,
    },
    "fixed_split": {
        "shortfall": 719,
        "shortfall_rate": 0.315,
        "waste": BASELINE_WASTE,
        "deactivations": 0,
        "mean_utilization": BASELINE_UTILIZATION,
    },
}
PAPER_SOLVE_SECONDS = 0.043
PAPER_PERSON_HOURS = {2: 2610, 4: 3910, 6: 4480, 8: 4530, 10: 4610}
"""Fig. 5: 2,610 at L=2, then +1,300, +570, +50, +80 person-hours per two lanes."""
PAPER_TRIP_MINUTES_L10 = 70.5
PAPER_SENSITIVITY = [
    # (what, p_c, L, column, paper value), §Sensitivity Analysis
    ("served passengers", 0.1, 2, PASSENGERS_SERVED, 2076),
    ("served passengers", 0.1, 6, PASSENGERS_SERVED, 2668),
    ("served passengers", 0.8, 2, PASSENGERS_SERVED, 5236),
    ("served passengers", 0.8, 10, PASSENGERS_SERVED, 22572),
    ("shortfall (first zero)", 0.1, 6, "shortfall", 0),
    ("shortfall (first zero)", 0.2, 10, "shortfall", 0),
    ("mean utilization", 0.8, 10, "mean_utilization", 0.88),
    ("waste", 0.1, 6, "waste", 401),
    ("waste", 0.1, 8, "waste", 401),
    ("waste", 0.1, 10, "waste", 401),
]
LABELS = {
    "shortfall": "shortfall (aircraft)",
    "shortfall_rate": "shortfall rate",
    "waste": "waste (aircraft-slots)",
    "deactivations": "deactivations",
    "mean_utilization": "mean utilization",
    "served": "served aircraft",
}


def paper_rows(path: Path) -> pd.DataFrame:
    """A metrics or results table's rows in the paper's evaluation mode."""
    frame = pd.read_parquet(path)
    return frame[frame["mode"] == PAPER_MODE] if "mode" in frame.columns else frame


def uamdac(*args: str) -> str | None:
    """Run ``python -m uamdac`` (progress shown as it runs); the error line, or None."""
    print(f"$ python -m uamdac {' '.join(args)}", flush=True)
    proc = subprocess.run(
        [sys.executable, "-m", "uamdac", *args], stderr=subprocess.PIPE, text=True
    )
    if proc.returncode == 0:
        return None
    lines = proc.stderr.strip().splitlines()
    return lines[-1] if lines else f"exit code {proc.returncode}"


def number(value: float, key: str = "") -> str:
    if key in ("shortfall_rate", "mean_utilization"):
        return f"{100 * value:.1f} %"
    if key == "seconds":
        return f"{value:.3f} s"
    if "minutes" in key:
        return f"{value:.1f}"
    return f"{value:,.0f}" if float(value).is_integer() or abs(value) >= 100 else f"{value:.3g}"


def ratio(ours: float, paper: float | tuple[float, float]) -> str:
    if isinstance(paper, tuple):
        return f"{ours / paper[1]:.2f}–{ours / paper[0]:.2f}"
    if paper == 0:
        return "= 0" if ours == 0 else "(paper 0)"
    return f"{ours / paper:.2f}"


def paper_text(paper: float | tuple[float, float], key: str) -> str:
    if isinstance(paper, tuple):
        return f"{number(paper[0], key)}–{number(paper[1], key)} (baselines)"
    return number(paper, key)


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    return [
        "| " + " | ".join(header) + " |",
        "|" + "|".join("---" for _ in header) + "|",
        *("| " + " | ".join(row) + " |" for row in rows),
    ]


def comparison_section(run_dir: Path, figures: Path) -> list[str]:
    from uamdac import plots

    everything = pd.read_parquet(run_dir / "metrics.parquet")
    metrics = paper_rows(run_dir / "metrics.parquet")
    schedule = paper_rows(run_dir / "schedule.parquet")
    demand = pd.read_parquet(run_dir / "demand.parquet")
    corridor = metrics["corridor"].iloc[0]
    ceiling = int(metrics["lanes"].iloc[0] * metrics["capacity"].iloc[0])
    plots.airspace_demand(demand, corridor, ceiling, figures / "fig3_demand.png")
    plots.capacity_vs_demand(
        schedule[schedule["policy"] == "dynamic"], corridor, figures / "fig4_dynamic_capacity.png"
    )
    shown = schedule[schedule["policy"].isin(POLICIES)]
    plots.lane_schedules(shown, corridor, figures / "fig6_schedules.png")
    plots.comparison_bars(
        metrics[metrics["policy"].isin(POLICIES)], figures / "fig7_comparison.png"
    )

    by_policy = metrics.set_index("policy")
    rows = []
    for policy in POLICIES:
        for key, paper in PAPER_COMPARISON[policy].items():
            ours = float(by_policy.loc[policy, key])
            rows.append(
                [
                    plots.TITLES[policy],
                    LABELS[key],
                    number(ours, key),
                    paper_text(paper, key),
                    ratio(ours, paper),
                ]
            )
    solve = float(by_policy.loc["dynamic", "solve_seconds"])
    rows.append(
        [
            "Dynamic (MILP)",
            "solve time",
            number(solve, "seconds"),
            number(PAPER_SOLVE_SECONDS, "seconds"),
            ratio(solve, PAPER_SOLVE_SECONDS),
        ]
    )

    directions = list(dict.fromkeys(demand["direction"]))
    forward = demand[demand["direction"] == directions[0]]["aircraft"]
    reverse = demand[demand["direction"] == directions[1]]["aircraft"]
    demand_rows = [
        [
            "aircraft demand / day",
            number(demand["aircraft"].sum()),
            "≈2,280",
            ratio(demand["aircraft"].sum(), 2280),
        ],
        [
            f"AM peak {directions[0]} (aircraft / slot)",
            number(forward.max()),
            "≈39",
            ratio(forward.max(), 39),
        ],
        [
            f"PM peak {directions[1]} (aircraft / slot)",
            number(reverse.max()),
            "≈50",
            ratio(reverse.max(), 50),
        ],
    ]
    dynamic = by_policy.loc["dynamic"]
    passenger_rows = [
        [
            what,
            number(dynamic[column], column),
            number(paper, column),
            ratio(dynamic[column], paper),
        ]
        if column in metrics.columns and pd.notna(dynamic[column])
        else [what, f"column {column} missing", number(paper, column), ""]
        for column, (what, paper) in PAPER_PASSENGERS.items()
    ]
    enforced = everything[everything["mode"] == "flush_enforced"].set_index("policy")
    enforced_rows = [
        [
            plots.TITLES.get(policy, policy),
            number(by_policy.loc[policy, "shortfall"]),
            number(enforced.loc[policy, "shortfall"]),
            number(by_policy.loc[policy, "flush_violations"]),
        ]
        for policy in by_policy.index
        if policy in enforced.index
    ]
    lines = [
        "## Comparison with baselines (L = 6, K = 6, τ = 2, p_c = 0.3)",
        "",
        f"One run: `{run_dir}`. {demand_note(metrics)}",
        "",
        *table(["quantity", "ours", "paper", "ratio"], demand_rows + passenger_rows),
        "",
        *table(["policy", "metric", "ours", "paper", "ratio"], rows),
        "",
        "The paper scores flush-blind schedules as written. Made physically realizable "
        "(`mode = flush_enforced`: a reversed lane stays dark for its flush), shortfall becomes:",
        "",
        *table(
            [
                "policy",
                "shortfall as scheduled",
                "shortfall flush-enforced",
                "flush violations as scheduled",
            ],
            enforced_rows,
        ),
        "",
        "![Fig. 3](figures/fig3_demand.png)",
        "![Fig. 4](figures/fig4_dynamic_capacity.png)",
        "![Fig. 6](figures/fig6_schedules.png)",
        "![Fig. 7](figures/fig7_comparison.png)",
        "",
    ]
    return lines


def demand_note(metrics: pd.DataFrame) -> str:
    source = metrics["demand.source"].iloc[0] if "demand.source" in metrics else "?"
    what = {
        "synthetic": "the trip-level synthetic weekday (`demand=synthetic`)",
        "replica": "a Replica trip export (`demand=replica`)",
        "profile": "the aircraft-level commute profile (`demand=profile`)",
        "series": "an aircraft-level demand file (`demand=series`)",
    }.get(source, source)
    return f"Demand: {what}."


def lanes_section(sweep_dir: Path, figures: Path) -> list[str]:
    from uamdac import plots

    results = paper_rows(sweep_dir / "results.parquet")
    dynamic = results[(results["policy"] == "dynamic") & (results["status"] != "failed")]
    dynamic = dynamic.sort_values("corridor.lanes")
    plots.write_sweep_figures(results, figures, x="corridor.lanes")
    (figures / "sweep_lines.png").replace(figures / "lanes_aircraft.png")
    lines = [
        "## Lane count (Fig. 5: L = 2 … 10, dynamic policy)",
        "",
        f"Sweep: `{sweep_dir}`. {demand_note(results)}",
        "",
    ]
    wanted = [PERSON_HOURS_SAVED, MEAN_TRIP_MINUTES, NO_UAM_MINUTES]
    missing = [c for c in wanted if c not in dynamic.columns or dynamic[c].isna().all()]
    if missing:
        lines += [
            f"Person-hours saved and mean door-to-door time are missing ({', '.join(missing)}: "
            "the demand has no passengers), so Fig. 5 is not regenerated. The aircraft-level "
            "metrics of the same sweep:",
            "",
        ]
    else:
        plots.travel_time_vs_lanes(dynamic, figures / "fig5_person_hours.png")
        rows = [
            [
                str(L),
                number(dynamic.set_index("corridor.lanes").loc[L, PERSON_HOURS_SAVED]),
                number(p),
                ratio(dynamic.set_index("corridor.lanes").loc[L, PERSON_HOURS_SAVED], p),
            ]
            for L, p in PAPER_PERSON_HOURS.items()
        ]
        lines += [*table(["L", "person-hours saved (ours)", "paper", "ratio"], rows), ""]
        at10 = dynamic.set_index("corridor.lanes").loc[10, MEAN_TRIP_MINUTES]
        lines += [
            f"Mean door-to-door minutes at L = 10: {at10:.1f} (paper "
            f"{PAPER_TRIP_MINUTES_L10}, ratio {ratio(at10, PAPER_TRIP_MINUTES_L10)}); without "
            f"UAM {dynamic[NO_UAM_MINUTES].iloc[0]:.1f} (paper 89.9).",
            "",
            "![Fig. 5](figures/fig5_person_hours.png)",
            "",
        ]
    rows = [
        [
            str(row["corridor.lanes"]),
            number(row["served"]),
            number(row["shortfall"]),
            number(row["waste"]),
            number(row["mean_utilization"], "mean_utilization"),
            number(row["deactivations"]),
        ]
        for _, row in dynamic.iterrows()
    ]
    lines += [
        *table(
            ["L", "served aircraft", "shortfall", "waste", "utilization", "deactivations"], rows
        ),
        "",
        "![lanes](figures/lanes_aircraft.png)",
        "",
    ]
    return lines


def sensitivity_section(sweep_dir: Path, figures: Path) -> list[str]:
    from uamdac import plots
    from uamdac.plots import sweep_frame

    results = paper_rows(sweep_dir / "results.parquet")
    metrics = [
        PASSENGERS_SERVED if PASSENGERS_SERVED in results.columns else "served",
        "shortfall",
        "mean_utilization",
        "waste",
    ]
    frame = sweep_frame(results, "corridor.lanes", "demand.pc", metrics, "dynamic")
    plots.sweep_lines(
        frame,
        "corridor.lanes",
        "demand.pc",
        metrics,
        "Dynamic (MILP): sensitivity to L and p_c",
        figures / "fig8_sensitivity.png",
    )
    grid = frame.set_index(["demand.pc", "corridor.lanes"])
    rows = []
    for what, pc, lanes, column, paper in PAPER_SENSITIVITY:
        if column not in frame.columns:
            rows.append([what, str(pc), str(lanes), f"column {column} missing", number(paper), ""])
            continue
        ours = float(grid.loc[(pc, lanes), column])
        rows.append(
            [
                what,
                str(pc),
                str(lanes),
                number(ours, column),
                number(paper, column),
                ratio(ours, paper),
            ]
        )
    return [
        "## Sensitivity (Fig. 8: L ∈ {2, 4, 6, 8, 10} × p_c 0.1 … 0.8, dynamic policy)",
        "",
        f"Sweep: `{sweep_dir}`.",
        "",
        *table(["quantity", "p_c", "L", "ours", "paper", "ratio"], rows),
        "",
        "![Fig. 8](figures/fig8_sensitivity.png)",
        "",
    ]


COUPLED_COLUMNS = ("shortfall", "lane_shortfall", "terminal_shortfall", "waste",
                   "deactivations", "objective")  # fmt: skip


def coupled_section(run_dir: Path, figures: Path) -> list[str]:
    """Beyond the paper (issue 11): bay_area's terminal capacities, the dynamic policy planning
    with them against dynamic_uncoupled planning without, both scored with them."""
    metrics = paper_rows(run_dir / "metrics.parquet")
    totals = metrics.groupby("policy", sort=False)[list(COUPLED_COLUMNS)].sum()
    rows = [
        [p, *(f"{totals.loc[p, c]:,.2f}" if c == "objective" else number(float(totals.loc[p, c]), c)
              for c in COUPLED_COLUMNS)]
        for p in totals.index
    ]  # fmt: skip
    dynamic, uncoupled = (totals.loc[p, "objective"] for p in ("dynamic", "dynamic_uncoupled"))
    return [
        "## Coupled network (beyond the paper)",
        "",
        "`network=bay_area`: CC, SV and SF have terminal capacities (regions.csv ops_per_slot), "
        "which couple all five corridors. `dynamic` plans with them, `dynamic_uncoupled` plans "
        "each corridor alone; both are scored with them (served x by the same rule).",
        "",
        *table(["policy", *COUPLED_COLUMNS], rows),
        "",
        f"Planning with the terminals lowers objective (1) by {uncoupled - dynamic:,.2f} "
        f"({100 * (uncoupled - dynamic) / uncoupled:.2f} %).",
        "",
    ]


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="python -m uamdac.report", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("outputs/paper"))
    out = parser.parse_args(argv).out
    figures = out / "figures"
    try:  # before the sweeps: an unwritable --out costs nothing
        figures.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"uamdac.report: error: {unwritable(out, exc)}", file=sys.stderr)
        return 2
    errors = []
    lines = [
        "# uamdac against the paper's Results section",
        "",
        "Generated by `make paper` (`python -m uamdac.report`). Ratios are ours / paper; the "
        "paper's numbers are compared in its own `as_scheduled` convention.",
        "Figs. 1 and 2 (the corridor concept and the Bay Area map) are illustrations, not "
        "data, and are not regenerated.",
        "",
    ]
    steps = [
        ("Comparison with baselines", comparison_section, out / "comparison",
         ["corridor.lanes=6", "corridor.capacity=6", "corridor.tau=2", "demand.pc=0.3",
          "evaluate.figures=false", f"hydra.run.dir={out / 'comparison'}"]),
        ("Lane count (Fig. 5)", lanes_section, out / "lanes",
         ["-m", "sweep=lanes", f"hydra.sweep.dir={out / 'lanes'}"]),
        ("Sensitivity (Fig. 8)", sensitivity_section, out / "sensitivity",
         ["-m", "sweep=sensitivity", f"hydra.sweep.dir={out / 'sensitivity'}"]),
        ("Coupled network (beyond the paper)", coupled_section, out / "coupled",
         ["network=bay_area", "policy.names=[dynamic,dynamic_uncoupled]",
          "evaluate.figures=false", f"hydra.run.dir={out / 'coupled'}"]),
    ]  # fmt: skip
    for title, section, folder, args in steps:
        error = uamdac(*args)
        lines += (
            section(folder, figures) if not error else [f"## {title}", "", f"Failed: `{error}`", ""]
        )
        errors += [error] if error else []

    report = out / "REPORT.md"
    try:
        tmp = report.with_name(f".{report.name}.tmp")
        tmp.write_text("\n".join(lines))
        tmp.replace(report)
    except OSError as exc:
        print(f"uamdac.report: error: {unwritable(report, exc)}", file=sys.stderr)
        return 2
    print(f"report: {report} (figures in {figures})")
    for error in errors:
        print(f"uamdac.report: error: {error}", file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
