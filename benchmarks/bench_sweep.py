"""The sweep engine's cost against its runs' cost, in one run of ``make bench``.

* The card command ``python -m uamdac -m corridor.lanes=2,4,6,8,10 demand.pc=0.1:0.8`` (40
  runs, the default policies, 2 joblib workers), wall seconds from the shell;
* the same 40 points one after another through ``uamdac.run`` in one fresh process (each
  call composes its config, loads its demand and scores every policy), wall seconds;
* their ratio, which the issue asks to be at most 0.5 (2 workers alone would give 0.5 if the
  sweep did what the loop does; sharing demand and composing once per job go below it);
* the same sweep run again into its folder: every run complete, all skipped.

Each repeat is a whole sweep and a whole loop (~15 s and ~30 s), so at most 2 repeats; the two
are measured alternately so that a busy machine weighs on both alike.
"""

from __future__ import annotations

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


def timed(command: list[str]) -> float:
    started = time.perf_counter()
    subprocess.run(command, cwd=ROOT, check=True, capture_output=True)
    return time.perf_counter() - started


def run(repeats: int) -> list[Row]:
    sweeps, loops, resumes = [], [], []
    for _ in range(max(1, min(repeats, 2))):
        with tempfile.TemporaryDirectory() as tmp:
            command = [sys.executable, "-m", "uamdac", *CARD, f"hydra.sweep.dir={tmp}/card"]
            sweeps.append(timed(command))
            resumes.append(timed(command))  # every run complete: all skipped
        loops.append(timed([sys.executable, "-c", LOOP]))
    sweep, loop = statistics.median(sweeps), statistics.median(loops)
    section = "card sweep (40 runs, default policies)"
    return [
        Row(section, "sweep wall seconds", sweep, "s", f"median of {len(sweeps)}, 2 workers"),
        Row(section, "40 x uamdac.run in one process", loop, "s", "the same points, one by one"),
        Row(section, "sweep / loop", sweep / loop, "x", "the issue's bar: <= 0.5"),
        Row(
            section,
            "resume of the finished sweep",
            statistics.median(resumes),
            "s",
            "every run skipped",
        ),
    ]
