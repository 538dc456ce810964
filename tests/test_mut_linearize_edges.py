"""engine/linearize.py at its edges, each against a closed form typed here or python-control:

- the exact sampling of a dead time d = m Ts + f (zero-order hold): a sliver f of a period, however
  small against Ts (down to the 1e-12 Ts that absorbs the rounding of d / Ts), is the previous
  command's share of the period; a d / Ts that rounds a hair below a whole number is that number;
- the pruning of a state that nothing reads (a plant's, and a controller's logged value and its
  unused previous measurement): the realisation keeps the transfer function's poles and no others;
- a continuous plant is linearised continuous even when its record carries a sample_time;
- a controller of 64 commands (as many as the command count's probe holds) linearises.
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from looplab.engine.frame import F_R, F_Y
from looplab.engine.linearize import linearize_controller, linearize_plant, prune
from looplab.engine.system import SystemController
from looplab.plants.function import from_function


def lag(x, u):
    return (u[0] - x[0],)


def sampled_lag_pulse(Ts: float, m: int, f: float, n: int) -> np.ndarray:
    """y_k of x' = u(t - d) - x, y = x, d = m Ts + f, for the held pulse u_0 = 1 (u_k = 0 after),
    by hand: x_{k+1} = e^{-Ts} x_k + g1 u_{k-m-1} + g0 u_{k-m}, where u_{k-m-1} acts over the
    first f of the period, g1 = e^{-Ts} (e^f - 1), and u_{k-m} over the rest, g0 = 1 - e^{-(Ts - f)}
    (expm1 keeps a small f's share to full precision)."""
    a = math.exp(-Ts)
    g1 = a * math.expm1(f)
    g0 = -math.expm1(-(Ts - f))
    y = np.zeros(n)
    x = 0.0
    for k in range(n - 1):
        u1 = 1.0 if k - m - 1 == 0 else 0.0
        u0 = 1.0 if k - m == 0 else 0.0
        x = a * x + g1 * u1 + g0 * u0
        y[k + 1] = x
    return y


def _pulse_response(sysd: control.StateSpace, n: int) -> np.ndarray:
    u = np.zeros(n)
    u[0] = 1.0
    return np.asarray(control.forced_response(sysd, T=np.arange(n) * sysd.dt, U=u).outputs).ravel()


@pytest.mark.parametrize(
    ("Ts", "m", "frac"),
    [
        (0.1, 2, 0.37),  # an ordinary fractional dead time
        (0.1, 2, 5e-10),  # a sliver 5e-10 Ts past two periods: below the 1e-9 that snaps d / Ts from below
        (1e-4, 1, 1e-5),  # a fast loop (10 kHz), a sliver of 1 ns: 1e-5 of the period, far above 1e-12 Ts
        (0.1, 0, 5e-10),  # a sliver with no whole period before it
    ],
)
def test_a_fractional_dead_time_is_sampled_exactly_however_small_its_sliver(Ts, m, frac):
    d = Ts * (m + frac)
    lp = linearize_plant(from_function(lag, ["x"], ["u"], ["x"], input_delay=[d]), x0=[0.0], u0=[0.0])
    f = d - m * Ts
    n = m + 6
    # the sliver's share is frac of a period: compared to 1e-12 of the response's size
    np.testing.assert_allclose(
        _pulse_response(lp.discretize(Ts), n), sampled_lag_pulse(Ts, m, f, n), rtol=1e-12, atol=1e-15 * Ts
    )


def test_a_dead_time_whose_ratio_rounds_below_whole_periods_is_whole():
    """0.3 / 0.1 = 2.9999999999999996 in floating point: the dead time is three periods, u_k
    reaches y at k + 4 with all of its 1 - e^{-Ts}, and no state holds a fourth past command."""
    assert 0.3 / 0.1 < 3.0
    lp = linearize_plant(from_function(lag, ["x"], ["u"], ["x"], input_delay=[0.3]), x0=[0.0], u0=[0.0])
    sysd = lp.discretize(0.1)
    np.testing.assert_allclose(_pulse_response(sysd, 9), sampled_lag_pulse(0.1, 3, 0.0, 9), rtol=1e-12, atol=1e-16)
    assert sysd.nstates == 1 + 3


def chain(x, u):
    """x1' = u - x1 (read by y), x2' = x1 - 2 x2 (read by nothing): the map u -> y is 1 / (s + 1)."""
    return (u[0] - x[0], x[0] - 2.0 * x[1])


def test_a_state_that_nothing_reads_is_pruned_from_a_plant():
    lp = linearize_plant(from_function(chain, ["x1", "x2"], ["u"], ["x1"]), x0=[0.0, 0.0], u0=[0.0])
    assert lp.states == ("x1",)
    np.testing.assert_allclose(control.poles(lp.ss), [-1.0], rtol=1e-9)
    w = np.array([0.1, 1.0, 10.0])
    np.testing.assert_allclose(lp.frequency_response(w)[:, 0, 0], 1.0 / (1j * w + 1.0), rtol=1e-9)


@pytest.mark.parametrize("tol", [0.0, 1e-9])
def test_prune_drops_an_unread_state_and_keeps_the_others(tol):
    """A = [[-1, 0], [1, -2]], B = [1, 0]', C = [1, 0]: state 1 moves but nothing reads it
    (its column of A besides itself is 0, its column of C is 0); state 0 is read by y."""
    A = np.array([[-1.0, 0.0], [1.0, -2.0]])
    B = np.array([[1.0], [0.0]])
    C = np.array([[1.0, 0.0]])
    assert prune(A, B, C, tol=tol).tolist() == [0]
    # a read of 2 tol (above the tolerance) keeps it
    C2 = np.array([[1.0, 2 * tol if tol else 1.0]])
    assert prune(A, B, C2, tol=tol).tolist() == [0, 1]


def test_a_controller_s_logged_error_and_unused_previous_measurement_are_pruned():
    """A PI, s0 += ki Ts e then u = kp e + s0 (e = r - y), which also logs e in s1 (read by
    nothing) and does not read the rate, so the previous measurement behind it is read by nothing:
    K(z) = -(kp + ki Ts z / (z - 1)), one pole at z = 1."""
    kp, ki, Ts = 2.0, 0.5, 0.1

    def step(s, p, frame, u):
        e = frame[F_R, 0] - frame[F_Y, 0]
        s[0] += ki * Ts * e
        s[1] = e
        u[0] = kp * e + s[0]

    ctrl = SystemController(step=step, params=np.zeros(1), state0=np.zeros(2), Ts=Ts)
    K = linearize_controller(ctrl, [1.0])
    assert K.nstates == 1
    np.testing.assert_allclose(control.poles(K), [1.0], rtol=1e-9)
    w = np.array([0.3, 3.0, 20.0])
    z = np.exp(1j * w * Ts)
    np.testing.assert_allclose(K.frequency_response(w).complex.ravel(), -(kp + ki * Ts * z / (z - 1.0)), rtol=1e-8)


def test_a_continuous_plant_with_a_sample_time_in_its_record_linearises_continuous():
    """kind decides, not a stray sample_time: x' = u - x sampled at 0.1 s is python-control's
    zero-order hold of 1 / (s + 1)."""
    plant = from_function(lag, ["x"], ["u"], ["x"], sample_time=0.1)
    lp = linearize_plant(plant, x0=[0.0], u0=[0.0])
    assert lp.dt == 0.0
    ref = control.sample_system(control.ss(-1.0, 1.0, 1.0, 0.0), 0.1, method="zoh")
    w = np.array([0.5, 5.0, 30.0])
    np.testing.assert_allclose(
        lp.discretize(0.1).frequency_response(w).complex.ravel(), ref.frequency_response(w).complex.ravel(), rtol=1e-10
    )


def test_a_controller_of_64_commands_linearises():
    """u_j = (j + 1)(r - y) for j = 0..63: K = -(j + 1) per command (the command count's probe
    holds 64)."""

    def step(s, p, frame, u):
        e = frame[F_R, 0] - frame[F_Y, 0]
        for j in range(64):
            u[j] = (j + 1.0) * e

    ctrl = SystemController(step=step, params=np.zeros(1), state0=np.zeros(1), Ts=0.1)
    K = linearize_controller(ctrl, [1.0])
    assert K.noutputs == 64 and K.nstates == 0
    np.testing.assert_allclose(np.asarray(K.D).ravel(), -(np.arange(64) + 1.0), rtol=1e-8)
