"""from_function's parameter record and the argument kinds it declares for numba's early check.

``params=`` takes a record (an instance of ``function_params(f)`` or any dataclass instance
whose fields are f's parameters): its values reach the derivative, checked here against the
closed form ``dh/dt = b u - a h`` with the record's numbers; a class instead of an instance,
or something that is no dataclass, is refused in one line naming ``params``.

The derivative kernel calls the user's function as ``F(x, uc, [w,] p[0], ...)``: arrays for
x, u (and w when f has an argument ``w``), floats for the parameters. check_user_functions
compiles f alone with the kinds declared for it, so that a function numba can compile passes
and one it cannot is named in one line. That needs numba's compiler, which the mutation runs
switch off (NUMBA_DISABLE_JIT=1) in their own process: the check runs in a child interpreter
with the JIT on, importing the same looplab as this process. (The test's name avoids the word
numba: the mutation runs deselect ``-k "not numba"``, the [numba] cases of the backend tests.)
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import looplab
from looplab.plants.function import from_function, function_params

REFUSED = r"^params: a parameter record \(e\.g\. function_params\(tank\)\(\)\), got "


def tank(x, u, a=0.5, b=2.0):
    """dh/dt = b u - a h."""
    return (b * u[0] - a * x[0],)


TankParams = function_params(tank)


def _dhdt(plant, h, q):
    dx = np.zeros(1)
    plant.deriv(np.array([h]), np.array([q]), np.zeros(1), plant.params, dx)
    return dx[0]


def test_a_record_s_values_reach_the_derivative():
    plant = from_function(tank, ["h"], ["q"], ["h"], params=TankParams(a=0.25, b=3.0))
    # closed form with the record's a = 0.25, b = 3 (not the defaults 0.5, 2): 3 * 2 - 0.25 * 4
    assert _dhdt(plant, 4.0, 2.0) == pytest.approx(3.0 * 2.0 - 0.25 * 4.0, rel=1e-12)


def test_any_dataclass_instance_with_the_parameters_by_name_is_a_record():
    @dataclasses.dataclass
    class Mine:
        b: float = 5.0  # a only: the function's default 0.5 stays

    plant = from_function(tank, ["h"], ["q"], ["h"], params=Mine())
    assert _dhdt(plant, 2.0, 1.0) == pytest.approx(5.0 * 1.0 - 0.5 * 2.0, rel=1e-12)


def test_the_record_class_instead_of_an_instance_is_refused():
    # a dataclass type has fields too (their defaults as class attributes): it must not pass
    with pytest.raises(TypeError, match=REFUSED + r"<class "):
        from_function(tank, ["h"], ["q"], ["h"], params=TankParams)


@pytest.mark.parametrize("given", [{"a": 0.25}, 0.25, "a=0.25"])
def test_something_that_is_no_record_is_refused_naming_params(given):
    with pytest.raises(TypeError, match=REFUSED + "(.+)$") as e:
        from_function(tank, ["h"], ["q"], ["h"], params=given)
    assert "\n" not in str(e.value) and str(e.value).endswith(repr(given))


CHILD = """
import sys

from looplab.core.kernel import KernelCompileError, check_user_functions
from looplab.plants.function import from_function


def inflow(x, u, w, tau=2.0, k=1.5):
    return ((k * u[0] + w[0] - x[0]) / tau,)


def lag(x, u, tau=2.0):
    return ((u[0] - x[0]) / tau,)


def stringy(x, u, w, tau=2.0):
    label = "h=" + str(x[0])
    return ((u[0] + w[0] - x[0]) / tau,)


for f in (inflow, lag):
    p = from_function(f, ["h"], ["q"], ["h"], disturbances=["d"] if f is not lag else [])
    check_user_functions((p.deriv, p.output))  # numba compiles it: no error
    print(f.__name__, "compiled")
p = from_function(stringy, ["h"], ["q"], ["h"], disturbances=["d"])
try:
    check_user_functions((p.deriv, p.output))
except KernelCompileError as exc:
    print(exc)
"""


def test_the_user_function_compiles_alone_with_the_argument_kinds_it_is_called_with(tmp_path):
    script = tmp_path / "user_plant.py"
    script.write_text(textwrap.dedent(CHILD))
    src = str(Path(looplab.__file__).resolve().parents[1])  # the looplab this process imported
    env = dict(os.environ, NUMBA_DISABLE_JIT="0", LOOPLAB_NUMBA_CACHE="0")
    env["PYTHONPATH"] = src + os.pathsep + env.get("PYTHONPATH", "")
    run = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120
    )
    assert run.returncode == 0, run.stderr[-2000:]
    lines = run.stdout.strip().splitlines()
    assert lines[:2] == ["inflow compiled", "lag compiled"], run.stdout
    # (x, u, w, tau) with w an array: numba reaches the string, not an argument-count error
    assert len(lines) == 3 and lines[2].startswith(
        'stringy (user_plant.py:17: label = "h=" + str(x[0])): numba cannot compile it'
    ), run.stdout
