"""One controller frame: the controller side of one control period, written once.

Per measurement of tick ``k`` (the outputs ``ym``, as the sensors gave them):

1. each output's rate by difference over the *actual* gap since the previous
   measurement, ``(ym - y_prev) / ((k - k_prev) Ts)`` (one period when no tick was lost,
   so exactly ``Delta y / Ts``), or a velocity the caller measured (``vsrc[i] >= 0``: the
   simulator's ``Sensors(velocity=...)``, a state of the simulated plant); the first
   measurement has rate 0;
2. the references at ``t = k Ts``: the reference kernel writes the frame's rows F_R,
   F_RD, F_RDD from its state (it may follow the measurement until control starts, as
   the flagship's smoother does);
3. the limit check on the MEASUREMENT, before commanding: a reading beyond ``ylim`` (or
   not a number) latches the fault ``FAULT_LIMIT``;
4. the controller kernel (``u = 0`` before control starts); a command that is not finite
   latches ``FAULT_COMMAND``;
5. saturation to ``[umin, umax]`` into ``uc``; under a fault ``uc`` is the safe 0.

Callers: the engine's loop (:func:`looplab.engine.mimo_loop.mimo_loop`, once per lane and
period, compiled), the HIL host (:class:`looplab.deploy.hil.host.HostCore`, interpreted)
and the exported board programs (``looplab export``: the exporter copies this source into
the program, as it copies the controllers, and the program calls it under
MicroPython/CircuitPython). So the three do the same arithmetic in the same order, bit for
bit; ``tests/test_frame.py`` checks that.

Arrays, flat or (rows, outputs), indexed alike by every runtime (lists and the board's
``Mat`` on a board; no slices, which a list copies): ``fs`` the frame's state (``N_FS``
numbers, then each output's previous measurement), ``fr`` (``N_FRAME``, ny) what the
controller reads, ``u`` and ``uc`` (nu) the raw and the applied commands.

Kernel signatures: the controller ``ctrl(s, p, frame, u)`` (reads ``frame``, writes
``u``); the reference ``reference(s, p, t, active, frame)`` (reads row F_Y, writes rows
F_R, F_RD, F_RDD).

Why these rules (docs/rig.md, "One controller frame"): a real controller sees only its
measurements and its own clock. So the limit is checked on the measurement, before the
command is issued, and the rate divides by the time that really passed between two
measurements (a lost or overrun tick makes the gap two periods, not one). The simulator
stops a run at a fault (the run's status says which); a board latches the safe output.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TypeAlias

from ..core.arrays import Rows, Vec
from ..core.kernel import kernel

# The kernels below carry their types as type comments, not annotations: the board programs
# copy their source as it is (looplab.deploy.export), and there these names do not exist.
#: the controller kernel ``ctrl(s, p, frame, u)``
Ctrl: TypeAlias = Callable[[Vec, Vec, Rows, Vec], None]
#: the reference kernel ``reference(s, p, t, active, frame)``
Reference: TypeAlias = Callable[[Vec, Vec, float, bool, Rows], None]

#: rows of the frame the controller reads, one column per output: the measurement, its
#: rate, the reference and its first two derivatives
F_Y, F_V, F_R, F_RD, F_RDD = range(5)
N_FRAME = 5

#: the frame's state: the tick of the previous measurement (-1: none yet), the latched
#: fault; then each output's previous measurement
FS_KPREV, FS_FAULT = range(2)
N_FS = 2

#: the latched fault in ``fs[FS_FAULT]``: none, a measurement beyond its limit, a command not
#: finite, stopped from outside (a board's ``stop`` line)
FAULT_NONE, FAULT_LIMIT, FAULT_COMMAND, FAULT_STOP = 0.0, 1.0, 2.0, 3.0


@kernel
def frame_reset(fs):
    # type: (Vec) -> None
    """A frame that has seen no measurement and no fault."""
    fs[FS_KPREV] = -1.0
    fs[FS_FAULT] = FAULT_NONE
    for i in range(N_FS, len(fs)):
        fs[i] = 0.0


@kernel
def controller_frame(
    ctrl, reference, cs, cp, rs, rp, fs, fr, ym, vx, vsrc, u, uc, k, ts, active, umin, umax, ylim, ny, nu
):
    # type: (Ctrl, Reference, Vec, Vec, Vec, Vec, Vec, Rows, Vec, Vec, Vec, Vec, Vec, int, float, bool, Vec, Vec, Vec, int, int) -> float
    """The controller side of tick ``k`` for the measurements ``ym``; see the module.

    ``cs, cp``: the controller's state and parameters; ``rs, rp`` the reference's;
    ``vx``: velocities measured by the caller, used for the outputs with ``vsrc[i] >= 0``;
    ``active``: control has started (before it the command is 0); ``umin, umax`` per
    input, ``ylim`` per output; ``ny``, ``nu`` the numbers of outputs and inputs (constants of
    the engine's compiled loop, so its loops here have known trip counts). Fills ``fr``, ``u``
    (the controller's raw command) and
    ``uc`` (saturated; 0 under a fault). Returns the fault (``FAULT_*``, latched in ``fs``:
    once set, every later frame commands 0)."""
    first = fs[FS_KPREV] < 0.0
    # (k - k_prev) Ts is exactly Ts for consecutive ticks: Delta y / Ts bit for bit
    gap = (k - fs[FS_KPREV]) * ts
    for i in range(ny):
        y = ym[i]
        fr[F_Y, i] = y
        if vsrc[i] >= 0:
            fr[F_V, i] = vx[i]
        elif first:
            fr[F_V, i] = 0.0
        else:
            fr[F_V, i] = (y - fs[N_FS + i]) / gap
        fs[N_FS + i] = y
    fs[FS_KPREV] = k
    reference(rs, rp, k * ts, active, fr)
    fault = fs[FS_FAULT]
    if fault == FAULT_NONE:
        for i in range(ny):
            if not abs(fr[F_Y, i]) <= ylim[i]:  # beyond the limit, or not a number
                fault = FAULT_LIMIT
    for j in range(nu):
        u[j] = 0.0
    if active and fault == FAULT_NONE:
        ctrl(cs, cp, fr, u)
        for j in range(nu):
            if not math.isfinite(u[j]):
                fault = FAULT_COMMAND
    fs[FS_FAULT] = fault
    for j in range(nu):
        uc[j] = min(max(u[j], umin[j]), umax[j]) if fault == FAULT_NONE else 0.0
    return fault


@kernel
def frame_skip(reference, rs, rp, fs, fr, k, ts, active):
    # type: (Reference, Vec, Vec, Vec, Rows, int, float, bool) -> None
    """Tick ``k`` had no measurement (lost, or its deadline overrun): keep the reference on
    the tick grid. The reference is advanced as :func:`controller_frame` would have, with
    the last measurements standing in for the missing ones (row F_Y); the rate history is
    kept, so the next measurement's rate spans the gap. Nothing happens before the first
    measurement. The references at ``k`` are left in ``fr``."""
    if fs[FS_KPREV] >= 0.0:
        for i in range(len(fs) - N_FS):
            fr[F_Y, i] = fs[N_FS + i]
        reference(rs, rp, k * ts, active, fr)
