"""PID tuning rules against their published formulas and examples; margins against
python-control and against analytic loops."""

import json
import math

import control
import numpy as np
import pytest

from looplab.cli.main import main
from looplab.tuning import pid_rules as R


def test_parse_plant_reads_rational_part_and_delay():
    p = R.parse_plant("tf: 12.8*exp(-1*s)/(16.7*s+1)")
    assert p.delay == 1.0
    assert p.gain == pytest.approx(12.8)
    assert R.parse_plant("tf: 2*exp(-0.5s)/(s+1)^2").delay == 0.5
    q = R.parse_plant("fopdt: k=2, T=5, theta=1")
    assert (q.gain, q.den, q.delay) == (2.0, (5.0, 1.0), 1.0)


@pytest.mark.parametrize(
    "text",
    ["tf: __import__('os')", "tf: exp(-1*s)*exp(-2*s)/(s+1)", "laplace: 1/s", "tf: s^2/(s+1)", "fopdt: k=1, T=2"],
)
def test_parse_plant_rejects_bad_text(text):
    with pytest.raises(ValueError, match="--plant"):
        R.parse_plant(text)


def test_ultimate_point_of_triple_lag_is_analytic():
    # 1/(s+1)^3: phase -180 deg at w = sqrt(3), |P| = 1/8
    Ku, Pu, w = R.ultimate(R.parse_plant("tf: 1/(s+1)^3"))
    assert w == pytest.approx(math.sqrt(3), rel=1e-9)
    assert Ku == pytest.approx(8.0, rel=1e-9)
    assert Pu == pytest.approx(2 * math.pi / math.sqrt(3), rel=1e-9)


def test_ultimate_point_with_dead_time_solves_the_phase_equation():
    from scipy.optimize import brentq

    p = R.parse_plant("tf: 12.8*exp(-1*s)/(16.7*s+1)")
    w = brentq(lambda x: x + math.atan(16.7 * x) - math.pi, 0.1, 3.0, xtol=1e-14)
    Ku, _Pu, w180 = R.ultimate(p)
    assert w180 == pytest.approx(w, rel=1e-9)
    assert Ku == pytest.approx(math.hypot(1, 16.7 * w) / 12.8, rel=1e-9)


def test_zn_rules_published_constants():
    m = R.FOPDT(2.0, 10.0, 2.0)  # a = k theta / T = 0.4
    g = R.zn_step(m, "PID")
    assert (g.kp, g.Ti, g.Td) == pytest.approx((1.2 / 0.4, 4.0, 1.0))
    g = R.zn_step(m, "PI")
    assert (g.kp, g.Ti) == pytest.approx((0.9 / 0.4, 6.0))
    g = R.zn_ultimate(8.0, 4.0, "PID")
    assert (g.kp, g.Ti, g.Td) == pytest.approx((4.8, 2.0, 0.5))
    g = R.zn_ultimate(8.0, 4.0, "PI")
    assert (g.kp, g.Ti) == pytest.approx((3.6, 4.0 / 1.2))


def test_cohen_coon_at_r_equal_one():
    # r = theta/T = 1: PI kp = (0.9 + 1/12)/k, Ti = 33/29 theta; PID kp = (4/3 + 1/4)/k, Ti = 38/21 theta, Td = 4/13 theta
    m = R.FOPDT(1.0, 2.0, 2.0)
    pi = R.cohen_coon(m, "PI")
    assert (pi.kp, pi.Ti) == pytest.approx((0.9 + 1 / 12, 2 * 33 / 29))
    pid = R.cohen_coon(m, "PID")
    assert (pid.kp, pid.Ti, pid.Td) == pytest.approx((4 / 3 + 1 / 4, 2 * 38 / 21, 2 * 4 / 13))


def test_half_rule_skogestad_example_e1():
    # Skogestad (2003), Example E1: g0 = 1/((s+1)(0.2s+1)(0.04s+1)(0.008s+1))
    p = R.parse_plant("tf: 1/((s+1)*(0.2*s+1)*(0.04*s+1)*(0.008*s+1))")
    m1 = R.half_rule(p, 1)
    assert (m1.T, m1.theta) == pytest.approx((1.1, 0.148), rel=1e-9)
    m2 = R.half_rule(p, 2)
    assert (m2.T, m2.T2, m2.theta) == pytest.approx((1.0, 0.22, 0.028), rel=1e-9)
    pi = R.tune(p, "simc", "PI")  # Kc = 1.1/(2*0.148) = 3.72, tau_I = min(1.1, 1.184) = 1.1
    assert pi.kp == pytest.approx(3.716, rel=1e-3) and pi.Ti == pytest.approx(1.1)
    pid = R.tune(p, "simc", "PID")  # series Kc = 17.9, tau_I = 0.224, tau_D = 0.22
    kc, ti, td = pid.model["series"]
    assert (kc, ti, td) == pytest.approx((1 / 0.056, 0.224, 0.22), rel=1e-9)
    assert pid.kp == pytest.approx(kc * (1 + td / ti)) and pid.Ti == pytest.approx(ti + td)


