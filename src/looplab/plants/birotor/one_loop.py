"""One compiled loop for all the birotor's controllers (CTC, PID-FF, sliding mode, CTC +
RFPT), for studies that run them side by side.

Why: the engine compiles one loop per controller kernel (the controller is inlined into
the loop, :func:`looplab.engine.mimo.loop_for`), plus one parallel batch kernel per
loop. On a cold numba cache that is ~13 s of CPU per loop and ~3.5 s per batch kernel, and
``looplab reproduce birotor-compare --quick`` spent 68 of its 73 s compiling four of each.
:func:`shared` gives a controller record whose step is :func:`any_step`: the four
controllers behind one branch on a code stored as the last parameter. A study whose runs
all use it compiles one loop and one batch kernel.

The numbers do not change: each branch calls the controller's own kernel with the same
state and parameters (the extra trailing parameter is never read by them), and numba
compiles without fast-math, so the arithmetic is the same IEEE operations in the same order
(tests/test_birotor_compare.py compares the two records on both backends).
``looplab birotor simulate`` keeps the direct records, and its cache.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...core.kernel import kernel
from ...engine.spec import Controller
from .ctc import ctc_step
from .pid_ff import pid_ff_step
from .rfpt import ctc_rfpt_step
from .smc import smc_step

K_CTC, K_PID_FF, K_SMC, K_CTC_RFPT = 0.0, 1.0, 2.0, 3.0


@kernel
def any_step(s, p, y, v, r, rd, rdd):
    """The step of the controller whose code is ``p[-1]`` (:data:`CODES`), with ``s`` and
    ``p`` as that controller's own (it reads only its leading parameters)."""
    code = p[p.shape[0] - 1]
    if code == K_CTC:
        return ctc_step(s, p, y, v, r, rd, rdd)
    if code == K_PID_FF:
        return pid_ff_step(s, p, y, v, r, rd, rdd)
    if code == K_SMC:
        return smc_step(s, p, y, v, r, rd, rdd)
    return ctc_rfpt_step(s, p, y, v, r, rd, rdd)


#: the controller kernels :func:`any_step` runs, by their code
CODES = {id(ctc_step): K_CTC, id(pid_ff_step): K_PID_FF, id(smc_step): K_SMC, id(ctc_rfpt_step): K_CTC_RFPT}


def shared(ctrl: Controller) -> Controller:
    """``ctrl`` run by :func:`any_step`: its parameters with the kernel's code appended."""
    if ctrl.step is any_step:
        return ctrl
    code = CODES.get(id(ctrl.step))
    if code is None:
        raise ValueError(f"controller {ctrl.name!r}: its step is not one of the birotor's controllers")
    return replace(ctrl, step=any_step, params=np.append(np.asarray(ctrl.params, dtype=float), code))


def shared_records(records):
    """``(plant, ctrl, ref, loop, sensor, dist)`` with ``ctrl`` replaced by :func:`shared`."""
    plant, ctrl, *rest = records
    return (plant, shared(ctrl), *rest)
