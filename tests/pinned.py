"""Values computed once on one machine and pinned in tests, with the one rule for comparing them.

A value a long simulation computes differs in its last bits between CPUs: numba compiles for
the host (fused multiply-adds, vector width) and numpy/scipy pick SIMD kernels at run time.
So a pinned value is compared to a relative 1e-12, never to the last bit; bit equality is a
promise between backends, lanes and the board program on one machine (docs/testing.md).
"""

from __future__ import annotations

import math

#: Eq. 24 (IAE over 5..85 s) of the flagship's CTC run, Lambda = 2.25, seed 1: computed on an
#: Intel Xeon (numpy 2.x, numba 0.6x); an AMD EPYC (AVX-512) gives 38.99454312284285
EQ24_SEED1 = 38.994543122842835

#: the relative tolerance of a value pinned across machines
ACROSS_MACHINES_REL = 1e-12


def close_across_machines(value: float, pinned: float, rel: float = ACROSS_MACHINES_REL) -> bool:
    """``value`` equals ``pinned`` within ``rel`` (the last bits may differ between CPUs)."""
    return math.isfinite(value) and abs(value - pinned) <= rel * abs(pinned)
