"""Data-driven loop shaping of a multi-loop PID (Saeki and Kishi, book chapter 7): the gains
that maximise ``J = sum_i [K_I]_ii`` subject to L2-gain constraints built from a few
measured responses, with no plant model.

* :mod:`.filters`: the wavelet-like bandpass bank ``F_i(s) = psi(s/w_i)``,
  ``psi(s) = (s/((s + alpha)^2 + 1))^4`` (Eqs. 46-47), discretised for sampled data;
* :mod:`.signals`: the data record, the operators ``y_I``, ``y_D`` and ``<.,.>_T``;
* :mod:`.constraints`: Theorem 1 (the ``gamma_1`` tangent plane, Eqs. 25-31), Theorem 2
  (``gamma_2 = 1`` linear, ``gamma_2 < 1`` a second-order cone), Theorem 3
  (``gamma_2 > 1`` with ``e~``);
* :mod:`.solve`: the LP (``scipy.optimize.linprog``, HiGHS) and the conic problem
  (``cvxpy``, Clarabel);
* :mod:`.procedure`: the procedure of Section 4.3 end to end (:func:`design`).
"""

from .filters import FilterBank
from .procedure import DDLSOptions, DesignResult, design, near_optimal
from .signals import Record

__all__ = ["DDLSOptions", "DesignResult", "FilterBank", "Record", "design", "near_optimal"]
