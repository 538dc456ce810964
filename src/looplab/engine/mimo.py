"""Run the general engine: pack the records of :mod:`looplab.engine.system`, call the
loop of :mod:`looplab.engine.mimo_loop` (one run, or a batch over lanes and cores), and
name what comes back.

The loop is bound per (plant, controller, reference) kernels with
:func:`looplab.core.kernel.bound`, so a new process loads the compiled loop from numba's disk
cache instead of compiling it again. The same seed gives the same bits on every backend
and in every lane.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, TypeAlias, TypedDict, cast

import numpy as np

from ..core.arrays import F64, U64
from ..core.kernel import (
    Binding,
    KernelFn,
    announce_compile,
    bound,
    check_user_functions,
    compiled_for,
    has_user_functions,
    is_cached,
    is_kernel,
)
from ..core.pcg64 import Seed, pcg64_state, quiet
from . import integrators as I
from . import mimo_loop as K
from .system import Disturbances, Run, Sensors, SystemController, SystemPlant, SystemReference

if TYPE_CHECKING:
    import pandas as pd  # no type stubs here: its DataFrame is Any to mypy
    from matplotlib.figure import Figure

BACKENDS = ("python", "numba")
#: what a single run may ask for: a backend, or "auto" (:mod:`looplab.engine.auto`: compiled
#: where the disk cache holds the loop, else interpreted for a small run); a batch takes
#: "auto" as "numba"
CHOICES = ("auto", *BACKENDS)
#: the integrator kernel of each method (index of integrators.METHODS)
INTEGRATORS = {
    I.M_EULER: I.euler_lanes,
    I.M_RK4: I.rk4_lanes,
    I.M_ROS: I.rosenbrock_lanes,
    I.M_DISCRETE: I.discrete_lanes,
}
#: runs interleaved per core in a compiled batch (see looplab.engine.mimo_loop)
LANES = 8


def process_seed(seed: Seed) -> np.random.SeedSequence:
    """The seed of a run's process-noise stream: the first child of ``SeedSequence(seed)``
    (the sensor stream is ``default_rng(seed)`` itself)."""
    return np.random.SeedSequence(seed).spawn(1)[0]


def _process_stream(seed: Seed, wq: np.ndarray) -> U64:
    """The process-noise stream's state: :func:`process_seed`'s; zeros for a run without
    white process noise, which never draws from it (~40 us of seeding saved per run)."""
    if not np.any(wq > 0.0):
        return np.zeros(4, dtype=np.uint64)
    return pcg64_state(process_seed(seed))


#: a run's own arrays: ``pp, cp, cs, rp, rs, x, win, wsig, wq`` and its two noise streams
#: ``rng, rng2``, without a lane axis: the loop's per-run record (:data:`K.Runs`, indices
#: ``K.R_*``) less ``trace, met``
PerRun: TypeAlias = tuple[F64, F64, F64, F64, F64, F64, F64, F64, F64, U64, U64]


@dataclass
class Packed:
    """One run's configuration and per-run arrays, as the loop takes them."""

    key: tuple[object, ...]
    cfg: F64
    shared: K.Shared  # src, dly, brk, odl, umin, umax, sig, quant, ylim, jacobian groups, vsrc
    per_run: PerRun  # pp, cp, cs, rp, rs, x, win, wsig, wq, rng, rng2
    nrec: int
    ncol: int
    nmet: int


#: an output with a reference of its own whose measurement gets this many times the
#: reference's scale (its largest |level| or its range; the output's starting value if that is
#: larger) away from zero has diverged, where the plant declares no bound of its own
#: (``SystemPlant.y_limit``): a loop of the wrong sign, say, stops as "diverged" and says when,
#: rather than running on to an IAE of 1e7 with status ok
DIVERGENCE_SPAN_FACTOR = 10.0


def divergence_limits(plant: SystemPlant, ref: SystemReference) -> np.ndarray:
    """Each output's bound on its measurement: the plant's ``y_limit``, else (an output with a
    reference of its own, ``ref.span``) :data:`DIVERGENCE_SPAN_FACTOR` times the larger of the
    reference's scale and the output's starting value; else none (inf)."""
    lim = np.array(plant.y_limit, dtype=float)
    if len(ref.span) != len(lim):
        return lim
    y0 = np.zeros(len(lim))
    try:  # the output at the initial state, the commands at zero (the kernel as written)
        plant.output(plant.x0.copy(), np.zeros(len(plant.channels) * (2 if plant.input_rates else 1)), plant.params, y0)
    except Exception:  # noqa: BLE001 - a kernel that cannot run interpreted here: no default bound
        return lim
    for i, span in enumerate(ref.span):
        if math.isinf(lim[i]) and span > 0 and math.isfinite(y0[i]):
            lim[i] = DIVERGENCE_SPAN_FACTOR * max(span, abs(float(y0[i])))
    return lim


def _pow2(n: int) -> int:
    r = 1
    while r < n:
        r *= 2
    return r


