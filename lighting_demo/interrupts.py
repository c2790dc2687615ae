"""Stopping on Ctrl-C (SIGINT), SIGTERM and SIGHUP at any moment, cleanly.

While `stopping_on_signals()` lasts (the command line's `main`), each of the three raises
`Stopped`, a KeyboardInterrupt, where the program is: every `except BaseException` cleanup
runs (images.write_together removes its temporary files) and `main` exits with 128 + the
signal's number.

Some code must not be stopped half-way, and runs inside `deferred()`, which holds a signal
back until the block ends and then raises it:
- trimesh's imports and its mesh code catch BaseException (an optional import, a sparse
  matrix's fallback): a KeyboardInterrupt there is swallowed, or leaves trimesh half-made;
- moderngl calls back into Python from C while it makes a context or builds a program (an
  Attribute, a Uniform, a GL function from the loader): an exception there crashes the
  process (SIGSEGV), as it cannot undo what it has half-made;
- the few statements that make a file and record it for the cleanup, and the renames that
  put several outputs in place together.
What is held back is short (a mesh's parse: as long as the mesh takes), or C code that Python
could not interrupt anyway. A second signal while one is held back ends the process at once,
as that signal would without a handler: whoever sent it twice will not wait (a temporary
file left then is removed by the next run that writes there, images.py).
"""
from __future__ import annotations

import contextlib
import signal
import threading

SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                if hasattr(signal, name))
WORDS = {"SIGINT": "interrupted", "SIGTERM": "terminated", "SIGHUP": "hung up"}

_held = 0            # deferred() blocks open in the main thread (where handlers run)
_pending: list = []  # the signals that came meanwhile


class Stopped(KeyboardInterrupt):
    """One of SIGNALS came (SIGINT for a KeyboardInterrupt that code raised)."""

    def __init__(self, signum: int = signal.SIGINT):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def exit_status(self) -> int:
        return 128 + self.signum   # the shell's status for a command the signal ended

    @property
    def word(self) -> str:
        return WORDS[signal.Signals(self.signum).name]


def _stop(signum: int, frame) -> None:
    if not _held:
        raise Stopped(signum)
    if _pending:   # the second while one is held back
        signal.signal(signum, signal.SIG_DFL)
        signal.raise_signal(signum)
    _pending.append(signum)


@contextlib.contextmanager
def stopping_on_signals():
    """SIGINT, SIGTERM and SIGHUP raise Stopped while this lasts; the handlers that were there
    are put back after (`main` called from a test leaves pytest's own)."""
    previous = {}
    _pending.clear()   # nothing from an earlier call (main called again from a test)
    try:
        for signum in SIGNALS:
            previous[signum] = signal.signal(signum, _stop)
        yield
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, signal.SIG_DFL if handler is None else handler)
        _pending.clear()


@contextlib.contextmanager
def deferred():
    """The block runs to its end whatever signal comes; a signal that came meanwhile is raised
    (as Stopped) as it ends. Outside stopping_on_signals() (lighting_demo as a library) this
    holds nothing back."""
    global _held
    if threading.current_thread() is not threading.main_thread():
        yield   # signals interrupt only the main thread
        return
    _held += 1   # (a signal before the `try` is noted like one inside it)
    try:
        yield
    finally:
        _held -= 1
        if not _held and _pending:
            signum = _pending[0]
            _pending.clear()
            raise Stopped(signum)
