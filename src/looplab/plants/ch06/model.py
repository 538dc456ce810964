"""The plant, disturbance, noise and analog filters of the book's chapter 6
(Blachuta & Grygiel, "Sampled-data PID control and anti-aliasing filters").

Continuous blocks (Fig. 2 of the chapter, Eqs. 54-58), time in s:

* control path ``K_c(s) = 1/(1 + T_c s)^2`` with ``T_c = 0.5``;
* disturbance ``d = K_d(s) xi_d``, ``K_d = k_d/(1 + T_d s)^2``, ``T_d = 2``, ``k_d`` such
  that ``var d(t) = 1`` (``k_d = sqrt(8)``);
* noise ``n = K_n(s) xi_n``: wide band ``K_n^1 = k/(T_n^2 s^2 + 2 zeta T_n s + 1)`` with
  ``T_n = 0.05, zeta = 1``; narrow band ``K_n^2`` the same with ``zeta = 0.05``; mixed
  ``K_n^3 = k_3 (K_n^1 + K_n^2)``; each scaled so that ``var n(t) = sigma_n^2``;
* analog filter ``K_f`` in front of the sampler: none, Butterworth ``1/B_n(s/omega_o)``
  at ``omega_o = pi/h`` (Eqs. 7-8, order 1 or 2), or the continuous Kalman filter of the
  disturbance model with the noise replaced by white noise of intensity
  ``eta^2 = K_n(0)^2`` (Eqs. 9-14).

xi_d and xi_n are independent unit-intensity white noises. The state-space definitions
of the chapter (after Eq. 4) are lost in the text; they are rebuilt here as

    x = [x_c; x_d; x_n; x_f],  y = y_c + d  (plant output),  y_2 = y + n  (sensor),
    z = K_f y_2  (what the sampler sees; z = y_2 without a filter),

which reproduces Table 2 (``shared/notes/book-ch04-06.md``, chapter 6).

Ambiguous readings are explicit options: the Butterworth order (2 reproduces Table 2)
and what ``K_n^1 + K_n^2`` adds in the mixed noise (``"equal-variance"``: each term
already scaled to ``sigma_n``; ``"unit-gain"``: each with k = 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
import scipy.signal as ssig

from ...core.params import param, validate
from ...engine.lti import LTIPlant

NOISE_TYPES = ("wide", "narrow", "mixed")
FILTERS = ("none", "butterworth", "kalman")
MIXED_READINGS = ("equal-variance", "unit-gain")


@dataclass(frozen=True)
class Ch06Params:
    """Parameters of the chapter's example (defaults: Eqs. 54-58 and Table 2).

    Attributes
    ----------
    Tc : float
        Control-path time constant, s (double pole).
    Td : float
        Disturbance time constant, s (double pole).
    var_d : float
        Variance of the disturbance d(t) (output units squared).
    Tn : float
        Noise-filter time constant, s.
    zeta_wide, zeta_narrow : float
        Damping of the wide- and narrow-band noise filters.
    sigma_n : float
        Standard deviation of the continuous noise n(t), output units (>= 0).
    noise : str
        ``"wide"``, ``"narrow"`` or ``"mixed"``.
    butterworth_order : int
        1 or 2.
    mixed : str
        Reading of Eq. 58, see the module docstring.
    """

    Tc: float = param(0.5, "s", gt=0, doc="control-path time constant (double pole)")
    Td: float = param(2.0, "s", gt=0, doc="disturbance time constant (double pole)")
    var_d: float = param(1.0, "1", gt=0, doc="variance of the disturbance d(t)")
    Tn: float = param(0.05, "s", gt=0, doc="noise-filter time constant")
    zeta_wide: float = param(1.0, "1", gt=0, doc="damping of the wide-band noise filter")
    zeta_narrow: float = param(0.05, "1", gt=0, doc="damping of the narrow-band noise filter")
    sigma_n: float = param(1.0, "1", ge=0, doc="standard deviation of the continuous noise n(t)")
    noise: str = param("wide", choices=NOISE_TYPES, doc="noise filter")
    butterworth_order: int = param(2, choices=(1, 2), doc="order of the Butterworth anti-aliasing filter")
    mixed: str = param("equal-variance", choices=MIXED_READINGS, doc="reading of Eq. 58")

    def __post_init__(self):
        validate(self)


@dataclass(frozen=True)
class Block:
    """A strictly proper SISO block ``dx = A x + b v``, ``out = c' x``."""

    A: np.ndarray
    b: np.ndarray
    c: np.ndarray

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def dc_gain(self) -> float:
        return float(-self.c @ np.linalg.solve(self.A, self.b))

    def white_noise_variance(self) -> float:
        """Stationary output variance under unit-intensity white noise at the input."""
        P = sla.solve_continuous_lyapunov(self.A, -np.outer(self.b, self.b))
        return float(self.c @ P @ self.c)

    def scaled(self, k: float) -> Block:
        return Block(self.A, self.b, k * self.c)

    def transfer_function(self):
        import control as ct

        return ct.ss2tf(ct.ss(self.A, self.b.reshape(-1, 1), self.c.reshape(1, -1), 0.0))


