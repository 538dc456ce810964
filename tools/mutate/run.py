#!/usr/bin/env python3
"""``make mutate``: a mutation score of the kernel modules, written to docs/testing.md.

For each module of tools/mutate/config.toml (or the ``--module`` given) it makes cosmic-ray's
mutants of the module (the operators of tools/mutate/operators.py), runs the few test files
that exercise it (the config's mapping) against each, and counts the mutants that some test
kills. The results go to tools/mutate/results.json (one entry per module, the newest run
wins) and, rendered, to the "Mutation score" section of docs/testing.md, with the survivors;
a survivor explained as equivalent in tools/mutate/equivalent.toml says so there.

Why cosmic-ray, not mutmut: mutmut 3 skips every decorated function (other than staticmethod
and classmethod), so it never mutates a ``@kernel`` (on controllers/pid.py mutmut 3.10 makes 293
mutants, none in ``pid_update`` or ``pid_step``); and where it does mutate it rewrites functions
into trampolines that dispatch to mutated copies, while looplab reads its kernels back from their
source (``kernel.bound`` recompiles a kernel from its file, the board exporter prints it).
cosmic-ray writes one mutant at a time into the file, which is what a bug is.

Speed, on a busy 2-core machine:
  * the tests run the kernels interpreted: ``NUMBA_DISABLE_JIT=1`` makes ``numba.njit`` return
    the Python function, so looplab's compiled twins (``kernel.compiled``/``kernel.bound``) are
    the interpreted kernels; no mutant pays a numba compile (10-40 s each);
  * the mutants are tried in a private copy of the tree (``--work``, default
    /tmp/looplab-mutate/tree), never in src/ (other work goes on in the tree meanwhile);
  * one process imports numpy, scipy, python-control, numba, pytest, ... once and forks a child
    per mutant, which imports looplab (the mutated copy) and runs ``pytest -x -q`` over the
    module's tests; the child is killed at the per-mutant timeout (a timeout counts as killed);
  * ``--max-mutants N`` tries a random sample of N mutants per module (``--seed``, stated in the
    output and in docs/testing.md).

    python tools/mutate/run.py                                  # every module of the config
    python tools/mutate/run.py --module src/looplab/controllers/pid.py --max-mutants 60
    python tools/mutate/run.py --count                          # mutants per module, no run
"""

from __future__ import annotations

import os

# before numpy/numba are imported here (and inherited by every test child): interpreted kernels,
# no numba cache, one thread per library (the machine is shared), no windows
_ENV = {
    "NUMBA_DISABLE_JIT": "1",
    "LOOPLAB_NUMBA_CACHE": "0",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
    "MPLBACKEND": "Agg",
    "PYTHONDONTWRITEBYTECODE": "1",
}
os.environ.update(_ENV)

import argparse  # noqa: E402
import contextlib  # noqa: E402
import datetime  # noqa: E402
import difflib  # noqa: E402
import fcntl  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
import random  # noqa: E402
import shutil  # noqa: E402
import signal  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402
import uuid  # noqa: E402
from pathlib import Path  # noqa: E402

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))

import operators as ops  # noqa: E402

CONFIG = HERE / "config.toml"
EQUIVALENT = HERE / "equivalent.toml"
RESULTS = HERE / "results.json"
DOC = ROOT / "docs" / "testing.md"
BEGIN = "<!-- mutate:begin (written by tools/mutate/run.py; edit tools/mutate/equivalent.toml, not this) -->"
END = "<!-- mutate:end -->"
COPIED = ["src", "tests", "pyproject.toml", "docs", "examples", "benchmarks"]


def die(msg: str) -> None:
    print(f"mutate: {msg}", file=sys.stderr)
    raise SystemExit(2)


# -- configuration -------------------------------------------------------------------------------


def load_config() -> dict:
    with open(CONFIG, "rb") as f:
        cfg = tomllib.load(f)
    for name, spec in cfg["modules"].items():
        if not spec.get("tests"):
            die(f"{CONFIG.name}: module {name} names no tests")
    return cfg


def _equivalent_files() -> list[Path]:
    """equivalent.toml and every tools/mutate/equivalent/*.toml (one file per group of modules, so
    that two people explaining survivors of different modules never edit the same file)."""
    files = [EQUIVALENT] if EQUIVALENT.exists() else []
    return files + sorted((HERE / "equivalent").glob("*.toml"))


def load_equivalent() -> list[dict]:
    out: list[dict] = []
    for path in _equivalent_files():
        with open(path, "rb") as f:
            out += tomllib.load(f).get("equivalent", [])
    return out


