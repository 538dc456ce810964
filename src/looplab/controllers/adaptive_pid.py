"""Adaptive PID for asymptotic tracking of an m x m plant (Tamura and Ohmori, book chapter 9),
as a kernel of the general engine.

Eq. 5, with ``e_y = y_M - y`` (Eq. 6)::

    u = K_I0 int e_y + (K_P0 + K_P1) e_y + K_D1 e_y' + K_P2 y_M + K_D2 y_M'

``K_I0 = gamma_I H1``, ``K_P0 = gamma_I H2`` constant (Eq. 18) and, with
``s = H1 e_y + H2 e_y'``, the adaptive laws (19a-d)::

    K_P1' = G_P1 s e_y^T,  K_D1' = G_D1 s e_y'^T,  K_P2' = G_P2 s y_M^T,  K_D2' = G_D2 s y_M'^T

Case A (CB = 0, CAB > 0, Theorem 1): ``H1, H2 > 0`` diagonal. Case B (CB > 0, Corollary 1):
``H2 = 0``.

Sampled at period ``Ts`` (the engine's frame, :mod:`looplab.engine.mimo_loop`): ``y_M`` and
``y_M'`` are the reference channel and its derivative (the reference model of
:func:`looplab.engine.references.reference_model` gives both exactly); ``y'`` is the
frame's backward difference ``(y_k - y_{k-1}) / Ts``, optionally through a first-order lag
``Tf``. The integral is the backward rectangle ``I_k = I_{k-1} + Ts e_k``; the gains step by
explicit Euler after the command is formed from the current ones (causal).

The algebraic loop of Case B: with ``CB != 0`` the output rate ``y' = CA x + C d_i + CB u``
holds the command being computed, and ``u`` holds ``K_D1 e_y'``. The backward difference
over the last period is ``CA x_bar + C d_i + CB u_{k-1}`` (the held command, as the plant got
it: clipped to the limits ``u_min``, ``u_max`` the engine saturates at), so
``z = rate - CB u_{k-1}`` is the part without ``u``, and the loop is solved each period::

    (I + K_D1 CB) u_k = w_k + K_D1 (y_M' - z),   e_y' = y_M' - z - CB u_k

(``w_k`` every term but ``K_D1 e_y'``). This needs the high-frequency gain ``CB``
(``loop="solve"``; Corollary 1 assumes its sign structure, not its value: a model of it
is the controller's knowledge). ``loop="delay"`` ignores the loop: ``e_y'`` is taken from
the backward difference as in Case A, i.e. with the previous period's command.

The gains are the leading controller state, named ``K_P1[i,j]``, ... (:func:`gain_names`),
so the engine records them as named traces (``SystemController.traced``): ``result["K_D1[0,1]"]``
is that gain after each recorded period's step (the gains of the next period), with any
``decimate``, saturation or batch; :func:`gain_matrices` stacks them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..core.kernel import kernel
from ..core.layout import layout, pack
from ..core.params import param, validate
from ..engine.frame import F_R, F_RD, F_V, F_Y
from ..engine.integrators import lu_apply, lu_factor
from ..engine.lti_mimo import lti_matrices, lti_mimo_deriv
from ..engine.system import SystemController
from ..registry import ControllerModel, register_controller

#: the packed parameters' head: m, the period, the algebraic loop's treatment (an index of
#: ``LOOPS``) and the rate lag; then the m x m matrices (row major) and diagonals of :func:`_offsets`
P = layout("AdaptivePIDHead", "m Ts loop Tf")
N_HEAD = len(P)
LOOPS = ("delay", "solve")
CASES = ("A", "B")
GAINS = ("K_P1", "K_D1", "K_P2", "K_D2")


def _offsets(m: int) -> dict:
    """Offsets of the packed parameters and state (one table for kernel and packer)."""
    mm = m * m
    o = {}
    at = N_HEAD
    for name, size in (("H1", m), ("H2", m), ("KI0", mm), ("KP0", mm), ("GP1", mm), ("GD1", mm), ("GP2", mm)):
        o[name] = at
        at += size
    for name, size in (("GD2", mm), ("CB", mm), ("UMIN", m), ("UMAX", m)):
        o[name] = at
        at += size
    o["np"] = at
    at = 0
    for name, size in (  # the gains lead: the engine traces the leading entries (SystemController.traced)
        ("KP1", mm),
        ("KD1", mm),
        ("KP2", mm),
        ("KD2", mm),
        ("I", m),
        ("UP", m),
        ("Z", m),
        ("ED", m),
        ("SV", m),
        ("W", m),
        ("E", m),
        ("LU", mm),
        ("PIV", m),
        ("ON", 1),
    ):
        o["s" + name] = at
        at += size
    o["ns"] = at
    return o


@kernel
def _matvec_add(p, om, m, v, out, scale):
    """``out += scale * M v`` with ``M`` row major at ``p[om:]``."""
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += p[om + i * m + j] * v[j]
        out[i] += scale * acc


@kernel
def _gain_update(s, og, p, oG, m, sv, v, ts):
    """``K += Ts G sv v^T`` for the gain at ``s[og:]`` and its Gamma at ``p[oG:]``."""
    for i in range(m):
        gs = 0.0
        for q in range(m):
            gs += p[oG + i * m + q] * sv[q]
        for j in range(m):
            s[og + i * m + j] += ts * gs * v[j]


@kernel
def adaptive_pid_step(s, p, frame, u):
    """One period of Eq. 5 with the laws (19a-d) (layout: :func:`_offsets`)."""
    m = int(p[P.m])
    ts = p[P.Ts]
    solve = p[P.loop] == 1.0
    tf = p[P.Tf]
    mm = m * m
    oH1 = N_HEAD
    oH2 = oH1 + m
    oKI0 = oH2 + m
    oKP0 = oKI0 + mm
    oGP1 = oKP0 + mm
    oGD1 = oGP1 + mm
    oGP2 = oGD1 + mm
    oGD2 = oGP2 + mm
    oCB = oGD2 + mm
    oUMIN = oCB + mm
    oUMAX = oUMIN + m
    sKP1 = 0
    sKD1 = sKP1 + mm
    sKP2 = sKD1 + mm
    sKD2 = sKP2 + mm
    sI = sKD2 + mm
    sUP = sI + m
    sZ = sUP + m
    sED = sZ + m
    sSV = sED + m
    sW = sSV + m
    sE = sW + m
    sLU = sE + m
    sPIV = sLU + mm
    sON = sPIV + m
    z = s[sZ : sZ + m]  # the (filtered) rate without this period's command; kept for the lag
    ed = s[sED : sED + m]  # e_y'
    sv = s[sSV : sSV + m]  # H1 e_y + H2 e_y'
    w = s[sW : sW + m]  # every term of u but K_D1 e_y'
    e = s[sE : sE + m]  # e_y
    ym = frame[F_R, :m]
    ymd = frame[F_RD, :m]
    first = s[sON] == 0.0
    s[sON] = 1.0
    for i in range(m):
        zi = frame[F_V, i]
        if solve:
            for j in range(m):
                zi -= p[oCB + i * m + j] * s[sUP + j]
        if tf > 0.0 and not first:
            zi = (tf * z[i] + ts * zi) / (tf + ts)
        z[i] = zi
        ed[i] = ymd[i] - zi
        e[i] = ym[i] - frame[F_Y, i]
        s[sI + i] += ts * e[i]
    for i in range(m):
        w[i] = 0.0
    _matvec_add(p, oKI0, m, s[sI : sI + m], w, 1.0)
    _matvec_add(p, oKP0, m, e, w, 1.0)
    for i in range(m):
        acc = 0.0
        for j in range(m):
            acc += s[sKP1 + i * m + j] * e[j] + s[sKP2 + i * m + j] * ym[j] + s[sKD2 + i * m + j] * ymd[j]
        w[i] += acc
    if solve:
        # (I + K_D1 CB) u = w + K_D1 (y_M' - z), then e_y' = y_M' - z - CB u
        lu = s[sLU : sLU + mm].reshape((m, m))
        for i in range(m):
            acc = w[i]
            for j in range(m):
                acc += s[sKD1 + i * m + j] * ed[j]
                cij = 0.0
                for q in range(m):
                    cij += s[sKD1 + i * m + q] * p[oCB + q * m + j]
                lu[i, j] = cij + (1.0 if i == j else 0.0)
            u[i] = acc
        lu_factor(lu, s[sPIV : sPIV + m])
        lu_apply(lu, s[sPIV : sPIV + m], u[:m])
        for i in range(m):
            acc = 0.0
            for j in range(m):
                acc += p[oCB + i * m + j] * u[j]
            ed[i] -= acc
    else:
        for i in range(m):
            acc = w[i]
            for j in range(m):
                acc += s[sKD1 + i * m + j] * ed[j]
            u[i] = acc
    for i in range(m):
        # the command the plant gets (the engine saturates it so): Case B's z subtracts its CB u
        s[sUP + i] = min(max(u[i], p[oUMIN + i]), p[oUMAX + i])
        sv[i] = p[oH1 + i] * e[i] + p[oH2 + i] * ed[i]
    _gain_update(s, sKP1, p, oGP1, m, sv, e, ts)
    _gain_update(s, sKD1, p, oGD1, m, sv, ed, ts)
    _gain_update(s, sKP2, p, oGP2, m, sv, ym, ts)
    _gain_update(s, sKD2, p, oGD2, m, sv, ymd, ts)


def _matrix(name: str, v, m: int, diag_ok: bool = True, full_ok: bool = True) -> np.ndarray:
    """``v`` as an m x m matrix: a scalar (times I), m values (a diagonal) or m*m values
    (row major; ``full_ok=False``: a diagonal only, H1 and H2 of Eq. 20). The record checked
    every entry (finite, its bounds); the count needs ``m``, known only here."""
    a = np.asarray(v, dtype=float).ravel()
    if a.size == 1:
        return float(a[0]) * np.eye(m)
    if a.size == m and diag_ok:
        return np.diag(a)
    if a.size == m * m and full_ok:
        return a.reshape(m, m)
    if not full_ok:
        raise ValueError(f"{name}={a.tolist()!r}: need 1 or {m} values (the diagonal, Eq. 20)")
    raise ValueError(f"{name}={a.tolist()!r}: need 1, {m} (a diagonal) or {m * m} (row major) values")


@dataclass(frozen=True)
class AdaptivePIDParams:
    """Settings of the adaptive PID (Eqs. 5, 18-20); the Gammas as 1 value (times I), m
    values (a diagonal) or m*m values (row major), H1 and H2 as 1 or m diagonal values.
    Units: ``u`` per ``y`` unit (proportional), per ``y`` unit and time unit (integral), times
    the time unit (derivative).

    Every entry is checked here, before any work (finite, its bound; the case's H2); the
    counts, Gamma's definiteness and Case B's CB need the plant's ``m`` and are checked
    when the controller is built (:func:`adaptive_pid`), still before the run.

    Attributes
    ----------
    case : str
        ``"A"`` (Theorem 1: CB = 0, CAB > 0; H2 > 0) or ``"B"`` (Corollary 1: CB > 0; H2 = 0).
    H1, H2 : tuple
        Diagonals ``h_1j > 0`` and ``h_2j`` (Eq. 20).
    gamma_I : float
        ``K_I0 = gamma_I H1``, ``K_P0 = gamma_I H2`` (Eq. 18), > 0.
    Gamma_P1, Gamma_D1, Gamma_P2, Gamma_D2 : tuple
        Adaptation gains, symmetric positive definite (the theorem); positive
        semidefinite is accepted (0: that gain stays at its initial value).
    loop : str
        Case B's algebraic loop: ``"solve"`` (needs ``cb``) or ``"delay"`` (the previous
        command's rate). Case A has no loop (``"delay"``).
    cb : tuple
        The plant's ``CB`` (m*m, row major) for ``loop="solve"``.
    Tf : float
        Time constant of a first-order lag on the output rate, time unit (0: none).
    K0 : tuple
        Initial adaptive gains ``K_P1, K_D1, K_P2, K_D2`` (each m*m, concatenated); empty: 0.
    """

    case: str = param("A", choices=CASES, doc="A: Theorem 1 (CB = 0, CAB > 0, H2 > 0); B: Corollary 1 (CB > 0, H2 = 0)")
    H1: tuple = param((0.5,), gt=0, doc="diagonal h_1j of Eq. 20: 1 value (every j) or m")
    H2: tuple = param((0.5,), ge=0, doc="diagonal h_2j of Eq. 20: 1 value or m; Case A > 0, Case B 0")
    gamma_I: float = param(1.0, gt=0, doc="K_I0 = gamma_I H1, K_P0 = gamma_I H2 (Eq. 18)")
    Gamma_P1: tuple = param((1.0,), doc="adaptation gain of K_P1: 1 (times I), m or m*m values; symmetric PSD")
    Gamma_D1: tuple = param((1.0,), doc="adaptation gain of K_D1: 1 (times I), m or m*m values; symmetric PSD")
    Gamma_P2: tuple = param((1.0,), doc="adaptation gain of K_P2: 1 (times I), m or m*m values; symmetric PSD")
    Gamma_D2: tuple = param((1.0,), doc="adaptation gain of K_D2: 1 (times I), m or m*m values; symmetric PSD")
    loop: str = param("delay", choices=LOOPS, doc="Case B's algebraic loop: solve (needs CB) or delay")
    cb: tuple = param((), doc="CB for loop=solve, m*m row major; empty: read from a linear plant")
    Tf: float = param(0.0, "time unit", ge=0, doc="first-order lag on the output rate (0: none)")
    K0: tuple = param((), doc="initial K_P1, K_D1, K_P2, K_D2 (each m*m, concatenated); empty: 0")

    def __post_init__(self):
        validate(self)
        # the case's H2 (Theorem 1, Corollary 1) and loop: no plant needed, so here
        h2 = np.asarray(self.H2, dtype=float).ravel()  # a number or numbers: validate saw to it
        if self.case == "A" and not (h2 > 0).all():
            raise ValueError(f"H2={self.H2!r}: Case A (Theorem 1) needs every h_2j > 0")
        if self.case == "B" and (h2 != 0).any():
            raise ValueError(f"H2={self.H2!r}: Case B (Corollary 1) needs H2 = 0")
        if self.loop == "solve" and self.case != "B":
            raise ValueError("loop='solve': only Case B has the algebraic loop (CB = 0 in Case A)")


def adaptive_pid(
    params: AdaptivePIDParams,
    m: int,
    Ts: float,
    name: str = "adaptive-pid",
    u_min: tuple | None = None,
    u_max: tuple | None = None,
) -> SystemController:
    """The engine controller of ``params`` for an m-input m-output plant at period ``Ts``
    (the record checked every entry; here what needs ``m``: the counts, Gamma's definiteness,
    CB; one line naming the setting, before any run). ``u_min``, ``u_max``: the plant's
    command limits (the engine saturates at them; Case B's loop needs the applied command)."""
    if not (isinstance(m, (int, np.integer)) and m >= 1):
        raise ValueError(f"m={m!r}: need a whole number >= 1 of inputs (= outputs)")
    if not (isinstance(Ts, (int, float)) and math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: must be a finite number > 0 s")
    # the record checked every entry, the case's H2 and the loop; here what needs m
    H1 = _matrix("H1", params.H1, m, full_ok=False)
    H2 = _matrix("H2", params.H2, m, full_ok=False)
    G = {}
    for nm in ("Gamma_P1", "Gamma_D1", "Gamma_P2", "Gamma_D2"):
        M = _matrix(nm, getattr(params, nm), m)
        if np.abs(M - M.T).max() > 1e-12 * max(1.0, np.abs(M).max()) or np.linalg.eigvalsh(M).min() < 0:
            raise ValueError(f"{nm}={M.ravel().tolist()!r}: must be symmetric positive (semi)definite")
        G[nm] = M
    if params.loop == "solve":
        if len(params.cb) != m * m:
            raise ValueError(f"cb={list(params.cb)!r}: loop='solve' needs the plant's CB, {m * m} values (row major)")
        CB = _matrix("cb", params.cb, m, diag_ok=False)
    else:
        CB = np.zeros((m, m))
    o = _offsets(m)
    p = np.zeros(o["np"])
    p[:N_HEAD] = pack(P, params, m=m, Ts=Ts)  # loop (its index in LOOPS) and Tf: the record's fields
    lo = np.full(m, -np.inf) if u_min is None else np.asarray(u_min, dtype=float).ravel()
    hi = np.full(m, np.inf) if u_max is None else np.asarray(u_max, dtype=float).ravel()
    if lo.size != m or hi.size != m or not (lo < hi).all():
        raise ValueError(f"u_min={lo.tolist()!r}, u_max={hi.tolist()!r}: need {m} values each, u_min < u_max")
    p[o["UMIN"] : o["UMIN"] + m] = lo
    p[o["UMAX"] : o["UMAX"] + m] = hi
    p[o["H1"] : o["H1"] + m] = np.diag(H1)
    p[o["H2"] : o["H2"] + m] = np.diag(H2)
    mm = m * m
    for key, M in (
        ("KI0", params.gamma_I * H1),
        ("KP0", params.gamma_I * H2),
        ("GP1", G["Gamma_P1"]),
        ("GD1", G["Gamma_D1"]),
        ("GP2", G["Gamma_P2"]),
        ("GD2", G["Gamma_D2"]),
        ("CB", CB),
    ):
        p[o[key] : o[key] + mm] = M.ravel()
    s0 = np.zeros(o["ns"])
    if params.K0:
        k0 = np.asarray(params.K0, dtype=float).ravel()
        if k0.size != 4 * mm:
            raise ValueError(f"K0: {k0.size} values, need {4 * mm} (K_P1, K_D1, K_P2, K_D2, each {m}x{m})")
        s0[o["sKP1"] : o["sKP1"] + 4 * mm] = k0
    info = {
        "case": params.case,
        "loop": params.loop,
        "H1": np.diag(H1).tolist(),
        "H2": np.diag(H2).tolist(),
        "gamma_I": params.gamma_I,
    }
    return SystemController(adaptive_pid_step, p, s0, Ts, name=name, info=info, traced=tuple(gain_names(m)))


def gain_names(m: int) -> list[str]:
    """Names of the traced controller state, the four adaptive gains (row major): the
    leading ``4 m^2`` entries of the state."""
    return [f"{g}[{i},{j}]" for g in GAINS for i in range(m) for j in range(m)]


def gain_matrices(traces, m: int) -> dict:
    """``{"K_P1": (n, m, m), ...}`` from a run's named traces (a ``SystemResult`` or a dict
    with the :func:`gain_names`)."""
    out = {}
    for g in GAINS:
        out[g] = np.stack([np.stack([traces[f"{g}[{i},{j}]"] for j in range(m)], -1) for i in range(m)], -2)
    return out


def plant_cb(plant) -> np.ndarray:
    """The high-frequency gain ``C B`` (m x m, output per unit input and s) of a linear plant
    built by :func:`looplab.plants.lti.from_lti`: continuous, no feedthrough, no dead time
    (then the command's effect on ``y'`` is immediate and the algebraic loop is ``CB``).
    Anything else: ValueError naming ``cb``, the parameter to set instead."""
    name = getattr(plant, "name", "plant")
    why = None
    if plant.deriv is not lti_mimo_deriv:
        why = "is not a linear plant of from_lti"
    elif plant.kind != "continuous":
        why = "is discrete"
    elif any(d > 0 for _, d in plant.channels) or any(d > 0 for d in plant.output_delay):
        why = "has dead time"
    if why is None:
        _, B, _, C, D = lti_matrices(plant)
        if np.abs(D).max(initial=0.0) > 0:
            why = "has feedthrough (D != 0)"
    if why is not None:
        raise ValueError(
            f"cb: plant {name!r} {why}, so its CB cannot be read from it; set cb= (C B, "
            f"{len(plant.inputs) ** 2} values row major) for loop='solve'"
        )
    # the input channels are the inputs, maybe repeated (no delays here): sum each input's columns
    S = np.zeros((B.shape[1], len(plant.inputs)))
    for c, (j, _) in enumerate(plant.channels):
        S[c, j] = 1.0
    return C @ B @ S


@register_controller
class AdaptivePID(ControllerModel):
    """The generic registry entry (any square plant): ``build(params, plant, Ts)``.

    Case B with ``loop="solve"`` and no ``cb`` takes the plant's ``CB`` (:func:`plant_cb`:
    a linear plant of ``from_lti``; for any other plant ``cb`` must be set). The chapter-9
    plants bind their own ``adaptive-pid`` with the example's settings (the registry looks
    those up first)."""

    name = "adaptive-pid"
    summary = "adaptive PID for asymptotic tracking of a square plant (Tamura & Ohmori, Eqs. 5, 18-19)"
    Params = AdaptivePIDParams

    def build(self, params: AdaptivePIDParams, plant, Ts: float) -> SystemController:
        m = len(plant.outputs)
        if len(plant.inputs) != m:
            raise ValueError(
                f"controller adaptive-pid: needs as many inputs as outputs, plant {plant.name!r} has "
                f"{len(plant.inputs)} and {m}"
            )
        if params.case == "B" and params.loop == "solve" and not params.cb:
            params = replace(params, cb=tuple(float(v) for v in plant_cb(plant).ravel()))
        return adaptive_pid(params, m, Ts, name=self.name, u_min=plant.u_min, u_max=plant.u_max)
