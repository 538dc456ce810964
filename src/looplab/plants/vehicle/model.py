"""The 14-DOF vehicle of book ch. 3 (Hudha et al.): the 7-DOF ride model (Eqs. 1-11) and the
7-DOF handling model (Eqs. 12-26) in one sign convention, ISO 8855, with the Calspan tyre
(Eqs. 27-36, :mod:`.tyre`) and a pneumatic actuator per corner.

**Axes** (ISO 8855): x forward, y left, z up; roll ``phi`` about x (> 0: the right side
down, as in a left turn), pitch ``theta`` about y (> 0: nose down), yaw ``r`` about z (> 0:
turning left); the steering-wheel angle ``delta_sw`` > 0 turns left (counter-clockwise).
Corners fl, fr, rl, rr at ``x_i = (l_f, l_f, -l_r, -l_r)``, ``y_i = (w/2, -w/2, w/2, -w/2)``.

**Ride** (Eqs. 1-11, their OCR slips fixed as docs/ch03.md lists; each corner's body point at
``z_s,i = Z_s - x_i theta + y_i phi``, the print's Eq. 4):

    F_i     = K_s,i (z_u,i - z_s,i) + C_s,i (z_u,i' - z_s,i')            Eq. 2
    m_s Z_s''   = sum(F_i + F_p,i)                                        Eq. 1/5
    I_yy theta'' = sum(-x_i (F_i + F_p,i)) - m_s b a_x + m_s g b theta    Eq. 6 + the handling pitch (26)
    I_xx phi''   = sum( y_i (F_i + F_p,i)) + m_s b a_y + m_s g b phi      Eq. 7 + the handling roll (25)
    m_u z_u,i''  = -F_i - F_p,i - K_t z_u,i                               Eqs. 8-11 (flat road)

Eqs. 25-26 are the handling model's roll and pitch with their own stiffness ``k_phi`` and damping;
here the suspension of Eqs. 6-7 *is* that stiffness and damping, and 25-26 add only the
inertial moments ``m_s b a`` and the gravity terms ``m_s g b angle`` about the roll (= pitch)
centre at ``b = h_cg - h_rc`` below the CG (Eq. 25's arm is ``c``, the CG height: the roll
axis on the ground, CommonRoad's vehicle 1 too). Eq. 26 is printed with ``a_y``; read with
``a_x`` (pitch follows the longitudinal acceleration).

**Handling** (Eqs. 12-24): ``v_x' = a_x + v_y r``, ``v_y' = a_y - v_x r``, ``I_z r' = sum(x_i
F_y,i - y_i F_x,i)`` with each tyre's force turned from its wheel's axes by the steer angle
``delta = delta_sw / ratio`` (front wheels only). Slip angles and slips per wheel from the
contact point's velocity (Eqs. 16-21 per axle in the print; here per wheel, with the track),
``alpha_i = -atan(v_wy / |v_wx|)`` in the wheel's axes (> 0 gives a force to the left),
``S_i = (v_wx - omega_i R_w) / |v_wx|`` (Eqs. 22-23; the same for traction). No drive or brake
torque: the wheels roll freely, ``J_w omega_i' = R_w F_x,i`` (the print gives no wheel-spin
equation), so the car slows in a turn by its front tyres' drag. No aligning moments (the
print's M_z terms are not modelled anywhere in the chapter).

**Loads**: ``F_z,i = F_z0,i - K_t z_u,i`` (the static split plus the tyre's deflection, which
carries the load transfer the suspension and the actuators pass down) plus, for a roll centre
above the ground, the geometric part ``-+ m_s h_rc a_y (l_r or l_f)/(L w)`` with ``a_y ~ v_x r``.
The unsprung masses' own load transfer is left out.

**Actuators**: ``F_p,i' = (u_i - F_p,i) / tau_p`` (assumed lag; the chapter names only the
SDA80x75 cylinder), the command limited to ``+-A p_supply``. **Sensor**: the RMR's ``a_y`` is an
accelerometer with a first-order low-pass ``tau_acc`` (a state, so that the output kernel,
which does not see the steering input, can give it).

**Speed**: the state ``v_x`` (m/s), set by the scenario's initial state (``Scenario.x0``:
``{"v_x": 50 / 3.6}``; the plant's own ``x0`` is the car at rest); the wheel-spin states
``domega_i`` are each wheel's spin less the free rolling ``v_x / R_w`` at the current speed
(0 at the start: the wheels roll freely at whatever speed a scenario sets, whatever ``R_w``),
``domega_i' = R_w F_x,i / J_w - v_x' / R_w``.
"""

