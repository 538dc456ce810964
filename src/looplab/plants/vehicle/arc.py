"""The active roll control of book ch. 3, Sect. 3: heave and roll PIDs (outer loop), the input
decoupling transformation (Eqs. 37-41) and the roll-moment rejection (RMR, Eqs. 42-48).

**Outer loop**: ``F_z = PID_heave(0 - Z_s)``, ``M_phi = PID_roll(0 - phi)``, ``M_theta = 0``
(the chapter: no pitch moment for steering inputs). Each PID is ``K_p e + K_i int(e) dt + K_d
e'`` with the measurement's rate over the period (the frame's); the chapter's gains (heave
30000 / 0.00033 / 22500, roll 7500 / 0.00003 / 3000) in N/m, N/(m s), N s/m and N m/rad, ...

**Decoupling** (Eq. 40): ``[F_z, M_theta, M_phi] = C F''`` with
``C = [[1, 1, 1, 1], [-l_f, -l_f, l_r, l_r], [w/2, -w/2, w/2, -w/2]]`` (ISO 8855 moments, as
the print's); the corner forces ``F'' = T [F_z, M_theta, M_phi]`` with ``T`` Eq. 41 as printed,
which is the right inverse ``C^T (C C^T)^-1`` (tests/test_ch03_controllers.py).

**RMR** (Eqs. 42-44): ``M_r = M_s a_y b`` from the lateral accelerometer; the two outside
actuators (right ones in a left turn, ``a_y`` > 0) each push the body up by ``M_r / (w/2)``
(Eqs. 43-44 as printed): together they make ``2 M_r``, twice the roll moment they reject.
``rmr="literal"`` is that reading (the study's default: the text is explicit);
``rmr="half"`` gives each ``M_r / w`` (together ``M_r``); ``"antisymmetric"`` pushes the outside
up and pulls the inside down by ``M_r / (2 w)`` each (together ``M_r``, and no net heave force,
which the one-sided readings have); ``"off"`` no RMR. **Targets**
(Eqs. 45-48): ``F_p = F'' + F'`` with ``F'`` the RMR's upward forces (the print's ``F'' - F'``
with its ``F'`` signed the other way; ISO signs re-derived).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.kernel import kernel
from ...core.layout import layout, pack
from ...core.params import like, param, validate
from ...engine.frame import F_R, F_RD, F_V, F_Y
from ...engine.system import SystemController

RMR = ("off", "literal", "half", "antisymmetric")
#: the chapter's gains (appendix): (K_p, K_i, K_d)
HEAVE_GAINS = (30000.0, 0.00033, 22500.0)
ROLL_GAINS = (7500.0, 0.00003, 3000.0)


def decoupling_matrix(l_f: float, l_r: float, w: float) -> np.ndarray:
    """Eq. 40's ``C`` (3 x 4): corner forces (fl, fr, rl, rr) -> (F_z, M_theta, M_phi)."""
    return np.array([[1.0, 1.0, 1.0, 1.0], [-l_f, -l_f, l_r, l_r], [w / 2, -w / 2, w / 2, -w / 2]])


def printed_inverse(l_f: float, l_r: float, w: float) -> np.ndarray:
    """Eq. 41 typed as printed (4 x 3): (F_z, M_theta, M_phi) -> corner forces."""
    L = l_f + l_r
    return np.array(
        [
            [l_r / (2 * L), -1 / (2 * L), 1 / (2 * w)],
            [l_r / (2 * L), -1 / (2 * L), -1 / (2 * w)],
            [l_f / (2 * L), 1 / (2 * L), 1 / (2 * w)],
            [l_f / (2 * L), 1 / (2 * L), -1 / (2 * w)],
        ]
    )


def rmr_forces(a_y: float, m_s: float, b: float, w: float, reading: str = "literal") -> np.ndarray:
    """Eqs. 42-44: the RMR's upward corner forces (fl, fr, rl, rr) for the lateral acceleration
    ``a_y`` (ISO: > 0 in a left turn, the right side outside)."""
    out = np.zeros(4)
    if reading == "off":
        return out
    f = abs(m_s * a_y * b) / (w / 2.0 if reading == "literal" else w)
    inside = 0.0
    if reading == "antisymmetric":
        f *= 0.5
        inside = -f
    if a_y > 0:
        out[1] = out[3] = f
        out[0] = out[2] = inside
    elif a_y < 0:
        out[0] = out[2] = f
        out[1] = out[3] = inside
    return out


#: the packed parameters: the gains (:class:`ARCParams`' fields), Eq. 41's ``T`` row-major
#: (``t0 .. t11``: corner ``i``'s row at ``K.t0 + 3 i``), the RMR reading's index in
#: :data:`RMR` and its numbers, the period, and the indices of the outputs ``Z_s``, ``phi``, ``a_y``
K = layout(
    "ARCVector",
    "kp_heave ki_heave kd_heave kp_roll ki_roll kd_roll "
    + " ".join(f"t{j}" for j in range(12))
    + " rmr m_s b w Ts iz iph iay",
)
N_K = len(K)


