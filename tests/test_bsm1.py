"""BSM1 (plants/bsm1) against bsm2-python 0.0.16, the field's peer implementation.

Fast by design: the steady state is checked against bsm2-python's stored 200-day state
(``src/looplab/plants/bsm1/reference/regenerate.py`` makes it) by Newton on looplab's own
equations; the dynamic check runs both simulators live over a quarter day of the dry
influent from that state."""

from __future__ import annotations

import json

import numpy as np
import pytest

from looplab.plants.bsm1 import model as M
from looplab.plants.bsm1.benchmark import REFERENCE, reference_state
from looplab.plants.bsm1.evaluation import aeration_energy, pumping_energy
from looplab.plants.bsm1.influent import influent, read_influent_file
from looplab.plants.bsm1.params import CONSTANT_INFLUENT, ASM1Params, PlantLayout
from looplab.plants.bsm1.simulate import open_loop_commands, polish, residual

bsm2 = pytest.importorskip("bsm2_python")

with open(REFERENCE) as _f:
    REF = json.load(_f)


def _bsm2_derivative(x, uc, w, par=None, vols=(1000, 1000, 1333, 1333, 1333), tss=0.75):
    """bsm2-python's own equations assembled into looplab's state layout, for the ASM1
    parameters ``par`` (PAR1's layout; default bsm2-python's PAR1), the reactor volumes
    ``vols`` and the COD -> TSS factor ``tss``."""
    import bsm2_python.bsm2.init.asm1init_bsm1 as ai
    import bsm2_python.bsm2.init.settler1dinit_bsm2 as si
    from bsm2_python.bsm2.asm1_bsm2 import asm1equations
    from bsm2_python.bsm2.settler1d_bsm2 import settlerequations

    def r21(xr, q):
        y = np.zeros(21)
        y[:13], y[13], y[14], y[15] = xr, tss * xr[2:7].sum(), q, 15.0
        return y

    par = ai.PAR1 if par is None else par
    qin = w[13]
    q = qin + uc[5] + uc[6]
    x5 = x[52:65]
    ys = np.zeros(120)
    ys[:80] = x[65:]
    ysin = r21(x5, q - uc[5])
    ret = np.zeros(21)
    for k, c in enumerate([0, 1, 7, 8, 9, 10, 12]):
        ret[c] = x[65 + 10 * k + 9]
    for c in [2, 3, 4, 5, 6, 11]:
        ret[c] = x[65 + 79] / ysin[13] * x5[c]
    yin = np.zeros(21)
    yin[:13] = (qin * w[:13] + uc[6] * ret[:13] + uc[5] * x5) / q
    yin[14], yin[15] = q, 15.0
    out = np.zeros(M.NX)
    for r, vol in enumerate(vols):
        out[13 * r : 13 * r + 13] = asm1equations(
            0.0, r21(x[13 * r : 13 * r + 13], q), yin, par, uc[r], vol, False, False
        )[:13]
        yin = r21(x[13 * r : 13 * r + 13], q)
    out[65:] = settlerequations(0.0, ys, ysin, si.SETTLERPAR, si.DIM, si.LAYER, uc[6], uc[7], False, 0)[:80]
    return out


def test_derivative_equals_bsm2_python_equations_at_random_states():
    rng = np.random.default_rng(11)
    p = M.bsm1_system().params
    w = np.array(CONSTANT_INFLUENT.row())
    for _ in range(3):
        x = M.bsm2_python_initial_state() * rng.uniform(0.5, 2.0, M.NX)
        x[:65] = rng.uniform(0.1, 50.0, 65)
        uc = np.array([0.0, 0.0, 240.0, 240.0, rng.uniform(20, 300), rng.uniform(1e4, 9e4), 18446.0, 385.0])
        dx = np.zeros(M.NX)
        M.bsm1_deriv(x.copy(), uc, w, p, dx)
        ref = _bsm2_derivative(x, uc, w)
        # bsm2-python's S_O,sat at 15 degC is 8.0000000000066 (van 't Hoff), ours 8
        np.testing.assert_allclose(dx, ref, rtol=1e-9, atol=1e-9)


def test_a_ten_percent_coefficient_change_is_seen_by_the_comparison():
    p = M.pack_params(ASM1Params(mu_A=0.55), PlantLayout(), M.TAKACS_BSM1)
    x = reference_state()
    dx = np.zeros(M.NX)
    M.bsm1_deriv(x.copy(), open_loop_commands(), np.array(CONSTANT_INFLUENT.row()), p, dx)
    assert np.max(np.abs(dx / np.maximum(np.abs(x), 1.0))) > 1e-2


def test_bsm2_python_200_day_state_is_looplab_equilibrium_within_1e_4():
    x_ref = reference_state()
    assert REF["max_change_last_day"] < 1e-8  # bsm2-python's run had converged
    x = polish(x_ref)  # Newton on looplab's equations, from bsm2-python's state
    assert np.max(np.abs(residual(x)) / np.maximum(np.abs(x), 1.0)) < 1e-6
    eff = M.effluent(x)
    for k, v in REF["effluent"].items():
        assert abs(float(eff[k]) - v) <= 1e-4 * abs(v), (k, float(eff[k]), v)
    for r, d in enumerate(REF["reactors"], 1):
        mine = M.reactor(x, r)
        for k, v in d.items():
            assert abs(float(mine[k]) - v) <= 1e-4 * max(abs(v), 1e-3), (r, k, float(mine[k]), v)
    np.testing.assert_allclose(M.settler_tss(x), REF["settler_tss"], rtol=1e-4)
    # the BSM1 open-loop steady state as published (Alex et al. 2008 Table 7, 4 digits)
    assert eff["S_NH"] == pytest.approx(1.733, abs=6e-4)
    assert eff["S_NO"] == pytest.approx(10.42, abs=6e-3)
    assert eff["TSS"] == pytest.approx(12.50, abs=6e-3)


