"""A general continuous linear time-invariant plant, as engine kernels and as matrices.

The plant is

    dx/dt = A x + b u + G w,      y = c' x,

with one command ``u`` (zero-order held by the engine), ``nw`` disturbance channels ``w``
(the engine's disturbance vector) and one measured output ``y``. The output has no
direct feedthrough from ``u``: the engine samples ``output(x, p)`` before it computes the
command of the period, so a feedthrough would be an algebraic loop.

The kernels :func:`lti_deriv` and :func:`lti_output` read one packed parameter vector
(:func:`pack`), so any LTI plant (a book chapter's transfer functions assembled into one
state space) runs on every backend without a model-specific kernel.

The exact sampled-data description is here as well, because the controllers that are
designed on it (LQG) sit below the analysis layer: :func:`discretize` (ZOH input and
Van Loan's integral of the continuous white noise), :func:`period_quadratic` (the
period-averaged quadratic form of the continuous output, the weights of a sampled-data
LQ problem) and :func:`zoh_noise_covariance` (the noise covariance of a *simulated*
loop whose white noise is a held sample per inner step, to quantify that approximation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike

from ..core.arrays import F64
from ..core.kernel import kernel
from ..core.layout import layout
from ..core.layout import pack as pack_layout

# packed: the head [nx, nw], then A (row-major), b, G (row-major), c
P = layout("LTIHead", "nx nw")
P_HEAD = len(P)


@kernel
def lti_deriv(x: F64, u: float, du: float, w: F64, p: F64, dx: F64) -> None:
    """dx = A x + b u + G w, read from the packed vector ``p``; ``du`` is unused."""
    n = int(p[P.nx])
    nw = int(p[P.nw])
    ia = P_HEAD
    ib = ia + n * n
    ig = ib + n
    mw = min(nw, w.shape[0])
    for i in range(n):
        acc = p[ib + i] * u
        for j in range(n):
            acc += p[ia + i * n + j] * x[j]
        for k in range(mw):
            acc += p[ig + i * nw + k] * w[k]
        dx[i] = acc


@kernel
def lti_output(x: F64, p: F64) -> float:
    """y = c' x."""
    n = int(p[P.nx])
    nw = int(p[P.nw])
    ic = P_HEAD + n * n + n + n * nw
    acc = 0.0
    for i in range(n):
        acc += p[ic + i] * x[i]
    return acc


@dataclass(frozen=True)
class LTIPlant:
    """Matrices of ``dx/dt = A x + b u + G w``, ``y = c' x`` (units are the model's).

    Attributes
    ----------
    A : ndarray (n, n)
    b : ndarray (n,)
        Command input.
    G : ndarray (n, nw)
        Disturbance channels (white noise of unit intensity in a stochastic model).
    c : ndarray (n,)
        Measured output.
    state_names : tuple of str
    """

    A: np.ndarray
    b: np.ndarray
    G: np.ndarray
    c: np.ndarray
    state_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        A = np.atleast_2d(np.asarray(self.A, dtype=float))
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValueError(f"A: must be square, got shape {A.shape}")
        b = np.asarray(self.b, dtype=float).reshape(-1)
        c = np.asarray(self.c, dtype=float).reshape(-1)
        G = np.asarray(self.G, dtype=float).reshape(n, -1) if np.size(self.G) else np.zeros((n, 0))
        v: np.ndarray  # a 1-D array here, any of the four below
        for name, v, want in (("b", b, n), ("c", c, n)):
            if v.shape[0] != want:
                raise ValueError(f"{name}: need {want} entries (the state size), got {v.shape[0]}")
        for name, v in (("A", A), ("b", b), ("G", G), ("c", c)):
            if not np.all(np.isfinite(v)):
                raise ValueError(f"{name}: entries must be finite")
        if self.state_names and len(self.state_names) != n:
            raise ValueError(f"state_names: need {n} names, got {len(self.state_names)}")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "G", G)
        object.__setattr__(self, "c", c)

    @property
    def nx(self) -> int:
        n: int = self.A.shape[0]
        return n

    @property
    def nw(self) -> int:
        n: int = self.G.shape[1]
        return n

    def pack(self) -> np.ndarray:
        """The parameter vector read by :func:`lti_deriv` and :func:`lti_output`."""
        return pack(self.A, self.b, self.G, self.c)


