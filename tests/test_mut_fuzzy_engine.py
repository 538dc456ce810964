"""The fuzzy engine's kernels on small rule bases, fast enough to rerun for every mutant.

Each system is typed here as plain numbers and built twice: once as a looplab FuzzySystem and
once in scikit-fuzzy's control API (its own trimf / trapmf / gaussmf, max-min or max-product
inference, centroid on the output universe refined by the cut crossings), which is the
reference; a Sugeno system against the firing-weighted mean written in numpy; and one-rule
systems whose centroid is worked by hand (closed forms below). The cases reach every branch of
the kernels: clipped and scaled inputs, a rule that leaves an input or an output unnamed, a
rule weight, two rules on one output term, a term no rule names, non-uniform grids, sampled
(interpolated) Gaussian inputs, the product AND, no rule firing (the empty value) and a block
packed at an offset of a larger parameter and work vector.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.controllers.fuzzy import engine as E
from looplab.controllers.fuzzy.system import FuzzySystem, Rule, Term, Variable

fuzz = pytest.importorskip("skfuzzy")
from skfuzzy import control as ctrl  # noqa: E402


def _var(spec):
    name, grid, scale, terms = spec
    return Variable(name, tuple(Term(lab, kind, prm) for lab, kind, prm in terms), tuple(grid), scale)


def _sk_mf(grid, kind, prm):
    if kind == "tri":
        return fuzz.trimf(grid, list(prm))
    if kind == "trap":
        return fuzz.trapmf(grid, list(prm))
    return fuzz.gaussmf(grid, prm[0], prm[1])


def _both(ins, outs, rules, **kw):
    """The typed system as a FuzzySystem and as scikit-fuzzy's simulation (scaled units)."""
    fs = FuzzySystem(tuple(_var(s) for s in ins), tuple(_var(s) for s in outs), tuple(Rule(*r) for r in rules), **kw)
    and_func = np.multiply if kw.get("and_method") == "prod" else np.fmin
    ants = {}
    for name, grid, _, terms in ins:
        a = ctrl.Antecedent(np.asarray(grid, float), name)
        for lab, kind, prm in terms:
            a[lab] = _sk_mf(a.universe, kind, prm)
        ants[name] = a
    named = {(n, lab) for r in rules for n, lab in r[1].items()}
    cons = {}
    for name, grid, _, terms in outs:
        c = ctrl.Consequent(np.asarray(grid, float), name, defuzzify_method="centroid")
        for lab, kind, prm in terms:
            if (name, lab) in named:  # scikit-fuzzy's array path fails on a term no rule names
                c[lab] = _sk_mf(c.universe, kind, prm)
        cons[name] = c
    sk_rules = []
    for ante, conseq, *w in rules:
        terms = [ants[n][lab] for n, lab in ante.items()]
        a = terms[0]
        for t in terms[1:]:
            a = a & t
        weight = w[0] if w else 1.0
        out = [cons[n][lab] % weight if weight != 1.0 else cons[n][lab] for n, lab in conseq.items()]
        sk_rules.append(ctrl.Rule(a, out, and_func=and_func))
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(sk_rules), clip_to_bounds=True, cache=False)
    return fs, sim


def _sk(sim, ins, outs, xs):
    """scikit-fuzzy's crisp outputs for crisp inputs xs (rows), scales applied here."""
    xs = np.asarray(xs, float)
    for i, (name, _, scale, _) in enumerate(ins):
        sim.input[name] = xs[:, i] * scale
    sim.compute()
    return np.column_stack([sim.output[name] * scale for name, _, scale, _ in outs])


def _ours(fs, xs, b=0, wo=0):
    """fuzzy_eval on each row, the block at p[b:], the work at w[wo:]."""
    blk = fs.pack()
    p = np.concatenate([np.full(b, 7.5), blk])
    w = np.full(wo + int(blk[E.H.work]), -3.0)  # scratch that is not zero: the kernels must write first
    out = []
    for x in np.asarray(xs, float):
        w[wo : wo + fs.n_in] = x
        E.fuzzy_eval(p, b, w, wo)
        out.append(w[wo + fs.n_in : wo + fs.n_in + fs.n_out].copy())
    return np.array(out)


