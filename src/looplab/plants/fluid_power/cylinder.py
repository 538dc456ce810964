"""Hydraulic cylinders: chamber pressures under the bulk modulus, friction, end stops, and the
hydraulic natural frequency and damping of the linearised valve-cylinder.

**Chambers** (asymmetric or symmetric; piston at ``y`` in [0, stroke], A the piston side)::

    V_A = V_A0 + A_A y,          V_B = V_B0 + A_B (stroke - y)
    dp_A/dt = beta / V_A (Q_A - A_A v - C_i (p_A - p_B))
    dp_B/dt = beta / V_B (Q_B + A_B v + C_i (p_A - p_B))

**Friction**: viscous ``B v`` plus Coulomb ``F_C`` with the Stribeck rise to ``F_S`` at rest,
``(F_C + (F_S - F_C) exp(-(v / v_S)^2)) tanh(v / v_eps)``: the sign smoothed over ``v_eps`` so
the model stays a smooth ODE for the stiff integrator; ``v_S <= 0``: no Stribeck rise (``F_C`` alone).

**End stops**: beyond either end a stiff spring and damper push back, acting only while the
piston is past the end (``k_s`` depth, ``c_s`` the velocity into the stop).

**Linearised** about a centred piston (Merritt 1967, symmetric cylinder, total volume V_t)::

    omega_h = sqrt(4 beta A^2 / (V_t M))       (asymmetric: sqrt(beta/M (A_A^2/V_A + A_B^2/V_B)))
    zeta_h  = (K_c + C_tp)/A sqrt(beta M / V_t) + B/(4 A) sqrt(V_t / (beta M))
"""

from __future__ import annotations

import math

from ...core.kernel import kernel


@kernel
def chamber_rate_a(y, v, pa, pb, qa, aa, va0, beta, ci):
    """``dp_A/dt`` (module docstring)."""
    return beta / (va0 + aa * y) * (qa - aa * v - ci * (pa - pb))


@kernel
def chamber_rate_b(y, v, pa, pb, qb, ab, vb0, stroke, beta, ci):
    """``dp_B/dt`` (module docstring)."""
    return beta / (vb0 + ab * (stroke - y)) * (qb + ab * v + ci * (pa - pb))


@kernel
def friction_force(v, b, fc, fs, vs, veps):
    """Viscous, Coulomb and Stribeck friction, N, opposing ``v`` (module docstring)."""
    f = b * v
    if fc != 0.0 or fs != 0.0:
        st = fc
        if vs > 0.0:
            st = fc + (fs - fc) * math.exp(-((v / vs) ** 2))
        f += st * math.tanh(v / veps)
    return f


@kernel
def end_stop_force(y, v, stroke, ks, cs):
    """The end stops' push, N (positive: towards + y), while the piston is past an end."""
    if y < 0.0:
        f = -ks * y
        if v < 0.0:
            f -= cs * v
        return f
    if y > stroke:
        f = -ks * (y - stroke)
        if v > 0.0:
            f -= cs * v
        return f
    return 0.0


def natural_frequency(beta: float, mass: float, aa: float, ab: float, va: float, vb: float) -> float:
    """``omega_h`` (rad/s) of the two oil springs ``beta A^2 / V`` on the mass: the symmetric
    formula ``sqrt(4 beta A^2 / (V_t M))`` when ``aa == ab`` and ``va == vb == V_t/2``."""
    return math.sqrt(beta / mass * (aa * aa / va + ab * ab / vb))


def hydraulic_damping(beta: float, mass: float, area: float, vt: float, kce: float, b: float) -> float:
    """``zeta_h`` of the symmetric valve-cylinder (module docstring); ``kce = K_c + C_tp``."""
    return kce / area * math.sqrt(beta * mass / vt) + b / (4.0 * area) * math.sqrt(vt / (beta * mass))
