"""The last bits of a long simulation differ between CPUs; the digits a test pins must not.

Numba compiles for the host CPU (its instruction set decides fused multiply-adds and vector
widths). Running the flagship's Eq. 24 case with numba's generic x86-64 target in a child
process shows how far apart two targets can land: within the 1e-12 that every value pinned
across machines is held to (tests/pinned.py, docs/testing.md), and both within it of the
value first computed on an Intel machine.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

from pinned import ACROSS_MACHINES_REL, EQ24_SEED1, close_across_machines

ARGV = ["-m", "looplab", "birotor", "simulate", "--controller", "ctc", "--lambda", "2.25", "--seed", "1", "--json"]


def _eq24(**env) -> float:
    proc = subprocess.run(
        [sys.executable, *ARGV], env={**os.environ, **env}, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)["iae_5_85"]


def test_the_generic_cpu_target_agrees_with_the_host_to_1e_12():
    host = _eq24()
    generic = _eq24(NUMBA_CPU_NAME="generic")
    assert abs(host - generic) <= ACROSS_MACHINES_REL * abs(host), (host, generic)
    assert close_across_machines(host, EQ24_SEED1), host
    assert close_across_machines(generic, EQ24_SEED1), generic