# -- two inputs, one output, exact memberships ------------------------------------------------

G_E = np.linspace(-1.0, 1.0, 9)
G_D = np.array([-2.0, -1.5, -1.0, -0.25, 0.0, 0.5, 1.0, 1.75, 2.0])  # non-uniform
G_U = np.unique(np.concatenate([np.linspace(-1.0, 1.0, 21), [-0.71, 0.33, 0.47]]))  # non-uniform
INS_A = [
    (
        "e",
        G_E,
        0.5,
        [("N", "trap", (-1.0, -1.0, -0.5, 0.0)), ("Z", "tri", (-0.5, 0.0, 0.5)), ("P", "tri", (0.0, 1.0, 1.0))],
    ),
    ("d", G_D, 2.0, [("L", "tri", (-2.0, -2.0, 0.5)), ("H", "trap", (-1.0, 1.0, 2.0, 2.0))]),
]
OUTS_A = [
    (
        "u",
        G_U,
        3.0,
        [
            ("NB", "trap", (-1.0, -1.0, -0.7, -0.3)),
            ("Z", "tri", (-0.4, 0.0, 0.4)),
            ("PB", "tri", (0.2, 1.0, 1.0)),
            ("G", "gauss", (0.5, 0.2)),  # named by no rule: takes no part
        ],
    )
]
RULES_A = [
    ({"e": "N", "d": "L"}, {"u": "NB"}),
    ({"e": "Z"}, {"u": "Z"}),  # d unnamed
    ({"e": "P", "d": "H"}, {"u": "PB"}, 0.6),
    ({"e": "P", "d": "L"}, {"u": "Z"}),  # a second rule on Z: the cut is the larger firing
    ({"e": "N", "d": "H"}, {"u": "PB"}),
]


def _grid_points(n, lo, hi, seed):
    return np.random.default_rng(seed).uniform(lo, hi, size=(n, 2))


def test_two_inputs_exact_min_equals_skfuzzy():
    fs, sim = _both(INS_A, OUTS_A, RULES_A)
    # crisp inputs beyond both ends of each universe (scales 0.5 and 2): clipped
    xs = np.vstack([_grid_points(40, -2.6, 2.6, 1) * [1.0, 0.5], [[-5.0, -3.0], [5.0, 3.0], [1.1, -0.3], [0.2, 0.6]]])
    ref = _sk(sim, INS_A, OUTS_A, xs)
    got = _ours(fs, xs)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10)
    assert np.ptp(got) > 2.0  # the cases span the output


def test_a_block_at_an_offset_of_p_and_w_gives_the_same_outputs():
    fs, sim = _both(INS_A, OUTS_A, RULES_A)
    xs = _grid_points(12, -2.0, 2.0, 2) * [1.0, 0.4]
    np.testing.assert_allclose(_ours(fs, xs, b=5, wo=3), _sk(sim, INS_A, OUTS_A, xs), rtol=0, atol=1e-10)


def test_product_and_equals_skfuzzy():
    fs, sim = _both(INS_A, OUTS_A, RULES_A, and_method="prod")
    xs = _grid_points(30, -2.2, 2.2, 3) * [1.0, 0.5]
    ref = _sk(sim, INS_A, OUTS_A, xs)
    np.testing.assert_allclose(_ours(fs, xs), ref, rtol=0, atol=1e-10)
    fmin, _ = _both(INS_A, OUTS_A, RULES_A)
    assert np.max(np.abs(_ours(fmin, xs) - ref)) > 1e-3  # min and product differ on these inputs


# -- sampled memberships, two outputs --------------------------------------------------------

