"""The one exception type a user ever sees: a one-line message naming the key, file or value,
and the argument parser of the small commands, whose errors are one line too."""

import argparse
import sys
from typing import NoReturn


class UamdacError(Exception):
    """Bad input or an unusable solve; the message is shown to the user as a single line."""


class ConfigError(UamdacError):
    """A config value outside its allowed range (the message starts with the key)."""


class DemandError(UamdacError):
    """A demand source that cannot be read or fails validation (the message names the file)."""


class SolveError(UamdacError):
    """A solve that returned no usable schedule (no incumbent, solver failure)."""


class SweepFailed(UamdacError):
    """Some runs of a sweep failed (the others finished and are in results.parquet)."""


class NetworkError(UamdacError):
    """A network table that cannot be read or fails a check (the message names file and row)."""


class OneLineParser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` whose errors (an unknown option, a missing value)
    are one line ``<prog>: error: ...`` and exit code 2, without the usage block."""

    def error(self, message: str) -> NoReturn:
        print(f"{self.prog}: error: {message} (--help lists the options)", file=sys.stderr)
        sys.exit(2)
