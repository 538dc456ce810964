"""The generic PID's exact derivative filter (``dfilter="exact"``) against python-control.

The derivative is a backward difference through the first-order filter ``1/(Tf s + 1)``
discretised exactly: the filter's discrete pole is ``exp(-Ts/Tf)``, the pole of the
zero-order-hold (equivalently the step-invariant, "exact") sampling of ``1/(Tf s + 1)``,
which python-control's ``sample_system(..., method="zoh")`` computes independently (a
matrix exponential). The CTC paper's Table 3 (seed 0: "PID with nonlinear feedforward")
prints its D-channel filter as ``T_D = 0.0079`` s at ``Delta t = 0.008`` s: that pair is
among the cases.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest

from looplab.controllers.pid import PID, PIDController

#: (Ts, Tf), s; the last is Table 3 of the CTC paper (Delta t = 0.008, T_D = 0.0079)
CASES = [(0.05, 0.005), (0.05, 0.02), (0.01, 0.1), (0.1, 0.05), (0.002, 0.0011), (0.008, 0.0079)]


def _zoh_filter_pole(Ts, Tf):
    d = ct.sample_system(ct.tf([1.0], [Tf, 1.0]), Ts, method="zoh")
    (p,) = np.asarray(ct.poles(d), dtype=complex)
    assert abs(p.imag) < 1e-15
    return float(p.real)


@pytest.mark.parametrize("Ts, Tf", CASES)
def test_the_exact_filter_has_the_zoh_pole_of_python_control(Ts, Tf):
    pid = PID(kp=0.0, ki=0.0, kd=1.0, Ts=Ts, Tf=Tf, dfilter="exact")
    want = _zoh_filter_pole(Ts, Tf)
    # the controller's own discrete transfer function: derivative a (z - 1) / (Ts (z - (1 - a)))
    poles = np.asarray(ct.poles(pid.transfer_function()), dtype=complex)
    assert len(poles) == 1
    assert poles[0].real == pytest.approx(want, rel=1e-12, abs=1e-15)
    # the filter coefficient is one minus that pole
    assert pid.filter_coefficient() == pytest.approx(1.0 - want, rel=1e-12)


@pytest.mark.parametrize("Ts, Tf", CASES)
def test_the_exact_filter_steps_like_the_sampled_continuous_filter(Ts, Tf):
    """A unit ramp of the error gives the backward difference 1 at every period from the
    first; through the exact filter the derivative term is the continuous filter's step
    response 1 - exp(-t/Tf) sampled one period ahead (the current sample enters), i.e.
    python-control's ZOH step response shifted by one sample."""
    n = 30
    c = PIDController(PID(kp=0.0, ki=0.0, kd=1.0, Ts=Ts, Tf=Tf, dfilter="exact"))
    c(setpoint=0.0, measurement=0.0)  # e_0 = 0 starts the difference (no kick)
    d = np.array([c(setpoint=k * Ts, measurement=0.0) for k in range(1, n + 1)])
    k = np.arange(1, n + 1)
    closed = 1.0 - np.exp(-k * Ts / Tf)
    np.testing.assert_allclose(d, closed, rtol=1e-12, atol=1e-14)
    _, zoh = ct.step_response(ct.sample_system(ct.tf([1.0], [Tf, 1.0]), Ts, method="zoh"), T=np.arange(n + 1) * Ts)
    np.testing.assert_allclose(d, np.ravel(zoh)[1:], rtol=1e-10, atol=1e-12)


def test_table3_filter_is_not_the_backward_difference():
    """At Table 3's 8 ms / 7.9 ms the two discretisations differ by far more than 10 %
    (a = 0.637 exact, 0.503 backward): the exact one is what ``dfilter="exact"`` gives."""
    Ts, Tf = 0.008, 0.0079
    a_exact = PID(kp=1.0, kd=0.37, Ts=Ts, Tf=Tf, dfilter="exact").filter_coefficient()
    a_back = PID(kp=1.0, kd=0.37, Ts=Ts, Tf=Tf, dfilter="backward").filter_coefficient()
    assert a_exact == pytest.approx(1.0 - math.exp(-Ts / Tf), rel=1e-15)
    assert a_back == pytest.approx(Ts / (Tf + Ts), rel=1e-15)
    assert a_exact / a_back > 1.2
