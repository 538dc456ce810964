"""The chapter-6 loops in looplab's engine, and the Monte Carlo check of the exact variances.

The continuous system of :func:`looplab.models.ch06.build_system` runs as an engine
:class:`~looplab.engine.spec.Plant` made of the general LTI kernels; the PID is looplab's
own (:func:`~looplab.controllers.pid.pid_step` with ``PID.standard``), the LQG the
:func:`~looplab.controllers.lqg.dss_step`; the reference is zero.

White noise of unit intensity enters as the engine's sampled disturbance ``wsig``: one
standard normal draw per inner step ``dt`` and channel, scaled by ``1/sqrt(dt)`` and held
over the step. That is a slightly different process from continuous white noise; its
exact effect is :func:`looplab.models.lti.zoh_noise_covariance`, so every run is compared
both with the variance of the model the engine integrates (the test: agreement within
sampling error) and with the continuous model's exact variance (the size of the bias).
RK4's own error per inner step is of order ``(|lambda| dt)^5 / 120`` (< 1e-6 here).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...analysis.sampled_variance import SampledPlant, lqg_closed_loop, pid_closed_loop, loop_variance, sample_variance_sd
from ...controllers.lqg import MVLQG, dss_step
from ...controllers.pid import PID, pid_step
from ...engine.simulate import n_periods, simulate
from ...engine.spec import Controller, Loop, Plant, Reference
from ...models.ch06 import Ch06System
from ...models.lti import lti_deriv, lti_output, zoh_noise_covariance


def engine_plant(sys: Ch06System) -> Plant:
    """The continuous system as an engine plant: output = the sampled signal z."""
    lti = sys.lti()
    return Plant(deriv=lti_deriv, output=lti_output, params=lti.pack(), x0=np.zeros(sys.n),
                 state_names=sys.state_names, name=f"ch06-{sys.filter}")


def pid_controller(k_P: float, T_I: float, T_D: float, h: float) -> Controller:
    """The chapter's PID (Eq. 15) as looplab's PID."""
    pid = PID.standard(k_P, T_I, T_D, Ts=h, integrator="backward", Tf=0.0)
    return Controller(pid_step, pid.pack(), pid.initial_state(), h, name="pid",
                      info={"k_P": k_P, "T_I": T_I, "T_D": T_D})


def lqg_controller(lqg: MVLQG) -> Controller:
    return Controller(dss_step, lqg.pack(), lqg.initial_state(), lqg.h, name="mv-lqg")


def white_noise(seed: int, rows: int, channels: int, dt: float) -> np.ndarray:
    """Held samples approximating unit-intensity white noise on a grid of ``dt``."""
    rng = np.random.default_rng(seed)
    return rng.standard_normal((rows, channels)) / math.sqrt(dt)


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
        Inner RK4 steps per period (the white-noise grid is ``h/substeps``).
    seeds : tuple of int
    backend : str
        ``"numba"`` or ``"python"``.
    """

    duration: float = 2000.0
    warmup: float = 50.0
    substeps: int = 40
    seeds: tuple = (1, 2, 3, 4)
    backend: str = "numba"


