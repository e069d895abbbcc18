"""``python -m uamdac``: the thin Hydra entry point; the work is in :func:`uamdac.app.execute`
(a single run) and :func:`uamdac.sweep.job.run_job` (a job of a sweep)."""

import atexit
import gc
import os
import signal
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

if __name__ == "__main__":  # the command: a Ctrl-C while it imports is one line and exit 130
    from uamdac import interrupts

    signal.signal(signal.SIGINT, interrupts.while_starting)
    from uamdac.sweep import warm

    warm.start(sys.argv[1:])  # the sweep workers' fork server starts first (uamdac.sweep.warm)

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from uamdac import interrupts
from uamdac.config import register_configs
from uamdac.errors import SweepFailed, UamdacError

register_configs()

FLAGS = {"--quiet": "hydra.sweeper.quiet=true", "--verbose": "hydra.sweeper.verbose=true"}
"""uamdac's own command-line flags, as the sweeper settings they stand for."""
HYDRA_FLAGS = {
    "--help": 0, "-h": 0, "--hydra-help": 0, "--version": 0, "--cfg": 1, "-c": 1,
    "--resolve": 0, "--package": 1, "-p": 1, "--run": 0, "-r": 0, "--multirun": 0, "-m": 0,
    "--shell-completion": 0, "-sc": 0, "--config-path": 1, "-cp": 1, "--config-name": 1,
    "-cn": 1, "--config-dir": 1, "-cd": 1, "--experimental-rerun": 1, "--info": 2, "-i": 2,
}  # fmt: skip
"""Hydra's command-line flags (``--hydra-help`` lists them; a test keeps the two in step) and
the values each takes: 0 none, 1 one, 2 an optional one."""


CHOICES = {
    "--cfg": ("job", "hydra", "all"),
    "--info": ("all", "config", "defaults", "defaults-tree", "plugins", "searchpath"),
}
"""The values Hydra's flags with a fixed set accept (``-c`` and ``-i`` alike)."""
CHOICES |= {"-c": CHOICES["--cfg"], "-i": CHOICES["--info"]}


def option_error(argv: list[str]) -> str | None:
    """What is wrong with the first argument that looks like an option (``-x``, ``--xx``) but is
    neither Hydra's nor uamdac's, or that gives one of Hydra's flags a value it does not take
    (``--info lanes=2``), which Hydra's parser would answer with its whole usage text."""
    expect, flag = 0, ""
    for arg in argv:
        if expect and not (expect == 2 and arg.startswith("-")):
            if flag in CHOICES and arg not in CHOICES[flag]:
                return (f"{flag} {arg}: {flag} takes one of {', '.join(CHOICES[flag])}"
                        + (" (put overrides before it)" if expect == 2 else ""))  # fmt: skip
            expect = 0
            continue
        expect = 0
        if not arg.startswith("-") or arg in FLAGS:
            continue
        name = arg.split("=", 1)[0] if arg.startswith("--") else arg
        if name in HYDRA_FLAGS:
            expect, flag = (HYDRA_FLAGS[name], name) if name == arg else (0, "")
            continue
        if any(arg.startswith(f) and HYDRA_FLAGS[f] for f in HYDRA_FLAGS if f[1] != "-"):
            continue  # a short flag with its value attached, e.g. -cjob
        return (
            f"unknown option {arg} (uamdac's own: {', '.join([*FLAGS, '--version'])}; "
            "uamdac --hydra-help lists Hydra's)"
        )
    return None


MODES = {"-m": "-m", "--multirun": "-m", "-r": "--run", "--run": "--run", "-c": "--cfg",
         "--cfg": "--cfg", "-i": "--info", "--info": "--info", "-sc": "--shell-completion",
         "--shell-completion": "--shell-completion"}  # fmt: skip
"""Hydra's flags of which a command takes one (what each is called in the error line)."""


