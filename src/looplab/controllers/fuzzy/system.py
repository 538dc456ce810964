"""Fuzzy systems as frozen records, packed into the float block the kernels of
:mod:`looplab.controllers.fuzzy.engine` read.

A :class:`FuzzySystem` has input and output :class:`Variable`\\ s (each a universe, its
sampled grid, named :class:`Term`\\ s and a scaling factor) and :class:`Rule`\\ s naming
terms by label. :meth:`FuzzySystem.pack` checks everything before any work (one-line
``ValueError`` naming the field) and returns the block; :meth:`FuzzySystem.evaluate` runs
it once (interpreted) for a person or a test.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from ...core.layout import pack
from . import engine as E
from .membership import KINDS, T


@dataclass(frozen=True)
class Term:
    """A linguistic term: a membership function (scikit-fuzzy's formulas).

    Attributes
    ----------
    label : str
        Its name in the rules (``"NB"``).
    kind : str
        ``"tri"`` (params a, b, c), ``"trap"`` (a, b, c, d) or ``"gauss"`` (mean, sigma).
        For a Sugeno output: ``"linear"``, params ``(c0, c_1, ..., c_n)`` (a constant when
        only c0 is given).
    params : tuple of float
        In the variable's scaled units.
    """

    label: str
    kind: str
    params: tuple

    def __post_init__(self):
        p = tuple(float(v) for v in self.params)
        object.__setattr__(self, "params", p)
        if not all(math.isfinite(v) for v in p):
            raise ValueError(f"term {self.label}: params={p!r}: must be finite")
        need = {"tri": 3, "trap": 4, "gauss": 2}
        if self.kind == "linear":
            if not p:
                raise ValueError(f"term {self.label}: a linear consequent needs at least c0")
            return
        if self.kind not in need:
            raise ValueError(f"term {self.label}: kind={self.kind!r}: allowed tri, trap, gauss, linear")
        if len(p) != need[self.kind]:
            raise ValueError(f"term {self.label}: kind {self.kind} needs {need[self.kind]} params, got {len(p)}")
        if self.kind in ("tri", "trap") and list(p) != sorted(p):
            raise ValueError(f"term {self.label}: params={p!r}: must be non-decreasing")
        if self.kind == "gauss" and not p[1] > 0:
            raise ValueError(f"term {self.label}: sigma={p[1]!r}: must be > 0")

    def packed(self) -> list:
        """The term's record (:data:`looplab.controllers.fuzzy.membership.T`); the parameters
        it does not use are 0."""
        a, b, c, d = list(self.params) + [0.0] * (len(T) - 1 - len(self.params))
        return list(pack(T, kind=KINDS[self.kind], a=a, b=b, c=c, d=d))

    def sample(self, x: np.ndarray) -> np.ndarray:
        """The membership function on the points ``x`` (the kernel, point by point)."""
        from .membership import mf_at

        row = np.array(self.packed())
        return np.array([mf_at(row, 0, float(v)) for v in x])


@dataclass(frozen=True)
class Variable:
    """A fuzzy variable: a universe ``[lo, hi]`` sampled on ``grid``, its terms and a scale.

    Attributes
    ----------
    name : str
    terms : tuple of Term
    grid : tuple of float
        The discretised universe (increasing; its ends are the universe's bounds): where a
        Mamdani output is aggregated and defuzzified, and where an input's terms are sampled
        for ``fuzzify="sampled"``. Unused by a Sugeno output.
    scale : float
        Inputs: the crisp value times ``scale`` is the universe value (the quantisation
        factor, e.g. 3/e_max). Outputs: the defuzzified value times ``scale`` is the crisp
        output.
    """

    name: str
    terms: tuple
    grid: tuple = ()
    scale: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "terms", tuple(self.terms))
        object.__setattr__(self, "grid", tuple(float(v) for v in self.grid))
        labels = [t.label for t in self.terms]
        if not labels:
            raise ValueError(f"variable {self.name}: needs at least one term")
        if len(set(labels)) != len(labels):
            raise ValueError(f"variable {self.name}: term labels {labels!r} must be unique")
        if not (math.isfinite(self.scale)):
            raise ValueError(f"variable {self.name}: scale={self.scale!r}: must be finite")

    def index(self, label: str) -> int:
        for i, t in enumerate(self.terms):
            if t.label == label:
                return i
        raise ValueError(f"variable {self.name}: no term {label!r} (allowed: {', '.join(t.label for t in self.terms)})")

    def check_grid(self):
        g = np.asarray(self.grid)
        if g.size < 2 or not np.all(np.diff(g) > 0):
            raise ValueError(f"variable {self.name}: grid must have >= 2 increasing points")

    def sampled(self) -> np.ndarray:
        g = np.asarray(self.grid)
        return np.array([t.sample(g) for t in self.terms])


@dataclass(frozen=True)
class Rule:
    """``if input_1 is A and ... then output_k is C ...``.

    Attributes
    ----------
    antecedent : mapping
        Input name -> term label (inputs not named: any).
    consequent : mapping
        Output name -> term label.
    weight : float
        Multiplies the firing strength (scikit-fuzzy's ``WeightedTerm``), in [0, 1].
    """

    antecedent: Mapping
    consequent: Mapping
    weight: float = 1.0


@dataclass(frozen=True)
class FuzzySystem:
    """A Mamdani or Sugeno fuzzy system.

    Attributes
    ----------
    inputs, outputs : tuple of Variable
    rules : tuple of Rule
    kind : str
        ``"mamdani"`` (max-min, centroid) or ``"sugeno"`` (weighted average of linear
        consequents).
    fuzzify : str
        ``"exact"``: the analytic membership functions; ``"sampled"``: their interpolation on
        each input's grid (scikit-fuzzy's way; equal for piecewise-linear terms whose corners
        are grid points).
    and_method : str
        ``"min"`` or ``"prod"``.
    empty : float
        The output (before scaling) when no rule fires.
    """

    inputs: tuple
    outputs: tuple
    rules: tuple
    kind: str = "mamdani"
    fuzzify: str = "exact"
    and_method: str = "min"
    empty: float = 0.0
    meta: dict = field(default_factory=dict, compare=False)

    def __post_init__(self):
        for k in ("inputs", "outputs", "rules"):
            object.__setattr__(self, k, tuple(getattr(self, k)))
        if self.kind not in ("mamdani", "sugeno"):
            raise ValueError(f"kind={self.kind!r}: allowed mamdani, sugeno")
        if self.fuzzify not in ("exact", "sampled"):
            raise ValueError(f"fuzzify={self.fuzzify!r}: allowed exact, sampled")
        if self.and_method not in ("min", "prod"):
            raise ValueError(f"and_method={self.and_method!r}: allowed min, prod")
        if not self.inputs or not self.outputs:
            raise ValueError("a fuzzy system needs at least one input and one output")
        names = [v.name for v in (*self.inputs, *self.outputs)]
        if len(set(names)) != len(names):
            raise ValueError(f"variable names {names!r} must be unique")

    @property
    def n_in(self) -> int:
        return len(self.inputs)

    @property
    def n_out(self) -> int:
        return len(self.outputs)

    def _rule_rows(self) -> list:
        ins = {v.name: i for i, v in enumerate(self.inputs)}
        outs = {v.name: i for i, v in enumerate(self.outputs)}
        rows = []
        for n, r in enumerate(self.rules):
            row = [-1.0] * (self.n_in + self.n_out) + [float(r.weight)]
            if not (0.0 <= r.weight <= 1.0):
                raise ValueError(f"rule {n}: weight={r.weight!r}: must be in [0, 1]")
            for name, label in dict(r.antecedent).items():
                if name not in ins:
                    raise ValueError(f"rule {n}: {name!r} is not an input (allowed: {', '.join(ins)})")
                row[ins[name]] = float(self.inputs[ins[name]].index(label))
            if not r.consequent:
                raise ValueError(f"rule {n}: no consequent")
            for name, label in dict(r.consequent).items():
                if name not in outs:
                    raise ValueError(f"rule {n}: {name!r} is not an output (allowed: {', '.join(outs)})")
                row[self.n_in + outs[name]] = float(self.outputs[outs[name]].index(label))
            rows.append(row)
        return rows

    def pack(self) -> np.ndarray:
        """The float block of :mod:`looplab.controllers.fuzzy.engine` (offsets relative to its start)."""
        sugeno = self.kind == "sugeno"
        # the header's record offsets (one per input, then one per output); the header itself
        # is packed last, when the rules' and the scratch's places are known
        offsets = [0.0] * (self.n_in + self.n_out)
        body: list = []
        base = E.N_HEADER + len(offsets)
        mu = 0
        for i, v in enumerate(self.inputs):
            v.check_grid()
            for t in v.terms:
                if t.kind == "linear":
                    raise ValueError(f"input {v.name}: term {t.label}: linear terms are Sugeno outputs only")
            offsets[i] = base + len(body)
            s = v.sampled()
            body += list(pack(E.I, v, lo=v.grid[0], hi=v.grid[-1], n_terms=len(v.terms), n_grid=len(v.grid), mu=mu))
            for t in v.terms:
                body += t.packed()
            body += list(v.grid) + list(s.ravel())
            mu += len(v.terms)
        cap_max, nt_max = 0, 0
        for k, v in enumerate(self.outputs):
            offsets[self.n_in + k] = base + len(body)
            nt_max = max(nt_max, len(v.terms))
            if sugeno:
                body += list(pack(E.S, v, n_terms=len(v.terms)))
                for t in v.terms:
                    if t.kind != "linear" or len(t.params) not in (1, 1 + self.n_in):
                        raise ValueError(
                            f"output {v.name}: term {t.label}: a Sugeno consequent is linear with 1 or "
                            f"{1 + self.n_in} coefficients"
                        )
                    c = list(t.params) + [0.0] * (1 + self.n_in - len(t.params))
                    body += c
                continue
            v.check_grid()
            for t in v.terms:  # before sampling them: a linear term has no membership function
                if t.kind == "linear":
                    raise ValueError(f"output {v.name}: term {t.label}: linear terms need kind='sugeno'")
            s = v.sampled()
            # a cut crosses a sampled term at most once per monotone run of its samples
            cap = sum(_monotone_runs(row) for row in s)
            cap_max = max(cap_max, cap)
            body += list(pack(E.O, v, lo=v.grid[0], hi=v.grid[-1], n_terms=len(v.terms), n_grid=len(v.grid), cap=cap))
            for t in v.terms:
                body += t.packed()
            body += list(v.grid) + list(s.ravel())
        rules = self._rule_rows()
        rules_at = base + len(body)
        for row in rules:
            body += row
        # work: inputs, outputs, xs, mu, fire, cut, crossings
        w = self.n_in + self.n_out
        head = pack(
            E.H,
            kind=float(E.KIND_SUGENO if sugeno else E.KIND_MAMDANI),
            n_in=self.n_in,
            n_out=self.n_out,
            n_rules=len(rules),
            fuzzify=float(E.FUZZ_EXACT if self.fuzzify == "exact" else E.FUZZ_SAMPLED),
            and_method=float(E.AND_MIN if self.and_method == "min" else E.AND_PROD),
            empty=float(self.empty),
            rules=rules_at,
            w_xs=w,
            w_mu=w + self.n_in,
            w_fire=w + self.n_in + mu,
            w_cut=w + self.n_in + mu + len(rules),
            w_xb=w + self.n_in + mu + len(rules) + nt_max,
            work=w + self.n_in + mu + len(rules) + nt_max + cap_max,
        )
        return np.array([*head, *offsets, *body], dtype=float)

    def work_size(self) -> int:
        return int(self.pack()[E.H.work])

    def evaluate(self, *values: float) -> np.ndarray:
        """The crisp outputs for crisp inputs (interpreted, one evaluation)."""
        if len(values) != self.n_in:
            raise ValueError(
                f"evaluate: {len(values)} inputs for {self.n_in} ({', '.join(v.name for v in self.inputs)})"
            )
        p = self.pack()
        w = np.zeros(int(p[E.H.work]))
        w[: self.n_in] = values
        E.fuzzy_eval(p, 0, w, 0)
        return w[self.n_in : self.n_in + self.n_out].copy()


def _monotone_runs(y: np.ndarray) -> int:
    """Number of maximal non-decreasing / non-increasing runs of ``y`` (at least 1)."""
    d = np.sign(np.diff(y))
    d = d[d != 0]
    return 1 + int(np.count_nonzero(np.diff(d) != 0)) if d.size else 1


def evenly_spaced(
    name: str,
    labels: Sequence[str],
    lo: float,
    hi: float,
    shape: str = "tri",
    grid_step: float | None = None,
    scale: float = 1.0,
    overlap: float = 0.5,
) -> Variable:
    """``len(labels)`` terms evenly spaced on ``[lo, hi]``, the usual fuzzy-PID partition.

    ``shape``: ``"tri"`` (triangles, shoulders at both ends: memberships sum to 1),
    ``"gauss"`` (Gaussians on the same centres, neighbours crossing at ``overlap``), or
    ``"trap"`` (trapezoids with a flat top of a third of the spacing, shoulders at both ends).
    ``grid_step``: the discretised universe's step (default: a hundredth of the range).
    """
    n = len(labels)
    if n < 2:
        raise ValueError(f"variable {name}: need at least 2 labels")
    if not hi > lo:
        raise ValueError(f"variable {name}: need lo < hi (got {lo!r}, {hi!r})")
    c = np.linspace(lo, hi, n)
    h = c[1] - c[0]
    terms = []
    for i, lab in enumerate(labels):
        if shape == "tri":
            a = c[i] if i == 0 else c[i - 1]
            z = c[i] if i == n - 1 else c[i + 1]
            terms.append(Term(lab, "tri", (a, c[i], z)))
        elif shape == "trap":
            q = h / 6.0
            a = c[i] if i == 0 else c[i - 1] + q
            bb = c[i] if i == 0 else c[i] - q
            cc = c[i] if i == n - 1 else c[i] + q
            d = c[i] if i == n - 1 else c[i + 1] - q
            terms.append(Term(lab, "trap", (a, bb, cc, d)))
        elif shape == "gauss":
            if not 0 < overlap < 1:
                raise ValueError(f"overlap={overlap!r}: must be in (0, 1)")
            sigma = (h / 2.0) / math.sqrt(-2.0 * math.log(overlap))
            terms.append(Term(lab, "gauss", (c[i], sigma)))
        else:
            raise ValueError(f"shape={shape!r}: allowed tri, trap, gauss")
    step = (hi - lo) / 100.0 if grid_step is None else float(grid_step)
    if not step > 0:
        raise ValueError(f"grid_step={grid_step!r}: must be > 0")
    npts = int(round((hi - lo) / step)) + 1
    grid = tuple(np.linspace(lo, hi, npts))
    return Variable(name, tuple(terms), grid, scale)


def table_rules(tables: Mapping, row_input: str, col_input: str, row_labels, col_labels) -> list:
    """The rules of two-input tables, one rule per cell naming every output: ``tables[out][i][j]``
    is output ``out``'s term when ``row_input`` is ``row_labels[i]`` and ``col_input`` is
    ``col_labels[j]``."""
    for out, table in tables.items():
        if len(table) != len(row_labels) or any(len(r) != len(col_labels) for r in table):
            raise ValueError(f"rule table for {out}: need {len(row_labels)} rows of {len(col_labels)} labels")
    return [
        Rule(
            {row_input: row_labels[i], col_input: col_labels[j]},
            {out: table[i][j] for out, table in tables.items()},
        )
        for i in range(len(row_labels))
        for j in range(len(col_labels))
    ]
