"""The proportional hydraulic system of the book's chapter 10 (Pratumsuwan & Thongchaisuratkrul):
a 4/3 overlapped proportional valve on a 16/10 mm cylinder of 200 mm stroke (Table 3).

Two models, the ``model`` parameter (a reading; the study names its default):

``"linear"``: the chapter's Eqs. 1-5, states ``y, v, P_L``::

    u_v = D[u]                                     Eq. 1, d = dead_zone, m = u_max / (u_max - d)
    Q_L = K_q u_v - K_c P_L                        Eq. 2
    dP_L/dt = 4 beta / V_t (Q_L - C_tp P_L - A_p v)  Eq. 4
    M_t dv/dt = A_p P_L - B_p v - F_L             Eq. 5 without its stray "+ y" (a spring term
                                                  that would remove Eq. 6's free integrator)

Eliminating ``P_L`` and ``v`` gives Eq. 6, ``Y/U_v = b_0 / (s (a_2 s^2 + a_1 s + a_0))`` with
Eq. 7's coefficients (:meth:`HydraulicCylinderParams.transfer`; tests/test_ch10_plant.py checks
the state-space model against it with python-control). The equal areas of Eq. 3 are read as
the piston side's, and ``m`` so that the full command opens the valve fully (readings).

``"fluid-power"``: the rig of Table 3 in :mod:`looplab.plants.fluid_power`, states
``x_v, y, v, p_A, p_B`` (and ``xd_v``, the spool's velocity, with ``spool="second-order"``):
the spool's first- or second-order lag from the 0-100 % step time, four
square-root edges with the overlap ``-d/u_max`` (the dead zone of Eq. 1 at no load), the
asymmetric chambers, friction and the end stops. Stiff: run on the engine's Rosenbrock
integrator (the default scenario does).

The output is the potentiometer's voltage ``y_pot`` (0-10 V over the 200 mm stroke, Table 3;
the position in m is the state ``y_s``), one output so that the loop is SISO; the command ``u`` is the amplifier's set point, +-10 V (Table 3);
the disturbance ``F_L`` is a load force against extension, N.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.kernel import kernel
from ...core.layout import layout, pack
from ...core.params import param, validate
from ...engine.system import SystemPlant
from ..fluid_power.cylinder import chamber_rate_a, chamber_rate_b, end_stop_force, friction_force, hydraulic_damping
from ..fluid_power.spool import second_order_wn, spool_accel_second, spool_rate_first
from ..fluid_power.valve import critical_flow_coefficients, dead_zone, edge_coefficient, valve_flow_a, valve_flow_b

MODELS = ("linear", "fluid-power")
SPOOLS = ("first-order", "second-order")
LPM = 1e-3 / 60.0  # m^3/s per l/min
BAR = 1e5

#: the linear model's packed parameters: fields of :class:`HydraulicCylinderParams` by their
#: names, the rest from its :meth:`~HydraulicCylinderParams.coefficients` (``m``, ``Kq``, ...)
L = layout("CylinderLinearVector", "dead_zone m kq kc ctp beta vt ap mt B pot_gain")
#: the fluid-power model's packed parameters: fields and derived values (properties) of
#: :class:`HydraulicCylinderParams` by their names; ``va0``, ``vb0`` the lines' volumes,
#: ``ci`` the leakage coefficient, ``order`` the spool's (1.0 or 2.0), ``spool_wn`` and
#: ``spool_zeta`` read by the second-order spool only (0 for the first-order one)
N = layout(
    "CylinderFluidVector",
    "spool_tau u_max lap cv ps pt dp_lin area_a area_b va0 vb0 stroke beta ci total_mass B Fc Fs vs veps ks cs pot_gain "
    "order spool_wn spool_zeta",
)


@kernel
def linear_deriv(x, uc, w, p, dx):
    """Eqs. 1, 2, 4, 5 (module docstring); x = [y, v, P_L]."""
    uv = dead_zone(uc[0], p[L.dead_zone], p[L.m])
    ql = p[L.kq] * uv - p[L.kc] * x[2]
    dx[0] = x[1]
    dx[1] = (p[L.ap] * x[2] - p[L.B] * x[1] - w[0]) / p[L.mt]
    dx[2] = 4.0 * p[L.beta] / p[L.vt] * (ql - p[L.ctp] * x[2] - p[L.ap] * x[1])


@kernel
def linear_output(x, uc, p, y):
    y[0] = p[L.pot_gain] * x[0]


@kernel
def fluid_deriv(x, uc, w, p, dx):
    """The Table 3 rig (module docstring); x = [x_v, y, v, p_A, p_B] (+ [xd_v], second order)."""
    tau = p[N.spool_tau]
    cmd = uc[0] / p[N.u_max]
    if p[N.order] == 2.0:
        if p[N.spool_wn] > 0.0:
            dx[0] = x[5]
            dx[5] = spool_accel_second(x[0], x[5], cmd, p[N.spool_wn], p[N.spool_zeta])
            xv = x[0]
        else:
            dx[0] = 0.0
            dx[5] = 0.0
            xv = cmd
    elif tau > 0.0:
        dx[0] = spool_rate_first(x[0], cmd, tau)
        xv = x[0]
    else:
        dx[0] = 0.0
        xv = cmd
    qa = valve_flow_a(xv, p[N.lap], p[N.cv], p[N.ps], p[N.pt], x[3], p[N.dp_lin])
    qb = valve_flow_b(xv, p[N.lap], p[N.cv], p[N.ps], p[N.pt], x[4], p[N.dp_lin])
    dx[3] = chamber_rate_a(x[1], x[2], x[3], x[4], qa, p[N.area_a], p[N.va0], p[N.beta], p[N.ci])
    dx[4] = chamber_rate_b(x[1], x[2], x[3], x[4], qb, p[N.area_b], p[N.vb0], p[N.stroke], p[N.beta], p[N.ci])
    f = p[N.area_a] * x[3] - p[N.area_b] * x[4] - w[0]
    f -= friction_force(x[2], p[N.B], p[N.Fc], p[N.Fs], p[N.vs], p[N.veps])
    f += end_stop_force(x[1], x[2], p[N.stroke], p[N.ks], p[N.cs])
    dx[1] = x[2]
    dx[2] = f / p[N.total_mass]


@kernel
def fluid_output(x, uc, p, y):
    y[0] = p[N.pot_gain] * x[1]


@dataclass(frozen=True)
class HydraulicCylinderParams:
    """The chapter-10 rig. **Table 3** marks a value printed in the chapter's Table 3;
    **assumed** marks a value the chapter does not give (docs/ch10.md lists them and why).

    Attributes
    ----------
    model : str
        ``"linear"`` (Eqs. 1-5) or ``"fluid-power"`` (module docstring).
    piston_d, rod_d, stroke : float
        Table 3: 16 mm, 10 mm, 200 mm.
    q_nom : float
        Table 3: nominal flow 1.5 l/min at ``dp_nom`` per control edge, m^3/s.
    dp_nom : float
        Table 3: 5 bar per control edge, Pa.
    t_step : float
        Table 3: setting time of a 0-100 % signal jump, 60 ms.
    spool : str
        The spool's lag, fluid-power model only: ``"first-order"`` (``spool_tau``) or
        ``"second-order"`` (``omega_n`` from ``t_step`` and ``spool_zeta``: within 5 % of the
        command from ``t_step`` on; :mod:`looplab.plants.fluid_power.spool`).
    spool_tau : float
        Assumed: the spool's first-order lag, 20 ms = ``t_step / 3`` (95.0 % at the step
        time; ``t_step / ln 20`` = 20.03 ms reads it as the 5 % settling time; 0: no lag).
    spool_zeta : float
        Assumed: the second-order spool's damping, 0.7 (a data sheet gives none).
    ps : float
        Table 3: pump (supply) pressure 60 bar, Pa. ``pt``: tank, assumed 0 Pa.
    leak_q : float
        Table 3: leakage < 0.01 l/min at 60 bar, read as the total leakage C_tp = leak_q / ps.
    u_max : float
        Table 3: amplifier set point +-10 V.
    pot_gain : float
        Table 3: potentiometer 0-10 V over 200 mm, 50 V/m.
    beta : float
        Assumed: effective bulk modulus 1.0 GPa (textbook 1-1.5 GPa; hoses lower it).
    mass : float
        Assumed: piston, rod and fittings 1.0 kg. ``load_mass``: an added load, kg (0).
    B : float
        Assumed: viscous friction B_p 200 N s/m.
    dead_zone : float
        Assumed: the dead zone's half width d of Eq. 1, 2.0 V (20 % of the command: the
        chapter's "relative large" dead zone of an overlapped valve).
    line_volume : float
        Assumed: oil in each line and port, 1e-5 m^3 (adds to each chamber).
    kc_opening : float
        Assumed (linear model): the spool opening, a fraction of full, at which K_c of Eq. 2 is
        taken (0.5).
    Fc, Fs, vs, veps : float
        Assumed 0 (the chapter neglects dry friction): Coulomb and static friction, N, the
        Stribeck velocity and the sign's smoothing, m/s. Fluid-power model only.
    ks, cs : float
        Assumed: end stop stiffness 1e7 N/m and damping 1e4 N s/m. Fluid-power model only.
    dp_lin : float
        Assumed: the orifice law's smoothing below 0.1 bar (1e4 Pa). Fluid-power model only.
    y0 : float
        Assumed: starting position 60 mm (3 V); the chambers start balanced at p_B = ps / 2.
    """

    model: str = param("linear", choices=MODELS)
    piston_d: float = param(0.016, "m", gt=0)
    rod_d: float = param(0.010, "m", ge=0)
    stroke: float = param(0.200, "m", gt=0)
    q_nom: float = param(1.5 * LPM, "m^3/s", gt=0)
    dp_nom: float = param(5.0 * BAR, "Pa", gt=0)
    t_step: float = param(0.060, "s", ge=0)
    spool: str = param("first-order", choices=SPOOLS)
    spool_tau: float = param(0.020, "s", ge=0)
    spool_zeta: float = param(0.7, "1", gt=0)
    ps: float = param(60.0 * BAR, "Pa", gt=0)
    pt: float = param(0.0, "Pa", ge=0)
    leak_q: float = param(0.01 * LPM, "m^3/s", ge=0)
    u_max: float = param(10.0, "V", gt=0)
    pot_gain: float = param(50.0, "V/m", gt=0)
    beta: float = param(1.0e9, "Pa", gt=0)
    mass: float = param(1.0, "kg", gt=0)
    load_mass: float = param(0.0, "kg", ge=0)
    B: float = param(200.0, "N s/m", ge=0)
    dead_zone: float = param(2.0, "V", ge=0)
    line_volume: float = param(1e-5, "m^3", gt=0)
    kc_opening: float = param(0.5, "1", gt=0, le=1)
    Fc: float = param(0.0, "N", ge=0)
    Fs: float = param(0.0, "N", ge=0)
    vs: float = param(0.01, "m/s", gt=0)
    veps: float = param(1e-4, "m/s", gt=0)
    ks: float = param(1e7, "N/m", gt=0)
    cs: float = param(1e4, "N s/m", ge=0)
    dp_lin: float = param(1e4, "Pa", ge=0)
    y0: float = param(0.06, "m", ge=0)

    def __post_init__(self):
        validate(self)
        if not self.rod_d < self.piston_d:
            raise ValueError(f"rod_d={self.rod_d!r}: must be < piston_d={self.piston_d!r}")
        if not self.dead_zone < self.u_max:
            raise ValueError(f"dead_zone={self.dead_zone!r}: must be < u_max={self.u_max!r} V")
        if not self.y0 <= self.stroke:
            raise ValueError(f"y0={self.y0!r}: must be <= stroke={self.stroke!r} m")
        if not self.pt < self.ps:
            raise ValueError(f"pt={self.pt!r}: must be < ps={self.ps!r} Pa")

    # -- derived values ------------------------------------------------------------------
    @property
    def area_a(self) -> float:
        return math.pi / 4.0 * self.piston_d**2

    @property
    def area_b(self) -> float:
        return math.pi / 4.0 * (self.piston_d**2 - self.rod_d**2)

    @property
    def lap(self) -> float:
        """The spool's lap, a fraction of its stroke (negative: overlapped)."""
        return -self.dead_zone / self.u_max

    @property
    def cv(self) -> float:
        return edge_coefficient(self.q_nom, self.dp_nom, self.lap)

    @property
    def tau(self) -> float:
        return self.spool_tau

    @property
    def spool_wn(self) -> float:
        """The second-order spool's omega_n, rad/s, from ``t_step`` (0: no lag)."""
        return second_order_wn(self.t_step, self.spool_zeta) if self.t_step > 0 else 0.0

    @property
    def total_mass(self) -> float:
        return self.mass + self.load_mass

    def q_full_open(self) -> float:
        """Flow at full signal, no load: each edge drops (p_S - p_T)/2 (symmetric reading), m^3/s."""
        return self.cv * (1.0 + self.lap) * math.sqrt((self.ps - self.pt) / 2.0)

    def coefficients(self) -> dict:
        """The linear model's coefficients (SI; K_q per volt of u_v) and Eq. 7's."""
        ap = self.area_a
        vt = ap * self.stroke + 2.0 * self.line_volume
        kq = self.q_full_open() / self.u_max
        x0 = self.kc_opening - self.lap  # the spool position whose opening is kc_opening
        _, kc = critical_flow_coefficients(self.cv, x0, self.ps - self.pt, 0.0, self.lap)
        ctp = self.leak_q / (self.ps - self.pt)
        mt = self.total_mass
        k = 4.0 * self.beta / vt
        kce = kc + ctp
        b0 = k * kq
        a0 = k * (self.B / ap * kce + ap)
        a1 = self.B / ap + 4.0 * self.beta * mt / (vt * ap) * kce
        a2 = mt / ap
        return {
            "Kq": kq,
            "Kc": kc,
            "Ctp": ctp,
            "Vt": vt,
            "Ap": ap,
            "Mt": mt,
            "beta": self.beta,
            "Bp": self.B,
            "m": self.u_max / (self.u_max - self.dead_zone),
            "b0": b0,
            "a0": a0,
            "a1": a1,
            "a2": a2,
            "omega_h": math.sqrt(4.0 * self.beta * ap * ap / (vt * mt)),
            "zeta_h": hydraulic_damping(self.beta, mt, ap, vt, kce, self.B),
        }

    def transfer(self):
        """Eq. 6 as a python-control ``TransferFunction`` from u_v (V) to y (m)."""
        import control

        c = self.coefficients()
        return control.tf([c["b0"]], [c["a2"], c["a1"], c["a0"], 0.0])

    def state_space(self):
        """Eqs. 2, 4, 5 (no "+ y") as a python-control ``StateSpace`` from u_v to y; x = [y, v, P_L]."""
        import control

        c = self.coefficients()
        k = 4.0 * c["beta"] / c["Vt"]
        A = [
            [0.0, 1.0, 0.0],
            [0.0, -c["Bp"] / c["Mt"], c["Ap"] / c["Mt"]],
            [0.0, -k * c["Ap"], -k * (c["Kc"] + c["Ctp"])],
        ]
        return control.ss(A, [[0.0], [0.0], [k * c["Kq"]]], [[1.0, 0.0, 0.0]], [[0.0]])


