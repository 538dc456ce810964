"""Closed-loop runs of the chapter-5 platform: a controller sampled every ``Ts`` on the 13-body
dynamics, with ideal force legs or the hydraulic legs of :mod:`.hydraulics`.

**Integration** (multirate): at each sampling instant the configuration terms ``M*``,
``G* - h`` and ``J_l`` are evaluated once and held over the period (1 ms: the platform moves
~1e-4 of its size in it); within it ``substeps`` RK4 steps integrate the pose, the twist, the
legs' lengths and (hydraulic) the chamber pressures, the command held (ZOH).
``tests/test_ch05_closed_loop.py`` checks this against RK4 on the full dynamics at every stage
and against more substeps.

The run starts at rest at home, the chambers at the pressures that hold the platform, each
controller's memory empty.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..parallel import euler_rates_to_omega_zyx
from .dynamics import Dynamics
from .hydraulics import HydraulicLegParams, hold_pressures, leg_rates
from .kinematics import Geometry
from .params import StewartParams


@dataclass
class Run:
    """A run's traces (rows: samples at ``t``)."""

    t: np.ndarray
    q: np.ndarray  # actual pose
    q_des: np.ndarray
    l: np.ndarray
    l_des: np.ndarray
    u: np.ndarray
    diverged: bool

    @property
    def error(self) -> np.ndarray:
        return self.q_des - self.q


def simulate(
    controller: Callable,
    reference: Callable[[float], np.ndarray],
    duration: float,
    plant: StewartParams = StewartParams(),
    hydraulic: HydraulicLegParams | None = None,
    Ts: float = 1e-3,
    substeps: int = 2,
    frozen: bool = True,
) -> Run:
    """Run ``controller(lengths, l_des, l_des_prev) -> u`` (6,) against ``reference(t) -> q_des``.

    ``hydraulic`` None: ideal force legs (``u`` in N); else the valves' spools. ``frozen`` False
    re-evaluates the configuration terms at every RK4 stage (the reference of the tests)."""
    dyn = Dynamics(plant)
    geo: Geometry = dyn.geo
    travel = 2.0 * plant.stroke
    n = int(round(duration / Ts))
    hold = dyn.static_leg_forces(np.zeros(6))
    z = np.zeros(30 if hydraulic is not None else 18)
    z[12:18] = geo.lengths(np.zeros(6))
    if hydraulic is not None:
        z[18:24], z[24:30] = hold_pressures(hydraulic, hold)
    dpa, dpb, force = np.zeros(6), np.zeros(6), np.zeros(6)

    def held(q, nu):
        """The configuration terms held over a period: ``M^-1 J^T``, ``M^-1 (G* - h)``, ``J``, ``E^-1``."""
        M, rhs, J = dyn.eom(q, nu)
        sol = np.linalg.solve(M, np.column_stack([J.T, rhs]))
        Einv = np.linalg.inv(euler_rates_to_omega_zyx(q[3], q[4], q[5]))
        return sol[:, :6], sol[:, 6], J, Einv

    def deriv(z, u, terms):
        q, nu, s = z[:6], z[6:12], z[12:18]
        MJ, a0, J, Einv = held(q, nu) if terms is None else terms
        v = J @ nu
        out = np.empty_like(z)
        out[:3] = nu[:3]
        out[3:6] = Einv @ nu[3:]
        out[12:18] = v
        if hydraulic is None:
            F = u
        else:
            leg_rates(hydraulic, u, s - plant.l_min, v, z[18:24], z[24:30], travel, dpa, dpb, force)
            F = force
            out[18:24] = dpa
            out[24:30] = dpb
        out[6:12] = a0 + MJ @ F
        return out

    t = np.arange(n + 1) * Ts
    Q = np.zeros((n + 1, 6))
    QD = np.zeros((n + 1, 6))
    Lm = np.zeros((n + 1, 6))
    LD = np.zeros((n + 1, 6))
    U = np.zeros((n + 1, 6))
    h = Ts / substeps
    l_des_prev = None
    diverged = False
    for k in range(n + 1):
        q = z[:6]
        lengths = geo.lengths(q)
        z[12:18] = lengths
        qd = np.asarray(reference(t[k]), dtype=float)
        l_des = geo.lengths(qd)
        u = np.asarray(controller(lengths, l_des, l_des_prev), dtype=float)
        l_des_prev = l_des
        Q[k], QD[k], Lm[k], LD[k], U[k] = q, qd, lengths, l_des, u
        if k == n:
            break
        terms = held(q, z[6:12]) if frozen else None
        for _ in range(substeps):
            k1 = deriv(z, u, terms)
            k2 = deriv(z + 0.5 * h * k1, u, terms)
            k3 = deriv(z + 0.5 * h * k2, u, terms)
            k4 = deriv(z + h * k3, u, terms)
            z = z + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(z)) or np.max(np.abs(z[:6])) > 1.0:
            diverged = True
            Q, QD, Lm, LD, U, t = Q[: k + 1], QD[: k + 1], Lm[: k + 1], LD[: k + 1], U[: k + 1], t[: k + 1]
            break
    return Run(t, Q, QD, Lm, LD, U, diverged)


def step_reference(dof: int, amplitude: float, t0: float = 0.1) -> Callable[[float], np.ndarray]:
    """``amplitude`` on pose component ``dof`` from ``t0`` on."""

    def ref(t):
        q = np.zeros(6)
        if t >= t0:
            q[dof] = amplitude
        return q

    return ref


def sine_reference(dof: int, amplitude: float, frequency: float) -> Callable[[float], np.ndarray]:
    """``amplitude sin(2 pi f t)`` on pose component ``dof``."""

    def ref(t):
        q = np.zeros(6)
        q[dof] = amplitude * np.sin(2.0 * np.pi * frequency * t)
        return q

    return ref


def gain_phase(t, x, frequency: float, t_from: float) -> tuple[float, float]:
    """Amplitude and phase (rad) of ``x``'s component at ``frequency``, fitted by least squares
    over ``t >= t_from`` (an offset fitted too)."""
    m = t >= t_from
    w = 2.0 * np.pi * frequency
    A = np.column_stack([np.sin(w * t[m]), np.cos(w * t[m]), np.ones(m.sum())])
    a, b, _ = np.linalg.lstsq(A, x[m], rcond=None)[0]
    return float(np.hypot(a, b)), float(np.arctan2(b, a))
