"""Chapter 1, Case 1 on looplab's BSM1: DO3, DO4, DO5 (S_O of reactors 3-5) by K_La3-5.

The chapter's procedure (Sect. 3), with what it leaves out chosen here and named:

* operating point: the open-loop steady state (K_La3,4,5 = 240, 240, 84 1/d). The chapter
  does not name it; the linearisation of our plant there gives ``G(0)^-1`` and ``(C B)^-1``
  within a few per cent of Table 3's constant-influent K_i and K_c (which are those
  matrices, see ``study.printed_checks``), at the set points (DO 1.5/3/2 mg/l) it does not
  (``G(0)^-1``'s (3,3) entry 37 against the printed 62). :func:`set_point_state` gives the
  other point for that comparison.
* excitation: independent PRBS on K_La3-5, +-10 % of the operating K_La, clock 5 samples
  (7.2 min), sampled at the chapter's 0.001 d; the engine runs at 0.001/3 d (28.8 s).
* conditions: constant influent (days 0-3 from the operating point); dry and rain influent
  days 7-11 (the rain events fall on days 8-11), from the state the open loop reaches at
  day 7 of the dry weather (the rain file's first week is the dry week).
* the model: detrend, subspace (``nfoursid``) of order 6 (constant) or 4 (dry, rain) on the
  first 3/4 of the data, d2c, VAF (Eq. 7) on the last quarter, simulated from x = 0.
  Dry and rain in two readings of Eq. 4: ``"u"`` (K_La only; the influent acts as
  unmeasured noise) and ``"u+d"`` (Q_in, S_NH,in and S_S,in as measured inputs, the
  chapter's B_d); the tunings use B_p either way.
"""

from __future__ import annotations

import numpy as np

from ...controllers.mimo_pi import MimoPI, constant_command, mimo_pi, reference_feedforward
from ...engine.mimo import simulate_system
from ...engine.references import recorded, steps
from ...engine.system import Disturbances, Run, Sensors
from ...identification.subspace import detrend, identify, prbs, vaf
from ...plants.bsm1.influent import influent
from ...plants.bsm1.model import INPUTS, NX, OUTPUTS, bsm1_system, state_index
from ...plants.bsm1.simulate import polish, residual
from .case2 import D1, embed_gains

Y1 = ("r3.S_O", "r4.S_O", "r5.S_O")
U1_INDEX = (2, 3, 4)  # K_La3, K_La4, K_La5: loop i drives input U1_INDEX[i] from output Y1[i]
SET_POINTS = (1.5, 3.0, 2.0)  # mg/l (Sect. 5)
SAMPLE = 0.001  # d (the chapter's Case-1 sampling)
TS_ID = SAMPLE / 3  # d, the engine's period in the excitation runs (28.8 s)
TS_CL = 1.0 / 2880.0  # d, the multivariable PI's period (30 s, the plant's checked step)
ORDERS = {"constant": 6, "dry": 4, "rain": 4}  # Table 1
WINDOWS = {"constant": (0.0, 3.0), "dry": (7.0, 11.0), "rain": (7.0, 11.0)}  # d of the influent
KLA_MAX = 360.0
TRACKING_TIME = 0.0002  # d, the default K_La5 controller's anti-windup tracking time


def _io() -> list:
    return [state_index(o) for o in Y1]


def linearise(x: np.ndarray, u: np.ndarray, w=None, rel: float = 1e-6):
    """The plant's Jacobian at ``(x, u)``: ``(A, B, C)`` with ``B`` on K_La3-5 and ``C``
    picking DO3-5 (forward differences of the derivative, step ``rel`` of each state's
    size, at least ``rel``)."""
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    f0 = residual(x, u, w)
    A = np.zeros((NX, NX))
    for k in range(NX):
        h = rel * max(abs(x[k]), 1.0)
        xp = x.copy()
        xp[k] += h
        A[:, k] = (residual(xp, u, w) - f0) / h
    B = np.zeros((NX, 3))
    for i, j in enumerate(U1_INDEX):
        h = 1e-4 * max(u[j], 1.0)
        up = u.copy()
        up[j] += h
        B[:, i] = (residual(x, up, w) - f0) / h
    C = np.zeros((3, NX))
    C[range(3), _io()] = 1.0
    return A, B, C


