"""The offline tuning of the initial gains K_p0, K_i0, K_d0 that chapter 4 names (Sect. 2 and 5.1:
"obtained by NCD or GA"), on the SRM loop of Fig. 16.

The chapter prints the gains (K_p0 = 5, K_i0 = 7, K_d0 = 2) and names two methods, Matlab's NCD
blockset and a genetic algorithm, but neither's settings. Its one written performance index is
Eq. 23, ``J(k) = 1/2 (r(k) - y(k))^2``; summed over the run the gains are used in (Fig. 16: a
100 rad/s step, a 50 N m load at 10 s, 20 s at the 1 ms controller period) it is the criterion
here::

    J = sum_k 1/2 (100 - omega(k))^2        k = 0 .. 19,999

**The optimiser is a stand-in:** :func:`scipy.optimize.differential_evolution` (Storn & Price's
differential evolution, scipy's well-kept evolutionary optimiser: a population of real-coded
gain vectors, mutation by scaled differences, binomial crossover, greedy selection), not the
chapter's GA, whose population, operators and stopping rule are not printed. NCD (a
constraint-envelope optimiser) is not reproduced: its bounds are not printed.

**The criterion is exact:** the C-PID of ``controllers.fpid`` (backward-difference derivative,
``I += Ki Ts e``) on the small-signal loop of ``plants.srm`` discretised exactly (zero-order
hold, matrix exponential) is a linear map of ``z = [U_s, omega, omega_m, I, e_prev, r, T_L]``
per period; the sum of ``(c z_k)^2`` over ``n`` periods is ``z_0' S_n z_0`` with
``S_n = sum (M^k)' c'c M^k``, formed by doubling (log2 n products), a few hundred microseconds
a gain vector. Gains with a loop pole on or outside the unit circle, whose 20 s sum is
astronomically large (it overflows), get 1e100 times their spectral radius instead: an
ordering by how unstable, which leads the population to the stable region.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ...plants.srm import FIG16, SRMParams
from ...report.claims import claim_row, verdict, within_printed

#: the chapter's printed initial gains (Sect. 6.1), as printed
PRINTED = {"Kp": "5", "Ki": "7", "Kd": "2"}
K0 = tuple(float(v) for v in PRINTED.values())
TS = 1e-3
#: the penalty scale of unstable gains (module docstring), above any stable loop's criterion
CAP = 1e100


@dataclass(frozen=True)
class Tuning:
    """One reading of what the chapter leaves open about its offline tuning."""

    name: str
    kick: bool
    bounds: tuple  # ((lo, hi),) * 3, gain units
    why: str


#: the readings, the default first (named before anything runs)
TUNINGS = (
    Tuning(
        "ISE, no kick, box [0, 5000]",
        False,
        ((0.0, 5000.0),) * 3,
        "Eq. 23 summed over Fig. 16's run (the run the gains are used in), the derivative started "
        "from e_0 as the SRM's default reading, and a box wide enough that no bound binds at the "
        "optimum (the criterion's own minimum, not the box's)",
    ),
    Tuning(
        "ISE, kick, box [0, 5000]",
        True,
        ((0.0, 5000.0),) * 3,
        "the same with the derivative started from e = 0 (a continuous PID's kick)",
    ),
    Tuning(
        "ISE, no kick, box [0, 2 K0]",
        False,
        tuple((0.0, 2 * k) for k in K0),
        "the printed gains at the centre of the search box",
    ),
)
DEFAULT = TUNINGS[0].name
DEFAULT_WHY = TUNINGS[0].why


def plant_matrices(params: SRMParams = SRMParams(), Ts: float = TS):
    """The small-signal loop (Eqs. 14-17, literal or k_c inverter) discretised exactly over one
    period: ``(Ad, Bd)`` with inputs [u_asr, T_L]."""
    if params.inverter == "window":
        raise ValueError("inverter='window': the exact criterion covers the literal and kc readings")
    kc = params.kc * (params.T if params.inverter == "literal" else 1.0)
    A = np.array(
        [
            [-1 / params.T, 0.0, 0.0],
            [params.ku / params.J, -(params.B + params.kw) / params.J, 0.0],
            [0.0, params.kn / params.Tw, -1 / params.Tw],
        ]
    )
    B = np.array([[kc / params.T, 0.0], [0.0, -1 / params.J], [0.0, 0.0]])
    M = scipy.linalg.expm(np.block([[A, B], [np.zeros((2, 5))]]) * Ts)
    return M[:3, :3], M[:3, 3:]


#: rows of z: the error the controller sees (r - omega_m) and the criterion's (r - omega)
_CE = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0])
_CJ = np.array([0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0])


def loop_matrix(gains, Ad, Bd, Ts: float = TS) -> np.ndarray:
    """The one-period map ``z -> M z`` of the C-PID loop (module docstring)."""
    kp, ki, kd = (float(g) for g in gains)
    M = np.zeros((7, 7))
    u = (kp + ki * Ts + kd / Ts) * _CE
    u[3] += 1.0
    u[4] -= kd / Ts
    M[:3, :3] = Ad
    M[:3, :] += np.outer(Bd[:, 0], u)
    M[:3, 6] += Bd[:, 1]
    M[3, :] = ki * Ts * _CE
    M[3, 3] += 1.0
    M[4, :] = _CE
    M[5, 5] = M[6, 6] = 1.0
    return M


def power_sum(M: np.ndarray, Q: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``(sum_{k<n} (M^k)' Q M^k, M^n)`` by doubling."""
    S = np.zeros_like(M)
    P = np.eye(len(M))
    Sb, Pb = Q.copy(), M.copy()
    while n:
        if n & 1:
            S = S + P.T @ Sb @ P
            P = Pb @ P
        n >>= 1
        if n:
            Sb = Sb + Pb.T @ Sb @ Pb
            Pb = Pb @ Pb
    return S, P