G_X = np.array([-1.0, -0.8, -0.45, -0.3, 0.0, 0.1, 0.35, 0.6, 0.62, 1.0])  # non-uniform
G_Y = np.linspace(-1.0, 1.0, 8)
INS_B = [
    ("x", G_X, 1.0, [("A", "gauss", (-0.6, 0.3)), ("B", "gauss", (0.2, 0.25)), ("C", "trap", (0.3, 0.7, 1.0, 1.0))]),
    ("y", G_Y, 1.5, [("L", "gauss", (-0.5, 0.4)), ("H", "tri", (-0.3, 0.6, 1.0))]),
]
OUTS_B = [
    ("v", np.linspace(-2.0, 2.0, 41), 1.0, [("N", "tri", (-2.0, -1.0, 0.0)), ("P", "gauss", (1.0, 0.5))]),
    (
        "z",
        np.linspace(0.0, 1.0, 26),
        -2.0,
        [("S", "trap", (0.0, 0.0, 0.2, 0.5)), ("M", "gauss", (0.5, 0.1)), ("B", "tri", (0.45, 1.0, 1.0))],
    ),
]
RULES_B = [
    ({"x": "A", "y": "L"}, {"v": "N", "z": "S"}),
    ({"x": "B"}, {"v": "P"}, 0.8),  # z unnamed
    ({"x": "C", "y": "H"}, {"z": "B"}),  # v unnamed
    ({"y": "H"}, {"z": "M", "v": "P"}, 0.5),
]


def test_sampled_gaussians_and_two_outputs_equal_skfuzzy():
    fs, sim = _both(INS_B, OUTS_B, RULES_B, fuzzify="sampled")
    rng = np.random.default_rng(4)
    xs = np.column_stack([rng.uniform(-1.3, 1.3, 60), rng.uniform(-0.8, 0.8, 60)])
    # on grid points, in the first and the last grid interval, and beyond the ends
    xs = np.vstack([xs, [[-0.3, 0.0], [0.62, 0.2], [-0.95, -0.6], [0.99, 0.6], [-1.0, 0.05], [1.0, -0.05]]])
    np.testing.assert_allclose(_ours(fs, xs), _sk(sim, INS_B, OUTS_B, xs), rtol=0, atol=1e-10)


def test_exact_gaussians_are_not_the_sampled_ones():
    """Between grid points the analytic Gaussian is not the interpolated one: fuzzify matters."""
    fs_s, sim = _both(INS_B, OUTS_B, RULES_B, fuzzify="sampled")
    fs_x, _ = _both(INS_B, OUTS_B, RULES_B, fuzzify="exact")
    xs = [[-0.6, -0.5], [0.25, 0.3]]
    ref = _sk(sim, INS_B, OUTS_B, xs)
    np.testing.assert_allclose(_ours(fs_s, xs), ref, rtol=0, atol=1e-10)
    assert np.max(np.abs(_ours(fs_x, xs) - ref)) > 1e-4


def test_interp_sampled_is_numpy_interp():
    grid = np.array([-1.0, -0.7, -0.2, 0.0, 0.05, 0.5, 0.9, 1.0])
    mf = np.array([0.0, 0.3, 0.9, 1.0, 0.8, 0.4, 0.1, 0.0])
    p = np.concatenate([[9.0, 9.0], grid, mf])
    xs = np.concatenate([grid, np.linspace(-1.0, 1.0, 37), [-0.99, 0.99, 0.049, 0.051]])
    got = [E.interp_sampled(p, 2, 2 + grid.size, grid.size, x) for x in xs]
    np.testing.assert_allclose(got, np.interp(xs, grid, mf), rtol=0, atol=1e-15)


# -- one rule: centroids worked by hand ------------------------------------------------------


