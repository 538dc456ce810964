"""Chapter 1, Case 2 on looplab's BSM1: S_NO,2 and S_O,5 by Q_intr and K_La5.

The chapter's procedure (Sect. 3): excite the inputs around the operating point ũ2 =
(Q_intr, K_La5) = (58104 m3/d, 210 1/d) under the constant influent, sample at 0.01 d,
remove mean and trend, identify a 4th-order subspace model, convert it to continuous
time; then the tunings M2, M3, M4 on it and the dry-weather runs of Table 6 under the
multivariable PI. The excitation (not stated in the chapter) is ours: independent PRBS
on both inputs, clock 5 samples, amplitudes 10 % of ũ2.
"""

from __future__ import annotations

import numpy as np

from ...controllers.mimo_pi import MimoPI, mimo_pi, reference_feedforward
from ...engine.mimo import simulate_system
from ...engine.references import recorded, steps
from ...engine.system import Disturbances, Run
from ...identification.subspace import detrend, identify, prbs, vaf
from ...plants.bsm1.evaluation import evaluate
from ...plants.bsm1.influent import influent
from ...plants.bsm1.model import INPUTS, OUTPUTS, bsm1_system
from ...plants.bsm1.simulate import open_loop_commands, polish

D1 = ("Q_in", "in.S_NH", "in.S_S")  # the chapter's measured disturbances (Sect. 4; Case 1's too)

Y2 = ("r2.S_NO", "r5.S_O")
U2_INDEX = (5, 4)  # Q_intr, K_La5: loop i drives input U2_INDEX[i] from output Y2[i]
U2 = (58104.0, 210.0)
SAMPLE = 0.01  # d (the chapter's Case-2 sampling)
TS = 1.0 / 3000.0  # the engine's period (28.8 s, so that SAMPLE is 30 periods)
SET_POINTS = {"r2.S_NO": 1.0, "r5.S_O": 2.0}


