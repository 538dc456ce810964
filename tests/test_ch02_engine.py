"""The registered ``rrr3`` plant and its ``visual-pid`` on the engine, against the numpy
multirate loop (plants/rrr3/sim.py) and the camera/kinematics modules."""

from dataclasses import replace

import numpy as np

from looplab import registry as R
from looplab.plants.rrr3 import camera, square_schedule
from looplab.plants.rrr3 import kinematics as kin
from looplab.plants.rrr3.controller import VisualPIDParams
from looplab.plants.rrr3.engine import rrr3_plant
from looplab.plants.rrr3.params import Rrr3Params
from looplab.plants.rrr3.sim import simulate as numpy_loop


def test_engine_loop_equals_the_numpy_multirate_loop():
    r = R.simulate("rrr3", backend="python", **{"scenario.duration": 0.3})
    assert r.status == "ok"
    # the numpy loop with S unquantised, as the engine plant's S outputs are
    tr = numpy_loop(replace(Rrr3Params(), abs_encoder_step=0.0), VisualPIDParams(), duration=0.3)
    X = r.states.T[:, :2]
    assert np.allclose(X[: len(tr.X)], tr.X, rtol=0, atol=1e-12)
    assert np.max(np.abs(X - X[0])) > 0.01  # it moved: the 16 px steps at t = 0


def test_plant_outputs_are_the_camera_and_the_jacobian():
    p = Rrr3Params()
    plant = rrr3_plant(p)
    X = kin.centre(p.d) + np.array([0.012, -0.02])
    y = np.zeros(len(plant.outputs))
    plant.output(np.array([X[0], X[1], 0.0, 0.0]), np.zeros(3), plant.params, y)
    assert np.allclose(y[:2], camera.image(X, p), rtol=1e-13)
    th, al = kin.inverse(X, kin.base_points(p.d), p.L)
    assert np.allclose(y[2:5], th, atol=1e-13)
    assert np.allclose(y[5:].reshape(3, 2), kin.jacobians(th, al, p.L)[0], rtol=1e-12)
    assert plant.output_delay[:2] == (0.005, 0.005)  # the text's vision delay


def test_camera_scale_and_the_square_wave():
    p = Rrr3Params()
    # Eqs. 30-31 with the assumed lens and distance: eta h = (1 / 16 um) * 8 mm / (1 m - 8 mm)
    assert np.isclose(p.eta_h, 0.008 / 0.992 / 16e-6, rtol=1e-12)
    X = kin.centre(p.d) + np.array([0.01, 0.0])
    assert np.allclose(camera.image(X, p) - camera.image(kin.centre(p.d), p), [p.eta_h * 0.01, 0.0])
    assert np.allclose(camera.world(camera.image(X, p), p), X, atol=1e-15)
    sq = square_schedule(64.0, 16.0, 0.2, 5.0)
    assert sq[:3] == [(0.0, 80.0), (2.5, 48.0), (5.0, 80.0)]


def test_the_scenario_quantises_image_and_encoders():
    sc = R.plant("rrr3").scenario()
    q = sc.quantization
    assert q[:2] == (1.0, 1.0) and np.isclose(q[2], 2 * np.pi / 28800) and q[5:] == (0.0,) * 6
    assert sc.Ts == 0.0005


def test_linearised_loop_stable_under_the_text_gains_and_not_with_kd_in_m_per_s():
    # python-control's closed-loop poles of the exactly sampled, 5 ms delayed loop: the same
    # verdicts as the nonlinear multirate runs of the study (bounded / diverged at 0.06 s)
    from looplab.analysis.frequency import analyze_loop

    loop, _ = analyze_loop("rrr3")
    assert loop.stable()
    pm = [m["phase_margin"] for m in loop.margins()]  # deg
    assert min(pm) > 30.0
    loop_ms, _ = analyze_loop("rrr3", settings={"controller.kd_scale": 1.0})
    assert not loop_ms.stable()


def test_bad_settings_are_refused_before_any_work():
    import pytest

    with pytest.raises(ValueError, match=r"plant.d=0.2: must be > 2 L"):
        R.simulate("rrr3", backend="python", **{"plant.d": 0.2})
    with pytest.raises(ValueError, match=r"controller.kp=.*two values"):
        R.simulate("rrr3", backend="python", **{"controller.kp": (1.0,)})
    with pytest.raises(ValueError, match=r"branch"):
        R.simulate("rrr3", backend="python", **{"plant.branch": 9})
