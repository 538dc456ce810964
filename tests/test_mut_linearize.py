"""operating_point's input-limit check at its tolerance: an equilibrium input is refused only
beyond ``[u_min - 1e-12, u_max + 1e-12]`` (a solved input may land a rounding error past a
limit); an input given in ``at`` is held at exactly that value, so it can sit on the edge.
"""

from __future__ import annotations

import pytest

from looplab.engine.linearize import operating_point
from looplab.plants.function import from_function


def lag(x, u):
    return (u[0] - x[0],)


PLANT = from_function(lag, ["x"], ["u"], ["x"], u_min=[-1.0], u_max=[1.0])
BEYOND = r"^--at: the equilibrium needs inputs \[.*\] beyond the limits \[-1\.0\]\.\.\[1\.0\]$"


@pytest.mark.parametrize("u", [1.0 + 1e-12, -1.0 - 1e-12, 1.0, -1.0])
def test_an_input_on_the_tolerance_s_edge_is_accepted(u):
    x, uu = operating_point(PLANT, {"u": u})
    assert uu[0] == u and x[0] == pytest.approx(u, rel=1e-9)


@pytest.mark.parametrize("u", [1.0 + 1.05e-12, -1.0 - 1.05e-12, 1.0 + 1e-9])
def test_an_input_just_beyond_the_tolerance_is_refused(u):
    with pytest.raises(ValueError, match=BEYOND):
        operating_point(PLANT, {"u": u})