def _one_rule(out_terms, grid, h, kind="tri"):
    """Input a on [0, 1], term R = (0, 1, 1): membership a; one rule a is R -> y is T; the cut is h."""
    a = Variable("a", (Term("R", "tri", (0.0, 1.0, 1.0)),), (0.0, 1.0))
    y = Variable("y", tuple(Term(lab, k, prm) for lab, k, prm in out_terms), tuple(grid))
    fs = FuzzySystem((a,), (y,), (Rule({"a": "R"}, {"y": out_terms[0][0]}),))
    return fs.evaluate(h)[0]


@pytest.mark.parametrize("h", [0.25, 0.6, 1.0])
def test_a_cut_rising_ramp_has_the_closed_form_centroid(h):
    # min(h, x) on [0, 1]: moment h^3/3 + h (1 - h^2)/2, area h^2/2 + h (1 - h)
    want = (h**3 / 3 + h * (1 - h**2) / 2) / (h**2 / 2 + h * (1 - h))
    assert _one_rule([("T", "tri", (0.0, 1.0, 1.0))], (0.0, 0.5, 1.0), h) == pytest.approx(want, rel=1e-12)


@pytest.mark.parametrize("h", [0.3, 0.8])
def test_a_cut_falling_ramp_has_the_closed_form_centroid(h):
    # min(h, 1 - x) on [0, 1]: the mirror image of the rising ramp
    want = 1.0 - (h**3 / 3 + h * (1 - h**2) / 2) / (h**2 / 2 + h * (1 - h))
    assert _one_rule([("T", "tri", (0.0, 0.0, 1.0))], (0.0, 0.25, 1.0), h) == pytest.approx(want, rel=1e-12)


def test_a_trapezoid_piece_and_a_triangle_centroid():
    # (-1, 1, 1) on the grid (-1, 0, 1), uncut: the triangle's centroid (-1 + 1 + 1)/3; the piece
    # from 0.5 to 1 over [0, 1] is the general trapezoid formula
    assert _one_rule([("T", "tri", (-1.0, 1.0, 1.0))], (-1.0, 0.0, 1.0), 1.0) == pytest.approx(1 / 3, rel=1e-12)
    # a triangle cut at 0.5 with its peak at 0: moment 0 by symmetry over [-1, 1]
    got = _one_rule([("T", "tri", (-1.0, 0.0, 1.0))], (-1.0, -0.5, 0.0, 0.5, 1.0), 0.5)
    assert got == pytest.approx(0.0, abs=1e-12)
    # a trapezoid (0, 0.3, 0.7, 1) uncut, on a grid holding its corners: centroid 0.5 by symmetry;
    # the asymmetric (0, 0.1, 0.3, 1): area 0.05 + 0.2 + 0.35 = 0.6, moment
    # 0.05 (2/3 0.1) + 0.2 (0.2) + 0.35 (0.3 + 0.7/3)
    assert _one_rule([("T", "trap", (0.0, 0.3, 0.7, 1.0))], (0.0, 0.3, 0.7, 1.0), 1.0) == pytest.approx(0.5, rel=1e-12)
    m = 0.05 * (2 / 3 * 0.1) + 0.2 * 0.2 + 0.35 * (0.3 + 0.7 / 3)
    assert _one_rule([("T", "trap", (0.0, 0.1, 0.3, 1.0))], (0.0, 0.1, 0.3, 1.0), 1.0) == pytest.approx(
        m / 0.6, rel=1e-12
    )


