"""Sect. 4.1 of chapter 6, the open-loop results (Figs. 4-5): how well the sampled, filtered
measurement follows the disturbance, as a function of the sampling period ``h``.

Open loop there is no control (``u = 0``), so the plant output is the disturbance ``d`` and
the sampler sees ``s = K_f (d + n)`` (``s = d + n`` without a filter). The chapter's two
measures (Sect. 4.1):

* ``std(Delta d*) = lim std{d_i - s_i}``: the raw sample's error, for no filter, the CT
  Butterworth filter at ``pi/h`` and the CT Kalman filter (Fig. 4a);
* ``std(Delta d) = lim std{d_i - d^_{i|i}}``: the error of the discrete Kalman filter of
  Eqs. 47-49 run on the samples ``s_i`` (Fig. 4b: after the Butterworth filter; here also
  without a filter).

Both are exact. The samples of a stationary continuous process have the continuous process's
covariance, computed here the sampled-data way (the study's Eqs. 44-46: ``F = e^{Ah}``,
``W`` by Van Loan, then the discrete Lyapunov equation ``V = F V F' + W``). The discrete
Kalman filter of Eq. 49 has no measurement-noise term (the noise is coloured and lives in the
state); its filtered error covariance is ``P = Sigma - Sigma d d' Sigma/(d' Sigma d)`` with
``Sigma`` the one-step prediction covariance of the filter Riccati equation, so
``var(Delta d) = d_d' P d_d``. Since ``xi_d`` and ``xi_n`` are independent, every error
variance splits exactly into the part the disturbance leaves (the *deformation of the useful
signal* by the filter) and the part the noise leaves (the *influence of noise*), the two
effects Sect. 4.1 names.

Which noise levels Fig. 4 draws is lost with the figure; :data:`SIGMAS` are the study's
levels (0.01 as Fig. 9's small noise, 1 as Table 2's, and 0.1 between). The control path
``K_c`` does not enter an open-loop result and its states are left out.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pandas as pd
import scipy.linalg as sla

from ...engine.lti import discretize
from ...plants.ch06.model import Ch06Params, build_system

#: the sampling periods of Figs. 4-5, s (exact and cheap: the quick mode does not shorten them)
H_OPEN = tuple(round(0.05 * k, 2) for k in range(1, 21))
#: the noise levels std{n}: small (Fig. 9's 0.01), between, high (Table 2's 1)
SIGMAS = (0.01, 0.1, 1.0)
SMALL_NOISE, HIGH_NOISE = SIGMAS[0], SIGMAS[-1]
#: Fig. 4 is the wide-band noise K_n^1, Fig. 5 the narrow-band K_n^2
FIGURE_NOISE = {"wide": "Fig. 4", "narrow": "Fig. 5"}
#: the analog filters (Fig. 4a) and the discrete Kalman filter after them (Fig. 4b)
ANALOG = ("none", "butterworth", "kalman")
DT_KALMAN = ("none", "butterworth")


def open_loop_model(p: Ch06Params, filter: str, h: float):
    """``(A, C, d_d, d_s)`` of the open-loop system without the control path: state
    ``[x_d; x_n; x_f]``, noise channels ``[xi_d, xi_n]``, disturbance ``d = d_d' x`` and
    sample ``s = d_s' x``."""
    sys = build_system(p, filter, h)
    keep = np.r_[np.arange(sys.n)[sys.parts["d"]], np.arange(sys.n)[sys.parts["n"]], np.arange(sys.n)[sys.parts["f"]]]
    A = sys.A[np.ix_(keep, keep)]
    C = sys.C[keep]
    d_d = sys.d_y[keep]  # the control path is dropped: d_y' x is the disturbance alone
    d_s = sys.d[keep]
    return A, C, d_d, d_s


def _sampled(A, C, h):
    """``(F, W, V, parts)``: the sampled model over ``h``, the stationary covariance, and the
    ``(W_j, V_j)`` of each noise channel alone (the channels are independent: they add up)."""
    n = A.shape[0]
    parts = []
    F = None
    for j in range(C.shape[1]):
        F, _, Wj = discretize(A, np.zeros(n), C[:, [j]], h)
        Vj = sla.solve_discrete_lyapunov(F, Wj)
        parts.append((Wj, 0.5 * (Vj + Vj.T)))
    W = sum(w for w, _ in parts)
    V = sum(v for _, v in parts)
    return F, W, V, parts


def dt_kalman(F, W, d_s) -> tuple[np.ndarray, np.ndarray]:
    """``(k^f, P)`` of the discrete Kalman filter of Eq. 49 on ``x+ = F x + w`` (``cov w = W``),
    ``s_i = d_s' x_i`` without measurement noise: the limiting gain and the filtered error
    covariance ``P = Sigma - Sigma d d' Sigma/(d' Sigma d)``."""
    dcol = np.asarray(d_s, float).reshape(-1, 1)
    S = sla.solve_discrete_are(F.T, dcol, W, np.zeros((1, 1)))
    S = 0.5 * (S + S.T)
    Sd = S @ dcol.ravel()
    den = float(dcol.ravel() @ Sd)
    P = S - np.outer(Sd, Sd) / den
    res = W + F @ P @ F.T - S
    if not np.all(np.isfinite(S)) or np.abs(res).max() > 1e-8 * max(1.0, np.abs(S).max()):
        raise ValueError(
            f"dt_kalman: the filter Riccati equation has no reliable solution (residual {np.abs(res).max():.3g})"
        )
    return Sd / den, 0.5 * (P + P.T)


