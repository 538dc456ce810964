"""Which BSM1 state derivatives may depend on which states: the structural pattern of the
Jacobian, for the engine's grouped forward differences (ROS2 forms ``J`` from one slope per
group of columns that share no row: 14 slopes for BSM1's 145 columns instead of 145;
:func:`looplab.engine.integrators.jacobian_groups`).

The pattern must hold every dependence, not only the nonzeros of one numeric Jacobian: the
Takacs settler's flux switches (the lesser of two layers' fluxes, the threshold ``X_t``
above the feed, the clipped settling velocity) make some dependences exactly zero on part
of the state space, and a dependence missed there would mix two columns' slopes where it
is not zero. So the pattern is probed at ``PROBES`` random states spread over orders of
magnitude (reactor and soluble concentrations 0.01 to 1000 g/m3, settler TSS 1 to 10^4
g/m3, so that each layer is by chance above and below its neighbours and ``X_t``), every
command and influent value random and nonzero (a zero K_La or flow would hide its terms),
each column perturbed by a small (1e-6) and a large (30 %) relative step: ``(i, j)`` is in
it where ``f_i`` changed. Measured: the pattern stops growing after 4 probes (609, 615,
621 entries after 1, 2, 4; 621 up to 16, and 621 from another spread of states), and the
numeric Jacobians at the stored steady state, at bsm2-python's start, at the commands'
limits and at random states of another seed lie inside it (tests/test_integrators.py).

The code is in :mod:`.model`, beside the kernel it probes (``bsm1_system`` sets the
pattern); this module names it.
"""

from __future__ import annotations

from .model import PROBE_STEPS, PROBES, _probe_point, jacobian_pattern

__all__ = ["PROBES", "PROBE_STEPS", "_probe_point", "jacobian_pattern"]
