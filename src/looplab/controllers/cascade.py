"""Two controllers at two periods in one loop: an outer controller whose commands are the
set points of an inner one (a position loop around a velocity loop, a level loop around
a flow loop).

The engine calls the composite at the inner period. Every ``N``-th call (``N`` = outer
period / inner period, a whole number) the outer controller runs on the frame as the
engine filled it and writes its commands; the inner controller then runs on a copy of
the frame in which the reference of each fed output is the outer command (its two
derivatives 0), and writes the plant's commands. Both controllers are ordinary
registered kernels; the composite binds them (:func:`looplab.core.kernel.bound`), so it
runs compiled and cached like any controller.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..core.kernel import bound, kernel
from ..core.layout import layout, pack
from ..engine.frame import F_R, F_RD, F_RDD, N_FRAME
from ..engine.system import SystemController

#: the packed parameters' head: the period ratio, the outer state and parameter sizes, the
#: inner state and parameter sizes, the outer commands, the plant's outputs
H = layout("CascadeHead", "n nso npo nsi npi nuo ny")
N_HEAD = len(H)


@kernel
def cascade_step(outer, inner, s, p, frame, u):
    """One inner period (layout: ``p = [head, feed map, outer params, inner params]``,
    ``s = [call count, outer state, inner state, outer commands, inner frame]``)."""
    n = int(p[H.n])
    nso = int(p[H.nso])
    npo = int(p[H.npo])
    nsi = int(p[H.nsi])
    npi = int(p[H.npi])
    nuo = int(p[H.nuo])
    ny = int(p[H.ny])
    fm = N_HEAD
    po = p[fm + nuo : fm + nuo + npo]
    pi = p[fm + nuo + npo : fm + nuo + npo + npi]
    so = s[1 : 1 + nso]
    si = s[1 + nso : 1 + nso + nsi]
    uo = s[1 + nso + nsi : 1 + nso + nsi + nuo]
    fi = s[1 + nso + nsi + nuo : 1 + nso + nsi + nuo + N_FRAME * ny].reshape((N_FRAME, ny))
    if int(s[0]) % n == 0:
        outer(so, po, frame, uo)
    s[0] += 1.0
    for r in range(N_FRAME):
        for i in range(ny):
            fi[r, i] = frame[r, i]
    for j in range(nuo):
        o = int(p[fm + j])
        fi[F_R, o] = uo[j]
        fi[F_RD, o] = 0.0
        fi[F_RDD, o] = 0.0
    inner(si, pi, fi, u)


def cascade(
    outer: SystemController, inner: SystemController, feeds: Sequence[int], ny: int, name: str = "cascade"
) -> SystemController:
    """The composite of ``outer`` (period ``outer.Ts``) around ``inner`` (``inner.Ts``).

    ``feeds[j]`` is the output whose reference the outer command ``j`` sets for the inner
    controller; ``ny`` the plant's number of outputs. The composite runs at ``inner.Ts``."""
    q = outer.Ts / inner.Ts
    if abs(q - round(q)) > 1e-9 * q or round(q) < 1:
        raise ValueError(f"cascade: the outer period {outer.Ts!r} is not a whole multiple of the inner {inner.Ts!r}")
    feeds = [int(f) for f in feeds]
    for f in feeds:
        if not 0 <= f < ny:
            raise ValueError(f"cascade: feeds={feeds!r}: output index {f} is not one of 0..{ny - 1}")
    head = pack(
        H,
        n=round(q),
        nso=len(outer.state0),
        npo=len(outer.params),
        nsi=len(inner.state0),
        npi=len(inner.params),
        nuo=len(feeds),
        ny=ny,
    )
    p = np.concatenate([head, feeds, outer.params, inner.params])
    s = np.concatenate([[0.0], outer.state0, inner.state0, np.zeros(len(feeds)), np.zeros(N_FRAME * ny)])
    step = bound(cascade_step, "python", outer=outer.step, inner=inner.step)
    info = {
        "outer": {"name": outer.name, "Ts": outer.Ts, **outer.info},
        "inner": {"name": inner.name, "Ts": inner.Ts, **inner.info},
        "feeds": feeds,
    }
    if not math.isfinite(float(np.sum(p))):
        raise ValueError("cascade: parameters must be finite")
    return SystemController(step, p, s, inner.Ts, name=name, info=info)