def point(p: Ch06Params, filter: str, h: float) -> dict:
    """Every open-loop measure at one noise setting, analog filter and period.

    Returns
    -------
    dict
        ``std_raw`` (``std(Delta d*)``) with its two parts ``std_raw_signal`` (what the filter
        does to ``d``) and ``std_raw_noise`` (what is left of ``n``); for the filters of
        :data:`DT_KALMAN` also ``std_dtk`` (``std(Delta d)`` after the discrete Kalman filter)
        and its parts ``std_dtk_signal``, ``std_dtk_noise``.
    """
    A, C, d_d, d_s = open_loop_model(p, filter, h)
    err = d_d - d_s
    F, W, V, parts = _sampled(A, C, h)
    out = {"noise": p.noise, "sigma_n": p.sigma_n, "h": float(h), "filter": filter}
    out["std_raw"] = math.sqrt(max(float(err @ V @ err), 0.0))
    for part, (_, Vp) in zip(("signal", "noise"), parts, strict=True):
        out[f"std_raw_{part}"] = math.sqrt(max(float(err @ Vp @ err), 0.0))
    if filter in DT_KALMAN:
        kf, P = dt_kalman(F, W, d_s)
        out["std_dtk"] = math.sqrt(max(float(d_d @ P @ d_d), 0.0))
        # the parts: the estimation error d_i - d^_{i|i} is driven by the disturbance and by the
        # noise through one linear filter, so its variance splits like the raw error's. The pair
        # (x_i, x^_{i|i}) moves as x+ = F x + w, x^+ = k d' F x + (I - k d') F x^ + k d' w.
        n = A.shape[0]
        kd = np.outer(kf, d_s)
        Phi = np.block([[F, np.zeros((n, n))], [kd @ F, (np.eye(n) - kd) @ F]])
        Om = np.vstack([np.eye(n), kd])
        row = np.r_[d_d, -d_d]
        for part, (Wp, _) in zip(("signal", "noise"), parts, strict=True):
            Vp = sla.solve_discrete_lyapunov(Phi, Om @ Wp @ Om.T)
            out[f"std_dtk_{part}"] = math.sqrt(max(float(row @ Vp @ row), 0.0))
    return out


def sweep(noises=tuple(FIGURE_NOISE), sigmas=SIGMAS, h_grid=H_OPEN, base: Ch06Params = Ch06Params()) -> pd.DataFrame:
    """One row per (noise type, std{n}, h, analog filter): :func:`point`'s measures."""
    rows = []
    for noise in noises:
        for s in sigmas:
            if not (isinstance(s, (int, float)) and s > 0):
                raise ValueError(f"sigma_n={s!r}: the open-loop curves need noise (> 0; the CT Kalman filter needs it)")
            p = replace(base, noise=noise, sigma_n=float(s))
            for h in h_grid:
                for f in ANALOG:
                    rows.append(point(p, f, float(h)))
    return pd.DataFrame(rows)


def monte_carlo(
    p: Ch06Params, filter: str, h: float, paths: int = 400, samples: int = 200, substeps: int = 10, seed: int = 0
) -> dict:
    """A Monte Carlo estimate of :func:`point`'s variances: ``paths`` independent runs of the
    continuous system, each stepped exactly (``expm`` over ``h/substeps``, held white noise
    replaced by its exact increment), started from rest and run 40 s before ``samples``
    samples every ``h`` are kept; the discrete Kalman filter of Eqs. 47-48 runs on the samples
    from the start. Returns the estimates and their standard errors (the spread of the paths'
    means over ``sqrt(paths)``: the paths are independent)."""
    A, C, d_d, d_s = open_loop_model(p, filter, h)
    n = A.shape[0]
    dt = h / substeps
    Fs, _, Ws = discretize(A, np.zeros(n), C, dt)
    Ls = _psd_sqrt(Ws)
    F, W, _, _ = _sampled(A, C, h)
    kf = dt_kalman(F, W, d_s)[0] if filter in DT_KALMAN else None
    rng = np.random.default_rng(seed)
    warm = math.ceil(40.0 / h)
    x = np.zeros((paths, n))
    xh = np.zeros((paths, n))
    raw = np.zeros(paths)
    dtk = np.zeros(paths)
    for i in range(warm + samples):
        for _ in range(substeps):
            x = x @ Fs.T + rng.standard_normal((paths, n)) @ Ls.T
        if kf is not None:
            pred = xh @ F.T
            xh = pred + np.outer(x @ d_s - pred @ d_s, kf)
        if i >= warm:
            raw += (x @ (d_d - d_s)) ** 2
            if kf is not None:
                dtk += ((x - xh) @ d_d) ** 2
    out: dict[str, float] = {"paths": paths, "samples": samples, "substeps": substeps, "seed": seed}
    for name, acc in (("raw", raw), ("dtk", dtk if kf is not None else None)):
        if acc is None:
            continue
        m = acc / samples
        out[f"var_{name}"] = float(m.mean())
        out[f"se_{name}"] = float(m.std(ddof=1) / math.sqrt(paths))
    return out


def _psd_sqrt(M):
    w, U = np.linalg.eigh(0.5 * (M + M.T))
    return U * np.sqrt(np.clip(w, 0.0, None))
