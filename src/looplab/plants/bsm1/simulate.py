"""BSM1 runs on the general engine: the open loop, the steady state, the default control
strategy, and a dynamic influent after a steady state (the COST protocol).

Integrator: the engine's ROS2 (``"rosenbrock"``, L-stable, order 2). Its fixed point is
exactly ``f(x) = 0`` whatever the step (both stages vanish there), so a long run at a large
step converges to the model's steady state; dynamic runs take the step from
:func:`looplab.engine.mimo.step_convergence` (``looplab bsm1 simulate --check-step``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ...controllers.mimo_pi import MimoPI, constant_command, mimo_pi
from ...core.params import param, validate
from ...engine.mimo import simulate_system, step_convergence
from ...engine.references import steps
from ...engine.system import Disturbances, Run, Sensors
from .influent import influent
from .model import INPUTS, NX, OUTPUTS, bsm1_deriv, bsm1_system, pack_params
from .params import ASM1_15C, BSM1_LAYOUT, CONSTANT_INFLUENT, TAKACS_BSM1, ASM1Params, PlantLayout, SettlerParams

CONTROLS = ("default", "open-loop")
#: an equilibrium: max |f_i(x) / max(|x_i|, 1)| below this, 1/d
POLISH_TOL = 1e-6
#: days of closed loop under the constant influent before the Newton solve
SETTLE_DAYS = 0.5
#: steady-state start-up: the first half day at 2e-4 d (bsm2-python's initial state is far
#: from equilibrium: the settler empties), then 1e-3 d to day POLISH_AFTER (method
#: "polish") or STEADY_STEP d to the end (method "engine")
START_STEP, START_DAYS, STEADY_STEP, POLISH_AFTER = 2e-4, 0.5, 0.005, 10.0


@dataclass(frozen=True)
class DefaultControl:
    """The BSM1 default control strategy (Copp 2002; Alex et al. 2008 Sect. 4): PI on
    S_O,5 through K_La5 and PI on S_NO,2 through Q_intr, ``u = K (e + 1/T_i int e)`` with
    back-calculation anti-windup (tracking time ``T_t``).

    Attributes
    ----------
    so5_ref : float
        Set point of S_O in reactor 5, g O2/m3.
    sno2_ref : float
        Set point of S_NO in reactor 2, g N/m3.
    k_o, ti_o, tt_o : float
        Oxygen loop: gain (1/d per g/m3), integral and tracking times (d).
    kla5_max : float
        K_La5 limit, 1/d (lower limit 0).
    k_n, ti_n, tt_n : float
        Nitrate loop: gain (m3/d per g N/m3), integral and tracking times (d).
    q_intr_max : float
        Q_intr limit, m3/d (5 Q_in0; lower limit 0).
    no3_sensor_delay : float
        Nitrate sensor dead time, d (COST 2002's class-B0 sensor: 10 min; 0: ideal).
    no3_sensor_sigma : float
        Nitrate sensor noise standard deviation, g N/m3 (COST 2002: 0.1; 0: ideal).
    """

    so5_ref: float = param(2.0, "g O2/m3", ge=0)
    sno2_ref: float = param(1.0, "g N/m3", ge=0)
    k_o: float = param(500.0, "1/d per g/m3")
    ti_o: float = param(0.001, "d", gt=0)
    tt_o: float = param(0.0002, "d", gt=0)
    kla5_max: float = param(360.0, "1/d", gt=0)
    k_n: float = param(15000.0, "m3/d per g N/m3")
    ti_n: float = param(0.05, "d", gt=0)
    tt_n: float = param(0.03, "d", gt=0)
    q_intr_max: float = param(92230.0, "m3/d", gt=0)
    no3_sensor_delay: float = param(0.0, "d", ge=0)
    no3_sensor_sigma: float = param(0.0, "g N/m3", ge=0)
    source: str = "Copp 2002 (COST benchmark) default PI loops; Alex et al. 2008 Sect. 4"

    def __post_init__(self):
        validate(self)

    def gains(self, layout: PlantLayout = BSM1_LAYOUT) -> MimoPI:
        """The two loops as one :class:`MimoPI` on the BSM1 inputs and outputs (the other
        inputs held at their open-loop values)."""
        nu, ny = len(INPUTS), len(OUTPUTS)
        kp = np.zeros((nu, ny))
        ki = np.zeros((nu, ny))
        o5, n2 = OUTPUTS.index("r5.S_O"), OUTPUTS.index("r2.S_NO")
        kp[4, o5], ki[4, o5] = self.k_o, self.k_o / self.ti_o
        kp[5, n2], ki[5, n2] = self.k_n, self.k_n / self.ti_n
        u0 = np.array([*layout.kla, layout.q_intr, layout.q_r, layout.q_w])
        u0[4] = u0[5] = 0.0  # the integrals carry the operating point
        lo = np.full(nu, -np.inf)
        hi = np.full(nu, np.inf)
        lo[4] = lo[5] = 0.0
        hi[4], hi[5] = self.kla5_max, self.q_intr_max
        tt = np.full(nu, np.inf)
        tt[4], tt[5] = self.tt_o, self.tt_n
        return MimoPI(kp, ki, u0, lo, hi, tt)

    def reference(self) -> dict:
        return {"r5.S_O": self.so5_ref, "r2.S_NO": self.sno2_ref}


def open_loop_commands(layout: PlantLayout = BSM1_LAYOUT) -> np.ndarray:
    return np.array([*layout.kla, layout.q_intr, layout.q_r, layout.q_w], dtype=float)


def _dist(kind: str, path: str | None, start_constant: float = 0.0) -> Disturbances:
    sig, dt = influent(kind, path)
    return Disturbances(signal=sig, signal_dt=dt)


def run_open_loop(
    x0,
    days: float,
    Ts: float,
    influent_kind: str = "constant",
    path: str | None = None,
    commands=None,
    decimate: int = 1,
    backend: str = "numba",
    asm1: ASM1Params = ASM1_15C,
    layout: PlantLayout = BSM1_LAYOUT,
    settler: SettlerParams = TAKACS_BSM1,
    jacobian_every: int = 1,
):
    """The open loop (constant commands) from ``x0`` over ``days`` at step ``Ts`` (d); the
    run records ``t = days`` too (its last row is the state at the end). ``jacobian_every``:
    ROS2 steps on one Jacobian (:class:`~looplab.engine.system.Run`)."""
    plant = bsm1_system(asm1, layout, settler, x0=x0)
    u = open_loop_commands(layout) if commands is None else np.asarray(commands, dtype=float)
    if (u < 0).any():
        j = int(np.argmin(u))
        raise ValueError(f"{INPUTS[j]}={float(u[j])!r}: must be >= 0 (a flow or K_La)")
    ctrl = constant_command(u, len(OUTPUTS), Ts)
    n = int(round(days / Ts))
    run = Run(
        duration=(n + 1) * Ts, substeps=1, integrator="rosenbrock", decimate=decimate, jacobian_every=jacobian_every
    )
    return simulate_system(
        plant,
        ctrl,
        steps(OUTPUTS, {}),
        run,
        dist=_dist(influent_kind, path),
        backend=backend,
        meta={"influent": influent_kind},
    )


def residual(x, commands=None, w=None, layout: PlantLayout = BSM1_LAYOUT) -> np.ndarray:
    """``f(x)`` of the open loop at ``commands`` and the influent row ``w`` (default constant)."""
    # the packed parameters alone: a SystemPlant per call (its Jacobian pattern included) cost
    # the Newton polish 1.3 s of its 2 s
    p = pack_params(ASM1_15C, layout, TAKACS_BSM1)
    u = open_loop_commands(layout) if commands is None else np.asarray(commands, dtype=float)
    if w is None:
        w = CONSTANT_INFLUENT.row()
    dx = np.zeros(NX)
    bsm1_deriv(np.array(x, dtype=float), u, np.asarray(w, dtype=float), p, dx)
    return dx


def polish(x_guess, commands=None, w=None, layout: PlantLayout = BSM1_LAYOUT, xtol: float = 1e-12) -> np.ndarray:
    """The equilibrium ``f(x) = 0`` nearest ``x_guess``: ``scipy.optimize.root`` (MINPACK's
    hybrid Powell method) on the scaled state. Raises RuntimeError unless the scaled
    residual ends below ``POLISH_TOL``."""
    from scipy.optimize import root

    x_guess = np.asarray(x_guess, dtype=float)
    sc = np.maximum(np.abs(x_guess), 1.0)
    sol = root(
        lambda z: residual(z * sc, commands, w, layout) / sc, x_guess / sc, method="hybr", options={"xtol": xtol}
    )
    # MINPACK reports "no progress" when it starts at the solution: judge by the residual
    worst = float(np.max(np.abs(sol.fun)))
    if not (sol.success or worst < POLISH_TOL):
        raise RuntimeError(
            f"steady state: the Newton polish did not converge (max |f/x| = {worst:.2e} 1/d; {sol.message})"
        )
    return sol.x * sc


def steady_state(
    days: float = 200.0,
    x0=None,
    commands=None,
    backend: str = "numba",
    layout: PlantLayout = BSM1_LAYOUT,
    method: str = "polish",
) -> dict:
    """The open loop's steady state under the constant influent, from bsm2-python's
    initial state (the same start as its 200-day run).

    ``method="engine"``: ``days`` on the engine (ROS2): ``START_DAYS`` at ``START_STEP``,
    to day ``POLISH_AFTER`` at ``5 START_STEP``, the rest at ``STEADY_STEP``. ``method="polish"`` (default): the
    engine's first ``POLISH_AFTER`` days, then :func:`polish` to the equilibrium, which is
    the state a long run tends to (bsm2-python's 200-day state changes by 6e-10 g/m3 over
    its last day); ``days`` is then only reported. Why not the whole run on the engine at a
    large step: its fixed-step ROS2 diverges on the Takacs settler while the sludge
    blanket moves (measured: 0.02 d steps from day 30), and 200 days at a step it survives
    (0.005 d) take minutes.

    Returns ``x``, ``residual`` (max |f(x)|), ``method`` and ``engine_days``.
    """
    if method not in ("polish", "engine"):
        raise ValueError(f"method={method!r}: allowed polish, engine")
    if not (isinstance(days, (int, float)) and days >= POLISH_AFTER):
        raise ValueError(f"days={days!r}: need at least {POLISH_AFTER:g} days")
    stages = [(START_STEP, START_DAYS), (5 * START_STEP, POLISH_AFTER - START_DAYS)]
    if method == "engine" and days > POLISH_AFTER:
        stages.append((STEADY_STEP, days - POLISH_AFTER))
    x, t = x0, 0.0
    for h, d in stages:
        r = run_open_loop(x, d, h, commands=commands, decimate=int(round(d / h)), backend=backend, layout=layout)
        if r.status != "ok":
            raise RuntimeError(f"BSM1 open loop {r.status} at t = {t + r.metrics['t_stop']:g} d (step {h:g} d)")
        x, t = r.states[:, -1], t + d
    if method == "polish":
        x = polish(x, commands, layout=layout)
    return {
        "x": x,
        "days": float(days),
        "engine_days": t,
        "method": method,
        "residual": float(np.max(np.abs(residual(x, commands, layout=layout)))),
    }


def closed_loop_steady_state(
    x_open,
    control: DefaultControl = DefaultControl(),
    layout: PlantLayout = BSM1_LAYOUT,
    Ts: float = 1.0 / 2880.0,
    backend: str = "numba",
    settle_days: float = SETTLE_DAYS,
):
    """The steady state of the default strategy under the constant influent:
    ``scipy.optimize.root`` on the state and the two commands together
    (``f(x, u) = 0``, S_O,5 and S_NO,2 at their set points), started from
    ``settle_days`` of the closed loop on the engine (from the open loop it does not
    converge: the jump in K_La5 and Q_intr is too large). Returns ``(x, kla5, q_intr)``."""
    from scipy.optimize import root

    u = open_loop_commands(layout)
    io5, in2 = 4 * 13 + 7, 1 * 13 + 8
    # first the loop itself under the constant influent for SETTLE_DAYS (the benchmark's
    # closed-loop stabilisation, shortened): the equilibrium is then near
    r = run_default_control(x_open, u[4], u[5], "constant", settle_days, Ts, control, backend=backend, layout=layout)
    if r.status != "ok":
        raise RuntimeError(f"closed-loop settling run {r.status} at t = {r.metrics['t_stop']:g} d")
    x_set = r.states[:, -1]
    u[4], u[5] = r.signals["KLa5"][-1], r.signals["Q_intr"][-1]
    w = influent("constant")[0][0]
    p = bsm1_system(layout=layout).params
    scale = np.maximum(np.abs(x_set), 1.0)

    def fun(z):
        x = z[:NX] * scale
        uu = u.copy()
        uu[4], uu[5] = z[NX] * 100.0, z[NX + 1] * 1e4
        dx = np.zeros(NX)
        bsm1_deriv(x.copy(), uu, w, p, dx)
        return np.concatenate([dx / scale, [x[io5] - control.so5_ref, x[in2] - control.sno2_ref]])

    sol = root(fun, np.concatenate([x_set / scale, [u[4] / 100.0, u[5] / 1e4]]), method="hybr", options={"xtol": 1e-12})
    if not (sol.success or float(np.max(np.abs(sol.fun))) < POLISH_TOL):
        raise RuntimeError(f"closed-loop steady state: {sol.message}")
    kla5, q_intr = float(sol.x[NX] * 100.0), float(sol.x[NX + 1] * 1e4)
    x = sol.x[:NX] * scale
    if not (0.0 <= kla5 <= control.kla5_max and 0.0 <= q_intr <= control.q_intr_max):
        raise RuntimeError(f"closed-loop steady state: K_La5 = {kla5:g}, Q_intr = {q_intr:g} outside the limits")
    return x, kla5, q_intr


def run_default_control(
    x0,
    kla5_0: float,
    q_intr_0: float,
    influent_kind: str = "dry",
    days: float = 14.0,
    Ts: float = 1.0 / 2880.0,
    control: DefaultControl = DefaultControl(),
    path: str | None = None,
    backend: str = "numba",
    seed: int = 0,
    check_step: bool = False,
    layout: PlantLayout = BSM1_LAYOUT,
    substeps: int = 1,
    jacobian_every: int = 1,
):
    """The default strategy from the state ``x0`` with the commands (``kla5_0``, ``q_intr_0``)
    in its integrals (a steady state), over ``days`` of ``influent_kind`` at controller
    period ``Ts`` d (``substeps`` ROS2 steps per period, ``jacobian_every`` of them on one
    Jacobian). Returns the run, or with ``check_step`` the step-convergence verdict too."""
    delay = [0.0] * len(OUTPUTS)
    delay[OUTPUTS.index("r2.S_NO")] = control.no3_sensor_delay
    plant = bsm1_system(layout=layout, x0=x0, output_delay=delay)
    g = control.gains(layout)
    integral0 = np.zeros(len(INPUTS))
    integral0[4], integral0[5] = kla5_0, q_intr_0
    ctrl = mimo_pi(g, Ts, OUTPUTS, INPUTS, integral0=integral0, name="bsm1-default")
    ref = steps(OUTPUTS, control.reference())
    sigma = [0.0] * len(OUTPUTS)
    sigma[OUTPUTS.index("r2.S_NO")] = control.no3_sensor_sigma
    run = Run(duration=days, substeps=substeps, integrator="rosenbrock", jacobian_every=jacobian_every)
    dist = _dist(influent_kind, path)
    sensors = Sensors(sigma=sigma)
    res = simulate_system(
        plant, ctrl, ref, run, sensors, dist, seed=seed, backend=backend, meta={"influent": influent_kind}
    )
    if check_step:
        chk = step_convergence(
            plant, ctrl, ref, replace(run, duration=min(days, 1.0)), sensors, dist, seed=seed, backend=backend, tol=1e-3
        )
        return res, chk
    return res


def end_of_run(result) -> tuple[np.ndarray, float, float]:
    """Where a :func:`run_default_control` run ended, to start the next one there: the plant
    state at its ``final_time`` and the two PI integrals (K_La5, Q_intr) after its last
    step (the engine's ``final_state`` / ``final_controller_state``)."""
    names = result.state_names
    if len(result.final_state) != NX or len(result.final_controller_state) != len(INPUTS):
        raise ValueError("end_of_run: the run carries no final plant and controller state")
    x = np.array([result.final_state[n] for n in names], dtype=float)
    s = np.asarray(result.final_controller_state, dtype=float)
    return x, float(s[4]), float(s[5])