def block_from_tf(num, den) -> Block:
    """Controllable-canonical realisation of a strictly proper ``num/den`` (scipy)."""
    A, B, C, D = ssig.tf2ss(num, den)
    if np.any(np.abs(D) > 0):
        raise ValueError("block_from_tf: the transfer function must be strictly proper")
    return Block(np.asarray(A, float), np.asarray(B, float).reshape(-1), np.asarray(C, float).reshape(-1))


def _sum(a: Block, b: Block) -> Block:
    """Parallel connection a + b, driven by the same input."""
    n1, n2 = a.n, b.n
    A = np.zeros((n1 + n2, n1 + n2))
    A[:n1, :n1], A[n1:, n1:] = a.A, b.A
    return Block(A, np.concatenate([a.b, b.b]), np.concatenate([a.c, b.c]))


def _normalised(blk: Block, var: float) -> Block:
    return blk.scaled(math.sqrt(var / blk.white_noise_variance()))


def control_path(p: Ch06Params) -> Block:
    """``K_c = 1/(1 + T_c s)^2`` (Eq. 54)."""
    return block_from_tf([1.0], np.polymul([p.Tc, 1.0], [p.Tc, 1.0]))


def disturbance_model(p: Ch06Params) -> Block:
    """``K_d = k_d/(1 + T_d s)^2`` with ``var d = var_d`` (Eq. 55)."""
    return _normalised(block_from_tf([1.0], np.polymul([p.Td, 1.0], [p.Td, 1.0])), p.var_d)


def _second_order(Tn, zeta) -> Block:
    return block_from_tf([1.0], [Tn * Tn, 2.0 * zeta * Tn, 1.0])


def noise_model(p: Ch06Params) -> Block:
    """``K_n`` of the chosen type scaled to ``var n = sigma_n^2`` (Eqs. 56-58).

    ``sigma_n = 0`` keeps the states with a zero output gain (a noiseless sensor).
    """
    wide, narrow = _second_order(p.Tn, p.zeta_wide), _second_order(p.Tn, p.zeta_narrow)
    if p.noise == "wide":
        blk = wide
    elif p.noise == "narrow":
        blk = narrow
    else:
        if p.mixed == "equal-variance":
            wide, narrow = _normalised(wide, 1.0), _normalised(narrow, 1.0)
        blk = _sum(wide, narrow)
    if p.sigma_n == 0.0:
        return blk.scaled(0.0)
    return _normalised(blk, p.sigma_n**2)


def noise_intensity(p: Ch06Params) -> float:
    """``eta = |K_n(0)|`` (Eq. 12): the white-noise intensity that replaces the noise."""
    return abs(noise_model(p).dc_gain())


def butterworth(order: int, h: float) -> Block:
    """``1/B_n(s/omega_o)`` at the Nyquist frequency ``omega_o = pi/h`` (Eqs. 7-8)."""
    if not h > 0:
        raise ValueError(f"h={h!r}: the sampling period must be > 0")
    w = math.pi / h
    if order == 1:
        return block_from_tf([1.0], [1.0 / w, 1.0])
    if order == 2:
        return block_from_tf([1.0], [1.0 / w**2, math.sqrt(2.0) / w, 1.0])
    raise ValueError(f"butterworth_order={order!r}: allowed 1, 2")


