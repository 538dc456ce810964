"""One compiled loop for all the birotor's controllers (CTC, PID-FF, sliding mode, CTC +
RFPT), for studies that run them side by side.

Why: the engine compiles one loop per controller kernel (the controller is inlined into
the loop, :func:`looplab.engine.mimo.loop_for`), plus one parallel batch kernel per
loop. On a cold numba cache that is ~13 s of CPU per loop and ~3.5 s per batch kernel, and
``looplab reproduce birotor-compare --quick`` spent 68 of its 73 s compiling four of each.
:func:`shared` gives a controller record whose step is :func:`any_frame`: the four
controllers behind one branch on a code stored as the last parameter. A study whose runs
all use it compiles one loop and one batch kernel.

The numbers do not change: each branch calls the controller's own kernel with the same
state and parameters (the extra trailing parameter is never read by them), and numba
compiles without fast-math, so the arithmetic is the same IEEE operations in the same order
(tests/test_birotor_compare.py compares the two records on both backends).
``looplab birotor simulate`` keeps the direct records, and its cache.

:func:`together` does the same for a study that calls the plant's own functions
(``monte_carlo``, ``simulate``): within it, ``system.general_engine_records`` gives the
shared controller and a reference that runs the steps and the chirp in one loop
(:func:`looplab.engine.references.one_of`). ``looplab reproduce birotor`` runs each family
of readings inside it (with ``engine.mimo.shared_bindings``): one loop per plant kernel,
not one per controller, reference and integrator.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import replace

import numpy as np

from ...core.kernel import kernel
from ...engine.frame import F_R, F_RD, F_RDD, F_V, F_Y
from ...engine.references import one_of, smoothed_ref, smoothed_start_chirp_ref
from ...engine.system import SystemController, SystemReference
from . import system as S
from .ctc import ctc_step
from .pid_ff import pid_ff_step
from .rfpt import ctc_rfpt_step
from .smc import smc_step
from .system import ctc_frame, ctc_rfpt_frame, pid_ff_frame, smc_frame

K_CTC, K_PID_FF, K_SMC, K_CTC_RFPT = 0.0, 1.0, 2.0, 3.0


@kernel
def any_frame(s, p, frame, u):
    """The step of the controller whose code is ``p[-1]`` (:data:`CODES`), with ``s`` and
    ``p`` as that controller's own (it reads only its leading parameters), behind the general
    engine's controller signature."""
    code = p[p.shape[0] - 1]
    y, v, r, rd, rdd = frame[F_Y, 0], frame[F_V, 0], frame[F_R, 0], frame[F_RD, 0], frame[F_RDD, 0]
    if code == K_CTC:
        u[0] = ctc_step(s, p, y, v, r, rd, rdd)
    elif code == K_PID_FF:
        u[0] = pid_ff_step(s, p, y, v, r, rd, rdd)
    elif code == K_SMC:
        u[0] = smc_step(s, p, y, v, r, rd, rdd)
    else:
        u[0] = ctc_rfpt_step(s, p, y, v, r, rd, rdd)


#: the controller kernels :func:`any_frame` runs, by their code
CODES = {id(ctc_frame): K_CTC, id(pid_ff_frame): K_PID_FF, id(smc_frame): K_SMC, id(ctc_rfpt_frame): K_CTC_RFPT}


def shared(ctrl: SystemController) -> SystemController:
    """``ctrl`` run by :func:`any_frame`: its parameters with the kernel's code appended."""
    if ctrl.step is any_frame:
        return ctrl
    code = CODES.get(id(ctrl.step))
    if code is None:
        raise ValueError(f"controller {ctrl.name!r}: its step is not one of the birotor's controllers")
    return replace(ctrl, step=any_frame, params=np.append(np.asarray(ctrl.params, dtype=float), code))


def shared_records(records):
    """``(plant, ctrl, ref, run, sensors, dist)`` with ``ctrl`` replaced by :func:`shared`."""
    plant, ctrl, *rest = records
    return (plant, shared(ctrl), *rest)


def one_loop_forms(ctrl: SystemController, ref: SystemReference) -> tuple[SystemController, SystemReference]:
    """The forms of a controller and a reference of the birotor's records that share one
    compiled loop: :func:`shared`, and the reference behind
    :func:`looplab.engine.references.one_of` with the other of the two the records use (the
    smoothed steps and the Fig. 11 chirp)."""
    other = smoothed_start_chirp_ref if ref.kernel is smoothed_ref else smoothed_ref
    return shared(ctrl), one_of(ref, other)


def is_together() -> bool:
    """Whether this process is inside :func:`together`."""
    return S.FORMS is one_loop_forms


@contextmanager
def together() -> Iterator[None]:
    """Within it, the birotor's records (``system.general_engine_records``) are the forms that
    share one compiled loop (:func:`one_loop_forms`). The same numbers. Not thread-safe: it
    sets this process's mode."""
    before, S.FORMS = S.FORMS, one_loop_forms
    try:
        yield
    finally:
        S.FORMS = before
