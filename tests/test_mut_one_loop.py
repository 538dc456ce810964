"""plants/birotor/one_loop.py on small inputs, fast interpreted (the mutation run's first file):
:func:`any_frame` against each controller's own step, and :func:`shared`'s record layout (the
controller's parameters with the code of :data:`CODES` appended, as its docstring says)."""

import numpy as np
import pytest

from looplab.engine.frame import F_R, F_RD, F_RDD, F_V, F_Y, N_FRAME
from looplab.engine.system import SystemController
from looplab.plants.birotor import ctc, pid_ff, rfpt, smc
from looplab.plants.birotor import system as S
from looplab.plants.birotor.model import TABLE2
from looplab.plants.birotor.one_loop import CODES, any_frame, shared, shared_records
from looplab.plants.birotor.setup import CTC_TS

#: the four controllers, in the order of their codes 0, 1, 2, 3 (CODES)
CONTROLLERS = [
    (S.ctc_frame, ctc.ctc_step, ctc.ctc_params(2.25, TABLE2, CTC_TS), np.zeros(ctc.N_STATE)),
    (
        S.pid_ff_frame,
        pid_ff.pid_ff_step,
        pid_ff.pid_ff_params(pid_ff.TABLE3, TABLE2),
        pid_ff.pid_ff_state(pid_ff.TABLE3),
    ),
    (S.smc_frame, smc.smc_step, smc.smc_params(smc.SMCParams(), TABLE2, CTC_TS), np.zeros(smc.N_STATE)),
    (S.ctc_rfpt_frame, rfpt.ctc_rfpt_step, rfpt.rfpt_params(rfpt.RFPTParams(), TABLE2, CTC_TS), np.zeros(rfpt.N_STATE)),
]


def _frame(y, v, r, rd, rdd):
    """A frame of two outputs: the birotor's in column 0, another signal's in column 1 (a plant
    that also measures something else): the adapters read column 0 only."""
    fr = np.zeros((N_FRAME, 2))
    fr[F_Y], fr[F_V], fr[F_R], fr[F_RD], fr[F_RDD] = (y, -5.0), (v, 9.0), (r, 31.0), (rd, -2.0), (rdd, 7.0)
    return fr


def test_codes_are_the_four_controllers_in_order():
    assert [CODES[id(f)] for f, *_ in CONTROLLERS] == [0.0, 1.0, 2.0, 3.0]


@pytest.mark.parametrize("k", range(4))
def test_shared_record_appends_the_code_and_runs_the_controllers_step(k):
    frame_fn, step, p, s0 = CONTROLLERS[k]
    ctrl = SystemController(frame_fn, p, s0, CTC_TS, name=f"c{k}")
    sh = shared(ctrl)
    assert sh.step is any_frame and sh.name == ctrl.name and sh.Ts == ctrl.Ts
    np.testing.assert_array_equal(sh.params, [*p, float(k)])
    assert shared(sh) is sh
    plant, rec, ref = shared_records((1, ctrl, 3))
    assert (plant, ref) == (1, 3) and rec.step is any_frame and np.array_equal(rec.params, sh.params)
    # a second command slot beside it (a plant of two inputs): the adapter writes command 0 only
    s1, s2, u = s0.copy(), s0.copy(), np.array([0.0, -123.0])
    for i, (y, v, r, rd, rdd) in enumerate(
        [(1.0, 0.5, 3.0, 2.0, -1.0), (2.5, 8.0, 6.0, 1.5, 0.25), (4.0, 3.0, 7.0, -0.5, 4.0)]
    ):
        any_frame(s1, sh.params, _frame(y, v, r, rd, rdd), u)
        assert u[0] == step(s2, p, y, v, r, rd, rdd) and u[1] == -123.0, i
        np.testing.assert_array_equal(s1, s2)
    assert u[0] != 0.0


def test_shared_refuses_a_foreign_controller():
    with pytest.raises(ValueError, match=r"^controller 'mine': its step is not one of the birotor's controllers$"):
        shared(SystemController(lambda *a: None, np.zeros(1), np.zeros(1), 0.016, name="mine"))
