"""A sweep's workers, started while Hydra still loads and composes the sweep.

A sweep's parent spends about a second importing Hydra, composing the config (twice: once to
learn the mode) and setting the sweep up before its launcher starts a worker; each worker then
spends about a second starting Python and importing Hydra and uamdac's run stack before its
first run. On the default launcher (``hydra/launcher=two_cores``: Hydra's joblib launcher)
the two can overlap: :func:`start` calls ``joblib.Parallel`` with the arguments that launcher
will give it, so joblib's reusable loky executor is the one the launcher will be handed, and
has each worker import the run stack (:func:`warm_up`). It does not wait: the ``Parallel``
call returns a generator once the warm-ups are handed out. When Hydra's launcher then calls
``joblib.Parallel`` with the same arguments, joblib gives it those workers, already warm.

Only the command line starts them (``python -m uamdac`` before it imports Hydra, the
``uamdac`` script in :func:`uamdac.__main__.entry`), and only for a multirun on the default
launcher into a new folder: a command line that names a launcher or any of its settings
(``hydra/launcher=…``, ``hydra.launcher.…``), another config (``-cn``, ``-cp``, ``-cd``), asks
Hydra for help or information, or resumes a sweep folder (whose runs may all be complete)
gets none, and ``UAMDAC_WARM=0`` turns it off. Should Hydra's launcher give joblib other
arguments after all, joblib replaces the executor, as it would for any other ``Parallel``
call: the warm-up was wasted, the sweep is unchanged. Workers no launcher took (nothing left
to run, bad input, Ctrl-C before the launch) are ended at once (:func:`stop`).
"""

from __future__ import annotations

import atexit
import contextlib
import importlib
import os
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from uamdac.sweep import STATE

RUN_STACK = (
    "uamdac.sweep.job",
    "uamdac.app",
    "uamdac.api",
    "uamdac.columns",
    "uamdac.demand.shared",
    "uamdac.demand.synthetic",
    "uamdac.demand.replica",
    "pyarrow.parquet",
)
"""What a sweep's run imports (its first run would import it otherwise)."""
LAUNCHER = Path(__file__).resolve().parents[1] / "conf" / "hydra" / "launcher" / "two_cores.yaml"
"""The default launcher's settings (``n_jobs``) on top of Hydra's joblib launcher's."""
NOT_WARMED = ("hydra/launcher", "hydra.launcher.", "+hydra.launcher.", "++hydra.launcher.")
"""Overrides that change the launcher: no warm-up (it would guess the launcher's arguments)."""
OTHER_MODES = ("-cn", "--config-name", "-cp", "--config-path", "-cd", "--config-dir", "--help",
               "-h", "--hydra-help", "--info", "-i", "--cfg", "-c", "-sc",
               "--shell-completion", "--experimental-rerun")  # fmt: skip

_warming: list[Any] = []
_used: list[bool] = []
_warmed: list[int] = []


def warm_up() -> int:
    """In a worker: import the run stack; the worker's process id."""
    for name in RUN_STACK:
        importlib.import_module(name)
    _warmed.append(os.getpid())
    return os.getpid()


def warmed() -> bool:
    """Whether this process is a worker that :func:`warm_up` warmed."""
    return bool(_warmed)


def resumed(argv: Sequence[str]) -> bool:
    """``hydra.sweep.dir`` names a folder that holds a sweep already: its runs may all be
    complete, and a resume that has nothing to run should not start workers first."""
    for arg in argv:
        key, _, value = arg.partition("=")
        folder = Path(value.strip("'\""))
        if key.lstrip("+") == "hydra.sweep.dir" and value and (folder / STATE).exists():
            return True
    return False


def wanted(argv: Sequence[str]) -> bool:
    """A multirun on the default launcher into a new folder, as typed (before
    :func:`uamdac.__main__.prepare`); ``UAMDAC_WARM=0`` turns the warm-up off."""
    multirun = any(a in ("-m", "--multirun") for a in argv)
    return (
        multirun
        and not any(a.split("=", 1)[0] in OTHER_MODES for a in argv)
        and not any(a.startswith(NOT_WARMED) for a in argv)
        and os.environ.get("UAMDAC_WARM", "1") != "0"
        and not resumed(argv)
    )


def launcher_arguments() -> dict[str, Any]:
    """The arguments Hydra's joblib launcher gives ``joblib.Parallel`` on the default launcher
    (its config's defaults, ``two_cores.yaml``'s ``n_jobs``, the backend it hard-codes)."""
    from dataclasses import asdict

    from hydra_plugins.hydra_joblib_launcher.config import JobLibLauncherConf
    from omegaconf import OmegaConf

    arguments = asdict(JobLibLauncherConf())
    arguments.pop("_target_")
    own = OmegaConf.to_container(OmegaConf.load(LAUNCHER))
    assert isinstance(own, dict)
    arguments.update({k: v for k, v in own.items() if k in arguments})
    arguments["backend"] = "loky"
    return arguments


def start(argv: Sequence[str]) -> bool:
    """Start the default launcher's workers and their warm-up, without waiting for either,
    when ``argv`` (the command line as typed) is a multirun on that launcher; whether they
    were started."""
    if _warming or not wanted(argv):
        return False
    try:
        arguments = launcher_arguments()
        from joblib import Parallel, delayed
    except Exception:  # the launcher's plugin or its config is not there: no warm-up
        return False
    workers = arguments.get("n_jobs")
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 2:
        return False
    # a generator: Parallel returns once the warm-ups are handed to the workers
    _warming.append(Parallel(**arguments, return_as="generator_unordered")(
        delayed(warm_up)() for _ in range(workers)))  # fmt: skip
    atexit.register(stop)  # an exit before the launch (a Ctrl-C while Hydra loads) ends them too
    return True


def used() -> None:
    """The launcher is about to run the sweep's jobs (on these workers, when its arguments are
    the warm-up's)."""
    _used.append(True)


def stop() -> None:
    """End the warm-up: a launcher that ran the jobs has had the workers, whose warm-ups ended
    long ago (their results are collected); workers no launcher used (nothing to run, bad
    input, Ctrl-C before the launch) are ended at once rather than waited for."""
    while _warming:
        results = _warming.pop()
        with warnings.catch_warnings(), contextlib.suppress(BaseException):
            warnings.simplefilter("ignore")  # joblib's note that the warm-ups were not used
            if _used:
                for _ in results:
                    pass
            else:
                results.close()  # joblib ends the workers of an abandoned generator
