"""Every study's Monte Carlo on a Dask cluster (``looplab reproduce NAME --scheduler``): inside an
``engine.distributed.use_scheduler`` block its runs go to the workers, and the numbers are the
local run's bit for bit (issue 24, item 7). One ``LocalCluster`` for the module: two workers of
one thread each in this process (``processes=False``: a worker process here spends some 20 s
importing the plants' scipy before its first run; tests/test_sweep_dask.py runs worker
processes). Each job still travels as bytes of the standard pickler
(``engine.distributed.map_runs``), so what cannot reach a real worker fails here too; the
runs are shortened and interpreted."""

import json
import math

import numpy as np
import pytest

pytest.importorskip("distributed")

from looplab.engine.distributed import map_batches, map_runs, use_scheduler


@pytest.fixture(scope="module")
def client():
    import logging

    from distributed import Client, LocalCluster

    with (
        LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=False,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster) as c,
    ):
        yield c


def _bits(x) -> str:
    """``x`` as text that keeps every float's bits (repr round-trips; arrays as lists)."""
    return json.dumps(x, default=lambda o: o.tolist() if isinstance(o, np.ndarray) else repr(o))


def _both(client, fn, *args, **kw):
    """``fn`` run here and then under the cluster: both results."""
    here = fn(*args, **kw)
    with use_scheduler(client):
        there = fn(*args, **kw)
    return here, there


def _noise(seed: int, n: int) -> list[float]:
    """A job: ``n`` standard normals of ``seed`` (numpy's PCG64)."""
    return np.random.default_rng(seed).standard_normal(n).tolist()


def _noises(items: list, n: int) -> list[list[float]]:
    return [_noise(s, n) for s in items]


def test_map_runs_keeps_the_order_and_the_bits_and_reports_each_job(client):
    jobs = [(s, 3) for s in (5, 1, 4, 2)]
    seen_here, seen_there = [], []
    here = map_runs(_noise, jobs, seen_here.append)
    there = map_runs(_noise, jobs, seen_there.append, scheduler=client)
    assert here == [np.random.default_rng(s).standard_normal(3).tolist() for s, _ in jobs]  # numpy itself
    assert there == here
    assert seen_here == [0, 1, 2, 3] and sorted(seen_there) == [0, 1, 2, 3]
    # chunks of 3 on the cluster, one call here: the same list
    with use_scheduler(client):
        assert map_batches(_noises, range(7), (2,), chunk=3) == _noises(list(range(7)), 2)
    assert map_runs(_noise, [], scheduler=client) == []


def test_a_job_that_cannot_travel_fails_here_in_one_line(client):
    with pytest.raises(ValueError, match=r"^scheduler: a job cannot be sent to a worker") as exc:
        map_runs(lambda s: s, [(1,)], scheduler=client)
    assert "\n" not in str(exc.value)


def test_ch03_monte_carlo(client):
    from looplab.studies.ch03 import study as S

    counts = []
    # 1.5 s: the manoeuvres' steering has begun (before it every controller reads 0)
    here = S.monte_carlo("python", 1, duration=1.5)
    with use_scheduler(client):
        there = S.monte_carlo("python", 1, counts.append, duration=1.5)
    assert _bits(there) == _bits(here)
    assert sum(counts) == len(S.MANOEUVRES) * len(S.CONTROLLERS)  # the bar moved once per run
    vals = here["samples"][0]["dlc.roll_peak_deg"]  # passive, PID, PID + RMR: three runs of their own
    assert len(set(vals)) == 3 and all(math.isfinite(v) and v > 0 for v in vals)


