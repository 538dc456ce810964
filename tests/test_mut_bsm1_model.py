"""plants/bsm1/model.py on small inputs, fast interpreted (the mutation run's first file; it
does not import bsm2-python, which does not import with numba's JIT off). References:

- bsm2-python 0.0.16's own equations (``asm1equations``, ``settlerequations``, assembled into
  looplab's layout as tests/test_bsm1.py does) at five states off the steady state, and its
  initial state, stored in test_mut_bsm1_model.json (``python tests/test_mut_bsm1_model.py``
  writes it again, with bsm2-python installed and the JIT on);
- bsm2-python's 200-day steady state and its effluent, reactors and settler profile
  (src/looplab/plants/bsm1/reference/, from bsm2-python's own run);
- the module docstring: the state layout, the guards on the nonlinear terms only, the
  actuator ranges (Alex et al. 2008)."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from looplab.plants.bsm1 import model as M
from looplab.plants.bsm1.benchmark import REFERENCE, reference_state
from looplab.plants.bsm1.params import CONSTANT_INFLUENT, ASM1Params, PlantLayout
from looplab.plants.bsm1.simulate import open_loop_commands

DATA = Path(__file__).with_suffix(".json")
P = M.pack_params(M.ASM1_15C, M.BSM1_LAYOUT, M.TAKACS_BSM1)
W0 = np.array(CONSTANT_INFLUENT.row())


def _dx(x, uc=None, w=None, p=P):
    dx = np.full(M.NX, np.nan)
    M.bsm1_deriv(
        np.array(x, dtype=float), open_loop_commands() if uc is None else np.asarray(uc), W0 if w is None else w, p, dx
    )
    return dx


@pytest.fixture(scope="module")
def stored():
    with open(DATA) as f:
        return json.load(f)


def test_derivative_is_bsm2_pythons_at_five_states(stored):
    """Random states, commands and influents (two with the settler's TSS over four decades:
    both clips of the settling velocity and both sides of X_t; one with every ASM1
    coefficient and reactor volume its own value); bsm2-python's S_O,sat at 15 degC is
    8.0000000000066 (ours 8): 2e-9 g/m3/d at K_La = 300."""
    for i, case in enumerate(stored["cases"]):
        p = P
        if "asm1" in case:  # every coefficient and volume its own value
            p = M.pack_params(ASM1Params(**case["asm1"]), PlantLayout(volumes=tuple(case["volumes"])), M.TAKACS_BSM1)
        dx = _dx(case["x"], case["uc"], np.array(case["w"]), p)
        np.testing.assert_allclose(dx, case["dx"], rtol=1e-10, atol=5e-9, err_msg=f"case {i}")


def test_initial_state_is_bsm2_pythons(stored):
    np.testing.assert_array_equal(M.bsm2_python_initial_state(), stored["initial_state"])


def test_bsm2_pythons_steady_state_is_an_equilibrium():
    """bsm2-python's 200-day open-loop state: every derivative is below 2e-5 of its state
    (6.4e-6 at most: the splitting's fixed point is the ODE's equilibrium)."""
    x = reference_state()
    dx = _dx(x)
    assert np.max(np.abs(dx) / np.maximum(np.abs(x), 1.0)) < 2e-5


def test_effluent_reactors_and_settler_are_bsm2_pythons():
    with open(REFERENCE) as f:
        ref = json.load(f)
    x = reference_state()
    eff = M.effluent(x)
    assert set(eff) == set(ref["effluent"])
    for k, v in ref["effluent"].items():
        assert float(eff[k]) == pytest.approx(v, rel=1e-12, abs=1e-12), k
    for r, d in enumerate(ref["reactors"], 1):
        mine = M.reactor(x, r)
        for k, v in d.items():
            assert float(mine[k]) == pytest.approx(v, rel=1e-12, abs=1e-12), (r, k)
    np.testing.assert_allclose(M.settler_tss(x), ref["settler_tss"], rtol=1e-12)
    # many states at once (the last axis)
    two = np.vstack([x, 2 * x])
    assert M.effluent(two)["S_NH"].shape == (2,) and M.settler_tss(two).shape == (2, 10)
    # reactor 5 without particulates: the effluent carries none
    z = x.copy()
    z[52 + M.I_XI : 52 + M.I_XP + 1] = 0.0
    e = M.effluent(z)
    assert e["X_BH"] == 0.0 and e["X_ND"] == 0.0 and e["S_NO"] == x[M.state_index("settler.S_NO[1]")]
    # a (transiently) negative TSS_5: the same proportions, top TSS / TSS_5 times reactor 5's
    z[52 + M.I_XBH] = -4.0
    e = M.effluent(z)
    assert e["X_BH"] == pytest.approx(x[M.SETTLER0 + 70] / (0.75 * -4.0) * -4.0, rel=1e-14)


def test_state_layout_is_the_docstrings():
    """Reactor r component c at 13 (r - 1) + c; settler component k, layer i at
    65 + 10 k + (i - 1)."""
    assert M.NX == 145 and len(M.STATES) == 145
    assert M.state_index("r1.S_I") == 0 and M.state_index("r5.S_O") == 13 * 4 + 7
    assert M.state_index("r3.S_ALK") == 13 * 2 + 12
    assert M.state_index("settler.S_I[1]") == 65 and M.state_index("settler.TSS[10]") == 65 + 70 + 9
    assert M.state_index("settler.S_NH[4]") == 65 + 10 * 4 + 3
    with pytest.raises(ValueError, match=r"^state 'r6.S_O': not a BSM1 state \(e.g. r5.S_O, settler.TSS\[1\]\)$"):
        M.state_index("r6.S_O")
    # the ASM1 components in the settler (solubles; then TSS)
    assert [M.settler_slot(c) for c in range(13)] == [0, 1, -1, -1, -1, -1, -1, 2, 3, 4, 5, -1, 6]


def test_outputs_are_their_states():
    x = np.arange(M.NX, dtype=float) * 0.5 + 1.0
    y = np.zeros(len(M.OUTPUTS))
    M.bsm1_output(x, np.zeros(8), P, y)
    assert y.tolist() == [x[M.state_index(n)] for n in M.OUTPUTS]
    assert M.OUTPUTS[:5] == ("r1.S_O", "r2.S_O", "r3.S_O", "r4.S_O", "r5.S_O")
    assert M.OUTPUTS[-4:] == ("r5.S_NH", "settler.S_NH[1]", "settler.S_NO[1]", "settler.TSS[1]")


def test_params_layout():
    L = M.P
    assert len(P) == len(L) == L.out0 + len(M.OUTPUTS)
    # the order the vector has always had (ASM1, volumes, S_O,sat, settler, outputs)
    assert (L.mu_H, L.vol1, L.so_sat, L.v0_max, L.out0) == (0, 20, 25, 26, 35)
    assert P[L.mu_H] == 4.0 and P[L.cod_to_tss] == 0.75  # mu_H (15 degC) and COD -> TSS
    assert P[L.vol1 : L.vol5 + 1].tolist() == [1000.0, 1000.0, 1333.0, 1333.0, 1333.0]
    assert P[L.so_sat] == 8.0
    table5 = [250.0, 474.0, 0.000576, 0.00286, 0.00228, 3000.0, 1500.0, 4.0, 5.0]  # v0_max .. feed layer
    assert P[L.v0_max : L.feed_layer + 1].tolist() == table5


def test_system_record():
    plant = M.bsm1_system()
    np.testing.assert_array_equal(plant.x0, M.bsm2_python_initial_state())
    np.testing.assert_array_equal(plant.params, P)
    assert plant.states == M.STATES and plant.inputs == M.INPUTS and plant.outputs == M.OUTPUTS
    assert plant.disturbances == M.DISTURBANCES and len(M.DISTURBANCES) == 14 and M.DISTURBANCES[-1] == "Q_in"
    assert tuple(plant.u_min) == (0.0,) * 8
    # Alex et al. 2008: K_La <= 360 1/d, Q_intr <= 5 Q_in0 = 92230 m3/d; Q_r and Q_w free
    assert tuple(plant.u_max) == (360.0,) * 5 + (92230.0, math.inf, math.inf)
    assert plant.name == "bsm1" and tuple(plant.output_delay) in ((), (0.0,) * len(M.OUTPUTS))
    assert plant.units["KLa5"] == "1/d" and plant.units["Q_intr"] == "m3/d" and plant.units["Q_w_applied"] == "m3/d"
    assert plant.units["KLa1_applied"] == "1/d" and plant.units["settler.TSS[3]"] == "g SS/m3"
    assert plant.units["r2.X_BH"] == "g/m3" and plant.units["in.S_ALK"] == "g/m3" and plant.units["Q_in"] == "m3/d"
    assert plant.units["time"] == "d"
    x0 = np.full(M.NX, 2.0)
    delayed = M.bsm1_system(x0=x0, kla_max=240.0, q_intr_max=1e5, output_delay=[0.01] * len(M.OUTPUTS), name="b")
    np.testing.assert_array_equal(delayed.x0, x0)
    assert tuple(delayed.u_max)[:6] == (240.0,) * 5 + (1e5,) and delayed.name == "b"
    assert tuple(delayed.output_delay) == (0.01,) * len(M.OUTPUTS)
    with pytest.raises(ValueError, match=r"^x0: need 145 values \(the BSM1 state\), got shape \(144,\)$"):
        M.bsm1_system(x0=np.ones(144))


def test_guards_act_on_the_nonlinear_terms_only():
    """A negative concentration is read as 0 by the ASM1 rates and as 1e-5 by the settling
    flux, but the transport stays linear in it: between two negative values the derivative
    moves along a straight line (the rates are frozen there). Not reactor 5's particulates:
    their TSS sets the settler's feed and X_min, nonlinear terms of the transport."""
    x = reference_state()
    for name in (
        "r2.S_S",
        "r3.X_S",
        "r4.X_BH",
        "r2.X_BA",
        "r3.S_O",
        "r2.S_NO",
        "r5.S_NH",
        "r3.S_ND",
        "r4.X_ND",
        "settler.TSS[2]",
        "settler.TSS[8]",
        "settler.TSS[10]",
    ):
        i = M.state_index(name)
        d = []
        for v in (-0.3, -0.6, -0.9):
            z = x.copy()
            z[i] = v
            d.append(_dx(z))
        np.testing.assert_allclose(d[1] - d[0], d[2] - d[1], rtol=1e-9, atol=1e-9, err_msg=name)
        assert np.abs(d[1] - d[0]).max() > 1e-3, name  # the transport does see it
        # and the rates see the guard's value: 0 for ASM1 (so -0.3 gives the rates of 0 plus
        # the transport's -0.3 times its slope, read off the line)
        z = x.copy()
        z[i] = 0.0
        if not name.startswith("settler"):
            np.testing.assert_allclose(_dx(z), d[0] + (d[0] - d[1]), rtol=1e-9, atol=1e-9, err_msg=name)


