"""More of tuning/pid_rules against the published rules and hand-worked plants.

Formulas (as printed): Ziegler and Nichols (1942) step-response P ``kp = T/(k theta)`` and
ultimate-sensitivity P ``kp = 0.5 Ku``; Cohen and Coon (1953) P ``kp = (T/(k theta))(1 + r/3)``,
r = theta/T; SIMC (Skogestad 2003, Eqs. 20-21) ``kc = T/(k (tau_c + theta))``,
``tau_I = min(T, 4 (tau_c + theta))``, tau_c = theta by default; IMC PI (Rivera et al. 1986)
``kp = T/(k (lambda + theta))``, ``Ti = T``; Skogestad's half rule (2003, Eqs. 8-9).
"""

from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import pytest

from looplab.tuning import pid_rules as R


def test_p_forms_of_the_three_p_rules():
    m = R.FOPDT(2.0, 10.0, 2.0)  # a = 0.4, r = 0.2
    g = R.zn_step(m, "P")
    assert (g.kp, g.ki, g.kd, g.form, g.rule) == (pytest.approx(2.5, rel=1e-12), 0.0, 0.0, "P", "zn")
    assert math.isinf(g.Ti) and g.Td == 0.0
    g = R.zn_ultimate(8.0, 4.0, "P")
    assert (g.kp, g.ki, g.kd) == (pytest.approx(4.0, rel=1e-12), 0.0, 0.0)
    assert g.model == {"Ku": 8.0, "Pu": 4.0}
    g = R.cohen_coon(m, "P")
    assert g.kp == pytest.approx(10.0 / 4.0 * (1 + 0.2 / 3), rel=1e-12) and g.ki == 0.0
    # Cohen-Coon PI and PID away from r = 1 (r = 0.2)
    pi = R.cohen_coon(m, "PI")
    assert (pi.kp, pi.Ti) == pytest.approx((2.5 * (0.9 + 0.2 / 12), 2.0 * 30.6 / 13.0), rel=1e-12)
    pid = R.cohen_coon(m, "PID")
    assert (pid.kp, pid.Ti, pid.Td) == pytest.approx((2.5 * (4 / 3 + 0.05), 2.0 * 33.2 / 14.6, 8.0 / 11.4), rel=1e-12)
    assert pid.model == {"k": 2.0, "T": 10.0, "theta": 2.0, "how": ""}


def test_zn_step_pid_and_ultimate_pid_away_from_round_numbers():
    m = R.FOPDT(1.5, 7.0, 0.9)
    a = 1.5 * 0.9 / 7.0
    g = R.zn_step(m, "PID")
    assert (g.kp, g.ki, g.kd) == pytest.approx((1.2 / a, 1.2 / a / 1.8, 1.2 / a * 0.45), rel=1e-12)
    g = R.zn_ultimate(3.0, 5.0, "PID")
    assert (g.kp, g.ki, g.kd) == pytest.approx((1.8, 1.8 / 2.5, 1.8 * 5.0 / 8), rel=1e-12)


def test_simc_defaults_and_its_integral_time_cap():
    m = R.FOPDT(2.0, 40.0, 1.0)  # T > 8 theta: tau_I = 4 (tau_c + theta) = 8 < T
    g = R.simc(m, "PI")
    assert g.kp == pytest.approx(40.0 / (2.0 * 2.0), rel=1e-12)
    assert g.Ti == pytest.approx(8.0, rel=1e-12)
    assert g.model["tau_c"] == 1.0
    # no dead time: tau_c = 0.1 T
    g = R.simc(R.FOPDT(2.0, 5.0, 0.0), "PI")
    assert g.model["tau_c"] == pytest.approx(0.5, rel=1e-15)
    assert (g.kp, g.Ti) == pytest.approx((5.0 / (2.0 * 0.5), 2.0), rel=1e-12)
    with pytest.raises(ValueError, match="T2 > 0"):
        R.simc(m, "PID")
    for bad in (0.0, -1.0, math.nan):
        with pytest.raises(ValueError, match="tau_c"):
            R.simc(m, "PI", tau_c=bad)
    # the series SOPDT PID (Skogestad 2003, Eq. 32 to the parallel form)
    s = R.simc(R.FOPDT(1.0, 10.0, 1.0, T2=2.0), "PID", tau_c=1.0)
    kc, ti, td = 10.0 / 2.0, 8.0, 2.0
    assert (s.kp, s.Ti, s.Td) == pytest.approx((kc * (1 + td / ti), ti + td, ti * td / (ti + td)), rel=1e-12)