def monte_carlo(sys: Ch06System, ctrl: Controller, closed_loop_of, mc: MCSettings, label: str = "") -> dict:
    """Simulate ``ctrl`` on ``sys`` with the engine for every seed; compare the sampled
    variances of y and u with the exact ones.

    ``closed_loop_of(sp)`` builds the analytic :class:`ClosedLoop` of the same controller
    on a :class:`SampledPlant` ``sp``. Returns a JSON-able record with, per signal, the
    Monte Carlo estimate, the engine-model value, the continuous-model value, the
    standard error of the estimate (from the exact autocovariance) and the verdict
    ``|MC - engine model| <= 4 standard errors``.
    """
    h = ctrl.Ts
    sp_exact = SampledPlant.build(sys.A, sys.b, sys.C, sys.d_y, sys.d, h)
    W_zoh = zoh_noise_covariance(sys.A, sys.C, h, mc.substeps)
    sp_zoh = SampledPlant.build(sys.A, sys.b, sys.C, sys.d_y, sys.d, h, W=W_zoh)
    cl_exact, cl_zoh = closed_loop_of(sp_exact), closed_loop_of(sp_zoh)
    v_exact, v_zoh = loop_variance(cl_exact, sp_exact, False), loop_variance(cl_zoh, sp_zoh, False)
    plant = engine_plant(sys)
    loop = Loop(duration=mc.duration, substeps=mc.substeps, integrator="rk4")
    n = n_periods(loop, h)
    ref = Reference(kind="direct", values=np.zeros((n, 3)))
    dt = h / mc.substeps
    k0 = int(math.ceil(mc.warmup / h))
    ys, us = [], []
    for seed in mc.seeds:
        w = white_noise(seed, n * mc.substeps + 1, 2, dt)
        res = simulate(plant, ctrl, ref, loop, wsig=w, wdt=dt, backend=mc.backend, seed=seed)
        if res.metrics["status"] != "ok":
            raise ValueError(f"monte carlo {label}: the loop diverged at t={res.metrics['t_stop']:.4g} s")
        X = np.vstack([res.signals[nm] for nm in sys.state_names]).T
        y = X[k0:] @ sys.d_y
        u = res.signals["u"][k0:]
        ys.append(float(np.mean(y ** 2)))
        us.append(float(np.mean(u ** 2)))
    N = n - k0
    out = {"case": label, "h": h, "duration": mc.duration, "warmup": mc.warmup, "substeps": mc.substeps,
           "seeds": list(mc.seeds), "samples_per_seed": N, "backend": mc.backend}
    nx = sys.n
    rows = {"y": np.concatenate([sys.d_y, np.zeros(cl_zoh.Phi.shape[0] - nx)]), "u": cl_zoh.t_u}
    for name, est, ve, vz in (("y", ys, v_exact.var_y, v_zoh.var_y), ("u", us, v_exact.var_u, v_zoh.var_u)):
        se = sample_variance_sd(cl_zoh, rows[name], N, max_lag=4000) / math.sqrt(len(est))
        m = float(np.mean(est))
        out[name] = {"var_mc": m, "var_engine_model": vz, "var_exact": ve, "std_error": se,
                     "z": (m - vz) / se, "bias_rel": (vz - ve) / ve, "std_mc": math.sqrt(m),
                     "std_exact": math.sqrt(ve), "ok": abs(m - vz) <= 4.0 * se}
    out["ok"] = out["y"]["ok"] and out["u"]["ok"]
    return out


def pid_monte_carlo(sys: Ch06System, settings: dict, mc: MCSettings, label: str = "") -> dict:
    s = (settings["k_P"], settings["T_I"], settings["T_D"])
    return monte_carlo(sys, pid_controller(*s, sys.h), lambda sp: pid_closed_loop(sp, settings=s), mc, label)


def lqg_monte_carlo(sys: Ch06System, lqg: MVLQG, mc: MCSettings, label: str = "") -> dict:
    return monte_carlo(sys, lqg_controller(lqg), lambda sp: lqg_closed_loop(lqg, sp.W), mc, label)


def realisation(sys: Ch06System, ctrl: Controller, duration: float, substeps: int = 40, seed: int = 1,
                backend: str = "numba"):
    """One engine run: ``(t, y(ih), u_i)`` (Figs. 13-14)."""
    h = ctrl.Ts
    loop = Loop(duration=duration, substeps=substeps, integrator="rk4")
    n = n_periods(loop, h)
    dt = h / substeps
    res = simulate(engine_plant(sys), ctrl, Reference(kind="direct", values=np.zeros((n, 3))), loop,
                   wsig=white_noise(seed, n * substeps + 1, 2, dt), wdt=dt, backend=backend, seed=seed)
    X = np.vstack([res.signals[nm] for nm in sys.state_names]).T
    return res.time, X @ sys.d_y, res.signals["u"]
