"""Progress bars on stderr for the long steps of a command (tqdm).

Bars are off unless the command line turns them on (:func:`enable`, from ``cli/main.py``: no
``--json``, and stderr a terminal); a library call shows none unless asked (``progress=True``).
The batches of the engine (:func:`looplab.engine.mimo.run_system_batch`,
:func:`~looplab.engine.mimo.run_system_metrics`) take ``progress=None`` as "the command
line's choice": a transient bar over their runs, shown only once the batch has taken more than
:data:`DELAY_S` (so that a batch of three runs does not flash one), and none where a bar over
runs is already open (a study's own). :func:`label` names the bars of a step
(``sweep wood-berry``, ``reproduce ch06``).
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from tqdm import tqdm  # no type stubs: Any to mypy

_state: dict[str, Any] = {"on": False, "stream": None, "pid": None}
_labels: list[str] = []

#: an automatic bar appears only after its batch has run this long (seconds; the environment's
#: ``LOOPLAB_PROGRESS_DELAY`` replaces it)
DELAY_S = 1.0


def _delay() -> float:
    try:
        return max(0.0, float(os.environ["LOOPLAB_PROGRESS_DELAY"]))
    except (KeyError, ValueError):
        return DELAY_S


def enable(on: bool = True, stream: TextIO | None = None) -> None:
    """Turn the automatic bars on (the command line, for a person at a terminal) or off, in this
    process only (a forked worker draws none)."""
    _state["on"] = bool(on)
    _state["stream"] = stream
    _state["pid"] = os.getpid()


def _stream() -> TextIO:
    stream: TextIO | None = _state["stream"]
    return stream or sys.stderr


def enabled() -> bool:
    """Whether automatic bars are on: turned on, and stderr still a terminal."""
    if not _state["on"] or _state.get("pid") != os.getpid():
        return False
    try:
        return bool(_stream().isatty())
    except (AttributeError, ValueError):  # closed or replaced by something without isatty
        return False


@contextlib.contextmanager
def label(text: str) -> Iterator[None]:
    """Name the automatic bars opened inside the block."""
    _labels.append(text)
    try:
        yield
    finally:
        _labels.pop()


def _run_bar_open() -> bool:
    """A bar over runs is already on the screen (a study's or a command's own)."""
    try:
        from tqdm import tqdm

        return any(getattr(b, "unit", "") == "run" and not getattr(b, "disable", True) for b in list(tqdm._instances))
    except Exception:  # tqdm's registry of bars is private: no bar known
        return False


def bar(total: int, progress: bool | None = None, desc: str | None = None, unit: str = "run") -> tqdm | None:
    """A tqdm bar over ``total`` items, or None: ``progress`` True always a bar, False never,
    None where the command line turned bars on and no bar over runs is open (then it shows only
    after :data:`DELAY_S` and clears itself when done)."""
    if progress is False or total <= 0:
        return None
    auto = progress is None
    if auto and (not enabled() or _run_bar_open()):
        return None
    from tqdm import tqdm

    name = desc or (_labels[-1] if _labels else "runs")
    return tqdm(
        total=total,
        desc=name,
        unit=unit,
        file=_stream(),
        leave=not auto,
        delay=_delay() if auto else 0.0,
        dynamic_ncols=True,
    )


def write(text: str) -> None:
    """A line on stderr that does not break an open bar."""
    from tqdm import tqdm

    tqdm.write(text, file=_stream())


class _LineWriter:
    """A stand-in for stderr while a bar is open: each line goes through ``tqdm.write``, so that
    the messages of a study (printed to ``sys.stderr``) land above the bar, not inside it."""

    def __init__(self, stream: TextIO) -> None:
        self._stream, self._buf = stream, ""

    def write(self, s: str) -> int:
        # a bar of someone else's redrawing itself, or another thread (the Ctrl-C watchdog's
        # line must not wait on tqdm's lock): straight through
        if (not self._buf and s.startswith("\r")) or threading.current_thread() is not threading.main_thread():
            return self._stream.write(s)
        self._buf += s
        while "\n" in self._buf:
            line, self._buf = self._buf.split("\n", 1)
            write(line)
        return len(s)

    def flush(self) -> None:
        if self._buf:
            write(self._buf)
            self._buf = ""
        self._stream.flush()

    def isatty(self) -> bool:
        return self._stream.isatty()

    def fileno(self) -> int:
        return self._stream.fileno()

    def __getattr__(self, name: str) -> Any:  # whatever the wrapped stream has
        return getattr(self._stream, name)


@contextlib.contextmanager
def lines_above_bars() -> Iterator[None]:
    """While the block runs with bars on, lines written to ``sys.stderr`` are printed above the
    bars (tqdm's "redirecting writing"); a no-op where bars are off."""
    if not enabled():
        yield
        return
    real = sys.stderr
    previous = _state["stream"]
    _state["stream"] = real
    sys.stderr = _LineWriter(real)
    try:
        yield
    finally:
        with contextlib.suppress(Exception):
            sys.stderr.flush()
        sys.stderr = real
        _state["stream"] = previous
