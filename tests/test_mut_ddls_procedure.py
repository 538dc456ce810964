"""tuning/ddls/procedure.py on small records (book chapter 7, Section 4.3): the fictitious data of
Eqs. 42-43 rebuilt with scipy (sosfilt, cumulative_trapezoid, np.gradient), the quadrature
weights of each inner product, the constraint and objective choices of the options, the
gains' layout, and a static plant whose P-gain optimum is analytic."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid
from scipy.signal import sosfilt

from looplab.tuning.ddls import constraints as C
from looplab.tuning.ddls.filters import FilterBank, discrete_sos
from looplab.tuning.ddls.procedure import DDLSOptions, data_sets, design, near_optimal
from looplab.tuning.ddls.signals import Record
from looplab.tuning.multiloop import MultiLoopGains

DT = 0.05
BANK = FilterBank(0.5, 2.0, 3)


def _record(seed, n=240, m=2, bias=0.0):
    rng = np.random.default_rng(seed)
    e = np.cumsum(rng.normal(size=(n, m)), axis=0) * 0.1 + bias
    y = np.cumsum(rng.normal(size=(n, m)), axis=0) * 0.1 - 2 * bias
    return Record(e, y, DT)


def test_the_sets_are_the_filtered_records_per_record_and_filter():
    recs = [_record(1), _record(2)]
    sets = data_sets(recs, DDLSOptions(bank=BANK))
    assert len(sets) == 2 * BANK.n
    for d in sets:
        j, i, w = d.tag
        assert w == float(BANK.omegas[i]) and isinstance(w, float)
        sos = BANK.sos(w, DT)
        rec = recs[j]
        np.testing.assert_allclose(d.e, sosfilt(sos, rec.e, axis=0), rtol=1e-12, atol=1e-15)
        yf = sosfilt(sos, rec.y, axis=0)
        assert d.Phi.shape == (2, rec.n, 2)  # (m, n, v): PI's regressors y and int y
        for k in range(2):
            np.testing.assert_allclose(d.Phi[k, :, 0], yf[:, k], rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(
                d.Phi[k, :, 1], cumulative_trapezoid(yf[:, k], dx=DT, initial=0.0), rtol=1e-12, atol=1e-15
            )
        np.testing.assert_array_equal(d.weights, np.full(rec.n, DT))  # the rectangle rule
    assert [d.tag[:2] for d in sets] == [(j, i) for j in range(2) for i in range(BANK.n)]


def test_pid_regressors_lowpass_and_operators():
    rec = _record(3, m=1)
    opt = DDLSOptions(
        bank=BANK, form="PID", lowpass=0.3, integral="rectangle", derivative="backward", inner="trapezoid"
    )
    sets = data_sets([rec], opt)
    lp = discrete_sos(np.array([1.0]), np.array([0.3, 1.0]), DT, BANK.method)
    for d in sets:
        w = d.tag[2]
        yf = sosfilt(lp, sosfilt(BANK.sos(w, DT), rec.y, axis=0), axis=0)[:, 0]
        assert d.Phi.shape == (1, rec.n, 3)
        np.testing.assert_allclose(d.Phi[0, :, 0], yf, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(d.Phi[0, :, 1], np.cumsum(yf) * DT, rtol=1e-12, atol=1e-15)
        back = np.concatenate([[0.0], np.diff(yf) / DT])
        np.testing.assert_allclose(d.Phi[0, :, 2], back, rtol=1e-12, atol=1e-15)
        # the error is not lowpassed (the design sees the plant P/(lowpass s + 1))
        np.testing.assert_allclose(d.e[:, 0], sosfilt(BANK.sos(w, DT), rec.e[:, 0]), rtol=1e-12, atol=1e-15)
        wts = np.full(rec.n, DT)
        wts[0] = wts[-1] = DT / 2
        np.testing.assert_array_equal(d.weights, wts)
    # the default derivative is numpy's gradient
    d = data_sets([rec], DDLSOptions(bank=BANK, form="PID"))[0]
    yf = sosfilt(BANK.sos(d.tag[2], DT), rec.y[:, 0])
    np.testing.assert_allclose(d.Phi[0, :, 2], np.gradient(yf, DT), rtol=1e-12, atol=1e-15)


def test_debias_takes_the_first_sample_off():
    rec = _record(4, bias=3.0)
    off = Record(rec.e - rec.e[0], rec.y - rec.y[0], DT)
    a = data_sets([rec], DDLSOptions(bank=BANK, debias=True))
    b = data_sets([off], DDLSOptions(bank=BANK))
    c = data_sets([rec], DDLSOptions(bank=BANK))
    for x, y, z in zip(a, b, c):
        np.testing.assert_allclose(x.e, y.e, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(x.Phi, y.Phi, rtol=1e-12, atol=1e-14)
        assert np.abs(x.e - z.e).max() > 1e-3  # the bias changes the filtered data


def test_options_refusals_and_regressor_count():
    assert DDLSOptions().v == 2 and DDLSOptions(form="PID").v == 3
    defaults = DDLSOptions()
    assert (defaults.gamma1, defaults.gamma2, defaults.form, defaults.lowpass, defaults.tol) == (
        1.5,
        None,
        "PI",
        0.0,
        1e-9,
    )
    assert (defaults.integral, defaults.derivative, defaults.inner, defaults.debias) == (
        "trapezoid",
        "gradient",
        "rectangle",
        False,
    )
    for kw, name in (
        ({"gamma1": 1.0}, "gamma1"),
        ({"gamma1": float("inf")}, "gamma1"),
        ({"gamma1": float("nan")}, "gamma1"),
        ({"gamma2": 0.0}, "gamma2"),
        ({"gamma2": -1.0}, "gamma2"),
        ({"gamma2": float("inf")}, "gamma2"),
        ({"lowpass": -0.1}, "lowpass"),
        ({"lowpass": float("inf")}, "lowpass"),
        ({"form": "PD"}, "form"),
    ):
        with pytest.raises(ValueError, match=name):
            DDLSOptions(**kw)
    # the edges that are allowed
    assert DDLSOptions(gamma1=1.0 + 1e-12).gamma1 > 1 and DDLSOptions(gamma2=1e-12, lowpass=0.0).gamma2 > 0
    with pytest.raises(ValueError, match="inner='simpson': allowed rectangle, trapezoid"):
        data_sets([_record(1)], DDLSOptions(bank=BANK, inner="simpson"))


def _static(g=2.5, gamma1=1.5, seed=5):
    rng = np.random.default_rng(seed)
    e = np.cumsum(rng.normal(size=(300, 1)), axis=0)
    return Record(e, g * e, DT), g, gamma1


def test_a_static_plant_gives_the_analytic_p_gain():
    # y = g e: (17) for a P controller is |1 + kp g| > 1/gamma1, the tangent plane through the
    # data controller is exact in one dimension: min kp = (1/gamma1 - 1)/g on any excitation
    rec, g, gamma1 = _static()
    opt = DDLSOptions(gamma1=gamma1, bank=BANK, objective=(-1.0, 0.0), bounds=((None, None), (0, 0)), tol=0.0)
    res = design([rec], opt, MultiLoopGains((0.2,), (0.0,)))
    assert res.gains.kp[0] == pytest.approx((1 / gamma1 - 1) / g, rel=1e-9)
    assert res.J == pytest.approx(-(1 / gamma1 - 1) / g, rel=1e-9)
    assert res.gains.ki == (0.0,) and res.gains.kd == (0.0,) and res.gains.tf == 0.0
    assert res.gains.method == "ddls" and res.gains.info == {"J": res.J, "solver": res.solver}
    assert res.solver.startswith("scipy linprog")
    np.testing.assert_array_equal(res.objective, [-1.0, 0.0])
    assert res.n_constraints == BANK.n == len(res.constraints) == res.info["n_sets"]
    assert all(c.kind == "theorem1" for c in res.constraints)
    # q0 of each plane (Lemma 3: < 1 inside); here the largest, and K_a is inside
    assert res.q0_max == max(c.q0 for c in res.constraints) and res.q0_max < 1
    assert res.info["K_a_inside"] is True and res.info["active"] >= 1
    assert res.x.shape == (2,) and res.x[0] == res.gains.kp[0]
    # with the tolerance, the strict inequality keeps the gain just inside
    tight = design(
        [rec],
        DDLSOptions(gamma1=gamma1, bank=BANK, objective=(-1.0, 0.0), bounds=((None, None), (0, 0))),
        MultiLoopGains((0.2,), (0.0,)),
    )
    assert tight.gains.kp[0] > res.gains.kp[0]


def test_the_default_objective_is_the_sum_of_the_integral_gains():
    recs = [_record(6), _record(7)]
    bounds = ((-1, 1), (-0.2, 0.3), (-1, 1), (-0.4, 0.5))
    res = design(recs, DDLSOptions(bank=BANK, bounds=bounds), MultiLoopGains((0.0, 0.0), (0.0, 0.0)))
    np.testing.assert_array_equal(res.objective, [0.0, 1.0, 0.0, 1.0])  # J = sum_i [K_I]_ii (Eq. 13)
    assert res.J == pytest.approx(sum(res.gains.ki), rel=1e-12)
    assert (res.gains.kp, res.gains.ki) == ((res.x[0], res.x[2]), (res.x[1], res.x[3]))
    # weights per loop (kp, ki, kd), cut to the form's v and repeated over the loops
    w = design(
        recs, DDLSOptions(bank=BANK, bounds=bounds, objective=(0.5, 2.0, 7.0)), MultiLoopGains((0.0, 0.0), (0.0, 0.0))
    )
    np.testing.assert_array_equal(w.objective, [0.5, 2.0, 0.5, 2.0])
    pid = design(
        recs,
        DDLSOptions(bank=BANK, form="PID", bounds=bounds[:2] + ((-1, 1),) + bounds[2:] + ((-1, 1),)),
        MultiLoopGains((0.0, 0.0), (0.0, 0.0)),
    )
    np.testing.assert_array_equal(pid.objective, [0.0, 1.0, 0.0, 0.0, 1.0, 0.0])
    assert pid.gains.kd == (pid.x[2], pid.x[5])


@pytest.mark.parametrize(
    ("gamma2", "kind", "solver"), [(1.0, "theorem2", "scipy"), (1.3, "theorem3", "scipy"), (0.8, None, "cvxpy")]
)
def test_gamma2_picks_its_theorem(gamma2, kind, solver):
    rec = _record(8, m=1)
    bounds = ((-0.5, 0.5), (-0.05, 0.05))
    res = design([rec], DDLSOptions(bank=BANK, gamma2=gamma2, bounds=bounds), MultiLoopGains((0.0,), (0.0,)))
    assert res.solver.startswith(solver)
    kinds = [c.kind for c in res.constraints]
    if kind is None:  # Theorem 2's cones: one per set beside Theorem 1's rows
        assert kinds == ["theorem1"] * BANK.n and res.n_constraints == 2 * BANK.n and res.info["active"] is None
    else:
        assert kinds == ["theorem1"] * BANK.n + [kind] * BANK.n and res.n_constraints == 2 * BANK.n
    # q0 is Theorem 1's tangent point (Lemma 3: K_a inside when < 1), not the other rows'
    q1 = [c.q0 for c in res.constraints if c.kind == "theorem1"]
    assert res.q0_max == max(q1) and np.isfinite(res.q0_max) and res.info["K_a_inside"] is bool(max(q1) < 1)
    d = res.data[0]
    x = res.x
    if gamma2 < 1:
        assert C.ratio_18(d, x) <= gamma2 * (1 + 1e-5)


def test_design_refusals():
    with pytest.raises(ValueError, match="records: need at least one"):
        design([], DDLSOptions(bank=BANK), MultiLoopGains((0.0,), (0.0,)))
    with pytest.raises(ValueError, match="same number of loops"):
        design([_record(1, m=2), _record(2, m=1)], DDLSOptions(bank=BANK), MultiLoopGains((0.0, 0.0), (0.0, 0.0)))
    with pytest.raises(ValueError, match="K_a: 1 loops for 2-loop data"):
        design([_record(1, m=2)], DDLSOptions(bank=BANK), MultiLoopGains((0.0,), (0.0,)))


def test_near_optimal_names_each_gain_per_loop():
    rec, g, gamma1 = _static()
    opt = DDLSOptions(gamma1=gamma1, bank=BANK, objective=(-1.0, 0.0), bounds=((None, None), (0, 0)), tol=0.0)
    res = design([rec], opt, MultiLoopGains((0.2,), (0.0,)))
    out = near_optimal(res, rel=1e-9)
    assert sorted(out) == ["k_i", "k_p"] and len(out["k_p"]) == len(out["k_i"]) == 1
    kp = (1 / gamma1 - 1) / g
    # J = -kp: the designs within rel of it have kp <= (1 - rel) kp_min; the solver's bounds
    # (ki = 0) are not among the rows, so a free ki lets kp go down without end
    assert out["k_p"][0][0] == -np.inf and out["k_p"][0][1] == pytest.approx(kp, rel=1e-6)
    assert near_optimal(res)["k_p"][0][1] == pytest.approx(0.99 * kp, rel=1e-6)  # the default rel, 1 %
