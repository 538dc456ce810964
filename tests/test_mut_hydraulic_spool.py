"""The chapter-10 rig's spool (:mod:`looplab.plants.hydraulic_cylinder.model`, fluid-power model)
where test_mut_fluid_model.py does not look: a slow second-order spool (omega_n below 1 rad/s, a
long 0-100 % step time is a valid data sheet value) still lags, with omega_n from the 5 % settling
time of the closed-form step response found here by scipy's brentq; and the right-hand side writes
every entry of its derivative whatever the buffer held before (a caller's integrator may hand it
scratch that is not zeros), each spool reading against its lag typed again."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from looplab.plants.hydraulic_cylinder.model import HydraulicCylinderParams, hydraulic_cylinder_plant


def _settling_time_at_unit_wn(zeta: float) -> float:
    """The 5 % settling time of wn^2 / (s^2 + 2 zeta wn s + wn^2) at wn = 1, zeta < 1 with an
    overshoot exp(-zeta pi / sqrt(1 - zeta^2)) under 5 %: then the response last leaves the band
    on its first rise through 0.95 (the closed-form step response, Ogata's)."""
    wd = math.sqrt(1 - zeta * zeta)
    assert math.exp(-zeta * math.pi / wd) < 0.05
    step = lambda t: 1 - math.exp(-zeta * t) * (math.cos(wd * t) + zeta / wd * math.sin(wd * t))  # noqa: E731
    return brentq(lambda t: step(t) - 0.95, 1e-3, math.pi / wd, xtol=1e-15)


def _rhs(plant, x, u, f, fill):
    dx = np.full(len(x), fill)
    plant.deriv(np.asarray(x, float), np.array([u]), np.array([f]), plant.params, dx)
    return dx


# x_v, y, v, p_A, p_B: spool open, piston moving, chambers loaded; the spool's velocity after them
X = [0.3, 0.08, 0.02, 35e5, 28e5]
U, F = 6.5, 20.0


def test_a_slow_second_order_spool_still_lags():
    # 10 s from 0 to 100 %: omega_n = T_1(0.7) / 10 s, about 0.29 rad/s
    p = HydraulicCylinderParams(model="fluid-power", spool="second-order", t_step=10.0)
    wn = _settling_time_at_unit_wn(0.7) / 10.0
    assert wn < 1.0
    xd = -0.4
    dx = _rhs(hydraulic_cylinder_plant(p), X + [xd], U, F, 0.0)
    assert dx[0] == xd  # the spool's position moves at its velocity state
    assert dx[5] == pytest.approx(wn * wn * (U / 10.0 - X[0]) - 2 * 0.7 * wn * xd, rel=1e-12)
    assert dx[1] == X[2]


# (the parameters, the spool entries of the derivative at X (+ [xd]) typed: first order
# (c - x) / tau, no lag 0 (the spool is the command), second order [xd, wn^2 (c - x) - 2 zeta wn xd])
C = U / 10.0
WN = _settling_time_at_unit_wn(0.7) / 0.060
SPOOLS = [
    ({}, {0: (C - X[0]) / 0.020}),
    ({"spool_tau": 0.0}, {0: 0.0}),
    ({"spool": "second-order"}, {0: -0.4, 5: WN * WN * (C - X[0]) - 2 * 0.7 * WN * -0.4}),
    ({"spool": "second-order", "t_step": 0.0}, {0: 0.0, 5: 0.0}),
]


@pytest.mark.parametrize("kw, spool", SPOOLS)
def test_the_derivative_is_written_whole_whatever_the_buffer_held(kw, spool):
    p = HydraulicCylinderParams(model="fluid-power", **kw)
    plant = hydraulic_cylinder_plant(p)
    x = X + ([-0.4] if len(plant.x0) == 6 else [])
    for fill in (np.nan, 7.0):
        dx = _rhs(plant, x, U, F, fill)
        assert np.all(np.isfinite(dx)) and dx[1] == X[2]
        for i, want in spool.items():
            assert dx[i] == pytest.approx(want, rel=1e-12, abs=0.0), (kw, fill, i)
