"""Closed-loop step responses of the column under a diagonal controller, on the engine.

Every compared controller (BLT, ZN, SIMC, the data-driven PI and the PID with the series
lowpass of Eq. 55, the printed gains) runs through one kernel: per loop a discrete
second-order state-space ``x+ = A x + B e``, ``u = C x + D e`` on the error
``e = r - y_meas``, from the continuous ``K_i(s)`` by the bilinear (Tustin) rule at the
controller period. One rule for all, so that the comparison is not about discretisation.
The kernel is the generic :mod:`looplab.controllers.diagonal_lti` (the project's multi-loop
PID has no series lowpass on the P and I terms, which Eq. 55 needs).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ...controllers.diagonal_lti import diag_lti_step, diagonal_lti, loop_ss
from ...engine.system import SystemController
from ...tuning.multiloop import MultiLoopGains

__all__ = ["diag_lti", "diag_lti_step", "loop_ss", "step_metrics", "step_run"]


def diag_lti(gains: MultiLoopGains, Ts: float, nu: int = 2) -> SystemController:
    """The diagonal controller of :mod:`looplab.controllers.diagonal_lti` for ``gains``
    (loop i: output i to input i, the common lowpass ``gains.tf``)."""
    return diagonal_lti(gains.kp, gains.ki, gains.kd, gains.tf, Ts, nu)


def step_run(params, gains: MultiLoopGains, output: str, T: float = 200.0, Ts: float = 0.05, backend: str = "python"):
    """The column (``params``) under ``gains`` for a unit set-point step on ``output``
    (cached per process: the report's figures reuse the comparison's runs)."""
    key = (params, gains.kp, gains.ki, gains.kd, gains.tf, output, float(T), float(Ts), backend)
    return _step_run(*key)


@lru_cache(maxsize=128)
def _step_run(params, kp, ki, kd, tf, output, T, Ts, backend):
    gains = MultiLoopGains(kp, ki, kd, tf=tf)
    from ...engine.mimo import simulate_system
    from ...engine.references import steps
    from ...engine.system import Run, Sensors
    from ...plants.wood_berry import wood_berry

    plant = wood_berry(params)
    ctrl = diag_lti(gains, Ts, len(plant.inputs))
    ref = steps(plant.outputs, {output: 1.0})
    return simulate_system(plant, ctrl, ref, Run(duration=T, substeps=1), Sensors(), seed=0, backend=backend)


def step_metrics(res, output: str) -> dict:
    """IAE of every output's error, the stepped output's overshoot (%), the other's peak
    deviation, the final errors and the run's status."""
    t = res.time
    dt = t[1] - t[0]
    out = {"status": res.status}
    for n in res.output_names:
        err = res.signals[f"{n}_ref"] - res.signals[n]
        out[f"iae_{n}"] = float(np.sum(np.abs(err)) * dt)
        out[f"final_error_{n}"] = float(err[-1])
    y = res.signals[output]
    out["overshoot_pct"] = float(max(0.0, (y.max() - 1.0) * 100.0))
    other = [n for n in res.output_names if n != output]
    out["interaction_peak"] = float(max(np.max(np.abs(res.signals[n])) for n in other)) if other else 0.0
    return out
