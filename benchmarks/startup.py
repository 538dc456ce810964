"""Start-up time of the command line: wall-clock seconds of CLI commands in new processes.

Each command runs first with an empty numba cache (``LOOPLAB_CACHE_DIR`` a fresh folder:
"cold", what the first call ever on a machine pays, compilation included), then again in
new processes with that cache filled ("warm": the median of ``--repeat`` calls). The
compiled loop and batch are loaded from numba's on-disk cache then (``looplab.core.kernel.bound``).
A single run's cold call runs interpreted where its loop is not cached (``--backend auto``, the
default) and leaves the compile to a background process: the warm calls wait for it to end.

Targets (issue 10, on the project's 2-core machine, warm): ``birotor simulate --controller
ctc --json`` <= 1.0 s, ``birotor sweep --lambdas 1.75,...,3 --seeds 1000 --json`` <= 3 s.

Usage: ``python benchmarks/startup.py [--repeat 3] [--out benchmarks/results/startup.json]``
(``make bench`` runs it after ``benchmarks/run.py``).

``--first-run`` measures a user's first single runs instead (issue 25; goals 2.5 s, 3 s for a
plant of one's own): each of :data:`FIRST_RUN` in a new process from an empty cache, per
``--backends`` (``numba``: the old default, compiling first; ``auto``: the default now, no
``--backend`` given). Per command and backend: the first run (wall and CPU seconds of the
process, the backend it ran, the load), with ``auto`` a run at once after it (the background
compile still going), the wait until that compile has filled the cache, and the second run.
``--first-run`` writes ``benchmarks/results/first_run.json`` (``--out``)::

    python benchmarks/startup.py --first-run [--backends numba,auto]

``--commands a,b`` runs only those of :data:`COMMANDS` (or, with ``--first-run``, of
:data:`FIRST_RUN`): ``benchmarks/run.py --only`` measures one row of issue 25's table so.
Every row records the machine's load when its measurement began: the 1-, 5- and 15-minute
load averages, as ``uptime`` prints them (``uptime``; ``load``, the first of them).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
EXE = os.path.join(os.path.dirname(sys.executable), "looplab")

COMMANDS = {
    "help": (["--help"], None),
    "simulate_ctc": (["birotor", "simulate", "--controller", "ctc", "--json"], 1.0),
    "sweep_6x1000": (["birotor", "sweep", "--lambdas", "1.75,2,2.25,2.5,2.75,3", "--seeds", "1000", "--json"], 3.0),
    # the general engine, a MIMO plant with four dead times
    "simulate_wood_berry": (["simulate", "wood-berry", "--controller", "pi", "--json"], None),
    "sweep_wood_berry_2x500": (
        [
            "sweep",
            "wood-berry",
            "--vary",
            "kp=0.375,-0.075;0.3,-0.06",
            "--seeds",
            "500",
            "--set",
            "sigma=0.01",
            "--json",
        ],
        None,
    ),
}


#: a user's first single runs (issue 25): the flagship, a MIMO plant with four dead times, and
#: a plant of one's own written as a function (:data:`DC_MOTOR`, a plugin file); goal in s
FIRST_RUN = {
    "birotor_simulate_ctc": (["birotor", "simulate", "--controller", "ctc", "--json"], 2.5),
    "simulate_wood_berry_pi": (["simulate", "wood-berry", "--controller", "pi", "--json"], 2.5),
    "simulate_dc_motor_pi": (["simulate", "dc-motor", "--plugin", "{plugin}", "--controller", "pi", "--json"], 3.0),
}

#: the user's plant of FIRST_RUN: the DC motor of the Control Tutorials for MATLAB and Simulink
#: ("DC Motor Speed") as a plain function, registered from a file with --plugin
DC_MOTOR = '''"""A user's own plant: the DC motor of the Control Tutorials for MATLAB and Simulink
("DC Motor Speed": J = 0.01 kg m^2, b = 0.1 N m s, K = 0.01 V s/rad, R = 1 ohm, L = 0.5 H),
a plain function (from_function) with a 20 ms dead time on the voltage."""

from dataclasses import dataclass

from looplab.plants.function import from_function
from looplab.registry import PlantModel, Scenario, register_plant


def motor(x, u, J=0.01, b=0.1, K=0.01, R=1.0, L=0.5):
    """Speed omega (rad/s) and current i (A) of a DC motor driven by the voltage V (V)."""
    return ((K * x[1] - b * x[0]) / J, (u[0] - R * x[1] - K * x[0]) / L)


@dataclass(frozen=True)
class MotorParams:
    J: float = 0.01
    b: float = 0.1
    K: float = 0.01
    R: float = 1.0
    L: float = 0.5


@register_plant
class DCMotor(PlantModel):
    name = "dc-motor"
    summary = "DC motor speed (Control Tutorials values), a from_function plant"
    Params = MotorParams

    def system(self, p):
        return from_function(
            motor, states=("omega", "i"), inputs=("V",), outputs=("omega",), u_min=(-24.0,), u_max=(24.0,),
            input_delay=0.02, J=p.J, b=p.b, K=p.K, R=p.R, L=p.L,
            units={"omega": "rad/s", "i": "A", "V": "V", "time": "s"},
        )

    def scenario(self):
        return Scenario(Ts=0.01, duration=5.0, reference={"omega": 1.0}, substeps=4)

    def controller_defaults(self, controller):
        return {"kp": (100.0,), "ki": (200.0,)}
'''


def load() -> float:
    return os.getloadavg()[0]


def uptime() -> str:
    """The 1-, 5- and 15-minute load averages, as ``uptime`` prints them (the same
    ``/proc/loadavg``)."""
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


def pick(table: dict, names: str | None, option: str) -> dict:
    """The entries of ``table`` named in the comma-separated ``names`` (all without)."""
    if not names:
        return table
    want = [n for n in names.split(",") if n]
    bad = [n for n in want if n not in table]
    if bad or not want:
        print(f"{option} {names!r}: a comma-separated list of {', '.join(table)}", file=sys.stderr)
        raise SystemExit(2)
    return {n: table[n] for n in want}


def timed(args, cache: str, cwd: str | None = None) -> dict:
    """One CLI call in a new process: wall and CPU seconds (its own, not a background
    compile it leaves: that one is not its child any more), the payload's backend."""
    import resource

    env = {**os.environ, "LOOPLAB_CACHE_DIR": cache, "LOOPLAB_BACKGROUND_COMPILE": "1"}
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    l0, up = load(), uptime()
    t0 = time.perf_counter()
    p = subprocess.run([EXE, *args], capture_output=True, text=True, env=env, cwd=cwd)
    t = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0:
        raise SystemExit(f"looplab {' '.join(args)} failed (rc {p.returncode}):\n{p.stderr[-2000:]}")
    out = json.loads(p.stdout)
    return {
        "wall_s": round(t, 3),
        "cpu_s": round((r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime), 3),
        "backend": out.get("backend"),
        "load": round(l0, 2),
        "uptime": up,
    }


