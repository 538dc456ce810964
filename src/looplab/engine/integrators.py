"""The integrators of the general loop (:mod:`looplab.engine.mimo_loop`), one step of every lane.

Each is a kernel ``integ(deriv, x, uc, w, p, dt, live, ws, jac, piv)``: ``deriv(x, uc, w, p,
dx)`` the plant's slope (of a discrete plant: its next state), ``x`` (lanes, nx) the states,
``live`` which lanes still run, ``ws`` (6, lanes, nx) the stages' scratch, and ``jac``
(lanes, nx + 1, nx) and ``piv`` (lanes, nx + 2) what the Rosenbrock method keeps between
steps (its Jacobian's factors and their bookkeeping; the others ignore them).

Written by hand because they run inside the compiled loop, per lane and inner step; the
tests compare them with scipy's ``solve_ivp`` and with exact solutions.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.kernel import kernel

METHODS = ("euler", "rk4", "rosenbrock", "discrete")
M_EULER, M_RK4, M_ROS, M_DISCRETE = 0.0, 1.0, 2.0, 3.0

# Rosenbrock ROS2 (Verwer, Spee, Blom and Hundsdorfer 1999): L-stable, order 2
ROS_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)


@kernel
def integrator_scratch(nl, nx, jevery):
    """The arrays every integrator is handed, for ``nl`` lanes of ``nx`` states: ``ws`` the
    stages' scratch, ``jac`` and ``piv`` what the Rosenbrock method keeps between steps, with
    ``piv[l, nx]`` its Jacobian's reuse count ``jevery`` (``Run.jacobian_every``). Here, by the
    integrators, so that their layout is this module's business alone."""
    ws = np.zeros((6, nl, nx))
    jac = np.zeros((nl, nx + 1, nx))
    piv = np.zeros((nl, nx + 2), dtype=np.int64)
    for l in range(nl):
        piv[l, nx] = jevery
    return ws, jac, piv


@kernel
def discrete_lanes(deriv, x, uc, w, pp, dt, live, ws, jac, piv):
    """One sample of a discrete plant for every live lane: ``x <- deriv(x, ...)``."""
    k1 = ws[0]
    for l in range(x.shape[0]):
        if live[l]:
            deriv(x[l], uc[l], w[l], pp[l], k1[l])
            for i in range(x.shape[1]):
                x[l, i] = k1[l, i]


@kernel
def euler_lanes(deriv, x, uc, w, pp, dt, live, ws, jac, piv):
    """Explicit Euler over ``dt`` for every live lane."""
    k1 = ws[0]
    for l in range(x.shape[0]):
        if live[l]:
            deriv(x[l], uc[l], w[l], pp[l], k1[l])
            for i in range(x.shape[1]):
                x[l, i] += dt * k1[l, i]


@kernel
def rk4_lanes(deriv, x, uc, w, pp, dt, live, ws, jac, piv):
    """Classical RK4 over ``dt`` for every live lane, stage by stage across the lanes (so
    that their independent slopes overlap). ``ws`` (6, lanes, nx): slopes and stage state.

    Written out stage by stage, as the flagship's tuned loop is (:func:`looplab.engine.loop.rk4`):
    four call sites of ``deriv`` (each inlined), stage 1 on ``x`` itself, and the stage states
    of all lanes formed in one loop each (a stopped lane's stage state is scratch: its slope is
    not evaluated and its state not updated). Against one call site in a loop over the stages:
    the flagship on the general engine 3919 -> 3139 native instructions per controller period,
    Wood-Berry's batch 22787 -> 18821 (``benchmarks/general_engine_instructions.py``); the same
    arithmetic, so the same bits."""
    nl = x.shape[0]
    nx = x.shape[1]
    k1, k2, k3, k4, xt = ws[0], ws[1], ws[2], ws[3], ws[4]
    for l in range(nl):
        if live[l]:
            deriv(x[l], uc[l], w[l], pp[l], k1[l])
    for l in range(nl):
        for i in range(nx):
            xt[l, i] = x[l, i] + 0.5 * dt * k1[l, i]
    for l in range(nl):
        if live[l]:
            deriv(xt[l], uc[l], w[l], pp[l], k2[l])
    for l in range(nl):
        for i in range(nx):
            xt[l, i] = x[l, i] + 0.5 * dt * k2[l, i]
    for l in range(nl):
        if live[l]:
            deriv(xt[l], uc[l], w[l], pp[l], k3[l])
    for l in range(nl):
        for i in range(nx):
            xt[l, i] = x[l, i] + dt * k3[l, i]
    for l in range(nl):
        if live[l]:
            deriv(xt[l], uc[l], w[l], pp[l], k4[l])
    c = dt / 6.0
    for l in range(nl):
        if live[l]:
            for i in range(nx):
                x[l, i] += c * (k1[l, i] + 2.0 * k2[l, i] + 2.0 * k3[l, i] + k4[l, i])


