"""The chapter's two joint-space controllers, sampled every ``Ts`` (1 ms, Sect. 4).

**Classical PID** (the benchmark): per leg ``u_i = kp e_i + ki sum(e_i) Ts + kd (e_i - e_i,prev) / Ts``,
``e = l_des - l`` (the leg lengths of the desired pose by Eq. 1, less the measured ones).

**PDGC** (Eqs. 16-22): PD on the leg errors plus the inverse servo of Eq. 20 for the gravity
force ``F_a = -(J_l^T)^-1 G*(q^)`` at the pose ``q^`` the forward kinematics gives from the
measured lengths (Newton from the last estimate, Eq. 3)::

    u_i = kp e_i + kd edot_i + x_i,      Eqs. 21-22 with K_0 = 1 (u is the spool, i / i_rated)
    x_i = [ (K_c + C_te) (F_ai + B_c ldot_i) / A + V_t/(4E) Fdot_ai / A + A ldot_i ] / K_q   Eq. 20

(Eq. 22's ``- (J_l^T)^-1 G*`` with the chapter's G* and ours, gravity's force, is this F_a; its
``- i~`` of Eq. 21 adds it). ``ldot`` is the desired legs' speed (a reading: the "local velocity
compensation" as feed-forward; docs/ch05.md); Eq. 20's ``B_c s^2 L`` term under ``V_t/(4E)`` is
left out (a second difference of the reference). In steady state only the first term stays:
the spool that makes the flow the leakage and ``K_c`` take, which a PD without it pays for with
a gravity error ``x_hold / kp`` in every leg.

With **ideal force legs** (``hydraulic=None``) the command is the legs' force, ``kp``/``kd`` in
N/m and N s/m, and Eq. 20 reduces to its force: ``u = kp e + kd edot + F_a``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.params import param, validate
from .dynamics import Dynamics
from .hydraulics import HydraulicLegParams


@dataclass(frozen=True)
class JointPIDParams:
    """The classical PID's gains (the same on every leg), in command units per metre of leg."""

    kp: float = param(40.0, "1/m", ge=0, doc="text (Sect. 4): Kp = 40 (read as spool fraction per m)")
    ki: float = param(8.0, "1/(m s)", ge=0, doc="assumed: Ki = Kp / 5 s (a slow integral)")
    kd: float = param(0.0, "s/m", ge=0, doc="assumed: Kd = 0")
    Ts: float = param(1e-3, "s", gt=0, doc="text (Sect. 4): 1 ms sampling")
    u_limit: float = param(1.0, "1", gt=0, doc="assumed: the command's limit (the spool's full open)")

    def __post_init__(self):
        validate(self)


@dataclass(frozen=True)
class PDGCParams:
    """The PDGC's gains: ``kp`` the PID's ("identical", Sect. 4), ``kd`` as the PID's."""

    kp: float = param(40.0, "1/m", ge=0, doc="text (Sect. 4): identical with the PID's Kp = 40")
    kd: float = param(0.0, "s/m", ge=0, doc="assumed: as the PID's Kd")
    Ts: float = param(1e-3, "s", gt=0, doc="text (Sect. 4): 1 ms sampling")
    u_limit: float = param(1.0, "1", gt=0, doc="assumed: the command's limit")
    velocity_ff: bool = param(True, doc="Eq. 20's A s L and B_c s L terms on the desired legs' speed")

    def __post_init__(self):
        validate(self)


class JointPID:
    """Six independent PIDs on the leg lengths (module docstring)."""

    def __init__(self, p: JointPIDParams = JointPIDParams()):
        self.p = p
        self.reset()

    def reset(self):
        self.integral = np.zeros(6)
        self.e_prev: np.ndarray | None = None

    def __call__(self, lengths, l_des, l_des_prev=None) -> np.ndarray:
        p = self.p
        e = np.asarray(l_des, dtype=float) - np.asarray(lengths, dtype=float)
        de = np.zeros(6) if self.e_prev is None else (e - self.e_prev) / p.Ts
        self.e_prev = e
        self.integral = self.integral + e * p.Ts
        return np.clip(p.kp * e + p.ki * self.integral + p.kd * de, -p.u_limit, p.u_limit)


class PDGC:
    """PD with dynamic gravity compensation (module docstring). ``model`` is the controller's
    (nominal) dynamics, ``hydraulic`` its legs' parameters (None: ideal force legs), ``travel``
    the pistons' travel (for V_t)."""

    def __init__(
        self,
        p: PDGCParams = PDGCParams(),
        model: Dynamics | None = None,
        hydraulic: HydraulicLegParams | None = None,
    ):
        self.p = p
        self.model = model or Dynamics()
        self.hyd = hydraulic
        if hydraulic is not None:
            sp = self.model.p
            home = self.model.static_leg_forces(np.zeros(6))
            c = hydraulic.coefficients(float(np.mean(home)) / hydraulic.area, 2.0 * sp.stroke, sp.mass / 6.0)
            self.Kq, self.Kc, self.Vt = c["Kq"], c["Kc"], c["Vt"]
        self.reset()

    def reset(self):
        self.q_hat = np.zeros(6)
        self.e_prev: np.ndarray | None = None
        self.F_prev: np.ndarray | None = None
        self.fk_iterations = 0

    def gravity_force(self, lengths) -> np.ndarray:
        """``F_a = -(J_l^T)^-1 G*(q^)`` at the forward kinematics' pose of ``lengths``."""
        q, it, _ = self.model.geo.forward(lengths, self.q_hat, tol=1e-10)
        self.q_hat = q
        self.fk_iterations = it
        return self.model.static_leg_forces(q)

    def __call__(self, lengths, l_des, l_des_prev=None) -> np.ndarray:
        p = self.p
        lengths = np.asarray(lengths, dtype=float)
        e = np.asarray(l_des, dtype=float) - lengths
        de = np.zeros(6) if self.e_prev is None else (e - self.e_prev) / p.Ts
        self.e_prev = e
        F = self.gravity_force(lengths)
        ld = np.zeros(6)
        if p.velocity_ff and l_des_prev is not None:
            ld = (np.asarray(l_des, dtype=float) - np.asarray(l_des_prev, dtype=float)) / p.Ts
        if self.hyd is None:
            ff = F
        else:
            h = self.hyd
            Fd = np.zeros(6) if self.F_prev is None else (F - self.F_prev) / p.Ts
            ff = ((self.Kc + h.C_te) * (F + h.B_c * ld) / h.area + self.Vt / (4.0 * h.beta) * Fd / h.area) / self.Kq
            ff += h.area * ld / self.Kq
        self.F_prev = F
        return np.clip(p.kp * e + p.kd * de + ff, -p.u_limit, p.u_limit)
