"""A warm process looping ``uamdac.run`` over six lane counts of the default day (issue 18's
speed target): this working tree against the round-2 baseline commit, side by side.

The baseline is a git worktree of :data:`BASELINE` (made under a temporary folder and removed
after), run by the same interpreter with the worktree first on ``sys.path``; each side runs in
a fresh process that warms up with one run, then times the loop. The sides alternate, so load
on the shared machine falls on both alike, at least three times each; the row reports the
medians and their ratio.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from benchmarks import Row, compile_sources

ROOT = Path(__file__).resolve().parents[1]
BASELINE = "825739d"
"""The last commit of round 2 (the issue's measurement)."""
LANES = (2, 4, 6, 8, 10, 12)
LOOP = f"""
import time, uamdac
uamdac.run([])  # warm: imports, the first composition
started = time.perf_counter()
for lanes in {LANES!r}:
    uamdac.run([f"corridor.lanes={{lanes}}"])
print(time.perf_counter() - started)
"""


def loop_seconds(tree: Path) -> float:
    """Seconds of the six-run loop in a fresh process importing uamdac from ``tree``."""
    proc = subprocess.run(
        [sys.executable, "-c", LOOP],
        cwd=tree,
        env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin", "HYDRA_FULL_ERROR": "1"},
        capture_output=True,
        text=True,
        check=True,
    )
    return float(proc.stdout.strip().splitlines()[-1])


def run(repeats: int) -> list[Row]:
    section = "uamdac.run loop (6 lane counts)"
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "baseline"
        made = subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(base), BASELINE],
            capture_output=True,
            text=True,
        )
        if made.returncode != 0:
            return [Row(section, "baseline", "skipped", "", f"no worktree of {BASELINE}")]
        compile_sources(base)
        try:
            ours, theirs = [], []
            for _ in range(max(3, repeats)):  # one pair moved the ratio by 0.1 on this VM
                theirs.append(loop_seconds(base))
                ours.append(loop_seconds(ROOT))
        finally:
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base)],
                capture_output=True,
            )
    now, then = statistics.median(ours), statistics.median(theirs)
    note = f"median of {len(ours)}, each in a fresh warm process"
    return [
        Row(section, f"baseline {BASELINE}", then, note=note),
        Row(section, "this tree", now, note=note),
        Row(section, "ratio this/baseline", now / then, "x", "target <= 0.5"),
    ]
