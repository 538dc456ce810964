"""Single-output loops in the flagship's records, run on the general engine.

:mod:`looplab.engine.spec` describes a loop with one input and one output in the terms of
the CTC paper: a plant ``deriv(x, u, du, w, p, dx)``, ``output(x, p) -> y`` with an actuator
dead time, a controller ``step(state, params, y, v, r, rd, rdd) -> u``, a reference
(smoothed steps, a table with derivatives, the Fig. 11 chirp), a sensor and a loop set-up.
:func:`system_records` turns them into the general engine's records
(:mod:`looplab.engine.system`): the kernels behind the general signatures, bound
(:func:`looplab.core.kernel.bound`), so that they run compiled and load from the disk
cache like any plant and controller; :func:`simulate` runs one and returns a
:class:`~looplab.engine.result.SimResult`. There is one loop, the general engine's.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.kernel import bound, kernel
from ..signals.disturbance import NONE as NO_DISTURBANCE
from . import references as R
from . import result as RS
from .frame import F_R, F_RD, F_RDD, F_V, F_Y
from .result import SimResult
from .spec import Controller, Loop, Plant, Reference, Sensor
from .system import Disturbances, Run, Sensors, SystemController, SystemPlant

BACKENDS = ("python", "numba")
#: what a single run may ask for: a backend, or "auto" (:mod:`looplab.engine.auto`)
CHOICES = ("auto", *BACKENDS)


def n_periods(loop: Loop, Ts: float) -> int:
    return int(math.floor(loop.duration / Ts + 1e-9))


@kernel
def siso_deriv(f, x, uc, w, p, dx):
    """A single-output plant's ``f(x, u, du, w, p, dx)`` behind the general signature: the
    channel ``uc[0]`` (the command through the dead time) and its rate ``uc[1]``."""
    f(x, uc[0], uc[1], w, p, dx)


@kernel
def siso_output(f, x, uc, p, y):
    """A single-output plant's ``f(x, p) -> y`` behind the general signature."""
    y[0] = f(x, p)


@kernel
def siso_step(f, s, p, frame, u):
    """A controller ``f(state, params, y, v, r, rd, rdd) -> u`` behind the general signature."""
    u[0] = f(s, p, frame[F_Y, 0], frame[F_V, 0], frame[F_R, 0], frame[F_RD, 0], frame[F_RDD, 0])


def noise_for(seed, n: int, sensor: Sensor) -> np.ndarray:
    """The sensor noise of a run with ``seed``: standard normal draws, one row per
    period, ``default_rng(seed).standard_normal((n, sensor.oversample))``.

    The loop draws exactly these numbers itself, one at a time, from
    :func:`~looplab.core.pcg64.pcg64_state` (``seed``); this array is the definition,
    for tools outside the engine (benchmark contestants, tests)."""
    return np.random.default_rng(seed).standard_normal((n, sensor.oversample))