def newton_gain(x: np.ndarray, u: np.ndarray, du: float = 0.5) -> np.ndarray:
    """The steady-state gain d DO / d K_La by central differences of Newton steady states
    (``polish``) at K_La +- ``du``: an independent check of ``-C A^-1 B``."""
    io = _io()
    G = np.zeros((3, 3))
    for i, j in enumerate(U1_INDEX):
        up, um = u.copy(), u.copy()
        up[j] += du
        um[j] -= du
        G[:, i] = (polish(x, up)[io] - polish(x, um)[io]) / (2 * du)
    return G


def set_point_state(x_ol: np.ndarray, u_ol: np.ndarray, tol: float = 1e-9, max_iter: int = 20):
    """The constant-influent steady state with DO3-5 at the set points: Newton on the
    K_La (gain from :func:`linearise` at each iterate, steps capped at 30 1/d), each
    iterate's plant state by ``polish``. Returns ``(x, u)``."""
    x, u = np.asarray(x_ol, dtype=float), np.asarray(u_ol, dtype=float).copy()
    io = _io()
    for _ in range(max_iter):
        e = x[io] - np.array(SET_POINTS)
        if np.max(np.abs(e)) < tol:
            return x, u
        A, B, C = linearise(x, u)
        du = -np.linalg.solve(-C @ np.linalg.solve(A, B), e)
        u[list(U1_INDEX)] += min(1.0, 30.0 / np.max(np.abs(du))) * du
        x = polish(x, u)
    raise RuntimeError(f"Case 1 set-point state: DO error {np.max(np.abs(e)):.2e} after {max_iter} Newton steps")


def _run(
    plant,
    ctrl,
    ref,
    duration: float,
    dist: Disturbances,
    decimate: int,
    backend: str,
    what: str,
    sensors: Sensors = Sensors(),
    seed: int = 0,
):
    res = simulate_system(
        plant,
        ctrl,
        ref,
        Run(duration=duration, substeps=1, integrator="rosenbrock", decimate=decimate),
        sensors=sensors,
        dist=dist,
        seed=seed,
        backend=backend,
    )
    if res.status != "ok":
        raise RuntimeError(f"Case 1 {what} run {res.status} at t = {res.metrics['t_stop']:g} d")
    return res


def window_state(x0: np.ndarray, u: np.ndarray, kind: str, start: float, backend: str = "numba") -> np.ndarray:
    """The open-loop state at day ``start`` of influent ``kind`` from ``x0`` (commands ``u``)."""
    if start <= 0:
        return np.asarray(x0, dtype=float)
    sig, dt = influent(kind)
    n = int(round(start / TS_ID))
    ctrl = constant_command(u, len(OUTPUTS), TS_ID)
    res = _run(
        bsm1_system(x0=x0),
        ctrl,
        steps(OUTPUTS, {}),
        (n + 1) * TS_ID,
        Disturbances(signal=sig, signal_dt=dt),
        n,
        backend,
        f"{kind} pre-run",
    )
    return res.states[:, -1]


def excite(
    x_start, u_op, kind: str, window: tuple, amp: float = 0.1, hold: int = 5, seed: int = 11, backend: str = "numba"
) -> dict:
    """PRBS on K_La3-5 around ``u_op`` over ``window`` (days of influent ``kind``) from the
    state ``x_start`` at the window's start; the samples at ``SAMPLE``: inputs ``u`` (n, 3),
    outputs ``y`` (n, 3), the disturbances ``d`` (n, 3: Q_in, S_NH,in, S_S,in)."""
    t0, t1 = window
    n = int(round((t1 - t0) / SAMPLE))
    e = prbs(n, 3, hold=hold, seed=seed) * amp * np.asarray(u_op)[list(U1_INDEX)]
    F = np.zeros((len(INPUTS), len(OUTPUTS)))
    ref = np.zeros((n, len(OUTPUTS)))
    for i, j in enumerate(U1_INDEX):
        F[j, OUTPUTS.index(Y1[i])] = 1.0
        ref[:, OUTPUTS.index(Y1[i])] = e[:, i]
    ctrl = reference_feedforward(F, u_op, TS_ID, name="prbs")
    sig, dt = influent(kind)
    first = int(round(t0 / dt))
    dist = Disturbances(signal=np.ascontiguousarray(sig[first:]), signal_dt=dt)
    per = int(round(SAMPLE / TS_ID))
    res = _run(
        bsm1_system(x0=x_start),
        ctrl,
        recorded(OUTPUTS, ref, SAMPLE),
        n * SAMPLE,
        dist,
        per,
        backend,
        f"{kind} excitation",
    )
    u = np.column_stack([res.signals[INPUTS[j]] for j in U1_INDEX])
    y = np.column_stack([res.signals[o] for o in Y1])
    d = np.column_stack([res.signals[k] for k in D1]) if all(k in res.signals for k in D1) else None
    return {"u": u[:n], "y": y[:n], "d": None if d is None else d[:n], "t": res.time[:n] + t0}


