"""The chapter-8 flexible arm as an engine plant: the assumed-modes model of
:mod:`looplab.plants.flexible_arm.beam`, a DC motor's volt-to-torque map and the criterion
of Eq. 15 carried as two states.

States ``[theta, q_1..q_n, theta', q_1'..q_n', z, C]``:

* ``theta`` the hub angle (rad), ``q_i`` the modal coordinates scaled so that ``phi_i(L) = 1``
  (each is its mode's share of the tip deflection, m);
* ``z = e^t`` (``z' = z``) and the criterion ``C = int_0^t delta(L)^2 e^t dt`` (``C' =
  delta^2 z``) of Eq. 15, both frozen once ``z`` reaches ``e^{t_s}`` (so the run may be longer
  than ``t_s`` and ``C`` is the criterion over ``[0, t_s]``, to the inner step). The final
  state of a run is its criterion: a batch of runs needs no traces.

Motor (adopted: the CU Boulder ASEN 2003 rig, sources note (b)): the torque on the hub is
``T = K_g K_m (k_a u - K_g K_m theta') / R_m`` with ``k_a`` an amplifier gain (assumed).
Modal damping ``zeta`` per mode (assumed). A disturbance ``F_tip`` (N) pushes the tip
perpendicular to the link (generalised forces ``F L`` on theta and ``F phi_i(L) = F`` on q_i).

Outputs: ``theta`` (rad), ``delta_tip`` (m, ``sum q_i``) and ``strain`` at the root's surface
(``(h/2) sum phi_i''(0) q_i``, 1), the vibration signals g(t) of Eq. 10 the chapter names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...core.kernel import kernel
from ...core.layout import layout
from ...core.layout import pack as pack_layout  # this module's pack() packs the whole vector
from ...core.params import param, validate
from ...engine.system import SystemPlant
from .beam import MAX_MODES, Modes, assumed_modes

#: the packed parameters' header: the mode count n, the link's length L, e^{t_s} (where the
#: criterion stops), the torque per controller volt, the back EMF's damping and half the link's
#: thickness; then, from P_HEAD on, Minv ((n+1)^2, row-major), the modal stiffness, damping and
#: root curvature (n each)
P = layout("FlexibleArmHead", "n L zs ku kw half_h")
P_HEAD = len(P)

#: where each parameter's value comes from (docs/ch08.md): text, derived, adopted, assumed
TAGS = {
    "modes": "assumed",
    "EI": "adopted",
    "rho": "adopted",
    "L": "assumed",
    "I_h": "adopted",
    "m_t": "text",
    "zeta": "assumed",
    "E": "assumed",
    "rho_material": "assumed",
    "K_g": "adopted",
    "K_m": "adopted",
    "R_m": "adopted",
    "k_a": "assumed",
    "u_max": "assumed",
    "t_s": "text",
    "theta0": "assumed",
}


@kernel
def arm_deriv(x, uc, w, p, dx):
    """The module docstring's model; ``p`` packed by :func:`pack`."""
    n = int(p[P.n])
    nn = n + 1
    mi = P_HEAD
    ks = mi + nn * nn
    cs = ks + n
    ft = w[0]
    torque = p[P.ku] * uc[0] - p[P.kw] * x[nn] + ft * p[P.L]
    for k in range(nn):
        dx[k] = x[nn + k]
        acc = mi + k * nn
        a = p[acc] * torque
        for j in range(n):
            fj = ft - p[ks + j] * x[1 + j] - p[cs + j] * x[nn + 1 + j]
            a += p[acc + 1 + j] * fj
        dx[nn + k] = a
    d = 0.0
    for j in range(n):
        d += x[1 + j]
    z = x[2 * nn]
    if z < p[P.zs]:
        dx[2 * nn] = z
        dx[2 * nn + 1] = d * d * z
    else:
        dx[2 * nn] = 0.0
        dx[2 * nn + 1] = 0.0


@kernel
def arm_output(x, uc, p, y):
    n = int(p[P.n])
    nn = n + 1
    rc = P_HEAD + nn * nn + 2 * n
    d = 0.0
    s = 0.0
    for j in range(n):
        d += x[1 + j]
        s += p[rc + j] * x[1 + j]
    y[0] = x[0]
    y[1] = d
    y[2] = p[P.half_h] * s


