"""The integrators of the general loop (:mod:`looplab.engine.mimo_loop`), one step of every lane.

Each is a kernel ``integ(deriv, x, uc, w, p, dt, live, ws, jac, piv, method)``: ``deriv(x, uc,
w, p, dx)`` the plant's slope (of a discrete plant: its next state), ``x`` (lanes, nx) the
states, ``live`` which lanes still run, ``ws`` (6, lanes, nx) the stages' scratch, and ``jac``
(lanes, nx + 1, nx) and ``piv`` (lanes, ``(nx + 2)**2`` and the Jacobian's column groups,
if any) what the Rosenbrock method keeps between steps (its Jacobian's factors, their
pattern and bookkeeping; the others ignore them): :func:`integrator_scratch_grouped`;
``method`` the run's method (``M_*``), which only :func:`explicit_lanes` reads.

ROS2's cost on BSM1 (145 states, J 2.9 % nonzero; one lane, 30 s steps, a Jacobian every
5 steps; the integrator alone, this machine): 52 us a step dense, 23-27 us with the factors
on their pattern, 12.6 us with the Jacobian from its 14 column groups, the same bits each.

Written by hand because they run inside the compiled loop, per lane and inner step; the
tests compare them with scipy's ``solve_ivp`` and with exact solutions.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..core.arrays import F64, I64, Bools
from ..core.kernel import kernel

METHODS = ("euler", "rk4", "rosenbrock", "discrete")
M_EULER, M_RK4, M_ROS, M_DISCRETE = 0.0, 1.0, 2.0, 3.0

# Rosenbrock ROS2 (Verwer, Spee, Blom and Hundsdorfer 1999): L-stable, order 2
ROS_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)

#: a plant's slope ``deriv(x, uc, w, p, dx)`` (of a discrete plant: its next state, into ``dx``)
Deriv: TypeAlias = Callable[[F64, F64, F64, F64, F64], None]
#: an integrator step of every lane, ``integ(deriv, x, uc, w, p, dt, live, ws, jac, piv, method)``
Integrator: TypeAlias = Callable[[Deriv, F64, F64, F64, F64, float, Bools, F64, F64, I64, float], None]


@kernel
def integrator_scratch(nl: int, nx: int, jevery: int) -> tuple[F64, F64, I64]:
    """The arrays every integrator is handed, for ``nl`` lanes of ``nx`` states: ``ws`` the
    stages' scratch, ``jac`` and ``piv`` what the Rosenbrock method keeps between steps, with
    ``piv[l, nx]`` its Jacobian's reuse count ``jevery`` (``Run.jacobian_every``). Here, by the
    integrators, so that their layout is this module's business alone. No Jacobian pattern:
    :func:`integrator_scratch_grouped` with none."""
    return integrator_scratch_grouped(nl, nx, jevery, np.zeros(0, dtype=np.int64))


@kernel
def integrator_scratch_grouped(nl: int, nx: int, jevery: int, groups: I64) -> tuple[F64, F64, I64]:
    """:func:`integrator_scratch` with the column groups of a plant's Jacobian pattern
    (:func:`jacobian_groups`; an empty array: none).

    ``piv`` (lanes, ``(nx + 2)**2 + groups.size``): the pivots and the two counters, then
    the nonzero pattern of the factors (:func:`lu_factor_sparse`), then ``groups``. A
    ``piv`` of only ``nx + 2`` columns makes :func:`rosenbrock_lanes` factorise and solve
    densely, one of ``(nx + 2)**2`` on the pattern (the same bits either way)."""
    ws = np.zeros((6, nl, nx))
    jac = np.zeros((nl, nx + 1, nx))
    w0 = (nx + 2) * (nx + 2)
    piv = np.zeros((nl, w0 + groups.shape[0]), dtype=np.int64)
    for l in range(nl):
        piv[l, nx] = jevery
        for i in range(groups.shape[0]):
            piv[l, w0 + i] = groups[i]
    return ws, jac, piv


def jacobian_groups(pattern: ArrayLike) -> I64:
    """Column groups of a Jacobian with the structural nonzero pattern ``pattern`` (nx, nx;
    ``pattern[i, j]``: ``f_i`` may depend on ``x_j``) for :func:`integrator_scratch_grouped`:
    columns that share no row, perturbed together, so that one slope gives each of them
    (Curtis, Powell and Reid 1974), chosen greedily in column order.

    The pattern must hold every dependence, not only the nonzeros at one state: a missing
    entry would mix two columns' slopes (with it complete, ``J`` is the column-by-column one
    bit for bit). Returns int64: the number of groups ``ng``, the groups' starts (``nx + 1``
    slots, ``ng + 1`` used), their columns (``nx``), the pattern's column starts (``nx + 1``)
    and row indices (its nonzeros), then the structure of the factors of ``I - g dt J``
    without pivoting (for :func:`lu_factor_symbolic`): L's column starts (``nx + 1``) and
    rows, U's row starts (``nx + 1``) and columns. Plain Python: it runs once, when a run
    is packed."""
    pat = np.asarray(pattern, dtype=bool)
    if pat.ndim != 2 or pat.shape[0] != pat.shape[1] or pat.shape[0] < 1:
        raise ValueError(f"jacobian_pattern: need a square (nx, nx) array, got shape {pat.shape}")
    key = (pat.shape[0], np.packbits(pat).tobytes())
    hit = _GROUPS.get(key)
    if hit is None:
        if len(_GROUPS) > 64:
            _GROUPS.clear()
        hit = _GROUPS[key] = _jacobian_groups(pat)  # ~5 ms for BSM1; each run is packed anew
    return hit.copy()


_GROUPS: dict[tuple[int, bytes], I64] = {}


def _jacobian_groups(pat: NDArray[np.bool_]) -> I64:
    nx = pat.shape[0]
    rows = [np.flatnonzero(pat[:, j]) for j in range(nx)]
    taken: list[np.ndarray] = []  # per group: the rows its columns fill
    members: list[list[int]] = []
    for j in range(nx):
        for g, used in enumerate(taken):  # noqa: B007 - g is read after the break
            if not used[rows[j]].any():
                break
        else:
            taken.append(np.zeros(nx, dtype=bool))
            members.append([])
            g = len(taken) - 1
        taken[g][rows[j]] = True
        members[g].append(j)
    ng = len(members)
    gptr = np.zeros(nx + 1, dtype=np.int64)
    gptr[1 : ng + 1] = np.cumsum([len(m) for m in members])
    cptr = np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(np.int64)
    # the factors' structure without pivoting (W = I - g dt J: the pattern and the diagonal)
    s = pat | np.eye(nx, dtype=bool)
    lrows, ucols = [], []
    for k in range(nx):
        below = np.flatnonzero(s[k + 1 :, k]) + k + 1
        right = np.flatnonzero(s[k, k + 1 :]) + k + 1
        s[np.ix_(below, right)] = True
        lrows.append(below)
        ucols.append(right)
    lptr = np.concatenate([[0], np.cumsum([len(r) for r in lrows])])
    uptr = np.concatenate([[0], np.cumsum([len(c) for c in ucols])])
    parts: list[np.ndarray] = [np.array([ng]), gptr, np.concatenate(members), cptr, np.concatenate(rows)]
    parts += [lptr, np.concatenate(lrows), uptr, np.concatenate(ucols)]
    return np.concatenate(parts).astype(np.int64)


@kernel(inline="always")  # takes the bound deriv: inlined, it calls it by name
def discrete_lanes(
    deriv: Deriv,
    x: F64,
    uc: F64,
    w: F64,
    pp: F64,
    dt: float,
    live: Bools,
    ws: F64,
    jac: F64,
    piv: I64,
    method: float,
) -> None:
    """One sample of a discrete plant for every live lane: ``x <- deriv(x, ...)``."""
    k1 = ws[0]
    for l in range(x.shape[0]):
        if live[l]:
            deriv(x[l], uc[l], w[l], pp[l], k1[l])
            for i in range(x.shape[1]):
                x[l, i] = k1[l, i]


@kernel(inline="always")  # takes the bound deriv: inlined, it calls it by name
def euler_lanes(
    deriv: Deriv,
    x: F64,
    uc: F64,
    w: F64,
    pp: F64,
    dt: float,
    live: Bools,
    ws: F64,
    jac: F64,
    piv: I64,
    method: float,
) -> None:
    """Explicit Euler over ``dt`` for every live lane."""
    k1 = ws[0]
    for l in range(x.shape[0]):
        if live[l]:
            deriv(x[l], uc[l], w[l], pp[l], k1[l])
            for i in range(x.shape[1]):
                x[l, i] += dt * k1[l, i]


@kernel(inline="always")  # takes the bound deriv: inlined, it calls it by name
def rk4_lanes(
    deriv: Deriv,
    x: F64,
    uc: F64,
    w: F64,
    pp: F64,
    dt: float,
    live: Bools,
    ws: F64,
    jac: F64,
    piv: I64,
    method: float,
) -> None:
    """Classical RK4 over ``dt`` for every live lane, stage by stage across the lanes (so
    that their independent slopes overlap). ``ws`` (6, lanes, nx): slopes and stage state.

    Written out stage by stage:
    four call sites of ``deriv`` (each inlined), stage 1 on ``x`` itself (against one call site in
    a loop over the stages: the flagship on the general engine 3919 -> 3139 native instructions
    per controller period, Wood-Berry's batch 22787 -> 18821), and the stage states of all lanes
    formed in one flat loop each over all lanes' states (``a.flat[j]``: element ``j`` of a
    C-contiguous array, a pointer offset). The compiler vectorises these flat loops (checking at
    run time that the arrays do not overlap); loops per lane over its few states it does not:
    the flagship's batch (64 seeds, 16 lanes) 1851 -> 1589 instructions per lane and period
    against the tuned loop's 1770, Wood-Berry's batch 17761 -> 17200. A stopped lane's stage
    state is scratch: its slope is not evaluated, and once a lane has stopped the final update
    runs lane by lane, so that its state stays put. The same arithmetic, so the same bits.
    Counted by ``benchmarks/general_engine_instructions.py --cases batch-general,batch-tuned --lanes 16``."""
    nl = x.shape[0]
    nx = x.shape[1]
    n = nl * nx
    k1, k2, k3, k4, xt = ws[0], ws[1], ws[2], ws[3], ws[4]
    xf, k1f, k2f, k3f, k4f, xtf = x.flat, k1.flat, k2.flat, k3.flat, k4.flat, xt.flat
    every = True
    for l in range(nl):
        if live[l]:
            deriv(x[l], uc[l], w[l], pp[l], k1[l])
        else:
            every = False
    for j in range(n):
        xtf[j] = xf[j] + 0.5 * dt * k1f[j]
    for l in range(nl):
        if live[l]:
            deriv(xt[l], uc[l], w[l], pp[l], k2[l])
    for j in range(n):
        xtf[j] = xf[j] + 0.5 * dt * k2f[j]
    for l in range(nl):
        if live[l]:
            deriv(xt[l], uc[l], w[l], pp[l], k3[l])
    for j in range(n):
        xtf[j] = xf[j] + dt * k3f[j]
    for l in range(nl):
        if live[l]:
            deriv(xt[l], uc[l], w[l], pp[l], k4[l])
    c = dt / 6.0
    if every:
        for j in range(n):
            xf[j] += c * (k1f[j] + 2.0 * k2f[j] + 2.0 * k3f[j] + k4f[j])
    else:
        for l in range(nl):
            if live[l]:
                for i in range(nx):
                    x[l, i] += c * (k1[l, i] + 2.0 * k2[l, i] + 2.0 * k3[l, i] + k4[l, i])


@kernel(inline="always")  # takes the bound deriv: inlined, it calls it by name
def explicit_lanes(
    deriv: Deriv,
    x: F64,
    uc: F64,
    w: F64,
    pp: F64,
    dt: float,
    live: Bools,
    ws: F64,
    jac: F64,
    piv: I64,
    method: float,
) -> None:
    """:func:`euler_lanes` where ``method`` is ``M_EULER``, else :func:`rk4_lanes`: one loop
    binding for runs of either method (``engine.mimo.shared_bindings``: the flagship's study
    runs the paper's Euler at 16 ms beside RK4 at 4 ms, and compiles a loop per plant,
    controller and reference instead of one per integrator too). The same arithmetic as
    either alone, so the same bits."""
    if method == M_EULER:
        euler_lanes(deriv, x, uc, w, pp, dt, live, ws, jac, piv, method)
    else:
        rk4_lanes(deriv, x, uc, w, pp, dt, live, ws, jac, piv, method)


@kernel(inline="always")  # takes the bound deriv: inlined, it calls it by name
def rosenbrock_lanes(
    deriv: Deriv,
    x: F64,
    uc: F64,
    w: F64,
    pp: F64,
    dt: float,
    live: Bools,
    ws: F64,
    jac: F64,
    piv: I64,
    method: float,
) -> None:
    """One step of the L-stable Rosenbrock method ROS2 (Verwer, Spee, Blom and
    Hundsdorfer 1999, gamma = 1 + 1/sqrt 2) for every live lane, for stiff plants::

        W a1 = f(x);  W a2 = f(x + dt a1) - 2 a1;  x += dt (1.5 a1 + 0.5 a2),  W = I - g dt J

    ``J`` by forward differences (nx + 1 slope evaluations; with a plant's pattern one per
    group of columns that share no row, plus one), factorised once. ROS2 is a
    W-method: it keeps order 2 with any ``J`` (Verwer et al. 1999, Sect. 2), and stays
    L-stable while ``J`` is the true Jacobian. So ``J`` and the factors of ``W`` may be kept
    for ``piv[l, nx]`` steps (``Run.jacobian_every``; 1 is a fresh Jacobian every step) and
    are renewed sooner when ``dt`` changes (a step split at a switching instant). Kept per
    lane: ``jac[l, :nx]`` the factors, ``jac[l, nx, 0]`` the ``dt`` they were made for,
    ``piv[l, nx + 1]`` the steps taken on them. The step itself is chosen by the convergence
    check of :func:`looplab.engine.mimo.step_convergence`.

    With a ``piv`` of ``(nx + 2)**2`` columns (:func:`integrator_scratch`) the factors are
    made and applied on their nonzero pattern (:func:`lu_factor_sparse`), else densely
    (:func:`lu_factor`): the same arithmetic on the nonzero terms, so the same bits."""
    nl = x.shape[0]
    nx = x.shape[1]
    w0 = (nx + 2) * (nx + 2)
    sparse = piv.shape[1] >= w0
    grouped = piv.shape[1] > w0
    k1, a2, xt, f0 = ws[0], ws[2], ws[4], ws[5]
    gdt = ROS_GAMMA * dt
    for l in range(nl):
        if not live[l]:
            continue
        xl = x[l]
        lu = jac[l, :nx]
        fresh = piv[l, nx + 1] >= piv[l, nx] or jac[l, nx, 0] != dt
        for i in range(nx):
            xt[l, i] = xl[i]
        deriv(xt[l], uc[l], w[l], pp[l], k1[l])
        if fresh and grouped:
            # a group's columns share no row of the pattern: one slope gives them all, and
            # each entry off the pattern is the -0.0 that a column by itself gives there
            pg = piv[l, w0:]
            for i in range(nx):
                for j in range(nx):
                    lu[i, j] = -0.0
            for g in range(pg[0]):
                for t in range(pg[1 + g], pg[2 + g]):
                    j = pg[nx + 2 + t]
                    xt[l, j] = xl[j] + 1.4901161193847656e-08 * max(1.0, abs(xl[j]))
                deriv(xt[l], uc[l], w[l], pp[l], f0[l])
                for t in range(pg[1 + g], pg[2 + g]):
                    j = pg[nx + 2 + t]
                    xt[l, j] = xl[j]
                    dlt = 1.4901161193847656e-08 * max(1.0, abs(xl[j]))
                    for s in range(pg[2 * nx + 2 + j], pg[2 * nx + 3 + j]):
                        i = pg[3 * nx + 3 + s]
                        lu[i, j] = -gdt * (f0[l, i] - k1[l, i]) / dlt
            for j in range(nx):
                lu[j, j] += 1.0
        elif fresh:
            # column j of W from the slope with x_j perturbed (one strided pass over W); the
            # stage state is x but for that entry, put back after the slope
            for j in range(nx):
                dlt = 1.4901161193847656e-08 * max(1.0, abs(xl[j]))
                xt[l, j] = xl[j] + dlt
                deriv(xt[l], uc[l], w[l], pp[l], f0[l])
                xt[l, j] = xl[j]
                for i in range(nx):
                    lu[i, j] = -gdt * (f0[l, i] - k1[l, i]) / dlt
                lu[j, j] += 1.0
        if fresh:
            if grouped:
                pg = piv[l, w0:]
                lu_factor_symbolic(lu, piv[l], pg, 3 * nx + 3 + pg[3 * nx + 2])
            elif sparse:
                lu_factor_sparse(lu, piv[l])
            else:
                lu_factor(lu, piv[l])
            jac[l, nx, 0] = dt
            piv[l, nx + 1] = 0
        piv[l, nx + 1] += 1
        a1 = ws[1][l]
        for i in range(nx):
            a1[i] = k1[l, i]
        if sparse:
            lu_apply_sparse(lu, piv[l], a1)
        else:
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
        if sparse:
            lu_apply_sparse(jac[l, :nx], piv[l], a2[l])
        else:
            lu_apply(jac[l, :nx], piv[l], a2[l])
        for i in range(nx):
            x[l, i] += dt * (1.5 * a1[i] + 0.5 * a2[l, i])


@kernel
def lu_factor(a: F64, piv: I64) -> None:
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
def lu_apply(a: F64, piv: I64, b: F64) -> None:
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


@kernel
def _sparse_offsets(n: int) -> tuple[int, int, int, int, int, int]:
    """Where :func:`lu_factor_sparse` keeps the pattern in a ``piv`` row of ``(n + 2)**2``:
    after the pivots (``n``) and the two counters of :func:`rosenbrock_lanes`, L's column
    starts (``n + 1``), U's row starts (``n + 1``), L's row indices and U's column indices
    (``n (n - 1) / 2`` each), and two scratch vectors of ``n``."""
    lp = n + 2
    up = lp + n + 1
    li = up + n + 1
    ui = li + n * (n - 1) // 2
    rid = ui + n * (n - 1) // 2
    return lp, up, li, ui, rid, rid + n


@kernel
def lu_factor_sparse(a: F64, piv: I64) -> None:
    """:func:`lu_factor` on the nonzeros: the same factors, bit for bit, and their pattern.

    ``a`` (n, n) dense; ``piv`` a row of at least ``(n + 2)**2`` (layout:
    :func:`_sparse_offsets`). Each pivot row's nonzeros to the right of the diagonal (U's
    row ``k``, final once it is the pivot row) are listed, and the rows below with a nonzero
    in column ``k`` are updated on those columns only; a term skipped is ``f * 0``, which
    leaves a nonzero entry as it was (a zero may end as -0 for +0). The rows of L's column
    ``k`` are kept as row identities and mapped to their final positions at the end (later
    pivots still swap whole rows). BSM1 (145 states, J 2.9 % nonzero): 1744 nonzeros in
    L + U of 21025.

    Written by hand for the reason :func:`lu_factor` is (a sparse LU of scipy's cannot run
    in the compiled loop); the tests compare it with ``numpy.linalg.solve`` and with
    :func:`lu_factor` bit for bit."""
    n = a.shape[0]
    _, _, _, _, rid, _ = _sparse_offsets(n)
    for i in range(n):
        piv[rid + i] = i
    lu_factor_sparse_from(a, piv, 0, 0, 0)


@kernel
def lu_factor_sparse_from(a: F64, piv: I64, k0: int, cl: int, cu: int) -> None:
    """Steps ``k0 ..`` of :func:`lu_factor_sparse`, the steps before them done (``cl``, ``cu``
    the nonzeros of L and U listed so far), and the mapping of L's rows at the end: each
    column ``k`` scanned for its nonzeros and its pivot, each pivot row for U's row."""
    n = a.shape[0]
    lp, up, li, ui, rid, tmp = _sparse_offsets(n)
    for k in range(k0, n):
        p = k
        big = abs(a[k, k])
        m = 0
        for i in range(k + 1, n):
            v = a[i, k]
            if v != 0.0:
                piv[tmp + m] = i
                m += 1
                if abs(v) > big:
                    big = abs(v)
                    p = i
        piv[k] = p
        if p != k:
            for j in range(n):
                tmp_v = a[k, j]
                a[k, j] = a[p, j]
                a[p, j] = tmp_v
            r = piv[rid + k]
            piv[rid + k] = piv[rid + p]
            piv[rid + p] = r
        d = a[k, k]
        if d == 0.0:
            d = 1e-300
        u0 = cu
        piv[up + k] = cu
        for j in range(k + 1, n):
            if a[k, j] != 0.0:
                piv[ui + cu] = j
                cu += 1
        piv[lp + k] = cl
        # rows with a nonzero in column k before the swap: after it the list still holds
        # them (row p now holds the old row k, checked for zero here as every row is)
        for s in range(m):
            i = piv[tmp + s]
            f = a[i, k]
            if f == 0.0:
                continue
            f = f / d
            a[i, k] = f
            piv[li + cl] = piv[rid + i]
            cl += 1
            for t in range(u0, cu):
                j = piv[ui + t]
                a[i, j] -= f * a[k, j]
    piv[lp + n] = cl
    piv[up + n] = cu
    for q in range(n):
        piv[tmp + piv[rid + q]] = q
    for t in range(cl):
        piv[li + t] = piv[tmp + piv[li + t]]


