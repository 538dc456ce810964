"""pid_closed_loop needs a PID or the chapter's settings: one line, not a TypeError."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.analysis.sampled_variance import SampledPlant, pid_closed_loop, pid_matrices


def test_neither_a_pid_nor_settings_is_refused_in_one_line():
    sp = SampledPlant.build(np.array([[-1.0]]), [1.0], np.array([[1.0]]), [1.0], [1.0], 0.2)
    with pytest.raises(ValueError, match=r"^pid_closed_loop: give pid= \(a PID\) or settings="):
        pid_closed_loop(sp)
    # the settings given, the loop is the one of Eq. 18's matrices
    cl = pid_closed_loop(sp, settings=(0.9, 1.0, 0.2))
    Fr = pid_matrices(0.9, 1.0, 0.2, 0.2)[0]
    assert cl.Phi.shape[0] == sp.F.shape[0] + np.atleast_2d(Fr).shape[0]