def test_simc_tau_c_theta_margins_are_skogestads():
    # FOPDT with T <= 8 theta: tau_I = T and L = e^{-theta s}/(2 theta s): GM = pi, PM = 61.4 deg, Ms = 1.59
    p = R.parse_plant("fopdt: k=2, T=5, theta=1")
    g = R.tune(p, "simc", "PI")
    assert g.Ti == pytest.approx(5.0)
    mg = R.margins(p, g)
    assert mg["gm"] == pytest.approx(math.pi, rel=1e-4)
    assert mg["pm_deg"] == pytest.approx(90 - math.degrees(0.5), rel=1e-4)
    assert mg["ms"] == pytest.approx(1.59, abs=0.01)
    assert mg["stable"]


def test_imc_pi_equals_simc_when_integral_time_is_t():
    m = R.FOPDT(1.5, 4.0, 1.0)
    a, b = R.imc(m, "PI", lam=1.0), R.simc(m, "PI", tau_c=1.0)
    assert (a.kp, a.ki) == pytest.approx((b.kp, b.ki))
    pid = R.imc(m, "PID", lam=1.0)
    assert (pid.kp, pid.Ti, pid.Td) == pytest.approx((4.5 / (1.5 * 1.5), 4.5, 4.0 / 9.0))


def test_amigo_formulas_and_its_ms_target():
    m = R.FOPDT(1.0, 1.0, 1.0)
    pi = R.amigo(m, "PI")
    assert pi.kp == pytest.approx(0.15 + (0.35 - 0.25) * 1.0)
    assert pi.Ti == pytest.approx(0.35 + 13 / 20)
    pid = R.amigo(m, "PID")
    assert (pid.kp, pid.Ti, pid.Td) == pytest.approx((0.65, 1.2 / 1.1, 0.5 / 1.3))
    # AMIGO PI was fitted for a robustness Ms ~ 1.4 (Astrom and Hagglund 2006, ch. 7)
    for T in (0.2, 1.0, 5.0):
        p = R.FOPDT(1.0, T, 1.0).plant()
        assert 1.2 < R.margins(p, R.amigo(R.FOPDT(1.0, T, 1.0), "PI"))["ms"] < 1.6


def test_margins_agree_with_python_control():
    p = R.parse_plant("tf: 1/(s+1)^3")
    g = R.tune(p, "zn-ultimate", "PI")
    gm, pm, _, wcg, wcp, _ = control.stability_margins(p.tf * g.tf())
    mg = R.margins(p, g)
    assert (mg["gm"], mg["pm_deg"], mg["wcg"], mg["wcp"]) == pytest.approx((gm, pm, wcg, wcp))
    # a dead time: the exact FRD margins against a high-order Pade (independent path)
    q = R.parse_plant("tf: exp(-1*s)/(2*s+1)")
    h = R.tune(q, "amigo", "PI")
    pade = control.tf(*control.pade(1.0, 10))
    gm2, pm2, *_ = control.stability_margins(q.tf * pade * h.tf())
    mh = R.margins(q, h)
    assert mh["gm"] == pytest.approx(gm2, rel=1e-3) and mh["pm_deg"] == pytest.approx(pm2, rel=1e-3)


def test_pidtune_meets_its_phase_margin():
    p = R.parse_plant("tf: 1/(s+1)^3")
    for form in ("PI", "PID"):
        g = R.tune(p, "pidtune", form, phase_margin=60.0)
        mg = R.margins(p, g)
        assert mg["stable"] and mg["pm_deg"] == pytest.approx(60.0, abs=1.0)
        assert mg["wcp"] == pytest.approx(g.model["wc"], rel=1e-3)
    # MATLAB's documented example pidtune(tf(1,[1 3 3 1]),'PI'): Kp = 1.14, Ki = 0.454 at wc = 0.52
    g = R.pidtune(p, "PI", ti_ratio=1.3)
    assert g.kp == pytest.approx(1.14, rel=0.05) and g.ki == pytest.approx(0.454, rel=0.05)


