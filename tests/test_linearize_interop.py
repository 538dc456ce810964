"""A linearised plant is python-control's: named, of the plant's shape, dead times exact (FRD)
or as Padé approximants, accepted by python-control's own functions."""

from __future__ import annotations

import control
import matplotlib
import numpy as np
import pytest

from looplab import registry

matplotlib.use("Agg")

#: Wood & Berry (1973), typed here: gains, lags [min], dead times [min]; rows xD, xB; columns R, S
K = [[12.8, -18.9], [6.6, -19.4]]
T = [[16.7, 21.0], [10.9, 14.4]]
THETA = [[1.0, 3.0], [7.0, 3.0]]


@pytest.fixture(scope="module")
def lin():
    return registry.plant("wood-berry").linearize()


def test_ss_keeps_the_plants_shape_and_names(lin):
    G = lin.ss
    assert isinstance(G, control.StateSpace)
    assert G.input_labels == ["R", "S"] and G.output_labels == ["xD", "xB"]
    assert G.ninputs == 2 and G.noutputs == 2
    want = np.array([[K[i][j] for j in range(2)] for i in range(2)])
    np.testing.assert_allclose(control.dcgain(G), want, rtol=1e-12)


def test_frd_is_the_exact_delayed_response(lin):
    w = np.array([0.01, 0.1, 1.0])
    F = lin.frd(w)
    assert F.input_labels == ["R", "S"] and F.output_labels == ["xD", "xB"]
    for i in range(2):
        for j in range(2):
            want = K[i][j] / (T[i][j] * 1j * w + 1) * np.exp(-1j * w * THETA[i][j])
            np.testing.assert_allclose(F.frdata[i, j], want, rtol=1e-12)


def test_pade_is_pythoncontrols_pade_of_each_dead_time(lin):
    G = lin.pade(4)
    assert G.input_labels == ["R", "S"] and "Pade" in G.name
    w = np.array([0.02, 0.3, 2.0])
    for i in range(2):
        for j in range(2):
            num, den = control.pade(THETA[i][j], 4)
            ref = control.tf([K[i][j]], [T[i][j], 1]) * control.tf(num, den)
            np.testing.assert_allclose(G(1j * w)[i, j], ref(1j * w), rtol=1e-9)


def test_pythoncontrol_functions_accept_them(lin):
    pi = control.tf([0.375 * 8.29, 0.375], [8.29, 0])
    gm, pm, *_ = control.stability_margins(lin.frd()[0, 0] * pi)
    # the same loop built by python-control alone, the dead time as a high-order Pade
    num, den = control.pade(1.0, 10)
    ref = control.tf([12.8], [16.7, 1]) * control.tf(num, den) * pi
    gm_ref, pm_ref, *_ = control.stability_margins(ref)
    assert gm == pytest.approx(gm_ref, rel=1e-3) and pm == pytest.approx(pm_ref, rel=1e-3)
    control.bode(lin.frd())
    cl = control.feedback(lin.pade(5)[0, 0] * pi, 1)
    assert cl.dcgain() == pytest.approx(1.0, rel=1e-9)


def test_pade_refuses_a_bad_order(lin):
    with pytest.raises(ValueError, match="order"):
        lin.pade(0)
