"""The one config composer: the command line, the Python API and a sweep's runs all get their
config here, through Hydra's own composition, and become a typed
:class:`~uamdac.config.Config` in one step (:func:`typed_config`).

* The command line: Hydra's ``@hydra.main`` composes (the same config loader as below), then
  :func:`typed_config`.
* The Python API (:func:`uamdac.run`, :func:`uamdac.api.compose`): :func:`compose` on
  uamdac's own ``conf/``, in a Hydra context of its own. Any Hydra the caller runs (a user's own
  ``@hydra.main`` app) is set aside for the call and put back, and calls from several threads
  take turns (Hydra's state is one global), so it composes uamdac's config, never the user's.
* A sweep's runs (:class:`Varied`): the job's first run is composed by Hydra; each later run
  sets its own values on that config in place (``OmegaConf.update``, as Hydra applies a
  command-line override), which is exactly what composing would give for plain ``key=value``
  overrides, and anything else (a group choice, ``+key``, ``~key``) is composed by the running
  app's loader (its ``--config-dir`` and ``--config-name`` included).

:func:`typed_config` refuses a key outside the schema (``+corridor.lanz=2``, ``+foo=1``):
Hydra's ``+`` adds a key a structured config does not have, and nothing would ever read it.
"""

from __future__ import annotations

import copy
import dataclasses
import difflib
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from uamdac.errors import ConfigError, one_line

if TYPE_CHECKING:
    from uamdac.config import Config

CONF = Path(__file__).resolve().parent / "conf"
"""The primary config folder of the command line (``python -m uamdac``)."""
_HYDRA = threading.RLock()
"""Hydra keeps its state in one global: one composition at a time."""


YAML_BOOLS = frozenset(form for word in ("y", "yes", "n", "no", "true", "false", "on", "off")
                      for form in (word, word.title(), word.upper()))  # fmt: skip
"""The words YAML 1.1 reads as booleans (``n``, ``Off``, ``YES``, …): OmegaConf quotes them."""


def _number(text: str) -> bool:
    for kind in (int, float):
        try:
            kind(text)
        except ValueError:
            continue
        return True
    return False


class _Dumper(getattr(yaml, "CDumper", yaml.Dumper)):  # type: ignore[misc]
    """OmegaConf's YAML dumper on libyaml's emitter (where PyYAML has it): a string YAML would
    read as a bool or a number is quoted, as ``OmegaConf.to_yaml`` quotes it."""

    def represent_str(self, data: str) -> yaml.ScalarNode:
        quoted = data in YAML_BOOLS or _number(data)
        return self.represent_scalar("tag:yaml.org,2002:str", data, style="'" if quoted else None)


_Dumper.add_representer(str, _Dumper.represent_str)


def config_yaml(cfg: DictConfig) -> str:
    """``OmegaConf.to_yaml(cfg, resolve=True)``, the same text in a fifth of the time (a sweep
    writes one per run, as its ``.hydra/config.yaml`` and the run's identity): the resolved
    container, dumped by :class:`_Dumper`."""
    container = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    return yaml.dump(container, Dumper=_Dumper, default_flow_style=False, allow_unicode=True,
                     sort_keys=False)  # fmt: skip


def compose(overrides: Sequence[str] = (), within: str | None = None) -> DictConfig:
    """The composed config of ``python -m uamdac <overrides>`` (without Hydra's own node), on
    uamdac's ``conf/``; ``within`` a running Hydra app (a sweep's job), its primary config of
    that name on the app's own config search path instead (what its command line gave).

    Raises :class:`~uamdac.errors.ConfigError` with one line naming the key for a typo, a wrong
    type, an unknown option or a colon range. Overrides that only set values are applied to the
    default config composed once per process (:func:`plain_compose`), which is what composing
    with them gives."""
    overrides = list(overrides)
    if within is None and (fast := plain_compose(overrides)) is not None:
        return fast
    return compose_fully(overrides, within)


