"""lqg's scipy.linalg, imported on first use, and lq_gain's check of the plant block.

The module imports scipy.linalg only when a design needs it (the registry imports every
controller module). ``lqg.sla`` is still an attribute before any design, so that a test can
put a stand-in solver there: the module's ``__getattr__`` imports it then. Any other missing
name is an AttributeError, as for a module without ``__getattr__`` (Python's data model), so
``hasattr`` and ``from lqg import X`` keep their meaning for names on either side of "sla".

lq_gain designs the law on the plant states alone, which is right only when they do not read
the other states (A's block plant x other is zero); a coupling of either sign is refused.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from looplab.controllers import lqg


def test_sla_before_any_design_is_scipy_linalg(monkeypatch):
    monkeypatch.delitem(vars(lqg), "sla", raising=False)  # as in a fresh process: no design yet
    assert "sla" not in vars(lqg)
    assert lqg.sla is scipy.linalg
    assert vars(lqg)["sla"] is scipy.linalg  # kept: a stand-in put there is the one the designs use


@pytest.mark.parametrize("name", ["design_lqg", "sl", "slb", "solve_dare", "zeta"])
def test_other_missing_names_are_attribute_errors(monkeypatch, name):
    monkeypatch.delitem(vars(lqg), "sla", raising=False)
    with pytest.raises(AttributeError, match=rf"^module 'looplab.controllers.lqg' has no attribute '{name}'$"):
        getattr(lqg, name)
    assert not hasattr(lqg, name)
    assert "sla" not in vars(lqg)  # asking for another name imports nothing


def test_a_negative_coupling_of_the_plant_to_other_states_is_refused():
    # state 0 (plant) reads state 1 with a negative weight: as wrong for the law as a positive one
    A = np.array([[-1.0, -2.0], [0.0, -1.0]])
    with pytest.raises(ValueError, match=r"^plant_idx: the plant states must not depend on the other states$"):
        lqg.lq_gain(A, np.array([1.0, 0.0]), np.array([1.0, 0.0]), [0], 0.1)
