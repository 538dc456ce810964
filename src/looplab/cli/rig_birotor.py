"""The birotor's case of the generic rig layers (HIL host and virtual rig, robust tuning).

The generic layers (:mod:`looplab.deploy.hil`, :mod:`looplab.tuning.robust`) take the general
engine's records of any plant; this module makes the birotor's from its scenario record,
with its Fig. 4 split of the command onto the two rotors. It is the one place where the
commands ``looplab hil`` and ``looplab birotor tune`` name the birotor's scenario record:
once the birotor's controllers build on the registry (``PlantModel.records``), these
functions become :func:`looplab.deploy.hil.case.case_for`.
"""

from __future__ import annotations

from ..deploy.hil.case import Actuator, RigCase
from ..deploy.hil.virtual_rig import RigCore
from ..plants.birotor.model import TABLE2, distribute
from ..plants.birotor.setup import PAPER_SIGMA, BirotorScenario
from ..plants.birotor.system import general_engine_records


def actuator(params) -> Actuator:
    """The rotors' split (Fig. 4) above their floor ``u_lowest``."""
    return Actuator(split=distribute, u_lowest=params.u_lowest)


def host_case(scenario: BirotorScenario) -> RigCase:
    """The HIL host's records of ``scenario`` (its plant is the controller's model and limits)."""
    if scenario.reference == "chirp":
        raise ValueError("reference='chirp': hil run supports the schedule references (paper, steps)")
    plant, ctrl, ref, run, sensors, dist = general_engine_records(scenario)
    return RigCase(
        plant,
        ctrl,
        ref,
        run,
        sensors,
        dist,
        actuator=actuator(scenario.controller_model),
        describe=scenario.describe(),
        parameters=scenario.controller_model.as_dict(),
        output_word="angle",
    )


def paper_case(params, controller: str, lam: float, duration: float) -> RigCase:
    """The host's case of ``looplab hil run|bench``: the paper's run of ``duration`` s (Eq. 24
    from 5 s) of ``controller`` (Lambda ``lam``) on the model ``params``."""
    sc = BirotorScenario(
        plant=params, controller=controller, lam=lam, duration=duration, metric_window=(5.0, min(85.0, duration))
    )
    return host_case(sc)


def virtual_rig(
    params=TABLE2,
    seed: int = 0,
    sigma: float = PAPER_SIGMA,
    oversample: int = 1,
    quantization: float = 0.0,
    inner_step: float = 0.004,
    integrator: str = "rk4",
    alpha0: float = 0.0,
    lockstep: bool = False,
) -> RigCore:
    """The simulated testbed ``params`` as a :class:`~looplab.deploy.hil.virtual_rig.RigCore`
    (its sensor, integration and start angle as in the scenario record)."""
    sc = BirotorScenario(
        plant=params,
        Ts=0.016,
        duration=0.016,
        t_control=0.0,
        sigma=sigma,
        oversample=oversample,
        quantization=quantization,
        inner_step=inner_step,
        integrator=integrator,
        alpha0=alpha0,
    )
    plant, _, _, _, sensors, _ = general_engine_records(sc)  # validates the plant now, not at HELLO
    return RigCore(
        plant,
        seed=seed,
        sensors=sensors,
        inner_step=inner_step,
        integrator=integrator,
        lockstep=lockstep,
        actuator=actuator(params),
    )


def check_program(src: str, spec, seed: int = 1, micropython: bool = True, plant=None) -> dict:
    """Eq. 24 of the paper's run on ``plant`` (default: the exported model): the
    simulator's controller, the program's loop in double, float32 and CircuitPython's
    30-bit floats, and with the PWM duty quantisation; and the MicroPython step against
    CPython's on the simulated trace. With a ``plant`` other than the model, also the
    simulator's controller with the exact model (``iae_exact_model``)."""
    import math

    import numpy as np

    from ..deploy.export.micropython import unavailable_reason
    from ..deploy.export.replay import closed_loop, load_program, micropython_steps
    from ..engine.mimo import simulate_system
    from ..studies.birotor.export_case import records, scenario_for

    def simulate(records6: tuple):
        # named, not *records6: mypy takes a star argument of unknown length as filling
        # every positional parameter, seed and backend included ("multiple values")
        m_plant, ctrl, ref, run, sensors, dist = records6
        return simulate_system(m_plant, ctrl, ref, run, sensors, dist, seed=seed, backend="python")

    s = scenario_for(spec, plant)
    rec = records(spec, scenario=s)
    nat = simulate(rec[:6])
    out = {
        "scenario": {
            "controller": spec.controller,
            "lambda": s.lam if spec.controller != "pid-ff" else None,
            "actuator": s.plant.actuator,
            "seed": seed,
            "metric_window": list(s.metric_window),
        },
        "iae_simulator": nat.metrics["iae"],
    }
    if plant is not None:
        exact = records(spec, scenario=s.replace(model=None))
        out["iae_exact_model"] = simulate(exact[:6]).metrics["iae"]
    for number in ("float64", "float32", "float30"):
        out[f"iae_board_{number}"] = closed_loop(src, rec, seed=seed, number=number)[2]
    out["iae_board_duty_quantized"] = closed_loop(src, rec, seed=seed, duty_quantized=True)[2]
    why = unavailable_reason() if micropython else "not requested"
    if why is None:
        ns = load_program(src)
        k0 = int(math.ceil(s.t_control / s.period - 1e-9))
        names = ("alpha_meas", "alpha_meas_rate", "alpha_ref", "alpha_ref_d", "alpha_ref_dd")
        rows = np.column_stack([nat[n][k0:] for n in names])
        st = list(ns["CTRL_STATE0"])
        u_cpy = np.array([ns["CONTROLLER_STEP"](st, ns["CTRL_PARAMS"], *map(float, r)) for r in rows])
        u_mpy = micropython_steps(src, rows)
        out["micropython_steps"] = len(rows)
        out["micropython_max_rel_diff"] = float(np.max(np.abs(u_mpy - u_cpy)) / np.max(np.abs(u_cpy)))
    else:
        out["micropython"] = f"not run: {why}"
    return out
