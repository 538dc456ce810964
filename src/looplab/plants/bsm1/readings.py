"""Readings of the chapter's "Benchmark" row (Table 6 of chapter 1: AE 7241.27 kWh/d,
NH4 2.528, NO3 12.439 g N/m3 over days 7-14 of the dry influent), each an explicit option.

The chapter names the strategy (Copp 2002's default PI loops) but not its sensors, its
controller period, its start or how its averages were taken. Each reading below changes
one of these and nothing in the model; :func:`benchmark_readings` runs them and reports
each one's AE (Eq. 35), NH4 and NO3 beside the printed row.

* ``ideal``: the default here (ideal sensors, PI every 30 s, from the closed-loop steady
  state of the constant influent, flow-weighted averages of every 30-s tick);
* ``time-average``: the same run, averages over time instead of weighted by Q_e;
* ``sampled-15min``: the same run, evaluated on the 15-min grid of the influent file;
* ``cost2002-sensor``: the nitrate sensor of Copp 2002 (class B0: 10 min dead time,
  noise sd 0.1 g N/m3; seed 0); ``cost2002-delay``: its dead time alone;
* ``kla5-max-240``: K_La5 limited to 240 1/d (10 1/h) instead of 360;
* ``controller-15s``: the PI every 15 s (nearer the benchmark's continuous PI);
* ``dry-after-dry``: the protocol's start (Copp 2002; Alex et al. 2008 Sect. 3: constant
  influent, then 14 days of dry weather, then the evaluated file): the evaluated run starts
  from the state where a first 14-day dry run ended (its plant state and PI integrals);
* ``dry-third-cycle``: one more 14-day dry run after ``dry-after-dry`` (is the start a
  periodic state by then?);
* ``protocol-cost2002``: ``dry-after-dry`` with the Copp 2002 nitrate sensor in both runs
  (the protocol's start and the strategy's sensor together);
* ``bsm1-2008-tuning``: the updated IWA tuning that bsm2-python and the 2008 MATLAB code
  use (K_O = 25, T_i = 0.002 d, T_t = 0.001 d; Q_intr K = 10000, T_i = 0.025 d,
  T_t = 0.015 d), ideal sensors.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .evaluation import evaluate
from .influent import influent
from .simulate import DefaultControl, closed_loop_steady_state, end_of_run, run_default_control

#: the chapter's Table 6 "Benchmark" row
PRINTED = {"ae": 7241.27, "S_NH": 2.528, "S_NO": 12.439}
READINGS = (
    "ideal",
    "time-average",
    "sampled-15min",
    "cost2002-sensor",
    "cost2002-delay",
    "kla5-max-240",
    "controller-15s",
    "dry-after-dry",
    "dry-third-cycle",
    "protocol-cost2002",
    "bsm1-2008-tuning",
)
TUNING_2008 = DefaultControl(k_o=25.0, ti_o=0.002, tt_o=0.001, k_n=10000.0, ti_n=0.025, tt_n=0.015)
_TS = 1.0 / 2880.0


def _row(ev: dict, avg_key: str = "effluent_avg") -> dict:
    a = ev[avg_key]
    row = {"ae": ev["ae"], "S_NH": a["S_NH"], "S_NO": a["S_NO"]}
    row["rel_to_printed"] = {k: (row[k] - v) / v for k, v in PRINTED.items()}
    return row


def benchmark_readings(x_open, names=READINGS, days: float = 14.0, backend: str = "numba") -> dict:
    """Each reading in ``names`` on the dry influent from the open-loop equilibrium
    ``x_open``; returns ``{name: {"ae", "S_NH", "S_NO", "rel_to_printed", "wall_s"}}``."""
    bad = [n for n in names if n not in READINGS]
    if bad:
        raise ValueError(f"readings={bad!r}: allowed {', '.join(READINGS)}")
    sig = influent("dry")
    window = (days / 2.0, days)
    base = DefaultControl()
    x_cl, kla5, q_intr = closed_loop_steady_state(x_open, base, backend=backend)
    out: dict = {}
    cache: dict = {}

    def restart(r, cp):
        # the next 14 days from where run ``r`` ended: its final plant state and PI integrals
        # (the sensor's dead-time buffer and noise stream start afresh)
        x1, k1, q1 = end_of_run(r)
        return run_default_control(x1, k1, q1, "dry", days, _TS, cp, backend=backend)

    def cached(key, make):
        if key not in cache:
            cache[key] = make()
        return cache[key]

    def ideal_run():
        return cached("ideal", lambda: run_default_control(x_cl, kla5, q_intr, "dry", days, _TS, base, backend=backend))

    for name in names:
        t0 = time.time()
        if name in ("ideal", "time-average", "sampled-15min"):
            r = ideal_run()
            every = int(round((1.0 / 96.0) / _TS)) if name == "sampled-15min" else 1
            ev = evaluate(r, window, sig, sample_every=every)
            row = _row(ev, "effluent_time_avg" if name == "time-average" else "effluent_avg")
        elif name in ("dry-after-dry", "dry-third-cycle"):
            r = cached("dry2", lambda: restart(ideal_run(), base))
            if name == "dry-third-cycle":
                r = restart(r, base)
            row = _row(evaluate(r, window, sig))
        elif name == "protocol-cost2002":
            cp = replace(base, no3_sensor_delay=10.0 / 1440.0, no3_sensor_sigma=0.1)
            first = run_default_control(x_cl, kla5, q_intr, "dry", days, _TS, cp, backend=backend)
            r = restart(first, cp)
            row = _row(evaluate(r, window, sig))
        else:
            cp, ts = base, _TS
            if name == "cost2002-sensor":
                cp = replace(base, no3_sensor_delay=10.0 / 1440.0, no3_sensor_sigma=0.1)
            elif name == "cost2002-delay":
                cp = replace(base, no3_sensor_delay=10.0 / 1440.0)
            elif name == "kla5-max-240":
                cp = replace(base, kla5_max=240.0)
            elif name == "controller-15s":
                ts = _TS / 2.0
            elif name == "bsm1-2008-tuning":
                cp = TUNING_2008
            # every reading's PI holds the same equilibrium (same set points, integral action)
            r = run_default_control(x_cl, kla5, q_intr, "dry", days, ts, cp, backend=backend)
            row = _row(evaluate(r, window, sig))
        if r.status != "ok":
            raise RuntimeError(f"reading {name}: run {r.status} at t = {r.metrics['t_stop']:g} d")
        row["wall_s"] = time.time() - t0
        row["kla5_max_seen"] = float(np.max(r.signals["KLa5_applied"]))
        out[name] = row
    return out