def test_fopdt_fit_recovers_a_fopdt_and_tolerates_noise():
    t = np.linspace(0, 30, 1500)
    p = R.FOPDT(2.0, 3.0, 0.7).plant()
    m = R.fit_fopdt(t, 0.5 * p.step(t), u_step=0.5)
    assert (m.k, m.T, m.theta) == pytest.approx((2.0, 3.0, 0.7), rel=1e-4)
    y = p.step(t) + np.random.default_rng(1).normal(0, 0.02, t.size)
    m = R.fit_fopdt(t, y)
    assert (m.k, m.T, m.theta) == pytest.approx((2.0, 3.0, 0.7), rel=0.05)


def test_bad_options_name_themselves():
    p = R.parse_plant("tf: 1/(s+1)^3")
    with pytest.raises(ValueError, match="rule"):
        R.tune(p, "magic")
    with pytest.raises(ValueError, match="form='P'"):
        R.tune(p, "simc", "P")
    with pytest.raises(ValueError, match="tau_c"):
        R.tune(p, "amigo", tau_c=1.0)
    with pytest.raises(ValueError, match="theta = 0"):
        R.zn_step(R.FOPDT(1.0, 1.0, 0.0))


def test_cli_tune_pid_json(capsys):
    assert main(["tune", "pid", "--plant", "fopdt: k=2, T=5, theta=1", "--rule", "simc", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["kp"] == pytest.approx(5 / 4) and out["ki"] == pytest.approx(0.25)
    assert out["margins"]["gm"] == pytest.approx(math.pi, rel=1e-4)
    assert main(["tune", "pid", "--plant", "fopdt: k=2, T=5, theta=1", "--rule", "nope"]) == 2
    assert "--rule 'nope'" in capsys.readouterr().err


def test_plant_from_registry_and_from_a_step_file(tmp_path):
    import pandas as pd

    p = R.parse_plant("plant: wood-berry, xB, R")  # 6.6 e^-7s/(10.9 s + 1)
    assert p.delay == 7.0 and p.gain == pytest.approx(6.6) and p.poles() == pytest.approx([-1 / 10.9])
    with pytest.raises(ValueError, match="inputs R, S"):
        R.parse_plant("plant: wood-berry, xB, Q")
    t = np.linspace(0, 40, 801)
    f = tmp_path / "step.csv"
    pd.DataFrame({"time": t, "y": 0.5 * R.FOPDT(2.0, 5.0, 1.5).plant().step(t)}).to_csv(f, index=False)
    q = R.parse_plant(f"step: {f}, u=0.5")
    assert (q.gain, q.den[0] / q.den[1], q.delay) == pytest.approx((2.0, 5.0, 1.5), rel=1e-3)


# -- a registered plant linearised (nonlinear ones included) ----------------------------


def _tf_close(p, num, den, rel=1e-6):
    """``p``'s rational part equals num/den (both scaled to a monic denominator)."""
    a, b = np.asarray(p.num) / p.den[0], np.asarray(p.den) / p.den[0]
    num, den = np.asarray(num, float) / den[0], np.asarray(den, float) / den[0]
    assert b == pytest.approx(den, rel=rel, abs=1e-12) and a == pytest.approx(num, rel=rel, abs=1e-12)


def test_birotor_linearised_equals_the_analytic_derivative_of_eq20():
    from looplab.plants.birotor.model import DEG, TABLE2, static_curve

    # Eq. 20 about alpha0: Theta alpha'' = g u - d alpha' - g F(alpha), g = A L / 2 (rad/s^2 on deg)
    a0 = 10.0
    c = TABLE2.static_coeffs
    k, g = 1.0 / (TABLE2.theta * DEG), TABLE2.A * TABLE2.L / 2
    slope = sum(i * c[i] * a0 ** (i - 1) for i in range(1, 5))
    p = R.parse_plant("plant: birotor, alpha, u", at={"alpha": a0})
    _tf_close(p, [k * g], [1.0, k * TABLE2.d, k * g * slope])
    assert p.delay == TABLE2.tau
    assert p.point["inputs"]["u"] == pytest.approx(static_curve(a0, *c), rel=1e-9)
    # the operating point moves the pole pair: at alpha = 0 the slope is c1
    q = R.parse_plant("plant: birotor, alpha, u", at={"alpha": 0.0})
    assert q.den[-1] / q.den[0] == pytest.approx(k * g * c[1], rel=1e-6)


def test_srm_linearised_has_no_finite_difference_numerator_terms():
    from looplab.plants.srm import SRMParams

    s = SRMParams()
    p = R.parse_plant("plant: srm, omega_m, u_asr")  # default point: omega_m at the scenario's 100 rad/s
    assert p.point["given"] == {"omega_m": 100.0}
    den = np.polymul(np.polymul([s.T, 1.0], [s.J, s.B + s.kw]), [s.Tw, 1.0])
    _tf_close(p, [s.kc * s.T * s.ku * s.kn], den)
    assert len(p.num) == 1  # relative degree 3, as the model


def _tanks(x, u, c1=0.4, c2=0.3):
    return (u[0] - c1 * math.sqrt(max(x[0], 0.0)), c1 * math.sqrt(max(x[0], 0.0)) - c2 * math.sqrt(max(x[1], 0.0)))


def test_from_function_plant_linearised_against_its_jacobian_and_simc():
    from looplab.plants.function import from_function

    plant = from_function(
        _tanks, states=("h1", "h2"), inputs=("q",), outputs=("h2",), x0=(1.0, 1.0), input_delay=(0.7,), name="tanks"
    )
    h2 = 2.0
    q0 = 0.3 * math.sqrt(h2)
    h1 = (q0 / 0.4) ** 2
    a1, a2 = 0.4 / (2 * math.sqrt(h1)), 0.3 / (2 * math.sqrt(h2))  # d(c sqrt h)/dh
    p = R.linearized_element(plant, "h2", "q", at={"h2": h2})
    _tf_close(p, [a1], np.polymul([1.0, a1], [1.0, a2]))
    assert p.delay == pytest.approx(0.7) and p.point["inputs"]["q"] == pytest.approx(q0, rel=1e-9)
    # SIMC on the linearised element equals SIMC on the analytic transfer function
    exact = R.SisoPlant((a1,), tuple(np.polymul([1.0, a1], [1.0, a2])), 0.7)
    g, ge = R.tune(p, "simc"), R.tune(exact, "simc")
    assert (g.kp, g.ki) == pytest.approx((ge.kp, ge.ki), rel=1e-6)
    with pytest.raises(ValueError, match="--at h3"):
        R.linearized_element(plant, "h2", "q", at={"h3": 1.0})


def test_oscillatory_plant_refused_by_step_rules_and_tuned_by_pidtune_on_the_nonlinear_birotor():
    from dataclasses import replace

    from looplab import registry

    p = R.parse_plant("plant: birotor, alpha, u", at={"alpha": 10.0})
    with pytest.raises(ValueError, match=r"zeta = 0.000171 < 0.5"):
        R.tune(p, "simc")
    with pytest.raises(ValueError, match="misses its step response"):
        R.fopdt_of(R.parse_plant("tf: (10*s+1)/(s+1)^3"))
    g = R.tune(p, "pidtune", "PID", phase_margin=45.0, ti_ratio=10.0)
    mg = R.margins(p, g)
    assert mg["pm_deg"] == pytest.approx(45.0, abs=1.0) and mg["stable"]
    # the gains from the linearisation hold the nonlinear plant: 10 deg, then a step to 12 deg
    pm = registry.plant("birotor")
    cm = registry.get_controller("pid", pm)
    c = cm.Params(kp=(g.kp,), ki=(g.ki,), kd=(g.kd,), Tf=(0.016,))
    s = replace(
        pm.scenario(), reference={"alpha": [(0.0, 10.0), (20.0, 12.0)]}, duration=40.0, sigma=0.0, t_control=0.0
    )
    a = pm.simulate(pm.params(), cm, c, s, backend="python").to_pandas()["alpha"].to_numpy()
    assert abs(a[-1] - 12.0) < 0.1 and np.ptp(a[-250:]) < 0.1  # settled, no sustained oscillation


def test_cli_tune_pid_on_a_nonlinear_registered_plant(capsys):
    from looplab.cli.main import main

    args = ["tune", "pid", "--plant", "plant: birotor, alpha, u", "--at", "alpha=10", "--rule", "pidtune"]
    assert main([*args, "--form", "PID", "--phase-margin", "45", "--ti-ratio", "10", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plant"]["operating_point"]["outputs"]["alpha"] == pytest.approx(10.0)
    assert out["margins"]["pm_deg"] == pytest.approx(45.0, abs=1.0)
    assert main(["tune", "pid", "--plant", "plant: birotor, alpha, u", "--at", "beta=1", "--rule", "simc"]) == 2
    assert "--at beta" in capsys.readouterr().err
    assert main(["tune", "pid", "--plant", "plant: birotor, alpha, u", "--rule", "simc"]) == 2
    assert "the step response oscillates" in capsys.readouterr().err
