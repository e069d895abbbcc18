"""uamdac: dynamic lane allocation in urban-air-mobility corridors.

``uamdac.run(overrides)`` runs one configuration in this process (:mod:`uamdac.api`);
importing ``uamdac`` itself loads nothing else.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from uamdac.pipeline import Tables

try:
    __version__ = version("uamdac")
    """The installed distribution's version (pyproject.toml is its one source)."""
except PackageNotFoundError:  # a source tree on sys.path without an install
    __version__ = "0+unknown"

__all__ = ["__version__", "run"]


def run(overrides: Sequence[str] = (), outdir: str | Path | None = None) -> Tables:
    """One run of ``python -m uamdac <overrides>`` in this process (see :func:`uamdac.api.run`)."""
    from uamdac.api import run as run_api

    return run_api(overrides, outdir)
