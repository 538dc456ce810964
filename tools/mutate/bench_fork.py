#!/usr/bin/env python3
"""What one test run of ``make mutate`` costs: a fresh ``python -m pytest`` against a child
forked from a process that has imported the heavy modules once (tools/mutate/run.py).

    .venv/bin/python tools/mutate/bench_fork.py [test file ...]

Prints wall and CPU seconds (the child's user + system) of three runs each way, on a private
copy of the tree (/tmp/looplab-mutate-bench).
"""

from __future__ import annotations

import resource
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import run


def main() -> int:
    tests = sys.argv[1:] or ["tests/test_pid_filter_exact.py", "tests/test_pid.py"]
    tree = run.make_tree(Path("/tmp/looplab-mutate-bench/tree"))
    args = ["-x", "-q", "-p", "no:cacheprovider", "-o", "addopts=", *tests]
    log = tree.parent / "bench.txt"
    for fork in (False, True):
        if fork:
            run.preload()
        for _ in range(3):
            r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            outcome, _, secs = run.run_tests(tree, args, 600, log, fork)
            r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime
            print(
                f"{'fork' if fork else 'subprocess':<10} {outcome:<7} wall {secs:5.1f} s  cpu {cpu:5.2f} s", flush=True
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
