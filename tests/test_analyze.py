"""Linearisation and margins (issue 16) against independent truths: python-control's
stability_margins, c2d and transfer functions, the exact phase of a dead time (no Padé),
the analytic sampled response of a fractionally delayed lag, and the engine's own run."""

from __future__ import annotations

import json
import math

import control
import numpy as np
import pytest

from looplab.analysis.frequency import margins_of
from looplab.analysis.linearize import LinearPlant, linearize_plant, operating_point
from looplab.cli.main import main


def _cont(sys):
    return lambda w: np.asarray(sys(1j * np.asarray(w))).reshape(-1)


def test_margins_of_equal_python_control_on_an_lti_loop():
    L = control.tf([2.0], [1, 3, 3, 1]) * control.tf([1, 0.5], [1, 0])  # PI on a triple lag
    gm, pm, _, wpc, wgc, _ = control.stability_margins(L)
    m = margins_of(_cont(L), np.logspace(-3, 2, 4000))
    assert m["gain_margin"] == pytest.approx(gm, rel=1e-9)
    assert m["phase_margin"] == pytest.approx(pm, rel=1e-9)
    assert m["w_gain_crossover"] == pytest.approx(wgc, rel=1e-9)
    assert m["w_phase_crossover"] == pytest.approx(wpc, rel=1e-9)


def test_dead_time_margins_use_the_exact_phase_not_pade():
    L0 = control.tf([0.8], [2.0, 1.0]) * control.tf([1, 0.4], [1, 0])
    theta = 0.7
    _, pm0, _, _, wgc0, _ = control.stability_margins(L0)
    f = lambda w: _cont(L0)(w) * np.exp(-1j * np.asarray(w) * theta)  # noqa: E731
    m = margins_of(f, np.logspace(-3, 2, 6000))
    # a dead time keeps |L|: the same crossover, the phase lower by w theta exactly
    assert m["w_gain_crossover"] == pytest.approx(wgc0, rel=1e-9)
    assert m["phase_margin"] == pytest.approx(pm0 - math.degrees(wgc0 * theta), rel=1e-9)
    assert m["delay_margin"] == pytest.approx(math.radians(m["phase_margin"]) / wgc0, rel=1e-12)
    # the phase crossover solves w theta + angle L0(jw) = 180 deg; check the gain margin there
    wpc = m["w_phase_crossover"]
    assert np.angle(f(np.array([wpc]))[0]) == pytest.approx(math.pi, abs=1e-9) or np.angle(
        f(np.array([wpc]))[0]
    ) == pytest.approx(-math.pi, abs=1e-9)
    assert m["gain_margin"] == pytest.approx(1 / abs(_cont(L0)(np.array([wpc]))[0]), rel=1e-12)
    # Padé is close but not the same: the exact figure is the reference
    num, den = control.pade(theta, 6)
    _gm_p, pm_p, *_ = control.stability_margins(L0 * control.tf(num, den))
    assert pm_p == pytest.approx(m["phase_margin"], abs=0.05)


def test_wood_berry_linearised_is_its_transfer_matrix_with_exact_dead_times():
    from looplab import registry as R

    pm = R.plant("wood-berry")
    lin = linearize_plant(pm.system(pm.Params()), at={"xD": 0.0, "xB": 0.0})
    w = np.array([0.01, 0.1, 0.5, 2.0])
    G = lin.frequency_response(w)
    k = [[12.8, -18.9], [6.6, -19.4]]
    T = [[16.7, 21.0], [10.9, 14.4]]
    th = [[1.0, 3.0], [7.0, 3.0]]
    for i in range(2):
        for j in range(2):
            want = k[i][j] * np.exp(-1j * w * th[i][j]) / (T[i][j] * 1j * w + 1)
            np.testing.assert_allclose(G[:, i, j], want, rtol=1e-6)


