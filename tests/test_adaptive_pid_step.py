"""The adaptive PID's step against the module docstring's Eq. 5 and laws (19a-d) in numpy
matrices (m = 2, full Gammas, the rate lag, Case A's delay and Case B's solved loop with clipped
commands), the gain names and matrices, and every refusal of adaptive_pid."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.controllers.adaptive_pid import AdaptivePIDParams, adaptive_pid, gain_matrices, gain_names
from looplab.engine.frame import F_R, F_RD, F_V, F_Y

M = 2
G_P1 = np.array([[2.0, 0.5], [0.5, 1.0]])
G_D1 = np.array([[1.0, -0.2], [-0.2, 0.5]])
G_P2 = np.array([[0.3, 0.0], [0.0, 0.7]])
G_D2 = np.array([[0.4, 0.1], [0.1, 0.2]])
CB = np.array([[1.0, 0.3], [-0.2, 0.8]])


def params(case="A", loop="delay", tf=0.0, k0=()):
    return AdaptivePIDParams(
        case=case,
        H1=(0.5, 1.5),
        H2=(0.25, 0.75) if case == "A" else (0.0,),
        gamma_I=1.3,
        Gamma_P1=tuple(G_P1.ravel()),
        Gamma_D1=tuple(G_D1.ravel()),
        Gamma_P2=tuple(G_P2.ravel()),
        Gamma_D2=tuple(G_D2.ravel()),
        loop=loop,
        cb=tuple(CB.ravel()) if loop == "solve" else (),
        Tf=tf,
        K0=k0,
    )


def reference(prm, frames, ts, lo, hi):
    H1, H2 = np.diag(prm.H1), np.diag(np.resize(prm.H2, M))
    KI0, KP0 = prm.gamma_I * H1, prm.gamma_I * H2
    k0 = np.asarray(prm.K0, float).reshape(4, M, M) if prm.K0 else np.zeros((4, M, M))
    KP1, KD1, KP2, KD2 = (k.copy() for k in k0)
    solve = prm.loop == "solve"
    cb = CB if solve else np.zeros((M, M))
    integ, up, z = np.zeros(M), np.zeros(M), np.zeros(M)
    out = []
    for k, f in enumerate(frames):
        ym, ymd, y, rate = f[F_R, :M], f[F_RD, :M], f[F_Y, :M], f[F_V, :M]
        zn = rate - cb @ up
        z = (prm.Tf * z + ts * zn) / (prm.Tf + ts) if (prm.Tf > 0 and k > 0) else zn
        ed = ymd - z
        e = ym - y
        integ = integ + ts * e
        w = KI0 @ integ + KP0 @ e + KP1 @ e + KP2 @ ym + KD2 @ ymd
        if solve:
            u = np.linalg.solve(np.eye(M) + KD1 @ cb, w + KD1 @ ed)
            ed = ed - cb @ u
        else:
            u = w + KD1 @ ed
        up = np.clip(u, lo, hi)
        sv = H1 @ e + H2 @ ed
        KP1 = KP1 + ts * np.outer(G_P1 @ sv, e)
        KD1 = KD1 + ts * np.outer(G_D1 @ sv, ed)
        KP2 = KP2 + ts * np.outer(G_P2 @ sv, ym)
        KD2 = KD2 + ts * np.outer(G_D2 @ sv, ymd)
        out.append(u)
    return np.array(out), np.stack([KP1, KD1, KP2, KD2])


def frames(n=30, seed=1):
    rng = np.random.default_rng(seed)
    f = np.zeros((n, 5, M))
    t = np.arange(n)[:, None] * 0.1
    f[:, F_R] = np.sin(t + np.array([0.0, 1.0]))
    f[:, F_RD] = np.cos(t + np.array([0.0, 1.0]))
    f[:, F_Y] = rng.normal(0, 0.5, (n, M))
    f[:, F_V] = rng.normal(0, 2.0, (n, M))
    return f


@pytest.mark.parametrize(
    ("case", "loop", "tf", "k0"),
    [
        ("A", "delay", 0.0, ()),
        ("A", "delay", 0.2, tuple(np.linspace(-0.5, 0.5, 16))),
        ("B", "delay", 0.0, ()),
        ("B", "solve", 0.0, tuple(np.linspace(0.2, -0.3, 16))),
        ("B", "solve", 0.15, ()),
    ],
)
def test_step_is_eq5_with_the_adaptive_laws(case, loop, tf, k0):
    ts = 0.05
    lo, hi = np.array([-0.8, -1.0]), np.array([0.9, 1.2])
    prm = params(case, loop, tf, k0)
    ctrl = adaptive_pid(prm, M, ts, u_min=tuple(lo), u_max=tuple(hi))
    s = ctrl.state0.copy()
    fr = frames()
    ours = []
    for f in fr:
        u = np.zeros(M)
        ctrl.step(s, ctrl.params, f, u)
        ours.append(u.copy())
    ref, gains = reference(prm, fr, ts, lo, hi)
    np.testing.assert_allclose(ours, ref, rtol=1e-10, atol=1e-12)
    assert np.any(ref < lo) or np.any(ref > hi)  # the limits matter for Case B's loop
    np.testing.assert_allclose(s[: 4 * M * M].reshape(4, M, M), gains, rtol=1e-10, atol=1e-12)
    assert ctrl.traced == tuple(gain_names(M))


def test_gain_names_and_matrices():
    names = gain_names(2)
    assert names[:5] == ["K_P1[0,0]", "K_P1[0,1]", "K_P1[1,0]", "K_P1[1,1]", "K_D1[0,0]"]
    assert len(names) == 16 and names[-1] == "K_D2[1,1]"
    traces = {n: np.array([float(k), 10.0 + k]) for k, n in enumerate(names)}
    mats = gain_matrices(traces, 2)
    np.testing.assert_array_equal(mats["K_D1"][0], [[4.0, 5.0], [6.0, 7.0]])
    np.testing.assert_array_equal(mats["K_D2"][1], [[22.0, 23.0], [24.0, 25.0]])


@pytest.mark.parametrize(
    ("kw", "m", "message"),
    [
        ({}, 0, r"^m=0: need a whole number >= 1"),
        ({}, 1.0, r"^m=1.0: need a whole number >= 1"),
        ({"case": "C"}, 2, r"^case='C': allowed A, B$"),
        ({"loop": "iterate"}, 2, r"^loop='iterate': allowed delay, solve$"),
        ({"H1": (1.0, 2.0, 3.0)}, 2, r"^H1=\[1.0, 2.0, 3.0\]: need 1 or 2 values \(the diagonal, Eq. 20\)$"),
        ({"H1": (1.0, 2.0)}, 3, r"^H1=\[1.0, 2.0\]: need 1 or 3 values \(the diagonal, Eq. 20\)$"),
        ({"H1": (1.0, 0.1, 0.1, 1.0)}, 2, r"^H1=\[1.0, 0.1, 0.1, 1.0\]: need 1 or 2 values \(the diagonal, Eq. 20\)$"),
        ({"H2": (1.0, 0.1, 0.1, 1.0)}, 2, r"^H2=\[1.0, 0.1, 0.1, 1.0\]: need 1 or 2 values \(the diagonal, Eq. 20\)$"),
        ({"H1": (1.0, 0.0)}, 2, r"^H1=\(1.0, 0.0\): must be a finite number > 0 \(each value\)$"),
        ({"H1": (math.nan,)}, 2, r"^H1=\(nan,\): must be a finite number > 0 \(each value\)$"),
        ({"H2": (0.5, 0.0)}, 2, r"^H2=\(0.5, 0.0\): Case A \(Theorem 1\) needs every h_2j > 0$"),
        ({"case": "B", "H2": (0.0, 0.1)}, 2, r"^H2=\(0.0, 0.1\): Case B \(Corollary 1\) needs H2 = 0$"),
        ({"case": "B", "H2": (-0.1,)}, 2, r"^H2=\(-0.1,\): must be a finite number >= 0 \(each value\)$"),
        ({"gamma_I": 0.0}, 2, r"^gamma_I=0.0: must be a finite number > 0$"),
        ({"gamma_I": -1.0}, 2, r"^gamma_I=-1.0: must be a finite number > 0$"),
        ({"gamma_I": math.inf}, 2, r"^gamma_I=inf: must be a finite number > 0$"),
        ({"Gamma_P1": (1.0, 0.5, 0.0, 1.0)}, 2, r"^Gamma_P1=\[1.0, 0.5, 0.0, 1.0\]: must be symmetric positive"),
        ({"Gamma_D2": (1.0, -2.0)}, 2, r"^Gamma_D2=\[1.0, 0.0, 0.0, -2.0\]: must be symmetric positive"),
        ({"loop": "solve", "cb": (1.0, 0.0, 0.0, 1.0)}, 2, r"^loop='solve': only Case B has the algebraic loop"),
        (
            {"case": "B", "H2": (0.0,), "loop": "solve", "cb": (1.0,)},
            2,
            r"^cb=\[1.0\]: loop='solve' needs the plant's CB, 4",
        ),
        ({"Tf": -0.1}, 2, r"^Tf=-0.1: must be a finite number >= 0$"),
        ({"Tf": math.nan}, 2, r"^Tf=nan: must be a finite number >= 0$"),
        ({"K0": (1.0,) * 15}, 2, r"^K0: 15 values, need 16 \("),
        ({"K0": (math.nan,) * 16}, 2, r"^K0=\(nan, .*\): must be a finite number \(each value\)$"),
    ],
)
def test_bad_settings_are_refused(kw, m, message):
    with pytest.raises(ValueError, match=message):
        adaptive_pid(AdaptivePIDParams(**kw), m, 0.01)


@pytest.mark.parametrize("ts", [0.0, -0.01, math.nan, "0.01"])
def test_bad_period_is_refused(ts):
    with pytest.raises(ValueError, match=r"^Ts=.*: must be a finite number > 0 s$"):
        adaptive_pid(AdaptivePIDParams(), 2, ts)


@pytest.mark.parametrize(
    ("lo", "hi"), [((-1.0,), (1.0, 1.0)), ((-1.0, -1.0), (1.0,)), ((-1.0, 1.0), (1.0, 1.0)), ((0.0, 2.0), (1.0, 1.0))]
)
def test_bad_limits_are_refused(lo, hi):
    with pytest.raises(ValueError, match=r"^u_min=.*, u_max=.*: need 2 values each, u_min < u_max$"):
        adaptive_pid(AdaptivePIDParams(), 2, 0.01, u_min=lo, u_max=hi)


def test_semidefinite_gammas_and_edges_are_accepted():
    prm = AdaptivePIDParams(Gamma_P1=(0.0,), Gamma_D1=(1.0, 0.0), Tf=0.0, gamma_I=1e-9, H1=(1e-9,))
    assert adaptive_pid(prm, 2, 0.01).info["gamma_I"] == 1e-9
    assert adaptive_pid(AdaptivePIDParams(), 1, 0.01).params[0] == 1
