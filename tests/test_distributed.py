"""Chunks of a batch on a Dask cluster on loopback give the local numbers exactly."""

import functools
import math

import pytest

distributed = pytest.importorskip("distributed")

from looplab import registry as R  # noqa: E402
from looplab.engine.distributed import (  # noqa: E402
    current_scheduler,
    run_metrics_distributed,
    run_system_metrics_distributed,
    use_scheduler,
)
from looplab.engine.mimo import run_system_metrics  # noqa: E402
from looplab.plants.birotor.monte_carlo import monte_carlo  # noqa: E402
from looplab.plants.birotor.setup import BirotorScenario  # noqa: E402
from looplab.plants.function import from_function  # noqa: E402

SHORT = dict(duration=8.0, metric_window=(5.0, 8.0))


@pytest.fixture(scope="module")
def cluster():
    # two single-threaded worker processes, as 'looplab sweep --scheduler local' starts; they
    # inherit this process's environment (LOOPLAB_INLINE=0 of conftest), so they load the loops
    # this process compiled from the disk cache
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as c:
        yield c


def _wood_berry_points():
    """Two points of the column with sensor noise (each seed its own numbers), 20 s each."""
    pm = R.plant("wood-berry")
    cm = R.get_controller("pi", pm)
    points = []
    for kp in ("0.375,-0.075", "0.3,-0.06"):
        p, c, s = R.split_settings({"kp": kp, "sigma": "0.01", "duration": "20"}, pm, cm, pm.scenario())
        points.append((p, cm, c, s))
    return pm, points


def test_a_plants_batch_on_the_cluster_is_the_local_batch(cluster):
    pm, points = _wood_berry_points()
    seeds = range(1, 8)
    local = pm.batch(points, seeds)
    with distributed.Client(cluster) as client:
        with distributed.get_task_stream(client) as explicit:
            remote = pm.batch(points, seeds, scheduler=client, chunk=3)  # 5 tasks, records built there
        with distributed.get_task_stream(client) as ambient, use_scheduler(client):
            # what 'looplab reproduce --scheduler' does: no scheduler given, the block's is used
            around = pm.batch(points, seeds)
        assert current_scheduler() is None
    assert remote == local  # bit for bit, every metric of every run, in order
    assert around == local
    assert len(explicit.data) == 5 and len(ambient.data) == 1  # the runs went to the workers
    iae = [m["iae"] for m in local[0]]
    assert len(set(iae)) == len(iae) and all(math.isfinite(v) for v in iae)  # the seeds matter


def test_record_jobs_and_maker_jobs_give_the_same_numbers(cluster):
    pm, points = _wood_berry_points()
    rec = pm.records(*points[1])
    jobs = [(*rec, s) for s in range(4)]
    local = run_system_metrics(jobs)
    maker = functools.partial(pm.records, *points[1])
    address = cluster.scheduler_address
    assert run_system_metrics_distributed(jobs, address, chunk=3) == local
    assert run_system_metrics_distributed([(maker, s) for s in range(4)], address, chunk=2) == local
    assert run_system_metrics_distributed([], address) == []


def test_the_flagships_monte_carlo_on_the_cluster(cluster):
    # one controller structure, so each worker loads one loop
    scen = [BirotorScenario(lam=2.0, **SHORT), BirotorScenario(lam=2.5, disturbance=((6.0, 6.5, 0.02),), **SHORT)]
    local = monte_carlo(scen, range(5))
    remote = monte_carlo(scen, range(5), scheduler=cluster.scheduler_address)
    assert remote == local  # bit for bit, every metric of every run
    with distributed.Client(cluster) as client, distributed.get_task_stream(client) as ts, use_scheduler(client):
        around = monte_carlo(scen, range(5))  # as under 'looplab reproduce --scheduler'
    assert around == local and len(ts.data) == 1


def test_a_binding_of_kernels_travels_by_its_kernels(cluster):
    """Inside the flagship study's one loop (``plants.birotor.one_loop.together``) the reference
    is a binding made in this process (``engine.references.one_of``): it is sent by its kernels
    and made again on the worker, with the local numbers."""
    import pickle

    from looplab.engine.distributed import _payload
    from looplab.engine.references import one_of, smoothed_start_chirp_ref
    from looplab.plants.birotor.one_loop import together
    from looplab.plants.birotor.system import general_engine_records

    ref = one_of(general_engine_records(BirotorScenario(**SHORT))[2], smoothed_start_chirp_ref)
    with pytest.raises(pickle.PicklingError):
        pickle.dumps(ref)  # the standard pickler alone: a function made in this process
    back = pickle.loads(_payload(ref))
    assert back.kernel is ref.kernel and back.params.tobytes() == ref.params.tobytes()
    scen = [BirotorScenario(lam=2.0, **SHORT), BirotorScenario(lam=2.5, reference="chirp", **SHORT)]
    with together():
        local = monte_carlo(scen, range(3))
        remote = monte_carlo(scen, range(3), scheduler=cluster.scheduler_address)
    assert remote == local and local == monte_carlo(scen, range(3))  # and the direct records' numbers


def _tanks(x, u, a1=0.5):
    return (u[0] - a1 * x[0], a1 * (x[0] - x[1]))


def test_what_a_worker_cannot_import_is_one_line_here():
    # kernels generated in this process (from_function) cannot be imported by a worker: refused
    # before any cluster is reached
    plant = from_function(_tanks, states=("h1", "h2"), inputs=("q",), outputs=("h2",))
    pm = R.as_model(plant)
    cm = R.get_controller("pi", pm)
    p, c, s = R.split_settings({}, pm, cm, pm.scenario())
    with pytest.raises(ValueError, match=r"^scheduler: a job cannot be sent to a worker") as exc:
        run_system_metrics_distributed([(*pm.records(p, cm, c, s), 0)], "tcp://127.0.0.1:9")
    assert "\n" not in str(exc.value)


def test_bad_arguments_are_one_line():
    with pytest.raises(ValueError, match="scheduler='nowhere'"):
        monte_carlo([BirotorScenario(**SHORT)], [0], scheduler="nowhere")
    with pytest.raises(ValueError, match="chunk=0"):
        run_metrics_distributed([], "local", chunk=0)
    with pytest.raises(ValueError, match="job: need"):
        run_system_metrics_distributed([(1, 2, 3)], "local")