from __future__ import annotations

import math

import numpy as np

from ...core.kernel import kernel
from ...core.layout import entries, layout
from ...core.layout import pack as pack_layout  # this module's own pack(p) packs a VehicleParams
from ...engine.system import SystemPlant
from .params import G, VehicleParams
from .tyre import T, calspan_forces

STATES = (
    "Z_s",
    "theta",
    "phi",
    "Z_s_dot",
    "theta_dot",
    "phi_dot",
    "z_u_fl",
    "z_u_fr",
    "z_u_rl",
    "z_u_rr",
    "z_u_fl_dot",
    "z_u_fr_dot",
    "z_u_rl_dot",
    "z_u_rr_dot",
    "v_x",
    "v_y",
    "r",
    "domega_fl",
    "domega_fr",
    "domega_rl",
    "domega_rr",
    "psi",
    "X",
    "Y",
    "F_p_fl",
    "F_p_fr",
    "F_p_rl",
    "F_p_rr",
    "a_y_acc",
)
INPUTS = ("u_fl", "u_fr", "u_rl", "u_rr")
OUTPUTS = ("Z_s", "phi", "theta", "a_y", "Z_s_ddot", "r", "phi_dot")
DISTURBANCES = ("delta_sw",)
CORNERS = ("fl", "fr", "rl", "rr")
#: the state vector, by :data:`STATES`' names (a corner's entry of a four-corner block:
#: ``S.z_u_fl + i``, corners in :data:`CORNERS`' order)
S = layout("VehicleState", STATES)
NX = len(S)

#: the packed parameters: the masses (sprung ``m_s = M - 4 m_u``, total ``M``, unsprung per
#: corner), the geometry (``b = h_cg - h_rc``), the inertias, the suspension and tyre
#: stiffnesses, the actuator's and the accelerometer's lags, the camber, each corner's static
#: load (``P.fz0_fl + i``), then the tyre's coefficients in :data:`.tyre.T`'s order (the
#: kernel hands ``p[P.T_w :]`` to the tyre as its vector)
P = layout(
    "VehicleVector",
    "m_s M m_u l_f l_r w b h_rc I_xx I_yy I_z J_w K_sf K_sr C_sf C_sr K_t R_w steering_ratio "
    "tau_p tau_acc gamma fz0_fl fz0_fr fz0_rl fz0_rr " + " ".join(entries(T)),
)
N_P = len(P)


@kernel
def corner_geometry(i, p):
    """``(x_i, y_i, K_s, C_s)`` of corner ``i`` (0 fl, 1 fr, 2 rl, 3 rr)."""
    if i < 2:
        xi, ks, cs = p[P.l_f], p[P.K_sf], p[P.C_sf]
    else:
        xi, ks, cs = -p[P.l_r], p[P.K_sr], p[P.C_sr]
    yi = 0.5 * p[P.w] if i % 2 == 0 else -0.5 * p[P.w]
    return xi, yi, ks, cs


@kernel
def actuator_force(x, uc, p, i):
    """The force corner ``i``'s actuator applies (its lag state, or the command if ideal)."""
    if p[P.tau_p] > 0.0:
        return x[S.F_p_fl + i]
    return uc[i]