def test_settling_flux_and_its_guard():
    """Takacs' double exponential, clipped to [0, v0_max]; the guard's 1e-5 on a negative
    layer."""
    v0, v0max, rh, rp = 474.0, 250.0, 0.000576, 0.00286
    for x, xmin in ((3000.0, 10.0), (500.0, 10.0), (50.0, 10.0), (5.0, 10.0), (12.0, 10.0)):
        vs = v0 * (math.exp(-rh * (x - xmin)) - math.exp(-rp * (x - xmin)))
        assert M.settling_flux(x, xmin, v0, v0max, rh, rp) == pytest.approx(min(max(vs, 0.0), v0max) * x, rel=1e-14)
    assert M.settling_flux(500.0, 10.0, v0, 100.0, rh, rp) == 100.0 * 500.0  # clipped at v0_max
    assert M.settling_flux(5.0, 10.0, v0, v0max, rh, rp) == 0.0  # below X_min: no settling
    assert M.settler_clip(-2.0) == 1e-5 and M.settler_clip(0.0) == 0.0 and M.settler_clip(3.5) == 3.5


def test_empty_reactor_and_no_substrate_are_finite():
    """X_B,H = 0 (no hydrolysis: its limit) and X_S = 0 (the X_ND hydrolysis 0) in reactor 3."""
    x = reference_state()
    z = x.copy()
    z[M.state_index("r3.X_BH")] = 0.0
    near = x.copy()
    near[M.state_index("r3.X_BH")] = 1e-9
    a, b = _dx(z), _dx(near)
    assert np.isfinite(a).all()
    np.testing.assert_allclose(a, b, rtol=1e-6, atol=1e-5)
    z = x.copy()
    z[M.state_index("r3.X_S")] = 0.0
    assert np.isfinite(_dx(z)).all()


