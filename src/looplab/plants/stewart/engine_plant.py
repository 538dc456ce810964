"""The platform with ideal force legs as an engine plant (``looplab simulate stewart``): the
13-body dynamics of :mod:`.dynamics` written once more as a kernel (scalar loops, the subset
numba compiles), states ``q`` (pose) and ``nu`` (twist), inputs the six leg forces (N), outputs
the six leg lengths (m). ``tests/test_ch05_engine.py`` holds the kernel to
:meth:`Dynamics.accel` and :func:`rates_from_twist`.

The hydraulic legs and the PDGC (which needs the forward kinematics every period) run in the
study's own loop (:mod:`.simulate`), not here.
"""

from __future__ import annotations

import math

import numpy as np

from ...core.kernel import kernel
from ...core.layout import entries, layout
from ...core.layout import pack as pack_layout  # pack() below is this plant's, imported by tests
from ...engine.system import SystemPlant
from .kinematics import Geometry
from .params import StewartParams

#: the packed parameters: the upper joints A_k in {B} and the lower joints B_k in {L}
#: (``ax1 ay1 az1 ... az6``, ``bx1 ... bz6``: :class:`Geometry`'s rows), the platform's mass and
#: principal inertias (the payload factor applied), a leg's tube and rod masses and centres of
#: mass, its transverse inertia I_t + I_u, and gravity
P = layout(
    "StewartVector",
    [f"{ab}{c}{k}" for ab in "ab" for k in range(1, 7) for c in "xyz"]
    + ["mass", "ixx", "iyy", "izz", "m_t", "m_u", "e_t", "e_u", "il", "g"],
)
N_P = len(P)


@kernel
def _rotation(q):
    """Eq. 2's R as a row-major 9-tuple (the engine's kernels allocate no arrays)."""
    c4, s4 = math.cos(q[3]), math.sin(q[3])
    c5, s5 = math.cos(q[4]), math.sin(q[4])
    c6, s6 = math.cos(q[5]), math.sin(q[5])
    return (
        c5 * c6,
        c6 * s5 * s4 - s6 * c4,
        s6 * s4 + c6 * s5 * c4,
        s6 * c5,
        c6 * c4 + s6 * s5 * s4,
        s6 * s5 * c4 - c6 * s4,
        -s5,
        c5 * s4,
        c5 * c4,
    )


@kernel
def _inv3(a):
    """The inverse of a 3x3 matrix given and returned as row-major 9-tuples (cofactors)."""
    c00 = a[4] * a[8] - a[5] * a[7]
    c01 = a[5] * a[6] - a[3] * a[8]
    c02 = a[3] * a[7] - a[4] * a[6]
    det = a[0] * c00 + a[1] * c01 + a[2] * c02
    return (
        c00 / det,
        (a[2] * a[7] - a[1] * a[8]) / det,
        (a[1] * a[5] - a[2] * a[4]) / det,
        c01 / det,
        (a[0] * a[8] - a[2] * a[6]) / det,
        (a[2] * a[3] - a[0] * a[5]) / det,
        c02 / det,
        (a[1] * a[6] - a[0] * a[7]) / det,
        (a[0] * a[4] - a[1] * a[3]) / det,
    )


@kernel
def _mm3(a, b):
    """``a @ b`` of row-major 9-tuples."""
    return (
        a[0] * b[0] + a[1] * b[3] + a[2] * b[6],
        a[0] * b[1] + a[1] * b[4] + a[2] * b[7],
        a[0] * b[2] + a[1] * b[5] + a[2] * b[8],
        a[3] * b[0] + a[4] * b[3] + a[5] * b[6],
        a[3] * b[1] + a[4] * b[4] + a[5] * b[7],
        a[3] * b[2] + a[4] * b[5] + a[5] * b[8],
        a[6] * b[0] + a[7] * b[3] + a[8] * b[6],
        a[6] * b[1] + a[7] * b[4] + a[8] * b[7],
        a[6] * b[2] + a[7] * b[5] + a[8] * b[8],
    )


@kernel
def _t3(a):
    """The transpose of a row-major 9-tuple."""
    return (a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8])


