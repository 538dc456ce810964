"""The simulated plant as a serial device: the plant side of a HIL run.

:class:`RigCore` is the rig without input/output (it is handed bytes and a time and
returns frames), so the same code serves a pseudo-terminal in real time, in lock-step,
or an in-process link on a virtual clock. Its plant is any general-engine plant record
with one output and one input (:class:`looplab.engine.system.SystemPlant`: a registered
plant's, a user's ``from_function``/``from_lti`` plant, the birotor's) stepped by
:class:`looplab.engine.stepper.PlantStepper` (the engine's sensor kernel, its dead-time
history and :func:`looplab.engine.mimo_loop.plant_period_mimo`). Per tick ``k`` it samples
the output and sends MEASUREMENT k; the COMMAND for tick k enters the dead-time history and
the plant is integrated over ``[k Ts, (k+1) Ts)`` before MEASUREMENT k+1: the order of the
engine's loop, so a fault-free lock-step run reproduces
:func:`looplab.engine.mimo.simulate_system` of the same records.

Watchdog (the board's own): a command that has not arrived when the rig closes its
tick is *missing*; the first missing command holds the previous output, the second
and later ones apply the safe output u = 0, so the actuator is idle at most two periods
after commands stop.
"""

from __future__ import annotations

import math
import os
import sys
import time

from ...engine.stepper import PlantStepper
from ...engine.system import Disturbances, Run, Sensors, SystemPlant
from . import protocol as P
from .case import Actuator

HOLD_PERIODS = 1  # missing commands answered by holding before the safe output


class RigCore:
    """The virtual rig: plant, sensor, dead time and watchdog, without I/O.

    Parameters
    ----------
    plant : SystemPlant
        The simulated plant (one output, one input), its initial state ``x0``.
    seed : int
        Sensor-noise seed: the general engine's stream of that seed (looplab.core.pcg64).
    sensors : Sensors
        The sensor (noise per reading, readings per period, quantisation).
    inner_step : float or None
        Integration step (the substeps per period follow from the period a HELLO names);
        None: ``substeps`` per period.
    substeps, integrator
        Plant integration as in :class:`looplab.engine.system.Run`.
    lockstep : bool
        Announced to the host: the rig waits for each command (the driver's choice).
    actuator : Actuator
        How a command splits into the two values COMMAND carries (checked), and the floor
        PARAMS announces.
    """

    def __init__(
        self,
        plant: SystemPlant,
        seed: int = 0,
        sensors: Sensors = Sensors(),
        inner_step: float | None = None,
        substeps: int = 1,
        integrator: str = "rk4",
        lockstep: bool = False,
        actuator: Actuator = Actuator(),
    ):
        if not isinstance(plant, SystemPlant):
            raise TypeError(f"plant: a SystemPlant, got {type(plant).__name__}")
        if len(plant.outputs) != 1 or len(plant.inputs) != 1:
            raise ValueError(
                f"plant {plant.name}: {len(plant.outputs)} output(s) and {len(plant.inputs)} input(s); the HIL "
                "link carries one measurement and one command per period"
            )
        self.plant = plant
        self.seed = seed
        self.sensors = sensors
        self.inner_step = inner_step
        self.substeps = substeps
        self.integrator = integrator
        self.umax = float(plant.u_max[0])
        self.u_lowest = float(actuator.u_lowest)
        self.split = actuator.split
        self.lockstep = lockstep
        self.parser = P.Parser()
        self.seq = 0
        self.state = "idle"  # idle | running | done
        self.session: int | None = None
        self.events: list[dict] = []
        self.runs = 0

    # -- helpers ---------------------------------------------------------------------
    def _run(self, ts, n) -> Run:
        # control from t = 0 (the rig has no start-up); only the integration matters here
        sub = max(1, int(round(ts / self.inner_step))) if self.inner_step else self.substeps
        return Run(duration=max(n, 1) * ts, substeps=sub, integrator=self.integrator, t_control=0.0)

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
        self.ts = ts
        self.n = n
        # the general engine's plant, one lane, stepped by this rig (no disturbance input driven)
        self.stepper = PlantStepper(self.plant, self._run(ts, n), ts, self.sensors, seed=self.seed, dist=Disturbances())
        self.k = 0  # the tick whose measurement is out and whose command is awaited
        self.t0 = now
        self.cmds: dict[int, P.Command] = {}
        self.flags = 0
        self.missed = 0
        self.last_u = 0.0
        self.applied: list[tuple[int, float, float, float]] = []  # (tick, u, u1, u2)
        self.measured: list[tuple[int, float, float]] = []  # (tick, measured, true angle)
        self.meas_sent_at: float | None = None
        self.session = hello.session
        self.state = "running"
        self.runs += 1
        self._event(now, "run_started", session=hello.session, ts=ts, n_ticks=n)
        flags = P.PF_LOCKSTEP if self.lockstep else 0
        return [self._send(P.Params(hello.session, ts, self.u_lowest, self.umax, n, flags))]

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
                    out.append(self._send(P.Params(m.session, self.ts, self.u_lowest, self.umax, self.n, flags)))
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
            e1, e2 = self.split(c.u, self.u_lowest, self.umax)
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
                detail=f"outside +-u_max={self.umax} or not the actuator's split",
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
            self.stepper.command(k, [uc])
            u1, u2 = self.split(uc, self.u_lowest, self.umax)
            self.applied.append((k, uc, u1, u2))
            ok = self.stepper.advance(k)
            self.k = k + 1
            if self.n and self.k >= self.n:
                self._event(now, "run_complete", tick=k)
                self.state = "done"
                return []
            if not ok:
                self._event(now, "plant_diverged", tick=self.k)
                self.state = "done"
                return []
        ym = float(self.stepper.measure(self.k)[0])
        y = float(self.stepper.y[0])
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
                    # no measurement sent yet: command_ready() is True, no wait
                    sent = rig.meas_sent_at
                    timeout = 0.0 if rig.command_ready() or sent is None else lockstep_timeout - (now - sent)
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
                sent = rig.meas_sent_at
                due = (
                    (now >= rig.next_tick_time())
                    if realtime
                    else (rig.command_ready() or sent is None or now - sent >= lockstep_timeout)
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
