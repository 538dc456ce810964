"""Run one closed loop on the interpreted or the compiled backend."""

from __future__ import annotations

import contextlib
import math

import numpy as np

from ..core.kernel import bound, compiled
from ..signals.disturbance import NONE as NO_DISTURBANCE
from ..core.pcg64 import pcg64_state, quiet
from ..signals.reference import smoother_matrices
from . import loop as L
from .result import SimResult
from .spec import Controller, Loop, Plant, Reference, Sensor

BACKENDS = ("python", "numba")


def n_periods(loop: Loop, Ts: float) -> int:
    return int(math.floor(loop.duration / Ts + 1e-9))


def pack_config(plant: Plant, ctrl: Controller, ref: Reference, loop: Loop, sensor: Sensor) -> np.ndarray:
    """The engine's configuration vector (layout ``loop.E_*``)."""
    Ts = ctrl.Ts
    if not (math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: the controller period must be > 0")
    n = n_periods(loop, Ts)
    if n < 1:
        raise ValueError(f"duration={loop.duration!r}: shorter than one period Ts={Ts!r}")
    cfg = np.zeros(L.N_CFG)
    cfg[L.E_TS] = Ts
    cfg[L.E_NSUB] = loop.substeps
    cfg[L.E_METHOD] = L.METHODS.index(loop.integrator)
    cfg[L.E_NCTRL] = n
    cfg[L.E_KSTART] = int(math.ceil(loop.t_control / Ts - 1e-9))
    cfg[L.E_TAU] = plant.tau
    cfg[L.E_UMIN] = max(loop.u_min, -1e300)
    cfg[L.E_UMAX] = min(loop.u_max, 1e300)
    cfg[L.E_SIGMA] = sensor.sigma
    cfg[L.E_NOVER] = sensor.oversample
    cfg[L.E_QUANT] = sensor.quantization
    cfg[L.E_REFKIND] = {"smoothed": L.REF_SMOOTHED, "chirp": L.REF_CHIRP, "direct": L.REF_DIRECT}[ref.kind]
    cfg[L.E_SMT] = ref.T
    if ref.kind == "chirp":
        c = ref.chirp
        cfg[L.E_F0], cfg[L.E_F1], cfg[L.E_CDUR], cfg[L.E_CAMP] = c.f0, c.f1, c.duration, c.amplitude
    t0, t1 = loop.metric_window if loop.metric_window is not None else (loop.t_control, loop.duration)
    cfg[L.E_M0], cfg[L.E_M1] = t0, t1
    cfg[L.E_YLIM] = min(plant.y_limit, 1e300)
    cfg[L.E_XLIM] = loop.x_limit
    cfg[L.E_DECIM] = loop.decimate
    cfg[L.E_VEL] = -1 if sensor.velocity == "difference" else int(sensor.velocity)
    return cfg


def reference_array(ref: Reference, n: int) -> np.ndarray:
    if ref.kind == "chirp":
        return np.zeros((n, 1))
    v = np.asarray(ref.values, dtype=float)
    v = v.reshape(len(v), -1)
    want = 3 if ref.kind == "direct" else 1
    if v.shape[1] != want or v.shape[0] < n:
        raise ValueError(f"reference: need {n} rows of {want} column(s), got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("reference: values must be finite")
    return np.ascontiguousarray(v[:n])


def noise_for(seed, n: int, sensor: Sensor) -> np.ndarray:
    """The sensor noise of a run with ``seed``: standard normal draws, one row per
    period, ``default_rng(seed).standard_normal((n, sensor.oversample))``.

    The loop draws exactly these numbers itself, one at a time, from
    :func:`~looplab.core.pcg64.pcg64_state` (``seed``); this array is the definition,
    for tools outside the engine (benchmark contestants, tests)."""
    return np.random.default_rng(seed).standard_normal((n, sensor.oversample))


def _interpreted_loop(*args):
    """:func:`looplab.engine.loop.run_loop` as written, numpy's wrap-around warnings of
    the noise stream's modular arithmetic silenced (see :mod:`looplab.core.pcg64`)."""
    with quiet():
        return L.run_loop(*args)


def kernels_for(backend: str, plant: Plant, ctrl: Controller):
    """``(run_loop, deriv, output, ctrl step)`` for ``backend``: the kernels as written
    (``"python"``) or their numba twins."""
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(BACKENDS)}")
    if backend == "python":
        return _interpreted_loop, plant.deriv, plant.output, ctrl.step
    return tuple(compiled(k) for k in (L.run_loop, plant.deriv, plant.output, ctrl.step))


def loop_for(backend: str, plant: Plant, ctrl: Controller):
    """:func:`looplab.engine.loop.run_loop` with the model and controller fixed
    (:func:`looplab.core.kernel.bound`): a function of the arrays, ``run(pp, cp, cs, x, cfg, ref,
    ridx, phi, gam, dist, wsig, widx, rng, trace, met)``. On ``"numba"`` it is loaded from
    numba's on-disk cache when an earlier process compiled the same kernels."""
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(BACKENDS)}")
    return bound(L.run_loop, backend, deriv=plant.deriv, output=plant.output, ctrl=ctrl.step)


def simulate(
    plant: Plant,
    ctrl: Controller,
    ref: Reference,
    loop: Loop,
    sensor: Sensor = Sensor(),
    disturbance: np.ndarray = NO_DISTURBANCE,
    seed: int | None = 0,
    backend: str = "python",
    meta: dict | None = None,
    wsig: np.ndarray | None = None,
    wdt: float = 1.0,
) -> SimResult:
    """Simulate one closed loop; returns a :class:`SimResult`.

    ``seed`` selects the sensor noise (numpy ``default_rng``); the same seed gives the
    same run on every backend. ``disturbance``: torque windows on channel 0;
    ``wsig`` (rows, channels): a sampled disturbance signal on a grid of ``wdt`` s.
    """
    cfg = pack_config(plant, ctrl, ref, loop, sensor)
    if not (math.isfinite(wdt) and wdt > 0):
        raise ValueError(f"wdt={wdt!r}: the disturbance grid step must be > 0")
    cfg[L.E_WDT] = wdt
    wsig = np.zeros((0, 1)) if wsig is None else np.ascontiguousarray(wsig, dtype=float).reshape(len(wsig), -1)
    n = int(cfg[L.E_NCTRL])
    refarr = reference_array(ref, n)
    phi, gam = smoother_matrices(ctrl.Ts, ref.T)
    rng = pcg64_state(seed)[None]
    nrec = (n + loop.decimate - 1) // loop.decimate if loop.record else 0
    nx = len(plant.x0)
    trace = np.zeros((nrec, L.N_TR + nx))
    met = np.zeros(L.N_MET)
    x = np.array(plant.x0, dtype=float)
    cs = np.array(ctrl.state0, dtype=float)
    run = loop_for(backend, plant, ctrl)
    dist = np.ascontiguousarray(disturbance, dtype=float).reshape(-1, 3)
    one = np.zeros(1, dtype=np.int64)  # the run is lane 0 of shared tables of one row
    # [None] views: the loop writes x, cs, trace and met in place through them
    with quiet() if backend == "python" else contextlib.nullcontext():
        run(
            np.asarray(plant.params, float)[None],
            np.asarray(ctrl.params, float)[None],
            cs[None],
            x[None],
            cfg,
            refarr[None],
            one,
            phi,
            gam,
            dist[None],
            wsig[None],
            one,
            rng,
            trace[None],
            met[None],
        )
    return SimResult.from_kernel(trace, met, plant, ctrl, loop, meta or {})