@kernel
def strut_force(x, p, i, xi, yi, ks, cs):
    """Eq. 2: the suspension's force on the body at corner ``i`` (up > 0)."""
    zs = x[S.Z_s] - xi * x[S.theta] + yi * x[S.phi]
    dzs = x[S.Z_s_dot] - xi * x[S.theta_dot] + yi * x[S.phi_dot]
    return ks * (x[S.z_u_fl + i] - zs) + cs * (x[S.z_u_fl_dot + i] - dzs)


@kernel
def heave_acceleration(x, uc, p):
    """Eq. 1: the body's vertical acceleration at the CG."""
    f = 0.0
    for i in range(4):
        xi, yi, ks, cs = corner_geometry(i, p)
        f += strut_force(x, p, i, xi, yi, ks, cs) + actuator_force(x, uc, p, i)
    return f / p[P.m_s]


@kernel
def vehicle_deriv(x, uc, w, p, dx):
    """The 14-DOF model with actuator and sensor states (module docstring)."""
    # plain floats first: interpreted, numpy scalars' arithmetic is several times slower
    vx = float(x[S.v_x])
    vy = float(x[S.v_y])
    r = float(x[S.r])
    delta = float(w[0]) / float(p[P.steering_ratio])
    cd, sd = math.cos(delta), math.sin(delta)
    zs0, th, ph = float(x[S.Z_s]), float(x[S.theta]), float(x[S.phi])
    dzs0, dth, dph = float(x[S.Z_s_dot]), float(x[S.theta_dot]), float(x[S.phi_dot])
    ms, mu_, kt, rw, jw = float(p[P.m_s]), float(p[P.m_u]), float(p[P.K_t]), float(p[P.R_w]), float(p[P.J_w])
    lf, lr, half = float(p[P.l_f]), float(p[P.l_r]), 0.5 * float(p[P.w])
    taup, gamma = float(p[P.tau_p]), float(p[P.gamma])
    tyre = p[P.T_w :]
    # the geometric load transfer's a_y (steady-state estimate), per unit axle share
    dfz_unit = ms * float(p[P.h_rc]) * vx * r / ((lf + lr) * 2.0 * half)
    fxs = 0.0
    fys = 0.0
    mz = 0.0
    fheave = 0.0
    mpitch = 0.0
    mroll = 0.0
    for i in range(4):
        if i < 2:
            xi, ks, cs, share, c, s = lf, float(p[P.K_sf]), float(p[P.C_sf]), lr, cd, sd
        else:
            xi, ks, cs, share, c, s = -lr, float(p[P.K_sr]), float(p[P.C_sr]), lf, 1.0, 0.0
        yi = half if i % 2 == 0 else -half
        zu, dzu = float(x[S.z_u_fl + i]), float(x[S.z_u_fl_dot + i])
        fs = ks * (zu - (zs0 - xi * th + yi * ph)) + cs * (dzu - (dzs0 - xi * dth + yi * dph))  # Eq. 2
        fp = float(x[S.F_p_fl + i]) if taup > 0.0 else float(uc[i])
        fheave += fs + fp
        mpitch += -xi * (fs + fp)
        mroll += yi * (fs + fp)
        dx[S.z_u_fl + i] = dzu
        dx[S.z_u_fl_dot + i] = (-fs - fp - kt * zu) / mu_
        dfz = dfz_unit * share
        fz = float(p[P.fz0_fl + i]) - kt * zu + (dfz if yi < 0.0 else -dfz)
        # the contact point's velocity in the wheel's axes
        vxi = vx - r * yi
        vyi = vy + r * xi
        vwx = c * vxi + s * vyi
        vwy = -s * vxi + c * vyi
        alpha = -math.atan2(vwy, abs(vwx))
        omega = vx / rw + float(x[S.domega_fl + i])
        slip = (vwx - omega * rw) / max(abs(vwx), 0.5)
        slip = min(max(slip, -0.95), 0.95)
        ftx, fty = calspan_forces(max(fz, 0.0), alpha, slip, gamma, tyre)
        fxw = -ftx  # a braking slip's force points backwards
        fxb = c * fxw - s * fty
        fyb = s * fxw + c * fty
        fxs += fxb
        fys += fyb
        mz += xi * fyb - yi * fxb
        dx[S.domega_fl + i] = rw * ftx / jw
        if taup > 0.0:
            dx[S.F_p_fl + i] = (float(uc[i]) - float(x[S.F_p_fl + i])) / taup
        else:
            dx[S.F_p_fl + i] = 0.0
    mt = float(p[P.M])
    ax = fxs / mt
    ay = fys / mt
    msb = ms * float(p[P.b])
    dx[S.Z_s] = dzs0
    dx[S.theta] = dth
    dx[S.phi] = dph
    dx[S.Z_s_dot] = fheave / ms
    dx[S.theta_dot] = (mpitch - msb * ax + msb * G * th) / float(p[P.I_yy])
    dx[S.phi_dot] = (mroll + msb * ay + msb * G * ph) / float(p[P.I_xx])
    dvx = ax + vy * r
    dx[S.v_x] = dvx
    for i in range(4):  # the spin relative to free rolling at the current speed
        dx[S.domega_fl + i] -= dvx / rw
    dx[S.v_y] = ay - vx * r
    dx[S.r] = mz / float(p[P.I_z])
    psi = float(x[S.psi])
    dx[S.psi] = r
    dx[S.X] = vx * math.cos(psi) - vy * math.sin(psi)
    dx[S.Y] = vx * math.sin(psi) + vy * math.cos(psi)
    dx[S.a_y_acc] = (ay - float(x[S.a_y_acc])) / float(p[P.tau_acc])


