"""The testbed driven open loop by a recorded command, through looplab's own engine.

Identification compares a rig log with the *simulated* response to the same command.
The simulation is the engine's loop (dead time, actuator reading, RK4 inner steps,
saturation) with the plant kernel :func:`looplab.plants.birotor.model.deriv`; the only new
piece is a pass-through "controller" that plays the recorded command back, fed as the
engine's direct reference. Nothing of the model is retyped here.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.kernel import kernel
from ..engine.simulate import simulate
from ..engine.spec import Controller, Loop, Plant, Reference, Sensor
from ..plants.birotor import model as bm
from ..plants.birotor.model import BirotorParams

#: seconds of the first command replayed before the record (the actuator settles on it)
PREROLL = 0.25
#: |alpha| (deg) beyond which a trial model counts as diverged (the arm is past vertical)
Y_LIMIT = 180.0


@kernel
def playback_step(s, p, y, v, r, rd, rdd):
    """Open loop: the command is the reference value (the recorded u of this period)."""
    return r


def simulate_open_loop(
    params: BirotorParams,
    Ts: float,
    u,
    alpha0: float,
    omega0: float = 0.0,
    inner_step: float = 0.004,
    sigma: float = 0.0,
    oversample: int = 1,
    seed=0,
    backend: str = "python",
    preroll: float = PREROLL,
    y_limit: float = Y_LIMIT,
):
    """Response of the plant ``params`` to the command sequence ``u`` (one per period ``Ts``).

    The plant starts at ``alpha0`` (deg), ``omega0`` (deg/s) with the actuator settled at
    ``u[0]``, which is taken as the command before the record (replayed ``preroll`` s). Returns ``(alpha_true, alpha_measured, status)`` on the record's
    ``len(u)`` periods; ``alpha_measured`` carries the sensor noise ``sigma`` (deg per
    reading, ``oversample`` readings averaged) drawn from ``seed``.
    """
    u = np.asarray(u, dtype=float)
    if not (math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: the period must be > 0")
    npre = int(math.ceil(preroll / Ts))
    # The engine's dead-time line holds 0 before its first command. To have it hold u[0]
    # instead, the whole periods of the dead time are applied here by shifting the
    # command (padded with u[0]) and only the fraction of a period is left to the engine;
    # so a record that starts with u != 0 sees u = 0 for under one period, not for tau.
    m = int(math.floor(params.tau / Ts + 1e-9))
    frac = max(params.tau - m * Ts, 0.0)
    cmd = np.concatenate([np.full(npre + m, u[0]), u[: len(u) - m] if m else u])
    n = len(cmd)
    x0 = bm.initial_state(params, alpha0, omega0)
    x0[2], x0[3] = bm.distribute(float(min(max(u[0], -params.u_max), params.u_max)), params.u_lowest, 1e300)
    plant = Plant(
        bm.deriv,
        bm.output,
        params.pack(),
        x0,
        tau=frac,
        state_names=("alpha", "alpha_dot", "a1", "a2"),
        name="birotor",
        y_limit=y_limit,
    )
    ctrl = Controller(playback_step, np.zeros(1), np.zeros(1), Ts, name="playback")
    ref = Reference(kind="direct", values=np.column_stack([cmd, np.zeros(n), np.zeros(n)]))
    substeps = max(1, int(round(Ts / inner_step)))
    # the duration sits half a period past the last tick so rounding never drops it
    loop = Loop(duration=(n + 0.5) * Ts, substeps=substeps, integrator="rk4", u_min=-params.u_max, u_max=params.u_max)
    res = simulate(plant, ctrl, ref, loop, Sensor(sigma=sigma, oversample=oversample), seed=seed, backend=backend)
    y, ym = res["y"][npre:], res["y_meas"][npre:]
    if len(y) < len(u):  # diverged: pad so residuals stay defined, and say so
        pad = np.full(len(u) - len(y), np.nan)
        y, ym = np.concatenate([y, pad]), np.concatenate([ym, pad])
    return y, ym, res.status