def compose_fully(overrides: list[str], within: str | None = None) -> DictConfig:
    """:func:`compose` through Hydra's composition, always."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.errors import HydraException

    from uamdac.config import register_configs
    from uamdac.sweep.grid import range_in_single_run

    overrides = list(overrides)
    try:
        with _HYDRA:
            register_configs()
            if within is not None:
                return hydra_compose(config_name=within, overrides=overrides)
            held = GlobalHydra.instance()
            theirs = held.hydra if held.is_initialized() else None
            held.clear()
            try:
                with initialize_config_dir(version_base="1.3", config_dir=str(CONF),
                                           job_name="uamdac"):  # fmt: skip
                    return hydra_compose(config_name="config", overrides=overrides)
            finally:
                GlobalHydra.instance().clear()
                if theirs is not None:
                    GlobalHydra.instance().initialize(theirs)
    except (HydraException, OmegaConfBaseException) as exc:
        line = range_in_single_run(overrides, error_key(exc), str(exc)) or one_line(exc)
        raise ConfigError(line) from None


_BASE: list[DictConfig] = []
"""The composed default config (no override) of this process, composed once."""


def plain_compose(overrides: Sequence[str]) -> DictConfig | None:
    """What :func:`compose` gives, without composing again, when every override only sets an
    existing value (``key.sub=value``, no group choice, ``+``, ``~`` or sweep): the default
    config, composed once per process, with the values set in place (``OmegaConf.update``, as
    Hydra applies such an override). ``None`` where that does not hold or a value does not fit
    (the full composition then gives its own error)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from uamdac.sweep.grid import plain

    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
    except Exception:
        return None
    with _HYDRA:
        if not _BASE:
            _BASE.append(compose_fully([]))
        base = _BASE[0]
        groups = [*base.keys(), "sweep"]
        if not all(plain(o, groups) and "." in o.key_or_group for o in parsed):
            return None
        cfg = copy.deepcopy(base)
        try:
            for override in parsed:
                OmegaConf.update(cfg, override.key_or_group, override.value(), merge=True)
        except Exception:
            return None
    return cfg


def error_key(exc: BaseException) -> str | None:
    """The config key a Hydra or OmegaConf error names, if any."""
    cause = exc.__cause__ if isinstance(exc.__cause__, OmegaConfBaseException) else None
    return getattr(cause or exc, "full_key", None) or None


def unknown_key(cfg: DictConfig) -> str | None:
    """The first key of ``cfg`` that its structured config does not declare (added with ``+``),
    as ``key: not a config key ...`` with the nearest declared key, or ``None``."""

    def walk(node: DictConfig, prefix: str) -> str | None:
        schema = OmegaConf.get_type(node)
        fields = (
            {f.name for f in dataclasses.fields(schema)}
            if dataclasses.is_dataclass(schema)
            else None
        )
        for key in node.keys():  # noqa: SIM118 (a DictConfig's keys, missing values too)
            name = f"{prefix}{key}"
            if fields is not None and key not in fields:
                near = difflib.get_close_matches(str(key), sorted(fields), n=1)
                hint = f"; did you mean {prefix}{near[0]}?" if near else ""
                where = prefix.rstrip(".") or "the config"
                return (f"{name}: not a config key ({where} has no {key!r}: '+' adds keys that "
                        f"nothing reads{hint})")  # fmt: skip
            child = node._get_node(key)
            if isinstance(child, DictConfig) and not child._is_missing() and not child._is_none():
                found = walk(child, f"{name}.")
                if found:
                    return found
        return None

    return walk(cfg, "")


def typed_config(cfg: DictConfig | Config) -> Config:
    """A composed config as validated :class:`~uamdac.config.Config` objects: a key outside the
    schema, OmegaConf's own errors (e.g. a missing mandatory value) and every range check are
    one-line :class:`ConfigError` messages naming the key."""
    from uamdac.config import load_config

    if isinstance(cfg, DictConfig) and (wrong := unknown_key(cfg)) is not None:
        raise ConfigError(wrong)
    try:
        return load_config(cfg)
    except OmegaConfBaseException as exc:
        key = getattr(exc, "full_key", None) or "config"
        message = str(exc).strip().splitlines()[0]
        raise ConfigError(f"{key}: {message}") from None


class Varied:
    """The configs of a sweep job's runs, from the one Hydra composed for its first run.

    Every run of a grid has the same keys in the same order, so a run's config is the current
    one with the overrides that differ set in place; a run whose differing overrides are not all
    plain (:func:`uamdac.sweep.grid.plain`) is composed by :func:`compose` on the running app."""

    def __init__(self, cfg: DictConfig, overrides: Sequence[str], groups: Sequence[str],
                 config_name: str) -> None:  # fmt: skip
        self.cfg, self.applied = cfg, list(overrides)
        self.groups, self.config_name = list(groups), config_name

    def __call__(self, overrides: Sequence[str]) -> DictConfig:
        from hydra.core.override_parser.overrides_parser import OverridesParser

        from uamdac.sweep.grid import plain

        changed = [t for t, b in zip(overrides, self.applied, strict=True) if t != b]
        if changed:
            # a failure half-way leaves the config unknown: the next run then sets every key
            self.applied = [""] * len(overrides)
            parsed = OverridesParser.create().parse_overrides(changed)
            if all(plain(o, self.groups) for o in parsed):
                for override in parsed:
                    OmegaConf.update(self.cfg, override.key_or_group, override.value(),
                                     merge=True)  # fmt: skip
            else:
                self.cfg = compose(overrides, within=self.config_name)
            self.applied = list(overrides)
        return self.cfg


def flat_values(cfg: DictConfig) -> dict[str, Any] | None:
    """The flat config columns of a run's config even when it does not validate (``None``
    when it does not even convert)."""
    from uamdac.config import config_columns

    try:
        return config_columns(OmegaConf.to_object(cfg))
    except Exception:
        return None
