"""FuzzySystem.pack's block, read back by the engine, on systems whose inputs and outputs all have
different sizes (term counts, grid lengths), against scikit-fuzzy's control system built here
from the same typed numbers; the Sugeno block against the weighted mean in numpy; the work
size and the crossing capacity counted by hand from the layout pack() documents (work: inputs,
outputs, scaled inputs, one membership per input term, one firing per rule, one cut per term of
the largest output, the crossings: one per monotone run of each sampled output term). Fast
enough to rerun for every mutant of controllers/fuzzy/system.py."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.controllers.fuzzy import engine as E
from looplab.controllers.fuzzy.system import FuzzySystem, Rule, Term, Variable, _monotone_runs

fuzz = pytest.importorskip("skfuzzy")
from skfuzzy import control as ctrl  # noqa: E402

MF = {"tri": fuzz.trimf, "trap": fuzz.trapmf}


def _sk_mf(grid, kind, prm):
    if kind == "gauss":
        return fuzz.gaussmf(grid, prm[0], prm[1])
    return MF[kind](grid, list(prm))


# three inputs with 2, 3 and 4 terms on grids of different lengths; corners on the grids
INS = [
    ("a", np.linspace(0.0, 1.0, 5), 2.0, [("L", "tri", (0.0, 0.0, 1.0)), ("H", "tri", (0.0, 1.0, 1.0))]),
    (
        "b",
        np.linspace(-3.0, 3.0, 13),
        1.0,
        [("N", "trap", (-3.0, -3.0, -1.5, 0.0)), ("Z", "tri", (-1.5, 0.0, 1.5)), ("P", "trap", (0.0, 1.5, 3.0, 3.0))],
    ),
    (
        "c",
        np.array([-1.0, -0.5, -0.25, 0.0, 0.5, 1.0, 2.0]),
        0.5,
        [
            ("W", "tri", (-1.0, -1.0, 0.0)),
            ("X", "tri", (-0.5, -0.25, 0.5)),
            ("Y", "tri", (-0.25, 0.5, 1.0)),
            ("Z", "trap", (0.5, 1.0, 2.0, 2.0)),
        ],
    ),
]
# two outputs: 3 terms on 31 points and 5 terms (one a Gaussian, one named by no rule) on 17
OUTS = [
    (
        "u",
        np.linspace(-1.5, 1.5, 31),
        4.0,
        [("N", "tri", (-1.5, -1.5, 0.0)), ("Z", "tri", (-0.6, 0.0, 0.6)), ("P", "tri", (0.0, 1.5, 1.5))],
    ),
    (
        "v",
        np.linspace(0.0, 2.0, 17),
        0.5,
        [
            ("S", "tri", (0.0, 0.0, 0.7)),
            ("M", "gauss", (1.0, 0.3)),
            ("B", "trap", (1.2, 1.6, 2.0, 2.0)),
            ("Q", "tri", (0.2, 0.9, 1.3)),
            ("R", "tri", (0.5, 1.0, 1.5)),  # no rule names it
        ],
    ),
]
RULES = [
    ({"a": "L", "b": "N"}, {"u": "N", "v": "S"}, 1.0),
    ({"a": "H", "c": "Z"}, {"u": "P"}, 0.9),
    ({"b": "Z"}, {"u": "Z", "v": "M"}, 1.0),
    ({"b": "P", "c": "Y"}, {"v": "B"}, 0.6),
    ({"a": "H", "b": "P"}, {"v": "Q", "u": "P"}, 1.0),
    ({"c": "W"}, {"v": "S"}, 1.0),
    ({"c": "X", "a": "L"}, {"u": "Z"}, 0.3),
]


def _mf(name, lab, v):
    """scikit-fuzzy's trimf / trapmf formulas, typed, for an input term of INS at the scaled value v."""
    prm = {spec[0]: {t[0]: t[2] for t in spec[3]} for spec in INS}[name][lab]
    if len(prm) == 3:
        a, b, c = prm
        if v == b:
            return 1.0
        return (v - a) / (b - a) if a < v < b else ((c - v) / (c - b) if b < v < c else 0.0)
    a, b, c, d = prm
    if v < a or v > d:
        return 0.0
    if b <= v <= c:
        return 1.0
    return (v - a) / (b - a) if v < b else (d - v) / (d - c)


def _scaled(x):
    return np.clip(np.asarray(x) * [2.0, 1.0, 0.5], [0.0, -3.0, -1.0], [1.0, 3.0, 2.0])


def _fires(rules, x, out):
    """Whether some rule naming output ``out`` fires at crisp x."""
    xs = _scaled(x)
    return any(
        out in cons and min(_mf(n, lab, xs["abc".index(n)]) for n, lab in ante.items()) * w > 0
        for ante, cons, w in rules
    )