def mode_error(argv: list[str]) -> str | None:
    """What is wrong with a command line Hydra would answer with a traceback: two of Hydra's
    modes at once (``-m … --cfg job``, ``--cfg job --info``), or ``--experimental-rerun`` of
    a file that is not there."""
    modes = list(dict.fromkeys(MODES[a.split("=", 1)[0]] for a in argv
                               if a.split("=", 1)[0] in MODES))  # fmt: skip
    if len(modes) > 1:
        return (f"{' and '.join(modes)} cannot be combined: a command runs one of "
                "--run, -m (--multirun), --cfg, --info, --shell-completion")  # fmt: skip
    for k, flag in enumerate(argv):
        value = argv[k + 1] if k + 1 < len(argv) else None
        if flag == "--experimental-rerun" and (value is None or not Path(value).is_file()):
            return (f"--experimental-rerun {value or ''}: no such file (a run folder's "
                    ".hydra/config.pickle, saved by Hydra's PickleJobInfoCallback)")  # fmt: skip
    return None


@hydra.main(version_base="1.3", config_path="conf", config_name="config")
def main(cfg: DictConfig) -> object:
    interrupts.started()  # a Ctrl-C lost while Hydra composed stops the command here
    hydra_cfg = HydraConfig.get()
    if hydra_cfg.mode == RunMode.MULTIRUN:
        from uamdac.sweep.job import run_job

        return run_job(cfg, hydra_cfg)
    from uamdac.app import execute

    quiet = bool(OmegaConf.select(hydra_cfg, "sweeper.quiet", default=False))  # --quiet
    code = execute(cfg, Path(hydra_cfg.runtime.output_dir), quiet=quiet)
    if code:
        sys.exit(code)
    return None


def prepare(argv: list[str]) -> list[str]:
    """The command line as Hydra gets it: :data:`FLAGS` as settings, and in a multirun each
    colon range handed to the sweeper (:func:`uamdac.sweep.grid.defer_range`)."""
    argv = [FLAGS.get(a, a) for a in argv]
    if not any(a in ("-m", "--multirun") or a.startswith("sweep=") for a in argv):
        return argv
    from uamdac.sweep.warm import quiet_tracker

    os.environ["PYTHONWARNINGS"] = quiet_tracker()  # for the processes the sweep starts
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from uamdac.sweep.grid import defer_range

    parser = OverridesParser.create()
    return [defer_range(a, parser) for a in argv]


def interrupted_first(work: Callable[[], object], seen: list[int]) -> None:
    """Call ``work``; an error it raises after a signal came (``seen``) is the interrupt,
    unless it is uamdac's own (a sweep's :class:`SweepInterrupted` says how far it got). A
    KeyboardInterrupt raised inside OmegaConf while Hydra composes can leave a config
    half-updated, and OmegaConf then raises its own error in its place (an AttributeError,
    reported as a traceback and exit 1, or as a config error and exit 2)."""
    try:
        work()
    except Exception as exc:
        if not seen or isinstance(exc, UamdacError):
            raise
        raise interrupts.interrupt(seen[0]) from exc


def cli() -> None:
    """The ``uamdac`` command: ``--version`` prints uamdac's version (Hydra's own would
    otherwise answer it); everything else goes to :func:`main`, with Hydra's multi-line
    composition errors (a typo, a wrong type, an unknown option) turned into one line naming
    the key. ``HYDRA_FULL_ERROR=1`` keeps Hydra's own report with its stack trace."""
    if sys.argv[1:] == ["--version"] or sys.argv[1:] == ["-V"]:
        from uamdac import __version__

        print(f"uamdac {__version__}")
        return
    typed = sys.argv[1:]
    if (wrong := option_error(typed) or mode_error(typed)) is not None:
        print(f"uamdac: error: {wrong}", file=sys.stderr)
        sys.exit(2)
    sys.argv[1:] = prepare(typed)
    if os.environ.get("HYDRA_FULL_ERROR") == "1":
        os.environ["UAMDAC_TRACEBACK"] = "1"  # uamdac.app.TRACEBACK_ENV
        main()
        return
    os.environ["HYDRA_FULL_ERROR"] = "1"  # let the exception reach us instead of Hydra's printer
    with interrupts.noting() as seen:  # SIGTERM too; a second signal never kills the exit
        try:
            answer(typed, seen)
        except KeyboardInterrupt as exc:  # one that landed while the answer was given
            interrupts.ignore_more()
            sys.exit(interrupts.exit_code(interrupts.signal_of(exc, seen)))


