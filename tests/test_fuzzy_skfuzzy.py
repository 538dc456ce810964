"""The fuzzy engine against scikit-fuzzy's control system (independent implementation) on
random rule bases and thousands of random inputs; Sugeno against a numpy reference;
compiled = interpreted bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.controllers.fuzzy import engine as E
from looplab.controllers.fuzzy.system import FuzzySystem, Rule, Term, Variable, evenly_spaced, table_rules
from looplab.controllers.fuzzy.tables import LABELS7, TABLE1_DKP

pytest.importorskip("skfuzzy.control")
from looplab.controllers.fuzzy.reference import to_skfuzzy


def _random_var(rng, name, lo, hi, nterm, grid, on_grid: bool):
    """Random terms; with on_grid every corner is a grid point (piecewise-linear terms only)."""
    g = np.asarray(grid)
    terms = []
    for t in range(nterm):
        kind = rng.choice(["tri", "trap"] if on_grid else ["tri", "trap", "gauss"])
        if kind == "gauss":
            terms.append(Term(f"T{t}", "gauss", (rng.uniform(lo, hi), rng.uniform(0.05, 0.5) * (hi - lo))))
            continue
        k = 3 if kind == "tri" else 4
        if on_grid:
            # distinct corners: an interior vertical edge cannot be sampled (a shoulder only at an end)
            pts = np.sort(rng.choice(g, size=k, replace=False))
            if rng.random() < 0.3:
                pts[0], pts[1] = g[0], g[0]
        else:
            pts = np.sort(rng.uniform(lo, hi, k))
        terms.append(Term(f"T{t}", kind, tuple(pts)))
    return Variable(name, tuple(terms), tuple(g), 1.0)


def _random_system(seed: int, fuzzify: str):
    rng = np.random.default_rng(seed)
    n_in = int(rng.integers(1, 4))
    on_grid = fuzzify == "exact"
    ins = []
    for i in range(n_in):
        lo, hi = -rng.uniform(0.5, 3), rng.uniform(0.5, 3)
        # a non-uniform grid: the engine may not assume an even step
        grid = np.unique(np.concatenate([[lo, hi], rng.uniform(lo, hi, int(rng.integers(20, 60)))]))
        ins.append(_random_var(rng, f"x{i}", lo, hi, int(rng.integers(2, 6)), grid, on_grid))
    outs = []
    for k in range(2):
        lo, hi = -rng.uniform(0.1, 2), rng.uniform(0.1, 2)
        grid = np.linspace(lo, hi, int(rng.integers(30, 150)))
        outs.append(_random_var(rng, f"y{k}", lo, hi, int(rng.integers(2, 6)), grid, on_grid=False))
    rules = []
    for _ in range(int(rng.integers(3, 15))):
        named = [i for i in range(n_in) if rng.random() < 0.8] or [0]
        ante = {f"x{i}": f"T{int(rng.integers(len(ins[i].terms)))}" for i in named}
        cons = {f"y{k}": f"T{int(rng.integers(len(outs[k].terms)))}" for k in range(2) if rng.random() < 0.8}
        cons = cons or {"y0": "T0"}
        w = 1.0 if rng.random() < 0.7 else float(rng.uniform(0.2, 1.0))
        rules.append(Rule(ante, cons, w))
    return FuzzySystem(tuple(ins), tuple(outs), tuple(rules), fuzzify=fuzzify)


def _compare(fs, inputs):
    """Largest |ours - scikit-fuzzy| over the inputs and outputs, and how many were compared.

    scikit-fuzzy runs on the array of inputs at once (its vectorised path; 200x faster than
    one compute() per point). It raises on an output set with no area (ours gives the
    empty value), so only the inputs where some rule naming each output fires are compared."""
    p = fs.pack()
    w = np.zeros(int(p[E.H.work]))
    ours, keep = [], []
    wf = int(p[E.H.w_fire])
    for x in inputs:
        w[: fs.n_in] = x
        E.fuzzy_eval(p, 0, w, 0)
        fire = w[wf : wf + len(fs.rules)]
        keep.append(all(any(f > 0 and v.name in r.consequent for f, r in zip(fire, fs.rules)) for v in fs.outputs))
        ours.append(w[fs.n_in : fs.n_in + fs.n_out].copy())
    keep = np.array(keep)
    ours = np.array(ours)[keep]
    xs = np.asarray(inputs)[keep]
    sim, _, _ = to_skfuzzy(fs)
    for i, v in enumerate(fs.inputs):
        sim.input[v.name] = xs[:, i].astype(float)
    sim.compute()
    ref = np.column_stack([sim.output[v.name] for v in fs.outputs])
    return float(np.abs(ref - ours).max()), ours.size


@pytest.mark.parametrize("seed", range(6))
def test_random_rule_bases_sampled_equal_skfuzzy(seed):
    fs = _random_system(seed, "sampled")
    rng = np.random.default_rng(100 + seed)
    lo = np.array([v.grid[0] for v in fs.inputs])
    hi = np.array([v.grid[-1] for v in fs.inputs])
    xs = rng.uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), size=(400, fs.n_in))  # some clipped
    worst, n = _compare(fs, xs)
    assert n > 200
    assert worst < 1e-9


@pytest.mark.parametrize("seed", range(6, 10))
def test_random_rule_bases_exact_equal_skfuzzy_on_grid_corners(seed):
    """Piecewise-linear terms with their corners on the grid: the analytic memberships are
    scikit-fuzzy's interpolated ones."""
    fs = _random_system(seed, "exact")
    rng = np.random.default_rng(200 + seed)
    lo = np.array([v.grid[0] for v in fs.inputs])
    hi = np.array([v.grid[-1] for v in fs.inputs])
    worst, n = _compare(fs, rng.uniform(lo, hi, size=(400, fs.n_in)))
    assert n > 200
    assert worst < 1e-9


