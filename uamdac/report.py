"""``make paper`` (``python -m uamdac.report``): the paper's Results section in one command.

Runs, through the real command line, the four-policy comparison (L = 6, K = 6, τ = 2,
p_c = 0.3), the ``lanes`` sweep and the ``sensitivity`` sweep into ``outputs/paper/``, then
writes ``REPORT.md``: every number the Results section quotes beside ours with the ratio,
and every data figure of the paper regenerated under ``figures/``. A part that needs the
trip-level demand (``demand.pc``, passengers, door-to-door times) says so while that demand
does not exist, instead of standing in another number for it.

The sweeps run into fixed folders, so running ``make paper`` again resumes them (finished runs
whose config and code are unchanged are skipped); delete ``outputs/paper`` for a fresh run.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pandas as pd
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from uamdac.config import register_configs

CONF = Path(__file__).resolve().parents[1] / "conf"
PENDING = "the trip-level demand (issue 3), which has not landed"

PASSENGERS_SERVED = "served_passengers"
PERSON_HOURS_SAVED = "person_hours_saved"
MEAN_TRIP_MINUTES = "mean_door_to_door_minutes"
PAPER_PASSENGERS = {
    # column of the dynamic row of metrics.parquet -> (what, paper value); DESIGN Calibration
    "captured_passengers": ("captured passengers / day", 14241),
    "spilled_dispatch": ("spilled at dispatch", 5113),
    "no_uam_mean_minutes": ("no-UAM mean trip minutes", 89.9),
}
"""The trip-level columns of metrics.parquet the report reads once that demand exists (their
names are the report's side of the interface with issue 3; a missing one is reported as such)."""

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


def has_trip_demand() -> bool:
    """Whether the composed default config has the capture rate ``demand.pc`` (issue 3)."""
    register_configs()
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        return OmegaConf.select(compose(config_name="config"), "demand.pc") is not None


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


def comparison_section(run_dir: Path, figures: Path, trip: bool) -> list[str]:
    from uamdac import plots

    metrics = pd.read_parquet(run_dir / "metrics.parquet")
    schedule = pd.read_parquet(run_dir / "schedule.parquet")
    demand = pd.read_parquet(run_dir / "demand.parquet")
    corridor = metrics["corridor"].iloc[0]
    plots.demand_per_direction(demand, corridor, figures / "fig3_demand.png")
    plots.capacity_vs_demand(
        schedule[schedule["policy"] == "dynamic"], corridor, figures / "fig4_dynamic_capacity.png"
    )
    plots.lane_schedules(schedule, corridor, figures / "fig6_schedules.png")
    plots.comparison_bars(metrics, figures / "fig7_comparison.png")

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
    source = demand_note(trip)
    lines = [
        "## Comparison with baselines (L = 6, K = 6, τ = 2, p_c = 0.3)",
        "",
        f"One run: `{run_dir}`. {source}",
        "",
        *table(["quantity", "ours", "paper", "ratio"], demand_rows),
        "",
    ]
    if not trip:
        lines += [
            f"Captured and spilled passengers and the no-UAM trip time need {PENDING}; the "
            "demand above is the embedded commute profile (aircraft only), so p_c does not "
            "apply to it.",
            "",
        ]
    else:
        dynamic = metrics.set_index("policy").loc["dynamic"]
        passenger_rows = [
            [what, number(dynamic[column]), number(paper), ratio(dynamic[column], paper)]
            if column in metrics.columns
            else [what, f"column {column} missing", number(paper), ""]
            for column, (what, paper) in PAPER_PASSENGERS.items()
        ]
        lines += [*table(["quantity", "ours", "paper", "ratio"], passenger_rows), ""]
    lines += [
        *table(["policy", "metric", "ours", "paper", "ratio"], rows),
        "",
        "![Fig. 3](figures/fig3_demand.png)",
        "![Fig. 4](figures/fig4_dynamic_capacity.png)",
        "![Fig. 6](figures/fig6_schedules.png)",
        "![Fig. 7](figures/fig7_comparison.png)",
        "",
    ]
    return lines


def demand_note(trip: bool) -> str:
    if trip:
        return "Demand: the trip-level synthetic weekday."
    return "Demand: the embedded commute profile (`demand=profile`, aircraft per slot)."


def lanes_section(sweep_dir: Path, figures: Path, trip: bool) -> list[str]:
    from uamdac import plots

    results = pd.read_parquet(sweep_dir / "results.parquet")
    dynamic = results[(results["policy"] == "dynamic") & (results["status"] != "failed")]
    dynamic = dynamic.sort_values("corridor.lanes")
    plots.write_sweep_figures(results, figures, x="corridor.lanes")
    (figures / "sweep_lines.png").replace(figures / "lanes_aircraft.png")
    lines = [
        "## Lane count (Fig. 5: L = 2 … 10, dynamic policy)",
        "",
        f"Sweep: `{sweep_dir}`. {demand_note(trip)}",
        "",
    ]
    wanted = [PERSON_HOURS_SAVED, MEAN_TRIP_MINUTES]
    missing = [c for c in wanted if c not in dynamic.columns]
    if not trip or missing:
        why = f"need {PENDING}" if not trip else f"are missing ({', '.join(missing)})"
        lines += [
            f"Person-hours saved and mean door-to-door time {why}, so Fig. 5 is not "
            "regenerated. The aircraft-level metrics of the same sweep:",
            "",
        ]
    else:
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
            f"{PAPER_TRIP_MINUTES_L10}, ratio {ratio(at10, PAPER_TRIP_MINUTES_L10)}).",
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
    from uamdac.sweep import sweep_frame

    results = pd.read_parquet(sweep_dir / "results.parquet")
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m uamdac.report", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("outputs/paper"))
    out = parser.parse_args(argv).out
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    trip = has_trip_demand()
    pc = ["demand.pc=0.3"] if trip else []
    errors = []
    lines = [
        "# uamdac against the paper's Results section",
        "",
        "Generated by `make paper` (`python -m uamdac.report`). Ratios are ours / paper.",
        "Figs. 1 and 2 (the corridor concept and the Bay Area map) are illustrations, not "
        "data, and are not regenerated.",
        "",
    ]

    run_dir = out / "comparison"
    error = uamdac(
        "corridor.lanes=6",
        "corridor.capacity=6",
        "corridor.tau=2",
        "evaluate.figures=false",
        *pc,
        f"hydra.run.dir={run_dir}",
    )
    lines += (
        comparison_section(run_dir, figures, trip)
        if not error
        else ["## Comparison with baselines", "", f"The run failed: `{error}`", ""]
    )
    errors += [error] if error else []

    lanes_dir = out / "lanes"
    error = uamdac("-m", "sweep=lanes", *pc, f"hydra.sweep.dir={lanes_dir}")
    lines += (
        lanes_section(lanes_dir, figures, trip)
        if not error
        else ["## Lane count (Fig. 5)", "", f"The sweep failed: `{error}`", ""]
    )
    errors += [error] if error else []

    if trip:
        sensitivity_dir = out / "sensitivity"
        error = uamdac("-m", "sweep=sensitivity", f"hydra.sweep.dir={sensitivity_dir}")
        lines += (
            sensitivity_section(sensitivity_dir, figures)
            if not error
            else ["## Sensitivity (Fig. 8)", "", f"The sweep failed: `{error}`", ""]
        )
        errors += [error] if error else []
    else:
        lines += [
            "## Sensitivity (Fig. 8: L × p_c, 40 runs)",
            "",
            f"The sweep over the capture rate p_c needs {PENDING}: `demand.pc` does not "
            "exist, so `sweep=sensitivity` cannot run and Fig. 8 is not regenerated. "
            "The machinery is ready: `make sweep` runs it as soon as `demand.pc` exists.",
            "",
        ]

    report = out / "REPORT.md"
    report.write_text("\n".join(lines))
    print(f"report: {report} (figures in {figures})")
    for error in errors:
        print(f"uamdac.report: error: {error}", file=sys.stderr)
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main())
