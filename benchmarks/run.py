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
``looplab reproduce birotor``.

Peak memory per contestant is tracemalloc's peak (Python and numpy allocations) in a
separate, untimed repetition. Timings are wall-clock seconds; the machine's load average
is recorded with them because other processes share the two cores.

Issue 25's table
----------------
``make bench`` ends with the table of issue 25 ("A first run in seconds", :data:`ISSUE25`):
each row's figure before the issue, now (measured in this run), the goal, the verdict, the
load when its measurement began (the 1-, 5- and 15-minute load averages, as ``uptime`` prints
them) and the command that measured it; ``bench.md`` opens with it. Cold figures come from new
processes with an empty ``LOOPLAB_CACHE_DIR``; the single run's ratio to python-control from
paired rounds. The first runs and the warm ``birotor simulate`` are ``benchmarks/startup.py``'s
(``first_run.json``, ``startup.json``), run by this script before the table is written. Two rows
take minutes and run only when asked for:

- a newcomer's first ``make run``, install included (``--newcomer`` or ``BENCH_NEWCOMER=1``):
  ``git clone`` of this repository's HEAD into a temporary folder, then ``make run
  PYTHON=python3.11`` there, timed as one command: a new venv, pip from the machine's package
  index as configured but an empty pip cache, an empty ``LOOPLAB_CACHE_DIR`` and matplotlib
  config folder (what a newcomer has), then ``looplab reproduce birotor``;
- ``make test`` on a clean clone with an empty cache (``--make-test`` or ``BENCH_MAKE_TEST=1``):
  in such a clone (the newcomer's, after its ``make run``, or one installed for it, the install
  not counted), ``make test`` with a new empty ``LOOPLAB_CACHE_DIR`` and npm cache; ``npm ci``
  included, as on a clean clone. The suite writes no timing file of its own, so this runs it.

A row not measured in this run says so ("not run: BENCH_NEWCOMER=1"), never an older number.
``--only ROW,...`` measures those rows alone (quick checks; it prints the table and writes
nothing unless ``--out`` is given).

Usage::

    python benchmarks/run.py [--quick] [--no-extras] [--newcomer] [--make-test] [--out benchmarks/results/bench.json]
    python benchmarks/run.py --only first_birotor_ctc,simulate_warm [--quick] [--out FILE]
    BENCH_NEWCOMER=1 BENCH_MAKE_TEST=1 make bench      # every row (the two slow ones add ~15 min)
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

RESULTS = os.path.join(HERE, "results")
ROOT = os.path.dirname(HERE)

#: goals of the full benchmark's verdict; the first four are issue 25's rows (its goals: 1000x,
#: 2.5e7 periods/s, 45 s, 300 MB), the others earlier issues' (listed under the table)
TARGETS = {
    "single_speedup_vs_python_control": 1000.0,
    "batch_periods_per_s": 2.5e7,
    "reproduce_cold_s": 45.0,
    "batch_1e4_peak_mb": 300.0,
    "study_s": 10.0,
    "paper_euler_single_speedup_vs_python_control": 500.0,
    "paper_euler_batch_periods_per_s": 1.5e7,
}
#: the verdict's keys that are rows of issue 25's table
IN_ISSUE25 = ("single_speedup_vs_python_control", "batch_periods_per_s", "reproduce_cold_s", "batch_1e4_peak_mb")

