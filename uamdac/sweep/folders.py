"""A sweep folder belongs to one sweep at a time.

* A timestamped folder (the default ``outputs/multirun/<date>/<time>``) is always a new
  sweep: when another sweep started in the same second already took it, this one takes
  ``<time>-2`` (``-3``, …), created atomically, so two sweeps never share a folder.
* A folder named by the user (``hydra.sweep.dir=DIR``) is resumed when it holds the same grid
  (a run whose folder holds a complete run of the same overrides is skipped); a folder that
  holds a different grid is refused in one line unless ``hydra.sweeper.resume=true``; a folder
  that a running sweep holds (``.sweep.lock`` of a live process) is refused.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
from pathlib import Path
from typing import Any

from uamdac.sweep import LOCK, STATE
from uamdac.sweep.grid import GridError

HOST = socket.gethostname()


def read_state(folder: Path) -> dict[str, Any] | None:
    try:
        state = json.loads((folder / STATE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return state if isinstance(state, dict) else None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _lock(folder: Path) -> bool:
    """Take ``folder``'s lock; ``False`` when a live sweep holds it (a stale one is taken
    over). The lock is written whole, then linked into place, which fails if one exists."""
    path = folder / LOCK
    tmp = folder / f".{LOCK}.{os.getpid()}"
    tmp.write_text(json.dumps({"pid": os.getpid(), "host": HOST}))
    try:
        for _ in range(2):
            try:
                os.link(tmp, path)
                return True
            except FileExistsError:
                try:
                    held = json.loads(path.read_text())
                except (OSError, ValueError):
                    held = {}
                pid = held.get("pid")
                if isinstance(pid, int) and (held.get("host") != HOST or _alive(pid)):
                    return False
                path.unlink(missing_ok=True)  # the sweep that held it is gone
        return False
    finally:
        tmp.unlink(missing_ok=True)


def holder(folder: Path) -> str:
    try:
        held = json.loads((folder / LOCK).read_text())
        return f"pid {held['pid']} on {held['host']}"
    except (OSError, ValueError, KeyError):
        return "another sweep"


def claim(folder: Path, timestamped: bool, grid: dict[str, Any], resume: bool) -> Path:
    """The folder this sweep runs into, locked (see the module docstring); writes its
    ``.sweep.json`` (``grid``: the grid's digest, keys and run count)."""
    if timestamped:
        base, n = folder, 1
        while True:
            try:
                folder.mkdir(parents=True)
                break
            except FileExistsError:
                n += 1
                folder = base.with_name(f"{base.name}-{n}")
        _lock(folder)
    else:
        folder.mkdir(parents=True, exist_ok=True)
        if not _lock(folder):
            raise GridError(
                f"hydra.sweep.dir={folder}: in use by a running sweep ({holder(folder)}); "
                f"wait for it, or choose another folder (remove {LOCK} if that sweep is gone)"
            )
        state = read_state(folder)
        if state and state.get("grid") != grid["grid"] and not resume:
            release(folder)
            raise GridError(
                f"hydra.sweep.dir={folder}: holds a different sweep ({state.get('runs')} runs "
                f"over {', '.join(state.get('swept', [])) or 'no swept key'}); choose another "
                "folder, or add hydra.sweeper.resume=true to run this grid into it (runs "
                "with the same overrides are kept)"
            )
    (folder / STATE).write_text(json.dumps({**grid, "started": time.time()}), encoding="utf-8")
    return folder


def release(folder: Path) -> None:
    with contextlib.suppress(OSError):
        (folder / LOCK).unlink()
