"""Multi-loop (decentralised) PI/PID tuning of a square plant with dead times, and its
frequency-domain evaluation with the dead times exact (``e^{-j w theta}``, no Pade).

* :class:`DelayMatrix`: an m x m matrix of :class:`~looplab.tuning.pid_rules.SisoPlant`
  elements; ``freq(w)`` is the exact response, shape ``(len(w), m, m)``.
* :func:`zn_per_loop`: Ziegler-Nichols PI on each diagonal element, Luyben's form
  ``K_ZN = Ku/2.2``, ``tau_ZN = Pu/1.2`` (Luyben 1986, Eq. 1).
* :func:`blt`: the biggest-log-modulus detuning (Luyben 1986): ``Kc = K_ZN/F``,
  ``tau_I = F tau_ZN``, with ``F`` such that the biggest log modulus
  ``L_cm = max_w 20 log10 |W/(1 + W)|``, ``W = -1 + det(I + G K)``, equals ``2N`` dB
  (N = m loops).
* :func:`simc_per_loop`: SIMC PI (Skogestad 2003) on each diagonal element's FOPDT model.
* :func:`evaluate`: max singular values of ``S_I = (I + K P)^-1`` and
  ``T_I = (I + K P)^-1 K P`` (the input sensitivities of Saeki and Kishi's chapter) and of
  the output ones, the biggest log modulus, closed-loop stability (Nyquist on
  ``det(I + L)``, exact delays).

Gains follow the plant's signs (a negative-gain loop gets negative ``kc``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .pid_rules import FOPDT, SisoPlant, fopdt_of, simc, ultimate

#: Luyben's ZN PI constants (1986, Eq. 1): Kc = Ku/2.2, tau_I = Pu/1.2
LUYBEN_ZN = (2.2, 1.2)


@dataclass(frozen=True)
class DelayMatrix:
    """``G[i][j]`` (output i, input j): each a :class:`SisoPlant` (rational part + dead time)."""

    # any rows of SisoPlants on input; __post_init__ stores them as a tuple of tuples
    elements: Sequence[Sequence[SisoPlant]]
    outputs: tuple = ()
    inputs: tuple = ()
    name: str = "plant"

    def __post_init__(self):
        el = tuple(tuple(row) for row in self.elements)
        m = len(el)
        if m == 0 or any(len(r) != m for r in el):
            raise ValueError(f"elements: need a square m x m matrix, got rows of {[len(r) for r in el]}")
        for row in el:
            for g in row:
                if not isinstance(g, SisoPlant):
                    raise ValueError(f"elements: each entry must be a SisoPlant, got {type(g).__name__}")
        object.__setattr__(self, "elements", el)

    @property
    def m(self) -> int:
        return len(self.elements)

    def freq(self, w) -> np.ndarray:
        w = np.atleast_1d(np.asarray(w, dtype=float))
        out = np.empty((w.size, self.m, self.m), dtype=complex)
        for i, row in enumerate(self.elements):
            for j, g in enumerate(row):
                out[:, i, j] = g.freq(w)
        return out

    def dc(self) -> np.ndarray:
        return np.array([[g.gain for g in row] for row in self.elements])

    def scaled(self, extra_den: tuple) -> DelayMatrix:
        """Every element times ``1/extra_den(s)`` (e.g. a lowpass in series with the plant)."""
        el = [[SisoPlant(g.num, tuple(np.polymul(g.den, extra_den)), g.delay) for g in row] for row in self.elements]
        return DelayMatrix(el, self.outputs, self.inputs, self.name)


def wood_berry_matrix(params=None) -> DelayMatrix:
    """The Wood-Berry column (a :class:`~looplab.plants.wood_berry.WoodBerryParams`;
    default: Wood and Berry 1973) as a :class:`DelayMatrix` (time in minutes)."""
    from ..plants.wood_berry.model import WoodBerryParams

    p = params or WoodBerryParams()
    el = [
        [
            SisoPlant((getattr(p, f"k{i}{j}"),), (getattr(p, f"T{i}{j}"), 1.0), getattr(p, f"theta{i}{j}"))
            for j in (1, 2)
        ]
        for i in (1, 2)
    ]
    return DelayMatrix(el, ("xD", "xB"), ("R", "S"), name="wood-berry")


def rga(G0) -> np.ndarray:
    """Steady-state relative gain array ``G0 .* inv(G0)^T`` (Bristol 1966).

    Computed here (one line) because :mod:`looplab.analysis.interaction` may not exist in
    every checkout; it agrees with it where it does."""
    G0 = np.asarray(G0, dtype=float)
    return G0 * np.linalg.inv(G0).T


@dataclass(frozen=True)
class MultiLoopGains:
    """Diagonal PID ``K_i(s) = kp_i + ki_i/s + kd_i s`` (times ``1/(tf s + 1)`` when ``tf`` > 0).

    Attributes
    ----------
    kp, ki, kd : tuple of float
        Per loop (input units per output unit; per time unit; times time unit).
    tf : float
        Time constant of a lowpass in series with every loop (Saeki and Kishi's Eq. 55), 0: none.
    method : str
        Where the gains came from.
    info : dict
        Method-specific numbers (the BLT factor, the ultimate points, ...).
    """

    kp: tuple
    ki: tuple
    kd: tuple = ()
    tf: float = 0.0
    method: str = ""
    info: dict = field(default_factory=dict)

    def __post_init__(self):
        kp = tuple(float(v) for v in self.kp)
        ki = tuple(float(v) for v in self.ki)
        kd = tuple(float(v) for v in self.kd) if self.kd else (0.0,) * len(kp)
        if not (len(kp) == len(ki) == len(kd)) or not all(map(math.isfinite, kp + ki + kd)):
            raise ValueError(f"gains: kp, ki, kd need one finite value per loop (got {kp}, {ki}, {kd})")
        object.__setattr__(self, "kp", kp)
        object.__setattr__(self, "ki", ki)
        object.__setattr__(self, "kd", kd)

    @property
    def kc(self) -> tuple:
        return self.kp

    @property
    def tau_i(self) -> tuple:
        return tuple(math.inf if b == 0 else a / b for a, b in zip(self.kp, self.ki))

    def freq(self, w) -> np.ndarray:
        """``K(j w)``, shape ``(len(w), m, m)``, diagonal."""
        s = 1j * np.atleast_1d(np.asarray(w, dtype=float))
        lp = 1.0 / (self.tf * s + 1.0)
        m = len(self.kp)
        out = np.zeros((s.size, m, m), dtype=complex)
        for i in range(m):
            out[:, i, i] = (self.kp[i] + self.ki[i] / s + self.kd[i] * s) * lp
        return out


def zn_per_loop(G: DelayMatrix, constants=LUYBEN_ZN) -> MultiLoopGains:
    """Ziegler-Nichols PI on each diagonal element alone: ``Kc = Ku/a``, ``tau_I = Pu/b``
    with ``(a, b) = constants`` (default Luyben's 2.2, 1.2; the classical 1/0.45 = 2.22)."""
    a, b = constants
    kc, ti, ku, pu = [], [], [], []
    for i in range(G.m):
        Ku, Pu, _ = ultimate(G.elements[i][i])
        ku.append(Ku)
        pu.append(Pu)
        kc.append(Ku / a)
        ti.append(Pu / b)
    return MultiLoopGains(
        tuple(kc), tuple(k / t for k, t in zip(kc, ti)), method="zn", info={"Ku": ku, "Pu": pu, "constants": [a, b]}
    )


def _grid(G: DelayMatrix, n: int = 4000) -> np.ndarray:
    lo, hi = [], []
    for row in G.elements:
        for g in row:
            taus = [abs(1 / r) for r in g.poles() if abs(r) > 0] + ([g.delay] if g.delay else [])
            lo.append(max(taus))
            hi.append(min(taus))
    return np.logspace(math.log10(1e-3 / max(lo)), math.log10(1e2 / min(hi)), n)


def biggest_log_modulus(G: DelayMatrix, K: MultiLoopGains, w=None) -> tuple[float, float]:
    """``(L_cm_max in dB, w at the peak)``: ``W = -1 + det(I + G K)``, ``L_cm = 20 log10 |W/(1+W)|``."""
    w = _grid(G) if w is None else np.asarray(w, dtype=float)
    L = G.freq(w) @ K.freq(w)
    Wd = -1.0 + np.linalg.det(np.eye(G.m)[None] + L)
    lc = 20 * np.log10(np.abs(Wd / (1 + Wd)))
    k = int(np.argmax(lc))
    if 0 < k < w.size - 1:  # refine the peak on a local fine grid
        wf = np.linspace(w[k - 1], w[k + 1], 401)
        Lf = G.freq(wf) @ K.freq(wf)
        Wf = -1.0 + np.linalg.det(np.eye(G.m)[None] + Lf)
        lf = 20 * np.log10(np.abs(Wf / (1 + Wf)))
        j = int(np.argmax(lf))
        return float(lf[j]), float(wf[j])
    return float(lc[k]), float(w[k])


def blt(G: DelayMatrix, target_db: float | None = None, constants=LUYBEN_ZN) -> MultiLoopGains:
    """Luyben's BLT: the detuning factor ``F`` (>= 1) whose PI settings ``K_ZN/F``,
    ``F tau_ZN`` put the biggest log modulus at ``target_db`` (default ``2N``)."""
    from scipy.optimize import brentq

    target = 2.0 * G.m if target_db is None else float(target_db)
    if not (math.isfinite(target) and target > 0):
        raise ValueError(f"target_db={target_db!r}: must be > 0 dB")
    zn = zn_per_loop(G, constants)
    kzn, tzn = np.array(zn.kp), np.array(zn.tau_i)
    w = _grid(G)

    def gains(F):
        kc = kzn / F
        return MultiLoopGains(tuple(kc), tuple(kc / (F * tzn)), method="blt")

    def excess(F):
        if not is_stable(G, gains(F), w):
            return 1e3  # unstable: treat as far above the target
        return biggest_log_modulus(G, gains(F), w)[0] - target

    lo, hi = 1.0, 1.5
    while excess(hi) > 0:
        lo, hi = hi, hi * 1.5
        if hi > 1e3:
            raise ValueError(f"{G.name}: no detuning factor F <= 1000 reaches L_cm = {target:g} dB")
    if excess(lo) < 0:
        F = 1.0
    else:
        F = brentq(excess, lo, hi, xtol=1e-6)
    out = gains(F)
    lcm, wpk = biggest_log_modulus(G, out, w)
    return MultiLoopGains(
        out.kp,
        out.ki,
        method="blt",
        info={
            "F": F,
            "Lcm_db": lcm,
            "w_peak": wpk,
            "target_db": target,
            "zn": {"kc": zn.kp, "tau_i": zn.tau_i, **zn.info},
        },
    )


def simc_per_loop(G: DelayMatrix, tau_c=None) -> MultiLoopGains:
    """SIMC PI on each diagonal element's FOPDT model (``tau_c`` per loop, default theta)."""
    kp, ki, models = [], [], []
    for i in range(G.m):
        m: FOPDT = fopdt_of(G.elements[i][i])
        tc = None if tau_c is None else (tau_c[i] if np.ndim(tau_c) else float(tau_c))
        g = simc(m, "PI", tau_c=tc)
        kp.append(g.kp)
        ki.append(g.ki)
        models.append(g.model)
    return MultiLoopGains(tuple(kp), tuple(ki), method="simc", info={"models": models})


def is_stable(G: DelayMatrix, K: MultiLoopGains, w=None) -> bool:
    """Closed-loop stability by the generalised Nyquist criterion on ``det(I + G K)``
    (exact delays), for a stable plant. The contour goes up the imaginary axis, around
    the integrators at ``s = 0`` on a small arc to their right, and closes far right where
    ``det -> 1`` (a strictly proper plant). By conjugate symmetry the negative axis turns
    the phase as much as the positive one; on the arc ``det ~ c s^-n`` (``n`` loops with
    integral action) turns it by ``-n pi``. The loop is stable iff the net number of
    encirclements of the origin is zero."""
    # the plant first: an integrator's grid has no time constant to start from
    for row in G.elements:
        for g in row:
            if np.any(g.poles().real >= 0):
                raise ValueError(f"{G.name}: is_stable assumes a stable plant")
    w = _grid(G, 20000) if w is None else np.asarray(w, dtype=float)
    if w.size < 20000:
        w = np.logspace(math.log10(w[0]), math.log10(w[-1]), 20000)
    n_int = sum(1 for v in K.ki if v != 0)
    d = np.linalg.det(np.eye(G.m)[None] + G.freq(w) @ K.freq(w))
    ph = np.unwrap(np.angle(d))
    total = 2 * (ph[-1] - ph[0]) - n_int * np.pi
    return int(round(total / (2 * np.pi))) == 0


def evaluate(G: DelayMatrix, K: MultiLoopGains, w=None) -> dict:
    """Frequency-domain figures of the loop (exact delays): max sigma of ``S_I``,
    ``T_I`` (input side), ``S_O``, ``T_O`` (output side), the biggest log modulus,
    stability."""
    w = np.logspace(-3, 1.5, 3000) if w is None else np.asarray(w, dtype=float)
    P = G.freq(w)
    Kj = K.freq(w)
    eye = np.eye(G.m)[None]
    SI = np.linalg.inv(eye + Kj @ P)
    TI = SI @ Kj @ P
    SO = np.linalg.inv(eye + P @ Kj)
    TO = SO @ P @ Kj
    sv = {n: np.linalg.svd(M, compute_uv=False)[:, 0] for n, M in (("S_I", SI), ("T_I", TI), ("S_O", SO), ("T_O", TO))}
    out = {}
    for n, s in sv.items():
        k = int(np.argmax(s))
        out[f"max_sigma_{n}"] = float(s[k])
        out[f"w_{n}"] = float(w[k])
    lcm, wl = biggest_log_modulus(G, K)
    out.update({"Lcm_db": lcm, "w_Lcm": wl, "stable": is_stable(G, K)})
    return out


def sigma_curves(G: DelayMatrix, K: MultiLoopGains, w) -> dict:
    """``{"S_I": sigma_max(w), "T_I": ...}`` on ``w`` (for the figures)."""
    P = G.freq(w)
    Kj = K.freq(w)
    SI = np.linalg.inv(np.eye(G.m)[None] + Kj @ P)
    TI = SI @ Kj @ P
    return {
        "S_I": np.linalg.svd(SI, compute_uv=False)[:, 0],
        "T_I": np.linalg.svd(TI, compute_uv=False)[:, 0],
    }