def test_imc_default_lambda_and_its_check():
    m = R.FOPDT(2.0, 10.0, 0.5)  # lambda = max(theta, 0.1 T) = 1
    g = R.imc(m)
    assert g.model["lambda"] == 1.0 and g.form == "PI"
    assert (g.kp, g.Ti) == pytest.approx((10.0 / (2.0 * 1.5), 10.0), rel=1e-12)
    g = R.imc(R.FOPDT(2.0, 10.0, 3.0), "PI")
    assert g.model["lambda"] == 3.0
    for bad in (0.0, -2.0, math.inf):
        with pytest.raises(ValueError, match="lambda"):
            R.imc(m, "PI", lam=bad)


def test_amigo_pid_away_from_unit_values():
    k, T, L = 2.0, 3.0, 0.5
    g = R.amigo(R.FOPDT(k, T, L), "PID")
    kp = (0.2 + 0.45 * T / L) / k
    Ti = (0.4 * L + 0.8 * T) / (L + 0.1 * T) * L
    Td = 0.5 * L * T / (0.3 * L + T)
    assert (g.kp, g.Ti, g.Td) == pytest.approx((kp, Ti, Td), rel=1e-12)
    g = R.amigo(R.FOPDT(k, T, L), "PI")
    kp = 0.15 / k + (0.35 - L * T / (L + T) ** 2) * T / (k * L)
    Ti = 0.35 * L + 13 * L * T**2 / (T**2 + 12 * L * T + 7 * L**2)
    assert (g.kp, g.Ti) == pytest.approx((kp, Ti), rel=1e-12)


@pytest.mark.parametrize("rule", ["zn", "cohen-coon", "amigo"])
def test_rules_that_divide_by_the_dead_time_refuse_a_zero_one(rule):
    fn = {"zn": R.zn_step, "cohen-coon": R.cohen_coon, "amigo": R.amigo}[rule]
    with pytest.raises(ValueError, match="theta = 0"):
        fn(R.FOPDT(1.0, 2.0, 0.0), "PI")
    fn(R.FOPDT(1.0, 2.0, 1e-3), "PI")  # any positive dead time is accepted


def test_fopdt_checks():
    for kw, name in (
        ({"k": 0.0}, "k="),
        ({"k": math.nan}, "k="),
        ({"T": 0.0}, "T="),
        ({"T": -1.0}, "T="),
        ({"T": math.inf}, "T="),
        ({"theta": -0.5}, "theta="),
        ({"theta": math.inf}, "theta="),
        ({"T2": -0.5}, "T2="),
        ({"T2": math.nan}, "T2="),
    ):
        args = {"k": 1.0, "T": 2.0, "theta": 0.5} | kw
        with pytest.raises(ValueError, match=name):
            R.FOPDT(**args)
    m = R.FOPDT(-3.0, 0.1, 0.0, T2=0.0)  # negative gain, no delay: valid
    assert m.plant() == R.SisoPlant((-3.0,), (0.1, 1.0), 0.0, name="fopdt")
    p = R.FOPDT(2.0, 3.0, 0.5, T2=1.0).plant()
    assert p.den == pytest.approx((3.0, 4.0, 1.0)) and p.name == "sopdt"
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.k = 1.0  # type: ignore[misc]