def identify_case1(data: dict, order: int, with_d: bool = False, block_rows: int = 10, fit_fraction: float = 0.75):
    """The model from the first ``fit_fraction`` of the samples, VAF (Eq. 7) on the rest.
    ``with_d``: the disturbances are inputs too (the model's first 3 inputs are K_La3-5)."""
    u = np.hstack([data["u"], data["d"]]) if with_d else data["u"]
    y = data["y"]
    n = int(len(u) * fit_fraction)
    m = identify(u[:n], y[:n], order, SAMPLE, block_rows=block_rows)
    v = vaf(detrend(y[n:]), m.simulate(detrend(u[n:])))
    return m, v


def plant_part(m):
    """The continuous model from K_La3-5 only (``B_p``), a python-control state space."""
    import control

    return control.ss(m.Ac, m.Bc[:, :3], m.C, np.zeros((3, 3)))


def gains_on_bsm1(kp3: np.ndarray, ki3: np.ndarray, u_base: np.ndarray) -> MimoPI:
    """Case-1 gains (3 x 3: K_La3-5 by DO3-5) on the BSM1 inputs and outputs; the other
    commands held at ``u_base``; K_La in [0, 360] 1/d with the default K_La5 loop's
    anti-windup."""
    nu = len(INPUTS)
    kp, ki = embed_gains(kp3, ki3, U1_INDEX, Y1)
    u0 = np.asarray(u_base, dtype=float).copy()
    u0[list(U1_INDEX)] = 0.0
    lo = np.full(nu, -np.inf)
    hi = np.full(nu, np.inf)
    tt = np.full(nu, np.inf)
    for j in U1_INDEX:
        lo[j], hi[j], tt[j] = 0.0, KLA_MAX, TRACKING_TIME
    return MimoPI(kp, ki, u0, lo, hi, tt)


def closed_loop(
    gains: MimoPI,
    x0,
    u_start,
    schedule: dict,
    days: float,
    kind: str = "constant",
    start: float = 0.0,
    backend: str = "numba",
    name: str = "mpi",
    sensors: Sensors = Sensors(),
    seed: int = 0,
):
    """The multivariable PI from ``x0`` (its integrals at ``u_start``'s K_La) under
    ``schedule`` (``steps`` spec: output -> level or [(t, level)]) for ``days`` of influent
    ``kind`` from its day ``start``; ``sensors`` measure every output (noise stream ``seed``)."""
    i0 = np.zeros(len(INPUTS))
    for j in U1_INDEX:
        i0[j] = u_start[j]
    ctrl = mimo_pi(gains, TS_CL, OUTPUTS, INPUTS, integral0=i0, name=name)
    sig, dt = influent(kind)
    first = int(round(start / dt))
    dist = Disturbances(signal=np.ascontiguousarray(sig[first:]), signal_dt=dt)
    return _run(
        bsm1_system(x0=x0), ctrl, steps(OUTPUTS, schedule), days, dist, 1, backend, f"{name} {kind}", sensors, seed
    )


def hold_schedule(x0) -> dict:
    """Set points equal to the outputs of ``x0`` (no step), every output held."""
    return {o: float(x0[state_index(o)]) for o in Y1}
