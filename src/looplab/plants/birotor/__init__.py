"""The double-rotor aeromechanical testbed (Varga et al. 2021) in the registry.

Its own controllers, the CTC and the PID-FF of the paper and the sliding mode (Eq. 13)
and the CTC with the RFPT block of :mod:`.beyond`, run the paper's set-up (the smoother
that follows the measurement during the start-up, Eq. 24 over 5-85 s) on the general
engine (:func:`looplab.plants.birotor.system.general_engine_records`): ``looplab simulate birotor
--controller smc --set k=520`` gives the numbers of ``looplab birotor simulate
--controller smc --k 520``. The generic controllers (``pi``, ``pid``) run it through
:func:`looplab.plants.birotor.system.birotor_system`.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

from ...core.params import param, validate
from ...registry import ControllerModel, PlantModel, Scenario, register_plant
from ...signals.reference import PAPER_DURATION, PAPER_SCHEDULE
from .model import INVERSE_GAINS, TABLE2, BirotorParams
from .pid_ff import TABLE3, PIDFFGains
from .rfpt import RFPTParams
from .smc import SMCParams
from .system import birotor_system

SENSOR_SIGMA = 0.5053  # deg, the paper's simulated sensor noise


def _one_step(q: float | tuple) -> float:
    """The scenario's quantisation step of the birotor's one output (a tuple of one allowed)."""
    if isinstance(q, tuple):
        if len(q) != 1:
            raise ValueError(f"quantization={q!r}: the birotor has one output (alpha): give one step")
        return float(q[0])
    return float(q)


@dataclass(frozen=True)
class CTCParams:
    """The CTC of Eq. 10 and Eq. 23: ``lam`` the gain Lambda (1/s); ``inverse_gain`` the
    reading of Eq. 23 (``consistent`` 2/(A L) or ``printed`` 2L/A).

    Attributes
    ----------
    lam : float
        The gain Lambda, 1/s.
    inverse_gain : str
        Reading of Eq. 23: ``consistent`` 2/(A L) or ``printed`` 2L/A.
    """

    lam: float = param(2.25, "1/s", gt=0)
    inverse_gain: str = param("consistent", choices=INVERSE_GAINS)

    def __post_init__(self):
        validate(self)


class _Own(ControllerModel):
    plants = ("birotor",)

    def build(self, params, plant, Ts):
        raise ValueError(f"controller {self.name!r} runs on the birotor's own loop (looplab.plants.birotor.system)")


class CTC(_Own):
    name = "ctc"
    summary = "one-parameter Computed Torque Control (Eqs. 10, 23)"
    Params = CTCParams


class PIDFF(_Own):
    name = "pid-ff"
    summary = "PID with the static-curve feedforward (Table 3)"
    Params = PIDFFGains


def _check_reading(reading) -> None:
    if reading not in INVERSE_GAINS:
        raise ValueError(f"inverse_gain={reading!r}: allowed {', '.join(INVERSE_GAINS)}")


@dataclass(frozen=True)
class SMCSettings(SMCParams):
    """:class:`~looplab.plants.birotor.smc.SMCParams` and ``inverse_gain``, the reading of
    Eq. 23 (as the CTC's: ``consistent`` or ``printed``)."""

    inverse_gain: str = param("consistent", choices=INVERSE_GAINS)

    def __post_init__(self):
        super().__post_init__()
        _check_reading(self.inverse_gain)


@dataclass(frozen=True)
class CTCRFPTSettings(RFPTParams):
    """:class:`~looplab.plants.birotor.rfpt.RFPTParams` and ``inverse_gain``, the reading of
    Eq. 23 (as the CTC's: ``consistent`` or ``printed``)."""

    inverse_gain: str = param("consistent", choices=INVERSE_GAINS)

    def __post_init__(self):
        super().__post_init__()
        _check_reading(self.inverse_gain)


class SMC(_Own):
    name = "smc"
    summary = "sliding mode of Eq. 13 (lam, k, w) on the CTC's kinematic and inverse-dynamics blocks"
    Params = SMCSettings


class CTCRFPT(_Own):
    name = "ctc-rfpt"
    summary = "CTC with the RFPT fixed-point block (Tar et al. 2009; lam, k_c, b_c, a_c, sigmoid, t_acc, ...)"
    Params = CTCRFPTSettings


#: the own controllers run by a record of :mod:`.beyond` on the CTC's scenario
_BEYOND = ("smc", "ctc-rfpt")


@register_plant
class Birotor(PlantModel):
    name = "birotor"
    summary = "double-rotor aeromechanical testbed, tilt angle under a dead time (Varga et al. 2021, Table 2)"
    source = "Varga, Eigner, Rudas and Tar 2021, Eqs. 15-22 and Table 2"
    Params = BirotorParams
    controllers: ClassVar[dict] = {"ctc": CTC(), "pid-ff": PIDFF(), "smc": SMC(), "ctc-rfpt": CTCRFPT()}
    default_controller = "ctc"

    def system(self, params: BirotorParams):
        return birotor_system(params)

    def scenario(self) -> Scenario:
        return Scenario(
            Ts=0.016,
            duration=PAPER_DURATION,
            reference={"alpha": list(PAPER_SCHEDULE)},
            substeps=4,
            t_control=5.0,
            sigma=SENSOR_SIGMA,
            metric_window=(5.0, PAPER_DURATION),
        )

    def controller_defaults(self, controller: str) -> dict:
        if controller == "pid-ff":
            return {}
        if controller in ("pi", "pid"):
            # Table 3's PID (ideal form) in the parallel form of the generic controllers,
            # without the static-curve feedforward of PID-FF: stable, and the comparison
            # shows what the feedforward buys
            g = TABLE3
            gains = {"kp": (g.kp,), "ki": (g.kp * g.ki,)}
            if controller == "pid":
                gains.update(kd=(g.kp * g.kd,), Tf=(g.td,))
            return gains
        return {}

    #: why ``looplab analyze`` cannot linearise the loop under one of the own controllers
    #: (:func:`looplab.analysis.frequency.analyze_loop` reads it)
    not_linearisable: ClassVar[dict] = {
        "ctc-rfpt": (
            "its RFPT block keeps the last 32 periods of deformed, desired and command values in a ring "
            "buffer indexed by a period counter that grows every step, so one period's Jacobian is a "
            "different state map each period (a time-varying realisation of the lag), not an LTI model "
            "of the controller; what works instead: 'looplab analyze birotor --controller ctc --set lam=...' "
            "for the CTC under the block (near the fixed point the block only corrects the response error), "
            "and 'looplab birotor simulate --controller ctc-rfpt' for the loop itself"
        ),
    }

    def analysis_controller(self, controller, cparams, scenario: Scenario):
        """The own controller as its loop runs it, for ``looplab analyze`` (None for a generic
        one: its ``build``): the CTC's frame kernel on the controller's model (Table 2, not
        the plant's parameters), the PID-FF and the SMC through their general records."""
        if controller.name == "ctc":
            import numpy as np

            from ...engine.system import SystemController
            from .ctc import N_STATE, ctc_params
            from .system import ctc_frame

            p = ctc_params(cparams.lam, TABLE2, scenario.Ts, cparams.inverse_gain)
            return SystemController(ctc_frame, p, np.zeros(N_STATE), scenario.Ts, name="ctc")
        if controller.name in ("pid-ff", "smc"):
            from dataclasses import replace

            from .beyond import build_with

            bs = self._scenario(self.Params(), controller, cparams, scenario)
            return replace(build_with(bs, _spec(controller, cparams))[1], name=controller.name, info={})
        return None

    def _scenario(self, params, controller, cparams, s: Scenario):
        from .setup import BirotorScenario

        if s.reference != self.scenario().reference or s.disturbances or s.noise:
            raise ValueError(
                "birotor: the own controllers take the paper's reference; use 'looplab birotor' "
                "for other references and disturbances"
            )
        # the own controllers' set-up starts at rest (rate 0, both rotors at u_lowest): of the
        # initial state only the angle is a setting there (BirotorScenario.alpha0)
        other = [k for k in s.x0 if k != "angle"]
        if other:
            raise ValueError(
                f"scenario.x0.{other[0]}={s.x0[other[0]]!r}: the birotor under {controller.name} starts at rest; "
                "only scenario.x0.angle (deg) is allowed"
            )
        if controller.name == "ctc":
            extra = {"lam": cparams.lam, "inverse_gain": cparams.inverse_gain}
        elif controller.name in _BEYOND:
            # the CTC's scenario, as 'looplab birotor simulate' runs them
            extra = {"lam": cparams.lam, "inverse_gain": cparams.inverse_gain}
        else:
            extra = {"pid": cparams}
        return BirotorScenario(
            plant=params,
            model=TABLE2,
            controller="ctc" if controller.name in _BEYOND else controller.name,
            Ts=s.Ts,
            duration=s.duration,
            t_control=s.t_control,
            sigma=s.sigma,
            oversample=s.oversample,
            quantization=_one_step(s.quantization),
            inner_step=s.Ts / s.substeps,
            integrator=s.integrator,
            metric_window=s.metric_window or (5.0, min(PAPER_DURATION, s.duration)),
            alpha0=s.x0.get("angle", 0.0),
            **extra,
        )

    def simulate(self, params, controller, cparams, scenario, seed=0, backend="numba"):
        if controller.name not in self.controllers:
            return super().simulate(params, controller, cparams, scenario, seed=seed, backend=backend)
        from .beyond import simulate_with

        s = self._scenario(params, controller, cparams, scenario)
        return simulate_with(s, _spec(controller, cparams), seed=seed, backend=backend)

    def batch(self, points, seeds, backend="numba", chunk=None, scheduler=None):
        if all(c.name not in self.controllers for _, c, _, _ in points):
            return super().batch(points, seeds, backend, chunk, scheduler)
        if any(c.name not in self.controllers for _, c, _, _ in points):
            raise ValueError("birotor: a sweep mixes the own and the generic controllers")
        from ...engine.mimo import run_system_metrics
        from .beyond import jobs_with

        seeds = list(seeds)
        jobs = [j for pt in points for j in jobs_with(self._scenario(*pt), _spec(pt[1], pt[2]), seeds)]
        if scheduler is not None:
            from ...engine.distributed import DEFAULT_CHUNK, run_system_metrics_distributed

            flat = run_system_metrics_distributed(jobs, scheduler, backend=backend, chunk=chunk or DEFAULT_CHUNK)
        else:
            flat = run_system_metrics(jobs, backend=backend, chunk=chunk)
        n = len(seeds)
        return [flat[i * n : (i + 1) * n] for i in range(len(points))]


def _spec(controller, cparams):
    """The :mod:`.beyond` record that runs ``controller`` (None: the set-up's own CTC or PID-FF)."""
    if controller.name not in _BEYOND:
        return None
    from .beyond import BEYOND

    record = BEYOND[controller.name]
    return record(**{f.name: getattr(cparams, f.name) for f in fields(record)})


__all__ = ["TABLE2", "Birotor", "BirotorParams", "CTCParams"]
