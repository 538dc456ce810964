"""One compiled loop per plant, controller, reference and integrator where a study asks for it
(issue 25, ``engine.mimo.shared_bindings``): a fractional dead time and a driven disturbance
input are then run-time values of the loop, not constants of its binding, so runs with and
without them share one binding (one compile, one cache folder); outside it each combination is
a binding of its own (the features compiled in or out). Either way each run computes what it
asks for.

Plant: ``x0' = u + w0`` (u through one channel of dead time ``d``), ``x1' = w0``; the
controller holds u = 1 from t = 0. So ``x1(T)`` is the integral of the disturbance and
``x0(T) = (T - d) + x1(T)``: a dead time of 0.25 s at Ts = 0.1 s is 2.5 periods, a fractional
channel (the loop splits the inner step at the switch), 0.2 s is two whole periods.

Inside it explicit Euler and RK4 share one loop too (``integrators.explicit_lanes``): on
``x' = -x`` over 10 periods of 0.1 s, ``x(T) = (1 - h)^10`` under Euler and the Taylor
polynomial of ``e^{-h}`` to degree 4, to the 10th, under RK4.
"""

from __future__ import annotations

import numpy as np
import pytest

from looplab.core import kernel as KN
from looplab.core.kernel import kernel
from looplab.engine import mimo as M
from looplab.engine import mimo_loop as K
from looplab.engine.references import recorded
from looplab.engine.system import Disturbances, Run, Sensors, SystemController, SystemPlant

TS, T = 0.1, 1.0


@kernel
def lag_free_integrator(x, uc, w, p, dx):
    dx[0] = uc[0] + w[0]
    dx[1] = w[0]


@kernel
def both_states(x, uc, p, y):
    y[0] = x[0]


@kernel
def unit_command(s, p, frame, u):
    u[0] = 1.0


CTRL = SystemController(unit_command, np.zeros(1), np.zeros(1), TS)
REF = recorded(("y",), np.zeros(int(T / TS)), TS)


def _plant(delay: float) -> SystemPlant:
    return SystemPlant(
        lag_free_integrator,
        both_states,
        np.zeros(1),
        np.zeros(2),
        ("x0", "x1"),
        ("u",),
        ("y",),
        channels=((0, delay),),
        disturbances=("w",),
        name=f"integrator behind {delay} s",
    )


CASES = {
    "whole dead time": (0.2, Disturbances()),
    "fractional dead time": (0.25, Disturbances()),
    "window on w": (0.2, Disturbances(windows=((0.3, 0.7, 2.0, "w"),))),
    "fractional and noise": (0.25, Disturbances(noise={"w": 0.5})),
}


def _folders(batch: bool) -> dict[str, str]:
    out = {}
    for name, (delay, dist) in CASES.items():
        plant = _plant(delay)
        pk = M.pack(plant, CTRL, REF, Run(duration=T), dist=dist)
        if batch:  # the batch runs the single-run loop it holds (engine.mimo.BatchOver)
            b = M._loop("python", plant, CTRL, REF, pk.cfg[K.C_METHOD], True, M.sizes(pk))
            fn, kw = b.loop._looplab_bound
        else:
            fn, kw = M._binding(plant, CTRL, REF, pk.cfg[K.C_METHOD], M.sizes(pk))
        out[name] = str(KN.cache_dir(fn, kw))
    return out


def _final_states() -> dict[str, dict[str, float]]:
    return {
        name: M.simulate_system(_plant(delay), CTRL, REF, Run(duration=T), dist=dist, backend="python").final_state
        for name, (delay, dist) in CASES.items()
    }


def test_the_cases_differ_in_what_used_to_be_constants_of_the_binding():
    # the premise: the fractional channels (brk) and the driven inputs differ between the cases
    nb, driven = {}, {}
    for name, (delay, dist) in CASES.items():
        pk = M.pack(_plant(delay), CTRL, REF, Run(duration=T), dist=dist)
        nb[name] = pk.shared[K.S_BRK].shape[0]
        driven[name] = K.is_driven(pk.per_run[K.R_WIN][None], pk.per_run[K.R_WSIG][None], pk.per_run[K.R_WQ][None])
    assert nb == {"whole dead time": 0, "fractional dead time": 1, "window on w": 0, "fractional and noise": 1}
    assert driven == {
        "whole dead time": False,
        "fractional dead time": False,
        "window on w": True,
        "fractional and noise": True,
    }