def test_discretize_equals_c2d_and_the_exact_sampled_response_of_a_fractional_delay():
    tau, Ts = 2.0, 0.5
    base = dict(
        A=np.array([[-1 / tau]]),
        B=np.array([[1 / tau]]),
        C=np.array([[1.0]]),
        D=np.zeros((1, 1)),
        src=(0,),
        output_delay=(0.0,),
        x0=np.zeros(1),
        u0=np.zeros(1),
        y0=np.zeros(1),
        inputs=("u",),
        outputs=("y",),
        states=("x",),
    )
    lp = LinearPlant(delay=(0.0,), **base)
    ref = control.c2d(control.ss(lp.A, lp.B, lp.C, lp.D), Ts, "zoh")
    z = np.exp(1j * np.array([0.1, 1.0, 3.0]) * Ts)
    np.testing.assert_allclose(np.ravel(lp.discretize(Ts)(z)), np.ravel(ref(z)), rtol=1e-10)
    for d in (1.0, 0.8, 1.3):  # whole and fractional dead times
        sys = LinearPlant(delay=(d,), **base).discretize(Ts)
        k = np.arange(20)
        _t, y = control.step_response(sys, T=k * Ts)
        exact = np.where(k * Ts > d, 1 - np.exp(-(k * Ts - d) / tau), 0.0)
        np.testing.assert_allclose(np.ravel(y), exact, atol=1e-12)


def test_birotor_operating_point_is_an_equilibrium_on_the_static_curve():
    from looplab import registry as R
    from looplab.plants.birotor.model import TABLE2

    pm = R.plant("birotor")
    plant = pm.system(TABLE2)
    x, u = operating_point(plant, {"alpha": 10.0})
    dx = np.zeros(plant.nx)
    plant.deriv(x, np.array([u[0]]), np.zeros(1), plant.params, dx)
    assert np.max(np.abs(dx)) < 1e-8 and x[0] == pytest.approx(10.0, abs=1e-9)
    c = TABLE2.static_coeffs
    assert u[0] == pytest.approx(sum(ci * 10.0**i for i, ci in enumerate(c)), rel=1e-6)
    with pytest.raises(ValueError, match="--at beta"):
        operating_point(plant, {"beta": 1.0})


