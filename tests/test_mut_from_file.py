"""plants/from_file.py: a plant file read into the engine's plant (its DC gains and dead times
against the numbers typed in the file), and every refusal, one line naming the file and the
key (the mutation run's first file)."""

import math

import numpy as np
import pytest

from looplab.plants.from_file import load_plant
from looplab.plants.lti import lti_matrices

COLUMN = """[plant]
name = "column"
inputs = ["R", "S"]
outputs = ["xD", "xB"]
num = [[[12.8], [-18.9]], [[6.6], [-19.4]]]
den = [[[16.7, 1.0], [21.0, 1.0]], [[10.9, 1.0], [14.4, 1.0]]]
io_delay = [[1.0, 3.0], [7.0, 3.0]]
u_min = [-10.0, -5.0]
u_max = [10.0, 5.0]
units = { time = "min", xD = "mol %" }

[scenario]
Ts = 0.5
duration = 30.0
reference = { xD = 1.0 }
metric_window = [5.0, 30.0]

[controller.pi]
kp = [0.375, -0.075]
ki = 0.01
"""


def _write(tmp_path, text, name="p.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def _dc_gain(plant):
    A, B, _G, C, D = lti_matrices(plant)
    return (D - C @ np.linalg.solve(A, B)) if A.size else D


def test_a_transfer_matrix_file_is_its_numbers(tmp_path):
    f = _write(tmp_path, COLUMN)
    pm = load_plant(f)
    assert pm.name == "column" and pm.source == str(f) and pm.summary == f"a linear plant from {f}"
    plant = pm.system(pm.Params())
    assert plant.kind == "continuous" and plant.name == "column"
    assert plant.inputs == ("R", "S") and plant.outputs == ("xD", "xB")
    assert tuple(plant.u_min) == (-10.0, -5.0) and tuple(plant.u_max) == (10.0, 5.0)
    assert plant.units["time"] == "min" and plant.units["xD"] == "mol %"
    # one channel per input-output pair, each with the file's dead time; the DC gains are
    # num/den at s = 0
    assert [tuple(c) for c in plant.channels] == [(0, 1.0), (1, 3.0), (0, 7.0), (1, 3.0)]
    np.testing.assert_allclose(_dc_gain(plant), [[12.8, -18.9, 0, 0], [0, 0, 6.6, -19.4]], rtol=1e-12, atol=1e-12)
    sc = pm.scenario()
    assert (sc.Ts, sc.duration, dict(sc.reference), sc.metric_window) == (0.5, 30.0, {"xD": 1.0}, (5.0, 30.0))
    assert pm.controller_defaults("pi") == {"kp": (0.375, -0.075), "ki": 0.01}
    assert pm.controller_defaults("pid") == {}


def test_a_state_space_file_continuous_and_discrete(tmp_path):
    ss = "[plant]\nA = [[-2.0, 0.0], [1.0, -4.0]]\nB = [[1.0], [0.0]]\nC = [[0.0, 3.0]]\nD = [[0.5]]\n"
    pm = load_plant(_write(tmp_path, ss, "my-tank.toml"))
    assert pm.name == "my-tank"  # the file's stem
    plant = pm.system(None)
    assert plant.kind == "continuous" and plant.sample_time == 0.0
    # y = 3 x2, x2 = x1 / 4, x1 = u / 2 at rest, plus D: 3/8 + 1/2
    np.testing.assert_allclose(_dc_gain(plant), [[3.0 / 8.0 + 0.5]], rtol=1e-12)
    assert pm.scenario().Ts == 1.0 and pm.controller_defaults("pi") == {}
    pm = load_plant(_write(tmp_path, ss.replace("[plant]\n", "[plant]\ndt = 0.25\n")))
    assert pm.system(None).kind == "discrete" and pm.system(None).sample_time == 0.25
    pm = load_plant(_write(tmp_path, ss.replace("[plant]\n", "[plant]\ndt = 2\n")))
    assert pm.system(None).sample_time == 2.0
    # a 1 x 1 scalar is read as a matrix
    pm = load_plant(_write(tmp_path, "[plant]\nA = -1.0\nB = 2.0\nC = 1.0\nD = 0.0\n"))
    np.testing.assert_allclose(_dc_gain(pm.system(None)), [[2.0]], rtol=1e-12)


def test_a_transfer_function_with_one_dead_time(tmp_path):
    pm = load_plant(_write(tmp_path, "[plant]\nnum = [[[2.0]]]\nden = [[[5.0, 1.0]]]\ninput_delay = [1.5]\n"))
    plant = pm.system(None)
    assert plant.kind == "continuous"
    np.testing.assert_allclose(_dc_gain(plant), [[2.0]], rtol=1e-12)
    assert [tuple(c) for c in plant.channels] == [(0, 1.5)]
    # the same numbers sampled: 2/(z - 0.5) has the DC gain 4, the sample time of the file
    pm = load_plant(_write(tmp_path, "[plant]\nnum = [[[2.0]]]\nden = [[[1.0, -0.5]]]\ndt = 0.5\n"))
    plant = pm.system(None)
    assert plant.kind == "discrete" and plant.sample_time == 0.5
    A, B, _G, C, D = lti_matrices(plant)
    np.testing.assert_allclose(D + C @ np.linalg.solve(np.eye(len(A)) - A, B), [[4.0]], rtol=1e-12)


def test_params_are_a_frozen_hashable_record(tmp_path):
    """A file plant's Params has no fields; like every plant's, it is frozen and hashable
    (the registry memoises by it)."""
    import dataclasses

    pm = load_plant(_write(tmp_path, TF))
    a, b = pm.Params(), pm.Params()
    assert a == b and hash(a) == hash(b) and dataclasses.fields(a) == ()
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.gain = 2.0


def _refused(tmp_path, text, msg, name="p.toml"):
    f = _write(tmp_path, text, name) if isinstance(text, str) else text
    with pytest.raises(ValueError) as e:
        load_plant(f)
    m = str(e.value)
    assert m == f"{f}: {msg}", m
    assert len(m.splitlines()) == 1


TF = "[plant]\nnum = [[[1.0]]]\nden = [[[1.0, 1.0]]]\n"
SS = "[plant]\nA = [[-1.0]]\nB = [[1.0]]\nC = [[1.0]]\nD = [[0.0]]\n"


@pytest.mark.parametrize(
    "text, msg",
    [
        ("[a]\nx = 1\n[b]\ny = 1\n[plant]\n", "unknown table [a] (allowed: plant, scenario, controller)"),
        ("[scenario]\nTs = 1\n", "needs a [plant] table"),
        ("plant = 3\n", "needs a [plant] table"),
        (
            TF + "zeta = 1\nbeta = 2\n",
            "[plant] beta: unknown key (allowed: A, B, C, D, den, dt, input_delay, inputs, io_delay, "
            "name, num, output_delay, outputs, u_max, u_min, units)",
        ),
        (TF + "dt = -0.5\n", "[plant] dt: -0.5: must be a number >= 0"),
        (TF + "dt = inf\n", "[plant] dt: inf: must be a number >= 0"),
        (TF + "dt = nan\n", "[plant] dt: nan: must be a number >= 0"),
        (TF + 'dt = "0.1"\n', "[plant] dt: '0.1': must be a number >= 0"),
        ("[plant]\nnum = [[[1.0]]]\n", "[plant] den: a transfer matrix needs both num and den"),
        ("[plant]\nden = [[[1.0, 1.0]]]\n", "[plant] num: a transfer matrix needs both num and den"),
        ("[plant]\nname = 'x'\n", "[plant] num: give a transfer matrix (num, den) or a state space (A, B, C, D)"),
        ("[plant]\nA = [[-1.0]]\nC = [[1.0]]\nD = [[0.0]]\n", "[plant] B: a state space needs A, B, C and D"),
        ("[plant]\nnum = [[[1.0]]]\nden = [[[0.0]]]\n", "[plant]: Input 1, output 1 has a zero denominator."),
        (SS.replace("[[-1.0]]", "[[-1.0, 0.0]]"), "[plant]: state-space matrix A must be a square matrix"),
        (
            SS.replace("B = [[1.0]]", "B = [[1.0], [2.0]]"),
            "[plant]: Incompatible dimensions of B matrix; expected (1, 1) but found (2, 1)",
        ),
        (
            SS.replace("A = [[-1.0]]", "A = [[{ x = 1 }]]"),
            "[plant]: float() argument must be a string or a real number, not 'dict'",
        ),
        # python-control's TypeError, over two lines: one line here, all of it
        (
            '[plant]\nnum = [[["a"]]]\nden = [[[1.0, 1.0]]]\n',
            "[plant]: The numerator and denominator inputs must be scalars or vectors (for SISO), or lists of "
            "lists of vectors (for SISO or MIMO).",
        ),
        (TF + "input_delay = [-1.0]\n", "[plant] input_delay=[-1.0]: dead times must be finite and >= 0"),
        (TF + 'inputs = ["a", "b"]\n', "[plant] inputs=['a', 'b']: need 1 name(s)"),
        (
            "[plant]\nnum = [[[1.0]], [[2.0]]]\nden = [[[1.0, 1.0]], [[1.0, 2.0]]]\n",
            "[plant] num: this transfer matrix needs slycot to be realised (not installed): give A, B, C, D instead",
        ),
        (
            TF + "[scenario]\nTs = 1\nfoo = 1\nbar = 2\n",
            "[scenario] bar: unknown key (allowed: Ts, disturbances, "
            "duration, integrator, jacobian_every, metric_window, noise, oversample, quantization, reference, sigma, "
            "signal, signal_dt, substeps, t_control, x0)",
        ),
        (TF + "[scenario]\nx0 = 3\n", "[scenario] x0=3: must be a mapping state name -> value"),
    ],
)
def test_bad_files_are_one_line_naming_the_key(tmp_path, text, msg):
    _refused(tmp_path, text, msg)


def test_bad_files_that_are_not_toml(tmp_path):
    _refused(tmp_path, tmp_path / "none.toml", "no such file")
    _refused(tmp_path, tmp_path, "is a folder, not a plant file")
    f = tmp_path / "latin1.toml"
    f.write_bytes(b"[plant]\nname = '\xe9'\n")
    _refused(tmp_path, f, "not UTF-8 text (invalid continuation byte at byte 16)")
    f = _write(tmp_path, "[plant\n")
    with pytest.raises(ValueError, match=rf"^{f}: Expected"):
        load_plant(f)


def test_scenario_lists_become_tuples_but_not_the_reference(tmp_path):
    """The file's scenario is the one made in Python with tuples (keys either side of
    'reference' in sort order); the reference keeps its lists (a schedule per output)."""
    from looplab.registry import Scenario

    text = TF + "[scenario]\nreference = { y = [[0.0, 1.0], [5.0, 2.0]] }\nquantization = [0.5]\nsigma = [0.1]\n"
    sc = load_plant(_write(tmp_path, text)).scenario()
    assert sc.quantization == (0.5,) and sc.sigma == (0.1,) and sc.reference == {"y": [[0.0, 1.0], [5.0, 2.0]]}
    assert sc == Scenario(reference={"y": [[0.0, 1.0], [5.0, 2.0]]}, quantization=(0.5,), sigma=(0.1,))
    assert math.isclose(sc.duration, 100.0)
