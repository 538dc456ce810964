"""from_function: what it builds from a plain function and what it refuses, one line each.

The refusals name the offending argument or parameter (the first one, in the user's order);
the plant it builds carries the limits, name and sample period the user gave, or the
documented defaults. Values are worked by hand from the functions below.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.core.kernel import is_kernel
from looplab.plants.function import from_function


def tank(x, u, a=0.5, b=2.0):
    """dh/dt = b u - a h; no disturbance input."""
    return (b * u[0] - a * x[0],)


def _eval(plant, x, uc):
    dx = np.zeros(plant.nx)
    y = np.zeros(len(plant.outputs))
    plant.deriv(np.asarray(x, float), np.asarray(uc, float), np.zeros(1), plant.params, dx)
    plant.output(np.asarray(x, float), np.asarray(uc, float), plant.params, y)
    return dx, y


def test_the_plain_function_becomes_a_kernel_for_the_compiled_backend():
    def lag(x, u, k=3.0):  # a fresh function object: no other test has registered it
        return (k * (u[0] - x[0]),)

    assert not is_kernel(lag)
    plant = from_function(lag, ["h"], ["q"], ["h"])
    assert is_kernel(lag)
    dx, y = _eval(plant, [1.0], [2.0])
    assert dx[0] == pytest.approx(3.0 * (2.0 - 1.0), rel=1e-12)
    assert y[0] == 1.0


def test_a_function_that_is_a_kernel_already_is_taken_as_it_is():
    from looplab.core.kernel import kernel

    @kernel
    def lag(x, u, k=3.0):
        return (k * (u[0] - x[0]),)

    plant = from_function(lag, ["h"], ["q"], ["h"], k=0.5)
    dx, _ = _eval(plant, [2.0], [4.0])
    assert dx[0] == pytest.approx(0.5 * (4.0 - 2.0), rel=1e-12)


def test_defaults_continuous_no_limits_named_after_the_function():
    plant = from_function(tank, ["h"], ["q"], ["h"])
    assert plant.name == "tank"
    assert plant.kind == "continuous" and plant.sample_time == 0.0
    assert plant.u_min == (-math.inf,) and plant.u_max == (math.inf,)
    assert np.array_equal(plant.params, [0.5, 2.0])
    dx, y = _eval(plant, [1.0], [3.0])
    assert dx[0] == pytest.approx(2.0 * 3.0 - 0.5 * 1.0, rel=1e-12) and y[0] == 1.0


def test_given_limits_name_and_parameters_are_kept():
    plant = from_function(tank, ["h"], ["q"], ["h"], u_min=[-1.0], u_max=[4.0], name="mine", b=3.0)
    assert plant.name == "mine"
    assert plant.u_min == (-1.0,) and plant.u_max == (4.0,)
    assert np.array_equal(plant.params, [0.5, 3.0])


def test_a_discrete_plant_needs_its_sample_time():
    with pytest.raises(ValueError, match=r"sample_time=0\.0: a discrete plant needs its sample period > 0 s"):
        from_function(tank, ["h"], ["q"], ["h"], kind="discrete")
    plant = from_function(tank, ["h"], ["q"], ["h"], kind="discrete", sample_time=0.1)
    assert plant.kind == "discrete" and plant.sample_time == 0.1


@pytest.mark.parametrize(
    ("src", "got"),
    [
        ("def f(u, x, a=1.0):\n    return (u[0],)\n", "['u', 'x']"),  # sorts before x, u
        ("def f(x, y, a=1.0):\n    return (y[0],)\n", "['x', 'y']"),  # sorts after x, u
    ],
)
def test_first_arguments_must_be_x_and_u(src, got):
    g: dict = {}
    exec(src, g)
    with pytest.raises(ValueError) as err:
        from_function(g["f"], ["h"], ["q"], ["h"])
    assert str(err.value) == f"f: the first two arguments must be x and u, got {got}"


def test_an_unknown_parameter_is_named_with_the_function_s_parameters():
    with pytest.raises(ValueError) as err:
        from_function(tank, ["h"], ["q"], ["h"], zeta=1.0, beta=2.0)
    assert str(err.value) == "tank: no parameter 'beta' (parameters: a, b)"

    def bare(x, u):
        return (u[0],)

    with pytest.raises(ValueError) as err:
        from_function(bare, ["h"], ["q"], ["h"], k=1.0)
    assert str(err.value) == "bare: no parameter 'k' (parameters: none)"


def test_the_first_non_finite_parameter_is_named():
    with pytest.raises(ValueError) as err:
        from_function(tank, ["h"], ["q"], ["h"], a=math.nan, b=math.inf)
    assert str(err.value) == "tank: parameter a=nan must be finite"
    with pytest.raises(ValueError) as err:
        from_function(tank, ["h"], ["q"], ["h"], b=-math.inf)
    assert str(err.value) == "tank: parameter b=-inf must be finite"


def test_a_parameter_without_default_is_refused():
    def lag(x, u, k):
        return (k * u[0],)

    with pytest.raises(ValueError, match=r"^lag: parameter 'k' needs a default value \(its nominal value\)$"):
        from_function(lag, ["h"], ["q"], ["h"])


def test_an_output_that_is_no_state_needs_an_output_function():
    with pytest.raises(ValueError) as err:
        from_function(tank, ["h"], ["q"], ["level", "flow"])
    assert str(err.value) == "output 'level' is not a state: give output=FUNCTION(x, u, ...)"


def test_an_output_function_with_the_first_parameters():
    def flow(x, u, a=0.5):
        return (a * x[0], u[0] + x[0])

    plant = from_function(tank, ["h"], ["q"], ["out", "sum"], output=flow, a=0.25)
    dx, y = _eval(plant, [2.0], [3.0])
    assert dx[0] == pytest.approx(2.0 * 3.0 - 0.25 * 2.0, rel=1e-12)
    assert y == pytest.approx([0.25 * 2.0, 3.0 + 2.0], rel=1e-12)

    def level(x, u):
        return (x[0],)

    plant = from_function(tank, ["h"], ["q"], ["lvl"], output=level)
    assert _eval(plant, [1.5], [0.0])[1][0] == 1.5


@pytest.mark.parametrize("first", ["u, x", "x, y"])
def test_an_output_function_s_first_arguments_must_be_x_and_u(first):
    g: dict = {}
    exec(f"def out({first}):\n    return (0.0,)\n", g)
    with pytest.raises(ValueError) as err:
        from_function(tank, ["h"], ["q"], ["y"], output=g["out"])
    assert str(err.value) == "out: the first two arguments must be x and u"


def test_an_output_function_s_parameters_must_lead_the_plant_s_in_order():
    def late(x, u, b=2.0):  # b is the plant's second parameter, not its first
        return (b * x[0],)

    with pytest.raises(ValueError) as err:
        from_function(tank, ["h"], ["q"], ["y"], output=late)
    assert str(err.value) == "late: its parameters must be the first ones of tank (a, b), in order"

    def rev(x, u, b=1.0, a=1.0):
        return (b * u[0] - a * x[0],)

    def early(x, u, a=1.0):  # 'a' sorts before rev's first parameter 'b'
        return (a * x[0],)

    with pytest.raises(ValueError) as err:
        from_function(rev, ["h"], ["q"], ["y"], output=early)
    assert str(err.value) == "early: its parameters must be the first ones of rev (b, a), in order"