def test_ch06_closed_and_open_loop_monte_carlo(client, monkeypatch):
    from looplab.plants.ch06.model import Ch06Params, build_system
    from looplab.studies.ch06 import study as S
    from looplab.studies.ch06.cases import lqg_for
    from looplab.studies.ch06.simulation import MCSettings, lqg_case, monte_carlo_many, pid_case

    sys = build_system(Ch06Params(), "none", 0.2)
    mc = MCSettings(duration=20.0, warmup=5.0, substeps=5, seeds=(1, 2, 3), backend="python")
    cases = [pid_case(sys, {"k_P": 0.9383, "T_I": 0.9647, "T_D": 0.2199}, "pid"), lqg_case(sys, lqg_for(sys), "lqg")]
    here, there = _both(client, monte_carlo_many, cases, mc)
    assert _bits(there) == _bits(here)
    assert len(set(here[0]["y"]["per_seed"])) == 3  # each seed its own noise
    monkeypatch.setattr(S, "QUICK_OPEN_LOOP_MC", {"paths": 12, "samples": 10})
    here, there = _both(client, S.open_loop_monte_carlo, None, quick=True)
    assert _bits(there) == _bits(here)
    assert len({r["var_mc"] for r in here}) == len(here) >= 4


def test_ch10_monte_carlo(client):
    from looplab.studies.ch10 import study as S

    here, there = _both(client, S.monte_carlo, 0.3, "python", 2)
    assert _bits(there) == _bits(here)
    a, b = here["samples"]
    assert a["plant"] != b["plant"] and a["steady_state_error_V"] != b["steady_state_error_V"]


def test_ch11_monte_carlo(client):
    from looplab.studies.ch11 import study as S

    n = []
    here = S.monte_carlo(1.0, "python", 1)
    with use_scheduler(client):
        there = S.monte_carlo(1.0, "python", 1, lambda: n.append(1))
    assert _bits(there) == _bits(here)
    assert len(n) == len(S.PAYLOADS) * len(S.CONTROLLERS)
    bands = here["samples"][0]["0.5kg"]
    assert len(set(bands.values())) == len(S.CONTROLLERS)


def test_birotor_compare_monte_carlo_recoveries_and_tau_boundary(client, monkeypatch):
    from looplab.plants.birotor.setup import BirotorScenario
    from looplab.studies.birotor_compare import compare as K
    from looplab.studies.birotor_compare import contenders as C

    base = BirotorScenario(duration=6.0, metric_window=(3.0, 6.0))
    conts = C.paper_contenders()[:2]
    here, there = _both(client, K.monte_carlo, conts, [("nominal", base)], [0, 1], "python")
    assert _bits(there) == _bits(here)
    assert here[conts[0].label]["nominal"]["std"] > 0  # two seeds, two runs
    here, there = _both(client, K.tau_boundary, conts[:1], base, [0, 1], "python", grid=(0.1, 0.3))
    assert _bits(there) == _bits(here)
    # Fig. 12's disturbances moved into a short run (onset 3 s; 2 s and 1 s long)
    monkeypatch.setattr(K, "ONSET_S", 3.0)
    monkeypatch.setattr(K, "DURATIONS_S", (2.0, 1.0))
    here, there = _both(client, K.recoveries, conts[:1], base.replace(duration=8.0), [0, 1], "python")
    assert _bits(there) == _bits(here)
    assert here[conts[0].label]["disturbance 2 s"]["peak_deviation_deg"] > 0


def test_ch04_bldc_seeds_and_tuning_seeds(client, monkeypatch):
    from looplab.studies.ch04 import bldc as B
    from looplab.studies.ch04 import tuning as T

    grid = B.cases(True)[:1] + B.cases(True)[-1:]  # a reading on Eq. 25, the default on another motor
    monkeypatch.setattr(B, "cases", lambda quick: grid)
    here, there = _both(client, B.run, True)
    assert _bits(there["rows"]) == _bits(here["rows"])
    assert list(there["traces"]) == list(here["traces"]) == [(n, s) for n, _, _ in grid for s in (0, 1)]
    for key, (r, rc, g) in here["traces"].items():  # the runs themselves came back, sample for sample
        r2, rc2, g2 = there["traces"][key]
        np.testing.assert_array_equal(r2["omega"], r["omega"])
        np.testing.assert_array_equal(rc2["omega"], rc["omega"])
        assert _bits(g2) == _bits(g)  # the replayed gains
    # seeds 0 and 1 of the second case: two runs of their own, both through to the end
    assert here["rows"][2]["k_end"] != here["rows"][3]["k_end"] and here["rows"][3]["status"] == "ok"
    monkeypatch.setattr(T, "TUNINGS", T.TUNINGS[:1])
    here, there = _both(client, T.run, True)
    for row in (*here["rows"], *there["rows"]):
        row.pop("seconds")  # the search's wall time
    assert _bits(there["rows"]) == _bits(here["rows"])


