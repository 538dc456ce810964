"""looplab's speed benchmark (``make bench``): one run, one machine, a table and a JSON file.

The flagship scenario: ``BirotorScenario()``, the paper's 85-s trajectory, CTC with
Lambda = 2.25, the Table 2 plant (80 ms dead time; the package's default actuator reading,
recorded in the JSON), sensor noise on (sigma = 0.5053 deg), controller period 16 ms, plant
RK4 at the inner step 4 ms in every contestant.

There is one engine, the general one (``looplab.engine.mimo``), and one set of records: the
flagship's general records (``plants/birotor/system.py: general_engine_records``; what
``looplab.plants.birotor.setup.simulate`` and ``looplab birotor sweep`` run).

Contestants
-----------
a. looplab compiled (numba): one run through the public ``simulate`` (metrics only, and
   with the full trace), and a batch of runs (different seeds) on all cores
   (``engine.mimo.run_system_metrics``) with the Monte Carlo's lanes (runs interleaved per
   core), with one lane and with one thread; and the bound batch kernel alone on arrays packed
   beforehand (``benchmarks/packed_batch.py``).
b. looplab interpreted: the same kernels as plain Python.
c. python-control 0.10: the same closed loop as a discrete ``nlsys`` at the inner step,
   run by ``input_output_response`` (see ``benchmarks/pc_loop.py`` for how and why).

Also: compile time (cold, separate from run time), the Fig. 9 + Fig. 16 study with 100
seeds per point (warm), a 10^4-run metrics-only batch in a fresh process (its peak
memory: tracemalloc of the batch call and the process's peak RSS, VmHWM), and the cold
``looplab reproduce birotor`` when that command exists.

Peak memory per contestant is tracemalloc's peak (Python and numpy allocations) in a
separate, untimed repetition. Timings are wall-clock seconds; the machine's load average
is recorded with them because other processes share the two cores.

Usage: ``python benchmarks/run.py [--quick] [--no-extras] [--out benchmarks/results/bench.json]``.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

TARGETS = {
    "single_speedup_vs_python_control": 500.0,
    "batch_periods_per_s": 1.5e7,
    "study_s": 10.0,
    "reproduce_cold_s": 60.0,
    "batch_1e4_peak_mb": 300.0,
    "paper_euler_single_speedup_vs_python_control": 500.0,
    "paper_euler_batch_periods_per_s": 1.5e7,
}


def machine() -> dict:
    import control
    import numba
    import numpy
    import scipy

    cpu = platform.processor()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {
        "date_utc": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": cpu,
        "cores": os.cpu_count(),
        "numba_threads": numba.get_num_threads(),
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "control": control.__version__,
        "platform": platform.platform(),
    }


def load() -> float:
    return round(os.getloadavg()[0], 2)


def timed(fn, repeat: int):
    """Wall-clock median and minimum of ``repeat`` calls, and the median CPU seconds (all
    threads of this process: less sensitive to other processes on the machine)."""
    ts, cpu = [], []
    out = None
    for _ in range(repeat):
        c = time.process_time()
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return {"median_s": statistics.median(ts), "min_s": min(ts), "cpu_s": statistics.median(cpu), "repeat": repeat}, out


def rss_mb(field: str = "VmRSS") -> float:
    """Resident memory of this process (``VmRSS``) or its peak (``VmHWM``), MB.

    Not ``getrusage().ru_maxrss``: Linux carries the parent's resident size at fork over
    into a child's ru_maxrss, so a child of a big process would report the parent's peak."""
    with open("/proc/self/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024
    return float("nan")


def peak_mb(fn) -> float:
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1] / 2**20
    finally:
        tracemalloc.stop()


def flagship():
    from looplab.plants.birotor.setup import BirotorScenario

    return BirotorScenario()  # 85 s, CTC Lambda 2.25, Table 2 (lag), noise on, inner step 4 ms


def mem_batch(n_runs: int, records: str = "general") -> dict:
    """Child process: a metrics-only batch of ``n_runs`` flagship runs; its time and memory
    (the Monte Carlo of ``looplab birotor sweep``; ``records`` is recorded, the general
    records being the only ones)."""
    from looplab.plants.birotor.monte_carlo import monte_carlo

    s = flagship()

    def batch(seeds):
        return monte_carlo([s], seeds)[0]

    batch(range(2))  # compile
    rss0 = rss_mb()
    peak0 = rss_mb("VmHWM")
    tracemalloc.start()
    c = time.process_time()
    t = time.perf_counter()
    mets = batch(range(n_runs))
    wall = time.perf_counter() - t
    cpu_s = time.process_time() - c
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    rss = rss_mb("VmHWM")
    ok = sum(m["status"] == "ok" for m in mets)
    return {
        "runs": n_runs,
        "records": records,
        "wall_s": wall,
        "cpu_s": cpu_s,
        "tracemalloc_peak_mb": peak,
        "max_rss_mb": rss,
        "ok": ok,
        "rss_before_batch_mb": rss0,
        "max_rss_before_batch_mb": peak0,
        "load": load(),
    }


def cold_compile() -> dict:
    """Child process: cold compile time of the single-run and the batch kernels."""
    t0 = time.perf_counter()
    from looplab.plants.birotor.monte_carlo import monte_carlo
    from looplab.plants.birotor.setup import simulate

    t1 = time.perf_counter()
    s = flagship()
    short = s.replace(duration=6.0, metric_window=(5.0, 6.0))
    simulate(short, seed=0, backend="numba", record=False)
    t2 = time.perf_counter()
    monte_carlo([short], [0, 1])
    t3 = time.perf_counter()
    simulate(short.replace(controller="pid-ff"), seed=0, backend="numba")
    monte_carlo([short.replace(controller="pid-ff")], [0, 1])
    t4 = time.perf_counter()
    return {"import_s": t1 - t0, "single_ctc_s": t2 - t1, "batch_ctc_s": t3 - t2, "pid_ff_single_and_batch_s": t4 - t3}


def kernel_only(jobs, repeat: int, lanes: int) -> dict:
    """Time the general engine's bound batch kernel itself (``run_batch_lanes``) on ``jobs``
    packed beforehand (one structure; ``benchmarks/packed_batch.py``)."""
    import packed_batch

    go, _ = packed_batch.packed(jobs, lanes)
    go()
    return timed(go, repeat)[0]


def child(mode: str, *args: str, cache: str | None = None) -> dict:
    """Run ``mode`` in a fresh process; with an empty numba cache (a cold start), or with the
    cache folder ``cache`` (a warm start once an earlier child has filled it)."""
    cmd = [sys.executable, os.path.abspath(__file__), "--child", mode, *args]

    def go(folder):
        out = subprocess.run(
            cmd, check=True, capture_output=True, text=True, env={**os.environ, "LOOPLAB_CACHE_DIR": folder}
        ).stdout
        return json.loads(out.strip().splitlines()[-1])

    if cache is not None:
        return go(cache)
    with tempfile.TemporaryDirectory() as folder:
        return go(folder)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small counts (checks the script, not the machine)")
    ap.add_argument("--out", default=os.path.join(HERE, "results", "bench.json"))
    ap.add_argument(
        "--no-extras", action="store_true", help="skip startup.py, general_engine.py and the bench_*.py scripts"
    )
    ap.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        mode = args.child[0]
        res = mem_batch(int(args.child[1]), *args.child[2:]) if mode == "mem" else cold_compile()
        print(json.dumps(res))
        return 0

    quick = args.quick
    info = machine()
    print(
        f"looplab benchmark, {info['date_utc']}, {info['cpu']}, {info['cores']} cores, "
        f"numba {info['numba']}, control {info['control']}",
        flush=True,
    )
    res = {"machine": info, "scenario": {}, "contestants": {}, "study": {}, "targets": TARGETS}

    # compile time, cold, in a fresh process with an empty on-disk cache
    res["compile"] = child("compile")
    print(f"  compile (cold): {res['compile']}", flush=True)

    import numba
    import numpy as np

    import pc_loop
    from looplab.engine.mimo import run_system_metrics
    from looplab.plants.birotor.monte_carlo import GENERAL_LANES, monte_carlo
    from looplab.plants.birotor.setup import simulate
    from looplab.plants.birotor.system import general_engine_records

    LANES = GENERAL_LANES

    def run_metrics(jobs, lanes=LANES):
        return run_system_metrics(jobs, lanes=lanes)

    s = flagship()
    n_periods = int(round(s.duration / s.Ts))
    res["scenario"] = {
        **{k: v for k, v in s.describe().items()},
        "periods": n_periods,
        "inner_steps": n_periods * int(round(s.Ts / s.inner_step)),
    }
    simulate(s, seed=0, backend="numba")  # warm: compile this process's twins
    C = res["contestants"]

    # a. compiled, single run
    t, r = timed(lambda: simulate(s, seed=1, backend="numba", record=False), 5 if quick else 30)
    C["looplab_compiled_single"] = {
        **t,
        "iae": r.metrics["iae"],
        "load": load(),
        "peak_mb": peak_mb(lambda: simulate(s, seed=1, backend="numba", record=False)),
    }
    t, r = timed(lambda: simulate(s, seed=1, backend="numba", record=True), 5 if quick else 30)
    C["looplab_compiled_single_trace"] = {
        **t,
        "iae": r.metrics["iae"],
        "load": load(),
        "peak_mb": peak_mb(lambda: simulate(s, seed=1, backend="numba")),
    }
    # a. compiled, batch over all cores
    rec = general_engine_records(s)
    nb = 100 if quick else 2000
    jobs = [(*rec, seed) for seed in range(nb)]
    run_metrics(jobs[:4])
    t, mets = timed(lambda: run_metrics(jobs), 1 if quick else 5)
    C["looplab_compiled_batch"] = {
        **t,
        "runs": nb,
        "threads": numba.get_num_threads(),
        "lanes": LANES,
        "median_s_per_run": t["median_s"] / nb,
        "load": load(),
        "iae_seed1": mets[1]["iae"],
    }
    # the compiled batch kernel alone, on arrays packed beforehand (generators seeded):
    # the engine's own throughput, without the per-run Python set-up
    nk = min(nb, 384)
    C["looplab_compiled_batch_kernel_only"] = {
        **kernel_only(jobs[:nk], 1 if quick else 5, LANES),
        "runs": nk,
        "threads": numba.get_num_threads(),
        "lanes": LANES,
        "load": load(),
    }
    C["looplab_compiled_batch_kernel_only"]["median_s_per_run"] = (
        C["looplab_compiled_batch_kernel_only"]["median_s"] / nk
    )
    # the same batch as the Monte Carlo of `looplab birotor sweep` (plants.birotor.monte_carlo:
    # its single-output metrics dicts built from the general ones; the same numbers)
    monte_carlo([s], range(4))
    t, mg = timed(lambda: monte_carlo([s], range(nb)), 1 if quick else 5)
    assert [m["iae"] for m in mg[0]] == [m["iae"] for m in mets], "the Monte Carlo and the batch disagree"
    C["looplab_compiled_monte_carlo"] = {
        **t,
        "runs": nb,
        "threads": numba.get_num_threads(),
        "lanes": GENERAL_LANES,
        "median_s_per_run": t["median_s"] / nb,
        "load": load(),
    }
    # the same batch one run at a time per core: what interleaving lanes buys
    run_metrics(jobs[:4], lanes=1)
    t, mets1 = timed(lambda: run_metrics(jobs[: nb // 2], lanes=1), 1 if quick else 2)
    C["looplab_compiled_batch_1lane"] = {
        **t,
        "runs": nb // 2,
        "threads": numba.get_num_threads(),
        "lanes": 1,
        "median_s_per_run": t["median_s"] / (nb // 2),
        "load": load(),
    }
    assert [m["iae"] for m in mets1] == [m["iae"] for m in mets[: nb // 2]], "lanes changed a result"
    numba.set_num_threads(1)
    t1, _ = timed(lambda: run_metrics(jobs[: nb // 4]), 1 if quick else 2)
    numba.set_num_threads(info["numba_threads"])
    C["looplab_compiled_batch_1thread"] = {
        **t1,
        "runs": nb // 4,
        "median_s_per_run": t1["median_s"] / (nb // 4),
        "load": load(),
    }
    print(
        f"  compiled: single {C['looplab_compiled_single']['median_s'] * 1e3:.2f} ms, batch "
        f"{C['looplab_compiled_batch']['median_s_per_run'] * 1e3:.3f} ms/run",
        flush=True,
    )

    # b. interpreted
    t, r = timed(lambda: simulate(s, seed=1, backend="python", record=False), 1 if quick else 3)
    C["looplab_interpreted"] = {
        **t,
        "iae": r.metrics["iae"],
        "load": load(),
        "peak_mb": None if quick else peak_mb(lambda: simulate(s, seed=1, backend="python", record=False)),
    }
    print(f"  interpreted: {C['looplab_interpreted']['median_s']:.3f} s", flush=True)

    # c. python-control, in rounds paired with looplab's single run: the machine's speed
    # drifts by tens of percent within minutes, so the ratio is taken within each round
    rounds, pc_times, ratios, iae_pc = (1 if quick else 5), [], [], None
    for _ in range(rounds):
        t, (iae_pc, _) = timed(lambda: pc_loop.run(s, 1), 1)
        tl, _ = timed(lambda: simulate(s, seed=1, backend="numba", record=False), 10)
        pc_times.append(t)
        ratios.append(t["median_s"] / tl["median_s"])
    C["python_control_nlsys"] = {
        "median_s": statistics.median(x["median_s"] for x in pc_times),
        "min_s": min(x["min_s"] for x in pc_times),
        "cpu_s": statistics.median(x["cpu_s"] for x in pc_times),
        "repeat": rounds,
        "iae": iae_pc,
        "load": load(),
        "peak_mb": None if quick else peak_mb(lambda: pc_loop.run(s, 1)),
    }
    res["single_paired"] = {"rounds": rounds, "ratios": ratios, "median_ratio": statistics.median(ratios)}
    print(
        f"  python-control: {C['python_control_nlsys']['median_s']:.3f} s; paired ratio to the compiled "
        f"single run {statistics.median(ratios):.0f} (rounds {', '.join(f'{r:.0f}' for r in ratios)})",
        flush=True,
    )

    # the same contestants under the paper's own integration: explicit Euler at the 16 ms period
    # (one plant step per controller period instead of four RK4 steps: 16x fewer derivative calls)
    pe = s.replace(integrator="euler", inner_step=s.Ts)
    simulate(pe, seed=0, backend="numba")
    P = {}
    t, r = timed(lambda: simulate(pe, seed=1, backend="numba", record=False), 5 if quick else 30)
    P["looplab_compiled_single"] = {**t, "iae": r.metrics["iae"], "load": load()}
    rec_e = general_engine_records(pe)
    jobs_e = [(*rec_e, seed) for seed in range(nb)]
    run_metrics(jobs_e[:4])
    t, _ = timed(lambda: run_metrics(jobs_e), 1 if quick else 3)
    P["looplab_compiled_batch"] = {**t, "runs": nb, "median_s_per_run": t["median_s"] / nb, "load": load()}
    t, (iae_pe, _) = timed(lambda: pc_loop.run(pe, 1), 1 if quick else 3)
    P["python_control_nlsys"] = {**t, "iae": iae_pe, "load": load()}
    for c in P.values():
        c["s_per_run"] = c.get("median_s_per_run", c["median_s"])
        c["periods_per_s"] = n_periods / c["s_per_run"]
    for c in P.values():
        c["speedup_vs_python_control"] = P["python_control_nlsys"]["s_per_run"] / c["s_per_run"]
    res["paper_integration"] = {"integrator": "euler", "inner_step_s": pe.inner_step, "contestants": P}
    print(
        f"  paper integration (Euler, 16 ms): single {P['looplab_compiled_single']['s_per_run'] * 1e3:.2f} ms, "
        f"batch {P['looplab_compiled_batch']['periods_per_s']:.3g} periods/s, python-control "
        f"{P['python_control_nlsys']['s_per_run']:.3f} s",
        flush=True,
    )

    for c in C.values():
        per_run = c.get("median_s_per_run", c["median_s"])
        c["s_per_run"] = per_run
        c["periods_per_s"] = n_periods / per_run
    pc = C["python_control_nlsys"]["s_per_run"]
    for c in C.values():
        c["speedup_vs_python_control"] = pc / c["s_per_run"]
    same = [C[k]["iae"] for k in ("looplab_compiled_single", "looplab_interpreted", "python_control_nlsys")]
    res["agreement"] = {"iae_seed1": same, "max_rel_diff": float(np.ptp(same) / abs(same[0]))}

    # the Fig. 9 + Fig. 16 study, warm
    from looplab.plants.birotor.setup import PAPER_LAMBDAS
    from looplab.studies.birotor.robustness import robustness_table
    from looplab.studies.birotor.sweep import lambda_sweep

    lambda_sweep(PAPER_LAMBDAS, 1)
    robustness_table(1)
    seeds = 10 if quick else 100
    c0 = time.process_time()
    t0 = time.perf_counter()
    sw = lambda_sweep(PAPER_LAMBDAS, seeds)
    t1_ = time.perf_counter()
    rb = robustness_table(seeds)
    t2 = time.perf_counter()
    c2 = time.process_time()
    n_runs = len(PAPER_LAMBDAS) * seeds + 2 * len(rb["cases"]) * seeds
    res["study"] = {
        "seeds": seeds,
        "lambdas": len(PAPER_LAMBDAS),
        "robustness_cases": len(rb["cases"]),
        "runs": n_runs,
        "fig9_s": t1_ - t0,
        "fig16_s": t2 - t1_,
        "total_s": t2 - t0,
        "cpu_s": c2 - c0,
        "load": load(),
        "best_lambda": sw["best_lambda"],
    }
    print(f"  Fig. 9 + Fig. 16 study, {seeds} seeds: {t2 - t0:.2f} s ({n_runs} runs)", flush=True)

    # 10^4-run metrics-only batch, fresh process
    n_mem = str(1000 if quick else 10000)
    res["batch_1e4"] = child("mem", n_mem, "general")
    b = res["batch_1e4"]
    # the same batch in a process whose numba cache an earlier one filled (warm: no compiler in
    # the process, so its peak is the batch's own)
    with tempfile.TemporaryDirectory() as cache:
        child("mem", "2", "general", cache=cache)
        res["batch_1e4_warm_cache"] = child("mem", n_mem, "general", cache=cache)
    for key in ("batch_1e4", "batch_1e4_warm_cache"):
        res[key]["periods_per_s"] = res[key]["runs"] * n_periods / res[key]["wall_s"]
    print(
        f"  10^4 batch: {b['wall_s']:.1f} s, {b['periods_per_s']:.3g} periods/s, tracemalloc peak "
        f"{b['tracemalloc_peak_mb']:.1f} MB, max RSS {b['max_rss_mb']:.0f} MB (before the batch: "
        f"{b['rss_before_batch_mb']:.0f} MB, peak {b['max_rss_before_batch_mb']:.0f} MB)",
        flush=True,
    )
    for key in ("batch_1e4_warm_cache",):
        x = res[key]
        print(
            f"  {key}: {x['wall_s']:.1f} s, {x['periods_per_s']:.3g} periods/s, max RSS {x['max_rss_mb']:.0f} MB "
            f"(before the batch: {x['rss_before_batch_mb']:.0f} MB, peak {x['max_rss_before_batch_mb']:.0f} MB)",
            flush=True,
        )

    # cold `looplab reproduce birotor`, if that command exists
    exe = shutil.which("looplab") or os.path.join(os.path.dirname(sys.executable), "looplab")
    probe = subprocess.run([exe, "reproduce", "--help"], capture_output=True, text=True)
    if probe.returncode == 0 and not quick:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            p = subprocess.run(
                [exe, "reproduce", "birotor", "--out", tmp],
                capture_output=True,
                text=True,
                env={**os.environ, "LOOPLAB_CACHE_DIR": os.path.join(tmp, "cache")},
            )
            res["reproduce_cold"] = {"wall_s": time.perf_counter() - t0, "rc": p.returncode, "load": load()}
    else:
        res["reproduce_cold"] = {"wall_s": None, "note": "not measured (command absent or --quick)"}

    verdict = {
        "single_speedup_vs_python_control": res["single_paired"]["median_ratio"],
        "batch_periods_per_s": max(
            C["looplab_compiled_batch"]["periods_per_s"],
            C["looplab_compiled_monte_carlo"]["periods_per_s"],
            b["periods_per_s"],
        ),
        "study_s": res["study"]["total_s"],
        "reproduce_cold_s": res["reproduce_cold"]["wall_s"],
        "batch_1e4_peak_mb": b["max_rss_mb"],
        "paper_euler_single_speedup_vs_python_control": P["looplab_compiled_single"]["speedup_vs_python_control"],
        "paper_euler_batch_periods_per_s": P["looplab_compiled_batch"]["periods_per_s"],
    }
    res["verdict"] = {}
    for k, v in verdict.items():
        goal = TARGETS[k]
        higher = "speedup" in k or "periods_per_s" in k
        met = None if v is None else (v >= goal if higher else v < goal)
        res["verdict"][k] = {"measured": v, "target": goal, "met": met}

    print()
    print(f"  {'contestant':<52} {'s/run':>10} {'periods/s':>11} {'x py-control':>12} {'peak MB':>8}")
    for name, c in C.items():
        pm = "-" if c.get("peak_mb") is None else f"{c['peak_mb']:.1f}"
        print(
            f"  {name:<52} {c['s_per_run']:>10.3g} {c['periods_per_s']:>11.3g} "
            f"{c['speedup_vs_python_control']:>12.1f} {pm:>8}"
        )
    print("  Eq. 24 (seed 1) compiled / interpreted / python-control: " + " / ".join(f"{v:.10g}" for v in same))
    print()
    for k, v in res["verdict"].items():
        m = v["measured"]
        shown = "-" if m is None else f"{m:.3g}"
        state = "n/a" if v["met"] is None else ("met" if v["met"] else "MISSED")
        print(f"  target {k:<44} {shown:>10} (target {v['target']:.3g}): {state}")
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(res, fh, indent=2)
    md = os.path.splitext(args.out)[0] + ".md"
    with open(md, "w") as fh:
        fh.write(markdown(res))
    print(f"\n  written {args.out} and {md}")
    if not quick and not args.no_extras:
        # start-up of the command line in new processes, cold and warm cache (startup.json)
        subprocess.run([sys.executable, os.path.join(HERE, "startup.py")], check=True)
        # the flagship's single run and batch on the general engine; Wood-Berry's batch (general_engine.json)
        subprocess.run([sys.executable, os.path.join(HERE, "general_engine.py")], check=True)
        # each chapter's own benchmark (``benchmarks/bench_<name>.py``, writing results/<name>.json)
        for name in sorted(os.listdir(HERE)):
            if name.startswith("bench_") and name.endswith(".py"):
                subprocess.run([sys.executable, os.path.join(HERE, name)], check=True)
    return 0


def markdown(res) -> str:
    """The tables of docs/performance.md, from one benchmark run."""
    m = res["machine"]
    C = res["contestants"]
    lines = [
        f"Measured {m['date_utc']} on {m['cpu']}, {m['cores']} cores, Python {m['python']}, numpy {m['numpy']}, "
        f"numba {m['numba']}, python-control {m['control']} (`make bench`).",
        "",
        "| contestant | s per run | CPU s per run | controller periods/s | x python-control | peak MB (tracemalloc) "
        "| load avg |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, c in C.items():
        runs = c.get("runs", 1)
        pm = "-" if c.get("peak_mb") is None else f"{c['peak_mb']:.1f}"
        lines.append(
            f"| {name} | {c['s_per_run']:.4g} | {c['cpu_s'] / runs:.4g} | {c['periods_per_s']:.3g} | "
            f"{c['speedup_vs_python_control']:.1f} | {pm} | {c['load']:.2f} |"
        )
    cc = res["compile"]
    b = res["batch_1e4"]
    st = res["study"]
    pc = C["python_control_nlsys"]["s_per_run"]
    per = b["wall_s"] / b["runs"]
    lines.append(
        f"| looplab_compiled_batch_1e4 (fresh process) | {per:.4g} | {b['cpu_s'] / b['runs']:.4g} | "
        f"{b['periods_per_s']:.3g} | {pc / per:.1f} | {b['tracemalloc_peak_mb']:.1f} | {b['load']:.2f} |"
    )
    sp = res.get("single_paired")
    if sp:
        lines += [
            "",
            f"Single run against python-control in {sp['rounds']} paired rounds (one python-control run, "
            f"then 10 compiled runs, each round): ratios "
            + ", ".join(f"{r:.0f}" for r in sp["ratios"])
            + f"; median {sp['median_ratio']:.0f} (the verdict).",
        ]
    cb = C["looplab_compiled_batch"]
    lines += [
        "",
        f"Batch ({cb['runs']} runs, {cb.get('lanes', '-')} lanes, {cb.get('threads', '-')} threads), "
        f"{cb['repeat']} repeats: median {cb['runs'] * res['scenario']['periods'] / cb['median_s']:.3g}, best "
        f"{cb['runs'] * res['scenario']['periods'] / cb['min_s']:.3g} periods/s.",
    ]
    lines += [
        "",
        "Eq. 24 of seed 1, compiled / interpreted / python-control: "
        + " / ".join(f"{v:.12g}" for v in res["agreement"]["iae_seed1"])
        + f" (largest relative difference {res['agreement']['max_rel_diff']:.1e}).",
        "",
        f"Compile (cold process, no on-disk cache): import {cc['import_s']:.1f} s, CTC single run "
        f"{cc['single_ctc_s']:.1f} s, CTC batch kernel {cc['batch_ctc_s']:.1f} s, PID-FF single + batch "
        f"{cc['pid_ff_single_and_batch_s']:.1f} s.",
        "",
        f"Fig. 9 + Fig. 16 study, {st['seeds']} seeds per point ({st['lambdas']} Lambdas + {st['robustness_cases']} "
        f"cases x 2 controllers = {st['runs']} runs), warm: {st['total_s']:.2f} s "
        f"(Fig. 9 {st['fig9_s']:.2f} s, Fig. 16 {st['fig16_s']:.2f} s), {st['cpu_s']:.1f} CPU s over both cores, "
        f"load {st['load']:.2f}.",
        "",
        f"{b['runs']}-run metrics-only batch in a fresh process with an "
        f"empty numba cache: {b['wall_s']:.1f} s, {b['cpu_s']:.1f} CPU s "
        f"({b['periods_per_s']:.3g} periods/s wall, load {b['load']:.2f}), tracemalloc peak of the batch {b['tracemalloc_peak_mb']:.1f} MB, "
        f"process RSS before the batch (kernels compiled) {b['rss_before_batch_mb']:.0f} MB (peak so far "
        f"{b['max_rss_before_batch_mb']:.0f} MB), process peak RSS (VmHWM) {b['max_rss_mb']:.0f} MB.",
        "",
    ]
    for key, what in (("batch_1e4_warm_cache", "in the general records, numba cache filled by an earlier process"),):
        x = res.get(key)
        if x:
            lines += [
                f"The same batch {what}: {x['wall_s']:.1f} s ({x['periods_per_s']:.3g} periods/s, load "
                f"{x['load']:.2f}), process RSS before the batch {x['rss_before_batch_mb']:.0f} MB (peak so far "
                f"{x['max_rss_before_batch_mb']:.0f} MB), process peak RSS {x['max_rss_mb']:.0f} MB.",
                "",
            ]
    rc = res["reproduce_cold"]
    lines.append(
        "`looplab reproduce birotor`, cold: "
        + ("not measured" if rc["wall_s"] is None else f"{rc['wall_s']:.1f} s (exit {rc['rc']})")
        + "."
    )
    pi = res.get("paper_integration")
    if pi:
        lines += [
            "",
            f"Under the paper's own integration (explicit {pi['integrator']} at {pi['inner_step_s'] * 1e3:.0f} ms, "
            "one plant step per controller period), same scenario otherwise:",
            "",
            "| contestant | s per run | controller periods/s | x python-control |",
            "|---|---:|---:|---:|",
        ]
        for name, c in pi["contestants"].items():
            lines.append(
                f"| {name} | {c['s_per_run']:.4g} | {c['periods_per_s']:.3g} | {c['speedup_vs_python_control']:.1f} |"
            )
    lines += ["", "| target | measured | goal | verdict |", "|---|---:|---:|---|"]
    for k, v in res["verdict"].items():
        meas = "-" if v["measured"] is None else f"{v['measured']:.3g}"
        verdict = "n/a" if v["met"] is None else ("met" if v["met"] else "missed")
        lines.append(f"| {k} | {meas} | {v['target']:.3g} | {verdict} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