def pack(
    plant: SystemPlant,
    ctrl: SystemController,
    ref: SystemReference,
    run: Run,
    sensors: Sensors = Sensors(),
    dist: Disturbances = Disturbances(),
    seed: Seed = 0,
) -> Packed:
    """Check that the records fit together and pack them (errors name the field)."""
    Ts = ctrl.Ts
    if ref.Ts and abs(ref.Ts - Ts) > 1e-12 * Ts:
        raise ValueError(f"reference {ref.name!r}: discretised for Ts={ref.Ts!r}, the controller's period is {Ts!r}")
    n = int(math.floor(run.duration / Ts + 1e-9))
    if n < 1:
        raise ValueError(f"duration={run.duration!r}: shorter than one controller period Ts={Ts!r}")
    ny, nu, nw = len(plant.outputs), len(plant.inputs), len(plant.disturbances)
    nsub, method = run.substeps, float(I.METHODS.index(run.integrator))
    if plant.kind == "discrete":
        q = Ts / plant.sample_time
        if abs(q - round(q)) > 1e-9 * max(1.0, q) or round(q) < 1:
            raise ValueError(f"Ts={Ts!r}: must be a whole multiple of the plant's sample time {plant.sample_time!r}")
        nsub, method = int(round(q)), I.M_DISCRETE
        for i, (_, d) in enumerate(plant.channels):
            qd = d / plant.sample_time
            if abs(qd - round(qd)) > 1e-9 * max(1.0, qd):
                raise ValueError(
                    f"channel {plant.channel_names[i]}: dead time {d!r} is not a whole number of the "
                    f"discrete plant's samples ({plant.sample_time!r})"
                )
    odl = np.zeros(ny)
    for i, d in enumerate(plant.output_delay):
        q = d / Ts
        if abs(q - round(q)) > 1e-9 * max(1.0, q):
            raise ValueError(
                f"output_delay of {plant.outputs[i]}: {d!r} is not a whole number of controller periods "
                f"(Ts={Ts!r}); fold it into the input channels for a fractional delay"
            )
        odl[i] = round(q)
    src = np.array([c[0] for c in plant.channels], dtype=np.int64)
    dly = np.array([c[1] for c in plant.channels], dtype=float)
    # channels whose dead time is not whole periods, by their switching offset in a period
    off = [float(d - Ts * math.floor(d / Ts + 1e-9)) for d in dly]
    brk = np.array(
        sorted((c for c in range(len(dly)) if 1e-9 * Ts < off[c] < Ts * (1 - 1e-9)), key=lambda c: off[c]),
        dtype=np.int64,
    )
    nring = _pow2(int(math.floor(float(dly.max(initial=0.0)) / Ts)) + 3)
    sig, quant = sensors.vectors(ny)
    cfg = np.zeros(K.N_CFG)
    cfg[K.C_TS] = Ts
    cfg[K.C_NSUB] = nsub
    cfg[K.C_METHOD] = method
    cfg[K.C_NCTRL] = n
    cfg[K.C_KSTART] = int(math.ceil(run.t_control / Ts - 1e-9))
    cfg[K.C_NOVER] = sensors.oversample
    t0, t1 = run.metric_window if run.metric_window is not None else (run.t_control, run.duration)
    cfg[K.C_M0], cfg[K.C_M1] = t0, t1
    cfg[K.C_DECIM] = run.decimate
    cfg[K.C_XLIM] = run.x_limit
    cfg[K.C_WDT] = dist.signal_dt
    cfg[K.C_NRING] = nring
    cfg[K.C_JEVERY] = run.jacobian_every
    cfg[K.C_RATES] = 1.0 if plant.input_rates else 0.0
    if not (math.isfinite(dist.signal_dt) and dist.signal_dt > 0):
        raise ValueError(f"signal_dt={dist.signal_dt!r}: the disturbance grid step must be > 0")
    win = np.zeros((len(dist.windows), 4))
    for i, w in enumerate(dist.windows):
        if len(w) != 4:
            raise ValueError(f"disturbance window {w!r}: need (t_on, t_off, value, input name)")
        if w[3] not in plant.disturbances:
            raise ValueError(
                f"disturbance window: {w[3]!r} is not a disturbance input of {plant.name} "
                f"(allowed: {', '.join(plant.disturbances) or 'none'})"
            )
        win[i] = (float(w[0]), float(w[1]), float(w[2]), plant.disturbances.index(w[3]))
    if not np.isfinite(win).all():
        raise ValueError("disturbance windows: values must be finite")
    wq = np.zeros(nw)
    for name, q in dict(dist.noise).items():
        if name not in plant.disturbances:
            raise ValueError(
                f"disturbance noise: {name!r} is not a disturbance input of {plant.name} "
                f"(allowed: {', '.join(plant.disturbances) or 'none'})"
            )
        if not (math.isfinite(q) and q >= 0):
            raise ValueError(f"disturbance noise {name}={q!r}: the intensity must be >= 0")
        wq[plant.disturbances.index(name)] = q
    if dist.signal is None:
        wsig = np.zeros((0, nw))
    else:
        wsig = np.ascontiguousarray(dist.signal, dtype=float).reshape(len(dist.signal), -1)
        if wsig.shape[1] != nw:
            raise ValueError(f"disturbance signal: {wsig.shape[1]} columns for {nw} disturbance inputs")
        if not np.isfinite(wsig).all():
            raise ValueError("disturbance signal: NaN or infinite values are not allowed")
    clash = set(ctrl.traced) & set(_columns(plant)[0])
    if clash:
        raise ValueError(f"traced {', '.join(sorted(clash))}: the plant has signals of that name; rename them")
    ncol = 1 + 6 * ny + nu + len(src) + nw + plant.nx + len(ctrl.traced)
    nrec = (n + run.decimate - 1) // run.decimate if run.record else 0
    nmet = K.N_MHEAD + K.N_MOUT * ny + K.N_MIN * nu
    shared = (
        src,
        dly,
        brk,
        odl,
        np.maximum(np.array(plant.u_min), -1e300),
        np.minimum(np.array(plant.u_max), 1e300),
        sig,
        quant,
        divergence_limits(plant, ref),
        # ROS2's column groups of the plant's Jacobian pattern (empty: column by column)
        I.jacobian_groups(plant.jacobian_pattern)
        if plant.jacobian_pattern is not None and run.integrator == "rosenbrock"
        else np.zeros(0, dtype=np.int64),
        sensors.velocity_sources(plant),
    )
    per_run = (
        plant.params,
        ctrl.params,
        ctrl.state0,
        ref.params,
        ref.state0,
        plant.x0,
        win,
        wsig,
        wq,
        pcg64_state(seed),
        _process_stream(seed, wq),
    )
    key = (
        plant.deriv,
        plant.output,
        ctrl.step,
        ref.kernel,
        cfg.tobytes(),
        tuple(a.tobytes() for a in shared),
        tuple(np.shape(a) for a in per_run),
        nrec,
        ncol,
    )
    return Packed(key, cfg, shared, per_run, nrec, ncol, nmet)


