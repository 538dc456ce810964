"""The controller side of a HIL run: looplab's controller kernel against a serial port.

:class:`HostCore` holds the controller without input/output: it is handed bytes and a
time and returns frames. Its records are the general engine's, of any plant with one
output and one input (a :class:`~looplab.deploy.hil.case.RigCase`: the controller kernel,
the reference, the loop's limits; :func:`~looplab.deploy.hil.case.case_for` makes one of a
registered or user plant). Per MEASUREMENT k it runs the engine's controller frame
(:func:`looplab.engine.frame.controller_frame`: the rate by difference over the
measurement gap, the reference, the limit check on the measurement, the controller
kernel, saturation to the plant's command limits), splits the command (the case's
actuator: the birotor's Fig. 4, any other plant's the command itself) and answers
COMMAND k. A missing tick advances the reference
(:func:`~looplab.engine.frame.frame_skip`), so the next rate spans the gap. So a
fault-free run computes what :func:`looplab.engine.mimo.simulate_system` computes for the
same measurements, bit for bit.

Faults (all logged in ``events``):

* a measurement that has not arrived ``grace`` (0.5) periods after it was due is
  *missing*: no measurement, no control; the host sends the safe output u = 0 (both
  rotors at u_lowest) for that tick. If MEASUREMENT k is the last one received, the
  commands for ticks k+1 on are u = 0, sent at most (1 + grace) periods after
  MEASUREMENT k arrived. ``hold_periods=1`` repeats the previous command (HOLD) for
  the first missing tick instead (safe from k+2 on: 2 + grace periods);
* frames with a bad CRC are skipped by the parser; duplicates (same sequence number)
  and stale measurements (tick already given up) are discarded;
* no measurement for ``disconnect_s`` seconds, or a port error, ends the run with
  status ``link_lost``.

In lock-step (the rig says so in PARAMS) time carries no information: missing ticks
are found from the tick numbers, and the rig's own watchdog holds or zeroes the output.
"""

from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass, field

import numpy as np

from ...analysis import metrics as M
from ...engine import mimo_loop as K
from ...engine.frame import (
    F_R,
    F_RD,
    F_RDD,
    F_V,
    FAULT_LIMIT,
    FAULT_NONE,
    FS_KPREV,
    N_FRAME,
    N_FS,
    controller_frame,
    frame_reset,
    frame_skip,
)
from ...engine.mimo import pack
from . import protocol as P
from .case import RigCase

HELLO_INTERVAL = 0.1  # s between HELLO retries
HELLO_TRIES = 20

SIGNALS = ("ref", "ref_d", "ref_dd", "y", "y_meas", "v_est", "u", "u1", "u2")


@dataclass
class HilResult:
    """A recorded HIL run (signals by name, as a simulation's result).

    ``signals``: ``ref, ref_d, ref_dd, y`` (the rig's true output, NaN on hardware),
    ``y_meas, v_est, u`` (the command sent), ``u1, u2`` and the integer ``cmd_flags``,
    ``meas_flags`` (``protocol.CF_*``, ``MF_*``); a tick without a measurement has NaN
    measurements. ``events`` is the fault log, ``metrics`` has ``iae`` (Eq. 24 over
    the metric window, missing ticks count 0), ``coverage`` and ``status``.
    """

    time: np.ndarray
    signals: dict
    metrics: dict
    events: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    @property
    def status(self):
        return self.metrics["status"]

    def __getitem__(self, name):
        return self.time if name == "t" else self.signals[name]

    def to_pandas(self):
        import pandas as pd

        return pd.DataFrame({"time": self.time, **self.signals}).set_index("time")