def test_two_cut_terms_their_maximum_worked_by_hand():
    # y on the grid (0, 1, 2, 3): L = (0, 0, 2) cut at a = 1 (whole) and R = (1, 3, 3) cut at
    # b = 0.5. The set is sampled where scikit-fuzzy samples it, at the grid and the cuts'
    # crossings (R's with 0.5 at x = 2; L's with 1 at x = 0), and linear between: 1, 0.5, 0.5,
    # 0.5 at x = 0, 1, 2, 3 (the kink of max(L, R) at x = 1.5 is not a sample point).
    # Area 0.75 + 2 * 0.5; moment int_0^1 x (1 - x/2) dx = 1/3 plus 0.5 (9 - 1)/2 = 2
    a = Variable("a", (Term("R", "tri", (0.0, 1.0, 1.0)),), (0.0, 1.0))
    b = Variable("b", (Term("R", "tri", (0.0, 1.0, 1.0)),), (0.0, 1.0))
    y = Variable("y", (Term("L", "tri", (0.0, 0.0, 2.0)), Term("R", "tri", (1.0, 3.0, 3.0))), (0.0, 1.0, 2.0, 3.0))
    fs = FuzzySystem((a, b), (y,), (Rule({"a": "R"}, {"y": "L"}), Rule({"b": "R"}, {"y": "R"})))
    assert fs.evaluate(1.0, 0.5)[0] == pytest.approx((1 / 3 + 2.0) / 1.75, rel=1e-12)


# -- nothing fires: the empty value ------------------------------------------------------------


def test_no_rule_firing_gives_the_empty_value_times_the_scale():
    a = Variable("a", (Term("L", "tri", (0.0, 0.0, 0.3)), Term("H", "tri", (0.7, 1.0, 1.0))), (0.0, 0.3, 0.7, 1.0))
    y = Variable("y", (Term("N", "tri", (-1.0, -1.0, 0.0)), Term("P", "tri", (0.0, 1.0, 1.0))), (-1.0, 0.0, 1.0), 2.0)
    rules = (Rule({"a": "L"}, {"y": "N"}), Rule({"a": "H"}, {"y": "P"}))
    fs = FuzzySystem((a,), (y,), rules, empty=0.37)
    assert fs.evaluate(0.5)[0] == pytest.approx(0.74, rel=1e-15)
    assert fs.evaluate(1.0)[0] == pytest.approx(2.0 * 2 / 3, rel=1e-12)  # P whole: its centroid 2/3
    sug = FuzzySystem(
        (a,),
        (Variable("y", (Term("N", "linear", (-1.0,)), Term("P", "linear", (1.0,))), (), 2.0),),
        rules,
        kind="sugeno",
        empty=-0.25,
    )
    assert sug.evaluate(0.5)[0] == -0.5
    assert sug.evaluate(0.1)[0] == pytest.approx(-2.0, rel=1e-15)


# -- Sugeno --------------------------------------------------------------------------------------

S_IN = [
    ("x", (-1.0, 1.0), 0.5, [("N", "tri", (-1.0, -1.0, 0.4)), ("P", "tri", (-0.6, 1.0, 1.0))]),
    ("y", (0.0, 2.0), 1.0, [("L", "tri", (0.0, 0.0, 2.0)), ("H", "tri", (0.0, 2.0, 2.0))]),
]
# consequents: (c0, c_x, c_y) or a constant
S_OUT = {
    "f": (("A", (0.5, 2.0, -1.0)), ("B", (-1.5,)), ("C", (1.0, 0.0, 3.0))),
    "g": (("K", (2.0,)), ("J", (0.0, 1.0, 1.0))),
}
S_RULES = [
    ({"x": "N", "y": "L"}, {"f": "A", "g": "K"}, 1.0),
    ({"x": "P", "y": "L"}, {"f": "B"}, 0.7),  # g unnamed
    ({"x": "P", "y": "H"}, {"f": "C", "g": "J"}, 1.0),
    ({"y": "H"}, {"g": "K"}, 0.4),  # x unnamed; f unnamed
]


def _tri(v, a, b, c):
    if v == b:
        return 1.0
    if a < v < b:
        return (v - a) / (b - a)
    if b < v < c:
        return (c - v) / (c - b)
    return 0.0