def hydraulic_cylinder_plant(params: HydraulicCylinderParams = HydraulicCylinderParams()) -> SystemPlant:
    """The engine plant of ``params.model``."""
    common: dict[str, Any] = {  # SystemPlant keywords of both models, each of its own type
        "inputs": ("u",),
        "outputs": ("y_pot",),
        "disturbances": ("F_L",),
        "u_min": (-params.u_max,),
        "u_max": (params.u_max,),
        "name": "hydraulic-cylinder",
    }
    units = {"time": "s", "y_pot": "V", "u": "V", "F_L": "N", "v": "m/s"}
    if params.model == "linear":
        c = params.coefficients()
        p = pack(L, params, m=c["m"], kq=c["Kq"], kc=c["Kc"], ctp=c["Ctp"], vt=c["Vt"], ap=c["Ap"], mt=c["Mt"])
        return SystemPlant(
            linear_deriv,
            linear_output,
            p,
            np.array([params.y0, 0.0, 0.0]),
            states=("y_s", "v", "P_L"),
            units={**units, "y_s": "m", "P_L": "Pa"},
            **common,
        )
    second = params.spool == "second-order"
    p = pack(
        N,
        params,
        va0=params.line_volume,
        vb0=params.line_volume,
        ci=params.leak_q / (params.ps - params.pt),
        order=2.0 if second else 1.0,
        spool_wn=params.spool_wn if second else 0.0,
        spool_zeta=params.spool_zeta if second else 0.0,
    )
    pb0 = params.pt + (params.ps - params.pt) / 2.0
    pa0 = pb0 * params.area_b / params.area_a  # balanced: no net force at rest
    x0 = [0.0, params.y0, 0.0, pa0, pb0] + ([0.0] if second else [])
    states = ("x_v", "y_s", "v", "p_A", "p_B") + (("xd_v",) if second else ())
    return SystemPlant(
        fluid_deriv,
        fluid_output,
        p,
        np.array(x0),
        states=states,
        units={**units, "y_s": "m", "p_A": "Pa", "p_B": "Pa", "x_v": "1", "xd_v": "1/s"},
        **common,
    )
