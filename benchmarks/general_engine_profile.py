"""Where a compiled loop's instructions go, per machine instruction (callgrind), for the cases of
``general_engine_instructions.py`` (``general``: the flagship's general records, ``woodberry``,
``batch-general``, ``batch-mc``).

numba's compiled code has no symbols, so callgrind's per-instruction counts (``--dump-instr=yes``)
are joined here with a disassembly of the code itself: the counted process writes its executable
anonymous memory (where LLVM put the loop) to files, and ``objdump`` disassembles them at their
addresses. Prints how many instructions per controller period run how many times per period
(16 per period: an RK4 stage of the flagship, 4: its inner steps, 1: the controller side) and the
functions outside the loop that the period calls (e.g. numba's C helpers), and writes
``annotate_<case>.txt``: address, executions per period, instruction, for every instruction that ran.

Usage: ``python benchmarks/general_engine_profile.py general [--reps 2] [--out DIR]`` (needs
``valgrind`` and ``objdump``; a minute or two). Same cache and CPU settings as
``general_engine_instructions.py``.
"""

from __future__ import annotations

import argparse
import collections
import ctypes
import glob
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))


def child(case: str, reps: int, out: str) -> None:
    """Run ``case`` once, then ``reps`` times between two dumps; write the executable anonymous
    memory regions to ``out`` (their bytes and addresses)."""
    sys.path.insert(0, HERE)
    import general_engine_instructions as G

    if case == "woodberry":
        f, periods = G._woodberry_call()
    elif case.startswith("batch"):
        f, periods = G._flagship_batch(case)
    else:
        f, periods = G._single(case)
    f()
    os.getppid()  # dump: what came before
    for _ in range(reps):
        f()
    os.getppid()  # dump: the counted calls
    regions = []
    with open("/proc/self/maps") as fh:
        for line in fh:
            parts = line.split()
            if "x" in parts[1] and len(parts) < 6:  # executable, no file behind it
                a, b = (int(v, 16) for v in parts[0].split("-"))
                path = os.path.join(out, f"region_{len(regions)}.bin")
                with open(path, "wb") as g:
                    g.write(ctypes.string_at(a, b - a))
                regions.append((a, b, path))
    with open(os.path.join(out, "regions.json"), "w") as g:
        json.dump({"regions": regions, "periods": periods * reps}, g)


def _names(paths: list) -> dict:
    """Function names by their compressed id (``fn=(12) name``), from every dump: callgrind
    names a function once, in the first dump that meets it."""
    names: dict[str, str] = {}
    for path in paths:
        with open(path) as f:
            lines = f.read().splitlines()
        for line in lines:
            m = re.match(r"c?fn=\((\d+)\) (.+)", line.strip())
            if m:
                names.setdefault(m.group(1), m.group(2))
    return names


def _costs(path: str, names: dict) -> tuple[collections.Counter, collections.Counter]:
    """Self cost per instruction address and per function name of one callgrind dump
    (written with ``--compress-pos=no --dump-line=no``)."""
    by_addr: collections.Counter = collections.Counter()
    by_fn: collections.Counter = collections.Counter()
    fn, skip = "?", False
    with open(path) as f:
        lines = f.read().splitlines(keepends=True)
    for line in lines:
        if line.startswith("fn="):
            m = re.match(r"fn=\((\d+)\)(?: (.*))?", line.strip())
            if m:
                fn = names.get(m.group(1), m.group(1))
            continue
        if line.startswith("calls="):
            skip = True  # the next line is the call's inclusive cost
            continue
        if line[:2] == "0x":
            tok = line.split()
            if skip:
                skip = False
                continue
            if len(tok) > 1:
                by_addr[int(tok[0], 16)] += int(tok[1])
                by_fn[fn] += int(tok[1])
    return by_addr, by_fn


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", choices=("general", "woodberry", "batch-general", "batch-mc"))
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--out", default=None, help="folder for annotate_<case>.txt (default: a temporary one)")
    args = ap.parse_args(argv)
    tmp = tempfile.mkdtemp(prefix="looplab-profile-")
    out = args.out or tmp
    os.makedirs(out, exist_ok=True)
    sys.path.insert(0, HERE)
    from general_engine_instructions import counting_env

    env = counting_env(tmp)
    me = [sys.executable, os.path.abspath(__file__), "--child", args.case]
    subprocess.run([*me, "1", tmp], env=env, check=True, capture_output=True)  # compile natively first
    cg = os.path.join(tmp, "cg.out")
    cmd = [
        "valgrind",
        "--tool=callgrind",
        f"--callgrind-out-file={cg}",
        "--cache-sim=no",
        "--branch-sim=no",
        "--dump-before=getppid",
        "--separate-threads=no",
        "--dump-instr=yes",
        "--dump-line=no",
        "--compress-pos=no",
    ]
    subprocess.run([*cmd, *me, str(args.reps), tmp], env=env, check=True, capture_output=True)
    dumps = sorted(glob.glob(cg + ".*"), key=lambda f: int(f.rsplit(".", 1)[1]))
    by_addr, by_fn = _costs(dumps[1], _names(dumps))
    with open(os.path.join(tmp, "regions.json")) as fh:
        info = json.load(fh)
    per = info["periods"]
    rows = []
    for a, b, path in info["regions"]:
        if not any(a <= k < b for k in by_addr):
            continue
        dis = subprocess.run(
            ["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", f"--adjust-vma={a}", path],
            capture_output=True,
            text=True,
        ).stdout
        for line in dis.splitlines():
            m = re.match(r"\s*([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*(.*)", line)
            if m and by_addr.get(int(m.group(1), 16)):
                rows.append((int(m.group(1), 16), by_addr[int(m.group(1), 16)] / per, m.group(2).strip()))
    path = os.path.join(out, f"annotate_{args.case}.txt")
    with open(path, "w") as fh:
        for a, c, txt in rows:
            fh.write(f"{a:x} {c:8.2f}  {txt}\n")
    loop = sum(c for _, c, _ in rows)
    print(
        f"{args.case}: {sum(by_addr.values()) / per:.1f} instructions per controller period, {loop:.1f} in compiled code"
    )
    hist: collections.Counter = collections.Counter()
    for _, c, _ in rows:
        hist[round(c, 1)] += c
    print("runs per period | instructions per period | instructions per run")
    for k, v in sorted(hist.items(), key=lambda kv: -kv[1])[:10]:
        print(f"{k:15.1f} | {v:23.1f} | {v / k if k else 0:.0f}")
    print("functions by self cost per period (0x...: numba's compiled code, which has no symbols):")
    for name, v in by_fn.most_common(8):
        print(f"{v / per:10.1f}  {name}")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    if "--child" in sys.argv:
        i = sys.argv.index("--child")
        child(sys.argv[i + 1], int(sys.argv[i + 2]), sys.argv[i + 3])
    else:
        raise SystemExit(main())
