"""plants/ch06/system.py on small inputs, fast interpreted (the mutation run's first file):
the engine plant's matrices against the chapter's state space, the adapters against the
PID and LQG kernels called by hand, a few periods of both loops against the loop with the
plant discretised exactly (zero-order hold, scipy's ``expm``), and the LQG's design and
refusals against python-control's discrete Riccati solution."""

import control
import numpy as np
import pytest
from scipy.linalg import expm

from looplab.controllers.lqg import design_mv_lqg, dss_step
from looplab.controllers.pid import PID, pid_step
from looplab.engine.frame import F_R, F_RD, F_RDD, F_V, F_Y, N_FRAME
from looplab.engine.mimo import simulate_system
from looplab.engine.references import steps
from looplab.engine.system import Run, SystemPlant
from looplab.plants.ch06.model import Ch06Params, build_system
from looplab.plants.ch06.system import (
    NOISE,
    ch06_lqg_step,
    ch06_pid_step,
    ch06_plant,
    design_lqg,
    lqg_controller,
    pid_controller,
)
from looplab.plants.lti import lti_matrices

H = 0.2
OPT_NONE = (0.9383, 0.9647, 0.2199)  # Table 2's printed optimum without a filter


def _frame(z, y, v=0.25, r=1.0):
    """A two-output frame: column 0 is z, column 1 is y, each row with its own numbers."""
    fr = np.zeros((N_FRAME, 2))
    fr[F_Y] = z, y
    fr[F_V] = v, -3.0
    fr[F_R] = r, -7.0
    fr[F_RD] = 0.5, 11.0
    fr[F_RDD] = -0.25, 13.0
    return fr


def test_noise_is_the_chapters_unit_white_noise():
    """Eqs. 5-6: E xi(t) xi(tau) = delta(t - tau) on both inputs (book chapter 6)."""
    assert NOISE == {"xi_d": 1.0, "xi_n": 1.0}


@pytest.mark.parametrize("filt", ["none", "kalman"])
def test_plant_is_the_chapters_state_space(filt):
    sys = build_system(Ch06Params(), filt, H)
    plant = ch06_plant(sys)
    A, B, G, C, D = lti_matrices(plant)
    np.testing.assert_array_equal(A, sys.A)
    assert B.shape == (sys.n, 1)
    np.testing.assert_array_equal(B[:, 0], sys.b)
    np.testing.assert_array_equal(G, sys.C)
    np.testing.assert_array_equal(C, np.vstack([sys.d, sys.d_y]))
    assert D.shape == (2, 1) and not D.any()
    assert plant.inputs == ("u",) and plant.outputs == ("z", "y") and plant.disturbances == ("xi_d", "xi_n")
    assert plant.states == sys.state_names and not np.asarray(plant.x0).any() and len(plant.x0) == sys.n
    assert plant.name == f"ch06-{filt}" and ch06_plant(sys, "mine").name == "mine"
    assert plant.units["xi_d"] == "1/sqrt(s)" and plant.units["z"] == "1"


def test_pid_adapter_reads_output_z_and_is_the_chapters_pid():
    ctrl = pid_controller(*OPT_NONE, H)
    ref = PID.standard(*OPT_NONE, Ts=H, integrator="backward", Tf=0.0)
    np.testing.assert_array_equal(ctrl.params, ref.pack())
    np.testing.assert_array_equal(ctrl.state0, ref.initial_state())
    assert ctrl.Ts == H and ctrl.name == "pid"
    assert ctrl.info == {"k_P": OPT_NONE[0], "T_I": OPT_NONE[1], "T_D": OPT_NONE[2]}
    s1, s2, u = ctrl.state0.copy(), ctrl.state0.copy(), np.array([0.0, -123.0])  # writes command 0 only
    for z in (0.3, -0.1, 0.7):
        ch06_pid_step(s1, ctrl.params, _frame(z, 5.0 * z - 2.0), u)
        assert u[0] == pid_step(s2, ctrl.params, z, 0.25, 1.0, 0.5, -0.25) and u[1] == -123.0
        np.testing.assert_array_equal(s1, s2)


def test_lqg_adapter_reads_output_z():
    sys = build_system(Ch06Params(), "none", H)
    ctrl = lqg_controller(design_lqg(ch06_plant(sys), H))
    assert ctrl.name == "mv-lqg" and ctrl.Ts == H
    s1, s2, u = ctrl.state0.copy(), ctrl.state0.copy(), np.array([0.0, -123.0])  # writes command 0 only
    for z in (0.3, -0.1, 0.7):
        ch06_lqg_step(s1, ctrl.params, _frame(z, 5.0 * z - 2.0, r=0.4), u)
        assert u[0] == dss_step(s2, ctrl.params, z, 0.25, 0.4, 0.5, -0.25) and u[1] == -123.0
        np.testing.assert_array_equal(s1, s2)
    assert u[0] != 0.0


