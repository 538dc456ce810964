"""The chapter's two manoeuvres as steering-wheel histories (the measured inputs of the text
are not printed, so both are synthetic and stated):

* **step steer** (Sect. 4): 180 deg of the steering wheel clockwise (a right turn: ISO
  ``delta_sw`` < 0) at 50 km/h, ramped in ``STEP_RAMP`` s from ``T_ON`` (a step a driver can
  give; assumed);
* **double lane change** at 80 km/h: no path is printed (Fig. 31 missing), so a synthetic
  open-loop profile stands for ISO 3888-1: a full sine period of amplitude ``DLC_AMPLITUDE``
  over ``DLC_PERIOD`` s (out into the other lane), ``DLC_HOLD`` s straight, and the mirrored
  sine (back); the study reports the lateral offset it gives (about 3.5 m, the ISO lane offset).

Each is a recorded signal of the plant's disturbance input ``delta_sw`` held per ``DT`` s,
10 s long as the chapter's runs (the engine holds the last row past its end), and a speed
(:func:`speed`) that the scenario sets as the initial state ``v_x`` (the car rolls freely from
it: no drive torque is printed).
"""

from __future__ import annotations

import math

import numpy as np

DT = 0.01
DURATION = 10.0
T_ON = 1.0
STEP_SW = -math.pi  # 180 deg clockwise
STEP_RAMP = 0.2
STEP_SPEED = 50.0 / 3.6
DLC_AMPLITUDE = math.radians(40.0)
DLC_PERIOD = 1.5
DLC_HOLD = 1.0
DLC_SPEED = 80.0 / 3.6


def step_steer_angle(t: np.ndarray, angle: float = STEP_SW, ramp: float = STEP_RAMP, t_on: float = T_ON) -> np.ndarray:
    return angle * np.clip((np.asarray(t, dtype=float) - t_on) / ramp, 0.0, 1.0)


def dlc_angle(
    t: np.ndarray,
    amplitude: float = DLC_AMPLITUDE,
    period: float = DLC_PERIOD,
    hold: float = DLC_HOLD,
    t_on: float = T_ON,
) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    out = np.zeros_like(t)
    a = (t >= t_on) & (t < t_on + period)
    out[a] = amplitude * np.sin(2 * np.pi * (t[a] - t_on) / period)
    t2 = t_on + period + hold
    c = (t >= t2) & (t < t2 + period)
    out[c] = -amplitude * np.sin(2 * np.pi * (t[c] - t2) / period)
    return out


SPEEDS = {"step-steer": STEP_SPEED, "dlc": DLC_SPEED}


def speed(kind: str) -> float:
    """The initial speed of manoeuvre ``kind``, m/s."""
    if kind not in SPEEDS:
        raise ValueError(f"manoeuvre {kind!r}: allowed {', '.join(SPEEDS)}")
    return SPEEDS[kind]


def signal(kind: str, duration: float = DURATION, dt: float = DT) -> np.ndarray:
    """``(rows, 1)``: the steering-wheel angle (rad) of ``kind`` (``"step-steer"`` or
    ``"dlc"``), sampled at the middle of each hold (so a ramp is not late by half a sample)."""
    t = (np.arange(int(round(duration / dt)) + 1) + 0.5) * dt
    if kind == "step-steer":
        return step_steer_angle(t)[:, None]
    if kind == "dlc":
        return dlc_angle(t)[:, None]
    raise ValueError(f"manoeuvre {kind!r}: allowed {', '.join(SPEEDS)}")
