"""What every figure shares: the Agg backend, atomic saving, drawing figures on two processes,
the policies' titles, the clock-hour axis, palettes and annotated heatmaps.

seaborn is imported only where a figure asks for one of its own palettes (``deep``,
``muted``): it loads ``scipy.stats`` (0.65 s), which a sweep's parent would otherwise import
while its workers need both cores; the sweep figures use matplotlib's colour maps alone."""

from __future__ import annotations

import contextlib
import os
import signal
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

TITLES = {
    "dynamic": "Dynamic (MILP)",
    "dynamic_uncoupled": "Dynamic, terminals ignored",
    "dynamic_dayahead": "Dynamic, day-ahead knowledge",
    "fixed_split": "Fixed 50/50",
    "fixed_asymmetric": "Fixed asymmetric",
    "greedy": "Greedy reactive",
    "rolling": "Rolling horizon (forecast)",
    "stochastic": "Stochastic (scenarios)",
    "expected": "Expected (mean scenario)",
    "stochastic_rolling": "Rolling, stochastic",
}


def save(fig: plt.Figure, path: Path) -> Path:
    """Save a figure atomically and close it."""
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    fig.savefig(tmp, dpi=130, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)
    return path


@dataclass(frozen=True)
class Drawing:
    """A figure to draw: the file it is saved to, its expected cost (any unit, for sharing the
    work) and the call that draws and saves it."""

    path: Path
    cost: float
    draw: Callable[[], object]


def processes() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


QUEUED = 2048
"""At most this many figures are shared between two processes (their queue fits a pipe)."""


def _claim(queue: int) -> int | None:
    """The next figure's index from the queue (two bytes each), ``None`` once it is empty."""
    taken = os.read(queue, 2)
    return int.from_bytes(taken, "big") if len(taken) == 2 else None


def _reported(done: int) -> set[int]:
    """The indices the copy wrote to its pipe (it has ended: the pipe ends)."""
    body = b""
    while chunk := os.read(done, 1 << 16):
        body += chunk
    return {int.from_bytes(body[k : k + 2], "big") for k in range(0, len(body) - 1, 2)}


