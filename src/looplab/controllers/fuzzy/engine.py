"""Fuzzy inference as kernels: Mamdani (max-min, centroid) and Sugeno (weighted average).

A fuzzy system is a block of floats inside a parameter vector ``p`` starting at ``b``
(made by :meth:`looplab.controllers.fuzzy.system.FuzzySystem.pack`), and a work buffer
``w`` starting at ``wo``: the inputs are read from ``w[wo:wo + n_in]``, the outputs are
written to ``w[wo + n_in:wo + n_in + n_out]``, scratch follows. So one evaluation
allocates nothing and runs interpreted, compiled by numba and on a board alike.

Per evaluation:

1. each input is scaled (``x_s = k_in x``) and clipped to its universe (scikit-fuzzy's
   ``clip_to_bounds``); its term memberships are the analytic membership functions
   (``fuzzify=exact``) or the linear interpolation of the functions sampled on the
   input's universe (``fuzzify=sampled``: what scikit-fuzzy does);
2. a rule fires with the minimum (or product) of its antecedents' memberships, times its
   weight;
3. Mamdani: each output term is cut at the maximum firing of the rules naming it; the
   output set is the maximum of the cut terms on the output universe *refined by the
   points where each cut crosses its sampled term* (scikit-fuzzy's ``find_memberships``),
   and its centroid is the exact centroid of that piecewise-linear set (the trapezoid
   formulas of scikit-fuzzy's ``centroid``). Sugeno: the firing-weighted mean of each
   rule's consequent ``c0 + sum_j c_j x_s,j``;
4. each output is scaled (``y = k_out y_s``). If no rule fires the output is the
   system's ``empty`` value (scikit-fuzzy raises an error instead).

Written by hand because scikit-fuzzy cannot run inside a compiled loop or on a board; it
is the reference of the tests (tests/test_fuzzy_skfuzzy.py), to 1e-9 on the cases both
compute.
"""

from __future__ import annotations

from ...core.kernel import kernel
from ...core.layout import layout
from .membership import N_TERM, mf_at

KIND_MAMDANI, KIND_SUGENO = 0, 1
FUZZ_EXACT, FUZZ_SAMPLED = 0, 1
AND_MIN, AND_PROD = 0, 1
#: the header (offsets relative to the block's start): the kind (``KIND_*``), the numbers of
#: inputs, outputs and rules, the fuzzification (``FUZZ_*``), the and-method (``AND_*``), the
#: empty value, where the rules start, the work buffer's size, and where its xs, mu, fire,
#: cut and crossings scratch start (relative to ``wo``)
H = layout("FuzzyHeader", "kind n_in n_out n_rules fuzzify and_method empty rules work w_xs w_mu w_fire w_cut w_xb")
N_HEADER = len(H)
# then n_in input offsets and n_out output offsets (relative to the block's start)
#: an input's record: scale, universe's ends, number of terms, grid points, offset of its
#: memberships in the mu scratch; then its terms, its grid and its sampled terms
I = layout("FuzzyInput", "scale lo hi n_terms n_grid mu")
N_IREC = len(I)
#: a Mamdani output's record: scale, universe's ends, terms, grid points, capacity of the
#: crossing buffer; then its terms, its grid and its sampled terms
O = layout("FuzzyMamdaniOutput", "scale lo hi n_terms n_grid cap")
N_OREC = len(O)
#: a Sugeno output's record: scale, terms; then each term's 1 + n_in coefficients
S = layout("FuzzySugenoOutput", "scale n_terms")
N_SREC = len(S)
#: smallest area divisor (scikit-fuzzy's ``np.finfo(float).eps``)
EPS = 2.220446049250313e-16


@kernel
def interp_sampled(p, g, m, ng, x):
    """``np.interp(x, grid, mf)`` for the grid at ``p[g:g + ng]`` and samples at ``p[m:m + ng]``
    (x inside the grid)."""
    if x >= p[g + ng - 1]:
        return p[m + ng - 1]
    if x <= p[g]:
        return p[m]
    lo = 0
    hi = ng - 1
    while hi - lo > 1:  # the last grid point <= x (numpy's binary search)
        mid = (lo + hi) // 2
        if p[g + mid] <= x:
            lo = mid
        else:
            hi = mid
    slope = (p[m + lo + 1] - p[m + lo]) / (p[g + lo + 1] - p[g + lo])
    return slope * (x - p[g + lo]) + p[m + lo]


