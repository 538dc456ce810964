"""The loop kernels' argument records (issue 24): the per-run record's rows, and the field
indices against the records that the engine packs."""

from __future__ import annotations

import numpy as np

from looplab.engine import mimo as M
from looplab.engine import mimo_loop as K
from looplab.engine.references import steps
from looplab.engine.system import Run, SystemController, SystemPlant


def test_runs_rows_are_views_of_rows_a_to_b_of_every_member():
    runs = tuple(np.arange(10.0 * (i + 1)).reshape(10, i + 1) for i in range(K.N_RUNS))
    rows = K.runs_rows(runs, 3, 7)
    assert len(rows) == K.N_RUNS
    for whole, part in zip(runs, rows):
        assert np.array_equal(part, whole[3:7])  # numpy's own slice
        assert np.shares_memory(part, whole)  # a view: the loop advances it in place
        part[0, 0] = -1.0
        assert whole[3, 0] == -1.0


def _deriv(x, uc, w, p, dx):
    dx[0] = -x[0] + uc[0]


def _output(x, uc, p, y):
    y[0] = x[0]


def _ctrl(s, p, frame, u):
    u[0] = 0.0


def test_the_field_indices_name_what_pack_puts_there():
    plant = SystemPlant(
        deriv=_deriv,
        output=_output,
        params=np.array([7.0, 8.0]),
        x0=np.array([0.5]),
        states=("x",),
        inputs=("u",),
        outputs=("y",),
        channels=((0, 0.25),),
        u_min=(-3.0,),
        u_max=(4.0,),
        name="lag",
    )
    ctrl = SystemController(step=_ctrl, params=np.array([1.0, 2.0, 3.0]), state0=np.array([9.0]), Ts=0.1)
    ref = steps(("y",), {"y": 1.0})
    pk = M.pack(plant, ctrl, ref, Run(duration=1.0), seed=3)
    per = pk.per_run
    assert len(per) == K.R_TRACE  # the record less what the loop writes
    assert np.array_equal(per[K.R_PP], [7.0, 8.0]) and np.array_equal(per[K.R_X], [0.5])
    assert np.array_equal(per[K.R_CP], [1.0, 2.0, 3.0]) and np.array_equal(per[K.R_CS], [9.0])
    assert per[K.R_RNG].dtype == np.uint64 and per[K.R_RNG2].dtype == np.uint64
    sh = pk.shared
    assert len(sh) == K.N_SHARED
    assert np.array_equal(sh[K.S_SRC], [0]) and np.array_equal(sh[K.S_DLY], [0.25])
    assert np.array_equal(sh[K.S_UMIN], [-3.0]) and np.array_equal(sh[K.S_UMAX], [4.0])
    assert np.array_equal(sh[K.S_BRK], [0])  # 0.25 s is 2.5 periods of 0.1 s: a fractional channel
    work = K.lane_work(3, 1, 1, 1, 1, 0, False, pk.cfg, pk.shared)
    assert len(work) == K.N_WORK
    assert work[K.W_LIVE].dtype == np.bool_ and work[K.W_LIVE].all()
    assert work[K.W_HIST].shape == (3, 1, int(pk.cfg[K.C_NRING]))
    assert work[K.W_CHV].shape == (2, 3, 1) and work[K.W_TSWC].shape == (1,)