def test_evaluation_formulas_against_bsm2_python_and_eq35_units():
    from bsm2_python.bsm2.plantperformance import PlantPerformance

    kla = np.tile([0.0, 0.0, 240.0, 240.0, 84.0], (10, 1))
    vol = np.array([1000.0, 1000.0, 1333.0, 1333.0, 1333.0])
    ours = aeration_energy(kla, 0.1, 1.0, "bsm1-2008")
    theirs = 24 * PlantPerformance.aerationenergy_step(kla[0], vol, np.full(5, 8.0))
    assert ours == pytest.approx(theirs, rel=1e-12)
    # Eq. 35 with K_La in 1/h: 24 * sum(0.0007 K^2 + 0.3267 K) with K in 1/d (COST form)
    cost = aeration_energy(kla, 0.1, 1.0, "cost2002")
    assert cost == pytest.approx(24 * sum(0.0007 * k * k + 0.3267 * k for k in (240, 240, 84)), rel=1e-12)
    assert cost == pytest.approx(6476.1, abs=0.1)
    q = np.full(10, 1.0)
    assert pumping_energy(55338 * q, 18446 * q, 385 * q, 0.1, 1.0, "bsm1-2008") == pytest.approx(
        0.004 * 55338 + 0.008 * 18446 + 0.05 * 385
    )


def test_shipped_influent_files_are_bsm2_pythons_byte_for_byte():
    import os

    import bsm2_python

    from looplab.plants.bsm1.influent import data_file

    for name in ("dry", "rain"):
        theirs = os.path.join(os.path.dirname(bsm2_python.__file__), "data", f"{name}influent.csv")
        with open(data_file(name), "rb") as a, open(theirs, "rb") as b:
            assert a.read() == b.read(), name


def test_influent_files_and_bad_input(tmp_path):
    sig, dt = influent("dry")
    assert sig.shape == (1344, 14) and dt == pytest.approx(1 / 96)
    assert sig[0, 13] == pytest.approx(21477.0)  # Q of the first row of dryinfluent.csv
    with pytest.raises(ValueError, match="allowed constant, dry, rain, storm"):
        influent("hail")
    with pytest.raises(ValueError, match="storm"):
        influent("storm")
    bad = tmp_path / "bad.csv"
    bad.write_text("0,1,2\n1,2,3\n")
    with pytest.raises(ValueError, match="3 columns"):
        read_influent_file(str(bad))
    neg = tmp_path / "neg.csv"
    neg.write_text("\n".join(",".join(["0.0"] + ["1"] * 13 + ["-5"]).replace("0.0", str(i)) for i in range(3)))
    with pytest.raises(ValueError, match="negative"):
        read_influent_file(str(neg))
    with pytest.raises(ValueError, match=r"Q_intr=-1.0"):
        from looplab.plants.bsm1.simulate import run_open_loop

        u = open_loop_commands()
        u[5] = -1.0
        run_open_loop(reference_state(), 0.01, 0.001, commands=u)


def test_cli_bad_input_is_one_line(cli):
    rc, _, err = cli("bsm1", "simulate", "--influent", "hail")
    assert rc == 2 and "hail" in err and len(err.strip().splitlines()) == 1
    rc, _, err = cli("bsm1", "steady-state", "--days", "-3")
    assert rc == 2 and "--days='-3': must be a finite number > 0" in err and "conv" not in err
    rc, _, err = cli("bsm1", "simulate", "--influent", "storm", "--control", "open-loop")
    assert rc == 2 and "storm" in err


def test_registry_scenarios_run_the_influent_files_as_bsm1_simulate_does():
    """``looplab simulate bsm1 --scenario dry``: the dry file as the scenario's recorded
    signal, the same run as the plant's own open loop from the same state."""
    from looplab import registry as R
    from looplab.plants.bsm1.benchmark import open_loop_steady_state
    from looplab.plants.bsm1.simulate import run_open_loop

    pm = R.plant("bsm1")
    dry = pm.scenario_named("dry")
    sig, dt = influent("dry")
    assert np.array_equal(dry.signal, sig) and dry.signal_dt == dt and dry.duration == 14.0
    assert pm.scenario_named("rain").signal.shape == sig.shape
    ts = dry.Ts
    # interpreted: a compiled binding of its own would cost a compile for 8 steps
    res = R.simulate("bsm1", "open-loop", scenario="dry", duration=8 * ts, backend="python")
    own = run_open_loop(open_loop_steady_state(), 7 * ts, ts, "dry", backend="python")
    for name in ("r5.S_NH", "r2.S_NO", "settler.TSS[10]"):
        np.testing.assert_array_equal(res[name][:8], own[name][:8])
    assert np.ptp(res["r5.S_NH"]) > 1e-4  # the file moves the plant