class Sizes(TypedDict):
    """The constants a loop is bound with (:func:`sizes`)."""

    nx: int
    ny: int
    nu: int
    nc: int
    nw: int
    nb: int
    driven: bool
    odelay: bool
    rates: bool


def sizes(p: Packed, per_run: Sequence[np.ndarray] | None = None) -> Sizes:
    """The constants the loop is bound with (:func:`looplab.engine.mimo_loop.mimo_loop`):
    the signals' sizes, the fractional channels, whether a disturbance input is driven (in
    any of the runs ``per_run``, stacked; default: this one) and whether an output has a
    dead time."""
    src, brk, odl = p.shared[K.S_SRC], p.shared[K.S_BRK], p.shared[K.S_ODL]
    per = per_run if per_run is not None else p.per_run
    win, wsig, wq = per[K.R_WIN], per[K.R_WSIG], per[K.R_WQ]
    return {
        "nx": int(np.shape(p.per_run[K.R_X])[-1]),
        "ny": int(odl.shape[0]),
        "nu": int(p.shared[K.S_UMIN].shape[0]),
        "nc": int(src.shape[0]),
        "nw": int(np.shape(wq)[-1]),
        "nb": int(brk.shape[0]),
        "driven": bool(np.shape(win)[-2] > 0 or np.shape(wsig)[-2] > 0 or np.any(np.asarray(wq) > 0.0)),
        "odelay": bool(np.any(odl > 0)),
        "rates": bool(p.cfg[K.C_RATES] > 0.0),
    }


def _binding(
    plant: SystemPlant,
    ctrl: SystemController,
    ref: SystemReference,
    method: float,
    consts: Sizes,
) -> tuple[KernelFn, dict[str, Binding]]:
    """``(fn, kernels)``: the loop kernel and what :func:`_loop` binds it with
    (``bound(fn, backend, **kernels)``; :func:`looplab.core.kernel.is_cached` of them says
    whether the compiled loop is on disk)."""
    # (a batch runs this loop too: BatchOver)
    fn: KernelFn = K.run_lanes
    integ = INTEGRATORS[method]
    if _SHARED:  # nb, driven and the explicit method then run-time values (shared_bindings)
        fn = K.run_lanes_shared
        consts = cast(Sizes, {k: v for k, v in consts.items() if k not in ("nb", "driven")})
        if method in (I.M_EULER, I.M_RK4):
            integ = I.explicit_lanes
    kw: dict[str, Binding] = dict(
        integ=integ,
        deriv=plant.deriv,
        output=plant.output,
        ctrl=ctrl.step,
        reference=ref.kernel,
        **cast("dict[str, Binding]", consts),  # (a Sizes: its values are ints and bools)
    )
    return fn, kw


def _loop(
    backend: str,
    plant: SystemPlant,
    ctrl: SystemController,
    ref: SystemReference,
    method: float,
    batch: bool,
    consts: Sizes,
) -> KernelFn:
    """The bound loop: the kernels and the constants of :func:`sizes` fixed (a compiled
    loop per set, each loaded from the disk cache after its first compile)."""
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r}: allowed {', '.join(BACKENDS)}")
    kernels = (plant.deriv, plant.output, ctrl.step, ref.kernel)
    # bound() keys its bindings by every kernel and constant (a few us per call); a run's
    # Python set-up is ~35 us, so the hit is looked up here by the kernels' ids first
    # (kernels stay registered, so their ids stay theirs)
    key = (batch, backend, method, _SHARED, *(id(k) for k in kernels), *consts.values())
    hit = _LOOPS.get(key)
    if hit is not None:
        return hit
    if batch:
        out: KernelFn = BatchOver(_loop(backend, plant, ctrl, ref, method, False, consts), backend)
        if all(is_kernel(k) for k in kernels):
            _LOOPS[key] = out
        return out
    fn, kw = _binding(plant, ctrl, ref, method, consts)
    users = (plant.deriv, plant.output)
    if backend == "numba" and has_user_functions(users) and not is_cached(fn, kw):
        check_user_functions(users)  # a second, not the loop's compile, to say why
    out = bound(fn, backend, **kw)
    if backend == "python" and PYTHON_LOOP_HOOK is not None:
        out = PYTHON_LOOP_HOOK(fn, kw, out)  # a study's "auto" records what it would compile
    if backend == "numba":
        announce_compile(fn, kw, f"the simulation loop of {plant.name} under {ctrl.name}")
    if all(is_kernel(k) for k in kernels):
        _LOOPS[key] = out
    return out