def operating_point(x_ol: np.ndarray, u_op=U2, n_steps: int = 10, tries: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """The open-loop equilibrium at ũ (K_La3,4 = 240 1/d), by Newton continuation from the
    open-loop steady state ``x_ol`` in ``n_steps`` equal steps of the commands (twice as
    many, up to ``tries`` times, where a step's Newton polish does not converge: ũ3's
    Q_intr needs 20). Returns (x, commands)."""
    u0 = open_loop_commands()
    u1 = u0.copy()
    u1[5], u1[4] = u_op
    for attempt in range(tries):
        n = n_steps * 2**attempt
        x = np.asarray(x_ol, dtype=float)
        try:
            for k in range(1, n + 1):
                x = polish(x, u0 + (u1 - u0) * k / n)
            return x, u1
        except RuntimeError:
            if attempt == tries - 1:
                raise
    raise AssertionError("unreachable")


def excite(x_op, u_op, days: float, amp=(0.1, 0.1), seed: int = 1, backend: str = "numba"):
    """PRBS on (Q_intr, K_La5) around ``u_op`` for ``days`` of constant influent; returns
    the sampled inputs (n, 2) and outputs (n, 2) at ``SAMPLE``."""
    n = int(round(days / SAMPLE))
    e = prbs(n, 2, hold=5, seed=seed) * np.array([amp[0] * u_op[5], amp[1] * u_op[4]])
    plant = bsm1_system(x0=x_op)
    ny = len(OUTPUTS)
    F = np.zeros((len(INPUTS), ny))
    ref = np.zeros((n, ny))
    for i, j in enumerate(U2_INDEX):
        F[j, OUTPUTS.index(Y2[i])] = 1.0
        ref[:, OUTPUTS.index(Y2[i])] = e[:, i]
    ctrl = reference_feedforward(F, u_op, TS, name="prbs")
    sig, dt = influent("constant")
    per = int(round(SAMPLE / TS))
    res = simulate_system(
        plant,
        ctrl,
        recorded(OUTPUTS, ref, SAMPLE),
        Run(duration=n * SAMPLE, substeps=1, integrator="rosenbrock", decimate=per),
        dist=Disturbances(signal=sig, signal_dt=dt),
        backend=backend,
    )
    if res.status != "ok":
        raise RuntimeError(f"Case 2 excitation run {res.status} at t = {res.metrics['t_stop']:g} d")
    u = np.column_stack([res.signals[INPUTS[j]] for j in U2_INDEX])
    y = np.column_stack([res.signals[o] for o in Y2])
    return u, y


def excite_window(
    x_start, u_op, kind: str, window: tuple, amp=(0.1, 0.1), hold: int = 5, seed: int = 1, backend: str = "numba"
) -> dict:
    """Case 1's excitation path (``case1.excite``) on Case 2's inputs: PRBS on (Q_intr,
    K_La5) around ``u_op`` (the commands) over ``window`` (days of influent ``kind``) from
    ``x_start``, the state at the window's start; sampled at ``SAMPLE``: inputs ``u`` (n, 2),
    outputs ``y`` (n, 2: S_NO,2, S_O,5), the measured disturbances ``d`` (n, 3: Q_in,
    S_NH,in, S_S,in; the chapter's B_d, Sect. 4) and the influent days ``t``."""
    t0, t1 = window
    n = int(round((t1 - t0) / SAMPLE))
    u_op = np.asarray(u_op, dtype=float)
    e = prbs(n, 2, hold=hold, seed=seed) * np.array([amp[0] * u_op[5], amp[1] * u_op[4]])
    F = np.zeros((len(INPUTS), len(OUTPUTS)))
    ref = np.zeros((n, len(OUTPUTS)))
    for i, j in enumerate(U2_INDEX):
        F[j, OUTPUTS.index(Y2[i])] = 1.0
        ref[:, OUTPUTS.index(Y2[i])] = e[:, i]
    ctrl = reference_feedforward(F, u_op, TS, name="prbs")
    sig, dt = influent(kind)
    first = int(round(t0 / dt))
    per = int(round(SAMPLE / TS))
    res = simulate_system(
        bsm1_system(x0=x_start),
        ctrl,
        recorded(OUTPUTS, ref, SAMPLE),
        Run(duration=n * SAMPLE, substeps=1, integrator="rosenbrock", decimate=per),
        dist=Disturbances(signal=np.ascontiguousarray(sig[first:]), signal_dt=dt),
        backend=backend,
    )
    if res.status != "ok":
        raise RuntimeError(f"Case 2 {kind} excitation run {res.status} at t = {res.metrics['t_stop']:g} d")
    u = np.column_stack([res.signals[INPUTS[j]] for j in U2_INDEX])
    y = np.column_stack([res.signals[o] for o in Y2])
    d = np.column_stack([res.signals[k] for k in D1])
    return {"u": u[:n], "y": y[:n], "d": d[:n], "t": res.time[:n] + t0}


def identify_case2(u, y, order: int = 4, block_rows: int = 10, fit_fraction: float = 0.75, d=None):
    """The model from the first ``fit_fraction`` of the data, VAF (Eq. 7) on the rest
    (simulated from x = 0). ``d`` (n, k): measured disturbances, inputs after (Q_intr,
    K_La5) (Eq. 4; Case 1's ``u+d``)."""
    if d is not None:
        u = np.hstack([u, d])
    n = int(len(u) * fit_fraction)
    m = identify(u[:n], y[:n], order, SAMPLE, block_rows=block_rows)
    uv = detrend(u[n:])
    yv = detrend(y[n:])
    return m, vaf(yv, m.simulate(uv))


def plant_part(m):
    """The continuous model from (Q_intr, K_La5) only (``B_p``), a python-control state space."""
    import control

    return control.ss(m.Ac, m.Bc[:, :2], m.C, np.zeros((2, 2)))


def embed_gains(kp_loops, ki_loops, inputs, outputs) -> tuple[np.ndarray, np.ndarray]:
    """Gains of a square sub-loop (rows: BSM1 input indices ``inputs``; columns: outputs by
    name ``outputs``) as full (BSM1 inputs x BSM1 outputs) matrices, zero elsewhere."""
    kp = np.zeros((len(INPUTS), len(OUTPUTS)))
    ki = np.zeros_like(kp)
    for a, j in enumerate(inputs):
        for b, o in enumerate(outputs):
            kp[j, OUTPUTS.index(o)] = kp_loops[a, b]
            ki[j, OUTPUTS.index(o)] = ki_loops[a, b]
    return kp, ki


def gains_on_bsm1(kp2: np.ndarray, ki2: np.ndarray, u_ss) -> MimoPI:
    """Case-2 gains (2 x 2: inputs Q_intr, K_La5 by outputs S_NO,2, S_O,5) spread on the
    BSM1 inputs and outputs; the other commands at their open-loop values."""
    nu = len(INPUTS)
    kp, ki = embed_gains(kp2, ki2, U2_INDEX, Y2)
    u0 = open_loop_commands()
    u0[4] = u0[5] = 0.0
    lo = np.full(nu, -np.inf)
    hi = np.full(nu, np.inf)
    lo[4] = lo[5] = 0.0
    hi[4], hi[5] = 360.0, 92230.0
    tt = np.full(nu, np.inf)
    tt[4], tt[5] = 0.0002, 0.03  # the default strategy's tracking times
    return MimoPI(kp, ki, u0, lo, hi, tt)


def dry_run(gains: MimoPI, x_cl, kla5, q_intr, days: float = 14.0, backend: str = "numba", name: str = "mpi"):
    """Table 6's run: the dry influent from the closed-loop steady state (which is the
    default strategy's: the same set points) under ``gains``; evaluation days 7-14."""
    plant = bsm1_system(x0=x_cl)
    i0 = np.zeros(len(INPUTS))
    i0[4], i0[5] = kla5, q_intr
    ctrl = mimo_pi(gains, 1.0 / 2880.0, OUTPUTS, INPUTS, integral0=i0, name=name)
    signal = influent("dry")
    res = simulate_system(
        plant,
        ctrl,
        steps(OUTPUTS, SET_POINTS),
        Run(duration=days, substeps=1, integrator="rosenbrock"),
        dist=Disturbances(signal=signal[0], signal_dt=signal[1]),
        backend=backend,
    )
    if res.status != "ok":
        return res, None
    return res, evaluate(res, (days / 2, days), signal)