def load_notes() -> dict:
    """``[notes]`` of the equivalent files: per module, what its open survivors have in common."""
    out: dict = {}
    for path in _equivalent_files():
        with open(path, "rb") as f:
            out.update(tomllib.load(f).get("notes", {}))
    return out


# -- the private tree ----------------------------------------------------------------------------


def make_tree(work: Path) -> Path:
    """A fresh copy of what the tests need, at ``work``; returns it."""
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", ".hypothesis", "results", "*.egg-info")
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, work / name, ignore=ignore)
        elif src.exists():
            shutil.copy2(src, work / name)
    return work


# -- running the tests -----------------------------------------------------------------------------

PRELOAD = [
    "numpy",
    "scipy",
    "scipy.linalg",
    "scipy.signal",
    "scipy.integrate",
    "scipy.optimize",
    "scipy.interpolate",
    "scipy.stats",
    "control",
    "numba",
    "pandas",
    "matplotlib",
    "matplotlib.pyplot",
    "cvxpy",
    "skfuzzy",
    "networkx",
    "pytest",
    "hypothesis",
    "_pytest.pytester",
]


def preload() -> None:
    """Import the heavy third-party modules once, in the parent of every test child."""
    import importlib

    for name in PRELOAD:
        with contextlib.suppress(Exception):  # a missing optional one just is not preloaded
            importlib.import_module(name)
    bad = [m for m in sys.modules if m == "looplab" or m.startswith("looplab.")]
    if bad:
        die(f"looplab was imported by the preload ({bad[0]}): the children would not see the mutants")


def _child(tree: Path, args: list[str], log: Path) -> None:
    """In the forked child: run pytest over the private tree, exit with its status."""
    rc = 3
    try:
        os.setpgid(0, 0)
        fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        os.chdir(tree)
        sys.dont_write_bytecode = True
        src = str(tree / "src")
        sys.path.insert(0, src)
        os.environ["PYTHONPATH"] = src + os.pathsep + os.environ.get("PYTHONPATH", "")
        import looplab

        if not str(Path(looplab.__file__).resolve()).startswith(str(tree.resolve())):
            raise RuntimeError(f"looplab imported from {looplab.__file__}, not the private tree")
        try:  # reproducible property tests, none failed by a slow machine
            from hypothesis import settings

            settings.register_profile("looplab-mutate", derandomize=True, database=None, deadline=None)
            settings.load_profile("looplab-mutate")
        except ImportError:
            pass
        import pytest

        rc = int(pytest.main(args))
    except BaseException:  # noqa: BLE001
        import traceback

        traceback.print_exc()
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(rc)


