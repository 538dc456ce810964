"""The switched reluctance motor's small-signal speed loop of the book's chapter 4 (Song &
Liu, Eqs. 14-17, Sect. 6.1 parameters) in the registry.

``looplab simulate srm --controller fpid`` runs Fig. 16's case: a 100 rad/s speed step,
a 50 N m load at 10 s, under the fuzzy self-tuning PID; ``--controller cpid`` under the
chapter's C-PID (Kp = 5, Ki = 7, Kd = 2). ``looplab reproduce ch04`` compares them.

``srm-nl`` is the same loop with the nonlinear average torque of Eq. 12 in place of the
small-signal Eq. 14 (:mod:`.nonlinear`: the quasi-linear flux-linkage and torque
characteristics, what the chapter leaves out assumed and tagged).
"""

from __future__ import annotations

from ...controllers import fpid as _fpid  # noqa: F401  (registers fpid, cpid)
from ...registry import PlantModel, Scenario, register_plant
from .model import READINGS, SRMParams, srm_plant
from .nonlinear import CALIBRATIONS, SRMNonlinearParams, srm_nonlinear_plant

__all__ = [
    "CALIBRATIONS",
    "FIG16",
    "READINGS",
    "SRM",
    "SRMNonlinear",
    "SRMNonlinearParams",
    "SRMParams",
    "srm_nonlinear_plant",
    "srm_plant",
]

#: Fig. 16's run: period, length, set point, load step
FIG16 = {"Ts": 1e-3, "duration": 20.0, "omega_ref": 100.0, "t_load": 10.0, "load": 50.0}


@register_plant
class SRM(PlantModel):
    name = "srm"
    summary = "switched reluctance motor, small-signal speed loop (book ch. 4, Eqs. 14-17, Sect. 6.1); s, rad/s"
    source = (
        "Song & Liu, 'Application of improved PID controller in motor drive system', ch. 4 of PID Control (InTech 2011)"
    )
    Params = SRMParams
    default_controller = "fpid"

    def system(self, params: SRMParams):
        return srm_plant(params)

    def scenario(self) -> Scenario:
        f = FIG16
        return Scenario(
            Ts=f["Ts"],
            duration=f["duration"],
            reference={"omega_m": f["omega_ref"]},
            substeps=4,
            disturbances=((f["t_load"], f["duration"] + 1.0, f["load"], "T_L"),),
        )


@register_plant
class SRMNonlinear(SRM):
    name = "srm-nl"
    summary = (
        "switched reluctance motor, nonlinear average torque (book ch. 4, Eq. 12, quasi-linear flux; "
        "Eqs. 15-17, Sect. 6.1); s, rad/s"
    )
    Params = SRMNonlinearParams  # type: ignore[assignment]  # the nonlinear model's own parameters

    def system(self, params: SRMNonlinearParams):  # type: ignore[override]
        return srm_nonlinear_plant(params)