def pack(A: ArrayLike, b: ArrayLike, G: ArrayLike, c: ArrayLike) -> np.ndarray:
    """Pack ``A, b, G, c`` into the kernels' parameter vector."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    G = np.asarray(G, dtype=float).reshape(n, -1)
    return np.concatenate(
        (
            pack_layout(P, nx=n, nw=G.shape[1]),
            A.ravel(),
            np.asarray(b, float).ravel(),
            G.ravel(),
            np.asarray(c, float).ravel(),
        )
    )


def discretize(A: ArrayLike, b: ArrayLike, G: ArrayLike, h: float) -> tuple[F64, F64, F64]:
    """Exact sampled-data model over a period ``h`` with a zero-order-held input.

    Returns ``F = e^{Ah}``, ``g = int_0^h e^{As} b ds`` and
    ``W = int_0^h e^{As} G G' e^{A's} ds``, the covariance of the state increment driven
    by unit-intensity white noise on the channels ``G`` (Van Loan 1978: both integrals are
    blocks of one matrix exponential each).
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    b = np.asarray(b, dtype=float).reshape(n, 1)
    G = np.asarray(G, dtype=float).reshape(n, -1)
    if not h > 0:
        raise ValueError(f"h={h!r}: the sampling period must be > 0")
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n:] = b
    E = sla.expm(M * h)
    F, g = E[:n, :n], E[:n, n]
    V = np.zeros((2 * n, 2 * n))
    V[:n, :n] = -A
    V[:n, n:] = G @ G.T
    V[n:, n:] = A.T
    E2 = sla.expm(V * h)
    W = E2[n:, n:].T @ E2[:n, n:]
    return F, g, 0.5 * (W + W.T)


def period_quadratic(A: ArrayLike, b: ArrayLike, G: ArrayLike, M: ArrayLike, h: float) -> tuple[F64, float]:
    """Period averages of a quadratic form ``x(t)' M x(t)`` of the continuous state.

    With ``x(ih + t) = F(t) x_i + g(t) u_i + w(t)`` (ZOH input), returns ``Q`` of size
    (n+1, n+1) and the scalar ``qw`` such that

        (1/h) E int_0^h x' M x dt = E [x_i; u_i]' Q [x_i; u_i] + qw,

    i.e. ``Q = (1/h) int_0^h [F g]' M [F g] dt`` (blocks ``Q1, q12, q2`` of a sampled-data
    LQ problem) and ``qw = (1/h) tr(M int_0^h W(t) dt)``, the intersample noise term.
    Both by Van Loan's block exponentials.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    b = np.asarray(b, dtype=float).reshape(n, 1)
    G = np.asarray(G, dtype=float).reshape(n, -1)
    M = np.asarray(M, dtype=float).reshape(n, n)
    m = n + 1
    Ab = np.zeros((m, m))
    Ab[:n, :n] = A
    Ab[:n, n:] = b
    Mb = np.zeros((m, m))
    Mb[:n, :n] = M
    # int_0^h e^{Ab' t} Mb e^{Ab t} dt = E22' E12 of expm([[-Ab', Mb], [0, Ab]] h)
    V = np.zeros((2 * m, 2 * m))
    V[:m, :m] = -Ab.T
    V[:m, m:] = Mb
    V[m:, m:] = Ab
    E = sla.expm(V * h)
    Q = E[m:, m:].T @ E[:m, m:] / h
    # int_0^h W(t) dt with W(t) = int_0^t e^{As} GG' e^{A's} ds: the third block of the
    # three-level Van Loan exponential [[-A, I, 0], [0, -A, GG'], [0, 0, A']].
    T = np.zeros((3 * n, 3 * n))
    T[:n, :n] = -A
    T[:n, n : 2 * n] = np.eye(n)
    T[n : 2 * n, n : 2 * n] = -A
    T[n : 2 * n, 2 * n :] = G @ G.T
    T[2 * n :, 2 * n :] = A.T
    E3 = sla.expm(T * h)
    # Van Loan (1978), Theorem 1: the (1, 3) block premultiplied by e^{Ah} is the integral
    F = E3[2 * n :, 2 * n :].T
    IW = F @ E3[:n, 2 * n :]
    IW = 0.5 * (IW + IW.T)
    qw = float(np.trace(M @ IW)) / h
    return 0.5 * (Q + Q.T), qw


def zoh_noise_covariance(A: ArrayLike, G: ArrayLike, h: float, nsub: int) -> F64:
    """State-increment covariance over ``h`` when unit white noise is approximated, as in
    a simulation, by independent samples of variance ``1/dt`` held over each of the
    ``nsub`` inner steps ``dt = h/nsub``.

    Compare with ``discretize(...)[2]`` to quantify the bias of that approximation.
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    G = np.asarray(G, dtype=float).reshape(n, -1)
    if not (isinstance(nsub, (int, np.integer)) and nsub >= 1):
        raise ValueError(f"nsub={nsub!r}: must be a whole number >= 1")
    dt = h / nsub
    # [e^{A dt}, Gamma] with Gamma = int_0^dt e^{As} ds G: one held sample per channel
    M = np.zeros((n + G.shape[1], n + G.shape[1]))
    M[:n, :n] = A
    M[:n, n:] = G
    E = sla.expm(M * dt)
    Fd, Gam = E[:n, :n], E[:n, n:]
    Wd = Gam @ Gam.T / dt
    W = np.zeros((n, n))
    for _ in range(nsub):
        W = Fd @ W @ Fd.T + Wd
    return 0.5 * (W + W.T)
