"""The simulated testbed as a serial device: the plant side of a HIL run.

:class:`RigCore` is the rig without input/output (it is handed bytes and a time and
returns frames), so the same code serves a pseudo-terminal in real time, in lock-step,
or an in-process link on a virtual clock. Its plant is looplab's own: the set-up's
plant record (``looplab.models.birotor.deriv``), the engine's sensor kernel and
:func:`looplab.engine.loop.plant_period` (the engine's inner loop, dead time through
``delayed_command``). Per tick ``k`` it samples the angle and sends MEASUREMENT k;
the COMMAND for tick k enters the dead-time line and the plant is integrated over
``[k Ts, (k+1) Ts)`` before MEASUREMENT k+1: the order of the engine's loop, so a
fault-free lock-step run reproduces :func:`looplab.setups.birotor.simulate`.

Watchdog (the board's own): a command that has not arrived when the rig closes its
tick is *missing*; the first missing command holds the previous output, the second
and later ones apply the safe output u = 0 (both rotors at u_lowest), so the rotors
are idle at most two periods after commands stop.
"""

from __future__ import annotations

import math
import os
import sys
import time

import numpy as np

from ...engine import loop as L
from ...engine.simulate import pack_config
from ...models.birotor import TABLE2, BirotorParams, distribute
from ...setups.birotor import PAPER_SIGMA, BirotorScenario, build
from ...core.pcg64 import pcg64_state, quiet
from . import protocol as P

HOLD_PERIODS = 1  # missing commands answered by holding before the safe output