class BatchOver:
    """A batch of the bound single-run loop ``loop``: ``batch(lanes, runs, cfg, shared)`` runs
    :func:`looplab.engine.mimo_loop.run_batch_over` with it. On ``"numba"`` that kernel is
    compiled once per record types (:func:`looplab.core.kernel.compiled_for`, in the disk cache)
    and takes ``loop`` as numba's first-class function type, so it calls the single run's
    compiled code: no batch binding per plant, controller and feature set (each was 4-11 CPU s
    of LLVM over the relinked loop, docs/performance.md)."""

    def __init__(self, loop: KernelFn, backend: str) -> None:
        self.loop = loop
        self.backend = backend
        self._kernels: dict[tuple[object, ...], Any] = {}  # numba's record types -> the compiled batch

    def _kernel(self, runs: K.Runs, cfg: F64, shared: K.Shared) -> Any:  # Any: a numba dispatcher
        import numba

        tys = (numba.typeof(runs), numba.typeof(cfg), numba.typeof(shared))  # type: ignore[no-untyped-call]  # (numba's typeof is unannotated)
        hit = self._kernels.get(tys)
        if hit is None:
            from numba import types

            # the loop first, alone (or from the disk cache): compiled inside the batch's
            # compile, its peak adds to the batch's (a 10^4-run batch from an empty cache
            # peaked at 311 MB that way, 292 MB this way: benchmarks/run.py --only batch_1e4_rss)
            compile_loop = getattr(self.loop, "compile", None)  # (none under NUMBA_DISABLE_JIT)
            if compile_loop is not None:
                compile_loop(tys)
            sig = types.void(types.FunctionType(types.void(*tys)), types.int64, *tys)
            hit = self._kernels[tys] = compiled_for(K.run_batch_over, sig)
        return hit

    def __call__(self, lanes: int, runs: K.Runs, cfg: F64, shared: K.Shared) -> None:
        if self.backend == "python":
            K.run_batch_over(self.loop, lanes, runs, cfg, shared)
        else:
            self._kernel(runs, cfg, shared)(self.loop, lanes, runs, cfg, shared)

    @property
    def stats(self) -> Any:  # Any: numba's own stats record, summed over the compiled batches
        """Whether this process compiled its batch kernels or loaded them from the disk cache
        (numba's ``stats``, summed over the record types it ran); the loop's: ``.loop.stats``."""
        from collections import Counter
        from types import SimpleNamespace

        parts = list(self._kernels.values())
        return SimpleNamespace(
            cache_hits=sum((Counter(d.stats.cache_hits) for d in parts), Counter()),
            cache_misses=sum((Counter(d.stats.cache_misses) for d in parts), Counter()),
        )


_LOOPS: dict[tuple[object, ...], KernelFn] = {}
#: whether loops are bound with the fractional channels and the driven inputs as run-time
#: values (:func:`shared_bindings`)
_SHARED = False


@contextmanager
def shared_bindings() -> Iterator[None]:
    """Within it, one compiled loop per plant, controller and reference serves runs with and
    without fractional dead times and driven disturbance inputs
    (:func:`looplab.engine.mimo_loop.run_lanes_shared`: ``nb`` and ``driven`` read at run
    time), and under explicit Euler and RK4 alike
    (:func:`looplab.engine.integrators.explicit_lanes`: the method read at run time), where
    outside each combination is a loop of its own with those features compiled in or out.
    For a study that runs several combinations (the flagship's: Fig. 12's torque input,
    Fig. 16's dead-time grid, the paper's Euler): fewer compiles, each dearer (docs/performance.md). The
    same bits either way; the warm speed within 1 % (3 % for a run with a fractional dead time,
    measured on the flagship). Not thread-safe: it sets this process's binding mode."""
    global _SHARED
    before, _SHARED = _SHARED, True
    try:
        yield
    finally:
        _SHARED = before


#: ``hook(fn, kernels, loop) -> loop`` for each new interpreted loop (set by a study's "auto",
#: :func:`looplab.engine.auto.begin_study`, which records the bindings the run makes); None: none
PYTHON_LOOP_HOOK: Callable[[KernelFn, dict[str, Binding], KernelFn], KernelFn] | None = None


def loop_for(
    backend: str,
    plant: SystemPlant,
    ctrl: SystemController,
    ref: SystemReference,
    run: Run,
    sensors: Sensors = Sensors(),
    dist: Disturbances = Disturbances(),
    batch: bool = False,
) -> KernelFn:
    """The bound loop (``batch``: the parallel batch kernel) that runs these records: on
    ``"numba"`` a numba dispatcher, whose ``stats`` say whether this process compiled it or
    loaded it from the disk cache."""
    pk = pack(plant, ctrl, ref, run, sensors, dist)
    return _loop(backend, plant, ctrl, ref, pk.cfg[K.C_METHOD], batch, sizes(pk))


def _call(fn: KernelFn, backend: str, args: tuple[Any, ...]) -> Any:  # Any: the loop's own result
    if backend == "python":
        with quiet():  # the noise stream's modular arithmetic (see looplab.core.pcg64)
            return fn(*args)
    return fn(*args)