def test_no_sludge_in_reactor_5_returns_none():
    """TSS_5 = 0: the return sludge's particulates are 0 (ratio 0), not a division by 0."""
    x = reference_state()
    x[52 + M.I_XI : 52 + M.I_XP + 1] = 0.0
    dx = _dx(x)
    assert np.isfinite(dx).all()


def test_jacobian_pattern_covers_the_jacobian():
    """The probed pattern holds every entry a finite difference at the steady state sees, the
    diagonal, and none between reactors the flow does not join (reactor 4 does not feed
    reactor 2); it is cached (a copy each time)."""
    pat = M.jacobian_pattern(P)
    assert pat.shape == (M.NX, M.NX) and pat.dtype == bool and pat.diagonal().all()
    x = reference_state()
    f0 = _dx(x)
    for j in range(M.NX):
        z = x.copy()
        z[j] += 1e-4 * max(1.0, abs(x[j]))
        seen = _dx(z) != f0
        assert not (seen & ~pat[:, j]).any(), M.STATES[j]
    assert not pat[13:26, 39:52].any()  # reactor 2's rows, reactor 4's columns
    assert pat[0:13, 52:65].any() and pat[13:26, 0:13].any()  # internal recycle, the series
    assert 300 < pat.sum() < 2000
    pat[0, 1] = not pat[0, 1]
    assert M.jacobian_pattern(P)[0, 1] != pat[0, 1]