def answer(typed: list[str], seen: list[int]) -> None:
    """Run :func:`main` (the command line ``typed``) and turn what ends it into one line and
    the exit code."""
    try:
        interrupted_first(main, seen)
    except (HydraException, OmegaConfBaseException) as exc:
        from uamdac.app import EXIT_BAD_INPUT
        from uamdac.compose import error_key
        from uamdac.errors import one_line
        from uamdac.sweep.grid import range_in_single_run

        line = range_in_single_run(typed, error_key(exc), str(exc)) or one_line(exc)
        print(f"uamdac: error: {line}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)
    except SweepFailed as exc:
        print(f"uamdac: error: {exc}", file=sys.stderr)
        sys.exit(1)
    except KeyboardInterrupt as exc:  # before or after a run's own handler (uamdac.app.execute)
        interrupts.ignore_more()
        signum = interrupts.signal_of(exc, seen)
        print(f"uamdac: interrupted ({interrupts.name_of(signum)})", file=sys.stderr)
        sys.exit(interrupts.exit_code(signum))
    except UamdacError as exc:  # a sweep that cannot start, or one interrupted
        from hydra_plugins.uamdac_sweeper.sweeper import SweepInterrupted

        if isinstance(exc, SweepInterrupted):
            interrupts.ignore_more()
            print(f"uamdac: {exc}", file=sys.stderr)
            sys.exit(interrupts.exit_code(exc.signum))
        print(f"uamdac: error: {exc}", file=sys.stderr)
        sys.exit(2)
    except OSError as exc:  # e.g. Hydra cannot create the run folder
        where = exc.filename or "a file"
        print(f"uamdac: error: cannot write {where}: {exc.strerror or exc}", file=sys.stderr)
        sys.exit(2)


class Console:
    """The command's standard output, which a reader that stops early (``uamdac -m … | head
    -1``) does not stop: the first write that finds the pipe closed sends the rest to
    ``os.devnull``, and the run or sweep goes on to write its files and exits as it would
    have (no ``BrokenPipeError`` from the progress line, a log line or the summary). The rest
    is the stream's own."""

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream
        self.reader_gone = False

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            self._gone()
            return len(text)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            self._gone()
            self._stream.flush()  # what it held, into os.devnull

    def _gone(self) -> None:
        self.reader_gone = True
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, self._stream.fileno())
        finally:
            os.close(devnull)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


def entry() -> None:
    """The ``uamdac`` command and ``python -m uamdac``: :func:`cli`, with the exit spared the
    interpreter's last garbage collections. At exit every object still alive is frozen
    (``gc.freeze``, the last exit hook), so the teardown frees the modules without first
    walking every object pandas, matplotlib and Hydra left (0.4 s of a sweep's exit, 0.06 s
    with it); exit codes, exit hooks and profilers are as usual."""
    atexit.register(gc.freeze)
    if not isinstance(sys.stdout, Console) and sys.stdout is not None:
        sys.stdout = Console(sys.stdout)  # a pipe's reader may stop early (| head)
    from uamdac.sweep import warm

    typed = sys.argv[1:]
    if option_error(typed) is None and mode_error(typed) is None:
        warm.start(typed)  # a server forks a sweep's workers, its imports done (uamdac.sweep.warm)
    if signal.getsignal(signal.SIGINT) is interrupts.while_starting:
        signal.signal(signal.SIGINT, signal.default_int_handler)  # the imports are done
    try:
        cli()
    except KeyboardInterrupt as exc:  # before cli's own handling of it (interrupts.noting)
        interrupts.ignore_more()
        signum = interrupts.signal_of(exc, [])
        print(f"uamdac: interrupted ({interrupts.name_of(signum)})", file=sys.stderr)
        sys.exit(interrupts.exit_code(signum))
    finally:
        warm.stop()


if __name__ == "__main__":
    entry()