@kernel
def fuzzify(p, b, w, wo):
    """Scaled, clipped inputs into the xs scratch and every input term's membership into mu."""
    nin = int(p[b + H.n_in])
    wxs = wo + int(p[b + H.w_xs])
    wmu = wo + int(p[b + H.w_mu])
    mode = int(p[b + H.fuzzify])
    for i in range(nin):
        o = b + int(p[b + N_HEADER + i])
        x = p[o + I.scale] * w[wo + i]
        lo = p[o + I.lo]
        hi = p[o + I.hi]
        if x > hi:
            x = hi
        if x < lo:
            x = lo
        w[wxs + i] = x
        nt = int(p[o + I.n_terms])
        ng = int(p[o + I.n_grid])
        t0 = o + N_IREC
        g = t0 + N_TERM * nt
        mu = wmu + int(p[o + I.mu])
        for t in range(nt):
            if mode == FUZZ_EXACT:
                w[mu + t] = mf_at(p, t0 + N_TERM * t, x)
            else:
                w[mu + t] = interp_sampled(p, g, g + ng * (1 + t), ng, x)


@kernel
def fire_rules(p, b, w, wo):
    """Each rule's firing strength (its weight included) into the fire scratch."""
    nin = int(p[b + H.n_in])
    nout = int(p[b + H.n_out])
    nr = int(p[b + H.n_rules])
    rb = b + int(p[b + H.rules])
    wmu = wo + int(p[b + H.w_mu])
    wf = wo + int(p[b + H.w_fire])
    prod = int(p[b + H.and_method]) == AND_PROD
    width = nin + nout + 1
    for r in range(nr):
        o = rb + width * r
        f = 1.0
        for i in range(nin):
            a = int(p[o + i])
            if a >= 0:
                oi = b + int(p[b + N_HEADER + i])
                m = w[wmu + int(p[oi + I.mu]) + a]
                if prod:
                    f = f * m
                elif m < f:
                    f = m
        w[wf + r] = f * p[o + nin + nout]


