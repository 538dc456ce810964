"""The compiled batch runs the same kernels as the interpreted engine, to the same numbers
(the flagship's general records, :func:`looplab.plants.birotor.system.general_engine_records`)."""

import tracemalloc
from dataclasses import replace

import numba
import numpy as np
import pytest

from looplab.analysis import metrics as M
from looplab.engine.mimo import run_system_batch, run_system_metrics, simulate_system
from looplab.plants.birotor.monte_carlo import monte_carlo, summarize
from looplab.plants.birotor.setup import BirotorScenario, simulate
from looplab.plants.birotor.system import general_engine_records

SHORT = dict(duration=20.0, metric_window=(5.0, 20.0))
ERRORS = ("iae", "ise", "itae", "max_abs_error", "iae_control")


def _jobs(scenario, seeds, decimate=1, **run):
    plant, ctrl, ref, loop, sensor, dist = general_engine_records(scenario)
    loop = replace(loop, decimate=decimate, **run)
    return [(plant, ctrl, ref, loop, sensor, dist, seed) for seed in seeds]


def _flat(m):
    """Every number of a metrics dict, by a path (for an element-wise comparison)."""
    out = {"status": m["status"], "t_stop": m["t_stop"]}
    for part in ("outputs", "inputs"):
        for name, d in m[part].items():
            out.update({f"{part}.{name}.{k}": v for k, v in d.items()})
    return out


@pytest.mark.parametrize("controller", ["ctc", "pid-ff"])
def test_compiled_batch_equals_interpreted_engine(controller):
    # noise on, saturation reached, a torque pulse, and a dead time of 83 ms: not a whole
    # number of inner steps, so the engine splits steps at the delayed switches
    s = BirotorScenario(controller=controller, disturbance=((8.0, 9.0, 0.05),), **SHORT)
    s = s.replace(plant=s.plant.replace(tau=0.083))  # a dead time that splits inner steps
    jobs = _jobs(s, [3, 11], decimate=5)
    batch = run_system_batch(jobs, backend="numba", record=True)
    for job, b in zip(jobs, batch):
        ref = simulate_system(*job[:6], seed=job[6], backend="python")
        assert ref.status == b.status == "ok"
        assert ref.metrics["inputs"]["u"]["saturated_fraction"] > 0  # the limits were hit
        for name in ERRORS:
            got, want = b.metrics["outputs"]["alpha"][name], ref.metrics["outputs"]["alpha"][name]
            assert got == pytest.approx(want, rel=1e-9, abs=1e-15), name
        for name in ("saturated_fraction", "total_variation"):
            assert b.metrics["inputs"]["u"][name] == pytest.approx(ref.metrics["inputs"]["u"][name], rel=1e-9), name
        n = int(round(20.0 / s.period))
        assert len(b.time) == len(ref.time) == (n + 4) // 5
        np.testing.assert_array_equal(b.time, ref.time)
        for name in ("alpha", "u", "u_applied", "alpha_ref", "alpha_meas", "torque", "a1"):
            np.testing.assert_allclose(b[name], ref[name], rtol=1e-9, atol=1e-12, err_msg=name)


def test_decimated_trace_is_every_nth_period_of_the_full_trace():
    s = BirotorScenario(**SHORT)
    full = simulate(s, seed=5, backend="numba")
    dec = run_system_batch(_jobs(s, [5], decimate=7), record=True)[0]
    np.testing.assert_array_equal(dec.time, full.time[::7])
    np.testing.assert_array_equal(dec["alpha"], full["alpha"][::7])


def test_streamed_metrics_match_post_hoc_metrics_of_the_trace():
    s = BirotorScenario(**SHORT)
    r = run_system_batch(_jobs(s, [2]), record=True)[0]
    t, e = r.time, r["alpha_ref"] - r["alpha"]
    m = r.metrics["outputs"]["alpha"]
    assert m["iae"] == pytest.approx(M.iae(t, e, 5.0, 20.0), rel=1e-12)
    assert m["ise"] == pytest.approx(M.ise(t, e, 5.0, 20.0), rel=1e-12)
    assert m["max_abs_error"] == pytest.approx(M.max_abs(t, e, 5.0, 20.0), rel=1e-12)