@dataclass
class SystemResult:
    """One closed-loop run of the general engine (python-control's ``TimeResponseData``
    conventions: ``time``, ``outputs``, ``inputs``, ``states``, ``to_pandas()``).

    Attributes
    ----------
    time : ndarray
        Controller ticks recorded: ``k Ts`` for the periods ``k = 0, decimate, ...`` up to
        the last period ``n - 1`` (``n = floor(duration / Ts)``). Each row holds what the
        controller saw at the start of its period (so the states there are the states at
        ``k Ts``); the plant is then integrated over the period, so a run ends at ``n Ts``,
        one period after its last record: that end is :attr:`final_state`.
    signals : dict
        Named traces: each output ``y`` (true), ``y_meas``, ``y_ref``; each command
        input; each plant input channel (after its dead time); each disturbance input;
        each state.
    metrics : dict
        ``status`` (``"ok"``, ``"diverged"``: a state or output left its limits, or
        ``"bad_command"``: the controller returned NaN or inf), ``t_stop``, ``iae``
        (sum over outputs), and per output ``{iae, ise, itae, max_abs_error, iae_control}`` under
        ``"outputs"`` (the four over the metric window; ``iae_control`` over every period
        after control starts), per input ``{saturated_fraction, total_variation}`` under
        ``"inputs"``.
    units : dict
        Unit of each signal (``""`` when the plant does not say).
    final_time : float
        When the run ended: ``n Ts`` for a run that went to its end, else the time it
        stopped (``metrics["t_stop"]``).
    final_state : dict
        The plant state at ``final_time``, by the plant's state names: after the last
        period's integration (a stopped run: the state it stopped in, not integrated further).
    final_controller_state : ndarray
        The controller's state vector at ``final_time`` (after its last step); its leading
        entries are the ``traced`` ones, named in :attr:`final_controller`.
    """

    time: np.ndarray
    signals: dict[str, np.ndarray]
    metrics: dict[str, Any]  # nested, as the docstring says (numbers, None, strings, dicts of them)
    meta: dict[str, Any] = field(default_factory=dict)  # whatever the caller records with the run
    output_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    state_names: tuple[str, ...] = ()
    units: dict[str, str] = field(default_factory=dict)
    final_time: float = math.nan
    final_state: dict[str, float] = field(default_factory=dict)
    final_controller_state: np.ndarray = field(default_factory=lambda: np.zeros(0))
    controller_state_names: tuple[str, ...] = ()

    @property
    def final_controller(self) -> dict[str, float]:
        """The controller's named (``traced``) states at ``final_time``."""
        return {n: float(self.final_controller_state[j]) for j, n in enumerate(self.controller_state_names)}

    @property
    def outputs(self) -> np.ndarray:
        return np.vstack([self.signals[n] for n in self.output_names])

    @property
    def inputs(self) -> np.ndarray:
        return np.vstack([self.signals[n] for n in self.input_names])

    @property
    def states(self) -> np.ndarray:
        return np.vstack([self.signals[n] for n in self.state_names])

    @property
    def status(self) -> str:
        status: str = self.metrics["status"]
        return status

    def __getitem__(self, name: str) -> np.ndarray:
        return self.time if name in ("t", "time") else self.signals[name]

    def to_pandas(self) -> pd.DataFrame:
        """A DataFrame indexed by time; ``df.attrs["units"]`` maps each column to its unit."""
        import pandas as pd

        df = pd.DataFrame({"time": self.time, **self.signals}).set_index("time")
        df.attrs["units"] = {k: self.units.get(k, "") for k in ["time", *self.signals]}
        return df

    def step_metrics(self, band: float = 0.02) -> dict[str, dict[str, Any]]:
        """Per output: rise and settling time, overshoot, undershoot and steady-state error
        of every step its reference declares after control starts
        (:mod:`looplab.analysis.step_metrics`, python-control's definitions) and the worst of
        them (``summary``); times in the plant's time unit."""
        from .step_info import declares_start_step, response_steps, step_summary

        scenario = self.meta.get("scenario") or {}
        t0 = float(scenario.get("t_control", 0.0) or 0.0)
        k = int(np.searchsorted(self.time, t0 - 1e-9))
        out: dict[str, dict[str, Any]] = {}
        for n in self.output_names:
            # only the steps the scenario declares: not the start of control, not a disturbance
            start = declares_start_step(scenario.get("reference"), n, t0)
            steps = response_steps(
                self.time[k:], self.signals[n][k:], self.signals[f"{n}_ref"][k:], band=band, start_is_step=start
            )
            out[n] = {"unit": self.units.get(n, ""), "steps": steps, "summary": step_summary(steps)}
        return out

    def plot(self, title: str | None = None) -> Figure:
        """Outputs with their references and measurements above, commands below; labelled
        axes with units, the legends beside the axes (they hide no trace), the title naming
        plant, controller and its parameters. Returns the figure."""
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(2, 1, sharex=True, figsize=(9, 5.5))
        for n in self.output_names:
            (line,) = axes[0].plot(self.time, self.signals[n], lw=1.2, label=n)
            axes[0].plot(
                self.time, self.signals[f"{n}_ref"], lw=0.9, ls="--", color=line.get_color(), label=f"{n} reference"
            )
        for n in self.input_names:
            u = self.units.get(n, "")
            axes[1].step(self.time, self.signals[n], where="post", lw=0.9, label=n + (f" [{u}]" if u else ""))

        def label(names: Sequence[str]) -> str:
            us = sorted({self.units.get(n, "") for n in names} - {""})
            return f" [{', '.join(us)}]" if us else ""

        # "output [deg]" for one signal, "outputs [mol %]" for several
        axes[0].set_ylabel(("output" if len(self.output_names) == 1 else "outputs") + label(self.output_names))
        axes[1].set_ylabel(("command" if len(self.input_names) == 1 else "commands") + label(self.input_names))
        axes[1].set_xlabel(f"time [{self.units.get('time', 's')}]")
        for ax in axes:
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
            ax.grid(alpha=0.3)
        axes[0].set_title(title or self.title(), fontsize=10)
        fig.tight_layout()
        return fig

    def title(self) -> str:
        """``plant under controller, its parameters, Ts, seed`` for a figure."""
        m = self.meta

        def fmt(v: object) -> str:
            if isinstance(v, (list, tuple)):
                return "(" + ", ".join(fmt(x) for x in v) + ")"
            return f"{v:.4g}" if isinstance(v, float) else str(v)

        def idle(k: str, v: object) -> bool:  # a derivative gain or filter of 0, a set-point weight of 1: not news
            vals = v if isinstance(v, (list, tuple)) else [v]
            return all(isinstance(x, (int, float)) and x == (1.0 if k == "b" else 0.0) for x in vals)

        skip = {"plant", "controller", "Ts", "scenario", "seed"}
        params = ", ".join(
            f"{k} = {fmt(v)}" for k, v in m.items() if k not in skip and not isinstance(v, dict) and not idle(k, v)
        )
        tu = self.units.get("time", "s")
        text = (
            f"{m.get('plant', 'plant')} under {m.get('controller', 'controller')}"
            + (f" ({params})" if params else "")
            + (f", Ts = {m['Ts']:g} {tu}" if "Ts" in m else "")
            + (f", seed {m['seed']}" if m.get("seed") is not None else "")
        )
        import textwrap

        return "\n".join(textwrap.wrap(text, 100))


