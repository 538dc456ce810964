"""The fuzzy system's builders against their docstrings, worked by hand: evenly_spaced's three
partitions (triangles summing to 1, trapezoids with a flat top of a third of the spacing,
Gaussians crossing at the overlap), its default grid, table_rules; and every refusal of Term,
Variable, Rule, FuzzySystem and pack, each one line naming the field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from looplab.controllers.fuzzy.system import FuzzySystem, Rule, Term, Variable, evenly_spaced, table_rules

L5 = ("NB", "NS", "ZO", "PS", "PB")


def test_triangles_are_a_partition_of_unity_with_shoulders():
    v = evenly_spaced("e", L5, -2.0, 2.0)
    assert [t.params for t in v.terms] == [
        (-2.0, -2.0, -1.0),
        (-2.0, -1.0, 0.0),
        (-1.0, 0.0, 1.0),
        (0.0, 1.0, 2.0),
        (1.0, 2.0, 2.0),
    ]
    x = np.linspace(-2.0, 2.0, 41)
    np.testing.assert_allclose(sum(t.sample(x) for t in v.terms), 1.0, rtol=0, atol=1e-15)
    assert v.grid == tuple(np.linspace(-2.0, 2.0, 101))  # default step: a hundredth of the range
    assert v.scale == 1.0


def test_trapezoids_have_a_flat_top_of_a_third_of_the_spacing():
    v = evenly_spaced("e", ("N", "Z", "P"), -3.0, 3.0, shape="trap", grid_step=0.5, scale=2.0)
    q = 3.0 / 6.0  # spacing 3
    assert v.terms[0].params == (-3.0, -3.0, -3.0 + q, 0.0 - q)
    assert v.terms[1].params == pytest.approx((-3.0 + q, -q, q, 3.0 - q))
    assert v.terms[2].params == (0.0 + q, 3.0 - q, 3.0, 3.0)
    assert v.grid == tuple(np.linspace(-3.0, 3.0, 13)) and v.scale == 2.0


@pytest.mark.parametrize("overlap", [0.5, 0.25, 0.8])
def test_gaussians_cross_their_neighbours_at_the_overlap(overlap):
    v = evenly_spaced("e", L5, 0.0, 4.0, shape="gauss", overlap=overlap)
    for t, c in zip(v.terms, np.linspace(0.0, 4.0, 5)):
        assert t.params[0] == c
    mid = np.array([0.5, 1.5, 2.5, 3.5])
    for k, x in enumerate(mid):
        assert v.terms[k].sample([x])[0] == pytest.approx(overlap, rel=1e-12)
        assert v.terms[k + 1].sample([x])[0] == pytest.approx(overlap, rel=1e-12)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(labels=("A",)), "^variable e: need at least 2 labels$"),
        (dict(lo=1.0, hi=1.0), r"^variable e: need lo < hi \(got 1.0, 1.0\)$"),
        (dict(lo=2.0, hi=1.0), r"^variable e: need lo < hi"),
        (dict(shape="bell"), r"^shape='bell': allowed tri, trap, gauss$"),
        (dict(shape="gauss", overlap=1.0), r"^overlap=1.0: must be in \(0, 1\)$"),
        (dict(shape="gauss", overlap=0.0), r"^overlap=0.0: must be in \(0, 1\)$"),
        (dict(grid_step=0.0), r"^grid_step=0.0: must be > 0$"),
        (dict(grid_step=-0.1), r"^grid_step=-0.1: must be > 0$"),
    ],
)
def test_evenly_spaced_refusals(kw, message):
    args = dict(name="e", labels=L5, lo=-1.0, hi=1.0) | kw
    with pytest.raises(ValueError, match=message):
        evenly_spaced(**args)


def test_table_rules_one_rule_per_cell_naming_every_output():
    rules = table_rules(
        {"u": [["A", "B"], ["C", "D"]], "w": [["1", "2"], ["3", "4"]]}, "e", "ec", ("N", "P"), ("n", "p")
    )
    assert [(dict(r.antecedent), dict(r.consequent)) for r in rules] == [
        ({"e": "N", "ec": "n"}, {"u": "A", "w": "1"}),
        ({"e": "N", "ec": "p"}, {"u": "B", "w": "2"}),
        ({"e": "P", "ec": "n"}, {"u": "C", "w": "3"}),
        ({"e": "P", "ec": "p"}, {"u": "D", "w": "4"}),
    ]
    with pytest.raises(ValueError, match=r"^rule table for u: need 2 rows of 2 labels$"):
        table_rules({"u": [["A", "B"]]}, "e", "ec", ("N", "P"), ("n", "p"))
    with pytest.raises(ValueError, match=r"^rule table for u: need 2 rows of 2 labels$"):
        table_rules({"u": [["A", "B"], ["C"]]}, "e", "ec", ("N", "P"), ("n", "p"))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("T", "tri", (0.0, math.nan, 1.0)), r"^term T: params=\(0.0, nan, 1.0\): must be finite$"),
        (("T", "linear", ()), "^term T: a linear consequent needs at least c0$"),
        (("T", "bell", (0.0, 1.0)), r"^term T: kind='bell': allowed tri, trap, gauss, linear$"),
        (("T", "tri", (0.0, 1.0)), "^term T: kind tri needs 3 params, got 2$"),
        (("T", "trap", (0.0, 1.0, 2.0)), "^term T: kind trap needs 4 params, got 3$"),
        (("T", "gauss", (0.0, 1.0, 2.0)), "^term T: kind gauss needs 2 params, got 3$"),
        (("T", "tri", (0.0, 2.0, 1.0)), r"^term T: params=\(0.0, 2.0, 1.0\): must be non-decreasing$"),
        (("T", "trap", (0.0, 1.0, 3.0, 2.0)), "must be non-decreasing"),
        (("T", "gauss", (0.0, 0.0)), "^term T: sigma=0.0: must be > 0$"),
        (("T", "gauss", (0.0, -1.0)), "^term T: sigma=-1.0: must be > 0$"),
    ],
)
def test_term_refusals(args, message):
    with pytest.raises(ValueError, match=message):
        Term(*args)


def test_terms_at_their_edges_are_accepted():
    assert Term("T", "tri", (1.0, 1.0, 1.0)).params == (1.0, 1.0, 1.0)
    assert Term("T", "gauss", (0.0, 1e-9)).params == (0.0, 1e-9)
    assert Term("T", "linear", (2.0,)).params == (2.0,)


def test_variable_refusals():
    t = Term("A", "tri", (0.0, 0.5, 1.0))
    with pytest.raises(ValueError, match=r"^variable v: needs at least one term$"):
        Variable("v", ())
    with pytest.raises(ValueError, match=r"^variable v: term labels \['A', 'A'\] must be unique$"):
        Variable("v", (t, t))
    with pytest.raises(ValueError, match=r"^variable v: scale=inf: must be finite$"):
        Variable("v", (t,), (0.0, 1.0), math.inf)
    v = Variable("v", (t, Term("B", "tri", (0.5, 1.0, 1.0))), (0.0, 1.0))
    assert v.index("B") == 1
    with pytest.raises(ValueError, match=r"^variable v: no term 'C' \(allowed: A, B\)$"):
        v.index("C")
    for grid in ((0.0,), (0.0, 0.0, 1.0), (0.0, 1.0, 0.5)):
        with pytest.raises(ValueError, match=r"^variable v: grid must have >= 2 increasing points$"):
            Variable("v", (t,), grid).check_grid()


def small(**kw):
    a = Variable("a", (Term("L", "tri", (0.0, 0.0, 1.0)), Term("H", "tri", (0.0, 1.0, 1.0))), (0.0, 0.5, 1.0))
    y = Variable("y", (Term("L", "tri", (0.0, 0.0, 1.0)), Term("H", "tri", (0.0, 1.0, 1.0))), (0.0, 0.5, 1.0))
    args = dict(inputs=(a,), outputs=(y,), rules=(Rule({"a": "L"}, {"y": "L"}), Rule({"a": "H"}, {"y": "H"}))) | kw
    return FuzzySystem(**args)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        (dict(kind="tsk"), r"^kind='tsk': allowed mamdani, sugeno$"),
        (dict(fuzzify="approx"), r"^fuzzify='approx': allowed exact, sampled$"),
        (dict(and_method="max"), r"^and_method='max': allowed min, prod$"),
        (dict(inputs=()), "^a fuzzy system needs at least one input and one output$"),
        (dict(outputs=()), "^a fuzzy system needs at least one input and one output$"),
    ],
)
def test_system_refusals(kw, message):
    with pytest.raises(ValueError, match=message):
        small(**kw)


def test_variable_names_must_be_unique():
    s = small()
    with pytest.raises(ValueError, match=r"^variable names \['a', 'a'\] must be unique$"):
        FuzzySystem(s.inputs, (replace_name(s.outputs[0], "a"),), s.rules)


def replace_name(v, name):
    return Variable(name, v.terms, v.grid, v.scale)


@pytest.mark.parametrize(
    ("rule", "message"),
    [
        (Rule({"a": "L"}, {"y": "L"}, 1.5), r"^rule 0: weight=1.5: must be in \[0, 1\]$"),
        (Rule({"a": "L"}, {"y": "L"}, -0.1), r"^rule 0: weight=-0.1: must be in \[0, 1\]$"),
        (Rule({"b": "L"}, {"y": "L"}), r"^rule 0: 'b' is not an input \(allowed: a\)$"),
        (Rule({"a": "L"}, {}), "^rule 0: no consequent$"),
        (Rule({"a": "L"}, {"z": "L"}), r"^rule 0: 'z' is not an output \(allowed: y\)$"),
    ],
)
def test_rule_refusals(rule, message):
    with pytest.raises(ValueError, match=message):
        small(rules=(rule,)).pack()


def test_rule_weights_at_0_and_1_are_accepted_and_scale_the_firing():
    # one rule fires: the centroid of the cut output term does not depend on the cut's height...
    full = small(rules=(Rule({"a": "H"}, {"y": "H"}, 1.0),))
    assert full.evaluate(1.0)[0] == pytest.approx(2.0 / 3.0, abs=1e-12)  # centroid of (0, 1, 1)
    # ...but a zero weight fires nothing: the empty value
    none = small(rules=(Rule({"a": "H"}, {"y": "H"}, 0.0),), empty=0.25)
    assert none.evaluate(1.0)[0] == 0.25


def test_pack_refusals():
    s = small()
    lin = Variable("a", (Term("L", "linear", (1.0,)),), (0.0, 1.0))
    with pytest.raises(ValueError, match=r"^input a: term L: linear terms are Sugeno outputs only$"):
        FuzzySystem((lin,), s.outputs, (Rule({"a": "L"}, {"y": "L"}),)).pack()
    out_lin = Variable("y", (Term("L", "linear", (1.0,)),), (0.0, 1.0))
    with pytest.raises(ValueError, match=r"^output y: term L: linear terms need kind='sugeno'$"):
        FuzzySystem(s.inputs, (out_lin,), (Rule({"a": "L"}, {"y": "L"}),)).pack()
    bad = Variable("y", (Term("L", "linear", (1.0, 2.0, 3.0)),))
    with pytest.raises(ValueError, match=r"^output y: term L: a Sugeno consequent is linear with 1 or 2 coefficients$"):
        FuzzySystem(s.inputs, (bad,), (Rule({"a": "L"}, {"y": "L"}),), kind="sugeno").pack()
    with pytest.raises(ValueError, match=r"^evaluate: 2 inputs for 1 \(a\)$"):
        s.evaluate(0.1, 0.2)


def test_sugeno_is_the_firing_weighted_mean_of_its_linear_consequents():
    # memberships of a = x: L = 1 - x, H = x; consequents 1 (constant) and 2 + 3 a
    s = small()
    y = Variable("y", (Term("C", "linear", (1.0,)), Term("R", "linear", (2.0, 3.0))))
    sug = FuzzySystem(s.inputs, (y,), (Rule({"a": "L"}, {"y": "C"}), Rule({"a": "H"}, {"y": "R"})), kind="sugeno")
    for x in (0.0, 0.25, 0.6, 1.0):
        want = ((1 - x) * 1.0 + x * (2.0 + 3.0 * x)) / 1.0
        assert sug.evaluate(x)[0] == pytest.approx(want, abs=1e-12)