class RigCore:
    """The virtual rig: plant, sensor, dead time and watchdog, without I/O.

    Parameters
    ----------
    params : BirotorParams
        The simulated plant.
    seed : int
        Sensor-noise seed; noise row k is the k-th draw of numpy ``default_rng(seed)``,
        as in the engine.
    sigma, oversample, quantization : float, int, float
        Sensor as in :class:`looplab.setups.birotor.BirotorScenario`.
    inner_step, integrator, alpha0 : float, str, float
        Plant integration as in the scenario.
    lockstep : bool
        Announced to the host: the rig waits for each command (the driver's choice).
    """

    def __init__(
        self,
        params: BirotorParams = TABLE2,
        seed: int = 0,
        sigma: float = PAPER_SIGMA,
        oversample: int = 1,
        quantization: float = 0.0,
        inner_step: float = 0.004,
        integrator: str = "rk4",
        alpha0: float = 0.0,
        lockstep: bool = False,
    ):
        self.params = params
        self.seed = seed
        self.opts = dict(
            sigma=sigma,
            oversample=oversample,
            quantization=quantization,
            inner_step=inner_step,
            integrator=integrator,
            alpha0=alpha0,
        )
        BirotorScenario(plant=params, **self.opts)  # validate now, not at the first HELLO
        self.lockstep = lockstep
        self.parser = P.Parser()
        self.seq = 0
        self.state = "idle"  # idle | running | done
        self.session = None
        self.events: list[dict] = []
        self.runs = 0

    # -- helpers ---------------------------------------------------------------------
    def _send(self, msg) -> bytes:
        f = P.encode(msg, self.seq)
        self.seq = (self.seq + 1) & 0xFFFF
        return f

    def _event(self, now, kind, tick=None, **detail):
        self.events.append({"t": now, "tick": tick, "event": kind, **detail})

    def _start(self, hello: P.Hello, now: float):
        ts = hello.ts
        if not (math.isfinite(ts) and 1e-4 <= ts <= 1.0):
            self._event(now, "hello_rejected", detail=f"period {ts!r} s outside [1e-4, 1]")
            return []
        n = int(hello.n_ticks)
        sc = BirotorScenario(plant=self.params, Ts=ts, duration=max(n, 1) * ts, **self.opts)
        plant, ctrl, ref, loop, sensor, _ = build(sc)
        cfg = pack_config(plant, ctrl, ref, loop, sensor)
        self.ts = ts
        self.n = n
        self.nsub = int(cfg[L.E_NSUB])
        self.method = cfg[L.E_METHOD]
        self.tau = cfg[L.E_TAU]
        self.umax = cfg[L.E_UMAX]
        self.sigma, self.nover, self.quant = sensor.sigma, sensor.oversample, sensor.quantization
        self.deriv, self.output = plant.deriv, plant.output
        # the engine's plant_period runs lanes: this rig is one lane
        self.pps = np.asarray(plant.params, float)[None]
        self.pp = self.pps[0]
        self.x = np.array(plant.x0, dtype=float)
        nx = self.x.shape[0]
        self.work = [np.zeros(nx) for _ in range(5)]
        self.cmd = np.zeros((4, 1))
        self.live = np.ones(1, dtype=bool)
        self.widx = np.zeros(1, dtype=np.int64)
        self.w = np.zeros((1, 1))
        self.dist = np.zeros((1, 0, 3))
        self.wsig = np.zeros((1, 0, 1))
        self.hists = np.zeros((1, int(math.floor(self.tau / ts)) + 3))
        self.hist = self.hists[0]
        self.rng = pcg64_state(self.seed)  # the engine's noise stream (looplab.core.pcg64)
        self.k = 0  # the tick whose measurement is out and whose command is awaited
        self.t0 = now
        self.cmds: dict[int, P.Command] = {}
        self.flags = 0
        self.missed = 0
        self.last_u = 0.0
        self.applied: list[tuple[int, float, float, float]] = []  # (tick, u, u1, u2)
        self.measured: list[tuple[int, float, float]] = []  # (tick, measured, true angle)
        self.meas_sent_at = None
        self.session = hello.session
        self.state = "running"
        self.runs += 1
        self._event(now, "run_started", session=hello.session, ts=ts, n_ticks=n)
        flags = P.PF_LOCKSTEP if self.lockstep else 0
        return [self._send(P.Params(hello.session, ts, self.params.u_lowest, self.params.u_max, n, flags))]

    # -- the driver's interface ------------------------------------------------------
    def next_tick_time(self):
        """When the current tick closes in real time (None when no run is on)."""
        if self.state != "running":
            return None
        return self.t0 + self.k * self.ts if self.meas_sent_at is None else self.t0 + (self.k + 1) * self.ts

    def command_ready(self) -> bool:
        """Lock-step: the awaited command (or the first measurement) can go ahead."""
        return self.state == "running" and (self.meas_sent_at is None or self.k in self.cmds)

    def receive(self, data: bytes, now: float) -> list[bytes]:
        out = []
        for fr in self.parser.feed(data):
            m = fr.msg
            if isinstance(m, P.Hello):
                if self.state == "running" and m.session == self.session:
                    flags = P.PF_LOCKSTEP if self.lockstep else 0
                    out.append(
                        self._send(P.Params(m.session, self.ts, self.params.u_lowest, self.params.u_max, self.n, flags))
                    )
                else:
                    out += self._start(m, now)
            elif isinstance(m, P.Bye):
                if self.state == "running":
                    self._event(now, "run_ended", tick=self.k)
                    self.state = "done"
            elif isinstance(m, P.Command) and self.state == "running":
                self._command(m, now)
        return out

    def _command(self, c: P.Command, now: float):
        if c.tick < self.k or (c.tick == self.k and self.meas_sent_at is None):
            self.flags |= P.MF_CMD_LATE
            self._event(now, "command_late", tick=c.tick)
            return
        if c.tick > self.k + 4:
            self.flags |= P.MF_CMD_BAD
            self._event(now, "command_bad", tick=c.tick, detail="tick too far ahead of the rig")
            return
        # a command for a tick the rig has not reached: the host's hold or safe output
        # for a measurement it gave up on while this rig ran late; kept for that tick
        if c.tick in self.cmds:
            self._event(now, "command_duplicate", tick=c.tick, detail="the first copy counts")
            return
        ok = math.isfinite(c.u) and abs(c.u) <= self.umax * (1 + 1e-12)
        if ok:
            e1, e2 = distribute(c.u, self.params.u_lowest, self.umax)
            ok = abs(e1 - c.u1) <= 1e-12 and abs(e2 - c.u2) <= 1e-12
        if not ok:
            self.flags |= P.MF_CMD_BAD
            self._event(
                now,
                "command_bad",
                tick=c.tick,
                u=c.u,
                u1=c.u1,
                u2=c.u2,
                detail=f"outside +-u_max={self.umax} or not the Fig. 4 split",
            )
            return
        self.cmds[c.tick] = c

    def tick(self, now: float) -> list[bytes]:
        """Close the current tick (apply its command, integrate) and open the next one."""
        if self.state != "running":
            return []
        if self.meas_sent_at is not None:
            k = self.k
            c = self.cmds.pop(k, None)
            for j in [j for j in self.cmds if j < k]:
                del self.cmds[j]
            if c is None:
                self.missed += 1
                self.flags |= P.MF_CMD_MISSING
                if self.missed > HOLD_PERIODS:
                    u = 0.0
                    self._event(now, "command_missing", tick=k, detail="safe output")
                    if self.missed == HOLD_PERIODS + 1:
                        self._event(now, "rig_safe_output", tick=k, detail="no command for 2 periods: u = 0")
                    self.flags |= P.MF_RIG_SAFE
                else:
                    u = self.last_u
                    self._event(now, "command_missing", tick=k, detail="holding the last command")
            else:
                if self.missed > HOLD_PERIODS:
                    self._event(now, "rig_commands_restored", tick=k)
                self.missed = 0
                u = c.u
            uc = min(max(u, -self.umax), self.umax)
            self.last_u = uc
            self.hist[k % self.hist.shape[0]] = uc
            u1, u2 = distribute(uc, self.params.u_lowest, self.umax)
            self.applied.append((k, uc, u1, u2))
            k1, k2, k3, k4, xt = self.work
            L.plant_period(
                self.deriv,
                self.x,
                self.pps,
                self.hists,
                k,
                self.ts,
                self.nsub,
                self.tau,
                self.method,
                self.dist,
                self.wsig,
                self.widx,
                1.0,
                self.w,
                self.cmd,
                k1,
                k2,
                k3,
                k4,
                xt,
            )
            self.k = k + 1
            if self.n and self.k >= self.n:
                self._event(now, "run_complete", tick=k)
                self.state = "done"
                return []
            if not all(math.isfinite(v) for v in self.x):
                self._event(now, "plant_diverged", tick=self.k)
                self.state = "done"
                return []
        y = self.output(self.x, self.pp)
        with quiet():
            ym = L.sense(y, self.rng, self.sigma, self.nover, self.quant)
        flags, self.flags = self.flags, 0
        self.meas_sent_at = now
        self.measured.append((self.k, ym, y))
        return [self._send(P.Measurement(self.k, ym, y, flags))]


