"""A user's plant function that numba cannot compile fails before the loop's compile, in one
line naming the function, its file and line, and the construct (issue 24, item 8)."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.core.kernel import KernelCompileError, check_user_functions
from looplab.plants.function import from_function

PLUGIN = """
from looplab.plants.function import from_function, function_params
from looplab.registry import PlantModel, register_plant


def stringy(x, u, K=0.5):
    label = "w=" + str(x[0])
    return (K * u[0] - x[0],)


@register_plant
class Stringy(PlantModel):
    name = "stringy-motor"
    summary = "a plant function numba cannot compile (a string built from a float)"
    Params = function_params(stringy)

    def system(self, p):
        return from_function(stringy, states=("w",), inputs=("v",), outputs=("w",), name="stringy-motor")
"""


def allocating(x, u, K=0.5):
    # np.zeros needs numba's runtime, which the engine's loop is compiled without
    buf = np.zeros(3)
    buf[0] = K * u[0] - x[0]
    return (buf[0],)


def fine(x, u, K=0.5, tau=0.2):
    return ((K * u[0] - x[0]) / tau,)


def fine_output(x, u, K=0.5):
    return (2.0 * x[0],)


def test_an_allocating_function_is_named_with_its_line_before_the_loop_compiles():
    plant = from_function(allocating, states=("w",), inputs=("v",), outputs=("w",))
    with pytest.raises(KernelCompileError) as e:
        check_user_functions((plant.deriv, plant.output))
    msg = str(e.value)
    assert "\n" not in msg
    assert msg.startswith("allocating (test_user_function_compile_check.py:")
    line = allocating.__code__.co_firstlineno + 2  # the np.zeros line
    assert f":{line}: buf = np.zeros(3)" in msg
    assert "--backend python" in msg


def test_a_function_numba_compiles_passes_the_check():
    # (its compiled run against the interpreted one: tests/test_rig_any_plant.py, test_from_function*)
    plant = from_function(fine, states=("w",), inputs=("v",), outputs=("y",), output=fine_output)
    check_user_functions((plant.deriv, plant.output))  # no error


def test_the_cli_says_which_line_in_one_line_with_exit_2(cli, tmp_path):
    path = tmp_path / "stringy_plugin.py"
    path.write_text(PLUGIN)
    rc, _out, err = cli("simulate", "stringy-motor", "--plugin", path, "--controller", "pid", "--backend", "numba")
    assert rc == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert 'stringy (stringy_plugin.py:7: label = "w=" + str(x[0])): numba cannot compile it' in lines[0]