@kernel
def arc_step(s, p, frame, u):
    """One period of the ARC (module docstring); ``s`` = (int e_z, int e_phi)."""
    iz = int(p[K.iz])
    iph = int(p[K.iph])
    ez = frame[F_R, iz] - frame[F_Y, iz]
    dez = frame[F_RD, iz] - frame[F_V, iz]
    eph = frame[F_R, iph] - frame[F_Y, iph]
    deph = frame[F_RD, iph] - frame[F_V, iph]
    s[0] += ez * p[K.Ts]
    s[1] += eph * p[K.Ts]
    fz = p[K.kp_heave] * ez + p[K.ki_heave] * s[0] + p[K.kd_heave] * dez
    mphi = p[K.kp_roll] * eph + p[K.ki_roll] * s[1] + p[K.kd_roll] * deph
    mtheta = 0.0
    for i in range(4):
        u[i] = p[K.t0 + 3 * i] * fz + p[K.t0 + 3 * i + 1] * mtheta + p[K.t0 + 3 * i + 2] * mphi
    mode = p[K.rmr]
    if mode > 0.0:
        ay = frame[F_Y, int(p[K.iay])]
        arm = 0.5 * p[K.w] if mode == 1.0 else p[K.w]
        f = abs(p[K.m_s] * ay * p[K.b]) / arm
        inside = 0.0
        if mode == 3.0:  # antisymmetric: M_r / (2 w) up outside, down inside
            f = 0.5 * f
            inside = -f
        if ay > 0.0:
            u[1] += f
            u[3] += f
            u[0] += inside
            u[2] += inside
        elif ay < 0.0:
            u[0] += f
            u[2] += f
            u[1] += inside
            u[3] += inside


@dataclass(frozen=True)
class ARCParams:
    """The chapter's PID ARC (gains: appendix; geometry: the chapter's car, for Eq. 41 and the
    RMR, as the controller knows it: a plant changed by the Monte Carlo keeps these)."""

    kp_heave: float = param(HEAVE_GAINS[0], "N/m", doc="text: heave K_p")
    ki_heave: float = param(HEAVE_GAINS[1], "N/(m s)", doc="text: heave K_i")
    kd_heave: float = param(HEAVE_GAINS[2], "N s/m", doc="text: heave K_d")
    kp_roll: float = param(ROLL_GAINS[0], "N m/rad", doc="text: roll K_p")
    ki_roll: float = param(ROLL_GAINS[1], "N m/(rad s)", doc="text: roll K_i")
    kd_roll: float = param(ROLL_GAINS[2], "N m s/rad", doc="text: roll K_d")
    l_f: float = param(1.34, "m", gt=0, doc="text: CG to front axle")
    l_r: float = param(1.04, "m", gt=0, doc="text: CG to rear axle")
    w: float = param(1.34, "m", gt=0, doc="text: track width")
    m_s: float = param(920.0 - 4.5 * 14.593902937 * 2.0, "kg", gt=0, doc="derived: sprung mass M - 4 m_u")
    b: float = param(0.5, "m", ge=0, doc="adopted: CG to roll centre (h_cg - h_rc)")
    rmr: str = param(
        "off", choices=RMR, doc="RMR reading: off, literal (2 M_r), half (M_r), antisymmetric (M_r, no heave force)"
    )

    def __post_init__(self):
        validate(self)


@dataclass(frozen=True)
class ARCRMRParams(ARCParams):
    rmr: str = like(ARCParams, "rmr", "literal")


def arc_controller(params: ARCParams, plant, Ts: float) -> SystemController:
    for need in ("Z_s", "phi", "a_y"):
        if need not in plant.outputs:
            raise ValueError(f"plant {plant.name!r}: the ARC needs the output {need!r} (outputs: {plant.outputs})")
    if len(plant.inputs) != 4:
        raise ValueError(f"plant {plant.name!r}: the ARC commands 4 corner forces, the plant has {len(plant.inputs)}")
    t = printed_inverse(params.l_f, params.l_r, params.w).ravel()
    iz, iph, iay = (plant.outputs.index(n) for n in ("Z_s", "phi", "a_y"))
    # the gains, m_s, b, w and the reading (its index in RMR) are params' fields by name
    p = pack(K, params, **{f"t{j}": t[j] for j in range(12)}, Ts=Ts, iz=iz, iph=iph, iay=iay)
    name = "pid" if params.rmr == "off" else f"pid-rmr ({params.rmr})"
    return SystemController(arc_step, p, np.zeros(2), Ts, name=name)