def serve_pty(
    rig: RigCore,
    realtime: bool = True,
    once: bool = False,
    lockstep_timeout: float = 1.0,
    host_timeout: float = 2.0,
    announce=None,
    stop=None,
    log=sys.stderr,
):
    """Serve ``rig`` on a new pseudo-terminal until killed (or one run with ``once``).

    ``announce(path)`` is called with the device path the host opens (pyserial);
    ``stop()`` returning True ends serving. Real time: tick k closes at t0 + (k+1) Ts
    (integer ticks, no drift). Lock-step: a tick closes when its command arrives or
    after ``lockstep_timeout`` s. A running rig without commands for ``host_timeout``
    s drops the run (the host is gone).
    """
    import tty

    from .transport import FdTransport, LinkDown

    master, slave = os.openpty()
    tty.setraw(slave)  # no echo, no line discipline: a byte pipe, as a USB serial port
    path = os.ttyname(slave)
    (announce or (lambda p: print(p, flush=True)))(path)
    tr = FdTransport(master)
    clock = time.monotonic
    nev = 0
    try:
        while not (stop and stop()):
            now = clock()
            if rig.state == "running":
                if realtime:
                    timeout = rig.next_tick_time() - now
                else:
                    timeout = 0.0 if rig.command_ready() else lockstep_timeout - (now - rig.meas_sent_at)
            else:
                timeout = 0.2
            try:
                data = tr.read(min(max(timeout, 0.0), 0.2))
            except LinkDown:
                data = b""
            now = clock()
            for f in rig.receive(data, now):
                tr.write(f)
            if rig.state == "running":
                due = (
                    (now >= rig.next_tick_time())
                    if realtime
                    else (rig.command_ready() or now - rig.meas_sent_at >= lockstep_timeout)
                )
                if due:
                    for f in rig.tick(now):
                        tr.write(f)
                gone = rig.missed * rig.ts > host_timeout if realtime else rig.missed >= 3
                if rig.state == "running" and gone:
                    rig._event(now, "host_lost", tick=rig.k)
                    rig.state = "done"
            for ev in rig.events[nev:]:
                print(f"rig: {ev}", file=log, flush=True)
            nev = len(rig.events)
            if rig.state == "done":
                rig.state = "idle"
                if once:
                    break
    finally:
        os.close(master)
        os.close(slave)
    return rig
