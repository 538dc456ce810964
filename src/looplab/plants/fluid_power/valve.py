"""4/3 proportional and servo valves: four control edges, the lap, the dead zone.

**Flow** (Jelali & Kroll 2003, Eqs. 4.2-4.3, all edges alike). The spool position ``x`` is
normalised to [-1, 1]; the lap ``lap`` is a fraction of the stroke, > 0 underlapped, < 0
overlapped (a closed centre with a dead band ``|x| <= -lap``), 0 critically lapped. Each edge's
opening is ``max(+-x + lap, 0)``::

    Q_A = C_v [ max( x + lap, 0) r(p_S - p_A) - max(-x + lap, 0) r(p_A - p_T) ]   into chamber A
    Q_B = C_v [ max(-x + lap, 0) r(p_S - p_B) - max( x + lap, 0) r(p_B - p_T) ]   into chamber B

with ``r`` the (smoothed) signed root of :mod:`.orifice`. **Per control edge**
(:func:`valve_flow_a_edges`, :func:`valve_flow_b_edges`): each edge its own lap, ``lap_pa`` for
P->A, ``lap_at`` A->T, ``lap_pb`` P->B, ``lap_bt`` B->T (a ground spool's edges differ by its
tolerances, and a valve may be underlapped to tank only); :func:`valve_flow_a` is the case of
one lap for all four. **The coefficient** from the data
sheet: the nominal flow ``Q_N`` at full signal through one edge at ``dp_N`` per edge, so
``C_v = Q_N / ((1 + lap) sqrt(dp_N))`` (the opening at full signal is ``1 + lap``).

**Dead zone (the book's ch. 10, Eq. 1)**: ``D[u] = m (u - d)`` above ``d``, 0 on ``[-d, d]``,
``m (u + d)`` below ``-d``; its inverse ``u = v / m + d sign(v)`` (0 at 0) gives back ``v``
exactly for every ``v != 0``, and ``D^-1(D(u)) = u`` exactly for ``|u| > d``. An overlapped
valve at no load is this dead zone with ``d = -lap`` (in spool units).
"""

from __future__ import annotations

import math

from ...core.kernel import kernel
from .orifice import sqrt_signed_smooth


def edge_coefficient(q_nom: float, dp_nom: float, lap: float = 0.0) -> float:
    """``C_v`` (m^3/s per sqrt(Pa)) of an edge: nominal flow ``q_nom`` at full signal and
    ``dp_nom`` per edge (module docstring)."""
    if not (q_nom > 0 and dp_nom > 0 and -1.0 < lap < 1.0):
        raise ValueError(f"valve: q_nom={q_nom!r}, dp_nom={dp_nom!r} must be > 0 and lap={lap!r} in (-1, 1)")
    return q_nom / ((1.0 + lap) * math.sqrt(dp_nom))


@kernel
def valve_flow_a_edges(x, lap_pa, lap_at, cv, ps, pt, pa, dp_lin):
    """``Q_A``, into chamber A, at spool position ``x`` (clipped to [-1, 1]), the edges P->A and
    A->T lapped by ``lap_pa`` and ``lap_at`` (module docstring)."""
    x = min(max(x, -1.0), 1.0)
    return cv * (
        max(x + lap_pa, 0.0) * sqrt_signed_smooth(ps - pa, dp_lin)
        - max(-x + lap_at, 0.0) * sqrt_signed_smooth(pa - pt, dp_lin)
    )


@kernel
def valve_flow_b_edges(x, lap_pb, lap_bt, cv, ps, pt, pb, dp_lin):
    """``Q_B``, into chamber B, the edges P->B and B->T lapped by ``lap_pb`` and ``lap_bt``."""
    x = min(max(x, -1.0), 1.0)
    return cv * (
        max(-x + lap_pb, 0.0) * sqrt_signed_smooth(ps - pb, dp_lin)
        - max(x + lap_bt, 0.0) * sqrt_signed_smooth(pb - pt, dp_lin)
    )


@kernel
def valve_flow_a(x, lap, cv, ps, pt, pa, dp_lin):
    """``Q_A``, into chamber A, at spool position ``x`` (clipped to [-1, 1]); module docstring."""
    return valve_flow_a_edges(x, lap, lap, cv, ps, pt, pa, dp_lin)


@kernel
def valve_flow_b(x, lap, cv, ps, pt, pb, dp_lin):
    """``Q_B``, into chamber B, at spool position ``x`` (clipped to [-1, 1]); module docstring."""
    return valve_flow_b_edges(x, lap, lap, cv, ps, pt, pb, dp_lin)


@kernel
def dead_zone(u, d, m):
    """Eq. 1 of the book's ch. 10: ``m (u - d)``, 0 on ``[-d, d]``, ``m (u + d)``."""
    if u > d:
        return m * (u - d)
    if u < -d:
        return m * (u + d)
    return 0.0


@kernel
def dead_zone_inverse(v, d, m):
    """The right inverse of :func:`dead_zone`: ``v / m + d sign(v)``, 0 at 0."""
    if v > 0.0:
        return v / m + d
    if v < 0.0:
        return v / m - d
    return 0.0


def critical_flow_coefficients(cv: float, x0: float, ps: float, pl0: float, lap: float = 0.0) -> tuple[float, float]:
    """``(K_q, K_c)`` of a symmetric valve on a symmetric load, tank at 0, at spool ``x0 >= 0``
    (its opening ``a = x0 + lap > 0``) and load pressure ``pl0`` (Merritt's coefficients,
    per spool unit): each edge then drops ``(p_S - p_L)/2``, so ``Q_L = C_v a sqrt((p_S - p_L)/2)``,
    ``K_q = dQ_L/dx = C_v sqrt((p_S - p_L0)/2)``, ``K_c = -dQ_L/dp_L = C_v a / (4 sqrt((p_S - p_L0)/2))``."""
    a = x0 + lap
    if not (ps > pl0 and a > 0):
        raise ValueError(f"flow coefficients: need p_S > p_L0 and an open edge (x0 + lap = {a!r} > 0)")
    r = math.sqrt((ps - pl0) / 2.0)
    return cv * r, cv * a / (4.0 * r)
