"""The mutation operators of ``make mutate``: a chosen subset of cosmic-ray's, and one of ours.

cosmic-ray's full set makes about 20 mutants of every arithmetic operator, most of them
``a * b`` -> ``a ^ b`` or ``a << b`` on floats, which die of a TypeError and say nothing about
the tests. The subset keeps the mutants a realistic bug looks like (see ``SELECTED``); the
one operator of ours, ``looplab/ScaleFloat``, is the bug the issue's hand check made: a float
coefficient 10 % off (``0.35`` -> ``0.385``).
"""

from __future__ import annotations

import re

import parso
from cosmic_ray.operators.operator import Example, Operator

# cosmic-ray operator names (``cosmic-ray operators`` lists them all) that ``make mutate`` runs
SELECTED = [
    # arithmetic into arithmetic (not into the bitwise operators: a TypeError on floats)
    r"core/ReplaceBinaryOperator_(Add|Sub|Mul|Div|FloorDiv|Mod|Pow)_(Add|Sub|Mul|Div)",
    r"core/ReplaceBinaryOperator_(BitAnd|BitOr)_(BitAnd|BitOr)",
    # order comparisons into one another, identity into its negation
    r"core/ReplaceComparisonOperator_(Eq|NotEq|Lt|LtE|Gt|GtE)_(Eq|NotEq|Lt|LtE|Gt|GtE)",
    r"core/ReplaceComparisonOperator_(Is_IsNot|IsNot_Is)",
    r"core/ReplaceUnaryOperator_(USub_UAdd|Delete_USub|Delete_Not)",
    r"core/(AddNot|ReplaceTrueWithFalse|ReplaceFalseWithTrue|ReplaceAndWithOr|ReplaceOrWithAnd)",
    r"core/(ReplaceBreakWithContinue|ReplaceContinueWithBreak|ZeroIterationForLoop)",
    r"core/NumberReplacer",
    r"looplab/ScaleFloat",
]


def selected(name: str) -> bool:
    return any(re.fullmatch(p, name) for p in SELECTED)


_FLOAT = re.compile(r"^[0-9_]*\.[0-9_]*([eE][-+]?[0-9_]+)?$|^[0-9_]+[eE][-+]?[0-9_]+$")


class ScaleFloat(Operator):
    """A float literal times 1.1 (a coefficient 10 % off); zero and integers are left alone
    (0.0 * 1.1 is 0.0; ``NumberReplacer`` moves integers by one)."""

    def mutation_positions(self, node):
        if isinstance(node, parso.python.tree.Number) and _FLOAT.match(node.value) and float(node.value) != 0.0:
            yield (node.start_pos, node.end_pos)

    def mutate(self, node, index):
        assert index == 0
        return parso.python.tree.Number(" " + repr(float(node.value) * 1.1), node.start_pos)

    @classmethod
    def examples(cls):
        return (Example("x = 0.5", "x = 0.55"), Example("x = 2e-3", "x = 0.0022"))


OURS = {"looplab/ScaleFloat": ScaleFloat}


def get_operator(name: str):
    """The operator class of ``name`` (ours, or cosmic-ray's plug-in)."""
    if name in OURS:
        return OURS[name]
    import cosmic_ray.plugins

    return cosmic_ray.plugins.get_operator(name)


def operator_names() -> list[str]:
    """The selected operators, cosmic-ray's first (in its order), then ours."""
    import cosmic_ray.plugins

    return [n for n in cosmic_ray.plugins.operator_names() if selected(n)] + [n for n in OURS if selected(n)]
