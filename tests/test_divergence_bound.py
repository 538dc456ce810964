"""A run diverges when an output leaves the plant's bound, or, where the plant declares none,
DIVERGENCE_SPAN_FACTOR times its reference's scale: a loop of the wrong sign stops as
"diverged" and says when, instead of running on with status ok."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab import registry as R
from looplab.engine.mimo import DIVERGENCE_SPAN_FACTOR, divergence_limits
from looplab.engine.references import sine, steps


def test_the_reference_scale_of_steps_and_sines():
    r = steps(("a", "b", "c"), {"a": 2.0, "b": [(0.0, -1.0), (5.0, 3.0)]})
    assert r.span == (2.0, 4.0, 0.0)  # b: range 4 beats |level| 3; c has no reference of its own
    assert sine(("a",), {"a": {"offset": 1.0, "amplitude": 0.5}}).span == (1.5,)


def test_wrong_sign_wood_berry_diverges_and_says_when(cli):
    # kp = +0.4 on both loops: loop xB-S has the wrong sign (k22 = -19.4)
    rc, out, err = cli("simulate", "wood-berry", "--set", "kp=0.4", "--backend", "python")
    assert rc == 3, out + err
    assert "status diverged at t = " in out
    res = R.simulate("wood-berry", "pi", backend="python", kp=(0.4,))
    assert res.metrics["status"] == "diverged" and 0 < res.metrics["t_stop"] < 100
    # the bound that stopped it: 10 x the xD step of 1 mol %
    bad = np.abs(res["xD"][np.isfinite(res["xD"])]).max()
    assert bad <= DIVERGENCE_SPAN_FACTOR * 1.0 * 1.5


def test_the_tuned_wood_berry_is_not_flagged():
    res = R.simulate("wood-berry", "pi", backend="python")
    assert res.metrics["status"] == "ok"


def test_a_plants_own_bound_is_kept():
    pm = R.plant("wood-berry")
    plant = pm.system(pm.Params())
    lim = divergence_limits(plant, steps(plant.outputs, {"xD": 1.0}))
    assert lim[0] == pytest.approx(DIVERGENCE_SPAN_FACTOR) and math.isinf(lim[1])
    from dataclasses import replace

    own = replace(plant, y_limit=(5.0, 7.0))
    assert list(divergence_limits(own, steps(plant.outputs, {"xD": 1.0}))) == [5.0, 7.0]
