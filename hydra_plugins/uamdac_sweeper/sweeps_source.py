"""A config source that shows the package's ``uamdac/sweeps/`` folder to Hydra as the group
``sweep``, so ``uamdac -m sweep=NAME`` loads ``uamdac/sweeps/NAME.yaml`` in place.

:class:`SweepsSearchPath` puts ``uamdac-sweeps://sweeps`` on uamdac's search path (and on no
other app's); a relative path is taken from the installed ``uamdac`` package (which holds
``conf/`` and ``sweeps/`` as package data), so the sweeps are found from any working directory
and from an installed wheel, as ``conf/`` is. It is a
search-path plugin rather than ``hydra.searchpath`` in ``config.yaml`` because ``--help`` lists
the config groups from a repository built before the primary config is read, so a search path
declared there reaches composition but not the help.

YAML 1.1 reads ``2:10`` as the base-60 integer 130, which would silently turn a lane range in
a sweep file into one run with 130 lanes; this source reads its files with that rule removed,
so an unquoted ``corridor.lanes: 2:10`` stays the range the user wrote.
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import yaml
from hydra.core.config_search_path import ConfigSearchPath
from hydra.core.object_type import ObjectType
from hydra.plugins.config_source import ConfigLoadError, ConfigResult, ConfigSource
from hydra.plugins.search_path_plugin import SearchPathPlugin
from omegaconf import OmegaConf

GROUP = "sweep"
SCHEME = "uamdac-sweeps"

_INT = re.compile(
    r"""^(?:[-+]?0b[0-1_]+|[-+]?0[0-7_]+|[-+]?(?:0|[1-9][0-9_]*)|[-+]?0x[0-9a-fA-F_]+)$""",
    re.X,
)


_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?|[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+][0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$""",
    re.X,
)
"""YAML 1.2's floats, as OmegaConf reads them (``1e3`` is a float; ``1:30`` is not a number)."""
DROPPED = ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float", "tag:yaml.org,2002:timestamp")


def sweep_yaml_loader() -> type:
    """PyYAML's safe loader with YAML 1.2's numbers: no sexagesimal integers (``2:10`` == 130)
    or floats, no timestamps (as OmegaConf's own loader)."""

    class Loader(yaml.SafeLoader):
        pass

    Loader.yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag not in DROPPED]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    Loader.add_implicit_resolver("tag:yaml.org,2002:int", _INT, list("-+0123456789"))
    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))
    return Loader


class SweepsConfigSource(ConfigSource):
    """The group ``sweep`` whose options are the ``*.yaml`` files of one folder."""

    def __init__(self, provider: str, path: str) -> None:
        super().__init__(provider=provider, path=path)
        folder = Path(self.path)
        if not folder.is_absolute():
            import uamdac

            folder = Path(uamdac.__file__).resolve().parent / folder
        self.folder = folder

    @staticmethod
    def scheme() -> str:
        return SCHEME

    def _file(self, config_path: str) -> Path | None:
        group, _, name = config_path.partition("/")
        if group != GROUP or not name or "/" in name:
            return None
        return self.folder / self._normalize_file_name(name)

    def load_config(self, config_path: str) -> ConfigResult:
        path = self._file(config_path)
        if path is None or not path.is_file():
            raise ConfigLoadError(f"Config not found : {config_path}")
        text = path.read_text(encoding="utf-8")
        cfg = OmegaConf.create(yaml.load(text, Loader=sweep_yaml_loader()) or {})
        return ConfigResult(
            config=cfg,
            path=f"{self.scheme()}://{self.folder}",
            provider=self.provider,
            header=ConfigSource._get_header_dict(text[:512]),
        )

    def available(self) -> bool:
        return self.folder.is_dir()

    def is_group(self, config_path: str) -> bool:
        return config_path in ("", GROUP) and self.available()

    def is_config(self, config_path: str) -> bool:
        path = self._file(config_path)
        return path is not None and path.is_file()

    def list(self, config_path: str, results_filter: ObjectType | None) -> list[str]:
        if config_path == "" and results_filter in (None, ObjectType.GROUP):
            return [GROUP] if self.available() else []
        if config_path != GROUP or results_filter not in (None, ObjectType.CONFIG):
            return []
        return sorted(p.stem for p in self.folder.glob("*.yaml") if not p.name.startswith("."))

    def __repr__(self) -> str:
        return f"provider={self.provider}, path={self.scheme()}://{self.folder}"


def _package_dir() -> Path | None:
    """The ``uamdac`` package's folder, found without importing it."""
    spec = importlib.util.find_spec("uamdac")
    if spec is None or spec.origin is None:
        return None
    return Path(spec.origin).resolve().parent


MAIN_MODULE = ("uamdac.conf", "uamdac/conf")
"""How Hydra names the primary config source when the app runs as a module (the ``uamdac``
console script): ``pkg://uamdac.conf``."""


class SweepsSearchPath(SearchPathPlugin):
    """Adds the ``sweep`` group to the search path of uamdac's app (its ``conf/`` is the main
    config source); other Hydra apps in the same environment are left alone."""

    def manipulate_search_path(self, search_path: ConfigSearchPath) -> None:
        package = _package_dir()
        if package is None:
            return
        conf = package / "conf"
        for element in search_path.get_path():
            path = element.path.removeprefix("file://")
            ours = (
                path.removeprefix("pkg://") in MAIN_MODULE
                if path.startswith("pkg://")
                else "://" not in path and Path(path).resolve() == conf
            )
            if element.provider == "main" and ours:
                search_path.append(provider="uamdac", path=f"{SCHEME}://sweeps")
                return
