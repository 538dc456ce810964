"""The chapter-6 loop on the general engine: the continuous system of
:func:`looplab.plants.ch06.model.build_system` as a :class:`~looplab.engine.system.SystemPlant`
made of the general LTI kernels, and the chapter's two controllers behind the engine's
frame signature.

Signals: command ``u``; outputs ``z`` (what the sampler sees: the filter output, or the
sensor signal ``y_2 = y + n`` without a filter; the controllers read it) and ``y`` (the
plant output, the controlled variable of the chapter's std{y}); disturbance inputs
``xi_d`` and ``xi_n``, the two white noises of the chapter (unit intensity in the
chapter: ``Disturbances(noise=NOISE)``).

The adapters call the existing kernels by their global names (the compiled backend
rebinds module globals to the numba twins), so the PID and the LQG arithmetic exist once:
:func:`looplab.controllers.pid.pid_step` and :func:`looplab.controllers.lqg.dss_step`.
"""

from __future__ import annotations

import numpy as np

from ...controllers.lqg import MVLQG, design_mv_lqg
from ...controllers.lqg import dss_step as _dss_step
from ...controllers.pid import PID
from ...controllers.pid import pid_step as _pid_step
from ...core.kernel import kernel
from ...engine.frame import F_R, F_RD, F_RDD, F_V, F_Y
from ...engine.system import SystemController, SystemPlant
from ..lti import lti_matrices, lti_mimo_deriv, lti_mimo_output, pack_lti
from .model import Ch06System

#: the chapter's white noises: unit two-sided spectral density on both inputs
NOISE = {"xi_d": 1.0, "xi_n": 1.0}
OUTPUTS = ("z", "y")
DISTURBANCES = ("xi_d", "xi_n")


@kernel
def ch06_pid_step(s, p, frame, u):
    """The chapter's PID (Eq. 15) on output 0 (``z``): :func:`~looplab.controllers.pid.pid_step`."""
    z = frame[:, 0]  # output z's column of the frame: the controller sees z alone
    u[0] = _pid_step(s, p, z[F_Y], z[F_V], z[F_R], z[F_RD], z[F_RDD])


@kernel
def ch06_lqg_step(s, p, frame, u):
    """The MV LQG (Eqs. 39-49) on output 0 (``z``): :func:`~looplab.controllers.lqg.dss_step`."""
    z = frame[:, 0]  # output z's column of the frame: the controller sees z alone
    u[0] = _dss_step(s, p, z[F_Y], z[F_V], z[F_R], z[F_RD], z[F_RDD])


def ch06_plant(sys: Ch06System, name: str | None = None) -> SystemPlant:
    """``dx = A x + b u + C [xi_d; xi_n]``, outputs ``z = d' x`` and ``y = d_y' x``."""
    A = np.asarray(sys.A, dtype=float)
    n = A.shape[0]
    C = np.vstack([sys.d, sys.d_y])
    units = {"time": "s", "u": "1", "u_applied": "1", "z": "1", "y": "1", "xi_d": "1/sqrt(s)", "xi_n": "1/sqrt(s)"}
    return SystemPlant(
        lti_mimo_deriv,
        lti_mimo_output,
        pack_lti(A, sys.b.reshape(n, 1), sys.C, C, np.zeros((2, 1))),
        np.zeros(n),
        states=sys.state_names,
        inputs=("u",),
        outputs=OUTPUTS,
        disturbances=DISTURBANCES,
        name=name or f"ch06-{sys.filter}",
        units=units,
    )


def pid_controller(k_P: float, T_I: float, T_D: float, h: float) -> SystemController:
    """The chapter's PID ``k_P (1 + (h/T_I) z/(z-1) + (T_D/h)(z-1)/z)`` as looplab's PID."""
    pid = PID.standard(k_P, T_I, T_D, Ts=h, integrator="backward", Tf=0.0)
    return SystemController(
        ch06_pid_step, pid.pack(), pid.initial_state(), h, name="pid", info={"k_P": k_P, "T_I": T_I, "T_D": T_D}
    )


def lqg_controller(lqg: MVLQG) -> SystemController:
    """A designed MV LQG (:func:`looplab.controllers.lqg.design_mv_lqg`) on the engine."""
    return SystemController(ch06_lqg_step, lqg.pack(), lqg.initial_state(), lqg.h, name="mv-lqg")


def design_lqg(plant: SystemPlant, Ts: float, lam: float = 0.0) -> MVLQG:
    """The MV LQG of a plant made by :func:`ch06_plant`, designed at the period ``Ts`` from
    its own matrices: noise inputs ``G``, sampled signal ``z`` (output 0), cost on ``y``
    (output 1), the law on the control-path and disturbance states (names ``c*``, ``d*``)."""
    if plant.deriv is not lti_mimo_deriv or plant.outputs != OUTPUTS or plant.disturbances != DISTURBANCES:
        raise ValueError(f"plant {plant.name!r}: the MV LQG is designed on the ch06 plant only")
    A, B, G, C, _ = lti_matrices(plant)
    idx = np.array([i for i, s in enumerate(plant.states) if s[0] in "cd"], dtype=int)
    return design_mv_lqg(A, B[:, 0], G, C[1], C[0], idx, Ts, lam)