def test_ch07_noisy_designs_over_seeds(client):
    from looplab.studies.ch07 import hover as H
    from looplab.studies.ch07 import study as S
    from looplab.studies.ch07.experiment import DesignOptions

    o = DesignOptions(T=20.0, n_filters=8)  # shorter data, fewer filters: the same design steps
    here, there = _both(client, S.seed_study, "pi", 2, "python", o)
    assert _bits(there) == _bits(here)
    assert here["n_failed"] == 0 and here["rows"][0]["k_p"] != here["rows"][1]["k_p"]
    here, there = _both(client, S.noise_rate_study, o, "python", 2)
    assert _bits(there) == _bits(here)
    assert [r["n"] for r in here] == [2] * 6
    hd = H.HoverDesign(T=5.0, n_filters=10, noise_std=1e-5)
    here, there = _both(client, H.noisy_designs, hd, 2, "python")
    assert _bits(there) == _bits(here)
    assert [r["seed"] for r in here] == [0, 1] and here[0]["gains"] != here[1]["gains"]


def test_ch09_perturbed_plants(client):
    from looplab.plants.ch09.model import missile, unstable
    from looplab.studies.ch09 import study as S

    examples = {"missile": missile(), "unstable": unstable()}
    here, there = _both(client, S.perturbations, examples, 0.05, "python")
    assert _bits(there) == _bits(here)
    assert [(r["example"], r["seed"]) for r in here] == [
        (n, seed) for n in ("missile", "unstable") for _, seed in S.PERTURBATIONS
    ]
    # the seeds draw different plants: their runs differ
    assert here[0]["abs_e_y_final"] != here[1]["abs_e_y_final"]


def test_ch08_data_set_and_network_seeds(client, monkeypatch):
    from distributed import get_task_stream

    from looplab.studies.ch08 import study as S

    # a small design of the quick model (2 modes, 2 ms), interpreted, in chunks of 2 patterns
    monkeypatch.setattr(S, "DATA_CHUNK", 2)
    pts = S.design(3, S.DATA_SEEDS["train"])
    C = S.dataset(pts, "python", quick=True)[0]
    with use_scheduler(client), get_task_stream(client) as stream:
        C2 = S.dataset(pts, "python", quick=True)[0]
    assert _bits(C2) == _bits(C)
    assert sum(t["key"].startswith("_call") for t in stream.data) == 2  # 3 patterns: chunks of 2 and 1
    assert len(set(C.tolist())) == len(pts) and (C > 0).all()  # each pattern its own run
    X = np.array([[p[k] for k in S.INPUTS] for p in pts])
    Xt, Ct = X[::-1], C[::-1]  # (the held-out set: the same patterns, which the rows only report)
    kv = np.linspace(0.0, S.KVC_MAX, 9)
    sw = {"kvc": kv, "criterion": 1.0 + (kv / 3e5 - 1.0) ** 2}  # a U in K_vc (only the regret reads it)
    rows, nets = S.train_seeds(X, C, Xt, Ct, sw, (0, 1))
    with use_scheduler(client), get_task_stream(client) as stream:
        rows2, nets2 = S.train_seeds(X, C, Xt, Ct, sw, (0, 1))
    assert sum(t["key"].startswith("_call") for t in stream.data) == 2  # a task per seed
    assert _bits(rows2) == _bits(rows)
    for a, b in zip(nets, nets2, strict=True):
        np.testing.assert_array_equal(b.theta, a.theta)
        np.testing.assert_array_equal(b.predict(Xt), a.predict(Xt))
    assert [r["seed"] for r in rows] == [0, 1] and rows[0]["train_nmse"] != rows[1]["train_nmse"]
