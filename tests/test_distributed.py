"""Chunks of a Monte Carlo on a Dask cluster on loopback give the local numbers exactly."""

import os

import pytest

distributed = pytest.importorskip("distributed")

from looplab.engine.distributed import run_metrics_distributed  # noqa: E402
from looplab.plants.birotor.monte_carlo import monte_carlo  # noqa: E402
from looplab.plants.birotor.setup import BirotorScenario, build  # noqa: E402

SHORT = dict(duration=8.0, metric_window=(5.0, 8.0))


@pytest.fixture(scope="module")
def cluster():
    # the worker processes compile without IR inlining (faster to build): their numbers must
    # still equal this process's inlined ones bit for bit
    old = os.environ.get("LOOPLAB_INLINE")
    os.environ["LOOPLAB_INLINE"] = "0"
    try:
        c = distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        )
    finally:
        if old is None:
            del os.environ["LOOPLAB_INLINE"]
        else:
            os.environ["LOOPLAB_INLINE"] = old
    with c:
        yield c


def test_dask_chunks_equal_the_local_run(cluster):
    # one controller structure, so each worker compiles one loop (the mixed case is in test_batch)
    scen = [BirotorScenario(lam=2.0, **SHORT), BirotorScenario(lam=2.5, disturbance=((6.0, 6.5, 0.02),), **SHORT)]
    local = monte_carlo(scen, range(5))
    remote = monte_carlo(scen, range(5), scheduler=cluster.scheduler_address)
    assert remote == local  # bit for bit, every metric of every run
    # small chunks: several tasks, spread over both workers, still in order
    jobs = [(*build(s), seed) for s in scen for seed in range(5)]
    with distributed.Client(cluster) as client:
        chunked = run_metrics_distributed(jobs, client, chunk=3)
        workers = client.run(lambda: True)
    assert chunked == [m for row in local for m in row]
    assert len(workers) == 2


def test_bad_scheduler_is_one_line():
    with pytest.raises(ValueError, match="scheduler='nowhere'"):
        monte_carlo([BirotorScenario(**SHORT)], [0], scheduler="nowhere")
    with pytest.raises(ValueError, match="chunk=0"):
        run_metrics_distributed([], "local", chunk=0)
