"""The birotor's further controllers behind the general controller signature ``ctrl(s, p,
frame, u)`` (:mod:`looplab.engine.frame`), as :func:`looplab.plants.birotor.system.ctc_frame`
puts the CTC there: so a board program runs the sliding mode (Eq. 13) and the CTC with the
RFPT block through the same controller frame as the CTC and the PID-FF.

Kernels, so the exporter copies their source into the program (:mod:`.kernels`); kernels
call kernels by their global names, hence the imports by name."""

from __future__ import annotations

from ...plants.birotor.rfpt import ctc_rfpt_step
from ...plants.birotor.smc import smc_step
from ...core.kernel import kernel
from ...engine.frame import F_R, F_RD, F_RDD, F_V, F_Y


@kernel
def smc_frame(s, p, frame, u):
    """The sliding-mode controller (Eq. 13) behind the general controller signature."""
    u[0] = smc_step(s, p, frame[F_Y, 0], frame[F_V, 0], frame[F_R, 0], frame[F_RD, 0], frame[F_RDD, 0])


@kernel
def ctc_rfpt_frame(s, p, frame, u):
    """The CTC with the RFPT block behind the general controller signature."""
    u[0] = ctc_rfpt_step(s, p, frame[F_Y, 0], frame[F_V, 0], frame[F_R, 0], frame[F_RD, 0], frame[F_RDD, 0])