@kernel
def rosenbrock_lanes(deriv, x, uc, w, pp, dt, live, ws, jac, piv):
    """One step of the L-stable Rosenbrock method ROS2 (Verwer, Spee, Blom and
    Hundsdorfer 1999, gamma = 1 + 1/sqrt 2) for every live lane, for stiff plants::

        W a1 = f(x);  W a2 = f(x + dt a1) - 2 a1;  x += dt (1.5 a1 + 0.5 a2),  W = I - g dt J

    ``J`` by forward differences (nx + 1 slope evaluations), factorised once. ROS2 is a
    W-method: it keeps order 2 with any ``J`` (Verwer et al. 1999, Sect. 2), and stays
    L-stable while ``J`` is the true Jacobian. So ``J`` and the factors of ``W`` may be kept
    for ``piv[l, nx]`` steps (``Run.jacobian_every``; 1 is a fresh Jacobian every step) and
    are renewed sooner when ``dt`` changes (a step split at a switching instant). Kept per
    lane: ``jac[l, :nx]`` the factors, ``jac[l, nx, 0]`` the ``dt`` they were made for,
    ``piv[l, nx + 1]`` the steps taken on them. The step itself is chosen by the convergence
    check of :func:`looplab.engine.mimo.step_convergence`."""
    nl = x.shape[0]
    nx = x.shape[1]
    k1, a2, xt, f0 = ws[0], ws[2], ws[4], ws[5]
    gdt = ROS_GAMMA * dt
    for l in range(nl):
        if not live[l]:
            continue
        xl = x[l]
        lu = jac[l, :nx]
        fresh = piv[l, nx + 1] >= piv[l, nx] or jac[l, nx, 0] != dt
        # column nx is f(x) itself, the others the perturbed slopes of J
        for j in range(0 if fresh else nx, nx + 1):
            for i in range(nx):
                xt[l, i] = xl[i]
            dlt = 1.0
            if j < nx:
                dlt = 1.4901161193847656e-08 * max(1.0, abs(xl[j]))
                xt[l, j] = xl[j] + dlt
            deriv(xt[l], uc[l], w[l], pp[l], f0[l] if j < nx else k1[l])
            if j < nx:
                for i in range(nx):
                    lu[i, j] = f0[l, i]
        if fresh:
            for j in range(nx):
                dlt = 1.4901161193847656e-08 * max(1.0, abs(xl[j]))
                for i in range(nx):
                    lu[i, j] = -gdt * (lu[i, j] - k1[l, i]) / dlt
                lu[j, j] += 1.0
            lu_factor(lu, piv[l])
            jac[l, nx, 0] = dt
            piv[l, nx + 1] = 0
        piv[l, nx + 1] += 1
        a1 = ws[1][l]
        for i in range(nx):
            a1[i] = k1[l, i]
        lu_apply(lu, piv[l], a1)
        for i in range(nx):
            xt[l, i] = xl[i] + dt * a1[i]
    for l in range(nl):
        if live[l]:
            deriv(xt[l], uc[l], w[l], pp[l], f0[l])
    for l in range(nl):
        if not live[l]:
            continue
        a1 = ws[1][l]
        for i in range(nx):
            a2[l, i] = f0[l, i] - 2.0 * a1[i]
        lu_apply(jac[l, :nx], piv[l], a2[l])
        for i in range(nx):
            x[l, i] += dt * (1.5 * a1[i] + 0.5 * a2[l, i])


@kernel
def lu_factor(a, piv):
    """LU factors of ``a`` in place with partial pivoting; ``piv[k]`` the row swapped
    into row ``k`` (see :func:`lu_apply`).

    Written by hand because it runs inside the compiled loop, per lane and inner step,
    where numpy's LAPACK call would allocate; tests compare it with ``numpy.linalg.solve``."""
    n = a.shape[0]
    for k in range(n):
        p = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp
        d = a[k, k]
        if d == 0.0:
            d = 1e-300
        for i in range(k + 1, n):
            f = a[i, k]
            if f == 0.0:
                continue  # sparse Jacobians (BSM1: 2.9 % nonzero): most rows need no update
            f = f / d
            a[i, k] = f
            for j in range(k + 1, n):
                a[i, j] -= f * a[k, j]


@kernel
def lu_apply(a, piv, b):
    """Solve with the factors of :func:`lu_factor`: ``b`` becomes ``A^-1 b``."""
    n = b.shape[0]
    for k in range(n):
        p = int(piv[k])
        if p != k:
            tmp = b[k]
            b[k] = b[p]
            b[p] = tmp
    # the row swaps of lu_factor are applied to whole rows (L's columns included), so the
    # permutation can be applied first and L solved row by row (contiguous)
    for i in range(1, n):
        acc = b[i]
        for k in range(i):
            acc -= a[i, k] * b[k]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= a[i, j] * b[j]
        d = a[i, i]
        b[i] = acc / (d if d != 0.0 else 1e-300)
