"""Chapter 9's example matrices against the printed text, entry by entry.

The LaTeX lines below are copied verbatim from the book's chapter 9 (Section 5, Examples 1
and 2; seed 1) and parsed here; the module's matrices must equal them wherever the text
prints an entry, and each OCR reading (:mod:`looplab.plants.ch09.model`) may only insert
the one missing entry it names. The engine plant built from the example is checked too:
its state derivative is the typed ``A x + B u + d_i``.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from looplab.plants.ch09 import system_of
from looplab.plants.ch09.model import A_ROW7, C_ROW1, D_I, missile, unstable

# Example 1 (the missile of Bar-Kana & Kaufman 1985), as printed
EX1_STATE = (
    r"$$\dot{x}(t) = \begin{bmatrix} 3.23 & 12.5 & -476 & 0 & 228 & 0 & 0 & 0 \\ -12.5 & -3.23 & 0 & 476.0 & 0 & "
    r"-228 & 0 & 0 \\ 0.39 & 0 & -1.93 & -10 & -415 & 0 & 0 & 0 \\ 0 & -0.39 & 10 & -1.93 & 0 & -415 & 0 & 0 \\ "
    r"0 & 0 & 0 & 0 & 0 & 0 & 75 & 0 \\ 0 & 0 & 0 & 0 & 0 & 0 & 0 & -75 \\ 0 & 0 & 22.4 & 0 & -300 & 0 & -150 \\ "
    r"0 & 0 & 0 & -22.4 & 0 & 300 & 0 & -150 \end{bmatrix} \\ x(t) + \begin{bmatrix} 0 & 0 \\ 0 & 0 \\ 0 & 0 \\ "
    r"0 \\ 0 \\ 0 \\ -1 \\ 0 \\ 0 \\ -1 \end{bmatrix} u(t) + d_i.$$"
)
EX1_OUTPUT = (
    r"$$y(t) = \begin{bmatrix} -2.99 & 0 & -1.19 & 1.5375 & -27.64 & 0 & 0 \\ 0 & -2.99 & 1.5375 & 1.19 & 0 & "
    r"27.64 & 0 & 0 \end{bmatrix} x(t) + d_0.$$"
)
EX1_SETTINGS = (
    r"$$q_{M1} = 1, q_{M2} = 2.0, q_{M3} = 0.5, q_{M4} = 1, d_i = \begin{bmatrix} 0 & 0 & 0 & 0 & 0 & 1 & 2 "
    r"\end{bmatrix}^{\mathrm{T}}, d_o = \begin{bmatrix} 0.5 & -1 \end{bmatrix}^{\mathrm{T}}.$$"
)
# Example 2 (Case B), as printed
EX2_STATE = (
    r"$$\dot{x}(t) = \begin{bmatrix} 1 & 1 & 4 & 3 \\ 1 & 4 & -3 & 1 \\ -1 & 1 & -5 & -1 \\ 1 & 0 & -1 & -1 "
    r"\end{bmatrix} x(t) + \begin{bmatrix} 1 & 0 \\ 0 & 1 \\ 0 & 0 \\ 0 & 0 \end{bmatrix} u(t) + d_{i}$$"
)
EX2_OUTPUT = r"$$y(t) = \begin{bmatrix} 1 & 0 & 0 \\ 0 & 1 & 0 & 0 \\ 0 & 1 & 0 & 0 \end{bmatrix} x(t) + d_{o}.$$"
EX2_SETTINGS = (
    r"$$q_{M1} = 1.0, q_{M2} = 0.5, q_{M3} = 0.5, q_{M4} = 1, u_M = \begin{bmatrix} 1 & 2 \end{bmatrix}^1, "
    r"d_i = \begin{bmatrix} 1 & -2 & 0 & 0 \end{bmatrix}^T, d_o = \begin{bmatrix} 0 & 1 \end{bmatrix}^T$$"
)


def bmatrices(text: str) -> list[list[list[float]]]:
    """Every ``\\begin{bmatrix} ... \\end{bmatrix}`` of a line as ragged rows of numbers."""
    out = []
    for body in re.findall(r"\\begin\{bmatrix\}(.*?)\\end\{bmatrix\}", text):
        rows = [r for r in body.split(r"\\")]
        out.append([[float(v) for v in r.split("&")] for r in rows if r.strip()])
    return out


def q_values(text: str) -> list[float]:
    return [float(v) for v in re.findall(r"q_\{M\d\} = ([-\d.]+)", text)]


def _remove_one(row, index):
    r = list(row)
    assert r[index] == 0.0, "a reading may insert only a zero"
    del r[index]
    return r


A1, B1 = bmatrices(EX1_STATE)
(C1,) = bmatrices(EX1_OUTPUT)


def test_the_parser_reads_the_printed_shapes():
    assert [len(r) for r in A1] == [8, 8, 8, 8, 8, 8, 7, 8]  # row 7 lost an entry
    assert [len(r) for r in B1] == [2, 2, 2, 1, 1, 1, 1, 1, 1, 1]  # a ragged column
    assert [len(r) for r in C1] == [7, 8]  # row 1 lost an entry


@pytest.mark.parametrize("a_row7", list(A_ROW7))
def test_missile_A_is_the_printed_matrix(a_row7):
    A = missile(a_row7=a_row7).A
    assert A.shape == (8, 8)
    for i in (0, 1, 2, 3, 4, 5, 7):  # the complete printed rows, every entry
        np.testing.assert_array_equal(A[i], A1[i], err_msg=f"row {i + 1} of A")
    # row 7: the reading inserts one zero, at the 8th place (symmetric) or the 7th (shifted)
    where = {"symmetric": 7, "shifted": 6}[a_row7]
    assert _remove_one(A[6], where) == A1[6]


@pytest.mark.parametrize("b", ["printed", "positive"])
def test_missile_B_is_the_printed_column(b):
    B = missile(b=b).B
    assert B.shape == (8, 2)
    flat = [v for r in B1 for v in r]
    np.testing.assert_array_equal(B[:3], B1[:3])  # the three complete printed rows
    sign = 1.0 if b == "printed" else -1.0  # the "positive" contrast flips the printed -1s
    # the 7 trailing printed scalars are rows 7, 8 read in order (rows 4-6 lost a zero each)
    np.testing.assert_array_equal(B[6:].ravel(), sign * np.array(flat[-4:]))
    np.testing.assert_array_equal(B[3:6], 0.0)
    assert all(v == 0.0 for v in flat[6:9])


@pytest.mark.parametrize("c_row1", list(C_ROW1))
def test_missile_C_is_the_printed_matrix(c_row1):
    C = missile(c_row1=c_row1).C
    np.testing.assert_array_equal(C[1], C1[1])
    where = {"append": 7, "shifted": 1}[c_row1]
    assert _remove_one(C[0], where) == C1[0]


@pytest.mark.parametrize("d_i", list(D_I))
def test_missile_settings_are_the_printed_ones(d_i):
    ex = missile(d_i=d_i)
    di_printed, do_printed = bmatrices(EX1_SETTINGS)
    where = {"leading": 0, "trailing": 7}[d_i]
    assert _remove_one(ex.d_i, where) == di_printed[0]
    np.testing.assert_array_equal(ex.d_o, do_printed[0])
    q1, q2, q3, q4 = q_values(EX1_SETTINGS)
    np.testing.assert_array_equal(ex.A_M, [[0, q1, 0, 0], [-q1, 0, 0, 0], [0, 0, 0, q2], [0, 0, -q2, 0]])
    np.testing.assert_array_equal(ex.C_M, [[0, q3, 0, 0], [0, 0, q4, 0]])
    np.testing.assert_array_equal(ex.x_M0, [0, 1, 0, 1])
    # H1 = H2 = 0.5 I, every Gamma = I_2, gamma_I = 1
    np.testing.assert_array_equal(ex.H1, 0.5 * np.eye(2))
    np.testing.assert_array_equal(ex.H2, 0.5 * np.eye(2))
    assert ex.Gamma == 1.0 and ex.gamma_I == 1.0


def test_unstable_example_is_the_printed_one():
    A2, B2 = bmatrices(EX2_STATE)
    (C2,) = bmatrices(EX2_OUTPUT)
    ex = unstable()
    np.testing.assert_array_equal(ex.A, A2)
    np.testing.assert_array_equal(ex.B, B2)
    # C: the two complete printed rows are the contrast reading; the default is rows of I
    np.testing.assert_array_equal(unstable(c="printed-rows-2-3").C, C2[1:])
    np.testing.assert_array_equal(ex.C[1], C2[1])
    np.testing.assert_array_equal(ex.C[0][:3], C2[0])
    u_m, d_i, d_o = bmatrices(EX2_SETTINGS)
    np.testing.assert_array_equal(ex.u_M, u_m[0])
    np.testing.assert_array_equal(ex.d_i, d_i[0])
    np.testing.assert_array_equal(ex.d_o, d_o[0])
    q1, q2, q3, q4 = q_values(EX2_SETTINGS)
    np.testing.assert_array_equal(ex.A_M, [[0, q1, 0, 0], [-q1, 0, 0, 0], [0, 0, 0, q2], [0, 0, -q2, 0]])
    np.testing.assert_array_equal(ex.C_M, [[0, q3, 0, 0], [0, 0, q4, 0]])
    np.testing.assert_array_equal(ex.H1, np.eye(2))
    np.testing.assert_array_equal(ex.H2, np.zeros((2, 2)))


@pytest.mark.parametrize("which", ["missile", "unstable"])
def test_the_engine_plant_has_the_printed_dynamics(which):
    """The registry's engine plant (the bias state appended): ``dx = A x + B u + d_i`` and
    ``y = C x + d_o`` with the typed matrices, at random states and inputs."""
    if which == "missile":
        ex = missile()
        A = np.array([r if len(r) == 8 else [*r, 0.0] for r in A1])  # the default reading of row 7
        B = np.zeros((8, 2))
        B[6, 0] = B[7, 1] = -1.0
        C = np.array([C1[0] + [0.0], C1[1]])
        d_i = np.array([0.0] + bmatrices(EX1_SETTINGS)[0][0])
        d_o = np.array(bmatrices(EX1_SETTINGS)[1][0])
    else:
        ex = unstable()
        A2, B2 = bmatrices(EX2_STATE)
        A, B = np.array(A2), np.array(B2)
        C = np.array([[1.0, 0, 0, 0], [0, 1.0, 0, 0]])
        _, di, do = bmatrices(EX2_SETTINGS)
        d_i, d_o = np.array(di[0]), np.array(do[0])
    plant = system_of(ex, which)
    n, m = B.shape
    rng = np.random.default_rng(9)
    for _ in range(5):
        x = np.append(rng.normal(size=n), 1.0)  # the bias state is 1
        u = rng.normal(size=m)
        uc = np.array([u[j] for j, _ in plant.channels])
        dx = np.zeros(n + 1)
        plant.deriv(x, uc, np.zeros(0), plant.params, dx)
        np.testing.assert_allclose(dx[:n], A @ x[:n] + B @ u + d_i, rtol=1e-13, atol=1e-12)
        assert dx[n] == 0.0
        y = np.zeros(m)
        plant.output(x, uc, plant.params, y)
        np.testing.assert_allclose(y, C @ x[:n] + d_o, rtol=1e-13, atol=1e-12)