def _metrics(met: np.ndarray, plant: SystemPlant) -> dict[str, Any]:
    status = {K.STATUS_OK: "ok", K.STATUS_DIVERGED: "diverged", K.STATUS_BAD_COMMAND: "bad_command"}[
        float(met[K.MH_STATUS])
    ]
    ok = status == "ok"
    outs = {}
    for i, n in enumerate(plant.outputs):
        b = K.N_MHEAD + K.N_MOUT * i
        outs[n] = {
            k: (float(met[b + j]) if ok else None)
            for j, k in enumerate(("iae", "ise", "itae", "max_abs_error", "iae_control"))
        }
    ins = {}
    mu = K.N_MHEAD + K.N_MOUT * len(plant.outputs)
    for j, n in enumerate(plant.inputs):
        b = mu + K.N_MIN * j
        ins[n] = {"saturated_fraction": float(met[b + K.MI_SAT]), "total_variation": float(met[b + K.MI_TV])}
    total = sum(float(v["iae"] or 0.0) for v in outs.values()) if ok else None
    return {"status": status, "t_stop": float(met[K.MH_TSTOP]), "iae": total, "outputs": outs, "inputs": ins}


def _result(
    trace: F64,
    met: F64,
    plant: SystemPlant,
    ctrl: SystemController,
    meta: Mapping[str, Any],
    x: F64,
    cs: F64,
) -> SystemResult:
    """Name what one run's arrays hold: its trace rows, metrics, final plant state ``x``
    and final controller state ``cs`` (the loop integrates and steps them in place)."""
    nrec = int(met[K.MH_NREC])
    tr = trace[:nrec]
    cols, units = _columns(plant)
    sig = {c: tr[:, i].copy() for c, i in cols.items()}
    first = tr.shape[1] - len(ctrl.traced)  # the controller's traced states come last
    sig.update({c: tr[:, first + j].copy() for j, c in enumerate(ctrl.traced)})
    info = {"plant": plant.name, "controller": ctrl.name, "Ts": ctrl.Ts, **ctrl.info, **meta}
    return SystemResult(
        tr[:, 0].copy(),
        sig,
        _metrics(met, plant),
        info,
        plant.outputs,
        plant.inputs,
        plant.states,
        dict(units),
        float(met[K.MH_TSTOP]),
        {n: float(x[i]) for i, n in enumerate(plant.states)},
        np.array(cs, dtype=float),
        ctrl.traced,
    )


_COLUMNS: dict[int, tuple[SystemPlant, dict[str, int], dict[str, str]]] = {}


def _columns(plant: SystemPlant) -> tuple[dict[str, int], dict[str, str]]:
    """Trace column of each named signal, and the units (worked out once per plant)."""
    hit = _COLUMNS.get(id(plant))
    if hit is not None and hit[0] is plant:
        return hit[1], hit[2]
    cols: list[str] = []
    cols += [f"{n}_ref" for n in plant.outputs]
    cols += list(plant.outputs)
    cols += [f"{n}_meas" for n in plant.outputs]
    cols += [f"{n}_ref_d" for n in plant.outputs]
    cols += [f"{n}_ref_dd" for n in plant.outputs]
    cols += [f"{n}_meas_rate" for n in plant.outputs]
    cols += list(plant.inputs)
    cols += list(plant.channel_names)
    cols += list(plant.disturbances)
    cols += list(plant.states)
    index: dict[str, int] = {}
    for i, c in enumerate(cols):
        if c not in index:  # a state that is also an output keeps the output's trace
            index[c] = 1 + i
    units = {"time": plant.units.get("time", "s")}
    for n in plant.outputs:
        u = plant.unit(n)
        units.update({n: u, f"{n}_ref": u, f"{n}_meas": u})
        tu = plant.units.get("time", "s")
        units.update({f"{n}_ref_d": f"{u}/{tu}", f"{n}_ref_dd": f"{u}/{tu}^2", f"{n}_meas_rate": f"{u}/{tu}"})
    for n in plant.inputs:
        units[n] = plant.unit(n)
    for c, (j, _) in zip(plant.channel_names, plant.channels):
        units[c] = plant.unit(plant.inputs[j])
    for n in plant.disturbances + plant.states:
        units[n] = plant.unit(n)
    if len(_COLUMNS) > 256:
        _COLUMNS.clear()
    _COLUMNS[id(plant)] = (plant, index, units)  # the plant kept: its id stays its own
    return index, units


_PACKED: dict[tuple[object, ...], tuple[tuple[object, ...], Packed]] = {}


def _packed(
    plant: SystemPlant,
    ctrl: SystemController,
    ref: SystemReference,
    run: Run,
    sensors: Sensors,
    dist: Disturbances,
    seed: Seed,
) -> Packed:
    """:func:`pack`, its checks and packing done once per set of records: a run of the same
    records with another seed differs in its two noise streams only (as in the batch). The
    records are kept with the entry, so their ids stay theirs while it lives."""
    key = (id(plant), id(ctrl), id(ref), run, id(sensors), id(dist))
    try:
        hit = _PACKED.get(key)
    except TypeError:  # a run record with an unhashable field: pack it as it is
        return pack(plant, ctrl, ref, run, sensors, dist, seed)
    if hit is None or not all(a is b for a, b in zip(hit[0], (plant, ctrl, ref, sensors, dist))):
        if len(_PACKED) > 64:
            _PACKED.clear()
        hit = _PACKED[key] = ((plant, ctrl, ref, sensors, dist), pack(plant, ctrl, ref, run, sensors, dist, 0))
    base = hit[1]
    return _reseeded(base, seed)


def _reseeded(base: Packed, seed: Seed) -> Packed:
    """``base`` with the two noise streams of ``seed`` (the last members of its per-run arrays)."""
    streams = (pcg64_state(seed), _process_stream(seed, base.per_run[K.R_WQ]))
    return Packed(base.key, base.cfg, base.shared, base.per_run[: K.R_RNG] + streams, base.nrec, base.ncol, base.nmet)


