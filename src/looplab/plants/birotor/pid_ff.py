"""PID with nonlinear feedforward (Varga et al. 2021, Eqs. 25-26, Table 3).

Read as ``u = F(alpha) + K_P (e + K_I e_int + K_D e'_f)``: Simulink's ideal form with a
first-order filter T_D on the derivative, plus the static curve as feedforward (the
printed ``A (L/2) F(alpha)`` mixes a torque with a pulse width; the digest checks that
reading and finds it unstable). The PID part is looplab's general PID, not a copy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...controllers.pid import PID, Q, pid_update
from ...core.kernel import kernel
from ...core.layout import entries, layout, pack, unpack
from ...core.params import param, validate
from .model import BirotorParams, static_curve

#: the packed parameters: the PID's own (its layout ``Q``, which :func:`pid_update` reads),
#: then the static curve's coefficients of the controller's model
F = layout("PIDFFVector", (*entries(Q), "c0", "c1", "c2", "c3", "c4"))


@dataclass(frozen=True)
class PIDFFGains:
    """Table 3 of the paper: K_P (s/deg), K_I (1/s), K_D (s), T_D (s), period (s).

    Attributes
    ----------
    kp : float
        Proportional gain K_P, s/deg.
    ki : float
        Integral gain K_I, 1/s.
    kd : float
        Derivative gain K_D, s.
    td : float
        Derivative filter time constant T_D, s.
    Ts : float
        Controller period, s.
    source : str
        Where the gains come from.
    """

    kp: float = param(5.33e-6, "s/deg")
    ki: float = param(1.50, "1/s")
    kd: float = param(0.37, "s")
    td: float = param(0.0079, "s", ge=0)
    Ts: float = param(0.008, "s", gt=0)
    source: str = "Varga et al. 2021, Table 3"

    def __post_init__(self):
        validate(self)

    def pid(self) -> PID:
        return PID(kp=self.kp, ki=self.ki, kd=self.kd, Ts=self.Ts, Tf=self.td, form="ideal")


TABLE3 = PIDFFGains()


@kernel
def pid_ff_step(s, p, y, v, r, rd, rdd):
    ff = static_curve(y, p[F.c0], p[F.c1], p[F.c2], p[F.c3], p[F.c4])
    return pid_update(s, p, r, y, ff)


def pid_ff_params(gains: PIDFFGains, model: BirotorParams) -> np.ndarray:
    # the PID's entries by name from its own packing; c0..c4 are the model's fields
    return pack(F, model, **unpack(Q, gains.pid().pack()))


def pid_ff_state(gains: PIDFFGains) -> np.ndarray:
    return gains.pid().initial_state()
