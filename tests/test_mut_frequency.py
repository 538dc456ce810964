"""analysis/frequency.py's Loop and margins_of on small loops whose answers are closed forms or
python-control's: a first-order lag sampled with a zero-order hold under a proportional
controller, a 2 x 2 plant whose products K P and P K differ, and the triple lag k/(s + 1)^3
(phase crossover at sqrt(3), |L| = k/8 there; gain crossover where (1 + w^2)^(3/2) = k)."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from looplab.analysis.frequency import Loop, margins_of

TS = 0.1
A = math.exp(-TS)  # the ZOH pole of 1/(s + 1)
B = 1.0 - A


def _siso(k):
    """P = B/(z - A), K = -k (du = K dy): L = -K P = k B/(z - A); closed-loop pole A - k B."""
    P = control.ss([[A]], [[B]], [[1.0]], [[0.0]], TS)
    K = control.ss([], [], [], [[-k]], TS)
    return Loop(P, K, TS, ("u",), ("y",))


P2 = control.ss(
    [[0.9, 0.05], [0.0, 0.7]], [[0.1, 0.0], [0.02, 0.3]], [[1.0, 0.0], [0.5, 1.0]], [[0.0, 0.0], [0.0, 0.0]], TS
)
K2 = control.ss([], [], [], [[-1.0, -0.4], [0.3, -2.0]], TS)


def _mimo():
    return Loop(P2, K2, TS, ("u1", "u2"), ("y1", "y2"))


def _at(w):
    return np.exp(1j * np.asarray(w) * TS)


def test_the_grid_spans_1e_4_of_nyquist_to_just_under_it():
    g = _siso(1.0).grid(50)
    wn = math.pi / TS
    assert len(g) == 50
    assert g[0] == pytest.approx(1e-4 * wn, rel=1e-12) and g[-1] == pytest.approx(0.9999 * wn, rel=1e-12)
    assert np.all(np.diff(np.log(g)) == pytest.approx(math.log(0.9999 / 1e-4) / 49, rel=1e-9))
    assert len(_siso(1.0).grid()) == 2000


def test_responses_have_the_shape_frequency_out_in():
    loop = _mimo()
    w = np.array([0.3, 2.0, 9.0])
    R = loop.response(loop.P, w)
    assert R.shape == (3, 2, 2)
    for k, z in enumerate(_at(w)):
        H = P2.C @ np.linalg.solve(z * np.eye(2) - P2.A, P2.B)
        np.testing.assert_allclose(R[k], H, rtol=1e-12)
    # one input, two outputs; two inputs, one output; one of each
    assert loop.response(P2[:, 0], w).shape == (3, 2, 1)
    assert loop.response(P2[0, :], w).shape == (3, 1, 2)
    np.testing.assert_allclose(loop.response(P2[0, :], w)[:, 0, :], R[:, 0, :], rtol=1e-12)
    np.testing.assert_allclose(loop.response(P2[:, 1], w)[:, :, 0], R[:, :, 1], rtol=1e-12)
    r1 = loop.response(P2[1, 0], w)
    assert r1.shape == (3, 1, 1)
    np.testing.assert_allclose(r1[:, 0, 0], R[:, 1, 0], rtol=1e-12)


def test_the_loop_at_the_input_and_at_the_output():
    loop = _mimo()
    w = np.array([0.5, 4.0])
    P, K = loop.response(P2, w), loop.response(K2, w)
    np.testing.assert_allclose(loop.response(loop.L, w), -K @ P, rtol=1e-12)
    np.testing.assert_allclose(loop.response(loop.L_out, w), -P @ K, rtol=1e-12)
    assert not np.allclose(-K @ P, -P @ K)  # the two differ on this plant


def test_loop_at_a_time_of_a_siso_loop_is_l():
    loop = _siso(3.0)
    w = np.array([0.2, 1.0, 20.0])
    np.testing.assert_allclose(loop.loop_at_a_time(0)(w), 3.0 * B / (_at(w) - A), rtol=1e-12)


def test_loop_at_a_time_closes_the_other_loop():
    loop = _mimo()
    w = np.array([0.5, 4.0])
    L = loop.response(loop.L, w)
    for i in range(2):
        o = 1 - i
        want = L[:, i, i] - L[:, i, o] * L[:, o, i] / (1.0 + L[:, o, o])
        np.testing.assert_allclose(loop.loop_at_a_time(i)(w), want, rtol=1e-12)


def test_sensitivity_peaks_of_a_siso_loop():
    k = 5.0
    loop = _siso(k)
    w = loop.grid()
    L = k * B / (_at(w) - A)
    S, T = 1.0 / (1.0 + L), L / (1.0 + L)
    s = loop.sensitivity()
    ks, kt = int(np.abs(S).argmax()), int(np.abs(T).argmax())
    assert s["Ms"] == pytest.approx(abs(S[ks]), rel=1e-9) and s["w_Ms"] == w[ks]
    assert s["Mt"] == pytest.approx(abs(T[kt]), rel=1e-9) and s["w_Mt"] == w[kt]
    assert ks == len(w) - 1 and kt == 0  # |S| peaks at the Nyquist end, |T| at low frequency


def test_sensitivity_peaks_of_a_mimo_loop_are_the_largest_singular_values():
    loop = _mimo()
    w = loop.grid()
    Lo = loop.response(loop.L_out, w)
    S = np.linalg.inv(np.eye(2) + Lo)
    ss = np.linalg.svd(S, compute_uv=False)[:, 0]
    st = np.linalg.svd(np.eye(2) - S, compute_uv=False)[:, 0]
    s = loop.sensitivity()
    assert s["Ms"] == pytest.approx(ss.max(), rel=1e-9) and s["w_Ms"] == w[ss.argmax()]
    assert s["Mt"] == pytest.approx(st.max(), rel=1e-9) and s["w_Mt"] == w[st.argmax()]


def test_singular_values_of_the_output_loop():
    loop = _mimo()
    w, sv = loop.singular_values()
    assert len(w) == 400 and sv.shape == (400, 2)
    np.testing.assert_allclose(w, loop.grid(400), rtol=0)
    Lo = loop.response(loop.L_out, w)
    np.testing.assert_allclose(sv, np.linalg.svd(Lo, compute_uv=False), rtol=1e-12)
    w3 = np.array([0.1, 1.0, 10.0])
    w_, sv3 = loop.singular_values(w3)
    np.testing.assert_array_equal(w_, w3)
    assert np.all(sv3[:, 0] >= sv3[:, 1])


@pytest.mark.parametrize("which", ["L", "L_out", "S", "T"])
def test_frd_of_each_response(which):
    loop = _mimo()
    w = np.array([0.3, 3.0, 20.0])
    fr = loop.frd(which, w)
    got = np.moveaxis(np.asarray(fr.frdata if hasattr(fr, "frdata") else fr.fresp), -1, 0)
    Lo = loop.response(loop.L_out, w)
    S = np.linalg.inv(np.eye(2) + Lo)
    want = {"L": loop.response(loop.L, w), "L_out": Lo, "S": S, "T": np.eye(2) - S}[which]
    np.testing.assert_allclose(got, want, rtol=1e-12)
    np.testing.assert_array_equal(fr.omega, w)


def test_frd_default_grid_and_refusal():
    loop = _siso(2.0)
    np.testing.assert_allclose(loop.frd().omega, loop.grid(800), rtol=1e-15)
    with pytest.raises(ValueError, match=r"^which='M': allowed L, L_out, S, T$"):
        loop.frd("M")


@pytest.mark.parametrize(("k", "stable"), [(10.0, True), (19.0, True), (21.0, False), (-0.5, True), (-1.5, False)])
def test_stable_is_the_closed_loop_pole_inside_the_unit_circle(k, stable):
    # u = -k y: the pole A - k B; |A - k B| < 1 for -1 < k < (1 + A)/B = 20.0..
    assert (abs(A - k * B) < 1.0) == stable
    assert _siso(k).stable() is stable


def _triple(k):
    return lambda w: k / (1j * np.asarray(w) + 1.0) ** 3


W = np.logspace(-3, 2, 3000)


def test_margins_of_the_triple_lag():
    k = 2.0
    m = margins_of(_triple(k), W)
    wgc = math.sqrt(k ** (2 / 3) - 1)
    pm = 180.0 - 3.0 * math.degrees(math.atan(wgc))
    assert m["gain_margin"] == pytest.approx(8.0 / k, rel=1e-9)
    assert m["w_phase_crossover"] == pytest.approx(math.sqrt(3.0), rel=1e-9)
    assert m["w_gain_crossover"] == pytest.approx(wgc, rel=1e-9)
    assert m["phase_margin"] == pytest.approx(pm, rel=1e-9)
    assert m["delay_margin"] == pytest.approx(math.radians(pm) / wgc, rel=1e-9)


def test_a_negative_phase_margin_of_an_unstable_loop():
    k = 10.0
    m = margins_of(_triple(k), W)
    wgc = math.sqrt(k ** (2 / 3) - 1)
    pm = 180.0 - 3.0 * math.degrees(math.atan(wgc))  # -7.6 deg: the phase is past -180
    assert pm < 0
    assert m["phase_margin"] == pytest.approx(pm, rel=1e-9)
    assert m["gain_margin"] == pytest.approx(0.8, rel=1e-9)
    assert m["delay_margin"] == pytest.approx(math.radians(pm) / wgc, rel=1e-9)


def test_no_gain_crossover_and_no_phase_crossover():
    m = margins_of(_triple(0.5), W)  # |L| <= 0.5
    assert (m["phase_margin"], m["w_gain_crossover"], m["delay_margin"]) == (math.inf, None, None)
    assert m["gain_margin"] == pytest.approx(16.0, rel=1e-9)
    m = margins_of(lambda w: 2.0 / (1j * np.asarray(w) + 1.0), W)  # phase above -90 deg
    assert (m["gain_margin"], m["w_phase_crossover"]) == (math.inf, None)
    assert m["w_gain_crossover"] == pytest.approx(math.sqrt(3.0), rel=1e-9)
    assert m["phase_margin"] == pytest.approx(180.0 - math.degrees(math.atan(math.sqrt(3.0))), rel=1e-9)


def test_a_crossing_of_the_positive_real_axis_is_no_phase_crossover():
    # L = 0.5 r(w) ((jw - 1)/(jw + 1))^4 with r real and positive (no phase): the phase
    # 4 pi - 8 atan w crosses the real axis at w = tan(k pi/8): at L < 0 for k = 1, 3 (phase
    # crossovers), at L > 0 for k = 2 (w = 1), where r = 3 makes |L| = 1.5, the gain nearest 1
    def f(w):
        w = np.asarray(w)
        r = 1.0 + 2.0 * np.exp(-20.0 * (w - 1.0) ** 2)
        return 0.5 * r * ((1j * w - 1.0) / (1j * w + 1.0)) ** 4

    m = margins_of(f, W)
    w1 = math.tan(math.pi / 8)
    assert m["w_phase_crossover"] == pytest.approx(w1, rel=1e-9)
    assert m["gain_margin"] == pytest.approx(1.0 / abs(f(np.array([w1]))[0]), rel=1e-9)


def test_the_smallest_of_several_margins_is_reported():
    # k e^{-s d}/(s + 1): the phase crosses -180 deg again and again, |L| falls: the first
    # crossing has the smallest gain margin; the log-distance picks the one nearest 1
    d = 2.0
    f = lambda w: 0.9 * np.exp(-1j * np.asarray(w) * d) / (1j * np.asarray(w) + 1.0)  # noqa: E731
    m = margins_of(f, np.logspace(-3, 1.3, 6000))
    w1 = m["w_phase_crossover"]
    # the first phase crossover solves w d + atan w = pi
    assert w1 * d + math.atan(w1) == pytest.approx(math.pi, rel=1e-9)
    assert m["gain_margin"] == pytest.approx(math.sqrt(1 + w1 * w1) / 0.9, rel=1e-9)
    # a gain of 3: 0.51 at the first crossing, 1.37 at the second (w d + atan w = 3 pi): the
    # margin nearest 1 in log is the second one's
    g = lambda w: 3.0 * np.exp(-1j * np.asarray(w) * d) / (1j * np.asarray(w) + 1.0)  # noqa: E731
    m = margins_of(g, np.logspace(-3, 1.3, 6000))
    w2 = m["w_phase_crossover"]
    assert w2 * d + math.atan(w2) == pytest.approx(3 * math.pi, rel=1e-9)
    assert m["gain_margin"] == pytest.approx(math.sqrt(1 + w2 * w2) / 3.0, rel=1e-9)


def test_margins_of_a_siso_loop_carry_python_controls():
    # one period of delay more: B/(z (z - A)) crosses -180 deg inside the grid
    P = control.ss(control.tf([B], [1.0, -A, 0.0], TS))
    loop = Loop(P, control.ss([], [], [], [[-4.0]], TS), TS, ("u",), ("y",))
    (m,) = loop.margins()
    assert m["input"] == "u"
    gm, pm, _, wpc, wgc, _ = control.stability_margins(4.0 * control.tf([B], [1.0, -A, 0.0], TS))
    pc = m["python_control"]
    assert pc == pytest.approx(
        {"gain_margin": gm, "phase_margin": pm, "w_phase_crossover": wpc, "w_gain_crossover": wgc}
    )
    assert m["gain_margin"] == pytest.approx(gm, rel=1e-6) and m["phase_margin"] == pytest.approx(pm, rel=1e-6)
    assert m["w_phase_crossover"] == pytest.approx(wpc, rel=1e-6)
    # a 2 x 2 loop: one entry per input, no python-control figures
    ms = _mimo().margins()
    assert [x["input"] for x in ms] == ["u1", "u2"] and all("python_control" not in x for x in ms)


def test_crossings_in_the_last_interval_of_the_grid():
    # 2/(s + 1) crosses |L| = 1 at sqrt(3) = 1.732, between the grid's last two points; the
    # triple lag 0.5/(s + 1)^3 crosses -180 deg at sqrt(3) there too
    w = np.array([0.5, 1.0, 1.5, 1.7, 1.75])
    m = margins_of(lambda x: 2.0 / (1j * np.asarray(x) + 1.0), w)
    assert m["w_gain_crossover"] == pytest.approx(math.sqrt(3.0), rel=1e-9)
    m = margins_of(_triple(0.5), w)
    assert m["w_phase_crossover"] == pytest.approx(math.sqrt(3.0), rel=1e-9)
    assert m["gain_margin"] == pytest.approx(16.0, rel=1e-9)
    # and in the first interval
    w0 = np.array([1.7, 1.75, 2.0, 3.0])
    assert margins_of(_triple(0.5), w0)["w_phase_crossover"] == pytest.approx(math.sqrt(3.0), rel=1e-9)


def test_a_phase_crossover_between_samples_of_either_sign_of_the_real_part():
    # 0.5 e^{-jw} on a coarse grid, 100 deg then 280 deg of lag: the real part is negative at the
    # first point and positive at the second, and the curve crosses the negative real axis at pi
    w = np.radians([100.0, 280.0])
    m = margins_of(lambda x: 0.5 * np.exp(-1j * np.asarray(x)), w)
    assert m["w_phase_crossover"] == pytest.approx(math.pi, rel=1e-12)
    assert m["gain_margin"] == pytest.approx(2.0, rel=1e-12)
    # the mirror image, in the grid's second interval: positive real part first, negative second
    w = np.radians([10.0, 80.0, 260.0])
    m = margins_of(lambda x: 0.5 * np.exp(-1j * np.asarray(x)), w)
    assert m["w_phase_crossover"] == pytest.approx(math.pi, rel=1e-12)


@pytest.mark.parametrize("squeeze", [True, False])
def test_responses_keep_their_shape_under_python_controls_squeeze_setting(squeeze):
    # python-control's squeeze_frequency_response=True returns a one-input system's response
    # as (out, len(w)): the loop's responses are (len(w), out, in) all the same
    loop = _mimo()
    w = np.array([0.3, 2.0, 9.0])
    old = control.config.defaults["control.squeeze_frequency_response"]
    try:
        control.set_defaults("control", squeeze_frequency_response=squeeze)
        shapes = [loop.response(s, w).shape for s in (P2, P2[:, 0], P2[0, :], P2[1, 0])]
        col = loop.response(P2[:, 1], w)[:, :, 0]
    finally:
        control.set_defaults("control", squeeze_frequency_response=old)
    assert shapes == [(3, 2, 2), (3, 2, 1), (3, 1, 2), (3, 1, 1)]
    np.testing.assert_allclose(col, loop.response(P2, w)[:, :, 1], rtol=1e-12)


@pytest.mark.parametrize("pole", [1.0, -1.0])
def test_a_closed_loop_pole_on_the_unit_circle_is_not_stable(pole):
    # no feedback (K = 0) on a plant with its pole exactly on the circle: the closed loop keeps it
    P = control.ss([[pole]], [[1.0]], [[1.0]], [[0.0]], TS)
    assert not Loop(P, control.ss([], [], [], [[0.0]], TS), TS, ("u",), ("y",)).stable()
    P = control.ss([[0.999 * pole]], [[1.0]], [[1.0]], [[0.0]], TS)
    assert Loop(P, control.ss([], [], [], [[0.0]], TS), TS, ("u",), ("y",)).stable()


def test_a_two_input_one_output_loop_has_no_python_control_margins():
    # P: 1 x 2, K: 2 x 1; L = -K P is 2 x 2 (python-control's SISO margins do not apply)
    P = P2[0, :]
    K = control.ss([], [], [], [[-1.0], [-0.5]], TS)
    ms = Loop(P, K, TS, ("u1", "u2"), ("y1",)).margins()
    assert [m["input"] for m in ms] == ["u1", "u2"] and all("python_control" not in m for m in ms)