def simulate_system(
    plant: SystemPlant,
    ctrl: SystemController,
    ref: SystemReference,
    run: Run,
    sensors: Sensors = Sensors(),
    dist: Disturbances = Disturbances(),
    seed: Seed = 0,
    backend: str = "numba",
    meta: dict[str, Any] | None = None,
) -> SystemResult:
    """Simulate one closed loop of the general engine.

    Parameters
    ----------
    plant, ctrl, ref, run, sensors, dist
        The records of :mod:`looplab.engine.system`.
    seed : int or None
        Selects the sensor noise (numpy's ``default_rng(seed)`` stream) and the process
        noise (:func:`process_seed`); the same seed gives the same bits on every backend.
    backend : str
        ``"numba"`` (compiled; loaded from the disk cache after the first call),
        ``"python"`` (the same kernels interpreted) or ``"auto"`` (compiled where the disk
        cache holds the loop, else interpreted for a small run, the loop then compiled in the
        background for the next process: :mod:`looplab.engine.auto`; the same bits).
        :func:`looplab.engine.auto.last_backend` says which ran.

    Returns
    -------
    SystemResult
    """
    from .auto import run_one

    pk = _packed(plant, ctrl, ref, run, sensors, dist, seed)
    runs = one_run_record(pk)
    run_one(backend, plant, ctrl, ref, pk, (runs, pk.cfg, pk.shared))
    return _result(runs[K.R_TRACE][0], runs[K.R_MET][0], plant, ctrl, meta or {}, runs[K.R_X][0], runs[K.R_CS][0])


def one_run_record(pk: Packed, periods: int | None = None, copied: Sequence[int] = (K.R_CS, K.R_RS, K.R_X)) -> K.Runs:
    """The loop's per-run record of the single run ``pk`` (one lane): its arrays, the members
    ``copied`` copies (by default the states the loop advances in place; the noise streams
    it advances too are ``pk``'s own, fresh per run: :func:`_packed`), and a trace and metrics
    of its own. ``periods``: a trace of at most that many rows (a trial of the first periods)."""
    per = [np.ascontiguousarray(a)[None] for a in pk.per_run]
    for i in copied:
        per[i] = per[i].copy()
    rows = pk.nrec if periods is None else (min(pk.nrec, periods) if pk.nrec else 0)
    trace, met = np.zeros((1, rows, pk.ncol)), np.zeros((1, pk.nmet))
    return cast("K.Runs", (*per, trace, met))


Job: TypeAlias = tuple[Any, ...]  # (plant, ctrl, ref, run, sensors, dist, seed): checked as it is unpacked


#: seconds of work per call of the compiled batch (a stack is run in chunks of about this
#: long: between two calls a Ctrl-C is seen and a progress bar moves; lanes are independent,
#: so the chunks change no number)
CHUNK_S = 0.4


def _chunk_unit(backend: str, lanes: int) -> int:
    """Runs that keep every core busy once: ``lanes`` per thread (1 interpreted)."""
    if backend == "python":
        return 1
    import numba

    return int(lanes) * int(numba.get_num_threads())


