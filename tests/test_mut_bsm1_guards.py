"""plants/bsm1/model.py's guards near their thresholds, against bsm2-python (the mutation run's
file; it does not import bsm2-python, which does not import with numba's JIT off). The guards'
thresholds are 0, so a guard moved to -1 is only seen by a value between -1 and 0:

- the settling velocity clipped at 0 below X_min (bsm2-python's settler1d_bsm2.settlerequations:
  ``vs[vs < 0.0] = 0.0``): a layer 0.5 and 0.2 g/m3 below X_min settles nothing;
- the settler's guard on a negative layer (the same function: ``ys[ys < 0.0] = 0.00001``);
- the ASM1 rates' guard on a negative X_ND (asm1_bsm2.asm1equations: ``ytemp[ytemp < 0.0] = 0.0``):
  X_ND = -0.5 in reactor 4 and -0.3 in reactor 2 hydrolyse no organic nitrogen.

bsm2-python's derivatives at those two states are stored in test_mut_bsm1_guards.json
(``python tests/test_mut_bsm1_guards.py`` writes it again, with bsm2-python installed and the JIT
on; the equations assembled into looplab's layout by tests/test_bsm1.py::_bsm2_derivative)."""

import json
from pathlib import Path

import numpy as np
import pytest

from looplab.plants.bsm1 import model as M
from looplab.plants.bsm1.benchmark import reference_state
from looplab.plants.bsm1.params import CONSTANT_INFLUENT
from looplab.plants.bsm1.simulate import open_loop_commands

DATA = Path(__file__).with_suffix(".json")
P = M.pack_params(M.ASM1_15C, M.BSM1_LAYOUT, M.TAKACS_BSM1)
#: BSM1's Takacs parameters (Alex et al. 2008, Table 5): v0', v0, r_h, r_p, f_ns
V0MAX, V0, RH, RP, FNS = 250.0, 474.0, 0.000576, 0.00286, 0.00228
#: (state, g/m3 below 0 or below X_min) of the two stored states
BELOW_XMIN = (("settler.TSS[1]", 0.5), ("settler.TSS[2]", 0.2))
NEGATIVE_XND = (("r4.X_ND", -0.5), ("r2.X_ND", -0.3))


def _x_min(x):
    return FNS * 0.75 * x[52 + M.I_XI : 52 + M.I_XP + 1].sum()


def _below_xmin_state():
    x = reference_state()
    for name, below in BELOW_XMIN:
        x[M.state_index(name)] = _x_min(x) - below
    return x


def _negative_xnd_state():
    x = reference_state()
    for name, v in NEGATIVE_XND:
        x[M.state_index(name)] = v
    return x


def _dx(x, uc, w):
    dx = np.full(M.NX, np.nan)
    M.bsm1_deriv(np.array(x, dtype=float), np.asarray(uc, dtype=float), np.asarray(w, dtype=float), P, dx)
    return dx


@pytest.fixture(scope="module")
def stored():
    with open(DATA) as f:
        return json.load(f)


def test_a_layer_below_x_min_settles_nothing_as_in_bsm2_python(stored):
    """The top two layers 0.5 and 0.2 g/m3 below X_min (Takacs' velocity -0.54 and -0.22 m/d
    there, clipped to 0): bsm2-python's derivative. The stored state is this test's own (the
    reference state with those two layers), so a change of the reference shows here."""
    case = stored["below_xmin"]
    np.testing.assert_allclose(case["x"], _below_xmin_state(), rtol=1e-15, atol=0)
    np.testing.assert_allclose(_dx(case["x"], case["uc"], case["w"]), case["dx"], rtol=1e-10, atol=5e-9)


def test_the_settling_flux_is_zero_just_below_x_min():
    """Takacs' double exponential is negative for X < X_min; the model (bsm2-python's
    ``vs[vs < 0.0] = 0.0``) settles nothing there, however close below."""
    xmin = 7.455
    for below in (1e-9, 0.2, 0.5, 0.99, 5.0):
        x = xmin - below
        assert V0 * (np.exp(-RH * (x - xmin)) - np.exp(-RP * (x - xmin))) < 0.0
        assert M.settling_flux(x, xmin, V0, V0MAX, RH, RP) == 0.0, below


def test_the_settlers_guard_lifts_every_negative_value_to_1e_5():
    """bsm2-python's settler reads a negative concentration as 1e-5 (``ys[ys < 0.0] =
    0.00001``), a small negative one too; 0 and positive values as they are."""
    for v in (-1e-12, -0.2, -0.5, -1.0, -1.5, -300.0):
        assert M.settler_clip(v) == 1e-5, v
    for v in (0.0, 1e-12, 0.5, 3000.0):
        assert M.settler_clip(v) == v


def test_a_negative_x_nd_hydrolyses_nothing_as_in_bsm2_python(stored):
    """X_ND = -0.5 in reactor 4 and -0.3 in reactor 2: the ASM1 rates read 0 (no hydrolysis of
    organic nitrogen, proc8 = 0), as bsm2-python's. The one difference is the documented one
    (model docstring: the guards act on the nonlinear terms only): bsm2-python's clip also
    zeroes the reactor's own outflow term, q/V X_ND, which ours keeps linear, so ours is
    bsm2-python's plus -q/V_r X_ND at that state (q = Q_in + Q_r + Q_intr)."""
    case = stored["negative_xnd"]
    np.testing.assert_allclose(case["x"], _negative_xnd_state(), rtol=1e-15, atol=0)
    uc, w = np.array(case["uc"]), np.array(case["w"])
    q = w[13] + uc[6] + uc[5]
    vols = (1000.0, 1000.0, 1333.0, 1333.0, 1333.0)  # BSM1's reactors, m3
    expected = np.array(case["dx"])
    for name, v in NEGATIVE_XND:
        i = M.state_index(name)
        expected[i] += -q / vols[i // 13] * v
    np.testing.assert_allclose(_dx(case["x"], uc, w), expected, rtol=1e-10, atol=5e-9)


if __name__ == "__main__":  # regenerate the stored references (needs bsm2-python, JIT on)
    from test_bsm1 import _bsm2_derivative as bsm2_derivative  # bsm2-python's equations, one copy

    uc, w = open_loop_commands(), np.array(CONSTANT_INFLUENT.row())
    out = {
        "source": "bsm2_python 0.0.16: asm1equations and settlerequations assembled into looplab's state layout "
        "(tests/test_bsm1.py::_bsm2_derivative), at bsm2-python's 200-day state with the entries of "
        "BELOW_XMIN and NEGATIVE_XND; the open-loop commands and the constant influent",
    }
    for key, x in (("below_xmin", _below_xmin_state()), ("negative_xnd", _negative_xnd_state())):
        dx = bsm2_derivative(x.copy(), uc, w)
        out[key] = {"x": x.tolist(), "uc": uc.tolist(), "w": w.tolist(), "dx": dx.tolist()}
    DATA.write_text(json.dumps(out))
