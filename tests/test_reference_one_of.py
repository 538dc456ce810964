"""``engine.references.one_of``: two reference kernels behind one, the choice a parameter.

A run with ``one_of(ref, other_kernel)`` must give the bits of the run with ``ref`` itself
(the same arithmetic and state), whichever of the pair ``ref`` runs; both orders must be one
kernel (one compiled loop); compiled with numba's inlining on, the pair must be inlined into
the binding that calls it as every kernel is, not compiled and called as a function of its
own (``core.kernel._callee_form``).

Plant ``x' = u - x`` under ``u = r`` (a controller that passes its reference on): the two
references are steps (1 from t = 0.2 s) and a sine (amplitude 0.5 at 2 Hz), so the runs
differ and each is checked against its own reference's samples in the trace.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from looplab.core.kernel import kernel
from looplab.engine import mimo as M
from looplab.engine.frame import F_R
from looplab.engine.references import one_of, sine, sine_ref, steps, steps_ref
from looplab.engine.system import Run, SystemController, SystemPlant

TS = 0.05


@kernel
def first_order(x, uc, w, p, dx):
    dx[0] = uc[0] - x[0]


@kernel
def the_state(x, uc, p, y):
    y[0] = x[0]


@kernel
def pass_reference(s, p, frame, u):
    u[0] = frame[F_R, 0]


PLANT = SystemPlant(first_order, the_state, np.zeros(1), np.zeros(1), ("x",), ("u",), ("y",), name="lag")
CTRL = SystemController(pass_reference, np.zeros(1), np.zeros(1), TS)
STEPS = steps(("y",), {"y": [(0.0, 0.0), (0.2, 1.0)]})
SINE = sine(("y",), {"y": {"amplitude": 0.5, "frequency": 2.0}})
RUN = Run(duration=1.0, substeps=2)


def _run(ref, backend="python"):
    return M.simulate_system(PLANT, CTRL, ref, RUN, backend=backend)


def _same(a, b) -> bool:
    return a.final_state == b.final_state and all(a.signals[k].tobytes() == b.signals[k].tobytes() for k in a.signals)


@pytest.mark.parametrize("which", ["steps", "sine"])
def test_one_of_runs_its_own_reference_bit_for_bit(which):
    ref, other = (STEPS, sine_ref) if which == "steps" else (SINE, steps_ref)
    alone = _run(ref)
    assert _same(alone, _run(one_of(ref, other)))
    t, r = alone.time, alone.signals["y_ref"]
    want = np.where(t >= 0.2 - 1e-9, 1.0, 0.0) if which == "steps" else 0.5 * np.sin(2 * np.pi * 2.0 * t)
    np.testing.assert_allclose(r, want, atol=1e-12)


def test_both_orders_are_one_kernel_and_the_same_kernel_is_refused():
    a, b = one_of(STEPS, sine_ref), one_of(SINE, steps_ref)
    assert a.kernel is b.kernel
    assert a.params[0] != b.params[0]  # the choice
    np.testing.assert_array_equal(a.params[1:], STEPS.params)
    assert a.name == STEPS.name and a.span == STEPS.span and a.state0.tobytes() == STEPS.state0.tobytes()
    with pytest.raises(ValueError, match=r"^one_of: the reference already runs 'steps_ref'$"):
        one_of(STEPS, steps_ref)


@kernel
def through(reference, s, p, t, active, fr):
    """A binding's call of a reference kernel, as the loop makes it (the loop itself is ten
    seconds of compile; this is a fraction of one)."""
    reference(s, p, t, active, fr)


CHILD = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    sys.path.insert(0, sys.argv[1])
    import test_reference_one_of as T
    from looplab.core import kernel as KN
    from looplab.engine import references as R
    # compiled through a binding, each of the pair gives its reference alone, interpreted
    same = []
    for ref, other in ((T.SINE, R.steps_ref), (T.STEPS, R.sine_ref)):
        both = R.one_of(ref, other)
        f = KN.bound(T.through, "numba", reference=both.kernel)
        s1, s2 = both.state0.copy(), ref.state0.copy()
        out = []
        for t in np.linspace(0.0, 1.0, 41):
            fr1, fr2 = np.zeros((5, 1)), np.zeros((5, 1))
            f(s1, both.params, t, True, fr1)
            ref.kernel(s2, ref.params, t, True, fr2)
            out.append(fr1.tobytes() == fr2.tobytes() and s1.tobytes() == s2.tobytes())
        same.append(all(out))
    g, ks = R.one_of(T.SINE, R.steps_ref).kernel._looplab_bound
    print(json.dumps({"same": same, "inlined": KN._inlined(g),
                      "compiled_alone": len(KN.bound(g, "numba", **ks).signatures)}))
    """
)


def test_compiled_the_pair_gives_the_same_bits_and_is_inlined_not_called():
    """In a process with numba's inlining on (the default; the suite turns it off), a binding
    that calls the pair gives the interpreted bits of either reference alone (the backends'
    promise on one machine), and inlines the pair: the bound pair's own dispatcher is never
    compiled."""
    env = {**os.environ, "LOOPLAB_INLINE": "1"}
    out = subprocess.run(
        [sys.executable, "-c", CHILD, os.path.dirname(__file__)], env=env, capture_output=True, text=True, check=True
    )
    assert json.loads(out.stdout.strip().splitlines()[-1]) == {
        "same": [True, True],
        "inlined": True,
        "compiled_alone": 0,
    }
