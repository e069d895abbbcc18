"""Ctrl-C (SIGINT) and SIGTERM, the same way in a single run and in a sweep's parent.

A signal raises an exception where the main thread is (:class:`KeyboardInterrupt` for
Ctrl-C, its subclass :class:`Terminated` for SIGTERM), so every ``except KeyboardInterrupt`` of
uamdac, Hydra and joblib stops the work (joblib ends its workers). Once the interrupt is
caught, every later signal is ignored (:func:`ignore_more`): a second Ctrl-C while the process
exits (joblib ending its workers, the interpreter shutting down) can no longer kill it by the
signal (exit -2) or cut the one line that says what happened. The exit code is the shell's:
130 for SIGINT, 143 for SIGTERM (:func:`exit_code`).

Only light imports: the sweeper's parent process uses it.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress

SIGNALS = (signal.SIGINT, signal.SIGTERM)
NAMES = {signal.SIGINT: "Ctrl-C", signal.SIGTERM: "SIGTERM"}


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised as an interrupt (so that whatever stops at Ctrl-C stops at it too)."""


STARTING = b"uamdac: interrupted (Ctrl-C) while starting; nothing was written\n"
"""What a Ctrl-C says while the command imports (:func:`while_starting`)."""


def while_starting(signum: int, frame: object) -> None:
    """SIGINT's handler while ``python -m uamdac`` imports Hydra and uamdac (its first second,
    before :mod:`uamdac.__main__` hands Ctrl-C to :func:`noting`): :data:`STARTING` and exit
    130, where Python would print the traceback of an import cut short. Nothing is written yet;
    a sweep workers' server started meanwhile is ended (:func:`uamdac.sweep.warm.stop`)."""
    from uamdac.sweep import warm

    warm.stop()
    os.write(2, STARTING)
    os._exit(exit_code(signum))


def started() -> None:
    """uamdac's own work begins (a run's or a job's task function, a sweep's ``sweep``): raise
    the interrupt now if a signal came while Hydra composed and the interrupt was lost there.
    Hydra's first composing (its ``get_mode``) swallows every error, and a KeyboardInterrupt
    raised inside OmegaConf can come out as OmegaConf's own error (an ``AttributeError`` when
    it left a config half-updated): the command then ran on as if no Ctrl-C had come."""
    for seen in _noted:
        if seen:
            raise interrupt(seen[0])


def interrupt(signum: int) -> KeyboardInterrupt:
    """The exception a signal raises: :class:`Terminated` for SIGTERM, else KeyboardInterrupt."""
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def exit_code(signum: int) -> int:
    """The shell's exit code of a command ended by ``signum``: 128 + its number."""
    return 128 + int(signum)


def signal_of(exc: BaseException | None, seen: list[int]) -> int:
    """The signal that ended the work: the first one ``seen``, else the one ``exc`` stands for."""
    if seen:
        return seen[0]
    return signal.SIGTERM if isinstance(exc, Terminated) else signal.SIGINT


def name_of(signum: int) -> str:
    return NAMES.get(signum, f"signal {signum}")


AGAIN_SECONDS = 1.0
"""A signal this soon after the one that raised is the same request (a double Ctrl-C): noted,
not raised again; a later one raises again (the first may have been swallowed)."""
_exiting = False
"""Set by :func:`ignore_more`: the process is exiting on a signal."""
_hooks: list[Callable[[], object]] = []
_noted: list[list[int]] = []
"""The signals seen by each :func:`noting` block the main thread is in (the outermost first)."""


@contextmanager
def on_signal(hook: Callable[[], object]) -> Iterator[None]:
    """Within the block, call ``hook`` first thing when a signal comes (in the handler,
    before the interrupt unwinds anything): a sweep's parent ends its workers there at once."""
    _hooks.append(hook)
    try:
        yield
    finally:
        _hooks.remove(hook)


@contextmanager
def noting(signals: tuple[int, ...] = SIGNALS) -> Iterator[list[int]]:
    """Within the block, ``signals`` (SIGINT and SIGTERM) raise (:class:`KeyboardInterrupt`,
    :class:`Terminated`) and every signal is recorded in the yielded list, so an interrupt is
    recognised even where a library turned it into its own error (an interrupted HiGHS solve
    reports a failed solve) or where it landed in a garbage collection and was lost. After the
    block, once a signal came, further ones stay ignored while the process exits. Outside
    the main thread: records nothing."""
    seen: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield seen
        return

    raised: list[float] = []

    def handler(signum: int, frame: object) -> None:
        seen.append(signum)
        for hook in list(_hooks):
            with suppress(Exception):
                hook()
        now = time.monotonic()
        if raised and now - raised[-1] < AGAIN_SECONDS:
            return  # a double press: the first one's unwinding is running, let it finish
        raised.append(now)
        # helper threads that the interrupt tears down (Pyomo's capture of the solver's
        # output) would each print a traceback while the process exits, and libraries log
        # the interrupt as their own failure (Pyomo: "Constructing component … failed"):
        # keep the console to the one line that says what happened (the log file keeps all)
        threading.excepthook = lambda args: None
        for console in logging.getLogger().handlers:
            if type(console) is logging.StreamHandler:
                console.setLevel(logging.CRITICAL + 1)
        raise interrupt(signum)

    previous = {s: signal.signal(s, handler) for s in signals}
    _noted.append(seen)
    try:
        yield seen
    finally:
        _noted.remove(seen)
        for signum, before in previous.items():
            signal.signal(signum, signal.SIG_IGN if seen or _exiting else before)


def ignore_more() -> None:
    """Ignore every further SIGINT and SIGTERM (the process is exiting on the first), here
    and in every :func:`noting` block this one is inside."""
    global _exiting
    _exiting = True
    if threading.current_thread() is threading.main_thread():
        for signum in SIGNALS:
            signal.signal(signum, signal.SIG_IGN)
