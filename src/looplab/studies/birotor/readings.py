"""The paper's ambiguous readings as named combinations, and the integration choice.

A *reading* is an actuator form of Eq. 17 (``BirotorParams.actuator``: ``delay``, ``lag``
or ``taylor``) together with an inverse-model gain of Eq. 23
(``BirotorScenario.inverse_gain``: ``consistent`` 2/(A L) or the ``printed`` 2L/A),
written ``"delay/consistent"``. Which reading reproduces the paper is measured by
:mod:`looplab.studies.birotor.reproduce`, not assumed here.
"""

from __future__ import annotations

from ...plants.birotor.model import ACTUATORS, INVERSE_GAINS, BirotorParams
from ...plants.birotor.setup import BirotorScenario

READINGS = tuple(f"{a}/{g}" for a in ACTUATORS for g in INVERSE_GAINS)

#: integration of the plant: the package default (RK4, 4 ms inner step) and the
#: paper's script (explicit Euler at the 0.016 s control period)
INTEGRATIONS = {
    "rk4-4ms": {"integrator": "rk4", "inner_step": 0.004},
    "euler-16ms": {"integrator": "euler", "inner_step": 0.016},
}
DEFAULT_INTEGRATION = "rk4-4ms"


def parse(reading: str) -> tuple[str, str]:
    """``"delay/consistent"`` -> ``("delay", "consistent")``; anything else is an error."""
    parts = str(reading).split("/")
    if len(parts) != 2 or parts[0] not in ACTUATORS or parts[1] not in INVERSE_GAINS:
        raise ValueError(f"reading={reading!r}: allowed {', '.join(READINGS)}")
    return parts[0], parts[1]


def default_reading() -> str:
    """The reading the package's defaults select (``BirotorParams`` and ``BirotorScenario``)."""
    return f"{BirotorParams().actuator}/{BirotorScenario().inverse_gain}"


def scenario(
    reading: str, base: BirotorScenario | None = None, integration: str = DEFAULT_INTEGRATION, **changes
) -> BirotorScenario:
    """``base`` (default: the package's defaults) under ``reading`` and ``integration``.

    The actuator form is set on the plant and on the controller's model alike (the
    controllers do not read it; the robustness study alters only the plant's numbers).
    """
    act, gain = parse(reading)
    if integration not in INTEGRATIONS:
        raise ValueError(f"integration={integration!r}: allowed {', '.join(INTEGRATIONS)}")
    base = BirotorScenario() if base is None else base
    model = None if base.model is None else base.model.replace(actuator=act)
    return base.replace(
        plant=base.plant.replace(actuator=act), model=model, inverse_gain=gain, **INTEGRATIONS[integration], **changes
    )