def _sugeno_ref(xy, scales_out, prod):
    xs = [min(max(xy[0] * 0.5, -1.0), 1.0), min(max(xy[1] * 1.0, 0.0), 2.0)]
    mf = {("x", lab): _tri(xs[0], *prm) for lab, _, prm in S_IN[0][3]}
    mf |= {("y", lab): _tri(xs[1], *prm) for lab, _, prm in S_IN[1][3]}
    out = []
    for k, name in enumerate(("f", "g")):
        cons = dict(S_OUT[name])
        num = den = 0.0
        for ante, conseq, w in S_RULES:
            ms = [mf[(n, lab)] for n, lab in ante.items()]
            f = (np.prod(ms) if prod else min(ms)) * w
            if name in conseq:
                c = list(cons[conseq[name]]) + [0.0] * (3 - len(cons[conseq[name]]))
                num += f * (c[0] + c[1] * xs[0] + c[2] * xs[1])
                den += f
        out.append(scales_out[k] * (num / den if den > 0 else 0.0))  # nothing fired: the empty value 0
    return out


@pytest.mark.parametrize("and_method", ["min", "prod"])
def test_sugeno_is_the_firing_weighted_mean(and_method):
    ins = tuple(_var(s) for s in S_IN)
    outs = (
        Variable("f", tuple(Term(lab, "linear", c) for lab, c in S_OUT["f"]), (), 1.5),
        Variable("g", tuple(Term(lab, "linear", c) for lab, c in S_OUT["g"]), (), -0.5),
    )
    fs = FuzzySystem(ins, outs, tuple(Rule(*r) for r in S_RULES), kind="sugeno", and_method=and_method)
    rng = np.random.default_rng(5)
    xs = np.column_stack([rng.uniform(-2.5, 2.5, 25), rng.uniform(-0.5, 2.5, 25)])
    xs = np.vstack([xs, [[-1.6, 0.0], [1.2, 0.3], [0.0, 2.0], [-2.0, 1.0], [-2.0, 0.0]]])  # the last: N and L are 1
    got = _ours(fs, xs, b=2, wo=1)
    ref = np.array([_sugeno_ref(x, (1.5, -0.5), and_method == "prod") for x in xs])
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-13)


def test_a_set_of_less_area_than_eps_is_divided_by_eps_as_skfuzzy_does():
    """scikit-fuzzy's centroid divides by max(area, eps): a rule of weight 1e-17 alone makes a set
    of area ~1e-17, whose 'centroid' is moment / eps (not a point of the universe)."""
    ins = [("a", (0.0, 1.0), 1.0, [("R", "tri", (0.0, 1.0, 1.0))])]
    outs = [("y", np.linspace(0.0, 1.0, 11), 1.0, [("T", "tri", (0.2, 0.6, 1.0))])]
    fs, sim = _both(ins, outs, [({"a": "R"}, {"y": "T"}, 1e-17)])
    xs = [[1.0], [0.5]]
    ref = _sk(sim, ins, outs, xs)
    got = _ours(fs, xs)
    np.testing.assert_allclose(got, ref, rtol=1e-12, atol=0)
    assert 0 < got[0, 0] < 0.1  # moment 0.6 * 0.4e-17 over eps: 0.0108, far below the term's 0.6


def test_a_rule_with_no_antecedent_fires_fully():
    """No antecedent: the firing is 1 times the weight (the AND of nothing), in both AND methods."""
    ins = tuple(_var(s) for s in S_IN)
    y = Variable("f", (Term("A", "linear", (4.0,)), Term("B", "linear", (-2.0,))), (), 1.0)
    for and_method in ("min", "prod"):
        fs = FuzzySystem(
            ins,
            (y,),
            (Rule({}, {"f": "A"}, 0.5), Rule({"x": "N", "y": "L"}, {"f": "B"})),
            kind="sugeno",
            and_method=and_method,
        )
        # x = -2 (scaled -1): N = 1; y = 0: L = 1; so (0.5 * 4 + 1 * -2) / 1.5 = 0; at y = 1: L = 0.5
        assert fs.evaluate(-2.0, 0.0)[0] == pytest.approx(0.0, abs=1e-15)
        assert fs.evaluate(-2.0, 1.0)[0] == pytest.approx((0.5 * 4.0 - 0.5 * 2.0) / 1.0, rel=1e-15)
