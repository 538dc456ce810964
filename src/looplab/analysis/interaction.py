"""Interaction analysis of a multivariable plant: steady-state and dynamic relative gain
arrays, singular values, sensitivity and complementary sensitivity.

Generic: any ``control.StateSpace`` / ``control.TransferFunction`` (python-control does
the LTI work: ``dcgain``, frequency responses) or a plain gain matrix.

* RGA (Bristol 1966; chapter 1 Eq. 9): ``Lambda(G) = G o (G^-1)^T`` (``o`` the element-wise
  product); rows and columns sum to 1.
* Dynamic RGA (chapter 1 Eq. 17): ``Lambda(G(jw))``, complex. The chapter prints
  ``G(iw) o (G(iw)^-1)^-T``; the ``-T`` is a typo for ``T`` (with ``-T`` the array is
  ``G o G^T``, which is not an RGA: its rows do not sum to 1).
* Sensitivity ``S = (I + G K)^-1``, complementary sensitivity ``T = G K (I + G K)^-1 =
  I - S``, and ``S G`` (the chapter's Fig. 11, disturbance at the plant input), on a
  frequency grid, as their largest and smallest singular values.
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _square(G: np.ndarray, what: str) -> np.ndarray:
    G = np.asarray(G)
    if G.ndim != 2 or G.shape[0] != G.shape[1] or G.shape[0] < 1:
        raise ValueError(f"{what}: need a square gain matrix, got shape {G.shape}")
    if not np.isfinite(G).all():
        raise ValueError(f"{what}: gains must be finite")
    return G


def rga(G: Any) -> np.ndarray:
    """Relative gain array ``G o (G^-1)^T`` of a square (real or complex) gain matrix.

    Raises ValueError if ``G`` is singular (its RGA is not defined)."""
    G = _square(G, "rga")
    cond = np.linalg.cond(G)
    if not np.isfinite(cond) or cond > 1e14:
        raise ValueError(f"rga: the gain matrix is singular (condition number {cond:.3g})")
    return G * np.linalg.inv(G).T


def steady_state_gain(sys: Any) -> np.ndarray:
    """``G(0)``: ``-C A^-1 B + D`` of a continuous LTI system (chapter 1 Eq. 8), by
    python-control's ``dcgain``; a matrix is returned as it is."""
    if isinstance(sys, (np.ndarray, list, tuple)):
        return np.atleast_2d(np.asarray(sys, dtype=float))
    import control

    g = np.asarray(control.dcgain(sys), dtype=float)
    return np.atleast_2d(g).reshape(sys.noutputs, sys.ninputs)


def rga_steady_state(sys: Any) -> np.ndarray:
    """RGA of the steady-state gain (chapter 1 Eq. 9)."""
    return rga(steady_state_gain(sys))


def frequency_response(sys: Any, omega: np.ndarray) -> np.ndarray:
    """``G(j w)`` as an array (len(omega), ny, nu), by python-control."""
    import control

    omega = np.asarray(omega, dtype=float).reshape(-1)
    if (omega < 0).any() or not np.isfinite(omega).all():
        raise ValueError("omega: frequencies must be finite and >= 0 (rad per time unit)")
    fr = control.frequency_response(sys, omega, squeeze=False)
    resp = np.moveaxis(np.asarray(fr.complex), -1, 0)  # (nw, ny, nu)
    # python-control returns the frequencies sorted: give them back in the caller's order
    got = np.asarray(fr.omega, dtype=float)
    return resp[np.searchsorted(got, omega)] if not np.array_equal(got, omega) else resp


def dynamic_rga(sys: Any, omega: np.ndarray) -> np.ndarray:
    """The RGA at each frequency (chapter 1 Eq. 17 with the typo corrected), complex,
    shape (len(omega), n, n); the chapter plots the real part."""
    G = frequency_response(sys, omega)
    return np.stack([rga(g) for g in G])


def singular_values(sys: Any, omega: np.ndarray) -> np.ndarray:
    """Singular values of ``G(j w)``, (len(omega), min(ny, nu)), largest first."""
    G = frequency_response(sys, omega)
    return np.linalg.svd(G, compute_uv=False)


def _controller_response(K: Any, omega: np.ndarray, shape: tuple) -> np.ndarray:
    if isinstance(K, (np.ndarray, list, tuple)):
        k = np.asarray(K, dtype=complex)
        if k.shape != shape:
            raise ValueError(f"K: shape {k.shape}, need {shape} (plant inputs x plant outputs)")
        return np.broadcast_to(k, (len(omega), *shape))
    return frequency_response(K, omega)


def loop_sensitivities(G: Any, K: Any, omega: np.ndarray) -> dict:
    """``S``, ``T`` and ``S G`` of the loop ``G K`` (negative feedback) at ``omega``.

    Parameters
    ----------
    G : LTI system (ny outputs, nu inputs)
    K : LTI system or constant matrix (nu outputs, ny inputs): the controller, ``u = K e``.

    Returns
    -------
    dict
        ``S``, ``T``, ``SG`` (arrays over omega) and their largest singular values
        ``sigma_max_S``, ``sigma_max_T``, ``sigma_max_SG``, and the smallest of ``S``.
    """
    omega = np.asarray(omega, dtype=float).reshape(-1)
    Gw = frequency_response(G, omega)
    ny, nu = Gw.shape[1:]
    Kw = _controller_response(K, omega, (nu, ny))
    eye = np.eye(ny)
    S = np.linalg.inv(eye + Gw @ Kw)
    T = eye - S
    SG = S @ Gw
    sv = lambda a: np.linalg.svd(a, compute_uv=False)  # noqa: E731
    return {
        "omega": omega,
        "S": S,
        "T": T,
        "SG": SG,
        "sigma_max_S": sv(S)[:, 0],
        "sigma_min_S": sv(S)[:, -1],
        "sigma_max_T": sv(T)[:, 0],
        "sigma_max_SG": sv(SG)[:, 0],
    }


def pi_controller(kp: np.ndarray, ki: np.ndarray):
    """The continuous multivariable PI ``K(s) = Kp + Ki / s`` as a python-control state
    space (integrator states ``v' = e``, ``u = Ki v + Kp e``)."""
    import control

    kp = np.atleast_2d(np.asarray(kp, dtype=float))
    ki = np.atleast_2d(np.asarray(ki, dtype=float))
    if kp.shape != ki.shape:
        raise ValueError(f"kp {kp.shape}, ki {ki.shape}: need the same shape (inputs x outputs)")
    _nu, ny = kp.shape
    return control.ss(np.zeros((ny, ny)), np.eye(ny), ki, kp)
