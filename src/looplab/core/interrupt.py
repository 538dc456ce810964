"""Ctrl-C that always stops a command: exit 130 within a second or two, one line, no traceback.

Python turns SIGINT into ``KeyboardInterrupt`` in the main thread, and that is not enough here:

- during a numba compile, llvmlite calls back into Python from C (its object cache), and an
  exception raised in such a ctypes callback is printed and *ignored*: the compile, and then
  the whole run, goes on as if no Ctrl-C had come;
- a parent leaving a ``ProcessPoolExecutor`` waits for its workers, which may sit in a lock.

So :func:`handling` installs a handler that records the interrupt, raises ``KeyboardInterrupt``
only where Python code of ours can unwind (never inside numba or llvmlite, whose compile cannot
be cut), and starts a watchdog: if the process is still alive ``GRACE_S`` later, the watchdog
ends the worker processes and leaves with status 130. Code that writes results calls
:func:`check` first, so that a run interrupted during a compile writes nothing.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator
from types import FrameType

#: how long the process may take to unwind by itself after Ctrl-C before the watchdog ends it
GRACE_S = 1.0
EXIT_STATUS = 130  # 128 + SIGINT, the shell's convention

_interrupted = threading.Event()
_consumed = threading.Event()  # set by a command that ends on Ctrl-C by design (hil serve)
_announced = threading.Lock()
_message = "looplab: interrupted"

#: frames of these packages are inside a compile: raising there is swallowed (llvmlite's
#: callbacks) or leaves numba's compiler state half-built
_NO_RAISE = (f"{os.sep}numba{os.sep}", f"{os.sep}llvmlite{os.sep}")


def interrupted() -> bool:
    """Whether a Ctrl-C has arrived in this process."""
    return _interrupted.is_set()


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a Ctrl-C has arrived (call before writing results)."""
    if _interrupted.is_set():
        raise KeyboardInterrupt


def announce() -> None:
    """Print the one line, once per process, however many paths reach it."""
    if _announced.acquire(blocking=False):
        with contextlib.suppress(Exception):
            sys.stderr.write(_message + "\n")
            sys.stderr.flush()


def _end_workers() -> None:
    import multiprocessing

    for child in multiprocessing.active_children():
        with contextlib.suppress(Exception):
            child.kill()


def _leave() -> None:
    announce()
    _end_workers()
    with contextlib.suppress(Exception):
        sys.stdout.flush()
    os._exit(EXIT_STATUS)


def _watchdog() -> None:
    if not _consumed.wait(GRACE_S):
        _leave()


def unwound() -> None:
    """The command unwound to its top after Ctrl-C: end any workers left, cancel the watchdog
    (the caller exits 130 itself), print the one line."""
    announce()
    _end_workers()
    _consumed.set()


def consumed() -> None:
    """A command that ends on Ctrl-C by design (a server) took the interrupt: cancel the
    watchdog and go on normally."""
    _consumed.set()
    _interrupted.clear()


def _inside_compile(frame: FrameType | None) -> bool:
    while frame is not None:
        if any(p in frame.f_code.co_filename for p in _NO_RAISE):
            return True
        frame = frame.f_back
    return False


def _handler(signum: int, frame: FrameType | None) -> None:
    if _interrupted.is_set():  # a second Ctrl-C: leave now
        _leave()
    _interrupted.set()
    _consumed.clear()
    threading.Thread(target=_watchdog, name="looplab-interrupt", daemon=True).start()
    if not _inside_compile(frame):
        raise KeyboardInterrupt


@contextlib.contextmanager
def handling(message: str = "looplab: interrupted") -> Iterator[None]:
    """Install the handler for the block (main thread only; elsewhere a no-op), then put the
    previous one back."""
    global _message
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _message = message
    previous = signal.signal(signal.SIGINT, _handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