@pytest.mark.parametrize("shape", ["tri", "trap", "gauss"])
def test_table1_rule_base_equals_skfuzzy(shape):
    """The chapter's 7x7 Delta-Kp table over the e, ec universes of Sect. 5."""
    e = evenly_spaced("e", LABELS7, -3, 3, shape=shape, grid_step=0.05)
    ec = evenly_spaced("ec", LABELS7, -3, 3, shape=shape, grid_step=0.05)
    dk = evenly_spaced("dkp", LABELS7, -0.6, 0.6, shape=shape, grid_step=0.01)
    fs = FuzzySystem((e, ec), (dk,), table_rules({"dkp": TABLE1_DKP}, "e", "ec", LABELS7, LABELS7), fuzzify="sampled")
    xs = np.random.default_rng(7).uniform(-3.5, 3.5, size=(600, 2))
    worst, n = _compare(fs, xs)
    assert n == 600
    assert worst < 1e-9


def test_a_ten_percent_coefficient_error_is_seen():
    """The comparison is sharp: one term's corner moved by 10 % of its width changes outputs."""
    e = evenly_spaced("e", LABELS7, -3, 3, grid_step=0.05)
    dk = evenly_spaced("dkp", LABELS7, -0.6, 0.6, grid_step=0.01)
    rules = [Rule({"e": lab}, {"dkp": lab}) for lab in LABELS7]
    fs = FuzzySystem((e,), (dk,), rules)
    t = list(dk.terms)
    t[4] = Term("PS", "tri", (0.0, 0.22, 0.4))  # peak at 0.22 instead of 0.2
    bad = FuzzySystem((e,), (Variable("dkp", tuple(t), dk.grid),), rules)
    sim, _, _ = to_skfuzzy(fs)
    sim.input["e"] = 1.0
    sim.compute()
    assert abs(bad.evaluate(1.0)[0] - sim.output["dkp"]) > 1e-3
    assert abs(fs.evaluate(1.0)[0] - sim.output["dkp"]) < 1e-12