def _var(spec):
    name, grid, scale, terms = spec
    return Variable(name, tuple(Term(lab, kind, prm) for lab, kind, prm in terms), tuple(grid), scale)


def _system(**kw):
    return FuzzySystem(tuple(_var(s) for s in INS), tuple(_var(s) for s in OUTS), tuple(Rule(*r) for r in RULES), **kw)


def _skfuzzy(xs):
    ants, cons = {}, {}
    for name, grid, _, terms in INS:
        ants[name] = ctrl.Antecedent(np.asarray(grid, float), name)
        for lab, kind, prm in terms:
            ants[name][lab] = _sk_mf(ants[name].universe, kind, prm)
    named = {(n, lab) for r in RULES for n, lab in r[1].items()}
    for name, grid, _, terms in OUTS:
        cons[name] = ctrl.Consequent(np.asarray(grid, float), name, defuzzify_method="centroid")
        for lab, kind, prm in terms:
            if (name, lab) in named:
                cons[name][lab] = _sk_mf(cons[name].universe, kind, prm)
    rules = []
    for ante, conseq, w in RULES:
        terms = [ants[n][lab] for n, lab in ante.items()]
        a = terms[0]
        for t in terms[1:]:
            a = a & t
        rules.append(ctrl.Rule(a, [cons[n][lab] % w if w != 1.0 else cons[n][lab] for n, lab in conseq.items()]))
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules), clip_to_bounds=True, cache=False)
    for i, (name, _, scale, _) in enumerate(INS):
        sim.input[name] = xs[:, i] * scale
    sim.compute()
    return np.column_stack([sim.output[name] * scale for name, _, scale, _ in OUTS])


def _inputs():
    rng = np.random.default_rng(8)
    # crisp inputs (scales 2, 1, 0.5), a few beyond the universes
    xs = np.column_stack([rng.uniform(-0.1, 0.6, 30), rng.uniform(-3.5, 3.5, 30), rng.uniform(-2.4, 4.4, 30)])
    return np.vstack([xs, [[0.25, 0.0, 1.0], [0.5, 3.0, 4.0], [0.0, -3.0, -2.0]]])


@pytest.mark.parametrize("fuzzify", ["exact", "sampled"])
def test_three_inputs_two_outputs_equal_skfuzzy(fuzzify):
    fs = _system(fuzzify=fuzzify)
    xs = _inputs()
    got = np.array([fs.evaluate(*x) for x in xs])
    keep = np.array([_fires(RULES, x, "u") and _fires(RULES, x, "v") for x in xs])
    assert keep.sum() >= 25  # scikit-fuzzy refuses an output that no rule reaches
    np.testing.assert_allclose(got[keep], _skfuzzy(xs[keep]), rtol=0, atol=1e-10)
    for x, y in zip(xs[~keep], got[~keep]):  # there: the empty value 0 on each unreached output
        assert [y[0] if not _fires(RULES, x, "u") else 0.0, y[1] if not _fires(RULES, x, "v") else 0.0] == [0.0, 0.0]
    assert np.ptp(got[:, 0]) > 3.0 and np.ptp(got[:, 1]) > 0.3


def test_work_size_and_crossing_capacity_by_hand():
    fs = _system()
    # inputs 3 + outputs 2 + scaled inputs 3 + memberships 2 + 3 + 4 + firings 7 + cuts 5
    # + crossings: u's terms run 1 (N falls), 2, 1 (P rises) = 4; v's 1 + 2 + 1 + 2 + 2 = 8; the larger
    assert fs.work_size() == 3 + 2 + 3 + 9 + 7 + 5 + 8
    p = fs.pack()
    o_u = int(p[E.N_HEADER + 3])
    o_v = int(p[E.N_HEADER + 4])
    assert (p[o_u + E.O.cap], p[o_v + E.O.cap]) == (4.0, 8.0)
    assert (p[o_u + E.O.n_terms], p[o_u + E.O.n_grid], p[o_v + E.O.n_terms], p[o_v + E.O.n_grid]) == (
        3.0,
        31.0,
        5.0,
        17.0,
    )
    assert p[E.H.n_in] == 3 and p[E.H.n_out] == 2 and p[E.H.n_rules] == 7
    # a rule row: the antecedent's term per input (-1: not named), the consequent's per output, the weight
    rb = int(p[E.H.rules])
    assert list(p[rb : rb + 18]) == [
        *(0.0, 0.0, -1.0, 0.0, 0.0, 1.0),  # a L, b N -> u N, v S
        *(1.0, -1.0, 3.0, 2.0, -1.0, 0.9),  # a H, c Z -> u P, weight 0.9
        *(-1.0, 1.0, -1.0, 1.0, 1.0, 1.0),  # b Z -> u Z, v M
    ]