def background_compiles(cache: str) -> list:
    """The lock files of background compiles still running in ``cache`` (looplab.engine.auto)."""
    from looplab.engine.auto import LOCK

    return [os.path.join(r, LOCK) for r, _, names in os.walk(cache) if LOCK in names]


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            return next((ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")), "")
    except OSError:
        return platform.processor()


def first_run(backends, out_path: str, commands: dict | None = None) -> int:
    res = {
        "when": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "cpu_model": _cpu_model(),
        "uptime": subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip(),
        "commands": {},
    }
    with tempfile.TemporaryDirectory() as work:
        plugin = os.path.join(work, "dc_motor.py")
        with open(plugin, "w") as fh:
            fh.write(DC_MOTOR)
        for name, (cmd, goal) in (commands or FIRST_RUN).items():
            cmd = [a.format(plugin=plugin) for a in cmd]
            for backend in backends:
                args = cmd + (["--backend", backend] if backend != "auto" else [])
                with tempfile.TemporaryDirectory() as cache:  # empty: the first run ever
                    # the plugin's temporary path shown as the file's name (it lies in the cwd)
                    row = {"command": "looplab " + " ".join(args).replace(plugin, "dc_motor.py"), "goal_s": goal}
                    row["first"] = timed(args, cache, work)
                    if backend == "auto":
                        row["at_once"] = timed(args, cache, work)  # the background compile still going
                    t0 = time.perf_counter()
                    while background_compiles(cache) and time.perf_counter() - t0 < 900:
                        time.sleep(0.2)
                    row["background_compile_wait_s"] = round(time.perf_counter() - t0, 1)
                    row["second"] = timed(args, cache, work)
                    row["met"] = row["first"]["wall_s"] <= goal
                res["commands"][f"{name}[{backend}]"] = row
                f, s2 = row["first"], row["second"]
                print(
                    f"  {row['command']}: first {f['wall_s']:.2f} s wall, {f['cpu_s']:.2f} s CPU ({f['backend']}, "
                    f"load {f['load']}); second {s2['wall_s']:.2f} s wall, {s2['cpu_s']:.2f} s CPU ({s2['backend']})"
                    + (
                        f"; waited {row['background_compile_wait_s']} s for the background compile"
                        if backend == "auto"
                        else ""
                    ),
                    flush=True,
                )
    os.makedirs(os.path.dirname(out_path), exist_ok=True)
    with open(out_path, "w") as fh:
        json.dump(res, fh, indent=2)
    print(f"wrote {out_path}")
    return 0


#: the backend each call of :func:`wall` ran (its JSON's ``backend``; None without one)
BACKENDS: list = []


def wall(args, cache: str) -> float:
    t0 = time.perf_counter()
    p = subprocess.run([EXE, *args], capture_output=True, text=True, env={**os.environ, "LOOPLAB_CACHE_DIR": cache})
    t = time.perf_counter() - t0
    if p.returncode != 0 or "NumbaWarning" in p.stderr:
        raise SystemExit(f"looplab {' '.join(args)} failed (rc {p.returncode}):\n{p.stderr[-2000:]}")
    try:
        out = json.loads(p.stdout) if "--json" in args else None
    except ValueError:
        out = None
    BACKENDS.append(out.get("backend") if isinstance(out, dict) else None)
    return t


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="warm calls per command (the median is reported)")
    ap.add_argument("--out", default=None, help="default results/startup.json (--first-run: results/first_run.json)")
    ap.add_argument("--first-run", action="store_true", help="a user's first single runs (FIRST_RUN), not the above")
    ap.add_argument("--backends", default="numba,auto", help="with --first-run: numba (the old default), auto")
    ap.add_argument("--commands", default=None, help="comma-separated names of COMMANDS (FIRST_RUN): only those")
    args = ap.parse_args(argv)
    if args.first_run:
        backends = [b for b in args.backends.split(",") if b]
        if not backends or set(backends) - {"numba", "auto", "python"}:
            print(f"--backends {args.backends!r}: a comma-separated list of numba, auto, python", file=sys.stderr)
            return 2
        chosen = pick(FIRST_RUN, args.commands, "--commands")
        return first_run(backends, args.out or os.path.join(HERE, "results", "first_run.json"), chosen)
    chosen = pick(COMMANDS, args.commands, "--commands")
    args.out = args.out or os.path.join(HERE, "results", "startup.json")
    res = {
        "when": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "commands": {},
    }
    for name, (cmd, target) in chosen.items():
        with tempfile.TemporaryDirectory() as cache:  # each command cold on its own
            l0, up = load(), uptime()
            BACKENDS.clear()
            cold = wall(cmd, cache)
            while background_compiles(cache):  # a single run's first call ran interpreted (auto)
                time.sleep(0.2)
            up_warm = uptime()
            warm = [wall(cmd, cache) for _ in range(args.repeat)]
            row = {
                "command": "looplab " + " ".join(cmd),
                "cold_s": round(cold, 3),
                "warm_median_s": round(statistics.median(warm), 3),
                "warm_s": [round(w, 3) for w in warm],
                "backends": list(BACKENDS),  # the cold call's, then the warm calls'
                "target_warm_s": target,
                "load_before": round(l0, 2),
                "uptime_before": up,
                "uptime_warm": up_warm,
                "load_after": round(load(), 2),
            }
            if target is not None:
                row["met"] = row["warm_median_s"] <= target
            res["commands"][name] = row
            print(
                f"  {row['command']}: cold {cold:.2f} s, warm {row['warm_median_s']:.2f} s "
                f"(target {target}), load {l0:.2f}",
                flush=True,
            )
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(res, fh, indent=2)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