@kernel
def _mv3(a, v0, v1, v2):
    return (
        a[0] * v0 + a[1] * v1 + a[2] * v2,
        a[3] * v0 + a[4] * v1 + a[5] * v2,
        a[6] * v0 + a[7] * v1 + a[8] * v2,
    )


@kernel
def force_leg_deriv(x, uc, w, p, dx):
    """``x = (q, nu)``; ``uc`` the leg forces. Platform (Appendix A) plus the legs (Appendix B,
    the closed forms of :mod:`.dynamics`). ``M*`` is kept as its 3x3 blocks
    ``[[A, B], [B^T, D]]`` (scalars: the engine's kernels allocate nothing) and solved by the
    Schur complement."""
    R = _rotation(x)
    m = p[P.mass]
    g = p[P.g]
    ixx, iyy, izz = p[P.ixx], p[P.iyy], p[P.izz]
    # I_L = R I_p R^T (symmetric)
    d00 = R[0] * ixx * R[0] + R[1] * iyy * R[1] + R[2] * izz * R[2]
    d01 = R[0] * ixx * R[3] + R[1] * iyy * R[4] + R[2] * izz * R[5]
    d02 = R[0] * ixx * R[6] + R[1] * iyy * R[7] + R[2] * izz * R[8]
    d11 = R[3] * ixx * R[3] + R[4] * iyy * R[4] + R[5] * izz * R[5]
    d12 = R[3] * ixx * R[6] + R[4] * iyy * R[7] + R[5] * izz * R[8]
    d22 = R[6] * ixx * R[6] + R[7] * iyy * R[7] + R[8] * izz * R[8]
    w0, w1, w2 = x[9], x[10], x[11]
    Iw0 = d00 * w0 + d01 * w1 + d02 * w2
    Iw1 = d01 * w0 + d11 * w1 + d12 * w2
    Iw2 = d02 * w0 + d12 * w1 + d22 * w2
    a00, a01, a02, a11, a12, a22 = m, 0.0, 0.0, m, 0.0, m
    b00, b01, b02, b10, b11, b12, b20, b21, b22 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    f0, f1, f2 = 0.0, 0.0, -m * g
    t0 = -(w1 * Iw2 - w2 * Iw1)
    t1 = -(w2 * Iw0 - w0 * Iw2)
    t2 = -(w0 * Iw1 - w1 * Iw0)
    mt, mu, et, eu, il = p[P.m_t], p[P.m_u], p[P.e_t], p[P.e_u], p[P.il]
    legs = mt != 0.0 or mu != 0.0 or il != 0.0
    for k in range(6):
        r0 = R[0] * p[P.ax1 + 3 * k] + R[1] * p[P.ay1 + 3 * k] + R[2] * p[P.az1 + 3 * k]
        r1 = R[3] * p[P.ax1 + 3 * k] + R[4] * p[P.ay1 + 3 * k] + R[5] * p[P.az1 + 3 * k]
        r2 = R[6] * p[P.ax1 + 3 * k] + R[7] * p[P.ay1 + 3 * k] + R[8] * p[P.az1 + 3 * k]
        L0 = r0 + x[0] - p[P.bx1 + 3 * k]
        L1 = r1 + x[1] - p[P.by1 + 3 * k]
        L2 = r2 + x[2] - p[P.bz1 + 3 * k]
        ln = math.sqrt(L0 * L0 + L1 * L1 + L2 * L2)
        n0, n1, n2 = L0 / ln, L1 / ln, L2 / ln
        # the leg's force on the platform: the command along n (J_l^T F)
        fc = uc[k]
        f0 += n0 * fc
        f1 += n1 * fc
        f2 += n2 * fc
        t0 += (r1 * n2 - r2 * n1) * fc
        t1 += (r2 * n0 - r0 * n2) * fc
        t2 += (r0 * n1 - r1 * n0) * fc
        if not legs:
            continue
        # upper joint's velocity and (at nudot = 0) acceleration
        c0 = w1 * r2 - w2 * r1
        c1 = w2 * r0 - w0 * r2
        c2 = w0 * r1 - w1 * r0
        va0, va1, va2 = x[6] + c0, x[7] + c1, x[8] + c2
        La0 = w1 * c2 - w2 * c1
        La1 = w2 * c0 - w0 * c2
        La2 = w0 * c1 - w1 * c0
        ld = n0 * va0 + n1 * va1 + n2 * va2
        nd0 = (va0 - ld * n0) / ln
        nd1 = (va1 - ld * n1) / ln
        nd2 = (va2 - ld * n2) / ln
        ldd = nd0 * va0 + nd1 * va1 + nd2 * va2 + n0 * La0 + n1 * La1 + n2 * La2
        ndd0 = (La0 - ldd * n0 - 2.0 * ld * nd0) / ln
        ndd1 = (La1 - ldd * n1 - 2.0 * ld * nd1) / ln
        ndd2 = (La2 - ldd * n2 - 2.0 * ld * nd2) / ln
        # Kane's J^T m a of the tube, the rod and the leg's turning, less gravity, at the joint
        at0, at1, at2 = mt * et * ndd0, mt * et * ndd1, mt * et * ndd2 + mt * g
        au0 = mu * (ldd * n0 + 2.0 * ld * nd0 + (ln - eu) * ndd0)
        au1 = mu * (ldd * n1 + 2.0 * ld * nd1 + (ln - eu) * ndd1)
        au2 = mu * (ldd * n2 + 2.0 * ld * nd2 + (ln - eu) * ndd2 + g)
        nat = n0 * at0 + n1 * at1 + n2 * at2
        nau = n0 * au0 + n1 * au1 + n2 * au2
        kt = et / ln
        ku = (ln - eu) / ln
        al0 = n1 * ndd2 - n2 * ndd1  # alpha = n x ndd
        al1 = n2 * ndd0 - n0 * ndd2
        al2 = n0 * ndd1 - n1 * ndd0
        q0 = kt * (at0 - nat * n0) + ku * (au0 - nau * n0) + nau * n0 + il * (al1 * n2 - al2 * n1) / ln
        q1 = kt * (at1 - nat * n1) + ku * (au1 - nau * n1) + nau * n1 + il * (al2 * n0 - al0 * n2) / ln
        q2 = kt * (at2 - nat * n2) + ku * (au2 - nau * n2) + nau * n2 + il * (al0 * n1 - al1 * n0) / ln
        f0 -= q0
        f1 -= q1
        f2 -= q2
        t0 -= r1 * q2 - r2 * q1
        t1 -= r2 * q0 - r0 * q2
        t2 -= r0 * q1 - r1 * q0
        # the leg's mass matrix J_a^T M_leg J_a, J_a = [I, -skew(r)], M_leg = kk P + mu n n^T
        kk = (mt * et * et + mu * (ln - eu) * (ln - eu) + il) / (ln * ln)
        e = mu - kk
        m00, m01, m02 = kk + e * n0 * n0, e * n0 * n1, e * n0 * n2
        m11, m12, m22 = kk + e * n1 * n1, e * n1 * n2, kk + e * n2 * n2
        a00 += m00
        a01 += m01
        a02 += m02
        a11 += m11
        a12 += m12
        a22 += m22
        # B = M_leg skew(r)^T; D = skew(r) M_leg skew(r)^T = skew(r) B
        e00 = -r2 * m01 + r1 * m02
        e01 = r2 * m00 - r0 * m02
        e02 = -r1 * m00 + r0 * m01
        e10 = -r2 * m11 + r1 * m12
        e11 = r2 * m01 - r0 * m12
        e12 = -r1 * m01 + r0 * m11
        e20 = -r2 * m12 + r1 * m22
        e21 = r2 * m02 - r0 * m22
        e22 = -r1 * m02 + r0 * m12
        b00 += e00
        b01 += e01
        b02 += e02
        b10 += e10
        b11 += e11
        b12 += e12
        b20 += e20
        b21 += e21
        b22 += e22
        d00 += -r2 * e10 + r1 * e20
        d01 += -r2 * e11 + r1 * e21
        d02 += -r2 * e12 + r1 * e22
        d11 += r2 * e01 - r0 * e21
        d12 += r2 * e02 - r0 * e22
        d22 += -r1 * e02 + r0 * e12
    A = (a00, a01, a02, a01, a11, a12, a02, a12, a22)
    B = (b00, b01, b02, b10, b11, b12, b20, b21, b22)
    D = (d00, d01, d02, d01, d11, d12, d02, d12, d22)
    Ai = _inv3(A)
    Bt = _t3(B)
    AiB = _mm3(Ai, B)
    S = _mm3(Bt, AiB)
    Sc = (
        D[0] - S[0],
        D[1] - S[1],
        D[2] - S[2],
        D[3] - S[3],
        D[4] - S[4],
        D[5] - S[5],
        D[6] - S[6],
        D[7] - S[7],
        D[8] - S[8],
    )
    y0, y1, y2 = _mv3(Ai, f0, f1, f2)
    u0, u1, u2 = _mv3(Bt, y0, y1, y2)
    al0, al1, al2 = _mv3(_inv3(Sc), t0 - u0, t1 - u1, t2 - u2)
    v0, v1, v2 = _mv3(B, al0, al1, al2)
    ac0, ac1, ac2 = _mv3(Ai, f0 - v0, f1 - v1, f2 - v2)
    ct, st = math.cos(x[4]), math.sin(x[4])
    cp, sp = math.cos(x[5]), math.sin(x[5])
    phid = (cp * w0 + sp * w1) / ct
    dx[0] = x[6]
    dx[1] = x[7]
    dx[2] = x[8]
    dx[3] = phid
    dx[4] = -sp * w0 + cp * w1
    dx[5] = w2 + st * phid
    dx[6] = ac0
    dx[7] = ac1
    dx[8] = ac2
    dx[9] = al0
    dx[10] = al1
    dx[11] = al2


