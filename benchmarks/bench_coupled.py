"""Coupled networks (issue 11, item 10b): the decomposition against the joint HiGHS solve, both
to solver.gap = 0.5 %, on the seeded generated networks of ``benchmarks/network.py`` with
|E| = 10, 30, 100, 300 corridors between max(5, |E|/5) regions.

Each case is solved once (a joint solve of 100 corridors takes minutes; the ratios are of
numbers measured side by side in this process). The decomposition stops at the gap, after
``MAX_ITERATIONS`` price updates or after ``DECOMPOSE_SECONDS``; the joint solve at the gap or
after ``JOINT_SECONDS``. At |E| = 300 the joint solve is skipped: at |E| = 100 it already needs
minutes, and its growth with |E| (the rows of this table) puts 300 far past its limit.
"""

from __future__ import annotations

import time

from benchmarks import Row
from benchmarks.network import generate
from uamdac.coupling import components
from uamdac.decompose import decompose
from uamdac.dp import DpBackend
from uamdac.model import solve_joint
from uamdac.results import Weights

GAP = 0.005
MAX_ITERATIONS = 200
DECOMPOSE_SECONDS = 10.0
JOINT_SECONDS = 300.0
SIZES = (10, 30, 100, 300)
JOINT_SIZES = (10, 30, 100)


def run(repeats: int) -> list[Row]:
    rows = []
    weights = Weights()
    for size in SIZES:
        net = generate(size, max(5, size // 5), seed=0)
        coupled, alone = components(net.corridors, net.capacity)
        section = f"network |E|={size}, R={max(5, size // 5)}"
        note = f"{len(coupled)} component(s), {len(alone)} uncoupled"
        started = time.perf_counter()
        dec = [
            decompose(
                c, net.F, weights, net.capacity, DpBackend(), GAP, MAX_ITERATIONS, DECOMPOSE_SECONDS
            )[1]
            for c in coupled
        ]
        dec_seconds = time.perf_counter() - started
        dec_objective = sum(r.objective for r in dec)
        dec_gap = max(r.gap for r in dec)
        rows.append(Row(section, "decompose wall", dec_seconds, "s", note))
        rows.append(Row(section, "decompose gap", dec_gap, "", f"target {GAP}; "
                        f"{sum(r.iterations for r in dec)} iterations"))  # fmt: skip
        if size not in JOINT_SIZES:
            rows.append(Row(section, "joint HiGHS", "skipped", "", "hopeless (see docstring)"))
            continue
        started = time.perf_counter()
        joint = [
            solve_joint(c, net.F, weights, net.capacity, GAP, JOINT_SECONDS)[1] for c in coupled
        ]
        joint_seconds = time.perf_counter() - started
        joint_objective = sum(r.objective for r in joint)
        rows.append(Row(section, "joint HiGHS wall", joint_seconds, "s",
                        f"status {','.join(sorted({r.status for r in joint}))}"))  # fmt: skip
        rows.append(Row(section, "joint HiGHS gap", max(r.gap for r in joint), "", ""))
        rows.append(Row(section, "ratio joint/decompose wall", joint_seconds / dec_seconds, "x",
                        "target >= 5 at |E|=100 (at equal gap)"))  # fmt: skip
        rows.append(Row(section, "ratio decompose/joint objective", dec_objective / joint_objective,
                        "x", "1 = the same schedule cost"))  # fmt: skip
    return rows
