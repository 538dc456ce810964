"""The chapter-3 active roll control: Eq. 41 as printed is the right inverse C^T (C C^T)^-1 of
Eq. 40 (and numpy's pseudo-inverse), its numbers at the chapter's geometry (the digest's check),
the roll-moment rejection's moment under each reading (as printed the outside actuators make
2 M_r), and one step of the controller kernel against the same arithmetic done by hand."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.engine.frame import F_V, F_Y, N_FRAME
from looplab.plants.vehicle import vehicle_plant
from looplab.plants.vehicle.arc import (
    ARCParams,
    ARCRMRParams,
    arc_controller,
    decoupling_matrix,
    printed_inverse,
    rmr_forces,
)

GEOMS = [(1.34, 1.04, 1.34), (1.1, 1.5, 1.6)]


@pytest.mark.parametrize("geom", GEOMS)
def test_eq41_is_the_right_inverse_ct_cct_inv(geom):
    C = decoupling_matrix(*geom)
    T = printed_inverse(*geom)
    assert np.allclose(C @ T, np.eye(3), rtol=0, atol=1e-14)
    assert np.allclose(T, C.T @ np.linalg.inv(C @ C.T), rtol=1e-13, atol=1e-15)
    assert np.allclose(T, np.linalg.pinv(C), rtol=1e-12, atol=1e-14)


def test_eq41_at_the_chapters_geometry():
    # the digest's check (ch3_checks.py), to its 4 decimals
    want = [[0.2185, -0.2101, 0.3731], [0.2185, -0.2101, -0.3731], [0.2815, 0.2101, 0.3731], [0.2815, 0.2101, -0.3731]]
    assert np.allclose(printed_inverse(1.34, 1.04, 1.34), want, atol=5e-5)
    # a 10 % error in a geometry value moves an entry beyond that rounding
    for g in ((1.474, 1.04, 1.34), (1.34, 1.144, 1.34), (1.34, 1.04, 1.474)):
        assert not np.allclose(printed_inverse(*g), want, atol=5e-5)


def _moment(f, w):
    return 0.5 * w * (f[0] - f[1] + f[2] - f[3])  # Eq. 39 (ISO: left up > 0)


@pytest.mark.parametrize("ay", [4.0, -6.0])
def test_rmr_readings(ay):
    ms, b, w = 788.65, 0.5, 1.34
    mr = ms * ay * b  # Eq. 42
    lit = rmr_forces(ay, ms, b, w, "literal")
    # Eqs. 43-44: only the two outside corners, each M_r / (w/2): together 2 M_r against the roll
    outside = [1, 3] if ay > 0 else [0, 2]
    assert np.count_nonzero(lit) == 2 and set(np.flatnonzero(lit)) == set(outside)
    assert lit[outside[0]] == pytest.approx(abs(mr) / (w / 2), rel=1e-14)
    assert _moment(lit, w) == pytest.approx(-2 * mr, rel=1e-14)
    assert _moment(rmr_forces(ay, ms, b, w, "half"), w) == pytest.approx(-mr, rel=1e-14)
    anti = rmr_forces(ay, ms, b, w, "antisymmetric")
    assert _moment(anti, w) == pytest.approx(-mr, rel=1e-14)
    assert abs(anti.sum()) < 1e-12
    assert not rmr_forces(ay, ms, b, w, "off").any()


@pytest.mark.parametrize("reading", ["off", "literal", "half", "antisymmetric"])
def test_controller_step_is_pid_through_eq41_plus_rmr(reading):
    plant = vehicle_plant()
    prm = ARCRMRParams(rmr=reading) if reading != "off" else ARCParams()
    c = arc_controller(prm, plant, 0.01)
    fr = np.zeros((N_FRAME, len(plant.outputs)))
    iz, iph, iay = (plant.outputs.index(n) for n in ("Z_s", "phi", "a_y"))
    fr[F_Y, iz], fr[F_V, iz] = 0.004, 0.02
    fr[F_Y, iph], fr[F_V, iph] = 0.03, 0.1
    fr[F_Y, iay] = 5.0
    s, u = c.state0.copy(), np.zeros(4)
    c.step(s, c.params, fr, u)
    # by hand: e = 0 - y, e' = 0 - y', the integral after one period
    fz = 30000 * -0.004 + 0.00033 * (-0.004 * 0.01) + 22500 * -0.02
    mphi = 7500 * -0.03 + 0.00003 * (-0.03 * 0.01) + 3000 * -0.1
    want = np.linalg.pinv(decoupling_matrix(1.34, 1.04, 1.34)) @ [fz, 0.0, mphi]
    want += rmr_forces(5.0, prm.m_s, prm.b, prm.w, reading)
    assert np.allclose(u, want, rtol=1e-12, atol=1e-9)
    # the corner forces give back the PID's heave force and roll moment (plus the RMR's)
    C = decoupling_matrix(1.34, 1.04, 1.34)
    extra = C @ rmr_forces(5.0, prm.m_s, prm.b, prm.w, reading)
    assert np.allclose(C @ u - extra, [fz, 0.0, mphi], rtol=1e-12, atol=1e-9)


def test_chapter_gains_as_printed():
    p = ARCParams()
    assert (p.kp_heave, p.ki_heave, p.kd_heave) == (30000.0, 0.00033, 22500.0)
    assert (p.kp_roll, p.ki_roll, p.kd_roll) == (7500.0, 0.00003, 3000.0)
    assert ARCRMRParams().rmr == "literal" and ARCParams().rmr == "off"


def test_manoeuvre_signals():
    import math

    from looplab import registry as R
    from looplab.plants.vehicle.manoeuvres import signal

    s = signal("step-steer")
    # 180 deg clockwise (ISO: negative) after the ramp, 0 before t = 1 s; at 50 km/h (the
    # scenario's initial v_x)
    assert s.shape == (1001, 1)
    assert s[-1, 0] == -math.pi and s[50, 0] == 0.0
    d = signal("dlc")
    assert abs(d[:, 0].sum()) < 1e-9 and d[:, 0].max() == pytest.approx(math.radians(40.0), rel=1e-3)
    pm = R.plant("vehicle")
    assert set(pm.scenarios()) == {"step-steer", "dlc"}
    sc = pm.scenario_named("dlc")
    assert (sc.Ts, sc.duration, sc.signal_dt) == (0.01, 10.0, 0.01)
    assert sc.x0 == {"v_x": 80 / 3.6} and pm.scenario_named("step-steer").x0 == {"v_x": 50 / 3.6}
    with pytest.raises(ValueError, match="allowed step-steer, dlc"):
        signal("slalom")