class Criterion:
    """Eq. 23 summed over Fig. 16's run for gains (Kp, Ki, Kd); ``calls`` counts evaluations."""

    def __init__(self, kick: bool = False, params: SRMParams = SRMParams(), Ts: float = TS):
        self.kick, self.Ts = kick, Ts
        self.Ad, self.Bd = plant_matrices(params, Ts)
        self.n1 = int(round(FIG16["t_load"] / Ts))
        self.n2 = int(round(FIG16["duration"] / Ts)) - self.n1
        self.ref, self.load = FIG16["omega_ref"], FIG16["load"]
        self.calls = 0

    def z0(self) -> np.ndarray:
        return np.array([0.0, 0.0, 0.0, 0.0, 0.0 if self.kick else self.ref, self.ref, 0.0])

    def __call__(self, gains) -> float:
        self.calls += 1
        M = loop_matrix(gains, self.Ad, self.Bd, self.Ts)
        rho = float(np.max(np.abs(np.linalg.eigvals(M[:5, :5]))))
        if not rho < 1.0:
            return CAP * rho
        Q = np.outer(_CJ, _CJ)
        with np.errstate(over="ignore", invalid="ignore"):
            S1, P1 = power_sum(M, Q, self.n1)
            z0 = self.z0()
            z1 = P1 @ z0
            z1[6] = self.load
            S2, _ = power_sum(M, Q, self.n2) if self.n2 != self.n1 else (S1, None)
            v = 0.5 * (z0 @ S1 @ z0 + z1 @ S2 @ z1)
        return float(min(v, CAP)) if math.isfinite(v) else CAP

    def response(self, gains) -> tuple[np.ndarray, np.ndarray]:
        """(time, omega) of the run, period by period (the same map)."""
        M = loop_matrix(gains, self.Ad, self.Bd, self.Ts)
        n = self.n1 + self.n2
        z = self.z0()
        w = np.zeros(n)
        for k in range(n):
            if k == self.n1:
                z[6] = self.load
            w[k] = z[1]
            z = M @ z
        return np.arange(n) * self.Ts, w

    def poles(self, gains) -> np.ndarray:
        """The sampled loop's poles (the five dynamic ones)."""
        return np.linalg.eigvals(loop_matrix(gains, self.Ad, self.Bd, self.Ts)[:5, :5])


def tune(fun, bounds, seed: int = 0, maxiter: int = 1000, tol: float = 1e-8) -> dict:
    """scipy's ``differential_evolution`` (the stand-in for the chapter's GA) on ``fun`` over
    ``bounds``, with its best value per generation (``history``)."""
    from scipy.optimize import differential_evolution

    history = []

    def cb(intermediate_result):
        history.append(float(intermediate_result.fun))

    t0 = time.perf_counter()
    r = differential_evolution(fun, bounds, seed=seed, maxiter=maxiter, tol=tol, polish=True, callback=cb)
    return {
        "x": [float(v) for v in r.x],
        "fun": float(r.fun),
        "nit": int(r.nit),
        "nfev": int(r.nfev),
        "success": bool(r.success),
        "message": str(r.message),
        "history": history,
        "seconds": time.perf_counter() - t0,
    }