@pytest.mark.parametrize("batch", [False, True], ids=["single run", "batch"])
def test_one_binding_serves_fractional_and_driven_runs_when_shared(batch):
    with M.shared_bindings():
        folders = _folders(batch)
    assert len(set(folders.values())) == 1, folders


@pytest.mark.parametrize("batch", [False, True], ids=["single run", "batch"])
def test_outside_shared_bindings_each_combination_is_its_own_loop(batch):
    # the lean loops: each one compiles only the features its runs use
    assert len(set(_folders(batch).values())) == 4
    with M.shared_bindings():
        pass
    assert len(set(_folders(batch).values())) == 4  # the context ends with its block


def test_both_loops_run_each_case_as_asked_with_the_same_bits():
    """The integrals worked by hand: u = 1 reaches the plant at t = d (the dead time, whole or
    fractional); the window adds 2 on [0.3, 0.7); with no drive x1 stays exactly 0. The shared
    loop gives the lean loops' bits."""
    lean = _final_states()
    with M.shared_bindings():
        shared = _final_states()
    assert shared == lean
    res = lean
    assert res["whole dead time"]["x0"] == pytest.approx(T - 0.2, rel=1e-12)
    assert res["whole dead time"]["x1"] == 0.0
    assert res["fractional dead time"]["x0"] == pytest.approx(T - 0.25, rel=1e-12)
    assert res["fractional dead time"]["x1"] == 0.0
    assert res["window on w"]["x1"] == pytest.approx(2.0 * 0.4, rel=1e-12)
    assert res["window on w"]["x0"] == pytest.approx(T - 0.2 + 0.8, rel=1e-12)
    noisy = res["fractional and noise"]
    assert noisy["x1"] != 0.0  # white noise drove w
    assert noisy["x0"] == pytest.approx(T - 0.25 + noisy["x1"], rel=1e-12)


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_the_shared_batch_runs_each_job_as_its_single_run(backend):
    """The batch over the shared loop (its lane groups, each reading nb and driven of its own
    lanes) gives each job the final state of that job run alone: here a fractional dead time
    with white noise on w, seeds 0..4, so every job differs. Compiled, in five lanes of a
    two-state plant: the loop sizes its scratch by the lanes (``runs[R_X].shape[0]``), not by
    the states."""
    delay, dist = CASES["fractional and noise"]
    plant, run = _plant(delay), Run(duration=T)
    jobs = [(plant, CTRL, REF, run, Sensors(), dist, seed) for seed in range(5)]
    alone = [
        M.simulate_system(plant, CTRL, REF, run, dist=dist, seed=seed, backend="python").final_state
        for seed in range(5)
    ]
    with M.shared_bindings():
        batch = [r.final_state for r in M.run_system_batch(jobs, backend=backend, lanes=5, progress=False)]
    assert batch == alone
    assert len({s["x1"] for s in alone}) == 5  # the seeds drew different noise


@kernel
def decaying(x, uc, w, p, dx):
    dx[0] = -x[0]


DECAY = SystemPlant(decaying, both_states, np.zeros(1), np.ones(1), ("x",), ("u",), ("y",), name="decay")


def _decay_folder(method: str) -> str:
    pk = M.pack(DECAY, CTRL, REF, Run(duration=T, integrator=method))
    fn, kw = M._binding(DECAY, CTRL, REF, pk.cfg[K.C_METHOD], M.sizes(pk))
    return str(KN.cache_dir(fn, kw))


def test_euler_and_rk4_share_one_binding_when_shared_and_not_outside():
    with M.shared_bindings():
        inside = {_decay_folder(m) for m in ("euler", "rk4")}
    assert len(inside) == 1
    assert len({_decay_folder(m) for m in ("euler", "rk4")}) == 2


@pytest.mark.parametrize("backend", ["python", "numba"])
def test_the_shared_loop_integrates_by_each_runs_method(backend):
    """Against the lean loops interpreted (compiled, the shared loop alone: one compile; the
    backends give the same bits on one machine)."""
    h = TS
    want = {"euler": (1 - h) ** 10, "rk4": (1 - h + h**2 / 2 - h**3 / 6 + h**4 / 24) ** 10}

    def finals(b):
        return {
            m: M.simulate_system(DECAY, CTRL, REF, Run(duration=T, integrator=m), backend=b).final_state["x"]
            for m in want
        }

    lean = finals("python")
    with M.shared_bindings():
        shared = finals(backend)
    assert shared == lean  # bit for bit
    for m, v in want.items():
        assert shared[m] == pytest.approx(v, rel=1e-13), m
