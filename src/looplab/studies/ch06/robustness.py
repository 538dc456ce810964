"""Loop gains of the chapter-6 loops (Fig. 8): the Nyquist curve of the sampled plant in
series with the controller, and the modulus margin ``min |1 + L(e^{jwh})|``.

python-control does the frequency responses. The plant is the noiseless sampled path
from ``u_i`` to ``z_i`` (control path and filter), ``G(z) = d' (zI - F)^{-1} g``; the loop
gain is ``L = K G`` for the PID on ``e = -z`` and ``L = -C G`` for the LQG controller
``u = C(z) z``.
"""

from __future__ import annotations

import control as ct
import numpy as np

from ...analysis.sampled_variance import pid_matrices
from ...controllers.lqg import MVLQG


def sampled_path(F, g, d, h: float):
    return ct.ss(F, np.asarray(g).reshape(-1, 1), np.asarray(d).reshape(1, -1), 0.0, h)


def pid_tf(settings: dict, h: float):
    Fr, gr, dr, er = pid_matrices(settings["k_P"], settings["T_I"], settings["T_D"], h)
    return ct.ss(Fr, gr.reshape(-1, 1), dr.reshape(1, -1), er, h)


def lqg_tf(lqg: MVLQG):
    """``u = C(z) z`` of the filter-and-law controller (its step is ``dss_step``)."""
    n = len(lqg.d)
    I = np.eye(n)
    P = lqg.F + np.outer(lqg.g, lqg.L)
    A = P @ (I - np.outer(lqg.kf, lqg.d))
    B = (P @ lqg.kf).reshape(-1, 1)
    C = (lqg.L @ (I - np.outer(lqg.kf, lqg.d))).reshape(1, -1)
    D = float(lqg.L @ lqg.kf)
    return ct.ss(A, B, C, D, lqg.h)


def loop_frequency_response(L, h: float, n: int = 2000):
    """``(omega, L(e^{j omega h}))`` up to the Nyquist frequency."""
    w = np.logspace(-3, np.log10(np.pi / h), n)
    resp = L(np.exp(1j * w * h))
    return w, np.asarray(resp).reshape(-1)


def modulus_margin(L, h: float) -> float:
    """``min_w |1 + L(e^{jwh})|`` (the inverse of the peak sensitivity)."""
    _, Lw = loop_frequency_response(L, h)
    return float(np.min(np.abs(1.0 + Lw)))
