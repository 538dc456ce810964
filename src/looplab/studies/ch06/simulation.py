"""The chapter-6 loops on looplab's general engine, and the Monte Carlo check of the exact
variances.

The continuous system of :func:`looplab.plants.ch06.model.build_system` runs as the registered
plant ``ch06`` (:func:`looplab.plants.ch06.system.ch06_plant`: the general LTI kernels,
command ``u``, outputs ``z`` and ``y``, the two white noises as the disturbance inputs
``xi_d`` and ``xi_n``); the PID is looplab's own (:func:`~looplab.controllers.pid.pid_step`
with ``PID.standard``), the LQG the :func:`~looplab.controllers.lqg.dss_step`, each behind
the engine's frame signature; the reference is zero. Every seed of every loop runs in one
compiled batch (:func:`looplab.engine.mimo.run_system_batch`: lanes on every core).

White noise of unit intensity is the engine's in-loop process noise
(``Disturbances(noise={"xi_d": 1, "xi_n": 1})``): per inner step ``dt`` and input, one
standard normal of the run's process-noise stream (:func:`looplab.engine.mimo.process_seed`
of the seed), scaled by ``sqrt(q/dt)`` and held over the step. That is a slightly
different process from continuous white noise; its exact effect is
:func:`looplab.engine.lti.zoh_noise_covariance` (a held sample of variance ``q/dt`` per
inner step), so every run is compared both with the variance of the model the engine
integrates (the test: agreement within sampling error) and with the continuous model's
exact variance (the size of the bias). RK4's own error per inner step is of order
``(|lambda| dt)^5 / 120`` (< 1e-6 here).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...analysis.sampled_variance import (
    SampledPlant,
    loop_variance,
    lqg_closed_loop,
    pid_closed_loop,
    sample_variance_sd,
)
from ...controllers.lqg import MVLQG
from ...engine.lti import zoh_noise_covariance
from ...engine.mimo import LANES, run_system_batch, simulate_system
from ...engine.references import steps
from ...engine.system import Disturbances, Run, Sensors, SystemController, SystemPlant
from ...plants.ch06.model import Ch06System
from ...plants.ch06.system import DISTURBANCES, NOISE, ch06_plant, lqg_controller, pid_controller

__all__ = [
    "NOISE",
    "MCSettings",
    "engine_plant",
    "lqg_case",
    "lqg_controller",
    "lqg_monte_carlo",
    "monte_carlo",
    "monte_carlo_many",
    "pid_case",
    "pid_controller",
    "pid_monte_carlo",
    "realisation",
]


def engine_plant(sys: Ch06System) -> SystemPlant:
    """The continuous system as a plant of the general engine (outputs ``z``, ``y``)."""
    return ch06_plant(sys)


@dataclass(frozen=True)
class MCSettings:
    """Monte Carlo run lengths.

    Attributes
    ----------
    duration : float
        Simulated time per seed, s.
    warmup : float
        Discarded start, s (the loop starts at rest).
    substeps : int
        Inner RK4 steps per period (the white noise is held over each, ``h/substeps``).
    seeds : tuple of int
        One run per seed; the seed selects the in-loop process-noise stream.
    backend : str
        ``"numba"`` or ``"python"`` (the same bits).
    lanes : int or None
        Runs interleaved per core in the compiled batch (None: as many as keep every core
        busy); results do not depend on it.
    """

    duration: float = 2000.0
    warmup: float = 50.0
    substeps: int = 40
    seeds: tuple = (1, 2, 3, 4)
    backend: str = "numba"
    lanes: int | None = None


#: one loop of a Monte Carlo: (system, controller, closed_loop_of, label)
Case = tuple


def _noise_input_matrix(sys: Ch06System) -> np.ndarray:
    """``G sqrt(q)``: the noise inputs at the intensities the engine draws."""
    return sys.C * np.sqrt(np.array([NOISE[n] for n in DISTURBANCES]))[None, :]


def _zero_reference(plant: SystemPlant):
    return steps(plant.outputs, {})


def monte_carlo_many(cases, mc: MCSettings) -> list[dict]:
    """Simulate every case for every seed in one call of the engine's compiled batch and
    compare the sampled variances of y and u with the exact ones (see :func:`monte_carlo`)."""
    cases = list(cases)
    run = Run(duration=mc.duration, substeps=mc.substeps, integrator="rk4")
    dist = Disturbances(noise=dict(NOISE))
    from ...engine.distributed import map_batches

    items = []
    for sys, ctrl, _, _ in cases:
        plant = ch06_plant(sys)
        k0 = math.ceil(mc.warmup / ctrl.Ts)
        items += [((plant, ctrl, _zero_reference(plant), run, Sensors(), dist, seed), k0) for seed in mc.seeds]
    ns = len(mc.seeds)
    lanes = mc.lanes if mc.lanes is not None else max(1, min(LANES, ns // max(1, os.cpu_count() or 1)))
    # one compiled batch here; under 'reproduce --scheduler' a Dask task per loop (its seeds)
    mom = map_batches(_batch_moments, items, (mc.backend, lanes), chunk=max(1, ns))
    out = []
    for c, (sys, ctrl, closed_loop_of, label) in enumerate(cases):
        out.append(_statistics(sys, ctrl, closed_loop_of, label, mc, mom[c * ns : (c + 1) * ns]))
    return out


def _batch_moments(items, backend, lanes) -> list[dict]:
    """Per ``(job, k0)`` of ``items`` (run in one compiled batch): the run's status, its length
    and the mean squares of y and u from sample ``k0`` (the traces stay here: a Dask task
    sends back these few numbers)."""
    res = run_system_batch([j for j, _ in items], backend=backend, record=True, lanes=lanes)
    out = []
    for r, (_, k0) in zip(res, items, strict=True):
        m = {"status": r.metrics["status"], "t_stop": r.metrics["t_stop"], "n": len(r.time)}
        if m["status"] == "ok":
            m["y"] = float(np.mean(r.signals["y"][k0:] ** 2))
            m["u"] = float(np.mean(r.signals["u"][k0:] ** 2))
        out.append(m)
    return out


def _statistics(sys, ctrl, closed_loop_of, label, mc, moments) -> dict:
    h = ctrl.Ts
    G = _noise_input_matrix(sys)
    sp_exact = SampledPlant.build(sys.A, sys.b, G, sys.d_y, sys.d, h)
    W_zoh = zoh_noise_covariance(sys.A, G, h, mc.substeps)
    sp_zoh = SampledPlant.build(sys.A, sys.b, G, sys.d_y, sys.d, h, W=W_zoh)
    cl_exact, cl_zoh = closed_loop_of(sp_exact), closed_loop_of(sp_zoh)
    v_exact, v_zoh = loop_variance(cl_exact, sp_exact, False), loop_variance(cl_zoh, sp_zoh, False)
    k0 = math.ceil(mc.warmup / h)
    ys, us = [], []
    n = None
    for r in moments:
        if r["status"] != "ok":
            raise ValueError(f"monte carlo {label}: the loop diverged at t={r['t_stop']:.4g} s")
        n = r["n"]
        ys.append(r["y"])
        us.append(r["u"])
    assert n is not None
    N = n - k0
    out = {
        "case": label,
        "h": h,
        "duration": mc.duration,
        "warmup": mc.warmup,
        "substeps": mc.substeps,
        "seeds": list(mc.seeds),
        "samples_per_seed": N,
        "backend": mc.backend,
        "engine": "looplab.engine.mimo.run_system_batch",
        "noise": "in-loop process noise (process_seed(seed))",
    }
    nx = sys.n
    rows = {"y": np.concatenate([sys.d_y, np.zeros(cl_zoh.Phi.shape[0] - nx)]), "u": cl_zoh.t_u}
    for name, est, ve, vz in (("y", ys, v_exact.var_y, v_zoh.var_y), ("u", us, v_exact.var_u, v_zoh.var_u)):
        se = sample_variance_sd(cl_zoh, rows[name], N, max_lag=4000) / math.sqrt(len(est))
        m = float(np.mean(est))
        out[name] = {
            "var_mc": m,
            "var_engine_model": vz,
            "var_exact": ve,
            "std_error": se,
            "z": (m - vz) / se,
            "bias_rel": (vz - ve) / ve,
            "std_mc": math.sqrt(m),
            "std_exact": math.sqrt(ve),
            "ok": abs(m - vz) <= 4.0 * se,
            "per_seed": est,
        }
    out["ok"] = out["y"]["ok"] and out["u"]["ok"]
    return out


def monte_carlo(
    sys: Ch06System, ctrl: SystemController, closed_loop_of: Callable, mc: MCSettings, label: str = ""
) -> dict:
    """Simulate ``ctrl`` on ``sys`` with the general engine for every seed (one compiled
    batch); compare the sampled variances of y and u with the exact ones.

    ``closed_loop_of(sp)`` builds the analytic :class:`ClosedLoop` of the same controller
    on a :class:`SampledPlant` ``sp``. Returns a JSON-able record with, per signal, the
    Monte Carlo estimate (and each seed's), the engine-model value, the continuous-model
    value, the standard error of the estimate (from the exact autocovariance) and the
    verdict ``|MC - engine model| <= 4 standard errors``.
    """
    return monte_carlo_many([(sys, ctrl, closed_loop_of, label)], mc)[0]


def pid_case(sys: Ch06System, settings: dict, label: str = "") -> Case:
    s = (settings["k_P"], settings["T_I"], settings["T_D"])
    return (sys, pid_controller(*s, sys.h), lambda sp: pid_closed_loop(sp, settings=s), label)


def lqg_case(sys: Ch06System, lqg: MVLQG, label: str = "") -> Case:
    return (sys, lqg_controller(lqg), lambda sp: lqg_closed_loop(lqg, sp.W), label)


def pid_monte_carlo(sys: Ch06System, settings: dict, mc: MCSettings, label: str = "") -> dict:
    return monte_carlo_many([pid_case(sys, settings, label)], mc)[0]


def lqg_monte_carlo(sys: Ch06System, lqg: MVLQG, mc: MCSettings, label: str = "") -> dict:
    return monte_carlo_many([lqg_case(sys, lqg, label)], mc)[0]


def realisation(
    sys: Ch06System, ctrl: SystemController, duration: float, substeps: int = 40, seed: int = 1, backend: str = "numba"
):
    """One engine run under the chapter's white noises: ``(t, y(ih), u_i)`` (Figs. 13-14)."""
    plant = ch06_plant(sys)
    res = simulate_system(
        plant,
        ctrl,
        _zero_reference(plant),
        Run(duration=duration, substeps=substeps),
        dist=Disturbances(noise=dict(NOISE)),
        seed=seed,
        backend=backend,
    )
    if res.status != "ok":
        raise ValueError(f"realisation: the loop diverged at t={res.metrics['t_stop']:.4g} s")
    return res.time, res.signals["y"], res.signals["u"]