def test_each_output_gets_the_largest_crossing_count_it_needs():
    """A cut crossing every run of a wavy term: with fewer slots than runs the set loses points."""
    x = Variable("x", (Term("A", "tri", (0.0, 1.0, 1.0)),), (0.0, 1.0))
    wavy = Variable(
        "y",
        (Term("T", "gauss", (0.0, 0.15)), Term("U", "gauss", (0.5, 0.15)), Term("V", "gauss", (1.0, 0.15))),
        tuple(np.linspace(0.0, 1.0, 41)),
    )
    rules = (Rule({"x": "A"}, {"y": "T"}), Rule({"x": "A"}, {"y": "U"}), Rule({"x": "A"}, {"y": "V"}))
    fs = FuzzySystem((x,), (wavy,), rules)
    p = fs.pack()
    assert p[int(p[E.N_HEADER + 1]) + E.O.cap] == 1 + 2 + 1
    a = ctrl.Antecedent(np.array([0.0, 1.0]), "x")
    a["A"] = fuzz.trimf(a.universe, [0.0, 1.0, 1.0])
    y = ctrl.Consequent(np.linspace(0.0, 1.0, 41), "y", defuzzify_method="centroid")
    for lab, m in (("T", 0.0), ("U", 0.5), ("V", 1.0)):
        y[lab] = fuzz.gaussmf(y.universe, m, 0.15)
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem([ctrl.Rule(a["A"], y[t]) for t in "TUV"]))
    for h in (0.3, 0.55, 0.83):
        sim.input["x"] = h
        sim.compute()
        assert fs.evaluate(h)[0] == pytest.approx(sim.output["y"], abs=1e-10)


@pytest.mark.parametrize(
    ("y", "runs"),
    [
        ([0.0, 1.0, 0.0], 2),
        ([0.0, 0.0, 1.0, 1.0], 1),
        ([1.0, 1.0, 0.0], 1),
        ([1.0, 0.0, 1.0, 0.0], 3),
        ([0.0, 0.5, 0.5, 1.0, 0.2], 2),
        ([0.3, 0.3, 0.3], 1),
        ([0.7], 1),
        ([0.0, 1.0, 1.0, 0.0, 0.0, 1.0], 3),
    ],
)
def test_monotone_runs_counted_by_hand(y, runs):
    assert _monotone_runs(np.array(y)) == runs


def test_sugeno_block_with_three_inputs_and_two_outputs():
    # consequents of 1 or 1 + 3 coefficients (c0, c_a, c_b, c_c); output f has 3 terms, g 2
    f = Variable(
        "f",
        (
            Term("A", "linear", (1.0, 2.0, -1.0, 0.5)),
            Term("B", "linear", (-2.0,)),
            Term("C", "linear", (0.0, 0.0, 1.0, 3.0)),
        ),
        (),
        2.0,
    )
    g = Variable("g", (Term("K", "linear", (0.5,)), Term("J", "linear", (1.0, -1.0, 0.0, 2.0))), (), -1.0)
    rules = (
        Rule({"a": "L", "b": "N"}, {"f": "A", "g": "K"}),
        Rule({"b": "Z"}, {"f": "B"}, 0.5),
        Rule({"a": "H", "c": "Y"}, {"g": "J", "f": "C"}),
        Rule({"c": "Z"}, {"g": "K"}, 0.8),
    )
    ins = tuple(_var(s) for s in INS)
    fs = FuzzySystem(ins, (f, g), rules, kind="sugeno", empty=0.125)

    coef = {
        "A": (1.0, 2.0, -1.0, 0.5),
        "B": (-2.0, 0.0, 0.0, 0.0),
        "C": (0.0, 0.0, 1.0, 3.0),
        "K": (0.5, 0.0, 0.0, 0.0),
        "J": (1.0, -1.0, 0.0, 2.0),
    }
    for x in _inputs()[:15]:
        xs = _scaled(x)
        want = []
        for name, scale in (("f", 2.0), ("g", -1.0)):
            num = den = 0.0
            for r in rules:
                fire = min(_mf(n, lab, xs["abc".index(n)]) for n, lab in r.antecedent.items()) * r.weight
                if name in r.consequent:
                    c = coef[r.consequent[name]]
                    num += fire * (c[0] + np.dot(c[1:], xs))
                    den += fire
            want.append(scale * (num / den if den > 0 else 0.125))
        np.testing.assert_allclose(fs.evaluate(*x), want, rtol=1e-12, atol=1e-12)
    # work: 3 + 2 + 3 + 9 memberships + 4 firings + 3 cuts (the larger output), no crossings
    assert fs.work_size() == 3 + 2 + 3 + 9 + 4 + 3