@dataclass(frozen=True)
class FlexibleArmParams:
    """The chapter-8 arm. The chapter prints no beam, hub or motor number: each field says
    where its value comes from (``TAGS``; the sources note
    ``shared/notes/book-ch02-03-05-08-10-11-sources.md``, Ch 8):

    * **text**: the chapter (M_t 0.25/0.5 kg, t_s = 10 s);
    * **adopted**: a public set, named;
    * **derived**: computed from the others (properties below);
    * **assumed**: our choice, with its reason.

    Attributes
    ----------
    modes : int
        Assumed: 4 assumed modes (the convergence check of ``looplab reproduce ch08`` shows the
        criterion change from 4 to 8 modes).
    EI, rho : float
        Adopted: 5.41 N m^2 and 0.2332 kg/m (cathy-guo/single-link-manipulator,
        PD_feedforward/get_link_params.m).
    L : float
        Assumed: 1.0 m (the same source leaves L an argument; the sources note recommends an L
        that puts the bare clamped-free beam's f1 at 2-3 Hz: 2.70 Hz at 1 m; with the 0.5 kg
        tip mass 0.86 Hz with the hub held, 6.4 Hz with it free).
    I_h : float
        Adopted: hub inertia 0.005 kg m^2 (the same file).
    m_t : float
        Text: the tip payload M_t, 0.5 kg (Table 1's 0.25 and 0.5 kg; 0.5 kg in Figs. 17-19).
    zeta : float
        Assumed: modal damping ratio 0.005 of each clamped mode (a lightly damped metal link).
    E, rho_material : float
        Assumed: aluminium, 69 GPa and 2700 kg/m^3; with EI and rho they give the rectangular
        section's thickness ``h`` (derived) for the strain output.
    K_g, K_m, R_m : float
        Adopted: gear ratio 48.4, motor constant 0.0107 V s/rad (= N m/A), armature 3.29 ohm
        (CU Boulder ASEN 2003 flexible-arm lab).
    k_a : float
        Assumed: the amplifier's gain from the controller's volts to the motor's, 0.05 V/V,
        so that the chapter's gains (Kp 600, Kd 400 in its volts) move this arm in about two
        seconds with a tip deflection of centimetres and K_vc has a visible effect (with 0.01
        or a 0.5 m link it has almost none: docs/ch08.md).
    u_max : float
        Assumed: the controller's command limit, +-10000 V of the chapter's scale (k_a u at
        most 100 V at the motor): wide, so that the gains of Table 1 are not clipped.
    t_s : float
        Text: the criterion's horizon, "the time for simulation ... 10 seconds", s.
    theta0 : float
        Assumed: the starting hub angle, 0 rad.
    """

    modes: int = param(4, "1", ge=1, le=MAX_MODES)
    EI: float = param(5.41, "N m^2", gt=0)
    rho: float = param(0.2332, "kg/m", gt=0)
    L: float = param(1.0, "m", gt=0)
    I_h: float = param(0.005, "kg m^2", gt=0)
    m_t: float = param(0.5, "kg", ge=0)
    zeta: float = param(0.005, "1", ge=0, lt=1)
    E: float = param(69e9, "Pa", gt=0)
    rho_material: float = param(2700.0, "kg/m^3", gt=0)
    K_g: float = param(48.4, "1", gt=0)
    K_m: float = param(0.0107, "N m/A", gt=0)
    R_m: float = param(3.29, "ohm", gt=0)
    k_a: float = param(0.05, "V/V", gt=0)
    u_max: float = param(1e4, "V", gt=0)
    t_s: float = param(10.0, "s", gt=0, le=700)
    theta0: float = param(0.0, "rad")

    def __post_init__(self):
        validate(self)
        if isinstance(self.modes, bool) or int(self.modes) != self.modes:
            raise ValueError(f"modes={self.modes!r}: must be a whole number from 1 to {MAX_MODES}")

    # -- derived values ------------------------------------------------------------------
    @property
    def thickness(self) -> float:
        """Derived: a rectangle's thickness from EI = E b h^3 / 12 and rho = rho_m b h, m."""
        return math.sqrt(12.0 * self.EI * self.rho_material / (self.E * self.rho))

    @property
    def torque_per_volt(self) -> float:
        """Derived: K_g K_m k_a / R_m, N m per controller volt."""
        return self.K_g * self.K_m * self.k_a / self.R_m

    @property
    def emf_damping(self) -> float:
        """Derived: (K_g K_m)^2 / R_m, N m s/rad (the back EMF through the armature)."""
        return (self.K_g * self.K_m) ** 2 / self.R_m

    def galerkin(self) -> Modes:
        return assumed_modes(int(self.modes), self.EI, self.rho, self.L, self.I_h, self.m_t)


def pack(params: FlexibleArmParams, modes: Modes | None = None) -> np.ndarray:
    m = modes if modes is not None else params.galerkin()
    n = len(m.beta_L)
    nn = n + 1
    kd = np.diag(m.K)[1:]
    md = np.diag(m.M)[1:]
    c = 2.0 * params.zeta * m.omega * md  # modal damping of each clamped mode
    head = pack_layout(
        P,
        params,
        n=float(n),
        zs=math.exp(params.t_s),
        ku=params.torque_per_volt,
        kw=params.emf_damping,
        half_h=params.thickness / 2,
    )
    p = np.concatenate(
        [
            head,
            np.linalg.inv(m.M).ravel(),
            kd,
            c,
            m.root_curvature,
        ]
    )
    assert p.size == P_HEAD + nn * nn + 3 * n
    return p


def state_names(n: int) -> tuple:
    q = tuple(f"q{i + 1}" for i in range(n))
    return ("theta", *q, "omega", *(f"{s}_dot" for s in q), "exp_t", "criterion")


def flexible_arm_plant(params: FlexibleArmParams = FlexibleArmParams()) -> SystemPlant:
    n = int(params.modes)
    x0 = np.zeros(2 * (n + 1) + 2)
    x0[0] = params.theta0
    x0[2 * (n + 1)] = 1.0  # e^0
    units = {"time": "s", "theta": "rad", "omega": "rad/s", "delta_tip": "m", "strain": "1", "u": "V", "F_tip": "N"}
    units.update({f"q{i + 1}": "m" for i in range(n)})
    units.update({f"q{i + 1}_dot": "m/s" for i in range(n)})
    units.update({"exp_t": "1", "criterion": "m^2 s"})
    return SystemPlant(
        arm_deriv,
        arm_output,
        pack(params),
        x0,
        states=state_names(n),
        inputs=("u",),
        outputs=("theta", "delta_tip", "strain"),
        disturbances=("F_tip",),
        u_min=(-params.u_max,),
        u_max=(params.u_max,),
        name="flexible-arm",
        units=units,
    )