def kalman_filter(p: Ch06Params) -> Block:
    """The continuous Kalman filter of the disturbance model, as an analog filter
    (Eqs. 13-14): ``dx_f = (A_d - k d_d') x_f + k y_2``, ``z = d_d' x_f``,
    ``k = P d_d/eta^2``, ``P`` the stabilising solution of the filter Riccati equation.
    """
    eta = noise_intensity(p)
    if not eta > 0:
        raise ValueError(f"sigma_n={p.sigma_n!r}: the continuous Kalman filter needs noise (sigma_n > 0)")
    d = disturbance_model(p)
    # filter ARE A P + P A' - P c c' P / eta^2 + b b' = 0 is the control ARE of (A', c)
    P = sla.solve_continuous_are(d.A.T, d.c.reshape(-1, 1), np.outer(d.b, d.b), np.array([[eta**2]]))
    k = P @ d.c / eta**2
    return Block(d.A - np.outer(k, d.c), k, d.c.copy())


def analog_filter(p: Ch06Params, kind: str, h: float) -> Block | None:
    if kind not in FILTERS:
        raise ValueError(f"filter={kind!r}: allowed {', '.join(FILTERS)}")
    if kind == "none":
        return None
    if kind == "butterworth":
        return butterworth(p.butterworth_order, h)
    return kalman_filter(p)


@dataclass(frozen=True)
class Ch06System:
    """The whole continuous loop-open system ``dx = A x + b u + C [xi_d; xi_n]``.

    Attributes
    ----------
    A, b, C : ndarray
        State matrix, command input, the two unit white-noise channels.
    d_y : ndarray
        Plant output ``y = d_y' x`` (the controlled variable).
    d : ndarray
        Sampled signal ``z = d' x`` (filter output, or ``y_2`` without a filter).
    parts : dict
        ``{"c": slice, "d": slice, "n": slice, "f": slice}`` of the state.
    params, filter, h : the choices it was built from.
    """

    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    d_y: np.ndarray
    d: np.ndarray
    parts: dict
    params: Ch06Params
    filter: str
    h: float
    state_names: tuple = field(default=())

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def plant_indices(self) -> np.ndarray:
        """State indices of control path and disturbance (the LQG control law's ``x_p``)."""
        return np.r_[np.arange(self.n)[self.parts["c"]], np.arange(self.n)[self.parts["d"]]]

    def lti(self) -> LTIPlant:
        """The engine's view: command ``u``, noise channels ``[xi_d, xi_n]``, output ``z``."""
        return LTIPlant(self.A, self.b, self.C, self.d, self.state_names)


def build_system(p: Ch06Params, filter: str = "none", h: float = 0.2) -> Ch06System:
    """Assemble control path, disturbance, noise and analog filter into one state space."""
    kc, kd, kn = control_path(p), disturbance_model(p), noise_model(p)
    kf = analog_filter(p, filter, h)
    blocks = [("c", kc), ("d", kd), ("n", kn)] + ([("f", kf)] if kf is not None else [])
    n = sum(b.n for _, b in blocks)
    parts, i = {}, 0
    for name, blk in blocks:
        parts[name] = slice(i, i + blk.n)
        i += blk.n
    if kf is None:
        parts["f"] = slice(n, n)
    A = np.zeros((n, n))
    b = np.zeros(n)
    C = np.zeros((n, 2))
    for name, blk in blocks:
        A[parts[name], parts[name]] = blk.A
    sc, sd, sn, sf = parts["c"], parts["d"], parts["n"], parts["f"]
    b[sc] = kc.b
    C[sd, 0] = kd.b
    C[sn, 1] = kn.b
    d_y = np.zeros(n)
    d_y[sc] = kc.c
    d_y[sd] = kd.c
    y2 = d_y.copy()
    y2[sn] = kn.c
    if kf is None:
        d = y2
    else:
        A[sf, :] += np.outer(kf.b, y2)  # the filter is driven by the sensor signal y_2
        d = np.zeros(n)
        d[sf] = kf.c
    names = tuple(f"{name}{j}" for name, blk in blocks for j in range(blk.n))
    return Ch06System(A, b, C, d_y, d, parts, p, filter, float(h), names)