@kernel
def lu_factor_symbolic(a: F64, piv: I64, sym: I64, o: int) -> None:
    """:func:`lu_factor_sparse` of a matrix whose nonzeros lie in a known pattern, on the
    structure of that pattern's factors without pivoting (``sym[o:]``, from
    :func:`jacobian_groups`: L's rows per column, U's columns per row, fill-in included):
    column ``k``'s candidates and pivot row ``k``'s columns are read from it instead of
    scanned (BSM1: 1777 candidates against 21025). The numeric nonzeros among them are
    listed as the scan lists them, so the factors and lists are the same, bit for bit. At
    the first column whose pivot is not on the diagonal the structure no longer holds; the
    scan takes over from there (:func:`lu_factor_sparse_from`), the steps before it done."""
    n = a.shape[0]
    lp, up, li, ui, rid, _ = _sparse_offsets(n)
    for i in range(n):
        piv[rid + i] = i
    slp = o
    sli = o + n + 1
    sup = sli + sym[slp + n]
    sui = sup + n + 1
    cl = 0
    cu = 0
    for k in range(n):
        big = abs(a[k, k])
        for t in range(sym[slp + k], sym[slp + k + 1]):
            if abs(a[sym[sli + t], k]) > big:
                lu_factor_sparse_from(a, piv, k, cl, cu)
                return
        piv[k] = k
        d = a[k, k]
        if d == 0.0:
            d = 1e-300
        u0 = cu
        piv[up + k] = cu
        for t in range(sym[sup + k], sym[sup + k + 1]):
            j = sym[sui + t]
            if a[k, j] != 0.0:
                piv[ui + cu] = j
                cu += 1
        piv[lp + k] = cl
        for t in range(sym[slp + k], sym[slp + k + 1]):
            i = sym[sli + t]
            f = a[i, k]
            if f == 0.0:
                continue
            f = f / d
            a[i, k] = f
            piv[li + cl] = i
            cl += 1
            for s in range(u0, cu):
                j = piv[ui + s]
                a[i, j] -= f * a[k, j]
    piv[lp + n] = cl
    piv[up + n] = cu


@kernel
def lu_apply_sparse(a: F64, piv: I64, b: F64) -> None:
    """:func:`lu_apply` on the pattern of :func:`lu_factor_sparse`: the same terms in the
    same order, less the zero ones, so the same bits. L is applied column by column (each
    ``b[i]`` still receives its terms in increasing ``k``), U row by row."""
    n = b.shape[0]
    lp, up, li, ui, _, _ = _sparse_offsets(n)
    for k in range(n):
        p = int(piv[k])
        if p != k:
            v = b[k]
            b[k] = b[p]
            b[p] = v
    for k in range(n):
        bk = b[k]
        for t in range(piv[lp + k], piv[lp + k + 1]):
            i = piv[li + t]
            b[i] -= a[i, k] * bk
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for t in range(piv[up + i], piv[up + i + 1]):
            j = piv[ui + t]
            acc -= a[i, j] * b[j]
        d = a[i, i]
        b[i] = acc / (d if d != 0.0 else 1e-300)