def test_siso_plant_checks_and_normal_form():
    p = R.SisoPlant((0.0, 2.0), (0.0, 4.0, 2.0), 0.25)
    assert (p.num, p.den, p.delay) == ((2.0,), (4.0, 2.0), 0.25)
    assert p.gain == 1.0 and p.poles() == pytest.approx([-0.5]) and p.zeros().size == 0
    assert R.SisoPlant((0.0,), (1.0, 1.0)).num == (0.0,)
    z = R.SisoPlant((1.0, 3.0), (1.0, 2.0, 1.0))
    assert z.zeros() == pytest.approx([-3.0])
    for kw, name in (
        ({"den": (0.0, 0.0)}, "den="),
        ({"den": ()}, "den="),
        ({"num": (math.nan,)}, "den="),
        ({"delay": -0.1}, "delay="),
        ({"delay": math.inf}, "delay="),
        ({"num": (1.0, 0.0, 0.0)}, "proper"),
    ):
        args = {"num": (1.0,), "den": (1.0, 1.0)} | kw
        with pytest.raises(ValueError, match=name):
            R.SisoPlant(**args)
    with pytest.raises(ValueError, match="pole at s = 0"):
        _ = R.SisoPlant((1.0,), (1.0, 0.0)).gain
    # the exact frequency response, delay included
    q = R.SisoPlant((3.0,), (2.0, 1.0), 0.4)
    w = np.array([0.1, 1.0, 7.0])
    np.testing.assert_allclose(q.freq(w), 3.0 / (2j * w + 1) * np.exp(-0.4j * w), rtol=1e-13)
    # the step response: zero before the delay, the first-order rise after it
    t = np.array([0.0, 0.3, 0.4, 1.4, 10.0])
    ref = np.where(t > 0.4, 3.0 * (1 - np.exp(-(t - 0.4) / 2.0)), 0.0)
    np.testing.assert_allclose(q.step(t), ref, atol=1e-6)


def test_pid_gains_views():
    g = R.PIDGains(kp=2.0, ki=0.5, kd=0.25)
    assert (g.Ti, g.Td) == (4.0, 0.125)
    assert R.PIDGains(kp=0.0, ki=1.0, kd=1.0).Td == 0.0
    w = np.array([0.5, 2.0])
    np.testing.assert_allclose(g.freq(w), 2.0 + 0.5 / (1j * w) + 0.25j * w, rtol=1e-14)
    resp = np.squeeze(g.tf()(1j * w))
    np.testing.assert_allclose(resp, g.freq(w), rtol=1e-12)
    pd = R.PIDGains(kp=2.0, kd=0.25)
    np.testing.assert_allclose(np.squeeze(pd.tf()(1j * w)), 2.0 + 0.25j * w, rtol=1e-12)


def test_fopdt_of_paths():
    # a first-order rational plant: the model is the plant itself
    m = R.fopdt_of(R.SisoPlant((3.0,), (4.0, 2.0), 0.7))
    assert (m.k, m.T, m.theta) == (1.5, 2.0, 0.7) and m.how.startswith("exact")
    # two real poles: the half rule, T = 2 + 1/2, theta = 0.1 + 1/2
    m = R.fopdt_of(R.SisoPlant((1.0,), tuple(np.polymul([2.0, 1.0], [1.0, 1.0])), 0.1))
    assert (m.T, m.theta) == pytest.approx((2.5, 0.6), rel=1e-9) and "half rule" in m.how
    with pytest.raises(ValueError, match="not stable"):
        R.fopdt_of(R.SisoPlant((1.0, 1.0), (1.0, -1.0, 2.0)))
    with pytest.raises(ValueError, match="zeta"):
        R.fopdt_of(R.SisoPlant((1.0,), (1.0, 0.4, 1.0)))  # zeta = 0.2
    # a zero: no half rule; a well-damped pair is fitted by least squares
    m = R.fopdt_of(R.SisoPlant((0.5, 1.0), (1.0, 3.0, 2.0)))
    assert "least-squares" in m.how and m.k == pytest.approx(0.5, rel=1e-3)