#: issue 25's table: row -> (figure, before (the issue's), goal, goal as shown, higher is better, unit)
ISSUE25 = {
    "reproduce_cold": ("`looplab reproduce birotor` from an empty cache", "193 s", 45.0, "<= 45 s", False, "s"),
    "newcomer_make_run": (
        "a newcomer's first `make run` (install included)",
        "4-5 min on a quiet machine",
        90.0,
        "<= 90 s",
        False,
        "s",
    ),
    "first_birotor_ctc": (
        "first `looplab birotor simulate --controller ctc --json` ever",
        "8.65 s",
        2.5,
        "<= 2.5 s",
        False,
        "s",
    ),
    "first_wood_berry_pi": (
        "first `looplab simulate wood-berry --controller pi --json` ever",
        "10.0 s",
        2.5,
        "<= 2.5 s",
        False,
        "s",
    ),
    "first_from_function": (
        "first simulate of a user's own `from_function` plant",
        "42 s (DC motor; 4 s after)",
        3.0,
        "<= 3 s",
        False,
        "s",
    ),
    "make_test_clean": ("`make test` on a clean clone, empty cache", "~11 min", 480.0, "<= 8 min", False, "min"),
    "single_speedup": ("warm single run vs python-control, paired rounds", "485x", 1000.0, ">= 1000x", True, "x"),
    "batch_periods": ("warm batch, controller periods/s", "1.29e7", 2.5e7, ">= 2.5e7", True, "rate"),
    "batch_1e4_rss": (
        "10^4-run metrics-only batch, peak RSS, fresh process",
        "381 MB",
        300.0,
        "<= 300 MB",
        False,
        "MB",
    ),
    "simulate_warm": ("`looplab birotor simulate` warm, new process", "0.71 s", 0.5, "<= 0.5 s", False, "s"),
}
#: the first-run rows: startup.py's FIRST_RUN entry each reads (with the default backend, auto)
FIRST_ROWS = {
    "first_birotor_ctc": "birotor_simulate_ctc",
    "first_wood_berry_pi": "simulate_wood_berry_pi",
    "first_from_function": "simulate_dc_motor_pi",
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
    """Time the general engine's bound batch kernel itself (``run_batch_over`` over the bound single-run loop) on ``jobs``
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


def uptime() -> str:
    """The 1-, 5- and 15-minute load averages, as ``uptime`` prints them (``/proc/loadavg``)."""
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


def looplab_exe() -> str:
    """This environment's ``looplab`` (the venv of ``sys.executable``), else the one on PATH."""
    mine = os.path.join(os.path.dirname(sys.executable), "looplab")
    return mine if os.path.exists(mine) else (shutil.which("looplab") or mine)


def _alive(lock: str) -> bool:
    try:
        with open(lock) as fh:
            text = fh.read().strip()
    except OSError:
        return False
    if not text:
        return True  # just taken: its pid is written next
    try:
        os.kill(int(text), 0)
    except (ValueError, ProcessLookupError):
        return False
    except PermissionError:
        return True
    return True


def wait_background(cache: str, limit: float = 900.0) -> float:
    """Wait until the background compiles a cold command left in ``cache`` (looplab.engine.auto)
    have ended: they would load the machine under the next measurement. Seconds waited."""
    import startup

    t0 = time.perf_counter()
    while any(_alive(x) for x in startup.background_compiles(cache)) and time.perf_counter() - t0 < limit:
        time.sleep(0.5)
    return round(time.perf_counter() - t0, 1)


def warm_batches(s, nb: int, repeat: int) -> dict:
    """The flagship's batch of ``nb`` seeds, warm in this process, through the engine
    (``run_system_metrics``, the Monte Carlo's lanes) and through the Monte Carlo of
    ``looplab birotor sweep`` (``plants.birotor.monte_carlo``: its single-output metrics dicts
    built from the general ones; the same numbers)."""
    import numba

    from looplab.engine.mimo import run_system_metrics
    from looplab.plants.birotor.monte_carlo import GENERAL_LANES, monte_carlo
    from looplab.plants.birotor.system import general_engine_records

    n_periods = round(s.duration / s.Ts)
    jobs = [(*general_engine_records(s), seed) for seed in range(nb)]

    def row(t: dict, up: str, **extra) -> dict:
        return {
            **t,
            "runs": nb,
            "threads": numba.get_num_threads(),
            "lanes": GENERAL_LANES,
            "median_s_per_run": t["median_s"] / nb,
            "load": load(),
            "uptime": up,
            **extra,
        }

    run_system_metrics(jobs[:4], lanes=GENERAL_LANES)
    up = uptime()
    t, mets = timed(lambda: run_system_metrics(jobs, lanes=GENERAL_LANES), repeat)
    out = {"looplab_compiled_batch": row(t, up, iae_seed1=mets[1]["iae"])}
    monte_carlo([s], range(4))
    up = uptime()
    t, mg = timed(lambda: monte_carlo([s], range(nb)), repeat)
    assert [m["iae"] for m in mg[0]] == [m["iae"] for m in mets], "the Monte Carlo and the batch disagree"
    out["looplab_compiled_monte_carlo"] = row(t, up)
    for c in out.values():
        c["periods_per_s"] = n_periods / c["median_s_per_run"]
    return out


def paired_rounds(s, rounds: int) -> tuple[list, list, float | None]:
    """python-control's run against looplab's compiled single run (warm) in ``rounds`` paired
    rounds, one python-control run then 10 compiled runs each: the machine's speed drifts by
    tens of percent within minutes, so the ratio is taken within each round. Returns
    python-control's timings, the rounds' ratios and its Eq. 24 of seed 1."""
    import pc_loop
    from looplab.plants.birotor.setup import simulate

    pc_times, ratios, iae_pc = [], [], None
    for _ in range(rounds):
        t, (iae_pc, _) = timed(lambda: pc_loop.run(s, 1), 1)
        tl, _ = timed(lambda: simulate(s, seed=1, backend="numba", record=False), 10)
        pc_times.append(t)
        ratios.append(t["median_s"] / tl["median_s"])
    return pc_times, ratios, iae_pc


def batch_1e4(n_runs: int) -> dict:
    """The ``n_runs``-run metrics-only batch in a new process with an empty cache: its time
    and peak RSS (issue 25's row)."""
    up = uptime()
    b = child("mem", str(n_runs), "general")
    s = flagship()
    b["periods_per_s"] = b["runs"] * round(s.duration / s.Ts) / b["wall_s"]
    b["uptime"] = up
    return b


def reproduce_cold() -> dict:
    """``looplab reproduce birotor`` in a new process with an empty cache; then the wait for
    the background compiles it left (not counted)."""
    with tempfile.TemporaryDirectory(prefix="looplab-bench-") as tmp:
        cache = os.path.join(tmp, "cache")
        up, l0 = uptime(), load()
        print(f"  looplab reproduce birotor, empty cache (load {up}) ...", flush=True)
        t0 = time.perf_counter()
        p = subprocess.run(
            [looplab_exe(), "reproduce", "birotor", "--out", os.path.join(tmp, "out")],
            capture_output=True,
            text=True,
            env={**os.environ, "LOOPLAB_CACHE_DIR": cache},
        )
        wall = time.perf_counter() - t0
        waited = wait_background(cache)
    row = {"wall_s": wall, "rc": p.returncode, "load": l0, "uptime": up, "background_compile_wait_s": waited}
    if p.returncode:
        row["stderr_tail"] = p.stderr[-2000:]
    print(f"  reproduce birotor (cold): {wall:.1f} s, exit {p.returncode}", flush=True)
    return row


def startup_rows(first: bool, commands: str | None, out: str) -> dict:
    """``benchmarks/startup.py`` (``--first-run --backends auto`` with ``first``) in its own
    process, writing ``out``; its JSON, or ``{"error": ...}`` when it failed."""
    cmd = [sys.executable, os.path.join(HERE, "startup.py"), "--out", out]
    if first:
        cmd += ["--first-run", "--backends", "auto"]
    if commands:
        cmd += ["--commands", commands]
    p = subprocess.run(cmd)
    if p.returncode != 0:
        return {"error": f"startup.py exit {p.returncode}"}
    with open(out) as fh:
        return json.load(fh)


def _clean_env(work: str) -> dict:
    """A newcomer's environment: none of this venv (PATH, VIRTUAL_ENV) nor of an enclosing make
    (MAKEFLAGS would carry `make bench`'s variables into the clone's make); empty caches of pip,
    npm and matplotlib in ``work``."""
    mine = os.path.dirname(os.path.abspath(sys.executable))
    drop = {"VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME", "MAKEFLAGS", "MFLAGS", "MAKELEVEL", "MAKEOVERRIDES"}
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env["PATH"] = os.pathsep.join(d for d in env.get("PATH", "").split(os.pathsep) if d and os.path.abspath(d) != mine)
    for var, name in (("PIP_CACHE_DIR", "pip-cache"), ("npm_config_cache", "npm-cache"), ("MPLCONFIGDIR", "mpl")):
        env[var] = os.path.join(work, name)
        os.makedirs(env[var])
    env.pop("LOOPLAB_CACHE_DIR", None)
    return env


def _make(target: str, repo: str, env: dict, log: str, limit: float) -> dict:
    """``make TARGET PYTHON=python3.11`` in ``repo``, its output to ``log``: wall seconds, exit
    status, the load when it began and the log's last lines."""
    up, l0 = uptime(), load()
    print(f"  make {target} in a fresh clone (load {up}) ...", flush=True)
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        try:
            rc = subprocess.run(
                ["make", target, "PYTHON=python3.11"],
                cwd=repo,
                env=env,
                stdout=fh,
                stderr=subprocess.STDOUT,
                timeout=limit,
            ).returncode
        except subprocess.TimeoutExpired:
            rc = 124
    wall = time.perf_counter() - t0
    with open(log, errors="replace") as fh:
        tail = fh.read()[-3000:]
    print(f"  make {target}: {wall:.1f} s, exit {rc}", flush=True)
    return {"wall_s": wall, "rc": rc, "load": l0, "uptime": up, "log_tail": tail}


def clean_clone(newcomer: bool, make_test: bool) -> dict:
    """The two slow rows in a ``git clone`` of this repository's HEAD in a temporary folder:
    a newcomer's first ``make run`` (install included) and ``make test`` with an empty cache."""

    def git(*a):
        return subprocess.run(["git", "-C", ROOT, *a], capture_output=True, text=True, check=True).stdout.strip()

    commit = git("rev-parse", "HEAD")
    res: dict = {"source": ROOT, "commit": commit, "uncommitted_changes": bool(git("status", "--porcelain"))}
    work = tempfile.mkdtemp(prefix="looplab-clone-")
    try:
        env = _clean_env(work)
        repo = os.path.join(work, "looplab")
        subprocess.run(["git", "clone", "--quiet", ROOT, repo], check=True, env=env)
        stamp = os.path.join(repo, ".venv", ".installed")
        if newcomer:
            cache = os.path.join(work, "cache-run")
            t0 = time.time()
            row = _make("run", repo, {**env, "LOOPLAB_CACHE_DIR": cache}, os.path.join(work, "run.log"), 1800)
            # the install's share: make touches the stamp when pip is done
            row["install_s"] = os.path.getmtime(stamp) - t0 if os.path.exists(stamp) else None
            row["background_compile_wait_s"] = wait_background(cache)
            res["newcomer"] = row
        if make_test:
            if not os.path.exists(stamp):
                res["install_for_test"] = _make("install", repo, env, os.path.join(work, "install.log"), 1800)
            cache = os.path.join(work, "cache-test")
            row = _make("test", repo, {**env, "LOOPLAB_CACHE_DIR": cache}, os.path.join(work, "test.log"), 3600)
            # pytest's last line: "2807 passed, 3 skipped in 590.12s (0:09:50)"
            lines = [ln for ln in row["log_tail"].splitlines() if " in " in ln and ("passed" in ln or "failed" in ln)]
            row["summary"] = lines[-1].strip("= ") if lines else None
            res["make_test"] = row
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return res


def core(res: dict, quick: bool) -> None:
    """The full benchmark's measurements into ``res`` (``make bench`` without ``--only``)."""
    # compile time, cold, in a fresh process with an empty on-disk cache
    res["compile"] = child("compile")
    print(f"  compile (cold): {res['compile']}", flush=True)

    import numba
    import numpy as np

    import pc_loop
    from looplab.engine.mimo import run_system_metrics
    from looplab.plants.birotor.monte_carlo import GENERAL_LANES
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
    C.update(warm_batches(s, nb, 1 if quick else 5))
    mets = run_metrics(jobs)  # the per-seed metrics, to check the one-lane batch against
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
    numba.set_num_threads(res["machine"]["numba_threads"])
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
    rounds = 1 if quick else 5
    up = uptime()
    pc_times, ratios, iae_pc = paired_rounds(s, rounds)
    C["python_control_nlsys"] = {
        "median_s": statistics.median(x["median_s"] for x in pc_times),
        "min_s": min(x["min_s"] for x in pc_times),
        "cpu_s": statistics.median(x["cpu_s"] for x in pc_times),
        "repeat": rounds,
        "iae": iae_pc,
        "load": load(),
        "peak_mb": None if quick else peak_mb(lambda: pc_loop.run(s, 1)),
    }
    res["single_paired"] = {
        "rounds": rounds,
        "ratios": ratios,
        "median_ratio": statistics.median(ratios),
        "uptime": up,
    }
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
    n_mem = 1000 if quick else 10000
    res["batch_1e4"] = batch_1e4(n_mem)
    b = res["batch_1e4"]
    # the same batch in a process whose numba cache an earlier one filled (warm: no compiler in
    # the process, so its peak is the batch's own)
    with tempfile.TemporaryDirectory() as cache:
        child("mem", "2", "general", cache=cache)
        res["batch_1e4_warm_cache"] = child("mem", str(n_mem), "general", cache=cache)
    res["batch_1e4_warm_cache"]["periods_per_s"] = (
        res["batch_1e4_warm_cache"]["runs"] * n_periods / res["batch_1e4_warm_cache"]["wall_s"]
    )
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

    # cold `looplab reproduce birotor`
    res["reproduce_cold"] = {"wall_s": None, "note": "not run: --quick"} if quick else reproduce_cold()

    verdict = {
        "single_speedup_vs_python_control": res["single_paired"]["median_ratio"],
        # warm, in this process (issue 25's row); the fresh process's 10^4 batch is listed apart
        "batch_periods_per_s": max(
            C["looplab_compiled_batch"]["periods_per_s"], C["looplab_compiled_monte_carlo"]["periods_per_s"]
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
        met = None if v is None else (v >= goal if higher else v <= goal)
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


def _fmt(v: float, unit: str) -> str:
    if unit == "s":
        return f"{v:.3g} s"
    if unit == "min":
        m, sec = divmod(round(v), 60)
        return f"{m} min {sec} s"
    if unit == "x":
        return f"{v:.0f}x"
    if unit == "MB":
        return f"{v:.0f} MB"
    mant, exp = f"{v:.2e}".split("e")
    return f"{mant}e{int(exp)}"


def _measured(key: str, res: dict) -> dict | None:
    """Issue 25's row ``key`` from this run's results: value, load, command, its exit status
    and a note; None where this run did not measure it."""
    C = res.get("contestants", {})
    me = "`python benchmarks/run.py --only " + key + "`"
    if key == "reproduce_cold":
        r = res.get("reproduce_cold") or {}
        if r.get("wall_s") is None:
            return None
        return {
            "value": r["wall_s"],
            "uptime": r.get("uptime"),
            "rc": r.get("rc", 0),
            "command": f"`looplab reproduce birotor --out OUT`, new process, empty `LOOPLAB_CACHE_DIR` ({me})",
        }
    if key in ("newcomer_make_run", "make_test_clean"):
        cc = res.get("clean_clone") or {}
        if "error" in cc:
            return {"value": None, "error": cc["error"]}
        r = cc.get("newcomer" if key == "newcomer_make_run" else "make_test")
        if r is None:
            return None
        at = f"`git clone` of HEAD ({cc['commit'][:7]}{', uncommitted changes left out' if cc['uncommitted_changes'] else ''})"
        if key == "newcomer_make_run":
            inst = r.get("install_s")
            note = (
                None if inst is None else f"install {inst:.0f} s, then `reproduce birotor` {r['wall_s'] - inst:.0f} s"
            )
            cmd = (
                f"{at}, then `make run PYTHON=python3.11`: new venv, empty pip cache, `LOOPLAB_CACHE_DIR` and "
                f"`MPLCONFIGDIR` ({me} or `BENCH_NEWCOMER=1 make bench`)"
            )
        else:
            note = r.get("summary")
            where = "its venv installed beforehand" if "install_for_test" in cc else "after the newcomer's `make run`"
            cmd = (
                f"{at}, {where}, then `make test` (`npm ci` included), a new empty "
                f"`LOOPLAB_CACHE_DIR` ({me} or `BENCH_MAKE_TEST=1 make bench`)"
            )
        return {"value": r["wall_s"], "uptime": r["uptime"], "rc": r["rc"], "command": cmd, "note": note}
    if key in FIRST_ROWS:
        fr = res.get("first_run") or {}
        if "error" in fr:
            return {"value": None, "error": fr["error"]}
        r = (fr.get("commands") or {}).get(FIRST_ROWS[key] + "[auto]")
        if r is None:
            return None
        f = r["first"]
        return {
            "value": f["wall_s"],
            "uptime": f.get("uptime", f"{f['load']:.2f}"),
            "rc": 0,
            "command": f"`{r['command']}`, new process, empty `LOOPLAB_CACHE_DIR` "
            f"(`python benchmarks/startup.py --first-run --backends auto`)",
            "note": f"ran {f['backend']}; the next run {r['second']['wall_s']:.3g} s, {r['second']['backend']}",
        }
    if key == "simulate_warm":
        st = res.get("startup") or {}
        if "error" in st:
            return {"value": None, "error": st["error"]}
        r = (st.get("commands") or {}).get("simulate_ctc")
        if r is None:
            return None
        ran = sorted({b for b in r.get("backends", [])[1:] if b})
        return {
            "value": r["warm_median_s"],
            "uptime": r.get("uptime_warm") or r.get("uptime_before") or f"{r['load_before']:.2f}",
            "rc": 0,
            "note": f"ran {', '.join(ran)}" if ran else None,
            "command": f"`{r['command']}`, median of {len(r['warm_s'])} new processes, cache filled by the first "
            "(`python benchmarks/startup.py --commands simulate_ctc`)",
        }
    if key == "single_speedup":
        sp = res.get("single_paired")
        if not sp:
            return None
        return {
            "value": sp["median_ratio"],
            "uptime": sp.get("uptime"),
            "rc": 0,
            "command": f"flagship, {sp['rounds']} round(s) of one python-control `nlsys` run (`benchmarks/pc_loop.py`) "
            f"and 10 `simulate(backend='numba', record=False)`: median ratio ({me})",
            "note": "rounds " + ", ".join(f"{x:.0f}" for x in sp["ratios"]),
        }
    if key == "batch_periods":
        got = [C[k] for k in ("looplab_compiled_batch", "looplab_compiled_monte_carlo") if k in C]
        if not got:
            return None
        best = max(got, key=lambda c: c["periods_per_s"])
        return {
            "value": best["periods_per_s"],
            "uptime": best.get("uptime", f"{best['load']:.2f}"),
            "rc": 0,
            "command": f"flagship, {best['runs']} seeds, {best['threads']} threads, {best['lanes']} lanes, median of "
            f"{best['repeat']}, warm: the better of `run_system_metrics` and the sweep's `monte_carlo` ({me})",
            "note": ", ".join(
                f"{name} {_fmt(C[k]['periods_per_s'], 'rate')}"
                for k, name in (
                    ("looplab_compiled_batch", "run_system_metrics"),
                    ("looplab_compiled_monte_carlo", "monte_carlo"),
                )
                if k in C
            ),
        }
    if key == "batch_1e4_rss":
        b = res.get("batch_1e4")
        if not b:
            return None
        return {
            "value": b["max_rss_mb"],
            "uptime": b.get("uptime", f"{b['load']:.2f}"),
            "rc": 0,
            "command": f"peak RSS (VmHWM) of a new process running the sweep's `monte_carlo` over {b['runs']} seeds, "
            f"empty `LOOPLAB_CACHE_DIR` ({me})",
            "note": None if b["runs"] == 10000 else f"{b['runs']} runs only: --quick",
        }
    raise KeyError(key)


def issue_rows(res: dict, skipped: dict) -> list[dict]:
    """Issue 25's table from this run: one dict per row of :data:`ISSUE25`. A row this run
    did not measure says why (``skipped``), never an older figure."""
    rows = []
    for key, (figure, before, goal, goal_s, higher, unit) in ISSUE25.items():
        row = {"row": key, "figure": figure, "before": before, "goal": goal, "goal_shown": goal_s}
        m = _measured(key, res)
        if m is None or m.get("value") is None:
            why = (m or {}).get("error") or skipped.get(key, "not run")
            row.update(value=None, now=why if why.startswith(("not run", "failed")) else f"failed: {why}")
            env = {"newcomer_make_run": "BENCH_NEWCOMER=1", "make_test_clean": "BENCH_MAKE_TEST=1"}.get(key)
            how = f"`{env} make bench` or " if env else ""
            row.update(verdict="-", uptime="-", command=f"{how}`python benchmarks/run.py --only {key}`")
        else:
            v = m["value"]
            now = _fmt(v, unit) + (f" ({m['note']})" if m.get("note") else "")
            if m["rc"]:
                verdict = f"failed (exit {m['rc']})"
            else:
                verdict = "met" if (v >= goal if higher else v <= goal) else "missed"
            row.update(value=v, now=now, verdict=verdict, uptime=m["uptime"] or "-", command=m["command"], rc=m["rc"])
        rows.append(row)
    return rows


def issue_table(rows: list[dict]) -> list[str]:
    lines = [
        "| figure | before (the issue's) | now | goal | verdict | load when measured (`uptime`) | command |",
        "|---|---:|---:|---:|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['figure']} | {r['before']} | {r['now']} | {r['goal_shown']} | {r['verdict']} | {r['uptime']} "
            f"| {r['command']} |"
        )
    return lines


def partial(res: dict, only: list[str], quick: bool) -> None:
    """The in-process and fresh-process rows of ``only`` alone (``--only``)."""
    if {"single_speedup", "batch_periods"} & set(only):
        from looplab.plants.birotor.setup import simulate

        s = flagship()
        simulate(s, seed=0, backend="numba")  # compile or load this process's twins
        if "single_speedup" in only:
            rounds, up = (1 if quick else 5), uptime()
            _, ratios, _ = paired_rounds(s, rounds)
            res["single_paired"] = {
                "rounds": rounds,
                "ratios": ratios,
                "median_ratio": statistics.median(ratios),
                "uptime": up,
            }
        if "batch_periods" in only:
            res["contestants"].update(warm_batches(s, 100 if quick else 2000, 1 if quick else 5))
    if "batch_1e4_rss" in only:
        res["batch_1e4"] = batch_1e4(1000 if quick else 10000)
    if "reproduce_cold" in only:
        res["reproduce_cold"] = reproduce_cold()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small counts (checks the script, not the machine)")
    ap.add_argument("--out", default=None, help="default benchmarks/results/bench.json (with --only: none)")
    ap.add_argument(
        "--no-extras", action="store_true", help="skip startup.py, general_engine.py and the bench_*.py scripts"
    )
    ap.add_argument("--only", default=None, help="comma-separated rows of issue 25's table: " + ", ".join(ISSUE25))
    ap.add_argument(
        "--newcomer", action="store_true", help="a newcomer's first make run in a fresh clone (BENCH_NEWCOMER=1)"
    )
    ap.add_argument(
        "--make-test", action="store_true", help="make test in a fresh clone, empty cache (BENCH_MAKE_TEST=1)"
    )
    ap.add_argument("--child", nargs="+", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        mode = args.child[0]
        res = mem_batch(int(args.child[1]), *args.child[2:]) if mode == "mem" else cold_compile()
        print(json.dumps(res))
        return 0

    only = None
    if args.only is not None:
        only = [k for k in args.only.split(",") if k]
        if not only or set(only) - set(ISSUE25):
            print(f"--only {args.only!r}: a comma-separated list of {', '.join(ISSUE25)}", file=sys.stderr)
            return 2
    quick = args.quick
    full = only is None
    newcomer = args.newcomer or os.environ.get("BENCH_NEWCOMER") == "1"
    make_test = args.make_test or os.environ.get("BENCH_MAKE_TEST") == "1"
    if not full:
        newcomer, make_test = "newcomer_make_run" in only, "make_test_clean" in only
    out = args.out or (os.path.join(RESULTS, "bench.json") if full else None)
    info = machine()
    print(
        f"looplab benchmark, {info['date_utc']}, {info['cpu']}, {info['cores']} cores, "
        f"numba {info['numba']}, control {info['control']}",
        flush=True,
    )
    res = {
        "machine": info,
        "options": {"quick": quick, "only": only, "no_extras": args.no_extras, "newcomer": newcomer},
        "scenario": {},
        "contestants": {},
        "study": {},
        "targets": TARGETS,
    }
    res["options"]["make_test"] = make_test
    skipped = {}
    if full:
        core(res, quick)
        if quick:
            skipped["reproduce_cold"] = "not run: --quick"
    else:
        skipped.update({k: "not run: --only" for k in ISSUE25 if k not in only})
        partial(res, only, quick)

    # the start-up rows: benchmarks/startup.py in its own processes
    first = [FIRST_ROWS[k] for k in FIRST_ROWS if full or k in only]
    warm = full or "simulate_warm" in only
    if full and (quick or args.no_extras):
        why = "not run: --quick" if quick else "not run: --no-extras"
        skipped.update({k: why for k in (*FIRST_ROWS, "simulate_warm")})
    else:
        with tempfile.TemporaryDirectory() as tmp:
            if warm:
                path = os.path.join(RESULTS, "startup.json") if full else os.path.join(tmp, "startup.json")
                res["startup"] = startup_rows(False, None if full else "simulate_ctc", path)
            if first:
                path = os.path.join(RESULTS, "first_run.json") if full else os.path.join(tmp, "first_run.json")
                res["first_run"] = startup_rows(True, None if full else ",".join(first), path)

    if newcomer or make_test:
        try:
            res["clean_clone"] = clean_clone(newcomer, make_test)
        except (OSError, subprocess.CalledProcessError) as exc:  # the other rows still get written
            res["clean_clone"] = {"error": f"{type(exc).__name__}: {exc}"}
    if not newcomer:
        skipped.setdefault("newcomer_make_run", "not run: BENCH_NEWCOMER=1")
    if not make_test:
        skipped.setdefault("make_test_clean", "not run: BENCH_MAKE_TEST=1")
    res["issue25"] = issue_rows(res, skipped)

    if out:
        os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
        with open(out, "w") as fh:
            json.dump(res, fh, indent=2)
        md = os.path.splitext(out)[0] + ".md"
        with open(md, "w") as fh:
            fh.write(markdown(res))
        print(f"\n  written {out} and {md}")
    failed = []
    if full and not quick and not args.no_extras:
        # the flagship's single run and batch on the general engine; Wood-Berry's batch (general_engine.json)
        # and each chapter's own benchmark (``benchmarks/bench_<name>.py``, writing results/<name>.json)
        extras = [
            "general_engine.py",
            *sorted(n for n in os.listdir(HERE) if n.startswith("bench_") and n.endswith(".py")),
        ]
        for name in extras:
            if subprocess.run([sys.executable, os.path.join(HERE, name)]).returncode != 0:
                failed.append(name)
    print()
    print(f"Issue 25, measured {info['date_utc']} on {info['cpu']}, {info['cores']} cores:")
    print("\n".join(issue_table(res["issue25"])))
    if failed:
        print(f"\n  failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def markdown(res) -> str:
    """Issue 25's table, then the tables of docs/performance.md, from one benchmark run."""
    m = res["machine"]
    C = res["contestants"]
    o = res.get("options") or {}
    flags = [f for f, on in (("--quick", o.get("quick")), ("--no-extras", o.get("no_extras"))) if on]
    if o.get("only"):
        flags.insert(0, "--only " + ",".join(o["only"]))
    how = f"`python benchmarks/run.py {' '.join(flags)}`" if flags else "`make bench`"
    head = [
        f"Measured {m['date_utc']} on {m['cpu']}, {m['cores']} cores, Python {m['python']}, numpy {m['numpy']}, "
        f"numba {m['numba']}, python-control {m['control']} ({how}).",
        "",
        "## Issue 25: a first run in seconds",
        "",
        *issue_table(res["issue25"]),
        "",
        "Cold figures: new processes with an empty `LOOPLAB_CACHE_DIR`; the single run's ratio: paired rounds. "
        "Load: the 1-, 5- and 15-minute load averages when the row's measurement began, as `uptime` prints them "
        "(2 cores: a load above 2 is a queue). A row not measured in this run says so.",
        "",
    ]
    if "looplab_compiled_single" not in C:
        return "\n".join(head) + "\n"
    lines = [
        *head,
        "## The full benchmark",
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
    lines += [
        "",
        "Other goals (earlier issues'; issue 25's single run, batch, cold reproduce and 10^4-run peak are in its "
        "table above):",
        "",
        "| target | measured | goal | verdict |",
        "|---|---:|---:|---|",
    ]
    for k, v in res["verdict"].items():
        if k in IN_ISSUE25:
            continue
        meas = "-" if v["measured"] is None else f"{v['measured']:.3g}"
        verdict = "n/a" if v["met"] is None else ("met" if v["met"] else "missed")
        lines.append(f"| {k} | {meas} | {v['target']:.3g} | {verdict} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
