"""The birotor's case of the two-rotor rig's board program (:mod:`looplab.deploy.export.program`).

The board program runs a controller record of the general engine (its kernel, packed
parameters and initial state) behind the engine's controller frame; this module says which
record an export of the double-rotor testbed runs: the scenario's own CTC or PID-FF
(:func:`looplab.plants.birotor.system.general_engine_records`) or a controller of
:mod:`looplab.plants.birotor.beyond` (sliding mode, CTC+RFPT) on the CTC's scenario, with
the exported model. ``spec`` is an :class:`~looplab.deploy.export.program.ExportSpec`.
"""

from __future__ import annotations

from dataclasses import replace

from ...plants.birotor import rfpt, smc
from ...plants.birotor.beyond import BEYOND
from ...plants.birotor.ctc import ctc_step
from ...plants.birotor.pid_ff import TABLE3, pid_ff_step
from ...plants.birotor.setup import BirotorScenario
from ...plants.birotor.system import ctc_frame, ctc_rfpt_frame, general_engine_records, pid_ff_frame, smc_frame

#: the scenario's own controllers, then those of plants/birotor/beyond (on the CTC's scenario)
OWN = ("ctc", "pid-ff")
CONTROLLERS = (*OWN, *BEYOND)
#: each controller's step (scalar signature) and its general form ``ctrl(s, p, frame, u)``,
#: which the controller frame calls
STEPS = {"ctc": ctc_step, "pid-ff": pid_ff_step, "smc": smc.smc_step, "ctc-rfpt": rfpt.ctc_rfpt_step}
FRAMES = {"ctc": ctc_frame, "pid-ff": pid_ff_frame, "smc": smc_frame, "ctc-rfpt": ctc_rfpt_frame}


def _own(controller: str) -> str:
    """The scenario controller a controller runs on (the beyond ones: the CTC's)."""
    return controller if controller in OWN else OWN[0]


def default_period(controller: str) -> float:
    """The controller's period: Table 3's for the PID-FF, the CTC's for the others."""
    return BirotorScenario(controller=_own(controller)).period


def beyond_record(spec):
    """The SMC / CTCRFPT record of an export (``spec.beyond``, or the defaults with ``spec.lam``);
    None for the scenario's own controllers."""
    if spec.controller in OWN:
        return None
    rec = spec.beyond if spec.beyond is not None else BEYOND[spec.controller](lam=spec.lam)
    if rec.name != spec.controller:
        raise ValueError(f"beyond={rec!r}: the parameters of {rec.name!r}, not of controller={spec.controller!r}")
    return rec


def scenario_for(spec, plant=None) -> BirotorScenario:
    """The paper's 85 s run of the exported controller (model ``spec.params``) on ``plant``
    (default: the model itself)."""
    own = _own(spec.controller)
    extra = {"pid": replace(TABLE3, Ts=spec.Ts)} if own == "pid-ff" else {"Ts": spec.Ts}
    return BirotorScenario(
        plant=spec.params if plant is None else plant,
        model=spec.params,
        controller=own,
        lam=spec.lam,
        inverse_gain=spec.inverse_gain,
        t_control=spec.k_start * spec.Ts,
        **extra,
    )


def records(spec, plant=None, scenario=None):
    """The general engine's records ``(plant, ctrl, ref, run, sensors, dist)`` of the export's
    run (:func:`scenario_for`, or ``scenario``), its controller the exported one."""
    s = scenario_for(spec, plant) if scenario is None else scenario
    return general_engine_records(s, beyond_record(spec))


def summary(spec) -> str:
    """One line naming the exported controller (the program's docstring)."""
    if spec.controller == OWN[0]:
        return f"CTC, Lambda = {spec.lam:g} 1/s"
    if spec.controller in OWN:
        return "PID with nonlinear feedforward (Table 3)"
    return f"{spec.controller}: {beyond_record(spec)!r}"