def test_half_rule_second_order_and_its_refusals():
    den = np.polymul(np.polymul([4.0, 1.0], [2.0, 1.0]), np.polymul([1.0, 1.0], [0.5, 1.0]))
    p = R.SisoPlant((1.0,), tuple(den), 0.3)
    m = R.half_rule(p, 2)  # T1 = 4, T2 = 2 + 1/2, theta = 0.3 + 1/2 + 0.5
    assert (m.T, m.T2, m.theta) == pytest.approx((4.0, 2.5, 1.3), rel=1e-9)
    m = R.half_rule(p, 1)  # T = 4 + 1, theta = 0.3 + 1 + 1 + 0.5
    assert (m.T, m.theta) == pytest.approx((5.0, 2.8), rel=1e-9)
    one = R.half_rule(R.SisoPlant((2.0,), (3.0, 1.0)), 2)  # one pole: T2 = 0
    assert (one.T, one.T2, one.theta, one.k) == pytest.approx((3.0, 0.0, 0.0, 2.0))
    with pytest.raises(ValueError, match="order"):
        R.half_rule(p, 3)
    with pytest.raises(ValueError, match="no zeros"):
        R.half_rule(R.SisoPlant((1.0, 1.0), tuple(den)), 1)
    with pytest.raises(ValueError, match="real stable"):
        R.half_rule(R.SisoPlant((1.0,), (1.0, 1.0, 1.0)), 1)


def test_ultimate_point_of_a_negative_gain_plant():
    Ku, Pu, w = R.ultimate(R.SisoPlant((-1.0,), (1.0, 3.0, 3.0, 1.0)))  # -1/(s+1)^3
    assert (Ku, w) == pytest.approx((-8.0, math.sqrt(3)), rel=1e-9)
    assert Pu == pytest.approx(2 * math.pi / math.sqrt(3), rel=1e-9)
    with pytest.raises(ValueError, match="never reaches"):
        R.ultimate(R.SisoPlant((1.0,), (1.0, 1.0)))


def test_fit_fopdt_refusals():
    t = np.linspace(0, 10, 50)
    with pytest.raises(ValueError, match="matching"):
        R.fit_fopdt(t, t[:-1])
    with pytest.raises(ValueError, match="matching"):
        R.fit_fopdt(t[:9], t[:9])
    with pytest.raises(ValueError, match="u_step"):
        R.fit_fopdt(t, 1 - np.exp(-t), u_step=0.0)
    with pytest.raises(ValueError, match="final value 0"):
        R.fit_fopdt(t, np.zeros_like(t))


def test_pidtune_refusals_and_its_crossover():
    p = R.parse_plant("tf: 1/(s+1)^3")
    for kw, name in (
        ({"form": "P"}, "form"),
        ({"phase_margin": 0.0}, "phase_margin"),
        ({"phase_margin": 90.0}, "phase_margin"),
        ({"ti_ratio": 0.0}, "ti_ratio"),
    ):
        with pytest.raises(ValueError, match=name):
            R.pidtune(p, **kw)
    g = R.pidtune(p, "PI", phase_margin=50.0)
    wc = g.model["wc"]
    L = p.freq(wc) * g.freq(wc)
    assert abs(L) == pytest.approx(1.0, rel=1e-9)
    assert math.degrees(np.angle(L)) == pytest.approx(-180.0 + 50.0, abs=1e-6)
    assert wc * g.Ti <= 3.0 + 1e-12


def test_tune_routes_to_the_rules():
    p = R.SisoPlant((2.0,), (10.0, 1.0), 2.0)
    m = R.fopdt_of(p)
    assert R.tune(p, "zn") == R.zn_step(m, "PID")
    assert R.tune(p, "cohen-coon", "pi") == R.cohen_coon(m, "PI")
    assert R.tune(p, "imc", lam=3.0) == R.imc(m, "PI", lam=3.0)
    assert R.tune(p, "amigo", "PID") == R.amigo(m, "PID")
    Ku, Pu, _ = R.ultimate(p)
    assert R.tune(p, "zn-ultimate", "P") == R.zn_ultimate(Ku, Pu, "P")
    with pytest.raises(ValueError, match="form="):
        R.tune(p, "zn", "PIDD")
    with pytest.raises(ValueError, match="SIMC PID"):
        R.tune(R.SisoPlant((1.0, 1.0), (1.0, 3.0, 2.0)), "simc", "PID")


