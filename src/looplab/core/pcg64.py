"""numpy's default random stream, ``default_rng(seed).standard_normal()``, as kernels.

A run's sensor noise is defined as numpy's: the draws of ``default_rng(seed)`` (PCG64,
then the 256-layer ziggurat for normals), one per period and oversample, in order.
These kernels compute that same stream from a 4-word state, so a compiled loop draws
each run's noise itself, one number at a time, in every lane of every thread.

Why by hand: numba can use a numpy ``Generator`` passed in, but cannot create one from
a seed inside compiled code, nor hand one to each run of a ``prange``. Drawing every
run's noise with numpy beforehand instead held the batch to 1.18e7 periods/s against
1.79e7 for its kernel alone, and cost ~42 kB per run (docs/performance.md). The port is
exact: ``tests/test_pcg64.py`` checks it bit for bit against numpy, the tail and wedge
branches of the ziggurat included.

The state is ``uint64[4]``: the 128-bit LCG state (high word, low word), then the
increment (high, low). Arithmetic is modulo 2**64 by design; interpreted, numpy warns
on every wrapped scalar product, so callers run these under
``np.errstate(over="ignore")`` (:func:`quiet`).
"""

from __future__ import annotations

import math
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

from .kernel import kernel


def _ziggurat_tables() -> tuple[NDArray[np.float64], NDArray[np.uint64], NDArray[np.float64], float, float]:
    """numpy's ziggurat tables (its ziggurat_constants.h), as numba ships them for its own
    port of Generator.standard_normal; copied nowhere else. Read from numba's file without
    importing numba (0.25 s), so that the interpreted backend and the command line's start
    do not pay for it; the module needs only numpy."""
    import importlib.util
    import os

    # Any: the module's attributes are the tables, typed nowhere; the spec, origin and loader
    # of a file-system package are always there (None only for namespace or built-in ones)
    mod: Any
    spec: Any = importlib.util.find_spec("numba")  # locates the package, imports nothing
    path = os.path.join(os.path.dirname(spec.origin), "np", "random", "_constants.py") if spec else None
    if path is None or not os.path.exists(path):
        from numba.np.random import _constants as mod
    else:
        file_spec: Any = importlib.util.spec_from_file_location("_looplab_ziggurat", path)
        mod = importlib.util.module_from_spec(file_spec)
        mod.__spec__.loader.exec_module(mod)
    return mod.fi_double, mod.ki_double, mod.wi_double, mod.ziggurat_nor_inv_r, mod.ziggurat_nor_r


fi_double, ki_double, wi_double, ziggurat_nor_inv_r, ziggurat_nor_r = _ziggurat_tables()

# Every constant is a np.uint64, so both runtimes stay in uint64: numba turns uint64 mixed
# with a plain int into float64. PCG's default 128-bit multiplier (numpy's
# PCG_DEFAULT_MULTIPLIER_HIGH / _LOW):
MULT_HI = np.uint64(2549297995355413924)
MULT_LO = np.uint64(4865540595714422341)
M32 = np.uint64(0xFFFFFFFF)
S32 = np.uint64(32)
MULT_LO_0 = MULT_LO & M32
MULT_LO_1 = MULT_LO >> S32
ZERO = np.uint64(0)
ONE = np.uint64(1)
M8 = np.uint64(0xFF)
M52 = np.uint64(0x000FFFFFFFFFFFFF)
U8 = np.uint64(8)
U11 = np.uint64(11)
U58 = np.uint64(58)
U63 = np.uint64(63)
U64 = np.uint64(64)
INV_2_53 = 1.0 / 9007199254740992.0


#: a run's seed (``default_rng(seed)`` is its sensor-noise stream; None: fresh entropy)
Seed: TypeAlias = int | np.integer[Any] | None


def pcg64_state(seed: Seed | np.random.SeedSequence) -> NDArray[np.uint64]:
    """The 4-word state of numpy's ``PCG64(seed)`` (``seed`` as ``default_rng`` takes it)."""
    s = np.random.PCG64(seed).state["state"]
    m = (1 << 64) - 1
    return np.array([s["state"] >> 64, s["state"] & m, s["inc"] >> 64, s["inc"] & m], dtype=np.uint64)


def quiet() -> np.errstate:
    """Context for calling these kernels interpreted: numpy scalars warn where the
    modular arithmetic wraps, which is what it is meant to do."""
    return np.errstate(over="ignore")


@kernel
def next_uint64(st: NDArray[np.uint64]) -> np.uint64:
    """Advance ``st`` one step and return the next 64-bit word (PCG64, XSL-RR output)."""
    hi: np.uint64 = st[0]
    lo: np.uint64 = st[1]
    # the high word of lo * MULT_LO, from 32-bit halves (no product here exceeds 2**64)
    a0 = lo & M32
    a1 = lo >> S32
    t = a0 * MULT_LO_0
    u = a1 * MULT_LO_0 + (t >> S32)
    v = a0 * MULT_LO_1 + (u & M32)
    carry_mul = a1 * MULT_LO_1 + (u >> S32) + (v >> S32)
    plo = lo * MULT_LO
    phi = carry_mul + hi * MULT_LO + lo * MULT_HI
    nlo: np.uint64 = plo + st[3]
    nhi: np.uint64 = phi + st[2] + (ONE if nlo < plo else ZERO)
    st[0] = nhi
    st[1] = nlo
    x = nhi ^ nlo
    rot = nhi >> U58
    return (x >> rot) | (x << ((U64 - rot) & U63))


@kernel
def next_double(st: NDArray[np.uint64]) -> float:
    """The next uniform double in [0, 1) (53 bits), as numpy's ``random()``."""
    return float(next_uint64(st) >> U11) * INV_2_53


@kernel
def standard_normal(st: NDArray[np.uint64]) -> float:
    """The next standard normal of the stream, as numpy's ``Generator.standard_normal``
    (ziggurat of 256 layers; numpy's ``random_standard_normal``, step for step)."""
    while True:
        r = next_uint64(st)
        idx = int(r & M8)
        r = r >> U8
        sign = r & ONE
        rabs = (r >> ONE) & M52
        x: float = float(rabs) * wi_double[idx]
        if sign == ONE:
            x = -x
        if rabs < ki_double[idx]:
            return x  # 99.3 % of draws end here
        if idx == 0:
            while True:
                xx = -ziggurat_nor_inv_r * math.log1p(-next_double(st))
                yy = -math.log1p(-next_double(st))
                if yy + yy > xx * xx:
                    if (rabs >> U8) & ONE == ONE:
                        return -(ziggurat_nor_r + xx)
                    return ziggurat_nor_r + xx
        else:
            if (fi_double[idx - 1] - fi_double[idx]) * next_double(st) + fi_double[idx] < math.exp(-0.5 * x * x):
                return x
