"""Run an exported board program's logic on the host, against the simulated testbed.

:func:`load_program` executes the program text in a fresh namespace (no hardware is
touched: the glue imports its modules only inside ``Hardware``), optionally with every
floating-point constant converted to a reduced-precision number type
(:mod:`.precision`). :func:`closed_loop` runs the program's per-period ``Loop`` (sensor
value in, command out) as the controller of the general engine's loop
(:func:`looplab.engine.mimo.simulate_system`, interpreted), so a board program can be
scored with Eq. 24 exactly as the simulator scores its own controller.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ...engine.frame import F_Y
from ...engine.mimo import simulate_system
from ...engine.system import SystemController
from ...plants.birotor.setup import BirotorScenario
from ...plants.birotor.system import general_engine_records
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


def closed_loop(
    src: str, scenario: BirotorScenario, seed: int = 0, number: str = "float64", duty_quantized: bool = False
):
    """Simulate ``scenario`` with the program's ``Loop`` as the controller.

    The program receives the engine's measured angle each period and the scenario's
    schedule as its rough setpoint (``schedule_level``); it runs its own spin-up,
    smoother and saturation. ``duty_quantized``: the plant gets the command the two
    16-bit PWM duties actually encode. Returns ``(result, r_board, iae)`` with ``iae``
    Eq. 24 on the program's own reference over the scenario's metric window.
    """
    ns = load_program(src, number)
    plant, _, ref, run, sensors, dist = general_engine_records(scenario)
    Ts = float(ns["TS"])
    if abs(Ts - scenario.period) > 1e-6 * scenario.period:  # float30 holds 0.016 to ~5e-8
        raise ValueError(f"program period {Ts!r} s differs from the scenario's {scenario.period!r} s")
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

    ctrl = SystemController(step, np.zeros(1), np.zeros(1), scenario.period, name=f"board-{number}")
    # the program runs its own spin-up, so the engine calls it from the first period
    res = simulate_system(plant, ctrl, ref, replace(run, t_control=0.0), sensors, dist, seed=seed, backend="python")
    r_b = np.array(refs)
    n = min(len(r_b), len(res.time))
    t, y = res.time[:n], res["alpha"][:n]
    t0, t1 = scenario.metric_window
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


def scenario_for(spec, plant=None) -> BirotorScenario:
    """The paper's 85 s run of the exported controller (model ``spec.params``) on
    ``plant`` (default: the model itself)."""
    from ...plants.birotor.pid_ff import TABLE3

    extra = {"pid": replace(TABLE3, Ts=spec.Ts)} if spec.controller == "pid-ff" else {"Ts": spec.Ts}
    return BirotorScenario(
        plant=spec.params if plant is None else plant,
        model=spec.params,
        # smc, ctc-rfpt run on the CTC's scenario (looplab.plants.birotor.beyond)
        controller="pid-ff" if spec.controller == "pid-ff" else "ctc",
        lam=spec.lam,
        inverse_gain=spec.inverse_gain,
        t_control=spec.k_start * spec.Ts,
        **extra,
    )


def check_program(src: str, spec, seed: int = 1, micropython: bool = True, plant=None) -> dict:
    """Eq. 24 of the paper's run on ``plant`` (default: the exported model): the
    simulator's controller, the program's loop in double, float32 and CircuitPython's
    30-bit floats, and with the PWM duty quantisation; and the MicroPython step against
    CPython's on the simulated trace. With a ``plant`` other than the model, also the
    simulator's controller with the exact model (``iae_exact_model``)."""
    from .micropython import unavailable_reason

    s = scenario_for(spec, plant)

    def simulate_scenario(sc, seed):
        """The general engine's run of ``sc`` under the exported controller (interpreted;
        smc and ctc-rfpt replace the scenario's CTC, with the scenario's controller model)."""
        pl, c, ref, run, sens, dist = general_engine_records(sc)
        if spec.controller in ("smc", "ctc-rfpt"):
            from .program import FRAMES

            p, s0 = replace(spec, params=sc.controller_model).controller_arrays()
            c = SystemController(FRAMES[spec.controller], p, np.array(s0, float), spec.Ts, name=spec.controller)
        return simulate_system(pl, c, ref, run, sens, dist, seed=seed, backend="python")

    nat = simulate_scenario(s, seed=seed)
    out = {
        "scenario": {
            "controller": spec.controller,
            "lambda": s.lam if spec.controller != "pid-ff" else None,
            "actuator": s.plant.actuator,
            "seed": seed,
            "metric_window": list(s.metric_window),
        },
        "iae_simulator": nat.metrics["iae"],
    }
    if plant is not None:
        out["iae_exact_model"] = simulate_scenario(s.replace(model=None), seed=seed).metrics["iae"]
    for number in ("float64", "float32", "float30"):
        out[f"iae_board_{number}"] = closed_loop(src, s, seed=seed, number=number)[2]
    out["iae_board_duty_quantized"] = closed_loop(src, s, seed=seed, duty_quantized=True)[2]
    why = unavailable_reason() if micropython else "not requested"
    if why is None:
        ns = load_program(src)
        k0 = int(math.ceil(s.t_control / s.period - 1e-9))
        names = ("alpha_meas", "alpha_meas_rate", "alpha_ref", "alpha_ref_d", "alpha_ref_dd")
        rows = np.column_stack([nat[n][k0:] for n in names])
        st = list(ns["CTRL_STATE0"])
        u_cpy = np.array([ns["CONTROLLER_STEP"](st, ns["CTRL_PARAMS"], *map(float, r)) for r in rows])
        u_mpy = micropython_steps(src, rows)
        out["micropython_steps"] = len(rows)
        out["micropython_max_rel_diff"] = float(np.max(np.abs(u_mpy - u_cpy)) / np.max(np.abs(u_cpy)))
    else:
        out["micropython"] = f"not run: {why}"
    return out
