"""The chapter-10 controllers' ``output`` (HybridFuzzyPIDParams: "index of the plant output the
loop regulates"): an index past the plant's outputs, not only the first one past them, is refused
before any work in one line naming the field, the value given and the indices allowed (with the
outputs' names), for each of the three registered forms."""

from __future__ import annotations

import numpy as np
import pytest

from looplab.controllers.hybrid_fuzzy_pid import HybridFuzzyPID, HybridFuzzyPIDParams, PIDEq8, PrecompPID
from looplab.engine.system import SystemPlant


def _plant(ny):
    """A plant with one input and ``ny`` outputs (its dynamics are never run here)."""

    def deriv(x, uc, w, p, dx):
        dx[0] = 0.0

    def out(x, uc, p, y):
        y[:] = 0.0

    return SystemPlant(
        deriv,
        out,
        np.zeros(1),
        np.zeros(1),
        states=("x",),
        inputs=("u0",),
        outputs=tuple(f"y{j}" for j in range(ny)),
        u_min=(-10.0,),
        u_max=(10.0,),
    )


@pytest.mark.parametrize("model", [HybridFuzzyPID, PrecompPID, PIDEq8])
@pytest.mark.parametrize(("ny", "output", "allowed"), [(2, 3, r"0..1 \(y0, y1\)"), (1, 5, r"0..0 \(y0\)")])
def test_an_output_index_well_past_the_plant_is_refused(model, ny, output, allowed):
    with pytest.raises(ValueError, match=rf"^output={output}: allowed {allowed}$"):
        model().build(HybridFuzzyPIDParams(output=output), _plant(ny), 0.005)