if __name__ == "__main__":  # regenerate the stored references (needs bsm2-python, JIT on)
    from dataclasses import fields

    import bsm2_python.bsm2.init.asm1init_bsm1 as ai
    import bsm2_python.bsm2.init.settler1dinit_bsm2 as si

    from looplab.plants.bsm1.params import ASM1Params
    from test_bsm1 import _bsm2_derivative as bsm2_derivative  # bsm2-python's equations, one copy

    vols0 = [1000.0, 1000.0, 1333.0, 1333.0, 1333.0]
    rng = np.random.default_rng(20261225)
    cases = []
    for k in range(4):
        x = M.bsm2_python_initial_state() * rng.uniform(0.5, 2.0, M.NX)
        x[:65] = 10.0 ** rng.uniform(-1.5, 2.0, 65)
        if k >= 2:  # the settler's TSS layers over four decades
            x[M.SETTLER0 + 70 : M.SETTLER0 + 80] = 10.0 ** rng.uniform(0.0, 4.0, 10)
        kla = rng.uniform(10.0, 300.0, 5)
        uc = np.array([*kla, rng.uniform(1e4, 9e4), rng.uniform(9e3, 3e4), rng.uniform(100.0, 800.0)])
        w = np.array([*(10.0 ** rng.uniform(-0.5, 2.5, 13)), rng.uniform(1e4, 4e4)])
        dx = bsm2_derivative(x, uc, w, ai.PAR1, vols0, 0.75)
        cases.append({"x": x.tolist(), "uc": uc.tolist(), "w": w.tolist(), "dx": dx.tolist()})
    # every ASM1 coefficient its own value (at 15 degC f_P = i_XB and eta_g = eta_h), the
    # volumes all different, another COD -> TSS factor
    names = [f.name for f in fields(ASM1Params) if f.name not in ("source", "cod_to_tss")]
    par = np.array(ai.PAR1, dtype=float)
    par[:19] *= 1.0 + 0.03 * np.arange(1, 20)
    par[19:24] = 0.8
    vols = [1000.0, 1100.0, 1333.0, 1400.0, 1500.0]
    rng = np.random.default_rng(7)
    x = M.bsm2_python_initial_state() * rng.uniform(0.5, 2.0, M.NX)
    x[:65] = 10.0 ** rng.uniform(-1.5, 2.0, 65)
    uc = np.array([*rng.uniform(10.0, 300.0, 5), 5e4, 2e4, 400.0])
    w = np.array([*(10.0 ** rng.uniform(-0.5, 2.5, 13)), 2.5e4])
    asm1 = {n: float(par[k]) for k, n in enumerate(names)} | {"cod_to_tss": 0.8}
    dx = bsm2_derivative(x, uc, w, par, vols, 0.8)
    cases.append(
        {"x": x.tolist(), "uc": uc.tolist(), "w": w.tolist(), "dx": dx.tolist(), "asm1": asm1, "volumes": vols}
    )
    x0 = np.concatenate(
        [*(y[:13] for y in (ai.YINIT1, ai.YINIT2, ai.YINIT3, ai.YINIT4, ai.YINIT5)), si.settlerinit[:80]]
    )
    out = {
        "source": "bsm2_python 0.0.16: asm1equations and settlerequations assembled into looplab's state layout "
        "(tests/test_bsm1.py::_bsm2_derivative)",
        "cases": cases,
        "initial_state": x0.tolist(),
        "initial_state_source": "asm1init_bsm1.YINIT1..5[:13], settler1dinit_bsm2.settlerinit[:80]",
    }
    DATA.write_text(json.dumps(out))
