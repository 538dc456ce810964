"""Run an exported board program's logic on the host, against the simulated testbed.

:func:`load_program` executes the program text in a fresh namespace (no hardware is
touched: the glue imports its modules only inside ``Hardware``), optionally with every
floating-point constant converted to a reduced-precision number type
(:mod:`.precision`). :func:`closed_loop` runs the program's per-period ``Loop`` (sensor
value in, command out) as the controller of the general engine's loop
(:func:`looplab.engine.mimo.simulate_system`, interpreted) on the general engine's records
of a run, so a board program can be scored with the simulator's IAE (Eq. 24 for the
double-rotor testbed) exactly as the simulator scores its own controller.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ...engine.frame import F_Y
from ...engine.mimo import simulate_system
from ...engine.system import SystemController
from .precision import NUMBER_TYPES, convert

#: the program's module constants that hold numbers the arithmetic reads
_NUMERIC = (
    "CTRL_PARAMS",
    "CTRL_STATE0",
    "TS",
    "SMOOTHER_T",
    "REF_PARAMS",
    "REF_STATE0",
    "U_LOWEST",
    "U_MAX",
    "U_SAT_MIN",
    "U_SAT_MAX",
    "DEG",
    "ANGLE_LIMIT",
    "SETPOINT_LIMIT",
    "KNOB_DEG",
    "INITIAL_SETPOINT",
    "SCHEDULE",
)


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
    return ns


def closed_loop(src: str, records, seed: int = 0, number: str = "float64", duty_quantized: bool = False):
    """Simulate the run of ``records`` (the general engine's ``(plant, ctrl, ref, run,
    sensors, dist)`` of one output and one input) with the program's ``Loop`` as the
    controller.

    The program receives the engine's measured output each period and its own schedule as
    its rough setpoint (``schedule_level``); it runs its own spin-up, smoother and
    saturation. ``duty_quantized``: the plant gets the command the two 16-bit PWM duties
    actually encode. Returns ``(result, r_board, iae)`` with ``iae`` the IAE on the
    program's own reference over the run's metric window.
    """
    ns = load_program(src, number)
    plant, ctrl, ref, run, sensors, dist = records
    Ts = float(ns["TS"])
    if abs(Ts - ctrl.Ts) > 1e-6 * ctrl.Ts:  # float30 holds 0.016 to ~5e-8
        raise ValueError(f"program period {Ts!r} s differs from the run's {ctrl.Ts!r} s")
    prog = ns["Loop"]()
    refs: list = []
    f = float(ns["PWM_FREQ"])
    num = NUMBER_TYPES[number]

    def step(s, p, frame, u):  # the general controller signature, interpreted only
        k = prog.k
        sp = ns["schedule_level"](k * Ts)
        uc, r_b, _ = prog.step(num(float(frame[F_Y, 0])), sp)
        refs.append(float(r_b))
        if duty_quantized:
            _, _, _, d1, d2 = ns["rotor_duties"](uc)
            u[0] = (d1 - d2) / (65535.0 * f)  # pulse difference: the signed command applied
        else:
            u[0] = float(uc)

    board = SystemController(step, np.zeros(1), np.zeros(1), ctrl.Ts, name=f"board-{number}")
    # the program runs its own spin-up, so the engine calls it from the first period
    res = simulate_system(plant, board, ref, replace(run, t_control=0.0), sensors, dist, seed=seed, backend="python")
    r_b = np.array(refs)
    n = min(len(r_b), len(res.time))
    t, y = res.time[:n], res[plant.outputs[0]][:n]
    t0, t1 = run.metric_window if run.metric_window is not None else (run.t_control, run.duration)
    m = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    iae = float(np.sum(np.abs(r_b[:n][m] - y[m])) * Ts) if res.status == "ok" else math.inf
    return res, r_b, iae


STEP_REPLAY = """
import prog, struct, binascii
raw = binascii.unhexlify(open('/trace.hex').read())
s = list(prog.CTRL_STATE0)
P = prog.CTRL_PARAMS
step = prog.CONTROLLER_STEP
out = []
for i in range(len(raw) // 40):
    y, v, r, rd, rdd = struct.unpack_from('<5d', raw, 40 * i)
    out.append(struct.pack('<d', step(s, P, y, v, r, rd, rdd)))
print(binascii.hexlify(b''.join(out)).decode())
"""


def micropython_steps(src: str, rows) -> np.ndarray:
    """The program's controller step in MicroPython over ``rows`` of (y, v, r, r', r'')
    from a fresh state; inputs and outputs cross as exact IEEE doubles (hex)."""
    import binascii

    from .micropython import run_micropython

    hexin = binascii.hexlify(np.ascontiguousarray(rows, dtype="<f8").tobytes()).decode()
    out = run_micropython(STEP_REPLAY, files={"/lib/prog.py": src, "/trace.hex": hexin})
    return np.frombuffer(binascii.unhexlify(out.strip()), dtype="<f8")