@kernel
def vehicle_output(x, uc, p, y):
    y[0] = x[S.Z_s]
    y[1] = x[S.phi]
    y[2] = x[S.theta]
    y[3] = x[S.a_y_acc]
    y[4] = heave_acceleration(x, uc, p)
    y[5] = x[S.r]
    y[6] = x[S.phi_dot]


def pack(p: VehicleParams) -> np.ndarray:
    """The packed parameters (:data:`P`) of ``p``: its fields by name, and the derived values."""
    fz0 = p.static_loads
    return pack_layout(P, p, m_s=p.m_s, b=p.b, fz0_fl=fz0[0], fz0_fr=fz0[1], fz0_rl=fz0[2], fz0_rr=fz0[3])


UNITS = {
    "time": "s",
    "Z_s": "m",
    "phi": "rad",
    "theta": "rad",
    "a_y": "m/s^2",
    "Z_s_ddot": "m/s^2",
    "r": "rad/s",
    "phi_dot": "rad/s",
    "delta_sw": "rad",
    "v_x": "m/s",
    "v_y": "m/s",
    **{u: "N" for u in INPUTS},
    **{f"F_p_{c}": "N" for c in CORNERS},
    "X": "m",
    "Y": "m",
    "psi": "rad",
}


def vehicle_plant(p: VehicleParams = VehicleParams()) -> SystemPlant:
    """The engine plant: inputs the four actuator force commands (N, up on the body), the
    disturbance ``delta_sw`` (rad), outputs :data:`OUTPUTS`; at rest until a scenario's
    ``x0`` sets ``v_x``."""
    fmax = p.f_max
    return SystemPlant(
        vehicle_deriv,
        vehicle_output,
        pack(p),
        np.zeros(NX),
        states=STATES,
        inputs=INPUTS,
        outputs=OUTPUTS,
        disturbances=DISTURBANCES,
        u_min=(-fmax,) * 4,
        u_max=(fmax,) * 4,
        name="vehicle",
        units=UNITS,
    )


def deriv(p: VehicleParams, x, u=(0.0, 0.0, 0.0, 0.0), delta_sw=0.0) -> np.ndarray:
    """The state derivative at ``x`` (for tests and linearisation)."""
    dx = np.zeros(NX)
    vehicle_deriv(np.asarray(x, dtype=float), np.asarray(u, dtype=float), np.array([delta_sw]), pack(p), dx)
    return dx
