"""Fluid power as kernels: valves (nominal flow per control edge, the square-root orifice law
smoothed near zero pressure drop, overlap/underlap and the dead zone), cylinder
chambers under the bulk modulus, friction, end stops, the spool's first- or second-order lag
from the rated step time (:mod:`.spool`), and the linearisation to K_q, K_c,
omega_h and the hydraulic damping.

Generic (no plant's numbers here): :mod:`looplab.plants.hydraulic_cylinder` (book ch. 10) is
one user. No library on PyPI models a hydraulic servo; the valve's flow is checked against
Jelali & Kroll's Eqs. 4.2-4.3 as an independent implementation writes them
(tests/test_fluid_power_valve.py).
"""

from .cylinder import (
    chamber_rate_a,
    chamber_rate_b,
    end_stop_force,
    friction_force,
    hydraulic_damping,
    natural_frequency,
)
from .orifice import sqrt_signed, sqrt_signed_smooth
from .spool import first_order_tau, second_order_wn, settling_time_unit, spool_accel_second, spool_rate_first
from .valve import (
    critical_flow_coefficients,
    dead_zone,
    dead_zone_inverse,
    edge_coefficient,
    valve_flow_a,
    valve_flow_a_edges,
    valve_flow_b,
    valve_flow_b_edges,
)

__all__ = [
    "chamber_rate_a",
    "chamber_rate_b",
    "critical_flow_coefficients",
    "dead_zone",
    "dead_zone_inverse",
    "edge_coefficient",
    "end_stop_force",
    "first_order_tau",
    "friction_force",
    "hydraulic_damping",
    "natural_frequency",
    "second_order_wn",
    "settling_time_unit",
    "spool_accel_second",
    "spool_rate_first",
    "sqrt_signed",
    "sqrt_signed_smooth",
    "valve_flow_a",
    "valve_flow_a_edges",
    "valve_flow_b",
    "valve_flow_b_edges",
]