def _at_bound(x, bounds, rel=1e-6) -> list[str]:
    out = []
    for name, v, (lo, hi) in zip(PRINTED, x, bounds, strict=True):
        span = hi - lo
        if v <= lo + rel * span:
            out.append(f"{name} at its lower bound {lo:g}")
        elif v >= hi - rel * span:
            out.append(f"{name} at its upper bound {hi:g}")
    return out


def run(quick: bool) -> dict:
    """Each reading: DE's gains (seed 0; the full run also seeds 1 and 2, their spread), the
    criterion there and at the printed gains, and the step responses of both."""
    from ...engine.distributed import map_runs

    seeds = (0,) if quick else (0, 1, 2)
    out = []
    crits = [Criterion(kick=t.kick) for t in TUNINGS]
    # every reading's and seed's search: here one after the other, or Dask tasks under
    # 'reproduce --scheduler' (each with its own copy of the criterion)
    tuned = map_runs(tune, [(crit, list(t.bounds), s) for t, crit in zip(TUNINGS, crits, strict=True) for s in seeds])
    for i, (t, crit) in enumerate(zip(TUNINGS, crits, strict=True)):
        runs = tuned[i * len(seeds) : (i + 1) * len(seeds)]
        best = runs[0]
        spread = [float(np.ptp([r["x"][i] for r in runs])) for i in range(3)]
        tt, w_de = crit.response(best["x"])
        _, w_k0 = crit.response(K0)
        out.append(
            {
                "reading": t.name,
                "kick": t.kick,
                "bounds": [list(b) for b in t.bounds],
                "gains": best["x"],
                "J": best["fun"],
                "J_printed": crit(K0),
                "nit": best["nit"],
                "nfev": best["nfev"],
                "seconds": best["seconds"],
                "history": best["history"],
                "seeds": list(seeds),
                "seed_gains": [r["x"] for r in runs],
                "seed_spread": spread,
                "at_bound": _at_bound(best["x"], t.bounds),
                "stable": bool(np.max(np.abs(crit.poles(best["x"]))) < 1.0),
                "trace": (tt, w_de, w_k0),
            }
        )
    return {"rows": out}


#: claim -> (the chapter's words, where)
CLAIM = (
    "{name}0 = {printed}: 'the initial PID parameters obtained by NCD or GA'",
    "Sect. 2, 5.1 (Eq. 18), 6.1",
)


def claim_rows(res: dict, label_default: str = "default") -> list[dict]:
    """One row per reading and printed gain: DE's gain against the printed one (half a unit of
    its last digit, docs/claims.md)."""
    rows = []
    for r in res["rows"]:
        for i, (name, printed) in enumerate(PRINTED.items()):
            ours = r["gains"][i]
            ok, tol = within_printed(ours, printed)
            others = ", ".join(f"{n} {v:.4g}" for n, v in zip(PRINTED, r["gains"], strict=True))
            why = (
                f"DE (scipy, the GA's stand-in) on Eq. 23 summed over Fig. 16's run: {others}; "
                f"J = {r['J']:.6g} there against {r['J_printed']:.6g} at the printed 5, 7, 2"
            )
            if r["at_bound"]:
                why += "; " + ", ".join(r["at_bound"]) + " (the box binds)"
            if ok and any(not within_printed(r["gains"][j], p)[0] for j, p in enumerate(PRINTED.values())):
                why += "; this gain alone rounds to the printed one, the others do not"
            rows.append(
                claim_row(
                    CLAIM[0].format(name=name[0] + "_" + name[1], printed=printed),
                    where=CLAIM[1],
                    origin="source",
                    reading=label_default if r["reading"] == DEFAULT else r["reading"],
                    source_value=printed,
                    ours=f"{ours:.4g}",
                    tolerance=f"+-{tol:g} (printed digits)",
                    verdict=verdict(ok),
                    why=why,
                    key=f"tuned_{name}",
                    plant="SRM (tuning)",
                    variant=r["reading"],
                )
            )
    return rows