class HostCore:
    """The controller of ``case`` (a :class:`~looplab.deploy.hil.case.RigCase`, or the six
    records ``(plant, ctrl, ref, run, sensors, dist)``; its plant is the controller's model
    and limits) as a HIL host. ``grace``: fraction of a period a measurement may be late."""

    def __init__(
        self,
        case,
        grace: float = 0.5,
        disconnect_s: float = 0.5,
        lockstep_disconnect_s: float = 5.0,
        session: int | None = None,
        hold_periods: int = 0,
    ):
        if not isinstance(case, RigCase):
            case = RigCase(*case)
        plant, ctrl, ref, run, sensors, dist = case.records
        # the engine's own packing: its period count, start of control, limits, metric window
        pk = pack(plant, ctrl, ref, run, sensors, dist)
        self.case = case
        self.ts = ctrl.Ts
        self.n = int(pk.cfg[K.C_NCTRL])
        self.kstart = int(pk.cfg[K.C_KSTART])
        self.window = (float(pk.cfg[K.C_M0]), float(pk.cfg[K.C_M1]))
        (_, _, _, _, self.umin, self.umax_v, _, _, self.ylim, _, self.vsrc) = pk.shared
        self.umax = float(plant.u_max[0])  # the actuator's range, as the rig announces it
        self.y_limit = float(plant.y_limit[0])
        self.y_name, self.y_unit = plant.outputs[0], plant.units.get(plant.outputs[0], "")
        self.u_lowest = float(case.actuator.u_lowest)
        self.split = case.actuator.split
        self.step = ctrl.step
        self.cp = np.asarray(ctrl.params, float)
        self.cs = np.array(ctrl.state0, dtype=float)
        self.reference = ref.kernel
        self.rp = np.asarray(ref.params, float)
        self.rs = np.array(ref.state0, dtype=float)
        self.ctrl_name = ctrl.name
        self.ctrl_info = dict(ctrl.info)
        # the controller frame's arrays (looplab.engine.frame), one output and one input
        self.fs = np.zeros(N_FS + 1)
        self.fr = np.zeros((N_FRAME, 1))
        self.ym = np.zeros(1)
        self.vx = np.zeros(1)
        self.u_raw = np.zeros(1)
        self.u_sat = np.zeros(1)
        frame_reset(self.fs)
        if not (isinstance(grace, (int, float)) and 0.0 < grace < 1.0):
            raise ValueError(f"grace={grace!r}: must be in (0, 1) periods")
        self.grace = grace
        if not (isinstance(hold_periods, int) and 0 <= hold_periods <= 1):
            raise ValueError(f"hold_periods={hold_periods!r}: allowed 0 or 1 (the safe output within two periods)")
        self.hold_periods = hold_periods
        self.disconnect_s = disconnect_s
        self.lockstep_disconnect_s = lockstep_disconnect_s
        self.session = random.getrandbits(16) if session is None else session & 0xFFFF
        self.parser = P.Parser()
        self.seq = 0
        self.rx_seqs: list[int] = []
        self.last_rx_seq: int | None = None
        self.state = "new"  # new | handshake | running | done
        self.status: str | None = None
        self.timed = True
        self.events: list[dict] = []
        self.rec = {name: np.full(self.n, np.nan) for name in SIGNALS}
        self.rec["cmd_flags"] = np.zeros(self.n, dtype=np.int64)
        self.rec["meas_flags"] = np.zeros(self.n, dtype=np.int64)
        self.expected = 0
        self.k_last: int | None = None
        self.r_last: float = 0.0  # set when the run starts
        self.u_last = 0.0
        self.misses = 0
        self.seen_errors = 0
        self.rig_params: P.Params | None = None

    # -- helpers ---------------------------------------------------------------------
    def _send(self, msg) -> bytes:
        f = P.encode(msg, self.seq)
        self.seq = (self.seq + 1) & 0xFFFF
        return f

    def _event(self, now, kind, tick=None, **detail):
        self.events.append({"t": round(now, 6), "tick": tick, "event": kind, **detail})

    def _command(self, k, u, flags) -> bytes:
        u1, u2 = self.split(u, self.u_lowest, self.umax)
        self.rec["u"][k], self.rec["u1"][k], self.rec["u2"][k] = u, u1, u2
        if k == self.n - 1:
            flags |= P.CF_END
        self.rec["cmd_flags"][k] = flags
        self.u_last = u
        return self._send(P.Command(k, u, u1, u2, flags))

    def _record_reference(self, k):
        fr = self.fr
        self.rec["ref"][k], self.rec["ref_d"][k], self.rec["ref_dd"][k] = fr[F_R, 0], fr[F_RD, 0], fr[F_RDD, 0]

    def _finish(self, now, status) -> list[bytes]:
        if self.state == "done":
            return []
        self.state = "done"
        self.status = status
        self._event(now, "run_" + status, tick=self.k_last)
        return [self._send(P.Bye())]

    def _missing(self, k, now, how) -> list[bytes]:
        """Tick k had no measurement: advance the reference, hold or go safe."""
        if self.fs[FS_KPREV] >= 0.0:  # keep the reference on the tick grid
            frame_skip(self.reference, self.rs, self.rp, self.fs, self.fr, k, self.ts, k >= self.kstart)
            self._record_reference(k)
        if how == "tick number":
            # found only when a later tick arrived: too late to command, the rig's
            # watchdog has answered it (lock-step, or a measurement lost early)
            self._event(now, "measurement_missing", tick=k, detected=how, detail="past; no command sent")
            return []
        self.misses += 1
        if self.misses > self.hold_periods:
            self._event(now, "measurement_missing", tick=k, detected=how, detail="safe output")
            if self.misses == self.hold_periods + 1:
                self._event(now, "safe_output", tick=k, detail=f"no measurement for {self.misses} periods: u = 0")
            u, flags = 0.0, P.CF_SAFE
        else:
            self._event(now, "measurement_missing", tick=k, detected=how, detail="holding the last command")
            u, flags = self.u_last, P.CF_HOLD
        return [self._command(k, u, flags)]

    # -- the driver's interface ------------------------------------------------------
    @property
    def done(self) -> bool:
        return self.state == "done"

    def hello(self, now: float) -> list[bytes]:
        self.state = "handshake"
        self.hello_sent = now
        self.hello_tries = 1
        return [self._send(P.Hello(self.session, self.ts, self.n))]

    def next_deadline(self):
        if self.state == "handshake":
            return self.hello_sent + HELLO_INTERVAL
        if self.state != "running":
            return None
        if not self.timed:
            return self.r_last + self.disconnect_s
        return min(
            self.r_last + (self.expected - self.k_last + self.grace) * self.ts
            if self.k_last is not None
            else self.r_last + (self.expected + 1.0 + self.grace) * self.ts,
            self.r_last + self.disconnect_s,
        )

    def poll(self, now: float) -> list[bytes]:
        out = []
        if self.state == "handshake" and now >= self.hello_sent + HELLO_INTERVAL:
            if self.hello_tries >= HELLO_TRIES:
                self.state = "done"
                self.status = "no_rig"
                self._event(now, "no_rig", detail=f"no PARAMS after {HELLO_TRIES} HELLO frames")
                return []
            self.hello_tries += 1
            self.hello_sent = now
            return [self._send(P.Hello(self.session, self.ts, self.n))]
        while self.state == "running":
            dl = self.next_deadline()
            if now < dl:
                break
            if now >= self.r_last + self.disconnect_s:
                self._event(now, "disconnect", tick=self.expected, detail=f"no measurement for {self.disconnect_s} s")
                out += self._finish(now, "link_lost")
                break
            k = self.expected
            out += self._missing(k, now, "deadline")
            self.expected = k + 1
            if self.expected >= self.n:
                out += self._finish(now, "complete")
        return out

    def disconnect(self, now: float, reason: str) -> None:
        """The port failed: log it and end the run (a run already over keeps its status:
        a rig may close the port as soon as it has the last command)."""
        if self.state == "done":
            self._event(now, "port_closed", tick=self.expected, detail=reason)
            return
        self._event(now, "disconnect", tick=self.expected, detail=reason)
        self.state = "done"
        self.status = "link_lost"

    def receive(self, data: bytes, now: float) -> list[bytes]:
        out = []
        frames = self.parser.feed(data)
        errs = self.parser.errors()
        if errs > self.seen_errors:
            self._event(
                now,
                "corrupt_frame",
                tick=self.expected,
                count=errs - self.seen_errors,
                detail="CRC or format check failed; skipped",
            )
            self.seen_errors = errs
        for fr in frames:
            if self.state == "done":
                break
            if fr.seq in self.rx_seqs:
                self._event(
                    now,
                    "duplicate_frame",
                    tick=getattr(fr.msg, "tick", None),
                    seq=fr.seq,
                    detail="same sequence number; discarded",
                )
                continue
            if self.last_rx_seq is not None and fr.seq != (self.last_rx_seq + 1) & 0xFFFF:
                gap = (fr.seq - self.last_rx_seq - 1) & 0xFFFF
                if gap < 0x8000:
                    self._event(now, "sequence_gap", seq=fr.seq, lost=gap)
            self.last_rx_seq = fr.seq
            self.rx_seqs = ([*self.rx_seqs, fr.seq])[-64:]
            m = fr.msg
            if isinstance(m, P.Params) and self.state == "handshake":
                out += self._params(m, now)
            elif isinstance(m, P.Measurement) and self.state == "running":
                out += self._measurement(m, now)
        return out

    def _params(self, m: P.Params, now) -> list[bytes]:
        if m.session != self.session:
            return []
        if abs(m.ts - self.ts) > 1e-12:
            self.state = "done"
            self.status = "refused"
            self._event(now, "params_refused", detail=f"rig period {m.ts} s != controller period {self.ts} s")
            return [self._send(P.Bye())]
        if abs(m.u_max - self.umax) > 1e-15 or abs(m.u_lowest - self.u_lowest) > 1e-15:
            self._event(
                now,
                "params_differ",
                detail=f"rig u_max={m.u_max}, u_lowest={m.u_lowest}; host "
                f"u_max={self.umax}, u_lowest={self.u_lowest}: the host's limits apply",
            )
        self.rig_params = m
        self.timed = not (m.flags & P.PF_LOCKSTEP)
        if not self.timed:  # the rig's own timeout paces a lost frame: wait longer than it
            self.disconnect_s = max(self.disconnect_s, self.lockstep_disconnect_s)
        self.state = "running"
        self.r_last = now
        self._event(now, "run_started", session=self.session, lockstep=not self.timed)
        return []

    def _measurement(self, m: P.Measurement, now) -> list[bytes]:
        k = m.tick
        if k < self.expected:
            self._event(now, "measurement_late", tick=k, detail="tick already given up; discarded")
            return []
        if k >= self.n:
            self._event(now, "measurement_bad", tick=k, detail=f"tick beyond the run's {self.n}")
            return []
        out = []
        if m.flags & P.MF_CMD_MISSING:
            self._event(
                now,
                "rig_command_missing",
                tick=k - 1,
                detail="rig applied u = 0" if m.flags & P.MF_RIG_SAFE else "rig held the last command",
            )
        if m.flags & P.MF_CMD_LATE:
            self._event(now, "rig_command_late", tick=k - 1)
        if m.flags & P.MF_CMD_BAD:
            self._event(now, "rig_command_bad", tick=k - 1)
        for j in range(self.expected, k):  # found by the tick number (lock-step, or frames lost)
            out += self._missing(j, now, "tick number")
        self.rec["meas_flags"][k] = m.flags
        ym = m.alpha
        if not math.isfinite(ym):
            out += self._missing(k, now, "not finite")
            self.expected = k + 1
            return out
        if self.misses > self.hold_periods:
            self._event(now, "link_restored", tick=k)
        self.misses = 0
        # the engine's controller frame, the same kernel with the engine's arguments
        self.ym[0] = ym
        fault = controller_frame(
            self.step,
            self.reference,
            self.cs,
            self.cp,
            self.rs,
            self.rp,
            self.fs,
            self.fr,
            self.ym,
            self.vx,
            self.vsrc,
            self.u_raw,
            self.u_sat,
            k,
            self.ts,
            k >= self.kstart,
            self.umin,
            self.umax_v,
            self.ylim,
            len(self.ym),
            len(self.u_raw),
        )
        uc = float(self.u_sat[0])
        self._record_reference(k)
        self.rec["y_meas"][k], self.rec["y"][k], self.rec["v_est"][k] = ym, m.alpha_true, self.fr[F_V, 0]
        self.k_last, self.r_last, self.expected = k, now, k + 1
        if fault != FAULT_NONE:
            if fault == FAULT_LIMIT:
                what = f"|{self.y_name}|={abs(ym):.1f} {self.y_unit} beyond {self.y_limit:g}".replace("  ", " ")
            else:
                what = f"u={float(self.u_raw[0])!r}"
            self._event(now, "diverged", tick=k, detail=what + ": safe output")
            out.append(self._command(k, uc, P.CF_SAFE))  # the frame's safe output, u = 0
            return out + self._finish(now, "diverged")
        out.append(self._command(k, uc, P.CF_SPINUP if k < self.kstart else 0))
        if k == self.n - 1:
            out += self._finish(now, "complete")
        return out

    # -- the record ------------------------------------------------------------------
    def result(self) -> HilResult:
        t = np.arange(self.n) * self.ts
        sig = {name: arr.copy() for name, arr in self.rec.items()}
        y_true = sig["y"]
        t0, t1 = self.window
        win = (t >= t0 - 1e-9) & (t < t1 - 1e-9) & (np.arange(self.n) >= self.kstart)
        have = np.isfinite(sig["y_meas"])
        use_true = bool(np.all(np.isfinite(y_true[have]))) and have.any()
        y = y_true if use_true else sig["y_meas"]
        e = np.where(have, sig["ref"] - y, 0.0)
        e = np.where(np.isfinite(e), e, 0.0)
        n_win = int(win.sum())
        ticks = int(np.count_nonzero(np.isfinite(sig["u"])))
        seen = np.nonzero(np.isfinite(sig["u"]) | have)[0]
        last = int(seen[-1]) + 1 if len(seen) else 0  # ticks the run got through
        safe = int(np.count_nonzero(sig["cmd_flags"] & P.CF_SAFE))
        hold = int(np.count_nonzero(sig["cmd_flags"] & P.CF_HOLD))
        status = self.status or "incomplete"
        mf = sig["meas_flags"]
        rig_missing = int(np.count_nonzero(mf & P.MF_CMD_MISSING))
        rig_bad = int(np.count_nonzero(mf & (P.MF_CMD_MISSING | P.MF_CMD_LATE | P.MF_CMD_BAD)))
        if status == "complete":
            clean = safe == 0 and hold == 0 and ticks == self.n and have.all() and rig_bad == 0
            status = "ok" if clean else "degraded"
        umax_seen = float(np.nanmax(np.abs(sig["u"]))) if ticks else 0.0
        iae = M.iae(t, e, t0, t1) if n_win >= 2 else None
        complete = status in ("ok", "degraded")
        met = {
            # Eq. 24 only for a run that reached its end (as the engine: None if diverged)
            "iae": iae if complete else None,
            "iae_partial": iae,
            "ise": M.ise(t, e, t0, t1) if n_win >= 2 else None,
            "max_abs_error": M.max_abs(t, e, t0, t1) if n_win >= 2 else None,
            "iae_on": f"true {self.case.output_word} (simulated rig)"
            if use_true
            else f"measured {self.case.output_word}",
            "coverage": float(np.count_nonzero(have & win) / n_win) if n_win else 0.0,
            "ticks_commanded": ticks,
            "ticks_held": hold,
            "ticks_safe": safe,
            "ticks_missing": int(np.count_nonzero(~have[:last])),
            # as the rig reported in its measurement flags (lost with the link: not counted)
            "rig_ticks_without_command": rig_missing,
            "rig_commands_late": int(np.count_nonzero(mf & P.MF_CMD_LATE)),
            "rig_commands_refused": int(np.count_nonzero(mf & P.MF_CMD_BAD)),
            "max_abs_u": umax_seen,
            "u_max": float(self.umax),
            "status": status,
            "t_stop": float(t[last - 1]) if last else 0.0,
            "parser": {
                "crc_errors": self.parser.crc_errors,
                "malformed": self.parser.malformed,
                "bytes_skipped": self.parser.bytes_skipped,
                "frames": self.parser.frames,
            },
        }
        meta = {
            "kind": "hil",
            "controller": self.ctrl_name,
            "Ts": self.ts,
            **self.ctrl_info,
            "scenario": dict(self.case.describe),
            "lockstep": not self.timed,
            "parameters": dict(self.case.parameters),
        }
        return HilResult(t, sig, met, list(self.events), meta)


def run_serial(host: HostCore, transport, clock=time.monotonic) -> HilResult:
    """Drive ``host`` over a transport (a serial port) in real time until the run ends."""
    from .transport import LinkDown

    try:
        for f in host.hello(clock()):
            transport.write(f)
        while not host.done:
            now = clock()
            dl = host.next_deadline()
            timeout = 0.05 if dl is None else min(max(dl - now, 0.0), 0.05)
            data = transport.read(timeout)
            now = clock()
            out = host.receive(data, now) if data else []
            out += host.poll(now)
            for f in out:
                transport.write(f)
    except LinkDown as exc:
        host.disconnect(clock(), str(exc))
    return host.result()
