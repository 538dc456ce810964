"""The linear plant of :func:`looplab.plants.lti.from_lti` as engine kernels: ``dx = A x + B uc
+ G w``, ``y = C x + D uc`` on one packed parameter vector (:func:`pack_lti`), and the
matrices read back from a built plant (:func:`lti_matrices`).

In the engine, below the controllers and the tuning rules that read a linear plant's
matrices (the adaptive PID's ``C B``); :mod:`looplab.plants.lti` builds such plants from
python-control systems and re-exports these.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..core.arrays import F64
from ..core.kernel import kernel
from ..core.layout import layout, pack
from .system import SystemPlant

# packed: the head [nx, nc, nw, ny], then A (nx*nx), B (nx*nc), G (nx*nw), C (ny*nx), D (ny*nc)
H = layout("LTIMIMOHead", "nx nc nw ny")
N_HEAD = len(H)


@kernel
def lti_mimo_deriv(x: F64, uc: F64, w: F64, p: F64, dx: F64) -> None:
    """``dx = A x + B uc + G w`` (for a discrete plant: the next state)."""
    nx = int(p[H.nx])
    nc = int(p[H.nc])
    nw = int(p[H.nw])
    ia = N_HEAD
    ib = ia + nx * nx
    ig = ib + nx * nc
    for i in range(nx):
        acc = 0.0
        for j in range(nx):
            acc += p[ia + i * nx + j] * x[j]
        for j in range(nc):
            acc += p[ib + i * nc + j] * uc[j]
        for j in range(nw):
            acc += p[ig + i * nw + j] * w[j]
        dx[i] = acc


@kernel
def lti_mimo_output(x: F64, uc: F64, p: F64, y: F64) -> None:
    """``y = C x + D uc``."""
    nx = int(p[H.nx])
    nc = int(p[H.nc])
    nw = int(p[H.nw])
    ny = int(p[H.ny])
    ic = N_HEAD + nx * nx + nx * nc + nx * nw
    idd = ic + ny * nx
    for i in range(ny):
        acc = 0.0
        for j in range(nx):
            acc += p[ic + i * nx + j] * x[j]
        for j in range(nc):
            acc += p[idd + i * nc + j] * uc[j]
        y[i] = acc


def pack_lti(A: ArrayLike, B: ArrayLike, G: ArrayLike | None, C: ArrayLike, D: ArrayLike) -> np.ndarray:
    A, B, C, D = (np.atleast_2d(np.asarray(m, dtype=float)) for m in (A, B, C, D))
    nx = A.shape[0]
    G = np.zeros((nx, 0)) if G is None else np.asarray(G, dtype=float).reshape(nx, -1)
    nc, ny = B.shape[1], C.shape[0]
    # the layout is read back by the shapes of the head alone: a matrix of another shape would be
    # read misaligned, silently
    for name, m, shape in (("A", A, (nx, nx)), ("B", B, (nx, nc)), ("C", C, (ny, nx)), ("D", D, (ny, nc))):
        if m.shape != shape:
            raise ValueError(f"{name}: shape {m.shape}, expected {shape} (A {A.shape}, B {B.shape}, C {C.shape})")
    head = pack(H, nx=nx, nc=nc, nw=G.shape[1], ny=ny)
    return np.concatenate([head, A.ravel(), B.ravel(), G.ravel(), C.ravel(), D.ravel()])


def lti_matrices(plant: SystemPlant) -> tuple[np.ndarray, ...]:
    """(A, B, G, C, D) of a plant built by :func:`from_lti` (inputs = its channels)."""
    p = plant.params
    nx, nc, nw, ny = (int(v) for v in p[:N_HEAD])
    o = N_HEAD
    out = []
    for r, c in ((nx, nx), (nx, nc), (nx, nw), (ny, nx), (ny, nc)):
        out.append(p[o : o + r * c].reshape(r, c))
        o += r * c
    return tuple(out)
