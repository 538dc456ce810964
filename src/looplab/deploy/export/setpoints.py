"""A reference kernel for set points handed in from outside each period: a generic board
program's ``step(y, r)`` writes them into the reference's state, and the controller frame
(:func:`looplab.engine.frame.controller_frame`) reads them through this kernel, as it
reads any of :mod:`looplab.engine.references`.

Why a kernel of its own: the registered scenarios' references are tables of a whole run
(steps, sines, recordings), while a board receives its set point while it runs (a serial
line, a knob, a supervisor); the flagship's board smooths its set point
(:func:`looplab.engine.references.smoothed_setpoint_ref`), a generic controller is handed
what its loop should track, derivatives included, and holds it.
"""

from __future__ import annotations

from ...core.kernel import kernel
from ...engine.frame import F_R, F_RD, F_RDD


@kernel
def held_setpoint_ref(s, p, t, active, fr):
    """Each channel's reference and its two derivatives as the caller wrote them: channel
    ``i`` at ``s[i]``, ``s[ny + i]``, ``s[2 ny + i]`` (``p = [ny]``), held until written again."""
    ny = int(p[0])
    for i in range(ny):
        fr[F_R, i] = s[i]
        fr[F_RD, i] = s[ny + i]
        fr[F_RDD, i] = s[2 * ny + i]