def _batch_groups(
    jobs: Sequence[Job], backend: str, record: bool, lanes: int, chunk: int | None = None
) -> Iterator[tuple[list[int], F64, F64, np.ndarray, np.ndarray]]:
    """Pack ``jobs``, stack the jobs of one structure and run each stack ``lanes`` at a time;
    yields per chunk of a stack ``(idx, trace, met, x, cs)``: the jobs' indices and their rows
    of traces, metrics, final plant states and final controller states. A stack runs in
    chunks of ``chunk`` runs, or (None) of about :data:`CHUNK_S` seconds each (measured as it
    goes, whole multiples of the runs that fill every core's lanes); the numbers do not
    depend on it."""
    if chunk is not None and not (isinstance(chunk, (int, np.integer)) and not isinstance(chunk, bool) and chunk >= 1):
        raise ValueError(f"chunk={chunk!r}: must be a whole number >= 1")
    if backend == "auto":  # a batch compiles: interpreted, its runs would take minutes
        backend = "numba"
    if not (isinstance(lanes, (int, np.integer)) and not isinstance(lanes, bool) and 1 <= lanes <= 64):
        raise ValueError(f"lanes={lanes!r}: must be a whole number from 1 to 64")
    packed = []
    # jobs that share their records differ in the seed alone: pack the records once (the
    # jobs list keeps them alive, so their ids stay unique for the call)
    templates: dict[tuple[int, ...], Packed] = {}
    for j in jobs:
        if len(j) != 7:
            raise ValueError(f"job: need (plant, ctrl, ref, run, sensors, dist, seed), got {len(j)} items")
        plant, ctrl, ref, run, sensors, dist, seed = j
        tkey = tuple(id(v) for v in j[:6])
        base = templates.get(tkey)
        if base is None:
            base = templates[tkey] = pack(
                plant, ctrl, ref, run if record else replace(run, record=False), sensors, dist, 0
            )
        packed.append(_reseeded(base, seed))
    groups: dict[tuple[object, ...], list[int]] = {}
    for i, p in enumerate(packed):
        groups.setdefault(p.key, []).append(i)
    for idx in groups.values():
        p0 = packed[idx[0]]
        plant, ctrl, ref = jobs[idx[0]][:3]
        per = [np.ascontiguousarray(np.stack([packed[i].per_run[a] for i in idx])) for a in range(len(p0.per_run))]
        fn = _loop(backend, plant, ctrl, ref, p0.cfg[K.C_METHOD], True, sizes(p0, per))
        # the controller, reference and plant states (K.R_CS, K.R_RS, K.R_X) are the stacks'
        # own copies: the loop advances them in place to the final states
        trace = np.zeros((len(idx), p0.nrec, p0.ncol))
        met = np.zeros((len(idx), p0.nmet))
        nl = 1 if backend == "python" else int(lanes)
        unit = _chunk_unit(backend, nl)
        n, a = len(idx), 0
        size = int(chunk) if chunk is not None else 2 * unit
        while a < n:
            b = min(n, a + size)
            # row slices of C-contiguous stacks: contiguous views, advanced in place
            runs = (*(v[a:b] for v in per), trace[a:b], met[a:b])
            args = (nl, runs, p0.cfg, p0.shared)
            t = time.perf_counter()
            if backend == "python":
                _call(fn, backend, args)
            else:
                import numba

                # hand out one lane group at a time (as the tuned batch does): a run that stops
                # early, or a core busy with another process, must not leave the other core idle
                # behind a static split
                with numba.parallel_chunksize(1):
                    fn(*args)
            dt = time.perf_counter() - t
            yield idx[a:b], trace[a:b], met[a:b], per[K.R_X][a:b], per[K.R_CS][a:b]
            if chunk is None:  # about CHUNK_S of work next (at most 4x this one: a compile, a load)
                want = (b - a) * CHUNK_S / max(dt, 1e-6)
                size = max(unit, min(4 * size, unit * max(1, int(want // unit))))
            a = b


def run_system_batch(
    jobs: Sequence[Job],
    backend: str = "numba",
    record: bool = False,
    lanes: int = LANES,
    meta: Sequence[dict[str, Any]] | None = None,
    progress: bool | None = None,
    chunk: int | None = None,
) -> list[SystemResult]:
    """Run many closed loops: jobs of one structure are stacked and run ``lanes`` at a
    time on every core. Returns a :class:`SystemResult` per job (with traces when
    ``record``; metrics only otherwise, ``time`` empty). Results do not depend on
    ``lanes``, on how jobs are grouped or on ``chunk`` (runs per call of the compiled loop;
    None: about :data:`CHUNK_S` seconds of work each); each carries its final plant and
    controller states (:attr:`SystemResult.final_state`), as a single run does.
    ``progress``: a tqdm bar over the jobs (True), none (False), or the command line's choice
    (None: :func:`looplab.core.progress.bar`)."""
    from ..core import progress as P

    jobs = [tuple(j) for j in jobs]
    out: list[Any] = [None] * len(jobs)
    bar = P.bar(len(jobs), progress)
    try:
        for idx, trace, met, x, cs in _batch_groups(jobs, backend, record, lanes, chunk):
            for r, i in enumerate(idx):
                pl, ct = jobs[i][0], jobs[i][1]
                out[i] = _result(trace[r], met[r], pl, ct, (meta[i] if meta else {}), x[r], cs[r])
            if bar is not None:
                bar.update(len(idx))
    finally:
        if bar is not None:
            bar.close()
    return out


def run_system_metrics(
    jobs: Sequence[Job],
    backend: str = "numba",
    lanes: int = LANES,
    progress: bool | None = None,
    chunk: int | None = None,
) -> list[dict[str, Any]]:
    """:func:`run_system_batch` without traces, the metrics alone: per job the dict of
    :attr:`SystemResult.metrics` (the same numbers; no result object per job, which a sweep of
    thousands of runs would pay for in Python)."""
    from ..core import progress as P

    jobs = [tuple(j) for j in jobs]
    out: list[Any] = [None] * len(jobs)
    bar = P.bar(len(jobs), progress)
    try:
        for idx, _, met, _, _ in _batch_groups(jobs, backend, False, lanes, chunk):
            for r, i in enumerate(idx):
                out[i] = _metrics(met[r], jobs[i][0])
            if bar is not None:
                bar.update(len(idx))
    finally:
        if bar is not None:
            bar.close()
    return out


def step_convergence(
    plant: SystemPlant,
    ctrl: SystemController,
    ref: SystemReference,
    run: Run,
    sensors: Sensors = Sensors(),
    dist: Disturbances = Disturbances(),
    seed: Seed = 0,
    backend: str = "numba",
    tol: float = 1e-6,
) -> dict[str, Any]:
    """Is the inner step small enough? Runs the loop with ``run.substeps`` inner steps per
    period, then with twice and four times as many, and compares the recorded outputs.

    With ``d1 = max|y(n) - y(2n)|`` and ``d2 = max|y(2n) - y(4n)|``, ``d1 / d2`` estimates
    ``2^p`` (p the integrator's observed order: 4 for RK4, 1 for Euler, 2 for ROS2 on a
    smooth problem) and the error of the run at ``n`` steps is about ``d1 * 2^p / (2^p - 1)``
    (Richardson). The verdict is ``error <= tol * max(1, max|y|)``. White process noise is
    drawn per inner step, so the check runs without it (the sensor noise, drawn per
    period, stays). Discrete plants have no inner step to choose: refused."""
    if plant.kind == "discrete":
        raise ValueError("step_convergence: a discrete plant's step is its sample time")
    quiet_dist = replace(dist, noise={})
    ys = []
    for m in (1, 2, 4):
        r = simulate_system(
            plant,
            ctrl,
            ref,
            replace(run, substeps=run.substeps * m, record=True, decimate=1),
            sensors,
            quiet_dist,
            seed=seed,
            backend=backend,
        )
        if r.status != "ok":
            raise ValueError(
                f"step_convergence: the run with {run.substeps * m} inner steps per period {r.status} "
                f"at t = {r.metrics['t_stop']:g}"
            )
        ys.append(r.outputs)
    d1 = float(np.max(np.abs(ys[0] - ys[1])))
    d2 = float(np.max(np.abs(ys[1] - ys[2])))
    ratio = d1 / d2 if d2 > 0 else math.inf
    p_obs = math.log2(ratio) if 0 < ratio < math.inf else None
    k = 2.0**p_obs if p_obs and p_obs > 0.5 else 2.0
    err = d1 * k / (k - 1.0)
    scale = max(1.0, float(np.max(np.abs(ys[0]))))
    return {
        "substeps": run.substeps,
        "integrator": run.integrator,
        "diff_n_2n": d1,
        "diff_2n_4n": d2,
        "observed_order": p_obs,
        "error_estimate": err,
        "tolerance": tol * scale,
        "ok": err <= tol * scale,
    }
