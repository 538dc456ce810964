"""Byte transports for the HIL link and the fault-injecting wrapper.

A transport has ``write(frame)`` (one whole frame per call) and ``read(timeout) -> bytes``
(what has arrived, ``b""`` after ``timeout`` seconds); a lost link raises
:class:`LinkDown`. Three kinds: a pyserial port (host side, a real board or the virtual
rig's pseudo-terminal), a raw file descriptor (the virtual rig's pty master) and an
in-process link on a virtual clock (deterministic tests, see :mod:`looplab.deploy.hil.bench`).

:class:`FaultyTransport` wraps any of them and drops, corrupts, delays or duplicates
frames with a seeded RNG, or cuts the link at a given time: faults live in the
transport, never in the controller.
"""

from __future__ import annotations

import contextlib
import errno
import math
import os
import select
from dataclasses import dataclass

import numpy as np


class LinkDown(ConnectionError):
    """The other end is gone (port closed, device removed, process killed)."""


class SerialTransport:
    """A pyserial port (``serial.Serial`` or anything with its read/write API)."""

    def __init__(self, port, baudrate: int = 115200):
        import serial

        self._exc = (serial.SerialException, OSError)
        if isinstance(port, str):
            try:
                port = serial.Serial(port, baudrate=baudrate, timeout=0)
                port.reset_input_buffer()  # bytes of an earlier run are not this run's
            except self._exc as exc:
                raise ValueError(f"--port {port}: cannot open ({exc})") from None
        self.port = port

    def write(self, data: bytes) -> None:
        try:
            self.port.write(data)
        except self._exc as exc:
            raise LinkDown(f"write failed: {exc}") from None

    def read(self, timeout: float) -> bytes:
        try:
            self.port.timeout = max(0.0, timeout)
            first = self.port.read(1)
            if not first:
                return b""
            n = self.port.in_waiting
            return first + (self.port.read(n) if n else b"")
        except self._exc as exc:
            raise LinkDown(f"read failed: {exc}") from None

    def close(self):
        with contextlib.suppress(self._exc):
            self.port.close()


class FdTransport:
    """A raw file descriptor (the pty master of the virtual rig), non-blocking."""

    def __init__(self, fd: int):
        self.fd = fd
        os.set_blocking(fd, False)
        self.dropped_writes = 0

    def write(self, data: bytes) -> None:
        try:
            os.write(self.fd, data)
        except BlockingIOError:
            # nobody reads the other end: a serial line loses the bytes too
            self.dropped_writes += 1
        except OSError as exc:
            raise LinkDown(f"write failed: {exc}") from None

    def read(self, timeout: float) -> bytes:
        try:
            r, _, _ = select.select([self.fd], [], [], max(0.0, timeout))
            if not r:
                return b""
            return os.read(self.fd, 4096)
        except BlockingIOError:
            return b""
        except OSError as exc:
            if exc.errno == errno.EIO:
                raise LinkDown("the other end closed the terminal") from None
            raise LinkDown(f"read failed: {exc}") from None


class VirtualClock:
    """Simulated time for in-process runs: whoever drives the run sets ``t``."""

    def __init__(self, t: float = 0.0):
        self.t = t

    def __call__(self) -> float:
        return self.t


class VirtualEnd:
    """One end of an in-process link: bytes arrive after a latency plus their time on a
    serial line at ``baud`` (10 bits per byte), in order."""

    def __init__(self, clock: VirtualClock, latency: float, baud: float):
        self.clock = clock
        self.latency = latency
        self.baud = baud
        self.peer: VirtualEnd | None = None
        self._inbox: list[tuple[float, bytes]] = []
        self._last_due = -math.inf

    @classmethod
    def pair(cls, clock, latency: float = 5e-4, baud: float = 115200.0):
        a, b = cls(clock, latency, baud), cls(clock, latency, baud)
        a.peer, b.peer = b, a
        return a, b

    def write(self, data: bytes) -> None:
        peer = self.peer
        if peer is None:  # built directly, not by pair(): no other end to deliver to
            raise LinkDown("virtual link end has no peer (make ends with VirtualEnd.pair)")
        due = max(self.clock() + self.latency + 10.0 * len(data) / self.baud, peer._last_due)
        peer._last_due = due
        peer._inbox.append((due, bytes(data)))

    def read(self, timeout: float = 0.0) -> bytes:
        now = self.clock()
        out = b""
        while self._inbox and self._inbox[0][0] <= now + 1e-15:
            out += self._inbox.pop(0)[1]
        return out

    def next_due(self):
        return self._inbox[0][0] if self._inbox else None


