"""adaptive_pid's counts that need m, each refused in one line naming the setting (not with
numpy's broadcasting error): limits of more values than inputs, and a K0 of more gains than
the four m x m matrices hold."""

import pytest

from looplab.controllers.adaptive_pid import AdaptivePIDParams, adaptive_pid


@pytest.mark.parametrize("u_min, u_max", [((-1.0, -1.0), (1.0, 1.0, 1.0)), ((-1.0, -1.0, -1.0), (1.0, 1.0))])
def test_limits_of_another_count_are_refused_by_name(u_min, u_max):
    with pytest.raises(ValueError, match=r"^u_min=.*, u_max=.*: need 2 values each, u_min < u_max$"):
        adaptive_pid(AdaptivePIDParams(), 2, 0.01, u_min=u_min, u_max=u_max)


@pytest.mark.parametrize("n", [15, 17])
def test_a_k0_of_another_count_is_refused_by_name(n):
    with pytest.raises(ValueError, match=rf"^K0: {n} values, need 16 \(K_P1, K_D1, K_P2, K_D2, each 2x2\)$"):
        adaptive_pid(AdaptivePIDParams(K0=tuple([0.1] * n)), 2, 0.01)
