"""Theta, d (and optionally tau, t_rise) from step responses (Fig. 6).

The simulated response of :func:`looplab.identification.openloop.simulate_open_loop`
(the engine with the plant kernel) to the *recorded* command is fitted to the recorded
angle by nonlinear least squares (``scipy.optimize.least_squares``, trust-region
reflective, bounds keep every parameter positive). Parameters are fitted as ratios to
their starting values so that Theta (~1e-2) and d (~1e-7) are equally well scaled.
Confidence intervals: the Gauss-Newton covariance ``s^2 (J^T J)^-1`` from the Jacobian at
the optimum with t quantiles on n - p degrees of freedom (asymptotic: they assume white
residuals, which sensor noise gives and model error does not).

d is hard to identify from short records: with Table 2 values the free decay time
constant 2 Theta / d is about half an hour. Its interval says so; read it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..plants.birotor.model import TABLE2, BirotorParams
from .csvdata import RigData
from .openloop import simulate_open_loop

#: parameters the dynamic fit may estimate
FIT_NAMES = ("theta", "d", "tau", "t_rise")


@dataclass(frozen=True)
class DynamicFit:
    """Result of :func:`fit_dynamic`.

    Attributes
    ----------
    params : BirotorParams
        The start parameters with the fitted values.
    names : tuple
        The fitted names.
    values, stderr : ndarray
        Estimates and standard errors (units of each parameter).
    ci : ndarray
        (p, 2) confidence intervals at ``level``.
    rmse : float
        Root-mean-square residual, deg.
    n : int
        Samples fitted.
    nfev : int
        Simulations the optimiser ran (Jacobian columns included).
    model_alpha : ndarray
        The fitted model's angle on the record's time grid, deg.
    Ts : float
        Period of the record, s.
    at_bound : tuple
        Names whose estimate sits on a bound (0 for d): their interval is not meaningful.
    """

    params: BirotorParams
    names: tuple
    values: np.ndarray
    stderr: np.ndarray
    ci: np.ndarray
    rmse: float
    n: int
    nfev: int
    level: float
    model_alpha: np.ndarray
    Ts: float
    message: str = ""
    at_bound: tuple = ()

    def summary(self) -> dict:
        return {
            "fit": {
                n: {"value": float(v), "stderr": float(s), "ci": [float(a), float(b)]}
                for n, v, s, (a, b) in zip(self.names, self.values, self.stderr, self.ci)
            },
            "level": self.level,
            "rmse_deg": self.rmse,
            "n": self.n,
            "nfev": self.nfev,
            "Ts": self.Ts,
            "optimizer": self.message,
            "at_bound": list(self.at_bound),
        }


def parse_fit_names(text: str) -> tuple:
    """``"theta,d"`` -> ("theta", "d"), each from :data:`FIT_NAMES`, none twice."""
    names = tuple(s.strip() for s in text.split(",") if s.strip())
    if not names:
        raise ValueError(f"--fit {text!r}: give names from {', '.join(FIT_NAMES)}")
    for n in names:
        if n not in FIT_NAMES:
            raise ValueError(f"--fit: unknown parameter {n!r}; allowed: {', '.join(FIT_NAMES)}")
    if len(set(names)) != len(names):
        raise ValueError(f"--fit {text!r}: a name is given twice")
    return names


def initial_angle(data: RigData, window: int = 25) -> float:
    """Start angle of the model: the mean of the samples before the command first changes
    (at most ``window`` of them), so one noisy sample does not set it."""
    change = np.nonzero(data.u != data.u[0])[0]
    m = int(change[0]) if len(change) else len(data.u)
    m = max(1, min(m, window))
    return float(np.mean(data.alpha[:m]))


def fit_dynamic(
    data: RigData,
    start: BirotorParams,
    fit=("theta", "d"),
    inner_step: float = 0.004,
    level: float = 0.95,
    backend: str = "numba",
    max_nfev: int = 200,
    grid_span: float = 2.0,
    grid_points: int = 25,
) -> DynamicFit:
    """Fit ``fit`` (names of :data:`FIT_NAMES`) so the simulated angle matches ``data``.

    ``start`` gives the starting values and every parameter not fitted (the static curve
    from ``identify static``, A, L, u_lowest, u_max, the actuator reading). Theta is
    first searched on ``grid_points`` ratios in [1/grid_span, grid_span] of its start (0: not
    searched, the fit starts from ``start``'s Theta).
    """
    names = tuple(fit)
    for n in names:
        if n not in FIT_NAMES:
            raise ValueError(f"fit: unknown parameter {n!r}; allowed: {', '.join(FIT_NAMES)}")
    if not 0 < level < 1:
        raise ValueError(f"level={level!r}: must be in (0, 1)")
    Ts = data.period()
    v0 = np.array([getattr(start, n) for n in names], dtype=float)
    for n, v in zip(names, v0):
        if v < 0 or (v == 0 and n != "d"):
            raise ValueError(f"{n}={v!r}: the start value of a fitted parameter must be > 0")
    # scale of each parameter: its start value, but never far below Table 2's (a start of
    # d = 0 or 1e-10 would make the finite-difference steps vanish)
    x0 = np.array([max(v, 0.01 * getattr(TABLE2, n)) for n, v in zip(names, v0)])
    alpha0 = initial_angle(data)
    # d may reach 0 (no damping); the others stay positive
    lower = np.array([0.0 if n == "d" else 1e-3 for n in names])
    upper = np.full(len(names), 1e3)

    def model(z):
        p = start.replace(**{n: float(v) for n, v in zip(names, z * x0)})
        y, _, _ = simulate_open_loop(p, Ts, data.u, alpha0, inner_step=inner_step, backend=backend)
        return y

    def residuals(z):
        r = model(z) - data.alpha
        # a diverged trial counts as a large but finite misfit, so the optimiser backs off
        return np.where(np.isfinite(r), r, 1e3)

    z0 = v0 / x0
    if "theta" in names:
        # The arm is almost undamped, so the misfit is a comb of local minima in the
        # oscillation frequency, i.e. in Theta: a coarse grid picks the right valley.
        i = names.index("theta")
        best = None
        for k in np.geomspace(1 / grid_span, grid_span, grid_points):
            z = z0.copy()
            z[i] = k
            c = float(np.sum(residuals(z) ** 2))
            if best is None or c < best[0]:
                best = (c, k)
        if best is not None:  # None when grid_points is 0: no grid, Theta's start as given
            z0[i] = best[1]
    from scipy import optimize  # scipy.optimize and scipy.stats cost ~0.4 s of every CLI start

    sol = optimize.least_squares(residuals, z0, bounds=(lower, upper), x_scale="jac", diff_step=1e-6, max_nfev=max_nfev)
    z = sol.x
    n, p = len(data.alpha), len(names)
    if n <= p:
        raise ValueError(f"dynamic fit: {n} samples for {p} parameters")
    dof = n - p
    s2 = 2.0 * sol.cost / dof
    J = sol.jac
    dead = tuple(nm for nm, col in zip(names, J.T) if not np.any(col))
    if len(dead) == p:
        raise ValueError(f"dynamic fit: the record does not determine {', '.join(names)}; record larger steps")
    live = np.array([nm not in dead for nm in names])
    Jl = J[:, live]
    cov_l = s2 * np.linalg.pinv(Jl.T @ Jl) * np.outer(x0[live], x0[live])
    values = z * x0
    se = np.full(p, np.inf)  # a parameter the data do not move has no finite interval
    se[live] = np.sqrt(np.diag(cov_l))
    from scipy import stats

    q = stats.t.ppf(0.5 + level / 2, dof)
    at_bound = tuple(
        nm
        for nm, zi, lo, hi in zip(names, z, lower, upper)
        if zi <= lo + 1e-9 * max(1.0, abs(lo)) or zi >= hi * (1 - 1e-9) or nm in dead
    )
    fitted = start.replace(**{nm: float(v) for nm, v in zip(names, values)}, source="identify dynamic")
    yhat = model(z)
    if not np.all(np.isfinite(yhat)):
        raise ValueError("dynamic fit: the fitted model diverges on this record; check the static curve and --fit")
    return DynamicFit(
        fitted,
        names,
        values,
        se,
        np.column_stack([values - q * se, values + q * se]),
        float(np.sqrt(np.mean((yhat - data.alpha) ** 2))),
        n,
        int(sol.nfev),
        level,
        yhat,
        Ts,
        sol.message,
        at_bound,
    )


def plot_fit(data: RigData, fit: DynamicFit, path) -> None:
    """Measured vs model angle with the command below (the paper's Fig. 6)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a0, a1) = plt.subplots(2, 1, sharex=True, figsize=(8, 5), gridspec_kw={"height_ratios": [3, 1]})
    a0.plot(data.time, data.alpha, lw=0.8, label="measured")
    a0.plot(data.time, fit.model_alpha, lw=1.2, label="model")
    a0.set_ylabel("alpha [deg]")
    a0.legend(loc="best", fontsize=8)
    est = ", ".join(f"{n}={v:.4g}" for n, v in zip(fit.names, fit.values))
    a0.set_title(f"birotor step responses of {data.path}: {est}; rmse {fit.rmse:.3g} deg", fontsize=9)
    a1.step(data.time, data.u, where="post", lw=0.8, label="command u")
    a1.set_ylabel("u [s]")  # s of pulse width, as everywhere in the package
    from matplotlib.ticker import FuncFormatter

    a1.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    a1.set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
