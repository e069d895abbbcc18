"""The sweep engine's cost against its runs' cost, in one run of ``make bench``.

* The card command ``python -m uamdac -m corridor.lanes=2,4,6,8,10 demand.pc=0.1:0.8`` (40
  runs, the default policies, 2 joblib workers), wall seconds from the shell;
* the same 40 points one after another through ``uamdac.run`` in one fresh process (each
  call composes its config, loads its demand and scores every policy), wall seconds;
* their ratio, which the issue asks to be at most 0.5 (2 workers alone would give 0.5 if the
  sweep did what the loop does; sharing demand and composing once per job go below it);
* the same sweep on one worker (``hydra.launcher.n_jobs=1``: joblib then runs the jobs in the
  sweep's own process, so every CPU second is counted), against the loop in wall and CPU
  seconds: the engine's own cost, whatever share of the two cores other work leaves it (the
  2-worker wall ratio depends on that share);
* the same sweep run again into its folder: every run complete, all skipped;
* what two cores give on this machine at the time: a CPU-bound Python loop alone, then two
  copies at once (their speed-up, 2.0 where both cores run at full speed). The machine is a VM
  whose second core's speed varies with its host (two copies take 2.6 s each at one moment,
  2.5 s and 4.2 s at another): the 2-worker sweep's ratio moves with it, the engine's own
  cost (the 1-worker rows) does not.

Each repeat is a whole sweep, its resume, a 1-worker sweep and a whole loop (~35 s), so at most 3
repeats; the two
are measured alternately so that a busy machine weighs on both alike.
"""

from __future__ import annotations

import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks import Row

ROOT = Path(__file__).resolve().parents[1]
LANES = (2, 4, 6, 8, 10)
PC = ("0.1", "0.2", "0.3", "0.4", "0.5", "0.6", "0.7", "0.8")
CARD = ["-m", "corridor.lanes=2,4,6,8,10", "demand.pc=0.1:0.8"]
LOOP = (
    "import uamdac\n"
    f"for lanes in {LANES}:\n"
    f"    for pc in {PC}:\n"
    "        uamdac.run([f'corridor.lanes={lanes}', f'demand.pc={pc}'])\n"
)


def cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(command: list[str]) -> tuple[float, float]:
    """Wall and CPU seconds of ``command`` (its waited-for processes included)."""
    started, cpu_started = time.perf_counter(), cpu()
    subprocess.run(command, cwd=ROOT, check=True, capture_output=True)
    return time.perf_counter() - started, cpu() - cpu_started


SPIN = "x = 0\nfor i in range(8_000_000):\n    x += i * i\n"


def two_core_speedup() -> float:
    """Twice the wall seconds of one CPU-bound loop alone over those of two copies at once."""
    alone = timed([sys.executable, "-c", SPIN])[0]
    started = time.perf_counter()
    both = [subprocess.Popen([sys.executable, "-c", SPIN]) for _ in range(2)]
    for proc in both:
        proc.wait()
    return 2 * alone / (time.perf_counter() - started)


def run(repeats: int) -> list[Row]:
    sweeps, singles, loops, resumes, speedups = [], [], [], [], []
    for _ in range(max(1, min(repeats, 3))):
        speedups.append(two_core_speedup())
        with tempfile.TemporaryDirectory() as tmp:
            command = [sys.executable, "-m", "uamdac", *CARD, f"hydra.sweep.dir={tmp}/card"]
            sweeps.append(timed(command)[0])
            resumes.append(timed(command)[0])  # every run complete: all skipped
            singles.append(timed([*command[:-1], f"hydra.sweep.dir={tmp}/one",
                                  "hydra.launcher.n_jobs=1"]))  # fmt: skip
        loops.append(timed([sys.executable, "-c", LOOP]))
    sweep = statistics.median(sweeps)
    loop, loop_cpu = (statistics.median(x) for x in zip(*loops, strict=True))
    single, single_cpu = (statistics.median(x) for x in zip(*singles, strict=True))
    section = "card sweep (40 runs, default policies)"
    return [
        Row(section, "sweep wall seconds", sweep, "s", f"median of {len(sweeps)}, 2 workers"),
        Row(section, "40 x uamdac.run in one process", loop, "s", "the same points, one by one"),
        Row(section, "sweep / loop", sweep / loop, "x", "the issue's bar: <= 0.5"),
        Row(section, "sweep on 1 worker, wall", single, "s", "in the sweep's own process"),
        Row(section, "1-worker sweep / loop, wall", single / loop, "x", "the engine's own cost"),
        Row(
            section,
            "1-worker sweep / loop, CPU",
            single_cpu / loop_cpu,
            "x",
            f"{single_cpu:.1f} s against {loop_cpu:.1f} s",
        ),
        Row(
            section,
            "this machine's 2-core speed-up",
            statistics.median(speedups),
            "x",
            "2 CPU-bound loops at once vs 1 alone; 2.0 ideal",
        ),
        Row(
            section,
            "resume of the finished sweep",
            statistics.median(resumes),
            "s",
            "every run skipped",
        ),
    ]