def _sugeno_reference(fs, x):
    """Zero-/first-order Sugeno in plain numpy (independent of the kernels)."""
    xs = np.clip(
        np.asarray(x) * [v.scale for v in fs.inputs], [v.grid[0] for v in fs.inputs], [v.grid[-1] for v in fs.inputs]
    )

    def mu(t, v):
        a = t.params
        if t.kind == "tri":
            return float(np.interp(v, [a[0], a[1], a[2]], [0, 1, 0])) if a[0] < a[1] < a[2] else None
        if t.kind == "gauss":
            return math.exp(-((v - a[0]) ** 2) / (2 * a[1] ** 2))
        return None

    num = np.zeros(fs.n_out)
    den = np.zeros(fs.n_out)
    for r in fs.rules:
        f = min(
            mu(
                fs.inputs[[v.name for v in fs.inputs].index(n)].terms[
                    fs.inputs[[v.name for v in fs.inputs].index(n)].index(lab)
                ],
                xs[[v.name for v in fs.inputs].index(n)],
            )
            for n, lab in r.antecedent.items()
        )
        f *= r.weight
        for k, v in enumerate(fs.outputs):
            if v.name in r.consequent:
                c = np.array(v.terms[v.index(r.consequent[v.name])].params)
                c = np.concatenate([c, np.zeros(1 + fs.n_in - c.size)])
                num[k] += f * (c[0] + c[1:] @ xs)
                den[k] += f
    return np.array([v.scale for v in fs.outputs]) * num / den


def test_sugeno_equals_numpy_reference():
    rng = np.random.default_rng(3)
    ins = tuple(
        Variable(
            f"x{i}", tuple(Term(f"T{t}", "gauss", (c, 0.6)) for t, c in enumerate((-1.0, 0.0, 1.0))), (-2.0, 2.0), 1.5
        )
        for i in range(2)
    )
    outs = (
        Variable("y0", tuple(Term(f"L{t}", "linear", tuple(rng.normal(size=3))) for t in range(3)), (), 2.0),
        Variable("y1", tuple(Term(f"C{t}", "linear", (float(t),)) for t in range(3)), (), 1.0),
    )
    rules = [
        Rule({"x0": f"T{i}", "x1": f"T{j}"}, {"y0": f"L{(i + j) % 3}", "y1": f"C{i}"}, 1.0 if i != j else 0.5)
        for i in range(3)
        for j in range(3)
    ]
    fs = FuzzySystem(ins, outs, tuple(rules), kind="sugeno")
    for x in rng.uniform(-2, 2, size=(300, 2)):
        np.testing.assert_allclose(fs.evaluate(*x), _sugeno_reference(fs, x), rtol=1e-12, atol=1e-12)


def test_compiled_equals_interpreted_bit_for_bit():
    from looplab.core.kernel import compiled

    e = evenly_spaced("e", LABELS7, -3, 3, shape="gauss", grid_step=0.05)
    ec = evenly_spaced("ec", LABELS7, -3, 3, grid_step=0.05)
    dk = evenly_spaced("dkp", LABELS7, -0.6, 0.6, grid_step=0.01)
    dki = evenly_spaced("dki", LABELS7, -0.6, 0.6, shape="trap", grid_step=0.013)
    fs = FuzzySystem(
        (e, ec), (dk, dki), table_rules({"dkp": TABLE1_DKP, "dki": TABLE1_DKP[::-1]}, "e", "ec", LABELS7, LABELS7)
    )
    p = fs.pack()
    fn = compiled(E.fuzzy_eval)
    xs = np.random.default_rng(11).uniform(-4, 4, size=(1000, 2))
    w1 = np.zeros(int(p[E.H.work]))
    w2 = w1.copy()
    for x in xs:
        w1[:2] = x
        w2[:2] = x
        E.fuzzy_eval(p, 0, w1, 0)
        fn(p, 0, w2, 0)
        assert w1[2:4].tobytes() == w2[2:4].tobytes()


def test_bad_input_is_one_line_before_work():
    e = evenly_spaced("e", LABELS7, -3, 3)
    with pytest.raises(ValueError, match="kind='cubic'"):
        Term("X", "cubic", (0, 1, 2))
    with pytest.raises(ValueError, match="no term 'XX'"):
        FuzzySystem((e,), (e.__class__("y", e.terms, e.grid),), (Rule({"e": "XX"}, {"y": "NB"}),)).pack()
    with pytest.raises(ValueError, match="non-decreasing"):
        Term("X", "tri", (0, 2, 1))
    with pytest.raises(ValueError, match="fuzzify"):
        FuzzySystem((e,), (e,), (), fuzzify="interp")
