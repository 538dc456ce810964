"""The design procedure of Section 4.3 end to end: records -> filtered fictitious data
(Eqs. 42-43) -> constraints (Theorems 1-3) -> LP or conic problem -> gains."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..multiloop import MultiLoopGains
from . import constraints as C
from .filters import FilterBank, apply, discrete_sos
from .signals import Record, derivative, integral
from .solve import solve_conic, solve_lp

FORMS = ("PI", "PID")


@dataclass(frozen=True)
class DDLSOptions:
    """Every choice of the design (defaults: the chapter's Section 5 PI design).

    Attributes
    ----------
    gamma1 : float
        Bound on ``sigma_max(S_I)`` through (17) (the text: 1.5).
    gamma2 : float or None
        Bound on ``sigma_max(T_I)`` through (18); None: (17) only (an LP).
    bank : FilterBank
        The filters (the text: 40 between 0.1 and 10 rad/s; alpha not stated, 0.5 here).
    form : str
        ``"PI"`` or ``"PID"``.
    lowpass : float
        Time constant of the series lowpass of Eq. 55 (0: none; the text's PID: 0.1):
        the design sees the plant ``P(s)/(lowpass s + 1)``.
    integral, derivative, inner : str
        The discrete operators (:mod:`.signals`).
    objective : tuple or None
        Weights on ``(kp, ki, kd)`` per loop; None: ``J = sum_i [K_I]_ii`` (Eq. 13).
    bounds : tuple or None
        ``(lo, hi)`` per stacked gain for the solver; None: free.
    debias : bool
        Take each record's first sample off (Step 1).
    tol : float
        Relative margin that stands in for the strict inequalities.
    """

    gamma1: float = 1.5
    gamma2: float | None = None
    bank: FilterBank = field(default_factory=FilterBank)
    form: str = "PI"
    lowpass: float = 0.0
    integral: str = "trapezoid"
    derivative: object = "gradient"
    inner: str = "rectangle"
    objective: tuple | None = None
    bounds: tuple | None = None
    debias: bool = False
    tol: float = 1e-9

    def __post_init__(self):
        if self.form not in FORMS:
            raise ValueError(f"form={self.form!r}: allowed {', '.join(FORMS)}")
        if not (math.isfinite(self.gamma1) and self.gamma1 > 1):
            raise ValueError(f"gamma1={self.gamma1!r}: must be > 1")
        if self.gamma2 is not None and not (math.isfinite(self.gamma2) and self.gamma2 > 0):
            raise ValueError(f"gamma2={self.gamma2!r}: must be > 0 or None")
        if not (math.isfinite(self.lowpass) and self.lowpass >= 0):
            raise ValueError(f"lowpass={self.lowpass!r}: must be >= 0")

    @property
    def v(self) -> int:
        return 2 if self.form == "PI" else 3


@dataclass
class DesignResult:
    gains: MultiLoopGains
    objective: np.ndarray
    J: float
    x: np.ndarray
    solver: str
    n_constraints: int
    q0_max: float
    data: list
    constraints: list
    info: dict


def data_sets(records: list[Record], opt: DDLSOptions) -> list[C.DataSet]:
    """The ``n_F m`` fictitious data sets ``(F_i e^j, Phi(F_i y^j))``."""
    out = []
    for j, rec in enumerate(records):
        rec = rec.debiased() if opt.debias else rec
        dt = rec.dt
        lp = None
        if opt.lowpass > 0:
            lp = discrete_sos(np.array([1.0]), np.array([opt.lowpass, 1.0]), dt, opt.bank.method)
        n = rec.n
        if opt.inner == "rectangle":
            wts = np.full(n, dt)
        elif opt.inner == "trapezoid":
            wts = np.full(n, dt)
            wts[[0, -1]] = dt / 2
        else:
            raise ValueError(f"inner={opt.inner!r}: allowed rectangle, trapezoid")
        for i, w in enumerate(opt.bank.omegas):
            sos = opt.bank.sos(w, dt)
            ef = apply(sos, rec.e)
            yf = apply(sos, rec.y)
            if lp is not None:
                yf = apply(lp, yf)
            cols = [yf, integral(yf, dt, opt.integral)]
            if opt.v == 3:
                cols.append(derivative(yf, dt, opt.derivative, opt.bank.method))
            Phi = np.stack([np.stack([c[:, k] for c in cols], axis=1) for k in range(rec.m)])
            out.append(C.DataSet(ef, Phi, wts, tag=(j, i, float(w))))
    return out


def _stack(g: MultiLoopGains, v: int) -> np.ndarray:
    cols = [g.kp, g.ki, g.kd][:v]
    return np.array([[c[i] for c in cols] for i in range(len(g.kp))]).ravel()


def design(records: list[Record], opt: DDLSOptions, K_a: MultiLoopGains) -> DesignResult:
    """Gains maximising the objective subject to (17) (and (18) when ``gamma2`` is set),
    from the records. ``K_a``: a stabilising controller in the design's coordinates (for
    Eq. 55, acting on ``y/(lowpass s + 1)``) that satisfies the constraints on the data."""
    if not records:
        raise ValueError("records: need at least one response")
    m = records[0].m
    if any(r.m != m for r in records):
        raise ValueError("records: all must have the same number of loops")
    if len(K_a.kp) != m:
        raise ValueError(f"K_a: {len(K_a.kp)} loops for {m}-loop data")
    sets = data_sets(records, opt)
    x_a = _stack(K_a, opt.v)
    lin = [C.theorem1(d, opt.gamma1, x_a) for d in sets]
    cones = []
    if opt.gamma2 is not None:
        if opt.gamma2 == 1:
            lin += [C.theorem2_linear(d) for d in sets]
        elif opt.gamma2 < 1:
            cones = [C.theorem2_cone(d, opt.gamma2) for d in sets]
        else:
            lin += [C.theorem3(d, opt.gamma2, x_a) for d in sets]
    # the objective's weights per loop (m x v), then flat in the order of the solver's x
    if opt.objective is None:
        c_loops = np.zeros((m, opt.v))
        c_loops[:, 1] = 1.0
    else:
        c_loops = np.broadcast_to(np.asarray(opt.objective, dtype=float)[: opt.v], (m, opt.v))
    c = c_loops.ravel()
    sol = solve_conic(c, lin, cones, opt.bounds, opt.tol) if cones else solve_lp(c, lin, opt.bounds, opt.tol)
    X = sol["x"].reshape(m, opt.v)
    gains = MultiLoopGains(
        tuple(X[:, 0]),
        tuple(X[:, 1]),
        tuple(X[:, 2]) if opt.v == 3 else (),
        tf=opt.lowpass,
        method="ddls",
        info={"J": sol["J"], "solver": sol["solver"]},
    )
    q0 = [c_.q0 for c_ in lin if c_.kind == "theorem1"]
    return DesignResult(
        gains=gains,
        objective=c,
        J=sol["J"],
        x=sol["x"],
        solver=sol["solver"],
        n_constraints=len(lin) + len(cones),
        q0_max=float(np.max(q0)),
        data=sets,
        constraints=lin,
        info={"active": sol.get("active"), "n_sets": len(sets), "K_a_inside": bool(np.max(q0) < 1)},
    )


def near_optimal(res: DesignResult, rel: float = 0.01) -> dict:
    """Per gain name, ``[[lo, hi] per loop]`` over the LP designs within ``rel`` of the
    optimal objective (linear constraints only)."""
    from .solve import near_optimal_ranges

    rng = near_optimal_ranges(res.objective, res.constraints, res.J, rel)
    m = len(res.gains.kp)
    v = rng.shape[0] // m
    names = ["k_p", "k_i", "k_d"][:v]
    return {nm: [rng[i * v + k].tolist() for i in range(m)] for k, nm in enumerate(names)}