def test_lqg_design_is_the_sampled_model_and_the_chapters_design():
    """The MV LQG (lam = 0) designed on the plant: the sampled system ``(F, g)`` by ``expm``
    of the augmented matrix, the law on the control-path and disturbance states only, and
    the design of the chapter's matrices named one by one."""
    sys = build_system(Ch06Params(), "none", H)
    lqg = design_lqg(ch06_plant(sys), H)
    n = sys.n
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = sys.A, sys.b
    E = expm(M * H)
    np.testing.assert_allclose(lqg.F, E[:n, :n], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(lqg.g, E[:n, n], rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(lqg.d, sys.d)
    assert lqg.h == H
    # the law acts on the c and d states only (the noise states are not controllable)
    idx = [i for i, nm in enumerate(sys.state_names) if nm[0] in "cd"]
    assert idx == list(sys.plant_indices()) and len(idx) < n
    off = [i for i in range(n) if i not in idx]
    assert not lqg.L[off].any() and lqg.L[idx].any()
    # the design from the chapter's own matrices, typed by name: noise inputs C, cost on
    # y = d_y' x, filter on z = d' x
    ref = design_mv_lqg(sys.A, sys.b, sys.C, sys.d_y, sys.d, sys.plant_indices(), H)
    for k in ("L", "kf", "W"):
        np.testing.assert_array_equal(getattr(lqg, k), getattr(ref, k))
    # lam > 0 weighs the command: another law
    assert not np.allclose(design_lqg(ch06_plant(sys), H, lam=0.5).L, lqg.L)


def test_lqg_design_refuses_other_plants():
    sys = build_system(Ch06Params(), "none", H)
    plant = ch06_plant(sys)
    fields = dict(plant.__dict__)
    # other names on either side of the chapter's in their order: the outputs, the noises
    cases = [
        {**fields, "outputs": ("y", "z")},
        {**fields, "outputs": ("z", "y_f")},
        {**fields, "disturbances": ("xi_n", "xi_d")},
        {**fields, "disturbances": ("xi_a", "xi_n")},
    ]
    for kw in cases:
        with pytest.raises(ValueError, match="designed on the ch06 plant only"):
            design_lqg(SystemPlant(**kw), H)
    # the same matrices behind another kernel (a plant from python-control) are refused too
    from looplab.plants.lti import from_lti

    other = from_lti(control.ss(sys.A, sys.b.reshape(-1, 1), np.vstack([sys.d, sys.d_y]), np.zeros((2, 1))))
    with pytest.raises(ValueError, match="designed on the ch06 plant only"):
        design_lqg(other, H)


def _exact_loop(sys, ctrl, step, n, z_ref=1.0):
    """The loop with the plant discretised exactly, the controller's kernel called by hand."""
    M = np.zeros((sys.n + 1, sys.n + 1))
    M[: sys.n, : sys.n], M[: sys.n, sys.n] = sys.A, sys.b
    E = expm(M * H)
    Ad, bd = E[: sys.n, : sys.n], E[: sys.n, sys.n]
    x, s, z_prev = np.zeros(sys.n), ctrl.state0.copy(), 0.0
    zs, ys, us = [], [], []
    for _ in range(n):
        z, y = float(sys.d @ x), float(sys.d_y @ x)
        u = step(s, ctrl.params, z, (z - z_prev) / H, z_ref, 0.0, 0.0)
        zs.append(z), ys.append(y), us.append(u)
        x, z_prev = Ad @ x + bd * u, z
    return np.array(zs), np.array(ys), np.array(us)


@pytest.mark.parametrize("which", ["pid", "lqg"])
def test_loops_are_the_exactly_discretised_loops(which):
    """A unit step on z, 12 periods: the engine (RK4, 40 inner steps) against the ZOH loop."""
    sys = build_system(Ch06Params(), "none", H)
    plant = ch06_plant(sys)
    if which == "pid":
        ctrl, step = pid_controller(*OPT_NONE, H), pid_step
    else:
        ctrl, step = lqg_controller(design_lqg(plant, H)), dss_step
    n = 12
    res = simulate_system(
        plant, ctrl, steps(plant.outputs, {"z": 1.0}), Run(duration=n * H, substeps=40), backend="python"
    )
    z, y, u = _exact_loop(sys, ctrl, step, n)
    assert res.status == "ok" and len(res.time) == n
    np.testing.assert_allclose(res["z"], z, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(res["y"], y, rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(res["u"], u, rtol=1e-8, atol=1e-9)
    assert abs(u).max() > 0.5 and abs(y).max() > 0.05  # the step does reach the loop


@pytest.mark.parametrize("filt", ["none", "kalman"])
def test_plant_parameters_are_the_lti_layout_and_nothing_more(filt):
    """The plant's parameter vector is engine/lti_mimo's packed layout of the chapter's matrices,
    typed here: [nx, nc, nw, ny, A, B, G, C, D] with one input, two noise inputs, two outputs
    and no feedthrough (D = 0, 2 x 1), and nothing after D (a larger D would leave values past
    the layout that a reader of the record takes for something)."""
    sys = build_system(Ch06Params(), filt, H)
    n = sys.n
    want = np.concatenate(
        [[n, 1, 2, 2], np.ravel(sys.A), np.ravel(sys.b), np.ravel(sys.C), sys.d, sys.d_y, np.zeros(2)]
    )
    np.testing.assert_array_equal(ch06_plant(sys).params, want)