def _reference(ref: Reference, n: int, Ts: float):
    if ref.kind == "chirp":
        c = ref.chirp
        return R.smoothed_start_chirp(("y",), c.f0, c.f1, c.duration, c.amplitude, Ts, ref.T)
    if ref.kind not in ("smoothed", "direct"):
        raise ValueError(f"reference kind={ref.kind!r}: allowed smoothed, direct, chirp")
    v = np.asarray(ref.values, dtype=float)
    v = v.reshape(len(v), -1)
    want = 3 if ref.kind == "direct" else 1
    if v.shape[1] != want or v.shape[0] < n:
        raise ValueError(f"reference: need {n} rows of {want} column(s), got shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("reference: values must be finite")
    if ref.kind == "direct":
        return R.smoothed_start_table(("y",), v[:n], Ts, ref.T)
    # the per-period values as a steps table: a row where the value changes, at k Ts (the
    # loop's own instants: the same float products)
    col = v[:n, 0]
    ks = np.flatnonzero(np.r_[True, col[1:] != col[:-1]])
    times = [float(k) * Ts for k in ks]
    tab = np.concatenate([[1.0, len(ks)], times, col[ks]])
    phi, gam = R.smoother_matrices(Ts, ref.T)
    p = np.concatenate([[1.0, ref.T], phi.ravel(), gam, tab])
    return R.SystemReference(R.smoothed_ref, p, np.zeros(10), name="smoothed steps", Ts=Ts)


def system_records(
    plant: Plant,
    ctrl: Controller,
    ref: Reference,
    loop: Loop,
    sensor: Sensor = Sensor(),
    disturbance: np.ndarray = NO_DISTURBANCE,
    wsig: np.ndarray | None = None,
    wdt: float = 1.0,
):
    """The general engine's records ``(plant, controller, reference, run, sensors,
    disturbances)`` of a single-output loop (see the module). ``disturbance``: torque
    windows ``(t_on, t_off, value)`` on disturbance channel 0; ``wsig`` (rows, channels):
    a sampled signal on a grid of ``wdt`` s. The kernels are bound interpreted; the engine
    binds them again for the backend it runs."""
    Ts = ctrl.Ts
    if not (math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: the controller period must be > 0")
    n = n_periods(loop, Ts)
    if n < 1:
        raise ValueError(f"duration={loop.duration!r}: shorter than one period Ts={Ts!r}")
    if not (math.isfinite(wdt) and wdt > 0):
        raise ValueError(f"wdt={wdt!r}: the disturbance grid step must be > 0")
    wsig = np.zeros((0, 1)) if wsig is None else np.ascontiguousarray(wsig, dtype=float).reshape(len(wsig), -1)
    nw = max(1, wsig.shape[1])
    nx = len(plant.x0)
    states = tuple(plant.state_names) or tuple(f"x{i}" for i in range(nx))
    dnames = tuple(f"w{c}" for c in range(nw))
    sp = SystemPlant(
        bound(siso_deriv, "python", f=plant.deriv),
        bound(siso_output, "python", f=plant.output),
        np.asarray(plant.params, float),
        np.asarray(plant.x0, float),
        states=states,
        inputs=("u",),
        outputs=("y",),
        disturbances=dnames,
        channels=((0, plant.tau),),
        u_min=(max(loop.u_min, -1e300),),
        u_max=(min(loop.u_max, 1e300),),
        y_limit=(min(plant.y_limit, 1e300),),
        input_rates=True,
        name=plant.name,
    )
    sc = SystemController(
        bound(siso_step, "python", f=ctrl.step),
        np.asarray(ctrl.params, float),
        np.asarray(ctrl.state0, float),
        Ts,
        name=ctrl.name,
        info=dict(ctrl.info),
    )
    run = Run(
        duration=loop.duration,
        substeps=loop.substeps,
        integrator=loop.integrator,
        t_control=loop.t_control,
        metric_window=loop.metric_window,
        decimate=loop.decimate,
        record=loop.record,
        x_limit=loop.x_limit,
    )
    vel = {} if sensor.velocity == "difference" else {"y": states[int(sensor.velocity)]}
    sens = Sensors(sensor.sigma, sensor.oversample, sensor.quantization, velocity=vel)
    win = np.ascontiguousarray(disturbance, dtype=float).reshape(-1, 3)
    dist = Disturbances(
        windows=tuple((float(a), float(b), float(v), dnames[0]) for a, b, v in win),
        signal=wsig if wsig.shape[0] > 0 else None,
        signal_dt=wdt,
    )
    return sp, sc, _reference(ref, n, Ts), run, sens, dist


def tuned_arrays(trace: np.ndarray, met: np.ndarray, nw: int, nx: int) -> tuple[np.ndarray, np.ndarray]:
    """The general engine's trace and metrics arrays of single-output loops (leading axes
    kept) in the layout :class:`~looplab.engine.result.SimResult` names (``result.TR_*``,
    ``result.M_*``)."""
    # general columns: t, r, y, ym, r', r'', rate, u, u applied, w (nw), x (nx)
    cols = [0, 1, 4, 5, 2, 3, 6, 7, 8, 9, *range(9 + nw, 9 + nw + nx)]
    tr = trace[..., cols]
    m = np.zeros(met.shape[:-1] + (RS.N_MET,))
    m[..., RS.M_STATUS] = np.where(met[..., 0] != 0.0, RS.STATUS_DIVERGED, RS.STATUS_OK)
    m[..., RS.M_TSTOP] = met[..., 1]
    m[..., RS.M_NREC] = met[..., 2]
    m[..., RS.M_IAE] = met[..., 3]
    m[..., RS.M_ISE] = met[..., 4]
    m[..., RS.M_ITAE] = met[..., 5]
    m[..., RS.M_MAXE] = met[..., 6]
    m[..., RS.M_IAE_ALL] = met[..., 7]
    m[..., RS.M_SATFRAC] = met[..., 8]
    m[..., RS.M_TV] = met[..., 9]
    return tr, m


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
    ``backend``: ``"python"``, ``"numba"`` or ``"auto"`` (:mod:`looplab.engine.auto`: compiled
    where the disk cache holds the loop, else interpreted for a small run; the same bits).
    """
    from . import mimo as M
    from .auto import run_one

    if backend not in CHOICES:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(CHOICES)}")
    sp, sc, sr, run, sens, dist = system_records(plant, ctrl, ref, loop, sensor, disturbance, wsig, wdt)
    pk = M.pack(sp, sc, sr, run, sens, dist, seed=seed)
    per = tuple(np.ascontiguousarray(a)[None] for a in pk.per_run)
    trace = np.zeros((1, pk.nrec, pk.ncol))
    met = np.zeros((1, pk.nmet))
    run_one(
        backend,
        sp,
        sc,
        sr,
        pk,
        (per[0], per[1], per[2].copy(), per[3], per[4].copy(), per[5].copy(), pk.cfg, pk.shared, *per[6:], trace, met),
    )
    tr, m = tuned_arrays(trace[0], met[0], len(sp.disturbances), sp.nx)
    return SimResult.from_kernel(tr, m, plant, ctrl, loop, meta or {})
