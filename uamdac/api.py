"""The Python API: :func:`run` composes a config exactly as the command line does and runs it.

    >>> import uamdac
    >>> tables = uamdac.run(["corridor.lanes=8", "policy.names=[dynamic,greedy]"])
    >>> tables.metrics.groupby("policy")["shortfall"].sum()

The same config groups, defaults and validation as ``python -m uamdac`` (Hydra's compose API
on the same ``conf/``), ending in the same function (:func:`uamdac.app.produce`). A colon
range is a sweep, not a run: sweep with ``python -m uamdac -m ...``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from omegaconf import DictConfig

    from uamdac.pipeline import Tables

CONF = Path(__file__).resolve().parent / "conf"
"""The primary config folder of the command line (``python -m uamdac``)."""


def compose(overrides: Sequence[str] = ()) -> DictConfig:
    """The composed config of ``python -m uamdac <overrides>`` (without Hydra's own node).

    Raises :class:`~uamdac.errors.ConfigError` with one line naming the key for a typo, a wrong
    type, an unknown option or a colon range."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from uamdac.app import error_key, one_line
    from uamdac.config import register_configs
    from uamdac.errors import ConfigError
    from uamdac.sweep.grid import range_in_single_run

    register_configs()
    overrides = list(overrides)
    try:
        if GlobalHydra.instance().is_initialized():  # inside a Hydra app: its config search path
            return hydra_compose(config_name="config", overrides=overrides)
        with initialize_config_dir(version_base="1.3", config_dir=str(CONF), job_name="uamdac"):
            return hydra_compose(config_name="config", overrides=overrides)
    except (HydraException, OmegaConfBaseException) as exc:
        line = range_in_single_run(overrides, error_key(exc)) or one_line(exc)
        raise ConfigError(line) from None


def run(overrides: Sequence[str] = (), outdir: str | Path | None = None) -> Tables:
    """One run of ``python -m uamdac <overrides>``, in this process: every configured policy
    scored on the same demand. Returns the run's :class:`~uamdac.pipeline.Tables`
    (``.demand``, ``.schedule``, ``.metrics``, ``.summary``, ``.extra``); writes them (and the
    figures) into ``outdir`` when one is given, else writes nothing."""
    from uamdac.app import produce, typed_config

    config = typed_config(compose(overrides))
    tables, _ = produce(config, Path(outdir) if outdir is not None else None, sweep=False)
    return tables
