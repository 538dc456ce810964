"""plants.lti.from_lti: MATLAB's three delay conventions (InputDelay, OutputDelay, IODelay) add
up per pair, ``theta_ij = in_j + io_ij + out_i``; one realisation when the total depends on the
input alone, else one per nonzero element. Each built plant's frequency response, channel by
channel, is compared with the python-control system it came from, times ``e^{-s theta_ij}``."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from looplab.plants.lti import from_lti, lti_matrices

W = np.array([0.01, 0.2, 1.5])


def _wb():
    return control.tf(
        [[[12.8], [-18.9]], [[6.6], [-19.4]]],
        [[[16.7, 1], [21.0, 1]], [[10.9, 1], [14.4, 1]]],
        inputs=["R", "S"],
        outputs=["xD", "xB"],
        name="wb",
    )


def _plant_response(plant, w):
    """(nw, ny, nu) response with each channel's dead time applied to its input."""
    A, B, _, C, D = lti_matrices(plant)
    ny, nu = len(plant.outputs), len(plant.inputs)
    out = np.zeros((len(w), ny, nu), complex)
    for k, wk in enumerate(w):
        s = 1j * wk
        H = C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B) + D if A.size else D.astype(complex)
        for c, (j, theta) in enumerate(plant.channels):
            out[k, :, j] += H[:, c] * np.exp(-s * theta)
    return out


def _reference(G, theta, w):
    fr = np.moveaxis(np.asarray(control.frequency_response(G, w, squeeze=False).complex), -1, 0)
    return fr * np.exp(-1j * w[:, None, None] * theta[None])


def test_input_and_output_delays_that_depend_on_the_input_alone_keep_one_realisation():
    # a MIMO state space (python-control turns a MIMO transfer matrix into one only with slycot)
    A = np.array([[-1.0, 0.2, 0.0], [0.0, -3.0, 0.1], [0.0, 0.0, -0.5]])
    B = np.array([[1.0, 0.0], [0.5, 2.0], [0.0, 1.0]])
    C = np.array([[1.0, 0.0, 0.4], [0.3, 1.0, 0.0]])
    G = control.ss(A, B, C, np.zeros((2, 2)), inputs=["R", "S"], outputs=["xD", "xB"], name="wb")
    p = from_lti(G, input_delay=[1.0, 2.0], output_delay=0.5)
    assert p.channels == ((0, 1.5), (1, 2.5))
    assert p.channel_names == ("R_applied", "S_applied")
    assert p.inputs == ("R", "S") and p.outputs == ("xD", "xB") and p.name == "wb"
    assert len(p.states) == 3
    theta = np.array([[1.5, 2.5], [1.5, 2.5]])
    np.testing.assert_allclose(_plant_response(p, W), _reference(G, theta, W), rtol=1e-9)
    assert p.states == tuple(f"x{i}" for i in range(len(p.x0)))


def test_io_delays_give_one_realisation_per_element():
    G = _wb()
    io = [[1.0, 3.0], [7.0, 3.0]]
    p = from_lti(G, io_delay=io, output_delay=[0.0, 0.25], name="col")
    assert p.name == "col"
    assert p.channels == ((0, 1.0), (1, 3.0), (0, 7.25), (1, 3.25))
    assert p.channel_names == ("R->xD", "S->xD", "R->xB", "S->xB")
    assert len(p.states) == 4 and p.states[0] == "x00_0" and p.states[-1] == "x11_0"
    theta = np.array([[1.0, 3.0], [7.25, 3.25]])
    np.testing.assert_allclose(_plant_response(p, W), _reference(G, theta, W), rtol=1e-9)


def test_a_zero_element_gets_no_realisation():
    G = control.tf([[[2.0], [0.0]], [[1.0], [3.0]]], [[[1.0, 1.0], [1.0]], [[2.0, 1.0], [5.0, 1.0]]])
    p = from_lti(G, io_delay=[[0.5, 0.0], [1.0, 2.0]])
    assert [c[0] for c in p.channels] == [0, 0, 1] and len(p.channels) == 3
    theta = np.array([[0.5, 0.0], [1.0, 2.0]])
    np.testing.assert_allclose(_plant_response(p, W), _reference(G, theta, W), rtol=1e-9, atol=1e-14)


def test_a_state_space_with_per_element_delays_and_a_feedthrough():
    A = np.array([[-1.0, 0.2], [0.0, -3.0]])
    B = np.array([[1.0, 0.0], [0.5, 2.0]])
    C = np.array([[1.0, 0.0], [0.3, 1.0]])
    D = np.array([[0.0, 0.1], [0.0, 0.0]])
    G = control.ss(A, B, C, D)
    p = from_lti(G, io_delay=[[0.1, 0.2], [0.3, 0.4]])
    theta = np.array([[0.1, 0.2], [0.3, 0.4]])
    np.testing.assert_allclose(_plant_response(p, W), _reference(G, theta, W), rtol=1e-9, atol=1e-14)
    q = from_lti(G, x0=[1.0, -2.0])  # one realisation: the state space's own
    np.testing.assert_array_equal(q.x0, [1.0, -2.0])
    np.testing.assert_allclose(lti_matrices(q)[0], A)


@pytest.mark.parametrize(
    ("kw", "name"),
    [
        ({"input_delay": [1.0]}, "input_delay"),
        ({"input_delay": [1.0, -0.5]}, "input_delay"),
        ({"input_delay": [1.0, math.nan]}, "input_delay"),
        ({"output_delay": [1.0, 2.0, 3.0]}, "output_delay"),
        ({"output_delay": -1.0}, "output_delay"),
        ({"io_delay": [[0.0, -1.0], [0.0, 0.0]]}, "io_delay"),
        ({"io_delay": [[0.0, math.inf], [0.0, 0.0]]}, "io_delay"),
        ({"inputs": ["a"]}, "inputs"),
        ({"outputs": ["a", "b", "c"]}, "outputs"),
        ({"io_delay": [[1.0, 0.0], [0.0, 0.0]], "x0": [0.0, 0.0, 0.0, 0.0]}, "x0"),
    ],
)
def test_refusals_name_the_argument(kw, name):
    with pytest.raises(ValueError, match=name):
        from_lti(_wb(), **kw)


def test_other_refusals_and_options():
    with pytest.raises(ValueError, match="not a python-control"):
        from_lti(np.eye(2))
    with pytest.raises(ValueError, match="dt=True"):
        from_lti(control.tf([1.0], [1.0, -0.5], True))
    d = from_lti(control.tf([1.0], [1.0, -0.5], 0.1), input_delay=0.2)
    assert (d.kind, d.sample_time, d.channels) == ("discrete", 0.1, ((0, 0.2),))
    c = from_lti(control.tf([1.0], [1.0, 1.0]), inputs="u", outputs=("y",), u_min=-2.0, u_max=3.0, units={"time": "s"})
    assert (c.kind, c.sample_time, c.inputs, c.outputs) == ("continuous", 0.0, ("u",), ("y",))
    assert (tuple(c.u_min), tuple(c.u_max), c.units) == ((-2.0,), (3.0,), {"time": "s"})
    assert c.channels == ((0, 0.0),)
    assert from_lti(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], name="")).name == "lti"
