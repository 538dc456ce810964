"""The flagship's single run on the general engine, and Wood-Berry's batch.

* The flagship run (``BirotorScenario()``, CTC Lambda = 2.25, noise on, RK4 at 4 ms) in its
  general records (``plants/birotor/system.py: general_engine_run``; "general records") and
  through the public ``looplab.plants.birotor.setup.simulate`` (the same records, with the
  scenario in the result's meta). They compute the same bits (checked here). Paired rounds
  (one of each, alternately), median of the rounds' bests.
* Wood-Berry under the BLT PI with sensor noise: the compiled batch's controller periods
  per second over 2000 runs, and one run.

Usage: ``python benchmarks/general_engine.py [--out benchmarks/results/general_engine.json]``
(``make bench`` runs it). On a shared, loaded machine the times are noisy (the JSON records
the load average); ``benchmarks/general_engine_instructions.py`` counts instructions per
controller period with callgrind instead, which load does not change.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import statistics
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def _best(f, n):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=os.path.join(HERE, "results", "general_engine.json"))
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args(argv)
    from looplab import registry as R
    from looplab.plants.birotor.setup import BirotorScenario, simulate
    from looplab.plants.birotor.system import general_engine_run

    s = BirotorScenario()
    b = general_engine_run(s, seed=1, backend="numba")
    c = simulate(s, seed=1, backend="numba")
    assert b.metrics["iae"] == c.metrics["iae"], "the records and the public simulate disagree"
    general, public = [], []
    for _ in range(args.rounds):
        general.append(_best(lambda: general_engine_run(s, seed=1, backend="numba"), 10))
        public.append(_best(lambda: simulate(s, seed=1, backend="numba"), 10))
    pm = R.plant("wood-berry")
    cm = R.get_controller("pi", pm)
    p, c, sc = R.split_settings({"sigma": "0.01"}, pm, cm, pm.scenario())
    pm.batch([(p, cm, c, sc)], range(16))  # compile or load
    n_runs = 2000
    t0 = time.perf_counter()
    pm.batch([(p, cm, c, sc)], range(n_runs))
    t_batch = time.perf_counter() - t0
    periods = n_runs * int(sc.duration / sc.Ts)
    one = _best(lambda: pm.simulate(p, cm, c, sc, seed=1), 10)
    res = {
        "when": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "load": os.getloadavg()[0],
        "flagship_single_run_s": {
            "general_records": statistics.median(general),
            "setups_simulate": statistics.median(public),
            "eq24": b.metrics["iae"],
        },
        "wood_berry": {
            "single_run_s": one,
            "batch_runs": n_runs,
            "batch_s": t_batch,
            "controller_periods_per_s": periods / t_batch,
        },
    }
    f = res["flagship_single_run_s"]
    print(
        f"flagship single run: general records {f['general_records'] * 1e3:.2f} ms, setups simulate "
        f"{f['setups_simulate'] * 1e3:.2f} ms; Wood-Berry: one run {one * 1e3:.2f} ms, batch "
        f"{periods / t_batch:.3g} periods/s"
    )
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(res, fh, indent=2)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
