"""Scaled conjugate gradient (Moller, "A scaled conjugate gradient algorithm for fast
supervised learning", Neural Networks 6 (1993) 525-533), the trainer of the book's chapter 8
(MATLAB's ``trainscg``); PyPI has no maintained one.

SCG is conjugate gradient without a line search: the step along ``p`` is
``alpha = mu / delta`` with ``mu = p' r`` (``r = -grad``) and ``delta = p' (H + lambda I) p``,
the curvature ``p' H p`` taken from one gradient difference at ``sigma / |p|`` along ``p``.
``lambda`` (the Levenberg-Marquardt scale) is raised where the curvature is not positive or
the quadratic model predicts the decrease badly (``Delta < 0.25``) and lowered where it
predicts well (``Delta > 0.75``). The directions follow Moller's
``beta = (|r_{k+1}|^2 - r_{k+1}' r_k) / mu_k`` and restart to ``r`` every ``n`` steps (``n``
the dimension). Steps are numbered as in the paper (1-9) below.

On a quadratic with positive definite ``H`` the gradient difference is ``H p`` exactly and
``Delta = 1``: SCG is then conjugate gradient with exact steps, perturbed only by the
starting ``lambda``, and ends in at most ``n`` steps (tests/test_ch08_scg.py).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def scg(
    fun: Callable[[np.ndarray], float],
    x0,
    jac: Callable[[np.ndarray], np.ndarray],
    maxiter: int = 1000,
    gtol: float = 1e-8,
    ftol: float = 0.0,
    sigma: float = 1e-4,
    lambda0: float = 1e-6,
    callback: Callable[[np.ndarray], None] | None = None,
):
    """Minimise ``fun`` from ``x0`` with its gradient ``jac``.

    Stops when ``|grad| <= gtol``, when a successful step lowers ``fun`` by at most
    ``ftol * max(1, |fun|)`` (0: never), or after ``maxiter`` steps (a step: one pass of
    Moller's loop, successful or not). Returns a ``scipy.optimize.OptimizeResult`` with ``x``,
    ``fun``, ``jac``, ``nit``, ``nfev``, ``njev``, ``success``, ``message`` and ``history``
    (``fun`` after each step)."""
    from scipy.optimize import OptimizeResult

    for name, v in (("sigma", sigma), ("lambda0", lambda0)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name}={v!r}: must be a finite number > 0")
    if not (isinstance(maxiter, (int, np.integer)) and maxiter >= 0):
        raise ValueError(f"maxiter={maxiter!r}: must be a whole number >= 0")
    w = np.array(x0, dtype=float).ravel()
    n = w.size
    f = float(fun(w))
    g = np.asarray(jac(w), dtype=float).ravel()
    nfev, njev = 1, 1
    # 1. initial values
    r = -g
    p = r.copy()
    lam, lam_bar = float(lambda0), 0.0
    success = True
    delta = 0.0
    history = [f]
    message = "maximum number of iterations reached"
    k = 0
    while k < maxiter:
        if np.sqrt(r @ r) <= gtol:
            message = "gradient norm below gtol"
            break
        pp = float(p @ p)
        if pp == 0.0:
            message = "search direction vanished"
            break
        # 2. second-order information, only after a successful step (else the previous one)
        if success:
            sig = sigma / np.sqrt(pp)
            gs = np.asarray(jac(w + sig * p), dtype=float).ravel()
            njev += 1
            s = (gs - g) / sig
            delta = float(p @ s)
        # 3. scale delta
        delta += (lam - lam_bar) * pp
        # 4. make the Hessian positive definite along p
        if delta <= 0.0:
            lam_bar = 2.0 * (lam - delta / pp)
            delta = -delta + lam * pp
            lam = lam_bar
        # 5. step size
        mu = float(p @ r)
        alpha = mu / delta
        # 6. comparison parameter
        w_new = w + alpha * p
        f_new = float(fun(w_new))
        nfev += 1
        cmp = 2.0 * delta * (f - f_new) / (mu * mu)
        k += 1
        # 7. accept or reject
        if cmp >= 0.0:
            drop = f - f_new
            w, f = w_new, f_new
            g = np.asarray(jac(w), dtype=float).ravel()
            njev += 1
            r_new = -g
            lam_bar = 0.0
            success = True
            if k % n == 0:
                p = r_new.copy()
            else:
                beta = (float(r_new @ r_new) - float(r_new @ r)) / mu
                p = r_new + beta * p
            r = r_new
            if cmp >= 0.75:
                lam *= 0.25
            if callback is not None:
                callback(w)
            if ftol > 0 and drop <= ftol * max(1.0, abs(f)):
                history.append(f)
                message = "relative decrease below ftol"
                break
        else:
            lam_bar = lam
            success = False
        # 8. raise the scale where the quadratic model was poor
        if cmp < 0.25:
            lam += delta * (1.0 - cmp) / pp
        history.append(f)
    else:
        if np.sqrt(r @ r) <= gtol:
            message = "gradient norm below gtol"
    return OptimizeResult(
        x=w,
        fun=f,
        jac=g,
        nit=k,
        nfev=nfev,
        njev=njev,
        success=message != "maximum number of iterations reached",
        message=message,
        history=np.array(history),
    )
