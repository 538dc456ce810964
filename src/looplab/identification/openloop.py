"""The testbed driven open loop by a recorded command, through looplab's own engine.

Identification compares a rig log with the *simulated* response to the same command.
The simulation is the general engine's loop (dead time, actuator reading, RK4 inner steps,
saturation) on the plant record :func:`looplab.plants.birotor.system.birotor_system`,
driven by the playback "controller" of :func:`looplab.identification.fit.playback` (any
plant's open-loop run). Nothing of the model is retyped here.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..engine.system import Sensors
from ..plants.birotor import model as bm
from ..plants.birotor.model import BirotorParams
from ..plants.birotor.system import birotor_system
from .fit import playback

#: seconds of the first command replayed before the record (the actuator settles on it)
PREROLL = 0.25
#: |alpha| (deg) beyond which a trial model counts as diverged (the arm is past vertical)
Y_LIMIT = 180.0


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
    x0 = bm.initial_state(params, alpha0, omega0)
    x0[2], x0[3] = bm.distribute(float(min(max(u[0], -params.u_max), params.u_max)), params.u_lowest, 1e300)
    # the plant record with the fraction of a period left as its dead time, this start
    plant = replace(
        birotor_system(params), x0=np.asarray(x0, dtype=float), channels=((0, frac),), y_limit=(float(y_limit),)
    )
    substeps = max(1, int(round(Ts / inner_step)))
    res = playback(
        plant, Ts, cmd[:, None], substeps=substeps, sensors=Sensors(sigma, oversample), seed=seed, backend=backend
    )
    y, ym = res["alpha"][npre:], res["alpha_meas"][npre:]
    if len(y) < len(u):  # diverged: pad so residuals stay defined, and say so
        pad = np.full(len(u) - len(y), np.nan)
        y, ym = np.concatenate([y, pad]), np.concatenate([ym, pad])
    return y, ym, res.status
