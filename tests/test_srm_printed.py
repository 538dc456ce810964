"""The SRM speed loop of book chapter 4 with its printed parameters, against closed forms.

Sect. 6.1 (seed 1) prints, verbatim: "k_c=45, T=0.5ms, k_u=22.45, J=1kg·m², B=1, k_n=1,
T_omega=1.5 ms, k_omega=0.05. The initial values of the three parameters in C-PID are
K_p=5, K_i=7, K_d=2." Those are typed here. The plant's equations (Eqs. 14-17, the literal
reading of Eq. 16)::

    T U_s' = k_c T u - U_s,   J w' = k_u U_s - (B + k_w) w - T_L,   T_w w_m' = k_n w - w_m

are cascades of first-order lags, whose step responses have closed forms: a load step T_L
gives ``w = -T_L/(B + k_w) (1 - e^{-t/tau_1})``, ``tau_1 = J/(B + k_w)``, and the measured
``w_m`` that through the lag ``T_w``; a command step gives ``U_s = k_c T (1 - e^{-t/T})``.
The module's state derivative is integrated (scipy, tight tolerances) and compared.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from looplab.controllers.fpid import FPIDParams
from looplab.plants.srm import SRMParams, srm_plant

KC, T, KU, J, B, KN, TW, KW = 45.0, 0.5e-3, 22.45, 1.0, 1.0, 1.0, 1.5e-3, 0.05
TIMES = np.array([0.5e-3, 1e-3, 2e-3, 3e-3, 5e-3, 1e-2, 3e-2, 0.1, 0.5, 1.0, 3.0, 6.0])


def test_defaults_are_the_printed_values():
    p = SRMParams()
    assert (p.kc, p.T, p.ku, p.J, p.B, p.kn, p.Tw, p.kw) == (KC, T, KU, J, B, KN, TW, KW)
    assert p.inverter == "literal"
    f = FPIDParams()
    assert (f.kp0, f.ki0, f.kd0) == (5.0, 7.0, 2.0)


def _run(u: float, load: float, x0=(0.0, 0.0, 0.0)):
    plant = srm_plant()
    assert plant.states == ("U_s", "omega", "omega_m")

    def f(t, x):
        dx = np.zeros(3)
        plant.deriv(x, np.array([u]), np.array([load]), plant.params, dx)
        return dx

    sol = solve_ivp(f, (0.0, TIMES[-1]), np.array(x0, float), method="Radau", t_eval=TIMES, rtol=1e-11, atol=1e-12)
    assert sol.success
    return sol.y


def _cascade(t, gain, t1, t2):
    """Unit step through ``gain / ((t1 s + 1)(t2 s + 1))``."""
    return gain * (1 - (t1 * np.exp(-t / t1) - t2 * np.exp(-t / t2)) / (t1 - t2))


def test_load_step_is_the_closed_form_first_order_response():
    TL = 50.0
    Us, w, wm = _run(0.0, TL)
    tau1 = J / (B + KW)
    np.testing.assert_array_equal(Us, 0.0)
    np.testing.assert_allclose(w, -TL / (B + KW) * (1 - np.exp(-TIMES / tau1)), rtol=1e-7)
    np.testing.assert_allclose(wm, -TL * KN / (B + KW) * _cascade(TIMES, 1.0, tau1, TW), rtol=1e-6)


def test_measured_speed_lags_by_the_printed_T_omega():
    """From a spinning start with the drive off, ``w = w0 e^{-t/tau_1}`` and
    ``w_m = k_n w0 tau_1/(tau_1 - T_w) (e^{-t/tau_1} - e^{-t/T_w})``: the first milliseconds
    of ``w_m`` are set by T_omega."""
    w0 = 100.0
    _, w, wm = _run(0.0, 0.0, x0=(0.0, w0, 0.0))
    tau1 = J / (B + KW)
    np.testing.assert_allclose(w, w0 * np.exp(-TIMES / tau1), rtol=1e-7)
    want = KN * w0 * tau1 / (tau1 - TW) * (np.exp(-TIMES / tau1) - np.exp(-TIMES / TW))
    np.testing.assert_allclose(wm, want, rtol=1e-6)
    # the 63 % point of the first rise is T_omega (to the slow decay's first order)
    assert wm[2] / (KN * w0) == pytest.approx(1 - math.exp(-2e-3 / TW), rel=5e-3)


def test_command_step_is_the_inverter_lag_and_the_mechanics():
    Us, w, _ = _run(1.0, 0.0)
    tau1 = J / (B + KW)
    np.testing.assert_allclose(Us, KC * T * (1 - np.exp(-TIMES / T)), rtol=1e-7)
    np.testing.assert_allclose(w, _cascade(TIMES, KC * T * KU / (B + KW), tau1, T), rtol=1e-6)


def test_transfer_functions_are_the_closed_forms():
    Gu, GL, Gw = SRMParams().transfer()
    s = 1j * np.array([0.1, 1.0, 30.0, 700.0, 3000.0])
    np.testing.assert_allclose(
        [complex(Gu(si)) for si in s], KC * T * KU / ((1 + T * s) * (J * s + B + KW)), rtol=1e-12
    )
    np.testing.assert_allclose([complex(GL(si)) for si in s], -1 / (J * s + B + KW), rtol=1e-12)
    np.testing.assert_allclose([complex(Gw(si)) for si in s], KN / (1 + TW * s), rtol=1e-12)
