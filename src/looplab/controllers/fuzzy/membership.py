"""Membership functions as kernels: triangular, trapezoidal and Gaussian.

Each term is five numbers, the layout :data:`T` ``(kind, a, b, c, d)``; the formulas are scikit-fuzzy's
(``trimf``, ``trapmf``, ``gaussmf``), so a term built here and the same term sampled by
scikit-fuzzy agree at every point:

* ``MF_TRI`` (a <= b <= c): ``(x - a)/(b - a)`` on (a, b), 1 at b, ``(c - x)/(c - b)`` on
  (b, c), 0 elsewhere; a == b or b == c gives a shoulder;
* ``MF_TRAP`` (a <= b <= c <= d): rises on (a, b), 1 on [b, c], falls on (c, d), 0 outside;
* ``MF_GAUSS``: ``exp(-(x - a)^2 / (2 b^2))`` (a the mean, b the standard deviation > 0).

Written by hand (not called from scikit-fuzzy) because they run inside the compiled loop
and on a board: plain arithmetic over floats, ``math`` only.
"""

from __future__ import annotations

import math

from ...core.kernel import kernel
from ...core.layout import layout

MF_TRI, MF_TRAP, MF_GAUSS = 0, 1, 2
#: a packed term: its kind (``MF_*``) and four parameters (a triangle leaves ``d`` unused, a
#: Gaussian ``c`` and ``d``)
T = layout("TermRecord", "kind a b c d")
#: numbers per term
N_TERM = len(T)
KINDS = {"tri": MF_TRI, "trap": MF_TRAP, "gauss": MF_GAUSS}


@kernel
def tri_value(x, a, b, c):
    """Triangle (a, b, c) at ``x`` (scikit-fuzzy's ``trimf``)."""
    if x == b:
        return 1.0
    if a < x < b:
        return (x - a) / (b - a)
    if b < x < c:
        return (c - x) / (c - b)
    return 0.0


@kernel
def trap_value(x, a, b, c, d):
    """Trapezoid (a, b, c, d) at ``x`` (scikit-fuzzy's ``trapmf``)."""
    if x < a or x > d:
        return 0.0
    if x <= b:
        return tri_value(x, a, b, b)
    if x >= c:
        return tri_value(x, c, c, d)
    return 1.0


@kernel
def mf_at(p, o, x):
    """Membership of ``x`` in the term packed at ``p[o:o + N_TERM]`` (layout :data:`T`)."""
    kind = int(p[o + T.kind])
    a = p[o + T.a]
    b = p[o + T.b]
    if kind == MF_TRI:
        return tri_value(x, a, b, p[o + T.c])
    if kind == MF_TRAP:
        return trap_value(x, a, b, p[o + T.c], p[o + T.d])
    z = x - a
    return math.exp(-(z * z) / (2.0 * b * b))
