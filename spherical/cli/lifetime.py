"""Process lifetimes of a batch: stop signals as a flag, workers that die
with their parent.

- :class:`StopFlag` turns SIGINT / SIGTERM / SIGHUP into a flag that the
  batch's loops check at safe points (between waits), instead of an exception
  raised at any bytecode, which can land inside the process pool's own locks
  and leave its shutdown waiting forever.
- :func:`signals_blocked` keeps terminal signals (Ctrl-C's SIGINT, SIGHUP)
  blocked in the creating thread while worker processes are created: a
  worker starts with them blocked, so it never sees them (a Ctrl-C during its
  start-up prints no traceback), and the parent's handler still gets them.
- :func:`die_with_parent`, run first in each worker, makes the worker end when
  its parent does, however the parent ends (``kill -9`` included):
  ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` on Linux, and everywhere a watcher
  thread that ends the process (removing its partial outputs first) when the
  parent process is gone.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from contextlib import contextmanager

__all__ = ["StopFlag", "install_handlers", "restore_handlers", "signals_blocked", "die_with_parent", "on_terminate",
           "STOP_SIGNALS", "TERMINAL_SIGNALS", "PARENT_POLL_SECONDS"]

#: The signals that stop a command as Ctrl-C does (exit status 130, no
#: traceback, no partial output): SIGINT, SIGTERM and SIGHUP where they exist.
STOP_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGTERM", "SIGHUP")
                     if hasattr(signal, n))

#: The signals a terminal sends to every process of the foreground job
#: (Ctrl-C, hang-up): workers are created with them blocked.
TERMINAL_SIGNALS = tuple(getattr(signal, n) for n in ("SIGINT", "SIGHUP")
                         if hasattr(signal, n))

#: How often a worker's watcher thread looks for its parent.
PARENT_POLL_SECONDS = 0.25


class StopFlag:
    """A flag set by stop signals while installed.

    Parameters
    ----------
    signals : sequence of int
        The signals that set it (e.g. SIGINT, SIGTERM, SIGHUP).

    Notes
    -----
    Installed with ``with StopFlag(signals) as stop:`` (from the main thread;
    elsewhere it installs nothing and is never set), the previous handlers
    are restored on exit.  :meth:`check` raises ``KeyboardInterrupt`` once
    the flag is set: call it where stopping is safe.
    """

    def __init__(self, signals):
        self.signals = tuple(signals)
        self.event = threading.Event()
        self.signum = None
        self._previous = {}

    def _handler(self, signum, frame):
        self.signum = signum
        self.event.set()

    def is_set(self):
        """Whether a stop signal has arrived."""
        return self.event.is_set()

    def check(self):
        """Raise ``KeyboardInterrupt`` if a stop signal has arrived."""
        if self.event.is_set():
            raise KeyboardInterrupt

    def __enter__(self):
        self._previous = install_handlers(self.signals, self._handler)
        return self

    def __exit__(self, *exc):
        restore_handlers(self._previous)
        self._previous = {}
        return False


def install_handlers(signals, handler):
    """Install ``handler`` for ``signals``; the handlers it replaced.

    A signal the caller ignores (``nohup``, a background job) stays ignored.
    Off the main thread, where handlers cannot be set, nothing is installed.

    Parameters
    ----------
    signals : sequence of int
    handler : callable
        ``handler(signum, frame)``.

    Returns
    -------
    dict of int -> handler
        For :func:`restore_handlers`.
    """
    previous = {}
    if threading.current_thread() is not threading.main_thread():
        return previous
    for sig in signals:
        if signal.getsignal(sig) is signal.SIG_IGN:
            continue
        try:
            previous[sig] = signal.signal(sig, handler)
        except (OSError, ValueError):  # pragma: no cover - not settable here
            pass
    return previous


def restore_handlers(previous):
    """Put back the handlers :func:`install_handlers` replaced."""
    for sig, handler in previous.items():
        signal.signal(sig, handler if handler is not None else signal.SIG_DFL)


@contextmanager
def signals_blocked(signals=TERMINAL_SIGNALS):
    """Create processes that never see ``signals``; this one still gets them.

    For the block, ``signals`` are blocked in the calling thread only.
    Processes started from it (``fork`` and ``exec`` keep the signal mask)
    begin with them blocked, so a Ctrl-C during a worker's start-up never
    reaches it (the worker then ignores them for good: the batch's worker
    initializer).  This process's handlers are left in place: a signal sent
    to the process meanwhile goes to another thread that does not block it,
    or stays pending until the block ends, and is handled either way.
    POSIX only; elsewhere it does nothing.

    Notes
    -----
    Ignoring the signals for the block (so that children would start with
    them ignored) loses a Ctrl-C: the kernel hands a process-directed signal
    to any thread that does not block it, and an ignored signal is then
    dropped.  ``multiprocessing``'s resource tracker unblocks SIGINT and
    SIGTERM after starting itself; it is started before the block so that
    nothing inside it changes the mask.
    """
    if not hasattr(signal, "pthread_sigmask") or not signals:
        yield
        return
    try:
        from multiprocessing import resource_tracker

        resource_tracker.ensure_running()
    except (ImportError, OSError):  # pragma: no cover - no tracker here
        pass
    old = signal.pthread_sigmask(signal.SIG_BLOCK, signals)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


#: The module that keeps the list of this process's partial outputs.
_IO_MODULE = __name__.rsplit(".", 2)[0] + ".mesh.io"


def _exit_now(code):
    """Remove this process's partial outputs and end it at once.

    Nothing is imported here: it runs in signal handlers, which can interrupt
    an import (a worker stopped while it imports numpy), and a process that
    has not loaded the write path has no partial output to remove.
    """
    try:
        io = sys.modules.get(_IO_MODULE)
        remove_pending = getattr(io, "remove_pending", None)
        if remove_pending is not None:
            remove_pending()
    finally:
        os._exit(code)


def on_terminate(signum, frame):
    """A worker's SIGTERM handler: remove partial outputs, exit 128 + signum."""
    _exit_now(128 + signum)


def _set_pdeathsig(sig):
    """``prctl(PR_SET_PDEATHSIG, sig)`` on Linux; False where unavailable."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        PR_SET_PDEATHSIG = 1
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):  # pragma: no cover - no prctl
        return False


def _watch(parent_pid, interval):
    import time

    while True:
        time.sleep(interval)
        if os.getppid() != parent_pid:
            _exit_now(1)


def die_with_parent(parent_pid, *, interval=PARENT_POLL_SECONDS):
    """Make this process end when the process ``parent_pid`` ends.

    Parameters
    ----------
    parent_pid : int
        The parent's process id (passed in by the parent: if it already
        died, this process's parent is another one and it ends at once).
    interval : float, default: :data:`PARENT_POLL_SECONDS`
        How often the watcher thread looks.

    Notes
    -----
    On Linux the kernel sends SIGKILL when the parent dies
    (``PR_SET_PDEATHSIG``): immediate, even while this process runs a long
    call that holds the interpreter.  The watcher thread (a daemon, every
    platform) removes the partial outputs of this process and ends it when
    it sees another parent; SIGTERM does the same (:func:`on_terminate`).
    """
    _set_pdeathsig(signal.SIGKILL)
    if hasattr(signal, "SIGTERM"):
        signal.signal(signal.SIGTERM, on_terminate)
    if os.getppid() != parent_pid:
        _exit_now(1)
    threading.Thread(target=_watch, args=(parent_pid, interval), daemon=True,
                     name="spherical-parent-watch").start()
