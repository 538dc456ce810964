"""Book chapter 6 (Blachuta & Grygiel) in the registry: the control path, disturbance,
noise and analog filter of :mod:`looplab.plants.ch06.model` as one LTI plant with the two white
noises as disturbance inputs, and the chapter's own controllers, its PID and the MV LQG.

``looplab simulate ch06 --controller pid`` runs the Table-2 loop (h = 0.2 s, wide-band
noise of std 1, no filter) under unit-intensity white noise for 200 s;
``looplab reproduce ch06`` runs the chapter's Monte Carlo on the same plant and
controllers (:mod:`looplab.studies.ch06.simulation`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import ClassVar

from ...core.params import param, validate
from ...registry import ControllerModel, PlantModel, Scenario, register_plant
from .model import FILTERS, Ch06Params, build_system
from .system import NOISE, ch06_plant, design_lqg, lqg_controller, pid_controller

__all__ = ["NOISE", "Ch06", "Ch06PlantParams", "LQGParams", "PIDParams"]


@dataclass(frozen=True)
class Ch06PlantParams(Ch06Params):
    """The chapter's system (defaults: Eqs. 54-58 and Table 2). Signals are dimensionless
    (unit ``1``), time in s.

    Attributes
    ----------
    Tc : float
        Control-path time constant, s (double pole).
    Td : float
        Disturbance time constant, s (double pole).
    var_d : float
        Variance of the disturbance d(t), (output unit)^2.
    Tn : float
        Noise-filter time constant, s.
    zeta_wide, zeta_narrow : float
        Damping of the wide- and narrow-band noise filters, 1.
    sigma_n : float
        Standard deviation of the continuous noise n(t), output unit (>= 0).
    noise : str
        ``"wide"``, ``"narrow"`` or ``"mixed"``.
    butterworth_order : int
        1 or 2.
    mixed : str
        Reading of Eq. 58 (``"equal-variance"`` or ``"unit-gain"``).
    filter : str
        Analog filter in front of the sampler: ``"none"``, ``"butterworth"``, ``"kalman"``.
    h : float
        Sampling period the Butterworth filter is designed for (cut-off pi/h), s; the
        scenario's ``Ts`` is normally the same.
    """

    filter: str = param("none", choices=FILTERS, doc="analog filter in front of the sampler")
    h: float = param(0.2, "s", gt=0, what="the sampling period", doc="period the Butterworth filter is designed for")

    def __post_init__(self):
        super().__post_init__()  # validate(self): this record's fields and the parent's

    def model(self) -> Ch06Params:
        """The :class:`~looplab.plants.ch06.model.Ch06Params` part."""
        return Ch06Params(**{f.name: getattr(self, f.name) for f in fields(Ch06Params)})


@dataclass(frozen=True)
class PIDParams:
    """The chapter's PID ``k_P (1 + (h/T_I) z/(z-1) + (T_D/h)(z-1)/z)`` (Eq. 15).

    Attributes
    ----------
    k_P : float
        Proportional gain, command unit per output unit.
    T_I : float
        Integral time, s.
    T_D : float
        Derivative time, s.

    Defaults: Table 2's optimum without a filter.
    """

    k_P: float = param(0.9383, "1", doc="proportional gain")
    T_I: float = param(0.9647, "s", gt=0, doc="integral time")
    T_D: float = param(0.2199, "s", ge=0, doc="derivative time")

    def __post_init__(self):
        validate(self)


@dataclass(frozen=True)
class LQGParams:
    """The LQG's weight ``lam`` on u^2 in the cost, (output unit / command unit)^2; 0 is
    the chapter's minimum-variance LQG."""

    lam: float = param(0.0, ge=0)

    def __post_init__(self):
        validate(self)


class ChapterPID(ControllerModel):
    name = "pid"
    summary = "the chapter's PID (Eq. 15): looplab's PID.standard, backward integral, no derivative filter"
    Params = PIDParams
    plants = ("ch06",)

    def build(self, params: PIDParams, plant, Ts):
        return pid_controller(params.k_P, params.T_I, params.T_D, Ts)


class ChapterLQG(ControllerModel):
    name = "mv-lqg"
    summary = "the chapter's MV LQG benchmark (Eqs. 29-49), designed on the plant at the period Ts"
    Params = LQGParams
    plants = ("ch06",)

    def build(self, params: LQGParams, plant, Ts):
        return lqg_controller(design_lqg(plant, Ts, params.lam))


@register_plant
class Ch06(PlantModel):
    name = "ch06"
    summary = "book ch. 6: 1/(1+0.5s)^2 under a coloured disturbance and sensor noise, optional analog filter"
    source = "Blachuta & Grygiel, Sampled-Data PID Control and Anti-aliasing Filters, Eqs. 54-58, Table 2"
    Params = Ch06PlantParams
    controllers: ClassVar[dict] = {"pid": ChapterPID(), "mv-lqg": ChapterLQG()}
    default_controller = "pid"

    def system(self, params: Ch06PlantParams):
        return ch06_plant(build_system(params.model(), params.filter, params.h))

    def scenario(self) -> Scenario:
        return Scenario(Ts=0.2, duration=200.0, reference={}, substeps=40, noise=dict(NOISE))
