"""The birotor as a plant of the general engine: the model's own kernels behind the
general signatures (one input, the signed pulse width; one output, the tilt angle; one
disturbance input, a torque), so that any registered controller can run it. Kernels call
kernels by their global names, which the compiled backend rebinds to their twins: hence
the imports by name."""
from __future__ import annotations

from ..._kernel import kernel
from ...engine.system import SystemPlant
from ...models import birotor as bm
from ...models.birotor import deriv as _deriv
from ...models.birotor import output as _output


@kernel
def birotor_deriv(x, uc, w, p, dx):
    """Eq. 20 with the delayed command ``uc[0]`` (its rate is not available here, so the
    Taylor reading of Eq. 17 sees 0) and the disturbance torque ``w[0]``."""
    _deriv(x, uc[0], 0.0, w, p, dx)


@kernel
def birotor_output(x, uc, p, y):
    y[0] = _output(x, p)


def birotor_system(params: bm.BirotorParams) -> SystemPlant:
    if params.actuator == "taylor":
        raise ValueError("actuator='taylor': the general engine does not pass the command's rate; use the own "
                         "controllers (ctc, pid-ff) or another reading")
    return SystemPlant(birotor_deriv, birotor_output, params.pack(), bm.initial_state(params),
                       states=("angle", "angle_rate", "a1", "a2"), inputs=("u",), outputs=("alpha",),
                       disturbances=("torque",), channels=((0, params.tau),), u_min=(-params.u_max,),
                       u_max=(params.u_max,), y_limit=(90.0,), name="birotor",
                       units={"time": "s", "alpha": "deg", "angle": "deg", "angle_rate": "deg/s", "u": "s",
                              "u_applied": "s", "torque": "N m", "a1": "s", "a2": "s"})
