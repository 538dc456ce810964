"""pidtune's crossover against the exact one it approximates on its grid.

For a PI on a FOPDT ``e^{-theta s}/(T s + 1)`` the plant's phase at ``w`` is
``-atan(w T) - w theta``; the PI must add ``phi = -180 deg + pm - arg P``, and ``ti_ratio``
(wc Ti <= 3) asks ``tan(-phi) >= 1/3``. The phase falls with ``w``, so the largest admissible
crossover is where ``arg P(j w*) = -180 deg + pm + atan(1/3)``, found here by brentq on that
closed form. pidtune scans a log grid of ``n_grid / 5`` (80) points a decade from the fastest
down, so its crossover lies at most one grid step (1/80 decade) below ``w*``; there
``|L(j wc)| = 1`` and ``wc Ti = 3`` within the step.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from looplab.tuning import pid_rules as R


@pytest.mark.parametrize(("T", "theta", "pm"), [(10.0, 0.1, 60.0), (3.0, 0.02, 45.0), (20.0, 0.3, 50.0)])
def test_pidtune_crossover_is_within_one_eightieth_of_a_decade_below_the_exact_one(T, theta, pm):
    target = -math.pi + math.radians(pm) + math.atan(1.0 / 3.0)
    w_star = brentq(lambda w: -math.atan(w * T) - w * theta - target, 1e-6, 1e3, xtol=1e-15)
    plant = R.SisoPlant((1.0,), (T, 1.0), theta)
    g = R.pidtune(plant, "PI", phase_margin=pm)
    wc = g.model["wc"]
    assert 0.0 <= math.log10(w_star / wc) <= 1.0 / 80.0
    # the gain crossover is at wc: |P C| = 1 there, C = kp (1 + 1/(j w Ti))
    P = 1.0 / complex(1.0, wc * T)  # |e^{-j w theta}| = 1
    C = g.kp * (1.0 + 1.0 / (1j * wc * g.Ti))
    assert abs(P * C) == pytest.approx(1.0, rel=1e-12)
    assert wc * g.Ti <= 3.0 and wc * g.Ti == pytest.approx(3.0, rel=0.05)


def test_fit_fopdt_of_a_response_that_crosses_both_levels_in_its_first_sample():
    # 2 e^{-0.3 s}/(0.5 s + 1) sampled every 1 s from t = 0: y(1) is already 86 % of the final
    # value, so the two-point start interpolates both crossings between t = 0 and t = 1
    t = np.arange(20.0)
    y = np.where(t > 0.3, 2.0 * (1.0 - np.exp(-(t - 0.3) / 0.5)), 0.0)
    m = R.fit_fopdt(t, y)
    assert m.k == pytest.approx(2.0, rel=1e-6)
    assert m.T == pytest.approx(0.5, rel=1e-6)
    assert m.theta == pytest.approx(0.3, rel=1e-6)


def test_pidtunes_grid_tops_out_at_100_times_the_fastest_corner():
    # 1/(s + 1) under PI: the phase stays above -90 deg, every crossover is admissible (the PI
    # adds -30 deg at most, wc Ti = 1/tan(30 deg) < 3): the docstring's top of the grid wins
    g = R.pidtune(R.SisoPlant((1.0,), (1.0, 1.0)), "PI")
    assert g.model["wc"] == 100.0
    P = R.SisoPlant((1.0,), (0.5, 1.0))  # corner 2 rad per time unit
    assert R.pidtune(P, "PI").model["wc"] == pytest.approx(200.0, rel=1e-12)


def test_loop_frds_default_grid():
    # corners 1 and 100: from 1e-4 to 1e5, nine decades of 3000/7 points
    P = R.SisoPlant((1.0,), tuple(np.polymul([1.0, 1.0], [0.01, 1.0])))
    f = R.loop_frd(P, R.PIDGains(1.0, 0.5))
    assert len(f.omega) == int(3000 / 7 * 9) == 3857
    assert f.omega[0] == pytest.approx(1e-4, rel=1e-12) and f.omega[-1] == pytest.approx(1e5, rel=1e-12)
    # one corner: seven decades, the floor of 3000 points
    assert len(R.loop_frd(R.SisoPlant((1.0,), (1.0, 1.0)), R.PIDGains(1.0, 0.5)).omega) == 3000


def test_step_is_the_docstrings_interpolation_of_the_exact_lag():
    # 1/(2 s + 1) e^{-0.5 s} on 1500 samples: python-control's response on max(4001, 4 x 1500)
    # equally spaced points, interpolated; the lag's exact response 1 - e^{-t/2} on that grid
    t = np.linspace(0.0, 5.0, 1500)
    P = R.SisoPlant((1.0,), (2.0, 1.0), 0.5)
    tt = np.clip(t - 0.5, 0.0, None)
    grid = np.linspace(0.0, tt.max(), 6000)
    want = np.interp(tt, grid, 1.0 - np.exp(-grid / 2.0))
    assert np.abs(P.step(t) - want).max() < 1e-11
    # a short record uses the 4001-point floor
    t2 = np.linspace(0.0, 5.0, 50)
    tt2 = np.clip(t2 - 0.5, 0.0, None)
    g2 = np.linspace(0.0, tt2.max(), 4001)
    assert np.abs(P.step(t2) - np.interp(tt2, g2, 1.0 - np.exp(-g2 / 2.0))).max() < 1e-11


@pytest.mark.parametrize(("off", "accepted"), [(0.9, True), (-0.9, True), (1.5, False), (-1.5, False)])
def test_pidtune_accepts_a_crossover_only_with_its_margin_within_one_degree(monkeypatch, off, accepted):
    # the docstring's acceptance: the loop's exact phase margin within 1 deg of the target. The
    # design puts the margin at the target exactly, so no plant at hand reports one 1-2 deg off;
    # a margins() that reports the first admissible crossover's margin `off` deg off stands in
    # for one (every other crossover gets the true margins)
    plant = R.SisoPlant((1.0,), (1.0, 3.0, 3.0, 1.0))
    first = R.pidtune(plant, "PI").model["wc"]
    true_margins = R.margins

    def reported(p, g):
        mg = dict(true_margins(p, g))
        if g.model["wc"] == first:
            mg["pm_deg"] += off
        return mg

    monkeypatch.setattr(R, "margins", reported)
    g = R.pidtune(plant, "PI")
    if accepted:
        assert g.model["wc"] == first
    else:
        # the next crossover down the grid (about 80 points a decade), whose margin is the target
        assert 1.0 / 80.0 <= math.log10(first / g.model["wc"]) < 1.0 / 79.0
    # python-control's margin of the returned loop (no dead time: the transfer function itself)
    import control

    _, pm, _, _, wcp, _ = control.stability_margins(plant.tf * g.tf())
    assert pm == pytest.approx(60.0, abs=1e-6) and wcp == pytest.approx(g.model["wc"], rel=1e-9)


def test_fit_fopdt_of_a_jump_logged_as_two_samples_at_the_same_time():
    # a dead time only (2 e^{-s}, no lag): the logger records the jump at t = 1 twice, before
    # (0) and after (2). The two-point start's crossings then coincide (t1 = t2 = 1) and the
    # start's time constant is its floor, 1e-6 of the span, inside least_squares' bounds
    # (T >= 1e-9 span). The least-squares optimum by hand: every other sample matched, the two
    # samples at t = 1 split (model 1 there: residuals +-1, a sum of squares of 2)
    t = np.concatenate([np.linspace(0.0, 1.0, 11), np.linspace(1.0, 3.0, 21)])
    y = np.where(np.arange(t.size) >= 11, 2.0, 0.0)
    with np.errstate(over="ignore"):
        m = R.fit_fopdt(t, y)
        model = np.where(t > m.theta, m.k * (1.0 - np.exp(-(t - m.theta) / m.T)), 0.0)
    assert m.k == pytest.approx(2.0, rel=1e-9)
    assert 0.9 < m.theta <= 1.0 and m.T < 0.01
    assert float(np.sum((model - y) ** 2)) == pytest.approx(2.0, rel=1e-6)


def test_fit_fopdt_refuses_a_response_back_at_rest_over_its_last_five_percent():
    # the docstring's final value: the mean of the last 5 % of the samples. A pulse that rose
    # and came back to exactly its start at sample 380 of 400 (the last 20 at rest) has no
    # steady-state change: no FOPDT model
    t = np.linspace(0.0, 40.0, 400)
    y = np.where(np.arange(400) < 380, np.sin(np.pi * t / t[380]), 0.0)
    assert y[379] > 1e-3 and not np.any(y[380:])
    with pytest.raises(ValueError, match="no steady-state change"):
        R.fit_fopdt(t, y)
