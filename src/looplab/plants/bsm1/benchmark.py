"""The benchmark protocol (Copp 2002): steady state under the constant influent, then the
14-day dynamic influent from it, evaluated over days 7-14."""

from __future__ import annotations

import json
import os
import time
from dataclasses import replace
from typing import Any

import numpy as np

from .evaluation import evaluate
from .influent import influent
from .simulate import (
    CONTROLS,
    DefaultControl,
    closed_loop_steady_state,
    end_of_run,
    polish,
    run_default_control,
    run_open_loop,
)

REFERENCE = os.path.join(os.path.dirname(__file__), "reference", "bsm2_python_steady_state.json")
#: the controller period (and ROS2 step) of the default strategy's runs, d (30 s): the
#: oxygen loop (K = 500 1/d per g/m3, T_i = 1.44 min) needs it well under its ~6 min lag
DEFAULT_TS = 1.0 / 2880.0
STARTS = ("steady-state", "dry-after-dry")
SENSORS: dict[str, dict[str, Any]] = {
    "ideal": {},
    "cost2002": {"no3_sensor_delay": 10.0 / 1440.0, "no3_sensor_sigma": 0.1},
}


def reference_state() -> np.ndarray:
    """bsm2-python's 200-day open-loop state (stored by ``reference/regenerate.py``)."""
    with open(REFERENCE) as f:
        return np.array(json.load(f)["state"])


def open_loop_steady_state() -> np.ndarray:
    """looplab's open-loop equilibrium, by Newton from the stored bsm2-python state (a start
    guess only: the equilibrium is that of looplab's own equations)."""
    return polish(reference_state())


def benchmark_run(
    influent_kind: str = "dry",
    control: str = "default",
    path: str | None = None,
    days: float = 14.0,
    Ts: float | None = None,
    sensor: str = "ideal",
    backend: str = "numba",
    control_params: DefaultControl = DefaultControl(),
    window=(7.0, 14.0),
    jacobian_every: int = 1,
    start: str = "steady-state",
) -> dict:
    """One benchmark run; returns the evaluation, the steady-state commands, the wall time
    and the run itself under ``"result"`` (not JSON). ``jacobian_every``: ROS2 steps on one
    Jacobian in the dynamic run (the W-method; 5 changes the dry 14-day averages by at most
    0.03 % at the 30-s step, benchmarks/bench_bsm1.py).

    ``start`` (default strategy only): ``"steady-state"``, the closed-loop equilibrium of the
    constant influent; ``"dry-after-dry"``, the benchmark protocol's start (Copp 2002: the
    constant influent, then 14 days of dry weather, then the evaluated file), the state at
    the end of a first 14-day dry run, with its PI integrals. On
    the dry file with the COST 2002 sensor it gives AE 7241.22 kWh/d, NH4 2.523, NO3 12.429
    (the chapter's Benchmark row: 7241.27, 2.528, 12.439)."""
    if start not in STARTS:
        raise ValueError(f"--start={start!r}: allowed {', '.join(STARTS)}")
    if start != "steady-state" and control != "default":
        raise ValueError(f"--start={start!r}: only with --control default (the open loop starts at its steady state)")
    if not (isinstance(jacobian_every, int) and jacobian_every >= 1):
        raise ValueError(f"--jacobian-every={jacobian_every!r}: must be a whole number >= 1")
    if control not in CONTROLS:
        raise ValueError(f"--control={control!r}: allowed {', '.join(CONTROLS)}")
    if sensor not in SENSORS:
        raise ValueError(f"--sensor={sensor!r}: allowed {', '.join(SENSORS)}")
    signal = influent(influent_kind, path)  # a bad influent or file: one line before any work
    if days < window[1]:
        window = (days / 2.0, days)
    Ts = DEFAULT_TS if Ts is None else Ts
    x_ol = open_loop_steady_state()
    t0 = time.time()
    if control == "open-loop":
        res = run_open_loop(x_ol, days - Ts, Ts, influent_kind, path, backend=backend, jacobian_every=jacobian_every)
        start_u = {}
    else:
        cp = replace(control_params, **SENSORS[sensor])
        x_cl, kla5, q_intr = closed_loop_steady_state(x_ol, cp, Ts=Ts, backend=backend)
        if start == "dry-after-dry":
            first = run_default_control(x_cl, kla5, q_intr, "dry", 14.0, Ts, cp, backend=backend)
            if first.status != "ok":
                raise RuntimeError(f"BSM1 first dry run {first.status} at t = {first.metrics['t_stop']:g} d")
            x_cl, kla5, q_intr = end_of_run(first)
        res = run_default_control(
            x_cl, kla5, q_intr, influent_kind, days, Ts, cp, path, backend=backend, jacobian_every=jacobian_every
        )
        start_u = {"kla5": kla5, "q_intr": q_intr}
    wall = time.time() - t0
    if res.status != "ok":
        raise RuntimeError(f"BSM1 {influent_kind} run {res.status} at t = {res.metrics['t_stop']:g} d")
    return {
        "influent": influent_kind,
        "control": control,
        "sensor": sensor,
        "Ts_d": Ts,
        "days": days,
        "jacobian_every": jacobian_every,
        "start": start,
        "steady_state_commands": start_u,
        "evaluation": evaluate(res, window, signal),
        "wall_s": wall,
        "result": res,
    }
