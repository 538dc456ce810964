"""Run an exported board program's logic on the host, against the simulated testbed.

:func:`load_program` executes the program text in a fresh namespace (no hardware is
touched: the glue imports its modules only inside ``Hardware``), optionally with every
floating-point constant converted to a reduced-precision number type
(:mod:`.precision`). :func:`closed_loop` runs the program's per-period ``Loop`` (sensor
value in, command out) as the controller of the engine's loop, so a board program can
be scored with Eq. 24 exactly as the simulator scores its own controller.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ...engine.simulate import simulate as engine_simulate
from ...engine.spec import Controller
from ...setups.birotor import BirotorScenario, build
from .precision import NUMBER_TYPES, convert

#: the program's module constants that hold numbers the arithmetic reads
_NUMERIC = ("CTRL_PARAMS", "CTRL_STATE0", "TS", "SMOOTHER_T", "PHI_DATA", "GAM", "U_LOWEST", "U_MAX", "DEG",
            "ANGLE_LIMIT", "SETPOINT_LIMIT", "KNOB_DEG", "INITIAL_SETPOINT", "SCHEDULE")


def load_program(src: str, number: str = "float64") -> dict:
    """Namespace of the program ``src``; ``number``: float64, float32 or float30."""
    if number not in NUMBER_TYPES:
        raise ValueError(f"number={number!r}: allowed {', '.join(NUMBER_TYPES)}")
    ns: dict = {"__name__": "looplab_board_program"}
    exec(compile(src, "board_program.py", "exec"), ns)
    if number != "float64":
        t = NUMBER_TYPES[number]
        for name in _NUMERIC:
            if name in ns:
                ns[name] = convert(ns[name], t)
        ns["PHI"] = ns["Mat"](4, 4, ns["PHI_DATA"])
    return ns


def closed_loop(src: str, scenario: BirotorScenario, seed: int = 0, number: str = "float64",
                duty_quantized: bool = False):
    """Simulate ``scenario`` with the program's ``Loop`` as the controller.

    The program receives the engine's measured angle each period and the scenario's
    schedule as its rough setpoint (``schedule_level``); it runs its own spin-up,
    smoother and saturation. ``duty_quantized``: the plant gets the command the two
    16-bit PWM duties actually encode. Returns ``(result, r_board, iae)`` with ``iae``
    Eq. 24 on the program's own reference over the scenario's metric window.
    """
    ns = load_program(src, number)
    plant, _, ref, loop, sensor, dist = build(scenario)
    Ts = float(ns["TS"])
    if abs(Ts - scenario.period) > 1e-6 * scenario.period:  # float30 holds 0.016 to ~5e-8
        raise ValueError(f"program period {Ts!r} s differs from the scenario's {scenario.period!r} s")
    prog = ns["Loop"]()
    refs: list = []
    f = float(ns["PWM_FREQ"])
    num = NUMBER_TYPES[number]

    def step(cs, cp, y, v, r, rd, rdd):
        k = prog.k
        sp = ns["schedule_level"](k * Ts)
        u, r_b, _ = prog.step(num(float(y)), sp)
        refs.append(float(r_b))
        if duty_quantized:
            _, _, _, d1, d2 = ns["rotor_duties"](u)
            return (d1 - d2) / (65535.0 * f)  # pulse difference: the signed command applied
        return float(u)

    ctrl = Controller(step, np.zeros(1), np.zeros(1), Ts, name=f"board-{number}")
    # the program runs its own spin-up, so the engine calls it from the first period
    res = engine_simulate(plant, ctrl, ref, replace(loop, t_control=0.0), sensor, dist, seed=seed,
                          backend="python")
    r_b = np.array(refs)
    n = min(len(r_b), len(res.time))
    t, y = res.time[:n], res["y"][:n]
    t0, t1 = scenario.metric_window
    m = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    iae = float(np.sum(np.abs(r_b[:n][m] - y[m])) * Ts) if res.status == "ok" else math.inf
    return res, r_b, iae