@dataclass(frozen=True)
class FaultPlan:
    """Per-frame fault probabilities of a :class:`FaultyTransport`.

    Attributes
    ----------
    drop, corrupt, duplicate, delay : float
        Probability per written frame (0..1) of losing it, flipping 1 to 3 of its bits,
        sending it twice, holding it back by ``delay_s``.
    delay_s : float
        Extra latency of a delayed frame, s.
    disconnect_at : float or None
        From this time on (transport clock) nothing goes through in either direction.
    start_at : float
        No faults before this time (the handshake).
    seed : int
        Seed of the fault RNG (numpy ``default_rng``).
    """

    drop: float = 0.0
    corrupt: float = 0.0
    duplicate: float = 0.0
    delay: float = 0.0
    delay_s: float = 0.024
    disconnect_at: float | None = None
    start_at: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ("drop", "corrupt", "duplicate", "delay"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 0.0 <= v <= 1.0):
                raise ValueError(f"fault {name}={v!r}: must be a probability in [0, 1]")
        if not (math.isfinite(self.delay_s) and self.delay_s >= 0):
            raise ValueError(f"fault delay_s={self.delay_s!r}: must be >= 0")


class FaultyTransport:
    """Wrap ``inner`` and inject the faults of ``plan`` into what is *written*.

    ``log`` lists every injected fault as ``(time, kind, frame bytes)``, so a test can
    check the receiver reported each one. Wrap each end's sending side to fault both
    directions.
    """

    def __init__(self, inner, plan: FaultPlan, clock):
        self.inner = inner
        self.plan = plan
        self.clock = clock
        self.rng = np.random.default_rng(plan.seed)
        self._held: list[tuple[float, bytes]] = []
        self.log: list[tuple[float, str, bytes]] = []

    def _cut(self) -> bool:
        return self.plan.disconnect_at is not None and self.clock() >= self.plan.disconnect_at

    def pump(self) -> None:
        """Send the held-back frames that are due."""
        now = self.clock()
        while self._held and self._held[0][0] <= now + 1e-15:
            data = self._held.pop(0)[1]
            if not self._cut():
                self.inner.write(data)

    def next_due(self):
        return self._held[0][0] if self._held else None

    def write(self, data: bytes) -> None:
        self.pump()
        now = self.clock()
        if self._cut():
            self.log.append((now, "disconnected", data))
            return
        # always draw the same numbers per frame, so one seed gives one fault pattern
        r = self.rng.random(4)
        nflip = int(self.rng.integers(1, 4))
        bits = self.rng.choice(8 * len(data), size=nflip, replace=False)
        p = self.plan
        if now < p.start_at:
            self.inner.write(data)
            return
        if r[0] < p.drop:
            self.log.append((now, "drop", data))
            return
        if r[1] < p.corrupt:
            b = bytearray(data)
            for bit in bits:
                b[bit // 8] ^= 1 << (bit % 8)
            self.log.append((now, "corrupt", data))
            data = bytes(b)
        copies = 1
        if r[2] < p.duplicate:
            self.log.append((now, "duplicate", data))
            copies = 2
        if r[3] < p.delay:
            self.log.append((now, "delay", data))
            for _ in range(copies):
                self._held.append((now + p.delay_s, data))
            return
        for _ in range(copies):
            self.inner.write(data)

    def read(self, timeout: float) -> bytes:
        self.pump()
        data = self.inner.read(timeout)
        if self._cut():
            return b""
        return data
