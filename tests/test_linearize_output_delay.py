"""A linearised plant's output dead times in its frequency response and its sampled form.

Output ``i`` delayed by ``theta_i`` multiplies row ``i`` of the transfer matrix by the exact
factor ``e^{-j w theta_i}``: the reference here is that closed form on the typed transfer
matrix, ``G_ij(s) = k_ij e^{-s tau_ij} / (T_ij s + 1)`` with the input dead time ``tau_j``,
and, for the sampled plant, python-control's zero-order-hold sampling of the delay-free
part times ``z^{-q_i}`` (``theta_i = q_i Ts``).
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from looplab.analysis.linearize import LinearPlant, linearize_plant
from looplab.engine.system import SystemPlant
from looplab.plants.lti import lti_mimo_deriv, lti_mimo_output, pack_lti

K = np.array([[2.0, -0.5], [1.5, 3.0]])
T = np.array([[1.0, 4.0], [0.5, 2.0]])
IN_DELAY = (0.3, 0.0)
OUT_DELAY = (0.4, 1.2)  # whole periods of TS below
TS = 0.2
W = np.array([0.05, 0.3, 1.0, 2.5, 7.0])


def _realisation():
    """A diagonal realisation of the four lags, each with its own state: channel c = input c."""
    A = np.diag(-1.0 / T.ravel())  # states x_ij for (0,0), (0,1), (1,0), (1,1)
    B = np.zeros((4, 2))
    C = np.zeros((2, 4))
    for i in range(2):
        for j in range(2):
            s = 2 * i + j
            B[s, j] = 1.0 / T[i, j]
            C[i, s] = K[i, j]
    return A, B, C, np.zeros((2, 2))


def _lp(out_delay=OUT_DELAY, in_delay=IN_DELAY):
    A, B, C, D = _realisation()
    return LinearPlant(
        A=A,
        B=B,
        C=C,
        D=D,
        src=(0, 1),
        delay=in_delay,
        output_delay=out_delay,
        x0=np.zeros(4),
        u0=np.zeros(2),
        y0=np.zeros(2),
        inputs=("u1", "u2"),
        outputs=("y1", "y2"),
        states=("x00", "x01", "x10", "x11"),
    )


def _closed_form(w, out_delay=OUT_DELAY, in_delay=IN_DELAY):
    G = np.zeros((len(w), 2, 2), dtype=complex)
    for i in range(2):
        for j in range(2):
            G[:, i, j] = K[i, j] / (T[i, j] * 1j * w + 1) * np.exp(-1j * w * (in_delay[j] + out_delay[i]))
    return G


def test_frequency_response_has_the_exact_output_delay_factor():
    G = _lp().frequency_response(W)
    np.testing.assert_allclose(G, _closed_form(W), rtol=1e-12, atol=1e-14)
    # the python-control FRD carries the same numbers
    frd = _lp().frd(W)
    np.testing.assert_allclose(np.moveaxis(frd.frdata, -1, 0), _closed_form(W), rtol=1e-12, atol=1e-14)


def test_output_delay_is_a_pure_phase_per_output_row():
    """Against the same plant without output delays: row i turns by ``-w theta_i`` exactly and
    keeps its gain."""
    G = _lp().frequency_response(W)
    G0 = _lp(out_delay=(0.0, 0.0)).frequency_response(W)
    for i, th in enumerate(OUT_DELAY):
        np.testing.assert_allclose(G[:, i, :], G0[:, i, :] * np.exp(-1j * W * th)[:, None], rtol=1e-12)
        np.testing.assert_allclose(np.abs(G[:, i, :]), np.abs(G0[:, i, :]), rtol=1e-12)
        # the phase lag, modulo a turn, is w theta_i
        lag = np.angle(G0[:, i, :] / G[:, i, :])
        np.testing.assert_allclose(lag, np.angle(np.exp(1j * W * th))[:, None] * np.ones((1, 2)), atol=1e-12)


def test_linearize_plant_keeps_a_system_plants_output_delay():
    """Through the engine's linearisation: a SystemPlant with output and input dead times."""
    A, B, C, D = _realisation()
    plant = SystemPlant(
        lti_mimo_deriv,
        lti_mimo_output,
        pack_lti(A, B, None, C, D),
        np.zeros(4),
        ("x00", "x01", "x10", "x11"),
        ("u1", "u2"),
        ("y1", "y2"),
        channels=((0, IN_DELAY[0]), (1, IN_DELAY[1])),
        output_delay=OUT_DELAY,
    )
    lin = linearize_plant(plant, x0=np.zeros(4), u0=np.zeros(2))
    assert lin.output_delay == OUT_DELAY
    np.testing.assert_allclose(lin.frequency_response(W), _closed_form(W), rtol=1e-6)


def test_sampled_plant_delays_each_output_by_whole_periods():
    """``discretize``: python-control's ZOH sampling of the delay-free lags (the input dead
    time 0.3 s = 1.5 periods needs the exact split, so it is left at 0 here) with the output
    delays as ``z^{-q_i}``, compared on the unit circle."""
    lp = _lp(in_delay=(0.0, 0.0))
    Pd = lp.discretize(TS)
    z = np.exp(1j * W * TS)
    for i in range(2):
        q = int(round(OUT_DELAY[i] / TS))
        for j in range(2):
            gd = ct.sample_system(ct.tf([K[i, j]], [T[i, j], 1.0]), TS, method="zoh")
            want = np.array([complex(gd(zk)) * zk ** (-q) for zk in z])
            got = np.array([complex(np.asarray(Pd(zk))[i, j]) for zk in z])
            np.testing.assert_allclose(got, want, rtol=1e-10)
    # and in time: output i's step response is the sampled lag, q_i periods late
    k = np.arange(25)
    _, y = ct.step_response(Pd, T=k * TS)
    for i in range(2):
        q = int(round(OUT_DELAY[i] / TS))
        for j in range(2):
            t_eff = (k - q) * TS
            exact = np.where(t_eff > 0, K[i, j] * (1 - np.exp(-np.clip(t_eff, 0, None) / T[i, j])), 0.0)
            np.testing.assert_allclose(y[i, j], exact, atol=1e-12)


def test_a_fractional_output_delay_is_refused_when_sampling():
    with pytest.raises(ValueError, match="output_delay of y2"):
        _lp(out_delay=(0.4, 0.5), in_delay=(0.0, 0.0)).discretize(TS)