def test_two_labels_are_enough_for_a_partition():
    from looplab.controllers.fuzzy.system import evenly_spaced

    v = evenly_spaced("e", ("N", "P"), -1.0, 3.0, grid_step=2.0)
    assert [t.params for t in v.terms] == [(-1.0, -1.0, 3.0), (-1.0, 3.0, 3.0)]
    assert v.grid == (-1.0, 1.0, 3.0)


def test_lists_become_tuples_and_meta_takes_no_part_in_equality():
    """The records are frozen values: lists given are stored as tuples (the docstrings' types), and
    two systems that differ only in their ``meta`` notes are equal."""
    a = _var(INS[0])
    y = _var(OUTS[0])
    r = Rule({"a": "L"}, {"u": "N"})
    listed = FuzzySystem([a], [y], [r], meta={"source": "a note"})
    assert isinstance(listed.inputs, tuple) and isinstance(listed.outputs, tuple) and isinstance(listed.rules, tuple)
    assert listed == FuzzySystem((a,), (y,), (r,))
    v = Variable("v", [Term("A", "tri", [0, 0.5, 1])], [0, 1], 2)
    assert v.terms == (Term("A", "tri", (0.0, 0.5, 1.0)),) and v.grid == (0.0, 1.0)
    assert isinstance(v.terms[0].params[0], float) and isinstance(v.grid[0], float)


def test_a_sugeno_output_refuses_membership_terms_even_of_the_right_length():
    a = _var(INS[0])
    for t in (Term("G", "gauss", (0.0, 1.0)), Term("T", "tri", (0.0, 0.5, 1.0))):
        y = Variable("y", (t,))
        with pytest.raises(ValueError, match=rf"^output y: term {t.label}: a Sugeno consequent is linear with 1 or 2 "):
            FuzzySystem((a,), (y,), (Rule({"a": "L"}, {"y": t.label}),), kind="sugeno").pack()


@pytest.mark.parametrize("shape", ["square", "bell", "Gauss", "triangle"])
def test_only_the_three_shapes_are_built(shape):
    from looplab.controllers.fuzzy.system import evenly_spaced

    with pytest.raises(ValueError, match=rf"^shape='{shape}': allowed tri, trap, gauss$"):
        evenly_spaced("e", ("N", "P"), -1.0, 1.0, shape=shape)


@pytest.mark.parametrize("overlap", [1.5, -0.5])
def test_an_overlap_outside_0_1_is_refused(overlap):
    from looplab.controllers.fuzzy.system import evenly_spaced

    with pytest.raises(ValueError, match=rf"^overlap={overlap}: must be in \(0, 1\)$"):
        evenly_spaced("e", ("N", "P"), -1.0, 1.0, shape="gauss", overlap=overlap)


def test_gaussians_cross_their_neighbours_at_one_half_by_default():
    """evenly_spaced's documented default overlap is 0.5: with no overlap given, neighbouring
    Gaussians meet at 0.5 halfway between their centres (scikit-fuzzy's gaussmf on the terms'
    parameters), i.e. sigma = (h / 2) / sqrt(2 ln 2) for the spacing h."""
    from looplab.controllers.fuzzy.system import evenly_spaced

    v = evenly_spaced("e", ("NB", "NS", "ZO", "PS", "PB"), -2.0, 6.0, shape="gauss")
    centres = np.linspace(-2.0, 6.0, 5)
    for t, c in zip(v.terms, centres):
        assert t.params[0] == c
        assert t.params[1] == pytest.approx(1.0 / np.sqrt(2.0 * np.log(2.0)), rel=1e-12)
    for k, x in enumerate(0.5 * (centres[:-1] + centres[1:])):
        for t in (v.terms[k], v.terms[k + 1]):
            assert fuzz.gaussmf(np.array([x]), *t.params)[0] == pytest.approx(0.5, rel=1e-12)


def test_a_fuzzy_system_is_a_frozen_record():
    """The module's records are frozen (a packed block or a controller built from a system cannot
    go stale behind its back): assigning a field of FuzzySystem, Variable, Term or Rule raises
    dataclasses' FrozenInstanceError, and the system still packs to the same block."""
    import dataclasses

    fs = _system()
    before = fs.pack()
    for obj, name, value in (
        (fs, "kind", "sugeno"),
        (fs, "rules", ()),
        (fs.inputs[0], "scale", 3.0),
        (fs.inputs[0].terms[0], "params", (0.0, 0.5, 1.0)),
        (fs.rules[0], "weight", 0.5),
    ):
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, name, value)
    np.testing.assert_array_equal(fs.pack(), before)
