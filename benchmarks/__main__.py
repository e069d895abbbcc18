"""Run every benchmark module and print one table (``make bench``, ``ARGS="--repeats 9"``).
The sources' bytecode is written first (:func:`benchmarks.compile_sources`), as any run after a
user's first finds it."""

from __future__ import annotations

import argparse
import importlib
import os
import pkgutil
import platform
import time
from pathlib import Path

import benchmarks
from benchmarks import Row, compile_sources

ROOT = Path(__file__).resolve().parents[1]


def fmt(value: float | str) -> str:
    if isinstance(value, str):
        return value
    return f"{value:.4g}"


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m benchmarks")
    parser.add_argument("--repeats", type=int, default=7, help="timed repeats per case (median)")
    parser.add_argument("--only", default="", help="comma-separated module names (bench_x,...)")
    parser.add_argument(
        "--replica-25m", action="store_true", help="bench_replica: the 25 M trip day too (minutes)"
    )
    args = parser.parse_args()
    if args.replica_25m:
        os.environ["UAMDAC_BENCH_25M"] = "1"
    names = sorted(
        m.name for m in pkgutil.iter_modules(benchmarks.__path__) if m.name.startswith("bench_")
    )
    if args.only:
        names = [n for n in names if n in args.only.split(",")]
    rows: list[Row] = []
    started = time.perf_counter()
    compile_sources(ROOT)
    for name in names:
        print(f"[bench] {name} ...", flush=True)
        rows += importlib.import_module(f"benchmarks.{name}").run(args.repeats)
    print()
    print(f"uamdac benchmarks — {time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, medians of {args.repeats} repeats")  # fmt: skip
    widths = [max(len(r.section) for r in rows), max(len(r.case) for r in rows)]
    print(f"{'section':<{widths[0]}}  {'case':<{widths[1]}}  {'value':>10}  unit  note")
    for r in rows:
        label = f"{r.section:<{widths[0]}}  {r.case:<{widths[1]}}"
        print(f"{label}  {fmt(r.value):>10}  {r.unit:<4}  {r.note}")
    print(f"(total {time.perf_counter() - started:.1f}s)")


if __name__ == "__main__":
    main()