@pytest.mark.parametrize("plant, ctrl", [("birotor", "ctc"), ("wood-berry", "pi")])
def test_analyze_prints_margins(cli, plant, ctrl):
    rc, out, err = cli("analyze", plant, "--controller", ctrl, "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["closed_loop_stable"] is True
    for m in d["margins"]:
        assert m["gain_margin"] > 1 and m["phase_margin"] > 0 and m["delay_margin"] > 0
        if "python_control" in m:  # SISO: the same loop in python-control gives the same figures
            for k in ("gain_margin", "phase_margin", "w_gain_crossover", "w_phase_crossover"):
                assert m[k] == pytest.approx(m["python_control"][k], rel=1e-6), k
    assert len(d["margins"]) == (1 if plant == "birotor" else 2)
    assert d["sensitivity"]["Ms"] > 1


def test_wood_berry_sampled_plant_is_its_exact_step_response():
    """The linearised, ZOH-sampled Wood-Berry column: its step responses at the samples are
    the analytic ones of the lags with their dead times."""
    from looplab import registry as R

    pm = R.plant("wood-berry")
    plant = pm.system(pm.Params())
    lin = linearize_plant(plant, at={"xD": 0.0, "xB": 0.0})
    P = lin.discretize(1.0)
    _t, y = control.step_response(P, T=np.arange(40.0))
    # y[i, j, k]: output i for a unit step on input j; compare with the analytic sampled step
    k = np.arange(40.0)
    for i, (kk, T, th) in enumerate(((12.8, 16.7, 1.0), (6.6, 10.9, 7.0))):
        exact = np.where(k > th, kk * (1 - np.exp(-(k - th) / T)), 0.0)
        np.testing.assert_allclose(y[i, 0], exact, atol=1e-9)


def test_linearize_from_python_gives_python_control_objects():
    from looplab.analysis.frequency import analyze_loop
    from looplab.analysis.linearize import linearize
    from looplab.plants.birotor.model import TABLE2

    lin = linearize("birotor", at={"alpha": 10.0})
    assert isinstance(lin.ss, control.StateSpace)
    # at rest the angle follows the static curve u = F(alpha): the DC gain is 1 / F'(alpha)
    c = TABLE2.static_coeffs
    slope = sum(i * ci * 10.0 ** (i - 1) for i, ci in enumerate(c) if i)
    g0 = lin.frequency_response([1e-7])[0, 0, 0]
    assert g0.real == pytest.approx(1 / slope, rel=1e-5) and abs(g0.imag) < 1e-4 * abs(g0.real)
    # the dead time stays an exact factor of the response
    w = np.array([3.0])
    G = lin.frd(w).frdata[0, 0, 0]
    assert pytest.approx(lin.ss(1j * 3.0) * np.exp(-3j * TABLE2.tau), rel=1e-12) == G
    loop, _info = analyze_loop("wood-berry", "pi")
    S = loop.frd("S", w=[0.1]).frdata[:, :, 0]
    L = loop.frd("L_out", w=[0.1]).frdata[:, :, 0]
    np.testing.assert_allclose(S, np.linalg.inv(np.eye(2) + L), rtol=1e-12)


def test_the_linearised_loop_is_the_engines_loop():
    """Wood-Berry under the multi-loop PI is linear: the linearised sampled loop (plant exactly
    sampled with its dead times, controller from its kernel) run on the reference step gives
    the engine's recorded outputs at every period."""
    from looplab import registry as R
    from looplab.analysis.linearize import linearize_controller
    from looplab.engine.mimo import simulate_system

    pm = R.plant("wood-berry")
    cm = R.get_controller("pi", pm)
    p, c, s = R.split_settings({"duration": 60.0}, pm, cm, pm.scenario())
    plant = pm.system(p)
    lin = linearize_plant(plant, at={"xD": 0.0, "xB": 0.0})
    ctrl = cm.build(c, plant, s.Ts)
    K = linearize_controller(ctrl, lin.y0, nu=2, with_reference=True)  # inputs [y; r]
    P = lin.discretize(s.Ts)
    G = P * K  # inputs [y; r] -> y
    H = control.ss([], [], [], np.vstack([np.eye(2), np.zeros((2, 2))]), s.Ts)  # y fed back into the y inputs
    cl = control.feedback(G, H, sign=+1)
    k = np.arange(60)
    r = np.vstack([np.zeros((2, 60)), np.ones((1, 60)), np.zeros((1, 60))])  # xD set point 1
    _, y_lin = control.forced_response(cl, T=k * s.Ts, U=r)
    res = simulate_system(*pm.records(p, cm, c, s), backend="python")
    np.testing.assert_allclose(y_lin[0], res["xD"][:60], atol=1e-9)
    np.testing.assert_allclose(y_lin[1], res["xB"][:60], atol=1e-9)


def test_mimo_loop_at_a_time_equals_python_control_with_the_other_loop_closed():
    """Wood-Berry, loop broken at one input with the other loop closed: the response equals
    python-control's feedback interconnection, and the margins its frd-method margins.
    (Its default polynomial method is not reliable on this 16-state loop: it warns, and
    reports crossings where |L| = 0.58 or the phase is -141 deg; hence the frd method.)"""
    import warnings

    from looplab.analysis.frequency import analyze_loop

    loop, _ = analyze_loop("wood-berry", "pi")
    mine = loop.margins()
    w = loop.grid(20000)
    for i in range(2):
        close = np.zeros((2, 2))
        close[1 - i, 1 - i] = 1.0  # the other loop closed (negative feedback of L = -K P)
        cl = control.feedback(loop.L, control.ss([], [], [], close, loop.Ts), sign=-1)[i, i]
        ours = loop.loop_at_a_time(i)(w[::400])
        theirs = np.ravel(cl(np.exp(1j * w[::400] * loop.Ts)))
        np.testing.assert_allclose(ours, theirs, rtol=1e-9)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            gm, pm, _, wpc, wgc, _ = control.stability_margins(control.frd(cl, w), method="frd")
        assert mine[i]["gain_margin"] == pytest.approx(gm, rel=1e-4)
        assert mine[i]["phase_margin"] == pytest.approx(pm, rel=1e-4)
        assert mine[i]["w_gain_crossover"] == pytest.approx(wgc, rel=1e-4)
        assert mine[i]["w_phase_crossover"] == pytest.approx(wpc, rel=1e-4)


def test_a_registered_plant_linearises_itself_as_the_analysis_function_does():
    from looplab import registry as R
    from looplab.analysis.linearize import linearize

    a = R.plant("birotor").linearize(at={"alpha": 10.0})
    b = linearize("birotor", at={"alpha": 10.0})
    assert np.array_equal(a.A, b.A) and np.array_equal(a.B, b.B) and np.array_equal(a.u0, b.u0)
    w = R.plant("wood-berry").linearize(k11=12.8 * 1.1).frd([0.0]).frdata[0, 0, 0].real  # the gain, changed by name
    assert abs(w - 12.8 * 1.1) < 1e-6


def _outflow_tank(x, u, w, area=2.0):
    # dh/dt = (inflow w - valve u * sqrt(h)) / area: at a level h > 0 the valve alone holds
    # no equilibrium without the inflow (u sqrt(h) = 0 forces u = 0, a tank that does not drain)
    return ((w[0] - u[0] * math.sqrt(max(x[0], 0.0))) / area,)


def _tank_plant():
    from looplab.plants.function import from_function

    return from_function(
        _outflow_tank, states=("h",), inputs=("valve",), outputs=("h",), disturbances=("inflow",), x0=(1.0,)
    )


def test_disturbance_operating_values_give_the_known_equilibrium():
    plant = _tank_plant()
    area, h, q = 2.0, 4.0, 3.0
    # known equilibrium: u = q / sqrt(h); A = -u / (2 sqrt(h) area), B = -sqrt(h) / area
    x0, u0 = operating_point(plant, at={"h": h}, w0={"inflow": q})
    assert x0[0] == pytest.approx(h, rel=1e-10) and u0[0] == pytest.approx(q / math.sqrt(h), rel=1e-10)
    lin = linearize_plant(plant, at={"h": h}, w0={"inflow": q})
    assert lin.A[0, 0] == pytest.approx(-(q / math.sqrt(h)) / (2 * math.sqrt(h) * area), rel=1e-6)
    assert lin.B[0, 0] == pytest.approx(-math.sqrt(h) / area, rel=1e-6)
    assert list(lin.w0) == [q]
    # DC gain of the linearised plant = dh/du along the equilibrium curve h = (q/u)^2
    assert control.dcgain(lin.ss) == pytest.approx(-2 * q**2 / u0[0] ** 3, rel=1e-6)
    # the same by position, and from the analysis layer
    from looplab.analysis.linearize import linearize

    by_pos = linearize(plant, at={"h": h}, w0=[q])
    np.testing.assert_array_equal(by_pos.A, lin.A)
    # default: zeros as before, the valve shut (a level with no flow)
    _, u_zero = operating_point(plant, at={"h": h})
    assert u_zero[0] == pytest.approx(0.0, abs=1e-8)
    assert linearize_plant(plant, at={"h": h}).w0 is None


def test_plant_model_linearize_takes_w0():
    from dataclasses import dataclass

    from looplab.plants.function import from_function
    from looplab.registry import PlantModel

    @dataclass(frozen=True)
    class TankParams:
        area: float = 2.0  # m^2

    class Tank(PlantModel):
        name = "tank-test"
        Params = TankParams

        def system(self, params):
            return from_function(
                _outflow_tank, ("h",), ("valve",), ("h",), disturbances=("inflow",), x0=(1.0,), area=params.area
            )

    lin = Tank().linearize(at={"h": 9.0}, w0={"inflow": 6.0}, area=4.0)
    assert lin.u0[0] == pytest.approx(2.0, rel=1e-10)
    assert lin.A[0, 0] == pytest.approx(-2.0 / (2 * 3.0 * 4.0), rel=1e-6)


@pytest.mark.parametrize(
    "w0, match",
    [
        ({"rain": 1.0}, "w0 'rain': not a disturbance input of .*disturbances: inflow"),
        ([1.0, 2.0], r"w0: 2 value\(s\) for the 1 disturbance input\(s\)"),
        ({"inflow": float("nan")}, "must be finite"),
    ],
)
def test_bad_w0_is_one_line_naming_it(w0, match):
    with pytest.raises(ValueError, match=match):
        linearize_plant(_tank_plant(), at={"h": 4.0}, w0=w0)


def test_analyze_birotor_pid_ff_at_its_own_period(cli):
    rc, out, err = cli("analyze", "birotor", "--controller", "pid-ff", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert d["Ts"] == 0.008  # Table 3's PID period, as the engine runs it (the scenario's is 16 ms)
    assert d["closed_loop_stable"] is True
    (m,) = d["margins"]
    for k in ("gain_margin", "phase_margin", "w_gain_crossover", "w_phase_crossover"):
        assert m[k] == pytest.approx(m["python_control"][k], rel=1e-6), k
    assert m["gain_margin"] > 1 and m["phase_margin"] > 0


def _smc_controller():
    from looplab import registry as R
    from looplab.analysis.frequency import _controller

    pm = R.plant("birotor")
    cm = R.get_controller("smc", pm)
    p, c, s = R.split_settings({}, pm, cm, pm.scenario())
    return _controller(pm, cm, c, s, pm.system(p))


def test_smc_linearised_is_eq13_linearised_by_hand():
    """Eq. 13 around rest (e = -dy, v = (1 - 1/z) dy / Ts, tanh'(0) = 1): K(z) by hand
    against the finite-difference linearisation of the controller's own step."""
    from looplab.analysis.linearize import linearize_controller
    from looplab.plants.birotor import smc
    from looplab.plants.birotor.model import static_curve

    ctrl = _smc_controller()
    p = ctrl.params
    y0 = 10.0
    K = linearize_controller(ctrl, [y0], nu=1)
    lam, k, w, Ts = p[smc.M.lam], p[smc.M.k], p[smc.M.w], p[smc.M.Ts]
    h = 1e-5
    dff = (static_curve(y0 + h, *p[smc.M.c0 : smc.M.c4 + 1]) - static_curve(y0 - h, *p[smc.M.c0 : smc.M.c4 + 1])) / (
        2 * h
    )
    for om in (0.3, 2.0, 9.0, 30.0):
        z = np.exp(1j * om * Ts)
        v = (1 - 1 / z) / Ts
        e, ed = -1.0, -v
        eint = e * Ts / (1 - 1 / z)
        sm = ed + 2 * lam * e + lam**2 * eint
        acc = 2 * lam * ed + lam**2 * e + (k / w) * sm
        hand = p[smc.M.gain] * (p[smc.M.theta] * acc * smc.DEG + p[smc.M.d] * v) + dff
        ours = complex(np.asarray(K(z)).reshape(-1)[0])
        assert ours == pytest.approx(hand, rel=1e-5), om


def test_smc_linearised_instability_is_the_simulated_limit_cycle():
    """The default SMC (k = 60, w = 6) linearised at rest is unstable, its crossovers near
    15 rad/s; the noise-free nonlinear run holds a bounded oscillation (the tanh saturates)
    at that frequency at a constant set point."""
    from looplab.analysis.frequency import analyze_loop
    from looplab.plants.birotor.beyond import SMC, simulate_with
    from looplab.plants.birotor.setup import BirotorScenario

    loop, _ = analyze_loop("birotor", "smc", {"alpha": 0.0})
    assert loop.stable() is False
    (m,) = loop.margins()
    lo, hi = sorted((m["w_phase_crossover"], m["w_gain_crossover"]))
    r = simulate_with(BirotorScenario(lam=2.25, sigma=0.0, duration=40.0), SMC(), seed=0, backend="python")
    t, err = r.time, r.signals["alpha"] - r.signals["alpha_ref"]
    sel = (t > 12.0) & (t < 15.0)  # a constant set point of the schedule
    assert np.ptp(r.signals["alpha_ref"][sel]) < 1e-9
    e = err[sel] - err[sel].mean()
    assert 0.1 < np.ptp(e) < 2.0  # deg: a small sustained oscillation, not a divergence
    f = np.abs(np.fft.rfft(e * np.hanning(e.size)))
    wpk = np.fft.rfftfreq(e.size, t[1] - t[0])[np.argmax(f)] * 2 * np.pi
    assert 0.9 * lo < wpk < 1.1 * hi


def test_ctc_rfpt_refused_with_the_reason(cli):
    rc, _out, err = cli("analyze", "birotor", "--controller", "ctc-rfpt")
    assert rc == 2
    line = [ln for ln in err.splitlines() if ln.strip()]
    assert len(line) == 1 and "Traceback" not in err
    assert "ring buffer" in line[0] and "--controller ctc" in line[0] and "birotor simulate" in line[0]


def test_bsm1_linearised_at_its_equilibrium_with_the_influent():
    """BSM1's open-loop equilibrium (looplab's, Newton from bsm2-python's state) holds only
    with the influent as its disturbance inputs: w0 puts it there; the linear model is stable."""
    from looplab import registry as R
    from looplab.engine.linearize import _f, disturbance_values
    from looplab.plants.bsm1.benchmark import open_loop_steady_state
    from looplab.plants.bsm1.params import CONSTANT_INFLUENT
    from looplab.plants.bsm1.simulate import open_loop_commands

    pm = R.plant("bsm1")
    plant = pm.system(pm.Params())
    w0 = dict(zip(plant.disturbances, CONSTANT_INFLUENT.row()))
    xe, u = open_loop_steady_state(), open_loop_commands()
    uc = np.array([u[j] for j, _ in plant.channels])
    scale = np.maximum(np.abs(xe), 1.0)
    assert np.max(np.abs(_f(plant, xe, uc, disturbance_values(plant, w0))) / scale) < 1e-6
    assert np.max(np.abs(_f(plant, xe, uc)) / scale) > 1.0  # no influent: far from rest
    lin = pm.linearize(x0=xe, u0=u, w0=w0)
    assert np.max(np.linalg.eigvals(lin.A).real) < 0
    assert dict(zip(lin.outputs, lin.y0))["r5.S_O"] == pytest.approx(xe[plant.states.index("r5.S_O")])


def test_analyze_takes_the_disturbance_operating_value_from_the_command_line(capsys):
    """``--w0 inflow=3`` at a level of 4: the valve's equilibrium is q / sqrt(h) = 1.5 and
    the plant's pole -u / (2 sqrt(h) area) (the same known equilibrium as above)."""
    from dataclasses import dataclass

    from looplab import registry as R
    from looplab.plants.function import from_function

    @dataclass(frozen=True)
    class TankParams:
        area: float = 2.0  # m^2

    @R.register_plant
    class Tank(R.PlantModel):
        name = "tank-w0-test"
        summary = "a tank drained by a valve (a test plant)"
        Params = TankParams

        def system(self, params):
            return from_function(
                _outflow_tank, ("h",), ("valve",), ("h",), disturbances=("inflow",), x0=(1.0,), area=params.area
            )

        def scenario(self):
            return R.Scenario(Ts=0.1, duration=10.0, reference={"h": 4.0})

        def controller_defaults(self, controller):
            return {"kp": (-0.5,), "ki": (-0.1,)}

    assert main(["analyze", "tank-w0-test", "--at", "h=4", "--w0", "inflow=3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    op = out["operating_point"]
    assert op["inputs"]["valve"] == pytest.approx(1.5, rel=1e-9)
    assert op["disturbances"] == {"inflow": 3.0}
    assert out["linear_plant"]["A"][0][0] == pytest.approx(-1.5 / (2 * 2.0 * 2.0), rel=1e-6)
    assert main(["analyze", "tank-w0-test", "--w0", "rain=1"]) == 2
    assert "w0 'rain': not a disturbance input" in capsys.readouterr().err
