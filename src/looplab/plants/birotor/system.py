"""The birotor as a plant of the general engine: the model's own kernels behind the
general signatures (one input, the signed pulse width; one output, the tilt angle; one
disturbance input, a torque), so that any registered controller can run it. Kernels call
kernels by their global names, which the compiled backend rebinds to their twins: hence
the imports by name."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from ...core.kernel import kernel
from ...engine.frame import F_R, F_RD, F_RDD, F_V, F_Y
from ...engine.system import SystemController, SystemPlant
from . import model as bm
from .ctc import ctc_step
from .model import deriv as _deriv
from .model import output as _output
from .pid_ff import pid_ff_step
from .rfpt import ctc_rfpt_step
from .smc import smc_step


@kernel
def birotor_deriv(x, uc, w, p, dx):
    """Eq. 20 with the delayed command ``uc[0]`` and the disturbance torque ``w[0]`` (the
    delay and lag readings of the actuator, which do not read the command's rate)."""
    _deriv(x, uc[0], 0.0, w, p, dx)


@kernel
def birotor_deriv_rate(x, uc, w, p, dx):
    """:func:`birotor_deriv` with the delayed command's rate ``uc[1]``, which the Taylor
    reading of the actuator (Eq. 17) reads (the plant declares ``input_rates``)."""
    _deriv(x, uc[0], uc[1], w, p, dx)


@kernel
def birotor_output(x, uc, p, y):
    y[0] = _output(x, p)


def birotor_system(params: bm.BirotorParams) -> SystemPlant:
    taylor = params.actuator == "taylor"
    return SystemPlant(
        birotor_deriv_rate if taylor else birotor_deriv,
        birotor_output,
        params.pack(),
        bm.initial_state(params),
        states=("angle", "angle_rate", "a1", "a2"),
        inputs=("u",),
        outputs=("alpha",),
        disturbances=("torque",),
        channels=((0, params.tau),),
        u_min=(-params.u_max,),
        u_max=(params.u_max,),
        y_limit=(90.0,),
        input_rates=taylor,
        name="birotor",
        units={
            "time": "s",
            "alpha": "deg",
            "angle": "deg",
            "angle_rate": "deg/s",
            "u": "s",
            "u_applied": "s",
            "torque": "N m",
            "a1": "s",
            "a2": "s",
        },
    )


@kernel
def ctc_frame(s, p, frame, u):
    """The CTC kernel (Eqs. 10, 23) behind the general engine's controller signature."""
    u[0] = ctc_step(s, p, frame[F_Y, 0], frame[F_V, 0], frame[F_R, 0], frame[F_RD, 0], frame[F_RDD, 0])


@kernel
def pid_ff_frame(s, p, frame, u):
    """The PID with nonlinear feedforward (Eqs. 25-26) behind the general engine's controller
    signature."""
    u[0] = pid_ff_step(s, p, frame[F_Y, 0], frame[F_V, 0], frame[F_R, 0], frame[F_RD, 0], frame[F_RDD, 0])


@kernel
def smc_frame(s, p, frame, u):
    """The sliding-mode controller (Eq. 13) behind the general controller signature."""
    u[0] = smc_step(s, p, frame[F_Y, 0], frame[F_V, 0], frame[F_R, 0], frame[F_RD, 0], frame[F_RDD, 0])


@kernel
def ctc_rfpt_frame(s, p, frame, u):
    """The CTC with the RFPT block behind the general controller signature."""
    u[0] = ctc_rfpt_step(s, p, frame[F_Y, 0], frame[F_V, 0], frame[F_R, 0], frame[F_RD, 0], frame[F_RDD, 0])


def controller_record(s) -> SystemController:
    """The general engine's controller of scenario ``s``'s own ``controller`` (the CTC of
    Eqs. 10, 23 or the PID-FF of Table 3), on the controller's model (``s.controller_model``)."""
    from .ctc import N_STATE, ctc_params
    from .pid_ff import pid_ff_params, pid_ff_state

    Ts = s.period  # the PID-FF's own (Table 3's), the CTC's Ts
    if s.controller == "ctc":
        return SystemController(
            ctc_frame,
            ctc_params(s.lam, s.controller_model, Ts, s.inverse_gain),
            np.zeros(N_STATE),
            Ts,
            name="ctc",
            info={"lambda": s.lam, "inverse_gain": s.inverse_gain},
        )
    if s.controller == "pid-ff":
        g = s.pid
        return SystemController(
            pid_ff_frame,
            pid_ff_params(g, s.controller_model),
            pid_ff_state(g),
            Ts,
            name="pid-ff",
            info={"kp": g.kp, "ki": g.ki, "kd": g.kd, "td": g.td},
        )
    raise ValueError(f"controller={s.controller!r}: allowed ctc, pid-ff")


def general_engine_records(scenario, spec=None):
    """The records of :mod:`looplab.engine.system` (plant, controller, reference, run, sensors,
    disturbances) that run a :class:`~looplab.plants.birotor.setup.BirotorScenario`: the
    flagship's loop (the smoother that follows the measurement during the start-up, Eq. 24 over
    the metric window).

    ``spec``: None runs the scenario's own controller (the CTC or the PID-FF); a controller
    record of :mod:`.beyond` (``SMC``, ``CTCRFPT``: anything with ``record(model, Ts,
    reading) -> SystemController``) runs on the CTC's scenario instead (its period, start-up,
    smoother, saturation and Eq. 24 window). Covers every reference (``"paper"``,
    ``"steps"``, ``"chirp"``), plant and model (every actuator reading), sensor, integrator,
    start angle and torque windows. Memoised per scenario (a frozen record): the records are
    never changed by the engine, and building them (the smoother's exponential, the steps
    table) is a tenth of a compiled run.

    Inside :func:`looplab.plants.birotor.one_loop.together` the controller and the reference
    are the forms that share one compiled loop (:data:`FORMS`): the same numbers."""
    return _records(scenario, spec, FORMS)


#: ``forms(ctrl, ref) -> (ctrl, ref)``, applied to the records :func:`general_engine_records`
#: gives (None: none): set by :func:`looplab.plants.birotor.one_loop.together`
FORMS: Any = None


@functools.lru_cache(maxsize=512)
def _records(scenario, spec, forms):
    """:func:`general_engine_records`, memoised (``forms``: :data:`FORMS` as it stood)."""
    from ...engine.references import smoothed_start_chirp, smoothed_steps
    from ...engine.system import Disturbances, Run, Sensors
    from ...signals.reference import PAPER_SCHEDULE

    s = scenario if spec is None else scenario.replace(controller="ctc")
    plant = birotor_system(s.plant)
    plant = type(plant)(**{**plant.__dict__, "x0": np.array([s.alpha0, 0.0, s.plant.u_lowest, s.plant.u_lowest])})
    Ts = s.period  # the PID-FF's own (Table 3's), the CTC's Ts
    ctrl = controller_record(s) if spec is None else spec.record(s.controller_model, Ts, s.inverse_gain)
    if s.reference == "chirp":
        c = s.chirp
        ref = smoothed_start_chirp(plant.outputs, c.f0, c.f1, c.duration, c.amplitude, Ts)
    else:
        steps = PAPER_SCHEDULE if s.reference == "paper" else s.steps
        ref = smoothed_steps(plant.outputs, {"alpha": [tuple(x) for x in steps]}, Ts)
    run = Run(
        duration=s.total_time,
        substeps=max(1, int(round(Ts / s.inner_step))),
        integrator=s.integrator,
        t_control=s.t_control,
        metric_window=s.metric_window if s.reference != "chirp" else (s.t_control, s.total_time),
    )
    dist = Disturbances(windows=tuple((float(a), float(b), float(v), "torque") for a, b, v in s.disturbance))
    if forms is not None:
        ctrl, ref = forms(ctrl, ref)
    return plant, ctrl, ref, run, Sensors(s.sigma, s.oversample, s.quantization), dist


def general_engine_run(scenario, seed=1, backend="numba"):
    """One run of a :class:`~looplab.plants.birotor.setup.BirotorScenario` on the general engine
    (:func:`general_engine_records`), the records as they are (a trace of every period)."""
    from ...engine.mimo import simulate_system

    plant, ctrl, ref, run, sensors, dist = general_engine_records(scenario)
    return simulate_system(plant, ctrl, ref, run, sensors, dist, seed=seed, backend=backend)
