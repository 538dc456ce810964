"""Book chapter 9 (Tamura and Ohmori) in the registry: Example 1, the missile of Bar-Kana
and Kaufman (n = 8, m = 2, Case A: CB = 0, CAB > 0) and Example 2, an unstable 4-state
plant (Case B: CB > 0), each with the chapter's reference model and its adaptive PID.

The constant disturbances ``d_i`` (state) and ``d_o`` (output) are a constant state
``bias`` (= 1, derivative 0) appended to the plant: ``[[A, d_i], [0, 0]]``, ``[C, d_o]``, so
the plant is one python-control ``StateSpace`` through :func:`looplab.plants.lti.from_lti`
(states ``x0..x{n-1}`` are the chapter's ``x_1..x_n``, ``x{n}`` the bias).

``looplab simulate ch09-missile --controller adaptive-pid`` runs the chapter's loop (its
reference model when the scenario names no set point); ``looplab reproduce ch09`` the study.
Every OCR reconstruction is a parameter (:mod:`looplab.plants.ch09.model`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from ...controllers.adaptive_pid import AdaptivePIDParams, adaptive_pid
from ...core.params import param, validate
from ...registry import ControllerModel, PlantModel, Scenario, register_plant
from .model import A_ROW7, B_SIGN, C_EX2, C_ROW1, D_I, Example, missile, unstable

__all__ = ["Missile", "MissileParams", "Unstable", "UnstableParams", "controller_of", "reference_of", "system_of"]


def system_of(ex: Example, name: str, A=None, u_limit: float | None = None):
    """The engine plant of an example (``A`` overrides the plant's A: a perturbed plant;
    ``u_limit``: the engine saturates every command at +-u_limit)."""
    import control

    A = ex.A if A is None else np.asarray(A, dtype=float)
    n, m = ex.B.shape
    Aa = np.zeros((n + 1, n + 1))
    Aa[:n, :n] = A
    Aa[:n, n] = ex.d_i
    Ba = np.vstack([ex.B, np.zeros((1, m))])
    Ca = np.hstack([ex.C, ex.d_o[:, None]])
    from ..lti import from_lti

    sys = control.ss(Aa, Ba, Ca, np.zeros((m, m)))
    x0 = np.zeros(n + 1)
    x0[n] = 1.0
    units = {"time": "s", **{f"y{i + 1}": "1" for i in range(m)}, **{f"u{i + 1}": "1" for i in range(m)}}
    return from_lti(
        sys,
        name=name,
        inputs=[f"u{i + 1}" for i in range(m)],
        outputs=[f"y{i + 1}" for i in range(m)],
        x0=x0,
        units=units,
        u_min=None if u_limit is None else -float(u_limit),
        u_max=None if u_limit is None else float(u_limit),
    )


def reference_of(ex: Example, outputs, Ts: float):
    """The chapter's reference model (Eqs. 3-4) as the engine's reference generator."""
    from ...engine.references import reference_model

    nm = ex.A_M.shape[0]
    if ex.u_M.size:
        B, cmds = ex.B_M, [float(v) for v in ex.u_M]
    else:
        B, cmds = np.zeros((nm, 1)), [0.0]
    return reference_model(outputs, ex.A_M, B, ex.C_M, cmds, Ts, x0=ex.x_M0)


def chapter_params(ex: Example, loop: str = "solve", **changes) -> AdaptivePIDParams:
    """The chapter's controller settings of an example (Case B: ``loop`` and the plant's CB)."""
    g = (float(ex.Gamma),)
    case_b = ex.case == "B"
    base = AdaptivePIDParams(
        case=ex.case,
        H1=tuple(float(v) for v in np.diag(ex.H1)),
        H2=tuple(float(v) for v in np.diag(ex.H2)),
        gamma_I=float(ex.gamma_I),
        Gamma_P1=g,
        Gamma_D1=g,
        Gamma_P2=g,
        Gamma_D2=g,
        loop=loop if case_b else "delay",
        cb=tuple(float(v) for v in (ex.C @ ex.B).ravel()) if case_b and loop == "solve" else (),
    )
    return replace(base, **changes)


def controller_of(ex: Example, Ts: float, loop: str = "solve", u_limit: float | None = None, **changes):
    """The chapter's adaptive PID of an example (``u_limit``: the plant's of :func:`system_of`)."""
    m = ex.B.shape[1]
    lim = None if u_limit is None else (float(u_limit),) * m
    neg = None if lim is None else tuple(-v for v in lim)
    return adaptive_pid(chapter_params(ex, loop, **changes), m, Ts, u_min=neg, u_max=lim)


@dataclass(frozen=True)
class MissileParams:
    """Readings of Example 1's OCR defects (see :mod:`looplab.plants.ch09.model`).

    Attributes
    ----------
    a_row7 : str
        ``"symmetric"`` or ``"shifted"``.
    b : str
        ``"printed"`` or ``"positive"``.
    c_row1 : str
        ``"append"`` or ``"shifted"``.
    d_i : str
        ``"leading"`` or ``"trailing"``.
    """

    a_row7: str = param("symmetric", choices=tuple(A_ROW7), doc="reading of A's row 7")
    b: str = param("printed", choices=tuple(B_SIGN), doc="reading of B's sign")
    c_row1: str = param("append", choices=tuple(C_ROW1), doc="reading of C's row 1")
    d_i: str = param("leading", choices=tuple(D_I), doc="reading of D_i")

    def __post_init__(self):
        validate(self)

    def example(self) -> Example:
        return missile(self.a_row7, self.b, self.c_row1, self.d_i)


@dataclass(frozen=True)
class UnstableParams:
    """Reading of Example 2's C (see :mod:`looplab.plants.ch09.model`).

    Attributes
    ----------
    c : str
        ``"identity"`` or ``"printed-rows-2-3"``.
    """

    c: str = param("identity", choices=tuple(C_EX2), doc="reading of Example 2's C")

    def __post_init__(self):
        validate(self)

    def example(self) -> Example:
        return unstable(self.c)


@dataclass(frozen=True)
class ChapterAdaptivePIDParams:
    """The chapter's adaptive PID on its own example (Eqs. 5, 18-20; defaults: Section 5).

    Attributes
    ----------
    h1, h2 : float
        Every ``h_1j``, ``h_2j`` (Case B: h2 is 0).
    gamma : float
        Every Gamma (times I), 1.
    gamma_I : float
        Eq. 18's scalar, 1.
    loop : str
        Case B's algebraic loop: ``"solve"`` (with the plant's CB) or ``"delay"``.
    """

    h1: float = param(-1.0, "1", doc="every h_1j; <= 0: the chapter's")
    h2: float = param(-1.0, "1", doc="every h_2j (Case A); < 0: the chapter's")
    gamma: float = param(1.0, "1", gt=0, doc="every Gamma (times I)")
    gamma_I: float = param(1.0, "1", gt=0, doc="Eq. 18's scalar")
    loop: str = param("solve", choices=("solve", "delay"), doc="Case B's algebraic loop")

    def __post_init__(self):
        validate(self)


class _ChapterController(ControllerModel):
    name = "adaptive-pid"
    summary = "the chapter's adaptive PID (Eqs. 5, 18-19) with the example's settings; Case B's loop solved"
    Params = ChapterAdaptivePIDParams

    def build(self, params, plant, Ts):
        from ..lti import lti_matrices

        if plant.name not in _SETTINGS:
            raise ValueError(f"controller adaptive-pid: bound to {', '.join(_SETTINGS)}, not {plant.name!r}")
        ex = _SETTINGS[plant.name]()
        _, B, _, C, _ = lti_matrices(plant)
        ch = {"gamma_I": params.gamma_I}
        g = (params.gamma,)
        ch.update(Gamma_P1=g, Gamma_D1=g, Gamma_P2=g, Gamma_D2=g)
        if params.h1 > 0:
            ch["H1"] = (params.h1,)
        if params.h2 >= 0 and ex.case == "A":
            ch["H2"] = (params.h2,)
        if ex.case == "B":
            ch["loop"] = params.loop
            ch["cb"] = tuple((C @ B).ravel()) if params.loop == "solve" else ()
        return adaptive_pid(chapter_params(ex, **ch), ex.B.shape[1], Ts, u_min=plant.u_min, u_max=plant.u_max)


#: the chapter's controller settings per plant (the readings do not change them)
_SETTINGS = {"ch09-missile": missile, "ch09-unstable": unstable}


class _Chapter09(PlantModel):
    default_controller = "adaptive-pid"
    controllers: ClassVar[dict] = {"adaptive-pid": _ChapterController()}

    def system(self, params):
        return system_of(params.example(), self.name)

    #: controller period (s) and RK4 steps per period: see looplab.studies.ch09.study.TS
    Ts: float = 1e-3
    substeps: int = 2

    def scenario(self) -> Scenario:
        return Scenario(Ts=self.Ts, duration=100.0, reference={}, substeps=self.substeps)

    def records(self, params, controller, cparams, scenario):
        from ...engine.references import steps

        plant = scenario.initial_state(self.system(params))
        ctrl = controller.build(cparams, plant, scenario.Ts)
        if scenario.reference:
            ref = steps(plant.outputs, scenario.reference)
        else:
            ref = reference_of(params.example(), plant.outputs, scenario.Ts)
        return plant, ctrl, ref, scenario.run(), scenario.sensors(), scenario.disturbance()


@register_plant
class Missile(_Chapter09):
    name = "ch09-missile"
    summary = "chapter 9 Example 1: missile (Bar-Kana & Kaufman 1985), n=8, m=2, Case A (CB=0, CAB=2073 I)"
    source = "Tamura & Ohmori, PID Control, Implementation and Tuning (InTech 2011), ch. 9, Example 1"
    Params = MissileParams
    Ts = 1e-4  # the sampled derivative loop's gain CAB K_D1 Ts must stay well below 1
    substeps = 1


@register_plant
class Unstable(_Chapter09):
    name = "ch09-unstable"
    summary = "chapter 9 Example 2: unstable 4-state plant, m=2, Case B (CB=I)"
    source = "Tamura & Ohmori, PID Control, Implementation and Tuning (InTech 2011), ch. 9, Example 2"
    Params = UnstableParams
