"""Example 2's reference model (chapter 9, Case B) against the printed text.

The reference system's line is copied verbatim from the book's chapter 9 (Section 5,
Example 2; seed 1): B_M is printed in full, and the text states that the model generates
``y_M = [q_M3 cos q_M1 t, q_M4 sin q_M2 t]^T`` from ``x_M(0) = [0 1 0 1]^T`` when ``u_M = 0``.
"""

from __future__ import annotations

import re

import numpy as np
from scipy.linalg import expm

from looplab.plants.ch09.model import missile, unstable

EX2_REFERENCE = (
    r"$$\begin{split} \dot{x}_{M}(t) &= \begin{bmatrix} 0 & q_{M1} & 0 & 0 \\ -q_{M1} & 0 & 0 & 0 \\ 0 & 0 & 0 & "
    r"q_{M2} \\ 0 & 0 & -q_{M2} & 0 \end{bmatrix} x_{M}(t) + \begin{bmatrix} 0 & 0 \\ 0 & 1 \\ -1 & 0 \\ 0 & 0 "
    r"\end{bmatrix} u_{M}, \\ y_{M}(t) &= \begin{bmatrix} 0 & q_{M3} & 0 & 0 \\ 0 & 0 & q_{M4} & 0 \end{bmatrix} "
    r"x_{M}(t), \end{split}$$"
)
# q_M1 = 1.0, q_M2 = 0.5, q_M3 = 0.5, q_M4 = 1 (Example 2's settings); Example 1's: 1, 2.0, 0.5, 1
Q_EX2 = (1.0, 0.5, 0.5, 1.0)
Q_EX1 = (1.0, 2.0, 0.5, 1.0)


def test_example_2s_B_M_is_the_printed_one():
    numeric = [b for b in re.findall(r"\\begin\{bmatrix\}(.*?)\\end\{bmatrix\}", EX2_REFERENCE) if "q_" not in b]
    (body,) = numeric
    B_M = [[float(v) for v in r.split("&")] for r in body.split(r"\\")]
    assert B_M == [[0, 0], [0, 1], [-1, 0], [0, 0]]
    np.testing.assert_array_equal(unstable().B_M, B_M)


def test_each_reference_model_generates_the_printed_outputs_from_its_initial_state():
    # with u_M = 0 the model is x_M' = A_M x_M: from its x_M0 the outputs must be the text's
    # closed form [q3 cos q1 t, q4 sin q2 t] (both examples state it at x_M(0) = [0 1 0 1])
    for ex, (q1, q2, q3, q4) in ((unstable(), Q_EX2), (missile(), Q_EX1)):
        for t in (0.0, 0.7, 2.3, 9.1):
            y = ex.C_M @ expm(ex.A_M * t) @ ex.x_M0
            np.testing.assert_allclose(y, [q3 * np.cos(q1 * t), q4 * np.sin(q2 * t)], rtol=1e-12, atol=1e-12)
