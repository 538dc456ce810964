"""The cylinder kernels of :mod:`looplab.plants.fluid_power.cylinder` against closed forms: the
chambers' pressure under the bulk modulus (a sealed chamber compressed by the piston at constant
speed: ``p = p_0 - beta ln(V / V_0)``; a constant flow into a fixed volume: ``p_0 + beta Q t / V``),
the friction and end-stop laws and Merritt's omega_h and zeta_h, each typed from the module
docstring with every argument a different number."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from looplab.plants.fluid_power.cylinder import (
    chamber_rate_a,
    chamber_rate_b,
    end_stop_force,
    friction_force,
    hydraulic_damping,
    natural_frequency,
)

# every argument its own value, so that a swapped or dropped term shows
Y, V, PA, PB, QA, QB = 0.07, 0.013, 31e5, 17e5, 2.3e-5, -1.1e-5
AA, AB, VA0, VB0, STROKE, BETA, CI = 2.0e-4, 1.2e-4, 1.3e-5, 0.7e-5, 0.2, 1.4e9, 3.0e-12


def test_chamber_rates_are_the_docstrings():
    want_a = BETA / (VA0 + AA * Y) * (QA - AA * V - CI * (PA - PB))
    want_b = BETA / (VB0 + AB * (STROKE - Y)) * (QB + AB * V + CI * (PA - PB))
    assert chamber_rate_a(Y, V, PA, PB, QA, AA, VA0, BETA, CI) == pytest.approx(want_a, rel=1e-14)
    assert chamber_rate_b(Y, V, PA, PB, QB, AB, VB0, STROKE, BETA, CI) == pytest.approx(want_b, rel=1e-14)


def test_sealed_chambers_under_the_bulk_modulus_follow_the_log_of_the_volume():
    """No flow, no leakage, the piston driven at v from y_0: dp/dt = -beta A v / V(y) integrates
    to p_A = p_0 - beta ln(V_A(t) / V_A(0)) and p_B = p_0 + beta ln(V_B(0) / V_B(t))."""
    v, y0, p0, t_end = 0.05, 0.02, 20e5, 0.4

    def rhs(t, z):
        y = y0 + v * t
        return [
            chamber_rate_a(y, v, z[0], z[1], 0.0, AA, VA0, BETA, 0.0),
            chamber_rate_b(y, v, z[0], z[1], 0.0, AB, VB0, STROKE, BETA, 0.0),
        ]

    t = np.linspace(0.0, t_end, 9)
    sol = solve_ivp(rhs, (0.0, t_end), [p0, p0], t_eval=t, rtol=1e-11, atol=1e-3, method="DOP853")
    y = y0 + v * t
    va, vb = VA0 + AA * y, VB0 + AB * (STROKE - y)
    want_a = p0 - BETA * np.log(va / va[0])
    want_b = p0 + BETA * np.log(vb[0] / vb)
    assert np.max(np.abs(sol.y[0] - want_a)) < 1e-6 * BETA
    assert np.max(np.abs(sol.y[1] - want_b)) < 1e-6 * BETA
    # the stiffness: a small stroke dy changes p_A by beta A_A dy / V_A
    assert want_a[-1] < p0 < want_b[-1]


def test_constant_flow_into_a_held_piston_and_the_leakage_between_chambers():
    # v = 0: dp_A/dt = beta / V_A (Q_A - C_i (p_A - p_B)), the leak leaves A and enters B
    va, vb = VA0 + AA * Y, VB0 + AB * (STROKE - Y)
    assert chamber_rate_a(Y, 0.0, PA, PA, QA, AA, VA0, BETA, CI) == pytest.approx(BETA * QA / va, rel=1e-14)
    assert chamber_rate_b(Y, 0.0, PB, PB, QB, AB, VB0, STROKE, BETA, CI) == pytest.approx(BETA * QB / vb, rel=1e-14)
    leak = CI * (PA - PB)
    assert chamber_rate_a(Y, 0.0, PA, PB, 0.0, AA, VA0, BETA, CI) == pytest.approx(-BETA * leak / va, rel=1e-14)
    assert chamber_rate_b(Y, 0.0, PA, PB, 0.0, AB, VB0, STROKE, BETA, CI) == pytest.approx(BETA * leak / vb, rel=1e-14)


def _friction(v, b, fc, fs, vs, veps):
    """The module docstring's law, typed."""
    return b * v + (fc + (fs - fc) * math.exp(-((v / vs) ** 2))) * math.tanh(v / veps)


@pytest.mark.parametrize("v", [0.0, 1e-5, -3e-4, 0.004, -0.02, 0.3])
def test_friction_is_viscous_coulomb_and_stribeck(v):
    b, vs, veps = 150.0, 0.01, 1e-4
    # each level alone, both, and levels of 1 N (Coulomb only: the friction falls to 0 at rest)
    for fc, fs in ((12.0, 20.0), (0.0, 20.0), (12.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)):
        want = _friction(v, b, fc, fs, vs, veps)
        assert friction_force(v, b, fc, fs, vs, veps) == pytest.approx(want, rel=1e-13, abs=1e-15), (fc, fs)
        # no Stribeck velocity (0 or below, the docstring): the Coulomb level, smoothed
        for no_vs in (0.0, -0.01):
            want = b * v + fc * math.tanh(v / veps)
            assert friction_force(v, b, fc, fs, no_vs, veps) == pytest.approx(want, rel=1e-13, abs=1e-15)
    # no dry friction: viscous only
    assert friction_force(v, b, 0.0, 0.0, vs, veps) == b * v


def test_end_stops_push_back_only_past_an_end():
    ks, cs, stroke = 2e7, 3e4, 0.2
    assert end_stop_force(-0.001, -0.05, stroke, ks, cs) == pytest.approx(ks * 0.001 + cs * 0.05, rel=1e-14)
    assert end_stop_force(-0.001, 0.05, stroke, ks, cs) == pytest.approx(ks * 0.001, rel=1e-14)  # leaving: no damper
    assert end_stop_force(0.201, 0.05, stroke, ks, cs) == pytest.approx(-ks * 0.001 - cs * 0.05, rel=1e-9)
    assert end_stop_force(0.201, -0.05, stroke, ks, cs) == pytest.approx(-ks * 0.001, rel=1e-9)
    # at the ends themselves and between them: no force, whatever the velocity
    for y in (0.0, 0.1, stroke):
        for v in (-0.05, 0.0, 0.05):
            assert end_stop_force(y, v, stroke, ks, cs) == 0.0


def test_natural_frequency_and_damping_are_merritts():
    beta, mass, a, vt, kce, b = 1.3e9, 2.5, 2.0e-4, 5.0e-5, 4.0e-12, 180.0
    # symmetric, centred: sqrt(4 beta A^2 / (V_t M))
    assert natural_frequency(beta, mass, a, a, vt / 2, vt / 2) == pytest.approx(
        math.sqrt(4 * beta * a * a / (vt * mass)), rel=1e-14
    )
    # asymmetric: sqrt(beta / M (A_A^2 / V_A + A_B^2 / V_B))
    assert natural_frequency(beta, mass, AA, AB, 3e-5, 1e-5) == pytest.approx(
        math.sqrt(beta / mass * (AA**2 / 3e-5 + AB**2 / 1e-5)), rel=1e-14
    )
    want = kce / a * math.sqrt(beta * mass / vt) + b / (4 * a) * math.sqrt(vt / (beta * mass))
    assert hydraulic_damping(beta, mass, a, vt, kce, b) == pytest.approx(want, rel=1e-14)
