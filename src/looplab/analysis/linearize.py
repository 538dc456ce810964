"""Linearisation of a plant around an operating point: registered plants by name, records
of the general engine, python-control objects out.

The numerics live with the engine's records (:mod:`looplab.engine.linearize`, so that
:meth:`looplab.registry.PlantModel.linearize` can reach them without importing upward);
this module adds the registered plant by name.
"""

from __future__ import annotations

from ..engine.linearize import (  # noqa: F401  (the public names of the analysis layer)
    LinearPlant,
    disturbance_values,
    linearize_controller,
    linearize_plant,
    operating_point,
    prune,
)
from ..engine.system import SystemPlant


def linearize(plant, x0=None, u0=None, at: dict | None = None, w0=None, **settings) -> LinearPlant:
    """:class:`LinearPlant` of a plant around ``(x0, u0)`` or the equilibrium at ``at``.

    ``plant`` is a registered name (``looplab list`` names them), a :class:`looplab.registry.PlantModel`
    (then ``settings`` are its parameters by name) or a
    :class:`~looplab.engine.system.SystemPlant`. ``lin.ss`` is the python-control
    ``StateSpace`` of the delay-free part, ``lin.frd(w)`` the response with the dead times
    exact, ``lin.discretize(Ts)`` the exact sampled plant. ``w0``: the plant's disturbance
    inputs at these operating values, by name or in order (default zeros), for a plant whose
    equilibrium needs them (BSM1's influent)::

        from looplab.analysis.linearize import linearize
        lin = linearize("hover", at={"y1": 0.2})
    """
    if not isinstance(plant, SystemPlant):
        from .. import registry as R

        pm = R.plant(plant) if isinstance(plant, str) else plant
        plant = pm.system(pm.Params(**settings))
    elif settings:
        raise ValueError(f"settings {sorted(settings)}: only with a registered plant, not a SystemPlant")
    return linearize_plant(plant, x0, u0, at, w0=w0)
