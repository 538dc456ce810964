"""The RFPT block (reference 21 of Varga et al. 2021) and the CTC it deforms."""

import numpy as np
import pytest
from scipy.optimize import brentq

from looplab.plants.birotor.beyond import CTCRFPT, simulate_with
from looplab.plants.birotor.model import TABLE2
from looplab.plants.birotor.rfpt import RS, RFPTParams, rfpt_map
from looplab.plants.birotor.setup import BirotorScenario, simulate


@pytest.mark.parametrize("kind", [0.0, 1.0])
def test_desired_value_is_the_fixed_point_for_an_exact_model(kind):
    for d in (-300.0, 0.0, 17.5, 900.0):
        assert rfpt_map(d, d, d, 1e5, -1.0, 5e-6, kind) == d


@pytest.mark.parametrize("m, c", [(0.75, 0.0), (1.25, 0.0), (0.8, 40.0), (1.0, -25.0)])
def test_iteration_converges_to_the_root_of_the_response(m, c):
    """A wrong model (response f(x) = m x + c instead of x): the iteration converges to
    the x* with f(x*) = x_d, found independently by scipy's brentq."""
    d = 120.0
    f = lambda x: m * x + c  # noqa: E731
    xstar = brentq(lambda x: f(x) - d, -1e4, 1e4)
    x = d
    for _ in range(200):
        x = rfpt_map(x, f(x), d, 1e5, -1.0, 5e-6, 0.0)
    assert abs(x - xstar) < 1e-6 * abs(xstar)
    # the map's slope at the fixed point: 1 + B A f'(x*) (x* + K) (step 0.5 m here)
    eps = 1e-3
    slope = (rfpt_map(xstar + eps, f(xstar + eps), d, 1e5, -1.0, 5e-6, 0.0) - xstar) / eps
    assert slope == pytest.approx(1 - 5e-6 * m * (xstar + 1e5), rel=1e-4)


def _exact():
    p = TABLE2.replace(tau=0.0)
    return BirotorScenario(plant=p, model=p, sigma=0.0)


def test_exact_model_leaves_the_ctc_unchanged():
    s = _exact()
    ctc = simulate(s, seed=None)
    r = simulate_with(s, CTCRFPT(t_acc=0.0, a_c=5e-6), seed=None)
    assert r.metrics["status"] == "ok"
    assert r.metrics["iae"] == pytest.approx(ctc.metrics["iae"], rel=0.02)
    # u differs from the CTC's by the acceleration estimate's error only
    du = np.abs(r["u"] - ctc["u"])
    assert np.percentile(du, 99) < 0.02 * TABLE2.u_max


def test_wrong_model_deformation_is_not_zero():
    """Control check: with the static set 25 % off the block does deform."""
    s = BirotorScenario(plant=TABLE2.scaled(static=1.25).replace(tau=0.0), model=TABLE2.replace(tau=0.0), sigma=0.0)
    r = simulate_with(s, CTCRFPT(t_acc=0.0, a_c=5e-6), seed=None)
    c = simulate(s, seed=None)
    assert r.metrics["iae"] < c.metrics["iae"]  # the deformation compensates part of the model error


def test_literal_pairing_with_a_small_step_changes_the_ctc():
    """The printed form with a small step low-passes the desired acceleration: on the
    exact model it tracks far worse than the CTC, or loses stability."""
    s = _exact()
    ctc = simulate(s, seed=None).metrics["iae"]
    m = simulate_with(s, CTCRFPT(t_acc=0.0, a_c=5e-8, pairing="literal"), seed=None).metrics
    assert m["status"] == "diverged" or m["iae"] > 3 * ctc


@pytest.mark.parametrize(
    "field, value", [("b_c", 0.5), ("a_c", 0.0), ("sigmoid", "relu"), ("pairing", "x"), ("lag", 40), ("t_acc", -1.0)]
)
def test_bad_parameters(field, value):
    with pytest.raises(ValueError, match=field):
        RFPTParams(**{field: value})


def test_state_layout_and_backends_bit_identical():
    assert RS.deform == 4
    s = BirotorScenario(duration=20.0)
    a = simulate_with(s, CTCRFPT(), seed=5, backend="python", record=False)
    b = simulate_with(s, CTCRFPT(), seed=5, backend="numba", record=False)
    assert a.metrics == b.metrics
    assert a.metrics["status"] == "ok"


def test_exported_program_steps_equal_the_simulator_in_micropython():
    from test_smc import _exported_steps_equal

    _exported_steps_equal("ctc-rfpt", CTCRFPT(a_c=2.5e-8, t_acc=0.175))
