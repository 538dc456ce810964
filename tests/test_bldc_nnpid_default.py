"""`looplab simulate bldc` (and bldc-eq10) under its default NN-PID runs the chapter's Fig. 18 step:
the plant's default is the ch04 study's default reading (gains scaled by 0.2, 0.05, 0.1), because
the literal gains in (0, 1) start near 0.5 and Eq. 25 under a P controller alone is stable only for
Kp < 0.43, so that reading diverges in a few samples (it stays a setting: gain_scale=1,1,1)."""

import numpy as np
import pytest

from looplab import registry as R

#: Eq. 25 of ch. 4 as printed: omega(k+1) = 0.417 omega(k) + 0.102 omega(k-1) + 3.058 u(k)
A1, A2, B1 = 0.417, 0.102, 3.058


def _stable_under_p(kp: float) -> bool:
    # u(k) = kp (r - omega(k)): z^2 - (a1 - b1 kp) z - a2
    return bool(np.all(np.abs(np.roots([1.0, -(A1 - B1 * kp), -A2])) < 1.0))


def test_eq25_under_p_alone_is_stable_only_below_0_43():
    assert _stable_under_p(0.42) and not _stable_under_p(0.44)
    assert not _stable_under_p(0.5)  # the literal NN-PID's first Kp: (1 + tanh(~0)) / 2


@pytest.mark.parametrize("plant", ["bldc", "bldc-eq10"])
def test_the_default_nn_pid_tracks_the_fig18_step(plant):
    r = R.simulate(plant, backend="python")
    assert r.status == "ok"
    assert abs(10.0 - r["omega"][-1]) < 0.01 * 10.0  # Fig. 18: the 10 rad/s step is reached


def test_the_literal_gains_diverge_as_the_study_says():
    r = R.simulate("bldc", backend="python", **{"controller.gain_scale": (1.0, 1.0, 1.0)})
    assert r.status == "diverged" and r.time[-1] < 0.01