def test_results_do_not_depend_on_chunking_or_threads():
    jobs = _jobs(BirotorScenario(duration=8.0, metric_window=(5.0, 8.0)), range(7))
    ref = run_system_metrics(jobs)
    for chunk in (1, 3):
        assert run_system_metrics(jobs, chunk=chunk) == ref
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        assert run_system_metrics(jobs, chunk=2) == ref
    finally:
        numba.set_num_threads(old)
    # and each run equals its own single compiled run
    for j, job in zip(range(7), jobs):
        one = simulate_system(*job[:6], seed=job[6], backend="numba")
        assert one.metrics["iae"] == ref[j]["iae"]


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_results_do_not_depend_on_how_runs_are_interleaved_in_lanes(integrator):
    # runs of one configuration share a lane group; here healthy and diverging runs
    # (Lambda = 10 is unstable) are mixed in one group, with traces on
    base = BirotorScenario(duration=10.0, metric_window=(5.0, 10.0))
    jobs = []
    for i in range(6):
        s = base.replace(lam=10.0) if i in (1, 4) else base.replace(lam=2.0 + 0.25 * i)
        jobs += _jobs(s, [i], decimate=3, integrator=integrator)
    ref = run_system_batch(jobs, record=True, lanes=1)
    assert [r.status for r in ref] == ["ok", "diverged", "ok", "ok", "diverged", "ok"]
    for lanes in (2, 4, 8, 16):  # 16: more lanes than runs
        got = run_system_batch(jobs, record=True, lanes=lanes)
        for a, b in zip(got, ref):
            assert a.metrics == b.metrics
            for name in b.signals:
                np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    for i, job in enumerate(jobs):  # and every lane equals the interpreted run alone
        one = simulate_system(*job[:6], seed=job[6], backend="python")
        lane, alone = _flat(ref[i].metrics), _flat(one.metrics)
        assert lane.keys() == alone.keys()
        for k, v in alone.items():
            assert lane[k] == (v if isinstance(v, str) or v is None else pytest.approx(v, rel=1e-9)), k
        np.testing.assert_allclose(one["alpha"], ref[i]["alpha"], rtol=1e-9, atol=1e-12)


def test_mixed_jobs_keep_their_order_and_a_divergent_run_stops_alone():
    base = BirotorScenario(duration=10.0, metric_window=(5.0, 10.0))
    scen = [
        base,
        base.replace(controller="pid-ff"),
        base.replace(lam=10.0),
        base.replace(plant=base.plant.scaled(tau=2.0), disturbance=((6.0, 6.5, 0.02),)),
    ]
    jobs = [job for s in scen for job in _jobs(s, [0, 1])]
    got = run_system_metrics(jobs, backend="numba", chunk=3)
    for job, m in zip(jobs, got):
        one = simulate_system(*job[:6], seed=job[6], backend="python").metrics
        assert m["status"] == one["status"]
        assert m["t_stop"] == pytest.approx(one["t_stop"], abs=1e-12)
        if m["status"] == "ok":
            assert m["iae"] == pytest.approx(one["iae"], rel=1e-9)
    assert [m["status"] for m in got[4:6]] == ["diverged", "diverged"]  # Lambda = 10: unstable
    assert got[4]["iae"] is None and 5.0 < got[4]["t_stop"] < 10.0
    assert got[6]["status"] == "ok"


def test_monte_carlo_backends_agree_and_summarize():
    scen = [BirotorScenario(duration=8.0, metric_window=(5.0, 8.0), lam=lam) for lam in (2.0, 2.5)]
    a = monte_carlo(scen, [0, 1, 2], backend="numba", progress=True)
    b = monte_carlo(scen, [0, 1, 2], backend="python")
    assert len(a) == 2 and all(len(r) == 3 for r in a)
    for ra, rb in zip(a, b):
        for ma, mb in zip(ra, rb):
            assert ma["iae"] == pytest.approx(mb["iae"], rel=1e-9)
        sa = summarize(ra)
        vals = np.array([m["iae"] for m in ra])
        assert sa["mean"] == pytest.approx(vals.mean()) and sa["std"] == pytest.approx(vals.std(ddof=1))
    # different seeds give different noise, hence different errors
    assert len({m["iae"] for m in a[0]}) == 3


def test_metrics_only_batch_holds_neither_noise_nor_traces():
    jobs = _jobs(BirotorScenario(duration=20.0, metric_window=(5.0, 20.0)), range(3000))
    run_system_metrics(jobs[:2])  # compile outside the measurement
    one_runs_noise = int(20.0 / 0.016) * 8  # bytes
    tracemalloc.start()
    met = run_system_metrics(jobs)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert len(met) == 3000
    # per run: parameters, states, generator and its metrics dict, far less than its noise
    # (and a hundredth of its trace, 1250 rows of 17 columns)
    assert peak / 3000 < one_runs_noise / 2


def test_bad_input_names_the_field():
    jobs = _jobs(BirotorScenario(duration=6.0), [0])
    with pytest.raises(ValueError, match="chunk=0"):
        run_system_metrics(jobs, chunk=0)
    with pytest.raises(ValueError, match="lanes=0"):
        run_system_metrics(jobs, lanes=0)
    with pytest.raises(ValueError, match="backend='cuda'"):
        monte_carlo([BirotorScenario(duration=6.0)], [0], backend="cuda")