def run_tests(tree: Path, args: list[str], timeout: float, log: Path, fork: bool) -> tuple[str, int, float]:
    """Run pytest ``args`` in ``tree``: ``(outcome, exit status, seconds)``; outcome is
    ``passed``, ``failed`` or ``timeout``."""
    t0 = time.monotonic()
    if fork:
        pid = os.fork()
        if pid == 0:
            _child(tree, args, log)
        deadline = t0 + timeout
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                rc = os.waitstatus_to_exitcode(status)
                break
            if time.monotonic() > deadline:
                try:
                    os.killpg(pid, signal.SIGKILL)
                except OSError:
                    os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                return "timeout", -9, time.monotonic() - t0
            time.sleep(0.02)
    else:
        env = dict(os.environ, PYTHONPATH=str(tree / "src"))
        with open(log, "w") as out:
            proc = subprocess.Popen(
                [sys.executable, "-m", "pytest", *args],
                cwd=tree,
                env=env,
                stdout=out,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
            try:
                rc = proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                return "timeout", -9, time.monotonic() - t0
    return ("passed" if rc == 0 else "failed"), rc, time.monotonic() - t0


def pytest_args(cfg: dict, spec: dict, tests: list[str]) -> list[str]:
    args = [*cfg["settings"]["pytest_args"], *spec.get("pytest_args", [])]
    for nodeid in [*cfg["settings"].get("deselect", []), *spec.get("deselect", [])]:
        args += ["--deselect", nodeid]
    return [*args, *tests]


# -- mutants -----------------------------------------------------------------------------------


def annotation_spans(nodes) -> list[tuple]:
    """``(start, end)`` of every type annotation (parameters, returns, ``x: T = v``): a mutant
    there (``dict | None`` -> ``dict & None``) changes no behaviour under ``from __future__ import
    annotations`` and breaks the import without it; neither says anything of the tests."""
    spans = []
    for n in nodes:
        ann = None
        if n.type in ("param", "funcdef"):
            ann = getattr(n, "annotation", None)
        elif n.type == "annassign":
            ann = n.children[1]
        if ann is not None:
            spans.append((ann.start_pos, ann.end_pos))
    return spans


def mutants(path: Path) -> list[dict]:
    """Every mutant of the module at ``path`` under the selected operators, in file order
    (none inside a type annotation)."""
    from cosmic_ray.ast import ast_nodes, get_ast_from_path

    tree = get_ast_from_path(path)
    nodes = list(ast_nodes(tree))
    skip = annotation_spans(nodes)
    out = []
    for name in ops.operator_names():
        op = ops.get_operator(name)()
        positions = [(s, e) for node in nodes for s, e in op.mutation_positions(node)]
        for occurrence, (start, end) in enumerate(positions):
            if any(a <= start and end <= b for a, b in skip):
                continue
            out.append({"operator": name, "occurrence": occurrence, "start": list(start), "end": list(end)})
    out.sort(key=lambda m: (m["start"], m["end"], m["operator"], m["occurrence"]))
    return out


def apply(path: Path, m: dict):
    """Context manager: the file at ``path`` mutated by ``m``; yields (original, mutated text or None)."""
    from cosmic_ray.mutating import use_mutation

    return use_mutation(path, ops.get_operator(m["operator"])(), m["occurrence"])


def changed_lines(original: str, mutated: str) -> tuple[int, str, str]:
    """``(line number, original line, mutated line)`` of a one-spot mutant."""
    a, b = original.splitlines(), mutated.splitlines()
    for tag, i1, i2, j1, j2 in difflib.SequenceMatcher(a=a, b=b, autojunk=False).get_opcodes():
        if tag != "equal":
            return i1 + 1, "\n".join(a[i1:i2]).strip(), "\n".join(b[j1:j2]).strip()
    return 0, "", ""


def import_broken(rc: int, log: Path) -> bool:
    """Whether a failed run is a kill: pytest's 1 (tests failed) or 2 (interrupted: an error
    while collecting, i.e. importing, the tests), or 4 with a module that did not import
    ("found no collectors" for a ``file::test`` argument whose file failed to import). A 3
    (internal error), 5 (no tests) or any other 4 is incompetent: the run says nothing."""
    if rc in (1, 2):
        return True
    if rc == 4:
        text = log.read_text(errors="replace")
        return "found no collectors" in text and ("ERROR tests/" in text or "Error" in text)
    return False


def same_program(original: str, mutated: str) -> bool:
    """Whether the mutant compiles to the module itself (same syntax tree, constants by value)."""
    import ast

    try:
        tree = ast.parse(mutated)
    except SyntaxError:
        # an operator applied where Python has no such expression (`{**d}` -> `{+d}`): no program,
        # so no mutant either (not counted, like the same program)
        return True
    return ast.dump(ast.parse(original)) == ast.dump(tree)


def key_of(module: str, s: dict) -> tuple:
    """How equivalent.toml names a survivor: module, operator, the original and the mutated line's
    text, the column (line numbers move when the file is edited above)."""
    return (module, s["operator"], s["original"], s["mutated"], s["col"])


def record_cosmic_ray(db_path: Path, module_path: Path, done: list[tuple[dict, str, str]]) -> None:
    """The run as a cosmic-ray session (``cr-report <db>`` reads it)."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import MutationSpec, TestOutcome, WorkerOutcome, WorkItem, WorkResult

    if db_path.exists():
        db_path.unlink()
    with use_db(str(db_path), WorkDB.Mode.create) as db:
        for m, outcome, diff in done:
            job = uuid.uuid4().hex
            spec = MutationSpec(
                module_path=str(module_path),
                operator_name=m["operator"],
                operator_args={},
                occurrence=m["occurrence"],
                start_pos=tuple(m["start"]),
                end_pos=tuple(m["end"]),
            )
            db.add_work_item(WorkItem.single(job_id=job, mutation=spec))
            if outcome == "no-mutation":
                db.set_result(job, WorkResult(worker_outcome=WorkerOutcome.NO_TEST))
                continue
            test = {"survived": TestOutcome.SURVIVED, "incompetent": TestOutcome.INCOMPETENT}.get(
                outcome, TestOutcome.KILLED
            )
            db.set_result(
                job, WorkResult(worker_outcome=WorkerOutcome.NORMAL, test_outcome=test, output=outcome, diff=diff)
            )


# -- one module --------------------------------------------------------------------------------


def run_module(
    cfg: dict,
    module: str,
    tree: Path,
    work: Path,
    cap: int,
    seed: int,
    fork: bool,
    baseline_only: bool = False,
    stored: dict | None = None,
) -> dict | None:
    """Mutate ``module`` and run its tests against each mutant. With ``stored`` (the stored
    run of the same file, ``--survivors``) only that run's survivors are tried again, with the
    tests as they are now; its killed mutants stay killed (a test added cannot revive one, and
    the file is checked to be the one that run mutated)."""
    spec = cfg["modules"][module]
    st = cfg["settings"]
    path = tree / module
    if not path.exists():
        die(f"{module}: no such file")
    tests = [t for t in spec["tests"] if (tree / t.split("::")[0]).exists()]
    missing = [t for t in spec["tests"] if t not in tests]
    slug = module.replace("/", "_").removesuffix(".py")
    logs = work / slug
    logs.mkdir(parents=True, exist_ok=True)
    args = pytest_args(cfg, spec, tests)
    print(f"\n== {module}", flush=True)
    print(f"   tests: {' '.join(tests)}" + (f"  (not there yet: {' '.join(missing)})" if missing else ""))
    if not tests:
        print("   no test file of the mapping exists: skipped")
        return None

    outcome, rc, base_s = run_tests(tree, args, st["baseline_timeout_s"], logs / "baseline.txt", fork)
    if outcome != "passed":
        tail = (logs / "baseline.txt").read_text(errors="replace")[-3000:]
        print(f"   baseline does not pass (exit {rc}, {outcome}); not mutated. Output tail:\n{tail}")
        return {"module": module, "error": f"baseline {outcome} (exit {rc})", "tests": tests}
    timeout = max(st["timeout_min_s"], st["timeout_factor"] * base_s)
    if baseline_only:
        print(f"   baseline passes in {base_s:.1f} s", flush=True)
        return None

    original = path.read_text(encoding="utf-8")
    every = mutants(path)
    chosen = every
    wanted: set[tuple] = set()
    if stored is not None:
        if stored.get("file_sha256") != hashlib.sha256(original.encode()).hexdigest()[:16]:
            die(
                f"{module}: --survivors: the file changed since its stored run ({stored.get('date')}); run it again whole"
            )
        wanted = {(s["line"], s["col"], s["operator"], s["original"], s["mutated"]) for s in stored["survivors"]}
        cols = {(w[1], w[2]) for w in wanted}
        chosen = [m for m in every if (m["start"][1], m["operator"]) in cols]
    elif cap and len(every) > cap:
        chosen = sorted(
            random.Random(seed).sample(every, cap), key=lambda m: (m["start"], m["end"], m["operator"], m["occurrence"])
        )
    print(
        f"   baseline passes in {base_s:.1f} s; per-mutant timeout {timeout:.0f} s; "
        + (
            f"the {len(wanted)} survivors of the stored run ({stored['date']}, commit {stored['commit']})"
            if stored is not None
            else f"{len(chosen)} of {len(every)} mutants"
            + (f" (random sample, seed {seed})" if chosen is not every else "")
        ),
        flush=True,
    )

    t0 = time.monotonic()
    done, survivors, counts = [], [], {"killed": 0, "timeout": 0, "survived": 0, "incompetent": 0, "no-mutation": 0}
    for i, m in enumerate(chosen, 1):
        with apply(path, m) as (before, after):
            if stored is not None:
                # a candidate at a survivor's column: tried only if it is that survivor
                ln = changed_lines(before, after) if after is not None else (0, "", "")
                if (ln[0], m["start"][1], m["operator"], ln[1], ln[2]) not in wanted:
                    continue
            if after is None:
                outcome, rc, secs, line = "no-mutation", 0, 0.0, (0, "", "")
            elif same_program(before, after):
                # e.g. 1e300 + 1 == 1e300: the mutant is the module itself, not a mutant
                outcome, rc, secs, line = "no-mutation", 0, 0.0, changed_lines(before, after)
            else:
                line = changed_lines(before, after)
                outcome, rc, secs = run_tests(tree, args, timeout, logs / "mutant.txt", fork)
        if path.read_text(encoding="utf-8") != original:
            die(f"{module}: the private copy was not restored after mutant {i}")
        if outcome == "passed":
            outcome = "survived"
        elif outcome == "failed":
            outcome = "killed" if import_broken(rc, logs / "mutant.txt") else "incompetent"
        counts[outcome] += 1
        diff = f"-{line[1]}\n+{line[2]}" if line[0] else ""
        done.append((m, outcome, diff))
        entry = {"line": line[0], "col": m["start"][1], "operator": m["operator"], "original": line[1]}
        entry["mutated"] = line[2]
        if outcome == "survived":
            survivors.append(entry)
        if outcome in ("survived", "incompetent"):
            shutil.copy(logs / "mutant.txt", logs / f"{outcome}-{i:04d}.txt")
        print(
            f"   [{i:>4}/{len(chosen)}] {outcome:<11} {secs:5.1f} s  line {line[0]:>4}  {m['operator']}"
            + (f"\n{'':>20}{line[1]}\n{'':>20}-> {line[2]}" if outcome in ("survived", "incompetent") else ""),
            flush=True,
        )
    wall = time.monotonic() - t0
    if stored is not None:
        return _survivors_rerun(stored, tests, missing, counts, survivors, wall, len(wanted))
    record_cosmic_ray(logs / "session.sqlite", path, done)

    tried = len(chosen) - counts["no-mutation"] - counts["incompetent"]
    killed = counts["killed"] + counts["timeout"]
    score = killed / tried if tried else None
    print(
        f"   {module}: {killed} of {tried} killed ({counts['timeout']} by timeout), {counts['survived']} survived"
        + (f", {counts['incompetent']} incompetent" if counts["incompetent"] else "")
        + (f": score {100 * score:.1f} %" if score is not None else "")
        + f"  [{wall:.0f} s; cosmic-ray session {logs / 'session.sqlite'}]",
        flush=True,
    )
    return {
        "module": module,
        "date": datetime.date.today().isoformat(),
        "commit": git_head(),
        "file_sha256": hashlib.sha256(original.encode()).hexdigest()[:16],
        "tests": tests,
        "missing_tests": missing,
        "deselected": spec.get("deselect", []),
        "total_mutants": len(every),
        "sampled": len(chosen),
        "seed": seed if chosen is not every else None,
        "counts": counts,
        "killed": killed,
        "tried": tried,
        "score": score,
        "baseline_s": round(base_s, 1),
        "timeout_s": round(timeout),
        "wall_s": round(wall),
        "survivors": survivors,
    }


def _survivors_rerun(
    stored: dict, tests: list, missing: list, counts: dict, survivors: list, wall: float, wanted: int
) -> dict:
    """The stored run with its survivors re-tested: each one killed now moves to killed."""
    tried_again = counts["killed"] + counts["timeout"] + counts["survived"]
    if tried_again != wanted:
        die(f"{stored['module']}: --survivors found {tried_again} of the {wanted} stored survivors; run it again whole")
    c = dict(stored["counts"])
    c["killed"] += counts["killed"]
    c["timeout"] += counts["timeout"]
    c["survived"] = counts["survived"]
    killed = c["killed"] + c["timeout"]
    r = dict(stored)
    r.update(
        counts=c,
        killed=killed,
        score=killed / stored["tried"] if stored["tried"] else None,
        survivors=survivors,
        tests=tests,
        missing_tests=missing,
        survivors_rerun={
            "date": datetime.date.today().isoformat(),
            "commit": git_head(),
            "retested": wanted,
            "killed_now": counts["killed"] + counts["timeout"],
            "wall_s": round(wall),
        },
    )
    print(
        f"   {stored['module']}: {counts['killed'] + counts['timeout']} of the {wanted} survivors killed now; "
        f"score {100 * (r['score'] or 0):.1f} %  [{wall:.0f} s]",
        flush=True,
    )
    return r


def git_head() -> str:
    try:
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


# -- docs/testing.md -----------------------------------------------------------------------------


def _file_now(module: str, r: dict) -> str:
    """``the run's`` when the module's file is the one the run mutated, else ``changed`` (the
    score is that of the file at the run's commit; run the module again to renew it)."""
    try:
        text = (ROOT / module).read_text(encoding="utf-8")
    except OSError:
        return "missing"
    return "the run's" if hashlib.sha256(text.encode()).hexdigest()[:16] == r.get("file_sha256") else "changed"


def render(cfg: dict, results: dict, equivalent: list[dict]) -> str:
    eq = {(e["module"], e["operator"], e["code"], e["mutated"], e["col"]): e["why"] for e in equivalent}
    st = cfg["settings"]
    notes = load_notes()
    lines = [BEGIN, SECTION_HEAD.format(tmin=st["timeout_min_s"], tfac=st["timeout_factor"]).rstrip("\n"), ""]
    rows, total_k, total_t, total_e = [], 0, 0, 0
    for module in cfg["modules"]:
        r = results.get(module)
        if r is None or "error" in r:
            continue
        n_eq = sum(1 for s in r["survivors"] if key_of(module, s) in eq)
        total_k, total_t, total_e = total_k + r["killed"], total_t + r["tried"], total_e + n_eq
        sample = f"{r['sampled']} of {r['total_mutants']}" + (f" (seed {r['seed']})" if r["seed"] is not None else "")
        score = f"{100 * r['score']:.1f} %" if r["score"] is not None else "-"
        net = r["tried"] - n_eq
        score_eq = f"{100 * r['killed'] / net:.1f} %" if net else "-"
        rows.append(
            f"| `{module.removeprefix('src/looplab/')}` | {sample} | {r['killed']} ({r['counts']['timeout']}) "
            f"| {r['counts']['survived']} | {r['counts']['no-mutation'] + r['counts']['incompetent']} | {n_eq} "
            f"| **{score}** | {score_eq} | {r['wall_s']} s | {r['date']} | {_file_now(module, r)} |"
        )
    if total_t:
        lines.append(
            f"**Overall: {total_k} of {total_t} mutants killed, {100 * total_k / total_t:.1f} %** "
            f"({total_e} of the survivors explained as equivalent; without them "
            f"{100 * total_k / (total_t - total_e):.1f} %), over the modules below that were run (a sampled "
            "module counts its sample). Time: the wall time of the mutants on the shared 2-core machine."
        )
        changed = sum(1 for row in rows if row.endswith("| changed |"))
        if changed:
            lines[-1] += (
                f' **{changed} of the {len(rows)} modules changed since their run** ("file now"): their rows are'
                " the score of the file at the run's commit, named under Survivors."
            )
        lines.append("")
    lines += [
        "| module | mutants run (of all) | killed (by timeout) | survived | not counted | equivalent | score "
        "| score without equivalent | time | date | file now |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
    ]
    not_run = [m for m in cfg["modules"] if m not in results or "error" in results[m]]
    if not_run:
        items = [
            f"`{m.removeprefix('src/looplab/')}`" + (f" ({results[m]['error']})" if m in results else "")
            for m in not_run
        ]
        lines += [
            f"**Not run yet** ({len(not_run)} of the {len(cfg['modules'])} modules of tools/mutate/config.toml): "
        ]
        lines[-1] += ", ".join(items) + "."
        lines.append("")
    lines += ["### Survivors", ""]
    for module in cfg["modules"]:
        r = results.get(module)
        if r is None or "error" in r:
            continue
        lines.append(
            f"**`{module}`** ({r['date']}, commit {r['commit']}, file {r['file_sha256']}; "
            f"tests: {', '.join('`' + t + '`' for t in r['tests'])}"
            + (f"; deselected: {', '.join('`' + t + '`' for t in r['deselected'])}" if r["deselected"] else "")
            + f"; command: `{r.get('command', '')}`"
            + (
                f"; survivors re-tested {r['survivors_rerun']['date']} at commit {r['survivors_rerun']['commit']}"
                f" (`--survivors`): {r['survivors_rerun']['killed_now']} of {r['survivors_rerun']['retested']} killed"
                if r.get("survivors_rerun")
                else ""
            )
            + ")"
        )
        lines.append("")
        if notes.get(module):
            lines += [f"What the open survivors say: {notes[module].strip()}", ""]
        if not r["survivors"]:
            lines += ["none", ""]
            continue
        for s in r["survivors"]:
            why = eq.get(key_of(module, s))
            tag = f"equivalent: {why}" if why else "**open**"
            lines.append(
                f"- line {s['line']}, `{s['operator'].split('/')[-1]}`: `{s['original']}` -> `{s['mutated']}` ({tag})"
            )
        lines.append("")
    lines.append(END)
    return "\n".join(lines)


SECTION_HEAD = """## Mutation score

`make mutate` mutates the kernel modules one spot at a time and runs each module's own tests
against every mutant; a mutant is killed when a test fails. Goal: at least 90 % killed in every
module; each survivor is killed by a new test or explained below as equivalent
(tools/mutate/equivalent.toml). Not part of `make test` or CI: all modules take many hours on
two cores.

    make mutate                                              # every module of tools/mutate/config.toml
    make mutate MODULE=src/looplab/controllers/pid.py        # one module (or several, space-separated)
    make mutate MODULE=src/looplab/engine/integrators.py MAX_MUTANTS=150 SEED=23   # a random sample
    make mutate MODULE=src/looplab/tuning/mimo_pi.py SURVIVORS=1   # only the stored run's survivors, with today's tests

- **Tool: cosmic-ray** 8.9 (the `mutate` extra). It writes one mutant at a time into the file,
  which is what a bug is, and the kernel's source, bytecode and numba twin are the mutant's.
  mutmut 3 was not taken: it leaves every decorated function alone (decorators other than
  `staticmethod`/`classmethod`), so it never mutates a `@kernel`: on controllers/pid.py mutmut
  3.10 makes 293 mutants, none in `pid_update` or `pid_step` (`pip install --target /tmp/mm
  mutmut==3.10.0`, then with `PYTHONPATH=/tmp/mm`: `create_mutations(f, open(f).read(), None,
  None)[1]` of `mutmut.mutation.file_mutation`, grouped by `contained_by_top_level_function`);
  and its trampolines, which dispatch to mutated copies, are not the code `kernel.bound` reads
  back from the source file.
- **Operators** (tools/mutate/operators.py): arithmetic into arithmetic, comparisons into one
  another, unary minus and `not` removed, `not` added, `and`/`or`, `True`/`False`,
  `break`/`continue`, a loop that never runs, an integer or float literal plus or minus one, and
  looplab's own: a float literal times 1.1 (a coefficient 10 % off). Left out: cosmic-ray's
  bitwise and identity targets, which die of a TypeError on floats and say nothing of the tests.
  A mutant that parses to the same program (`1e300 + 1`) is not counted; type annotations are
  not mutated.
- **Tests** (tools/mutate/config.toml): a few test files per module, the most direct first, run
  with `pytest -x -q -k "not numba"`; the tests that only compare the compiled with the
  interpreted backend are deselected (with the JIT off they compare the code with itself).
- **Speed:** the kernels run interpreted (`NUMBA_DISABLE_JIT=1`: numba's `njit` returns the
  Python function, so `kernel.compiled` and `kernel.bound` give the interpreted kernel and no
  mutant pays a numba compile); one process imports numpy, scipy, python-control, cvxpy and
  pytest once and forks one child per mutant (`tools/mutate/bench_fork.py`: test_pid_filter_exact
  and test_pid cost 1.9 s of CPU as a fresh `python -m pytest`, 0.6 s as a forked child);
  hypothesis runs derandomized, without deadlines. Per mutant a timeout of max({tmin} s, {tfac} x
  the unmutated run); a timeout counts as killed.
- **Safety:** the mutants are written into a private copy of the tree
  (`/tmp/looplab-mutate/tree`), never into src/; the copy is checked to be restored after each
  mutant. The last run of a module is also a cosmic-ray session
  (`cr-report /tmp/looplab-mutate/<module>/session.sqlite`).
- **Score** = killed / (killed + survived). Not counted: a mutant that is the same program
  (`1e300 + 1`) and an "incompetent" one (a pytest internal or usage error, no test run).
  "Score without equivalent" leaves the survivors explained as equivalent out of the count.
  A sample (MAX_MUTANTS) is drawn with the stated seed; a smaller sample of an unchanged file does
  not replace a larger stored run (tools/mutate/results.json). `SURVIVORS=1` (`--survivors`) tries
  only the stored run's survivors again, with the tests as they are now, and keeps its killed
  mutants killed: valid while the module's file is the one that run mutated (checked by its
  digest) and tests are only added, not weakened.

"""


def write_doc(cfg: dict, results: dict) -> None:
    text = DOC.read_text(encoding="utf-8") if DOC.exists() else "# Testing\n"
    body = render(cfg, results, load_equivalent())
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        _, tail = rest.split(END, 1)
        text = head + body + tail
    else:
        text = text.rstrip("\n") + "\n\n" + body + "\n"
    DOC.write_text(text, encoding="utf-8")


# -- command line ------------------------------------------------------------------------------


@contextlib.contextmanager
def _results_lock():
    """Two runs (other modules, other --work folders) may end at the same time: each reads,
    updates and writes results.json and docs/testing.md under one lock."""
    with open(HERE / ".results.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _store(cfg: dict, m: str, r: dict, replace: bool) -> None:
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    old = results.get(m)
    if (
        not replace
        and old is not None
        and "error" not in old
        and old.get("file_sha256") == r.get("file_sha256")
        and old["sampled"] > r.get("sampled", 0)
    ):
        # a smaller sample of the same file does not replace a larger run
        print(f"   kept the stored run of {m} ({old['sampled']} mutants, {old['date']}); --replace replaces it")
        return
    results[m] = r
    RESULTS.write_text(json.dumps(results, indent=1, sort_keys=True) + "\n")
    write_doc(cfg, results)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="make mutate", description=__doc__.split("\n\n")[0])
    p.add_argument("--module", action="append", help="a module path of the config (repeatable); default all")
    p.add_argument("--max-mutants", type=int, default=0, help="a random sample of N mutants per module (0: all)")
    p.add_argument("--seed", type=int, default=None, help="seed of the sample (default: the config's)")
    p.add_argument("--work", type=Path, default=Path("/tmp/looplab-mutate"), help="private tree, logs, sessions")
    p.add_argument("--count", action="store_true", help="print the mutants per module and stop")
    p.add_argument("--no-docs", action="store_true", help="do not write results.json nor docs/testing.md")
    p.add_argument("--replace", action="store_true", help="store this run even if a larger one of the file is stored")
    p.add_argument("--render", action="store_true", help="only re-render docs/testing.md from results.json")
    p.add_argument("--baseline", action="store_true", help="run each module's tests unmutated, print the time")
    p.add_argument(
        "--survivors",
        action="store_true",
        help="try only the stored run's survivors again, with the tests as they are now (the file unchanged)",
    )
    p.add_argument("--subprocess", action="store_true", help="one fresh `python -m pytest` per mutant (slower)")
    a = p.parse_args(argv)
    cfg = load_config()
    seed = cfg["settings"]["seed"] if a.seed is None else a.seed
    if a.max_mutants < 0:
        die("--max-mutants must be >= 0")
    modules = list(cfg["modules"])
    if a.module:
        rel = [str(Path(m).resolve().relative_to(ROOT)) if Path(m).is_absolute() else m for m in a.module]
        unknown = [m for m in rel if m not in cfg["modules"]]
        if unknown:
            die(f"{unknown[0]}: not in tools/mutate/config.toml (its modules: `--count` lists them)")
        modules = rel
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    if a.render:
        write_doc(cfg, results)
        print(f"wrote {DOC.relative_to(ROOT)}")
        return 0
    if a.count:
        total = 0
        for m in modules:
            n = len(mutants(ROOT / m))
            total += n
            print(f"{n:6d}  {m}")
        print(f"{total:6d}  in all")
        return 0

    work = a.work.resolve()
    tree = make_tree(work / "tree")
    if not a.subprocess:
        preload()
    command = "make mutate" + (f" MODULE={' '.join(modules)}" if a.module else "")
    command += f" MAX_MUTANTS={a.max_mutants} SEED={seed}" if a.max_mutants else ""
    print(
        f"mutate: {len(modules)} module(s); private tree {tree}; "
        + (
            "the stored run's survivors again (--survivors)"
            if a.survivors
            else f"at most {a.max_mutants} mutants per module, random sample with seed {seed}"
            if a.max_mutants
            else "all mutants"
        ),
        flush=True,
    )
    t0 = time.monotonic()
    summary = []
    for m in modules:
        stored = None
        if a.survivors:
            stored = results.get(m)
            if stored is None or "error" in stored:
                die(f"{m}: --survivors: no stored run of this module")
        r = run_module(
            cfg, m, tree, work, a.max_mutants, seed, fork=not a.subprocess, baseline_only=a.baseline, stored=stored
        )
        if r is None:
            continue
        if stored is None:  # a survivors' rerun keeps the command of the run it completes
            r["command"] = command
        summary.append(r)
        if not a.no_docs:
            with _results_lock():
                _store(cfg, m, r, a.replace)
    killed = sum(r.get("killed", 0) for r in summary)
    tried = sum(r.get("tried", 0) for r in summary)
    print(f"\nmutate: {time.monotonic() - t0:.0f} s")
    for r in summary:
        if "error" in r:
            print(f"   {r['module']}: {r['error']}")
        else:
            print(f"   {100 * (r['score'] or 0):5.1f} %  {r['killed']:4d}/{r['tried']:<4d}  {r['module']}")
    if tried:
        print(
            f"   {100 * killed / tried:5.1f} %  {killed:4d}/{tried:<4d}  in all" + ("" if a.no_docs else f"  -> {DOC}")
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
