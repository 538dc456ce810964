"""One controller frame: the controller side of one control period, written once.

Per measurement of tick ``k`` (the angle ``ym``, as the sensor gave it):

1. velocity by difference over the *actual* gap since the previous measurement,
   ``(ym - y_prev) / ((k - k_prev) Ts)`` (one period when no tick was lost, so exactly
   ``Delta y / Ts``); the first measurement initialises the history (v = 0) and the
   four-lag smoother (all four states at ``ym``);
2. the reference at ``k``: the smoother's outputs, then the smoother advanced with the
   rough reference ``r_in`` held over the period (with the measurement itself before
   ``kstart``: during the uncontrolled spin-up the reference follows the angle); or a
   reference given by the caller (``smooth`` false: the engine's chirp and direct
   tables, once control has started);
3. the limit check on the MEASUREMENT, before commanding: a reading beyond ``ylim``
   (or not a number) latches the fault ``FAULT_ANGLE``;
4. the controller kernel ``ctrl`` (``u = 0`` during the spin-up: both rotors at
   u_lowest); a command that is not finite latches ``FAULT_COMMAND``;
5. saturation to ``[umin, umax]``; under a fault the output is the safe ``u = 0``.

Callers: the engine's loop (:func:`looplab.engine.loop.loop_core`, one call per lane
and period, compiled), the HIL host (:class:`looplab.deploy.hil.host.HostCore`, interpreted)
and the exported board program (``looplab export``: the exporter copies this source
into the program, as it copies the controllers, and its ``Loop`` calls it under
MicroPython/CircuitPython). So the three do the same arithmetic in the same order,
bit for bit; ``tests/test_frame.py`` checks that.

State, each a flat array (a list on a board) so that every runtime indexes it alike:
``fs`` (``N_FRAME``: previous measurement, its tick, the latched fault), ``s`` the
smoother's four states, ``tmp`` four scratch numbers.

Why these rules (docs/rig.md, "One controller frame"): a real controller sees only its
measurements and its own clock. So the limit is checked on the measurement, before the
command is issued, and the velocity divides by the time that really passed between two
measurements (a lost or overrun tick makes the gap two periods, not one).
"""

from __future__ import annotations

import math

from ..core.kernel import kernel
from ..signals.reference import smoother_advance, smoother_outputs

# frame state (one row per loop)
(FR_YPREV, FR_KPREV, FR_FAULT) = range(3)
N_FRAME = 3
#: the latched fault in ``fs[FR_FAULT]``: none, angle beyond the limit, command not finite,
#: stopped from outside (a board's ``stop`` line)
FAULT_NONE, FAULT_ANGLE, FAULT_COMMAND, FAULT_STOP = 0.0, 1.0, 2.0, 3.0


@kernel
def frame_reset(fs):
    """A frame that has seen no measurement and no fault."""
    fs[FR_YPREV] = 0.0
    fs[FR_KPREV] = -1.0
    fs[FR_FAULT] = FAULT_NONE


@kernel
def controller_frame(
    ctrl,
    cs,
    cp,
    fs,
    s,
    tmp,
    k,
    ym,
    vstate,
    vx,
    r_in,
    smooth,
    rx,
    rdx,
    rddx,
    kstart,
    ts,
    smt,
    phi,
    gam,
    umin,
    umax,
    ylim,
):
    """The controller side of tick ``k`` for the measurement ``ym``; see the module.

    ``ctrl(cs, cp, y, v, r, rd, rdd) -> u`` is the controller kernel with its state and
    parameters. ``vstate``: use the velocity ``vx`` instead of the difference (the
    engine's ``Sensor(velocity=i)``, a state of the simulated plant; a rig passes False).
    ``smooth``: the reference comes from the smoother fed ``r_in``; else, once
    controlled, it is ``(rx, rdx, rddx)`` (during the spin-up the smoother follows the
    measurement either way). ``phi, gam``: the smoother's ZOH matrices for ``ts``.

    Returns ``(uc, u, v, r, rd, rdd, fault)``: the command to apply (saturated; 0 under
    a fault), the controller's raw command, the velocity and the reference used, and
    the fault (``FAULT_*``; latched in ``fs``: once set, every later frame outputs 0).
    """
    active = k >= kstart
    if fs[FR_KPREV] < 0.0:  # the first measurement
        fs[FR_YPREV] = ym
        fs[FR_KPREV] = k - 1.0
        for i in range(4):
            s[i] = ym
    if vstate:
        v = vx
    else:
        # (k - k_prev) Ts is exactly Ts for consecutive ticks: Delta y / Ts bit for bit
        v = (ym - fs[FR_YPREV]) / ((k - fs[FR_KPREV]) * ts)
    fs[FR_YPREV] = ym
    fs[FR_KPREV] = k
    if smooth or not active:
        r, rd, rdd = smoother_outputs(s, smt)
        smoother_advance(s, r_in if active else ym, phi, gam, tmp)
    else:
        r, rd, rdd = rx, rdx, rddx
    fault = fs[FR_FAULT]
    if fault == FAULT_NONE and not (abs(ym) <= ylim):  # beyond the limit, or not a number
        fault = FAULT_ANGLE
    u = 0.0
    if active and fault == FAULT_NONE:
        u = ctrl(cs, cp, ym, v, r, rd, rdd)
        if not math.isfinite(u):
            fault = FAULT_COMMAND
    fs[FR_FAULT] = fault
    uc = 0.0
    if fault == FAULT_NONE:
        uc = min(max(u, umin), umax)
    return uc, u, v, r, rd, rdd, fault


@kernel
def frame_skip(fs, s, tmp, k, r_in, kstart, smt, phi, gam):
    """Tick ``k`` had no measurement (lost, or its deadline overrun): keep the reference
    on the tick grid. The smoother is advanced as :func:`controller_frame` would have,
    with the last measurement standing in for the missing one during the spin-up; the
    velocity history is kept, so the next measurement's velocity spans the gap.
    Nothing happens before the first measurement. Returns ``(r, rd, rdd)`` at ``k``."""
    r, rd, rdd = smoother_outputs(s, smt)
    if fs[FR_KPREV] >= 0.0:
        smoother_advance(s, r_in if k >= kstart else fs[FR_YPREV], phi, gam, tmp)
    return r, rd, rdd