def draw_all(drawings: Sequence[Drawing], workers: int = 1, timeout: float = 300.0) -> list[Path]:
    """Draw every figure; with ``workers`` >= 2, where the platform forks, a forked copy of this
    process (its tables already in memory: nothing to pickle or import) and this process take
    the figures one at a time from one queue, the costliest first, so whichever is free draws
    the next one and neither waits while the other finishes a share guessed beforehand (what a
    figure costs depends on the machine and on which process draws it). The copy reports each
    figure it has written; one that fails, or has not finished ``timeout`` seconds after this
    process drew its last, leaves the figures it did not report to this process, so any error
    is raised here, once."""
    if workers < 2 or not 2 <= len(drawings) <= QUEUED or not hasattr(os, "fork"):
        for drawing in drawings:
            drawing.draw()
        return [d.path for d in drawings]
    order = sorted(range(len(drawings)), key=lambda k: -drawings[k].cost)
    queue, queued = os.pipe()
    os.write(queued, b"".join(k.to_bytes(2, "big") for k in order))
    os.close(queued)  # both processes read it to the end, and then it is empty
    done, report = os.pipe()
    with warnings.catch_warnings():  # Python >= 3.12 warns of a fork beside other threads
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid == 0:  # the copy: draw what it takes, then leave at once (no parent's exit hooks)
        code = 1
        try:
            os.close(done)
            while (k := _claim(queue)) is not None:
                drawings[k].draw()
                os.write(report, k.to_bytes(2, "big"))
            code = 0
        finally:
            os._exit(code)
    os.close(report)
    mine: set[int] = set()
    try:
        while (k := _claim(queue)) is not None:
            drawings[k].draw()
            mine.add(k)
        deadline = time.monotonic() + timeout
        while (ended := os.waitpid(pid, os.WNOHANG))[0] == 0 and time.monotonic() < deadline:
            time.sleep(0.005)
        if ended[0] == 0:  # still drawing after the timeout: stop it
            os.kill(pid, signal.SIGKILL)
            ended = os.waitpid(pid, 0)
        theirs = _reported(done)
    except BaseException:  # an error or Ctrl-C here: the copy stops too, and is reaped
        with contextlib.suppress(ChildProcessError, ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        raise
    finally:
        os.close(queue)
        os.close(done)
    for k in order:  # what the copy did not report: it failed, or was stopped, drawing it
        if k not in mine and k not in theirs:
            drawings[k].draw()
    return [d.path for d in drawings]


SEQUENTIAL = ("viridis", "magma", "magma_r", "plasma", "cividis")
"""matplotlib colour maps :func:`palette_of` samples itself."""


def palette_of(name: str, n: int) -> list[tuple[float, float, float]]:
    """``n`` colours: a matplotlib colour map of :data:`SEQUENTIAL` sampled as seaborn samples
    one (evenly, both ends left out), or seaborn's palette ``name`` (``deep``, ``muted``)."""
    if name in SEQUENTIAL:
        samples = plt.get_cmap(name)(np.linspace(0, 1, n + 2)[1:-1])
        return [tuple(map(float, c[:3])) for c in samples]
    import seaborn as sns

    return [tuple(map(float, c)) for c in sns.color_palette(name, n)]


def luminance(rgba: np.ndarray) -> np.ndarray:
    """The relative luminance (WCAG) of each colour of an ``(..., 3 or 4)`` array."""
    rgb = np.asarray(rgba)[..., :3]
    linear = np.where(rgb <= 0.03928, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    return linear @ np.array([0.2126, 0.7152, 0.0722])


def annotated_heatmap(
    ax: plt.Axes,
    grid: pd.DataFrame,
    cmap: str,
    fmt: str,
    bar: str | None = None,
    vmin: float | None = None,
    vmax: float | None = None,
) -> None:
    """``grid`` as cells (its first row on top, white lines between them, a missing value left
    empty), each annotated with its value in ``fmt`` in black or white, whichever reads on the
    cell, its rows and columns as tick labels, and a colour bar labelled ``bar`` unless it is
    ``None``: seaborn's annotated heatmap, on matplotlib alone."""
    values = grid.to_numpy(dtype=float)
    shown = values[np.isfinite(values)]
    low = vmin if vmin is not None else (float(shown.min()) if shown.size else 0.0)
    high = vmax if vmax is not None else (float(shown.max()) if shown.size else 1.0)
    mesh = ax.pcolormesh(np.ma.masked_invalid(values), cmap=cmap, vmin=low, vmax=high,
                         edgecolors="white", linewidth=0.5)  # fmt: skip
    rows, cols = values.shape
    ax.set(xlim=(0, cols), ylim=(rows, 0))
    for spine in ax.spines.values():
        spine.set_visible(False)
    ax.set_xticks(np.arange(cols) + 0.5, [str(c) for c in grid.columns])
    ax.set_yticks(np.arange(rows) + 0.5, [str(r) for r in grid.index])
    dark = luminance(mesh.cmap(mesh.norm(values))) <= 0.408
    for (row, col), value in np.ndenumerate(values):
        if np.isfinite(value):
            ax.text(col + 0.5, row + 0.5, format(value, fmt), ha="center", va="center",
                    fontsize=8, color="white" if dark[row, col] else "black")  # fmt: skip
    if bar is not None:
        colour_bar = ax.figure.colorbar(mesh, ax=ax, label=bar)
        colour_bar.outline.set_linewidth(0)


def clock_hours(frame: pd.DataFrame) -> np.ndarray:
    """Decimal clock hours of each row's slot start."""
    hours, minutes = frame["time"].str.split(":", expand=True).astype(int).T.to_numpy()
    return hours + minutes / 60.0


def slot_edges(frame: pd.DataFrame) -> np.ndarray:
    """Stair edges in clock hours: each row's slot start, then the last slot's end."""
    hours = clock_hours(frame)
    return np.append(hours, hours[-1] + (hours[1] - hours[0] if len(hours) > 1 else 1 / 6))


def shared_legend(fig: plt.Figure, axes: np.ndarray, used: int, below: float) -> None:
    """Hide the panels a per-policy grid leaves empty and draw the first panel's legend once,
    under the grid (``below``: how far under the figure's bottom edge, in figure fractions)."""
    for ax in list(axes.flat)[used:]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 4), frameon=False,
               bbox_to_anchor=(0.5, -below))  # fmt: skip


def hour_axis(ax: plt.Axes) -> None:
    ax.set_xticks(range(4, 25, 2))
    ax.set_xlim(4, 24)
    ax.set_xlabel("time of day (h)")