@kernel
def mamdani_output(p, b, w, wo, k):
    """Output ``k`` of a Mamdani system: the centroid of its max of min-cut terms (before scaling),
    or the empty value when its set has no area."""
    nin = int(p[b + H.n_in])
    nr = int(p[b + H.n_rules])
    rb = b + int(p[b + H.rules])
    nout = int(p[b + H.n_out])
    wf = wo + int(p[b + H.w_fire])
    wc = wo + int(p[b + H.w_cut])
    wx = wo + int(p[b + H.w_xb])
    o = b + int(p[b + N_HEADER + nin + k])
    nt = int(p[o + O.n_terms])
    ng = int(p[o + O.n_grid])
    cap = int(p[o + O.cap])
    g = o + N_OREC + N_TERM * nt
    m0 = g + ng
    # each term's cut: the largest activation of the rules naming it; -1: named by no rule
    for t in range(nt):
        w[wc + t] = -1.0
    width = nin + nout + 1
    for r in range(nr):
        c = int(p[rb + width * r + nin + k])
        if c >= 0:
            act = w[wf + r]
            if w[wc + c] < 0.0 or act > w[wc + c]:
                w[wc + c] = act
    # where each cut crosses its sampled term (scikit-fuzzy's _interp_universe_fast)
    nx = 0
    for t in range(nt):
        y = w[wc + t]
        if y < 0.0:
            continue
        m = m0 + ng * t
        for j in range(ng - 1):
            a0 = p[m + j]
            a1 = p[m + j + 1]
            if y == 0.0:
                cross = (a0 > y) != (a1 > y)
            else:
                cross = (a0 >= y) != (a1 >= y)
            if cross and nx < cap:
                w[wx + nx] = p[g + j] + (y - a0) * (p[g + j + 1] - p[g + j]) / (a1 - a0)
                nx += 1
    for i in range(1, nx):  # insertion sort: a handful of points
        v = w[wx + i]
        j = i - 1
        while j >= 0 and w[wx + j] > v:
            w[wx + j + 1] = w[wx + j]
            j -= 1
        w[wx + j + 1] = v
    # walk the union of the grid and the crossings (np.union1d: sorted, exact duplicates once)
    gi = 0
    xi = 0
    seg = 0
    have = False
    xprev = 0.0
    yprev = 0.0
    moment_area = 0.0
    area = 0.0
    while gi < ng or xi < nx:
        if xi >= nx or (gi < ng and p[g + gi] <= w[wx + xi]):
            x = p[g + gi]
            gi += 1
        else:
            x = w[wx + xi]
            xi += 1
        if have and x == xprev:
            continue
        while seg < ng - 2 and p[g + seg + 1] <= x:
            seg += 1
        yv = 0.0
        for t in range(nt):
            cut = w[wc + t]
            if cut <= 0.0:
                continue  # a zero cut adds nothing to the max (min(0, mf) = 0)
            m = m0 + ng * t
            if x >= p[g + ng - 1]:
                mv = p[m + ng - 1]
            else:
                slope = (p[m + seg + 1] - p[m + seg]) / (p[g + seg + 1] - p[g + seg])
                mv = slope * (x - p[g + seg]) + p[m + seg]
            if cut < mv:
                mv = cut
            if mv > yv:
                yv = mv
        if have:
            # scikit-fuzzy's centroid: the exact moment and area of each linear piece
            x1 = xprev
            x2 = x
            y1 = yprev
            y2 = yv
            if not ((y1 == 0.0 and y2 == 0.0) or x1 == x2):
                if y1 == y2:
                    mom = 0.5 * (x1 + x2)
                    ar = (x2 - x1) * y1
                elif y1 == 0.0 and y2 != 0.0:
                    mom = 2.0 / 3.0 * (x2 - x1) + x1
                    ar = 0.5 * (x2 - x1) * y2
                elif y2 == 0.0 and y1 != 0.0:
                    mom = 1.0 / 3.0 * (x2 - x1) + x1
                    ar = 0.5 * (x2 - x1) * y1
                else:
                    mom = (2.0 / 3.0 * (x2 - x1) * (y2 + 0.5 * y1)) / (y1 + y2) + x1
                    ar = 0.5 * (x2 - x1) * (y1 + y2)
                moment_area += mom * ar
                area += ar
        have = True
        xprev = x
        yprev = yv
    if not area > 0.0:
        return p[b + H.empty]
    return moment_area / max(area, EPS)


@kernel
def sugeno_output(p, b, w, wo, k):
    """Output ``k`` of a Sugeno system: sum_r f_r z_r / sum_r f_r (before scaling), ``z_r`` the
    rule's consequent at the scaled inputs; the empty value when no rule fires."""
    nin = int(p[b + H.n_in])
    nout = int(p[b + H.n_out])
    nr = int(p[b + H.n_rules])
    rb = b + int(p[b + H.rules])
    wf = wo + int(p[b + H.w_fire])
    wxs = wo + int(p[b + H.w_xs])
    o = b + int(p[b + N_HEADER + nin + k])
    width = nin + nout + 1
    num = 0.0
    den = 0.0
    for r in range(nr):
        c = int(p[rb + width * r + nin + k])
        f = w[wf + r]
        if c < 0 or f == 0.0:
            continue
        q = o + N_SREC + (1 + nin) * c
        z = p[q]
        for j in range(nin):
            z += p[q + 1 + j] * w[wxs + j]
        num += f * z
        den += f
    if not den > 0.0:
        return p[b + H.empty]
    return num / den


@kernel
def fuzzy_eval(p, b, w, wo):
    """Evaluate the fuzzy system packed at ``p[b:]``: inputs ``w[wo:wo + n_in]``, outputs written to
    ``w[wo + n_in:wo + n_in + n_out]`` (scaled), scratch after them."""
    nin = int(p[b + H.n_in])
    nout = int(p[b + H.n_out])
    fuzzify(p, b, w, wo)
    fire_rules(p, b, w, wo)
    sugeno = int(p[b + H.kind]) == KIND_SUGENO
    for k in range(nout):
        o = b + int(p[b + N_HEADER + nin + k])
        if sugeno:
            v = sugeno_output(p, b, w, wo, k)
        else:
            v = mamdani_output(p, b, w, wo, k)
        w[wo + nin + k] = p[o] * v  # the scale is the record's first number in both kinds (O.scale, S.scale)
