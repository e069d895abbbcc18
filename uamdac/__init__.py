"""uamdac: dynamic lane allocation in urban-air-mobility corridors."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("uamdac")
    """The installed distribution's version (pyproject.toml is its one source)."""
except PackageNotFoundError:  # a source tree on sys.path without an install
    __version__ = "0+unknown"
