"""The reference smoother: four lags of T = 0.2 s, with r' and r'' from its states.

Independent truths: python-control's ZOH discretisation of (1/(0.2 s + 1))^4 (and of
s and s^2 times it, for the derivatives), the continuous step response at the sample
points, and central finite differences of the smoother's own output.
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from looplab.signals.reference import PAPER_SCHEDULE, schedule, smoother_matrices, smoother_read, smoother_step

T = 0.2


def run_smoother(u, Ts):
    """(r, r', r'') at each tick; the input u[k] is held over [k Ts, (k+1) Ts)."""
    phi, gam = smoother_matrices(Ts, T)
    m = np.concatenate([phi.ravel(), gam])  # Phi row by row, then Gam: the kernels' flat layout
    s = np.zeros(6)  # the four states at offset 2, as a reference's state holds them
    out = np.zeros((len(u), 3))
    for k, uk in enumerate(u):
        out[k] = smoother_read(s, 2, T)
        smoother_step(s, 2, uk, m, 0)
    return out


def lag4(num):
    return ct.tf(num, [1.0]) * ct.tf([1.0], [T, 1.0]) ** 4


@pytest.mark.parametrize("Ts", [0.016, 0.008])
def test_matches_python_control_zoh(Ts):
    t = np.arange(0, 85.0, Ts)
    u = schedule(t, PAPER_SCHEDULE)
    ours = run_smoother(u, Ts)
    for col, num in enumerate(([1.0], [1.0, 0.0], [1.0, 0.0, 0.0])):  # r, s r, s^2 r
        sysd = ct.sample_system(lag4(num), Ts, method="zoh")
        ref = ct.forced_response(sysd, T=t, U=u).outputs
        scale = np.max(np.abs(ref))
        np.testing.assert_allclose(ours[:, col], ref, rtol=0, atol=1e-9 * scale)


def test_step_matches_continuous_response_at_samples():
    Ts = 0.016
    t = np.arange(0, 5.0, Ts)
    ours = run_smoother(np.full(len(t), 40.0), Ts)
    for col, num in enumerate(([1.0], [1.0, 0.0], [1.0, 0.0, 0.0])):
        ref = 40.0 * ct.step_response(lag4(num), T=t).outputs
        np.testing.assert_allclose(ours[:, col], ref, rtol=0, atol=1e-8 * np.max(np.abs(ref)))


def test_derivatives_match_finite_differences():
    Ts = 0.002
    t = np.arange(0, 40.0, Ts)
    out = run_smoother(schedule(t, PAPER_SCHEDULE), Ts)
    r, rd, rdd = out.T
    fd1 = (r[2:] - r[:-2]) / (2 * Ts)
    fd2 = (rd[2:] - rd[:-2]) / (2 * Ts)
    # central differences are O(Ts^2) on a smooth signal; r''' is continuous, r'''' jumps
    # at the steps, so the second check gets a looser bound (1e-3 of the peak)
    assert np.max(np.abs(fd1 - rd[1:-1])) < 1e-4 * np.max(np.abs(rd))
    assert np.max(np.abs(fd2 - rdd[1:-1])) < 1e-3 * np.max(np.abs(rdd))
    # and the derivatives are not trivially zero
    assert np.max(np.abs(rd)) > 50 and np.max(np.abs(rdd)) > 200
