"""Every array a few engine runs give, saved to one ``.npz``, or two such files compared bit for bit.

    PYTHONPATH=<checkout>/src python benchmarks/records_equal.py dump OUT.npz
    python benchmarks/records_equal.py compare A.npz B.npz
    python benchmarks/records_equal.py dump-shared OUT.npz   (inside engine.mimo.shared_bindings)
    python benchmarks/records_equal.py dump-together OUT.npz (and inside plants.birotor.one_loop.together)

Written for issue 24 (the loop kernels' arguments grouped into records): the same runs on two
checkouts must give the same bits. Only public entry points are called (``simulate_system``,
``run_system_batch``), so the script runs on sources before and after the change. Cases: a
MIMO plant (Wood-Berry under PI, both backends, a batch of many lanes and an odd lane
count), a fractional dead time (Wood-Berry at Ts = 0.4 min: nb > 0), the flagship under CTC
and PID-FF (single and batch; under RK4 and under the paper's explicit Euler at 16 ms), a driven disturbance (torque windows and white noise on the
birotor) and a Rosenbrock run.
"""

from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np


def _flat(prefix: str, v: object, out: dict[str, np.ndarray]) -> None:
    if isinstance(v, dict):
        for k in sorted(v):
            _flat(f"{prefix}.{k}", v[k], out)
    elif isinstance(v, str):
        out[prefix] = np.array([v])
    elif v is None:
        out[prefix] = np.array([np.nan])
    else:
        out[prefix] = np.atleast_1d(np.asarray(v, dtype=float))


def _result(name: str, r, out: dict[str, np.ndarray]) -> None:
    out[f"{name}.time"] = r.time
    for k in sorted(r.signals):
        out[f"{name}.sig.{k}"] = r.signals[k]
    _flat(f"{name}.met", r.metrics, out)
    _flat(f"{name}.final", r.final_state, out)
    out[f"{name}.final_cs"] = r.final_controller_state


def dump(path: str) -> None:
    from looplab import registry as R
    from looplab.engine import mimo as M
    from looplab.engine.system import Disturbances
    from looplab.plants.birotor.setup import BirotorScenario
    from looplab.plants.birotor.system import general_engine_records

    out: dict[str, np.ndarray] = {}

    def wb(settings: dict[str, str]):
        pm = R.plant("wood-berry")
        cm = R.get_controller("pi", pm)
        p, c, sc = R.split_settings(settings, pm, cm, pm.scenario())
        return pm.records(p, cm, c, sc)

    def both(name: str, recs, seed: int, backends=("numba", "python")) -> None:
        for b in backends:
            _result(f"{name}.{b}", M.simulate_system(*recs, seed=seed, backend=b), out)

    def batch(name: str, recs, seeds, lanes: int = M.LANES, record: bool = True) -> None:
        jobs = [(*recs, s) for s in seeds]
        for i, r in enumerate(M.run_system_batch(jobs, record=record, lanes=lanes, progress=False)):
            _result(f"{name}.{i}", r, out)

    recs = wb({"sigma": "0.01"})
    both("wb", recs, 3)
    batch("wb_batch", recs, range(203))
    batch("wb_batch_l3", recs, range(20), lanes=3, record=False)
    frac = wb({"sigma": "0.01", "Ts": "0.4"})
    both("wb_frac", frac, 5)
    batch("wb_frac_batch", frac, range(19))
    ros = wb({"integrator": "rosenbrock"})
    both("wb_ros", ros, 0, backends=("numba",))

    s = BirotorScenario()
    ctc = general_engine_records(s)
    both("ctc", ctc, 1, backends=("numba",))
    batch("ctc_batch", ctc, range(17))
    pid = general_engine_records(s.replace(controller="pid-ff"))
    both("pidff", pid, 1, backends=("numba",))
    batch("pidff_batch", pid, range(11), record=False)
    for name, sc in (("ctc_euler", s), ("pidff_euler", s.replace(controller="pid-ff"))):
        eu = general_engine_records(sc.replace(integrator="euler", inner_step=0.016))  # the paper's script
        both(name, eu, 1, backends=("numba",))
        batch(f"{name}_batch", eu, range(9))
    short = s.replace(duration=8.0, metric_window=(5.0, 8.0))
    plant, ctrl, ref, run, sensors, _ = general_engine_records(short)
    dist = Disturbances(windows=((2.0, 3.0, 0.02, "torque"), (6.0, 6.5, -0.01, "torque")), noise={"torque": 1e-4})
    driven = (plant, ctrl, ref, run, sensors, dist)
    both("driven", driven, 7)
    batch("driven_batch", driven, range(9))
    batch("driven_batch_norec", (plant, ctrl, ref, replace(run, record=False), sensors, dist), range(9))
    np.savez(path, **out)
    print(f"{path}: {len(out)} arrays; Eq. 24 of ctc seed 1: {out['ctc.numba.met.iae'][0]!r}")


def compare(a: str, b: str) -> int:
    x, y = np.load(a), np.load(b)
    keys = sorted(set(x.files) | set(y.files))
    bad = [k for k in keys if k not in x.files or k not in y.files or not _same(x[k], y[k])]
    print(f"{len(keys)} arrays, {len(bad)} differ" + (f": {bad[:10]}" if bad else " (bit for bit equal)"))
    return 1 if bad else 0


def _same(p: np.ndarray, q: np.ndarray) -> bool:
    if p.dtype.kind in "US" or q.dtype.kind in "US":
        return bool(p.shape == q.shape and (p == q).all())
    # bit for bit: the bytes themselves (NaN in the same places equal)
    return bool(p.shape == q.shape and p.dtype == q.dtype and p.tobytes() == q.tobytes())


if __name__ == "__main__":
    if sys.argv[1] == "dump":
        dump(sys.argv[2])
    elif sys.argv[1] in ("dump-shared", "dump-together"):
        # the same runs in the loops of engine.mimo.shared_bindings, and with "together" the
        # flagship's records in its one loop (plants.birotor.one_loop)
        from contextlib import nullcontext

        from looplab.engine.mimo import shared_bindings

        if sys.argv[1] == "dump-together":
            from looplab.plants.birotor.one_loop import together
        else:
            together = nullcontext
        with shared_bindings(), together():
            dump(sys.argv[2])
    else:
        sys.exit(compare(sys.argv[2], sys.argv[3]))