def test_margins_without_delay_are_python_controls():
    p = R.SisoPlant((1.0,), (1.0, 3.0, 3.0, 1.0))
    g = R.PIDGains(kp=2.0, ki=0.5, kd=0.3)
    gm, pm, _, wcg, wcp, _ = control.stability_margins(
        control.tf([1.0], [1.0, 3.0, 3.0, 1.0]) * control.tf([0.3, 2.0, 0.5], [1.0, 0.0])
    )
    mg = R.margins(p, g)
    assert (mg["gm"], mg["pm_deg"], mg["wcg"], mg["wcp"]) == pytest.approx((gm, pm, wcg, wcp), rel=1e-9)
    assert mg["gm_db"] == pytest.approx(20 * math.log10(gm), rel=1e-9)
    w = np.logspace(-3, 3, 20000)
    L = p.freq(w) * g.freq(w)
    assert mg["ms"] == pytest.approx(np.max(np.abs(1 / (1 + L))), rel=1e-3)
    assert mg["stable"] is True
    assert R.closed_loop_stable(p, R.PIDGains(kp=20.0)) is False  # beyond Ku = 8


def test_more_edges_of_the_rules_and_the_readers(tmp_path):
    # Cohen-Coon's P controller has no derivative
    assert R.cohen_coon(R.FOPDT(2.0, 10.0, 2.0), "P").kd == 0.0
    # a constant "transfer function" keeps its gain
    assert R.parse_plant("tf: 2").gain == 2.0
    # the half rule refuses an unstable real pole by name
    with pytest.raises(ValueError, match="real stable"):
        R.half_rule(R.SisoPlant((1.0,), (1.0, -1.0)), 1)
    # a numerator that is exactly one term is kept
    np.testing.assert_array_equal(R._trim_numerator(np.array([1.0]), np.array([1.0, 1.0])), [1.0])
    np.testing.assert_array_equal(R._trim_numerator(np.array([1e-20, 1.0]), np.array([1.0, 1.0])), [1.0])
    # a recorded step response: u defaults to 1, only u= is an option
    t = np.linspace(0, 30, 600)
    y = R.FOPDT(2.0, 3.0, 0.7).plant().step(t)
    f = tmp_path / "step.csv"
    f.write_text("time,y\n" + "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in zip(t, y)))
    p = R.parse_plant(f"step: {f}")
    assert p.gain == pytest.approx(2.0, rel=1e-3)
    assert R.parse_plant(f"step: {f}, u=2").gain == pytest.approx(1.0, rel=1e-3)
    for bad in ("x=2", "a=2"):
        with pytest.raises(ValueError, match="u=STEP"):
            R.parse_plant(f"step: {f}, {bad}")


def _lag(x, u):
    return [-2.0 * x[0] + u[0]]


def test_linearized_element_takes_the_plants_own_name():
    from looplab.plants.function import from_function

    plant = from_function(_lag, states=("x",), inputs=("u",), outputs=("x",), name="lag")
    p = R.linearized_element(plant, "x", "u")
    assert "lag" in p.name and p.gain == pytest.approx(0.5, rel=1e-6)


def test_an_unstable_p_loop_has_a_negative_gain_margin_in_db():
    p = R.SisoPlant((1.0,), (1.0, 3.0, 3.0, 1.0))
    mg = R.margins(p, R.PIDGains(kp=20.0))  # Ku = 8: gm = 8/20
    assert mg["gm"] == pytest.approx(0.4, rel=1e-6)
    assert mg["gm_db"] == pytest.approx(20 * math.log10(0.4), rel=1e-6)


def test_pidtune_of_a_negative_gain_plant_mirrors_the_positive_one():
    pos = R.pidtune(R.SisoPlant((1.0,), (1.0, 3.0, 3.0, 1.0)), "PI")
    neg = R.pidtune(R.SisoPlant((-1.0,), (1.0, 3.0, 3.0, 1.0)), "PI")
    assert (neg.kp, neg.ki) == pytest.approx((-pos.kp, -pos.ki), rel=1e-9)