@kernel
def force_leg_output(x, uc, p, y):
    """The six leg lengths (Eq. 1)."""
    R = _rotation(x)
    for k in range(6):
        s = 0.0
        for i in range(3):
            li = (
                R[3 * i] * p[P.ax1 + 3 * k]
                + R[3 * i + 1] * p[P.ay1 + 3 * k]
                + R[3 * i + 2] * p[P.az1 + 3 * k]
                + x[i]
                - p[P.bx1 + 3 * k + i]
            )
            s += li * li
        y[k] = math.sqrt(s)


def pack(p: StewartParams) -> np.ndarray:
    """:data:`P` of ``p``: the joints from :class:`Geometry`, the rest from ``p`` (gravity its
    field, the others its derived properties)."""
    geo = Geometry(p)
    joints = dict(zip(entries(P), [*geo.A.ravel(), *geo.B.ravel()]))  # the first 36 entries, row by row
    ixx, iyy, izz = p.inertia
    return pack_layout(
        P,
        p,
        **joints,
        mass=p.mass,
        ixx=ixx,
        iyy=iyy,
        izz=izz,
        m_t=p.m_t,
        m_u=p.m_u,
        e_t=p.e_t,
        e_u=p.e_u,
        il=p.I_t + p.I_u,
    )


LEGS = tuple(f"l{i + 1}" for i in range(6))
FORCES = tuple(f"F{i + 1}" for i in range(6))
STATES = ("surge", "sway", "heave", "roll", "pitch", "yaw", "v_x", "v_y", "v_z", "w_x", "w_y", "w_z")


def force_leg_plant(p: StewartParams = StewartParams(), f_max: float = 1e5) -> SystemPlant:
    """The engine plant: at rest at home, the legs' forces limited to ``+-f_max`` N."""
    units = {"time": "s", **{n: "m" for n in LEGS}, **{n: "N" for n in FORCES}}
    units.update({s: ("m" if i < 3 else "rad" if i < 6 else "m/s" if i < 9 else "rad/s") for i, s in enumerate(STATES)})
    return SystemPlant(
        force_leg_deriv,
        force_leg_output,
        pack(p),
        np.zeros(12),
        states=STATES,
        inputs=FORCES,
        outputs=LEGS,
        u_min=(-f_max,) * 6,
        u_max=(f_max,) * 6,
        units=units,
        name="stewart",
    )
