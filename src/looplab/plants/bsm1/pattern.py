"""Which BSM1 state derivatives may depend on which states: the structural pattern of the
Jacobian, for the engine's grouped forward differences (ROS2 forms ``J`` from one slope per
group of columns that share no row: 14 slopes for BSM1's 145 columns instead of 145;
:func:`looplab.engine.integrators.jacobian_groups`).

The pattern must hold every dependence, not only the nonzeros of one numeric Jacobian: the
Takacs settler's flux switches (the lesser of two layers' fluxes, the threshold ``X_t``
above the feed, the clipped settling velocity) make some dependences exactly zero on part
of the state space, and a dependence missed there would mix two columns' slopes where it
is not zero. So the pattern is probed at ``PROBES`` random states spread over orders of
magnitude (reactor and soluble concentrations 0.01 to 1000 g/m3, settler TSS 1 to 10^4
g/m3, so that each layer is by chance above and below its neighbours and ``X_t``), every
command and influent value random and nonzero (a zero K_La or flow would hide its terms),
each column perturbed by a small (1e-6) and a large (30 %) relative step: ``(i, j)`` is in
it where ``f_i`` changed. Measured: the pattern stops growing after 4 probes (609, 615,
621 entries after 1, 2, 4; 621 up to 16, and 621 from another spread of states), and the
numeric Jacobians at the stored steady state, at bsm2-python's start, at the commands'
limits and at random states of another seed lie inside it (tests/test_integrators.py).
"""

from __future__ import annotations

import numpy as np

from .model import NX, SETTLER0, bsm1_deriv

#: random states the pattern is probed at
PROBES = 8
#: relative perturbations of each probe's columns
PROBE_STEPS = (1e-6, 0.3)

_CACHE: dict[bytes, np.ndarray] = {}


def _probe_point(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = 10.0 ** rng.uniform(-2.0, 3.0, NX)
    x[SETTLER0 + 70 : SETTLER0 + 80] = 10.0 ** rng.uniform(0.0, 4.0, 10)  # the settler's TSS layers
    kla = rng.uniform(1.0, 360.0, 5)
    u = np.array([*kla, rng.uniform(1e3, 1e5), rng.uniform(1e3, 4e4), rng.uniform(10.0, 1e3)])
    w = np.array([*(10.0 ** rng.uniform(-1.0, 3.0, 13)), rng.uniform(1e4, 1e5)])
    return x, u, w


def jacobian_pattern(params: np.ndarray, probes: int = PROBES, seed: int = 0) -> np.ndarray:
    """The structural pattern (NX, NX) bool of :func:`~.model.bsm1_deriv` on the packed
    ``params``: ``[i, j]`` where ``f_i`` may depend on ``x_j`` (probed as the module says;
    the diagonal always). Cached per ``params``; about 0.3 s interpreted the first time."""
    params = np.ascontiguousarray(params, dtype=float)
    key = params.tobytes() + bytes([probes % 256]) + seed.to_bytes(8, "little", signed=True)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit.copy()
    rng = np.random.default_rng(seed)
    pat = np.eye(NX, dtype=bool)
    f0, f = np.zeros(NX), np.zeros(NX)
    for _ in range(probes):
        x, u, w = _probe_point(rng)
        bsm1_deriv(x.copy(), u, w, params, f0)
        for rel in PROBE_STEPS:
            for j in range(NX):
                xp = x.copy()
                xp[j] += rel * max(1.0, abs(x[j]))
                bsm1_deriv(xp, u, w, params, f)
                pat[:, j] |= f != f0  # NaN counts as a dependence
    _CACHE[key] = pat
    return pat.copy()
