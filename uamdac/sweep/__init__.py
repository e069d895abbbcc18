"""The sweep engine: a Hydra multirun turned into runs, records, one results table and its
figures, on Hydra's public plugin interfaces only (the sweeper is
``hydra_plugins/uamdac_sweeper``).

One job per module:

* :mod:`~uamdac.sweep.ranges` — the colon range ``start:stop[:step]`` as exact decimals;
* :mod:`~uamdac.sweep.grid` — the swept values of every key (colon ranges expanded wherever
  they appear), the grid's size guard, and the queue the launched jobs take their runs from;
* :mod:`~uamdac.sweep.folders` — a sweep folder claimed by one sweep at a time;
* :mod:`~uamdac.sweep.records` — each run's ``run.json``, what makes a run complete;
* :mod:`~uamdac.demand.shared` — demand shared by the runs that have the same demand keys;
* :mod:`~uamdac.sweep.warm` — the fork server the default launcher's workers are forked from;
* :mod:`~uamdac.sweep.job` — one launched job: its runs, one after another, in process;
* :mod:`~uamdac.sweep.progress` — done/total with an ETA, on a terminal or as plain lines;
* :mod:`~uamdac.sweep.gather` — ``results.parquet``, the replication ``summary.parquet`` and
  the call that draws the figures.

Importing any of them loads neither Pyomo nor matplotlib: Hydra imports the sweeper (and
through it :mod:`~uamdac.sweep.grid`) in every process it starts. The names every sweep module
and the sweep figures share live here.
"""

from __future__ import annotations

from typing import Any

RECORD = "run.json"
"""Each run's resume record, in its folder."""
STATE = ".sweep.json"
"""The sweep folder's identity: its grid, runs, start time (see :mod:`~uamdac.sweep.folders`)."""
LOCK = ".sweep.lock"
PROGRESS = ".progress"
"""One file per ended run (``.progress/<run>``), written by whichever process ran it."""
JOBS = ".jobs"
"""One folder per launched job (Hydra's job folder) and its list of runs (``<job>.json``)."""
SWEPT = "swept."
"""``swept.<key>``: the value a run's override set on a swept key, beside the config column
``<key>``, which holds what the run used (a network's corridor with its own lanes keeps them
whatever ``corridor.lanes`` was swept to)."""
FIGURE_SET = ".uamdac-figures.json"
"""The manifest of the sweep figures in the sweep folder (drawn as one set)."""


def swept_column(results: Any, key: str) -> str:
    """The column of ``results`` holding the values swept on ``key``: ``swept.<key>`` where the
    table has it, else ``key`` itself."""
    return f"{SWEPT}{key}" if f"{SWEPT}{key}" in results.columns else key
