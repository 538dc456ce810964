"""``plants.birotor.one_loop.together``: the flagship's study in one compiled loop per plant kernel.

Inside it (with ``engine.mimo.shared_bindings``, as ``looplab reproduce birotor`` runs its
readings), the CTC and the PID-FF, the step schedule and the Fig. 11 chirp, RK4 at 4 ms and
the paper's Euler at 16 ms must all bind one loop (one cache folder), and each run must give
the bits it gives outside, where they are eight loops. Outside, the records are the direct
ones (``looplab birotor simulate`` keeps its own loop and cache).
"""

from __future__ import annotations

import itertools

import pytest

from looplab.core import kernel as KN
from looplab.engine import mimo as M
from looplab.engine import mimo_loop as K
from looplab.engine.references import smoothed_ref, smoothed_start_chirp_ref
from looplab.plants.birotor.one_loop import any_frame, is_together, together
from looplab.plants.birotor.setup import BirotorScenario
from looplab.plants.birotor.system import ctc_frame, general_engine_records

BASE = BirotorScenario(duration=6.0, metric_window=(5.0, 6.0))
EULER = {"integrator": "euler", "inner_step": 0.016}  # the paper's script (studies.birotor.readings)


def _scenarios():
    for ctrl, ref, integ in itertools.product(("ctc", "pid-ff"), ("paper", "chirp"), ("rk4", "euler")):
        yield (ctrl, ref, integ), BASE.replace(controller=ctrl, reference=ref, **(EULER if integ == "euler" else {}))


def _folder(s: BirotorScenario) -> str:
    plant, ctrl, ref, run, sensors, dist = general_engine_records(s)
    pk = M.pack(plant, ctrl, ref, run, sensors, dist)
    fn, kw = M._binding(plant, ctrl, ref, pk.cfg[K.C_METHOD], M.sizes(pk))
    return str(KN.cache_dir(fn, kw))


def test_the_records_are_the_shared_forms_inside_and_the_direct_ones_outside():
    s = BASE.replace(reference="chirp")
    _, ctrl, ref, *_ = general_engine_records(s)
    assert ctrl.step is ctc_frame and ref.kernel is smoothed_start_chirp_ref
    with together():
        assert is_together()
        _, c2, r2, *_ = general_engine_records(s)
        _, c3, r3, *_ = general_engine_records(BASE.replace(controller="pid-ff"))
    assert not is_together()
    assert c2.step is any_frame and c3.step is any_frame
    assert r2.kernel is r3.kernel and r2.kernel is not smoothed_ref
    assert general_engine_records(s)[1] is ctrl  # outside again: the direct (memoised) records


def test_one_binding_for_both_controllers_references_and_integrators():
    outside = {name: _folder(s) for name, s in _scenarios()}
    assert len(set(outside.values())) == 8
    with M.shared_bindings(), together():
        inside = {name: _folder(s) for name, s in _scenarios()}
    assert len(set(inside.values())) == 1, inside


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_each_run_gives_its_bits_inside(backend):
    """Against the direct records interpreted (compiled, the one loop alone: one compile; the
    backends give the same bits on one machine)."""
    for name, s in _scenarios():
        alone = M.simulate_system(*general_engine_records(s), seed=3, backend="python")
        with M.shared_bindings(), together():
            inside = M.simulate_system(*general_engine_records(s), seed=3, backend=backend)
        for k in alone.signals:
            assert alone.signals[k].tobytes() == inside.signals[k].tobytes(), (name, k)
        assert alone.metrics == inside.metrics, name
        assert alone.final_controller_state.tobytes() == inside.final_controller_state.tobytes(), name
