"""bsm2-python (0.0.16) runs of BSM1 from a given state, for the cross-checks and the bench.

bsm2-python integrates each unit over its 1-minute step with the others held
(``BSM1Base.step``); here its reactors' and settler's initial states and the two recycle
streams it holds between steps are set from a looplab state, so that both simulators start
from the same point (bsm2-python's own start is its initial state or ``stabilize()``).
"""

from __future__ import annotations

import time

import numpy as np

from .model import NX, SETTLER0, effluent
from .params import BSM1_LAYOUT
from .simulate import DefaultControl

SI, SS, XI, XS, XBH, XBA, XP, SO, SNO, SNH, SND, XND, SALK, TSS, Q, TEMP = range(16)


def _y21(xr: np.ndarray, q: float) -> np.ndarray:
    y = np.zeros(21)
    y[:13] = xr
    y[TSS] = 0.75 * xr[XI : XP + 1].sum()
    y[Q] = q
    y[TEMP] = 15.0
    return y


def _set_state(m, x: np.ndarray, q_intr: float, q_r: float, q_in: float):
    q = q_in + q_r + q_intr
    for r, reac in enumerate((m.reactor1, m.reactor2, m.reactor3, m.reactor4, m.reactor5)):
        reac.y0 = _y21(x[13 * r : 13 * r + 13], q)
    ys0 = np.zeros(120)
    ys0[:80] = x[SETTLER0:]
    ys0[80:90] = 15.0
    m.settler.ys0 = ys0
    x5 = x[52:65]
    # the reactor outputs it holds between steps (a controller's first measurement reads them)
    m.y_out1, m.y_out2, m.y_out3, m.y_out4, m.y_out5 = (_y21(x[13 * r : 13 * r + 13], q) for r in range(5))
    m.y_out5_r = _y21(x5, q_intr)
    ret = np.zeros(21)
    for k, c in enumerate((SI, SS, SO, SNO, SNH, SND, SALK)):
        ret[c] = x[SETTLER0 + 10 * k + 9]
    tss5 = 0.75 * x5[XI : XP + 1].sum()
    for c in (XI, XS, XBH, XBA, XP, XND):
        ret[c] = x[SETTLER0 + 79] / tss5 * x5[c]
    ret[TSS], ret[Q], ret[TEMP] = x[SETTLER0 + 79], q_r, 15.0
    m.ys_out = ret


def _influent_path(kind: str) -> str:
    import os

    import bsm2_python

    return os.path.join(os.path.dirname(bsm2_python.__file__), "data", f"{kind}influent.csv")


def _result(m, n: int, wall: float) -> dict:
    t = np.asarray(m.simtime)[:n]
    return {
        "time": t,
        # bsm2-python's row k is its state after step k: at t_k + h
        "time_after": t + np.asarray(m.timesteps)[:n],
        "effluent": m.ys_eff_all[:n].copy(),
        "klas_final": m.klas.copy(),
        "m": m,
        "wall_s": wall,
    }


def bsm2_python_run(
    x0,
    kind: str = "dry",
    closed_loop: bool = False,
    days: float = 14.0,
    q_intr0: float = 55338.0,
    timestep: float = 1 / 1440,
):
    """bsm2-python's BSM1 (``BSM1OL``, or ``BSM1CL`` without sensor noise) on its own dry or
    rain file for ``days`` at its step ``timestep`` (d; its default 1 min) from the looplab
    state ``x0``. Returns the time, the effluent components (n, 21) and the wall time of
    the stepping."""
    if np.asarray(x0).shape != (NX,):
        raise ValueError(f"x0: need {NX} values")
    path = _influent_path(kind)
    from .influent import read_influent_file

    days = min(days, float(read_influent_file(path)[-1, 0]))  # bsm2-python ends at the file's last row
    if closed_loop:
        from bsm2_python.bsm1_cl import BSM1CL

        m = BSM1CL(data_in=path, timestep=timestep, endtime=days, use_noise=0)
    else:
        from bsm2_python.bsm1_ol import BSM1OL

        m = BSM1OL(data_in=path, timestep=timestep, endtime=days)
    m.qintr = q_intr0
    _set_state(m, np.asarray(x0, dtype=float), q_intr0, 18446.0, float(m.y_in[0, Q]))
    n = min(len(m.simtime), len(m.timesteps))  # bsm2-python trims simtime at endtime, not timesteps
    t0 = time.time()
    for i in range(n):
        m.step(i)
    return _result(m, n, time.time() - t0)


def bsm2_python_default_control(
    x0,
    kla5_0: float,
    q_intr_0: float,
    kind: str = "dry",
    days: float = 14.0,
    timestep: float = 1 / 1440,
    control: DefaultControl = DefaultControl(),
):
    """bsm2-python's plant (``BSM1Base.step``: its units, its splitting) under looplab's
    default strategy: the COST 2002 PI loops of ``control`` with ideal sensors and
    actuators, K_La3,4 = 240 1/d, run once per bsm2-python step ``timestep`` (d), the
    discrete law of :mod:`looplab.controllers.mimo_pi` (integral started at ``kla5_0``,
    ``q_intr_0``; back-calculation gain ``1 - exp(-h/T_t)``).

    Not bsm2-python's ``BSM1CL``: its PID (``bsm2.aerationcontrol.PID``, 0.0.16) does not
    accumulate its integral (``integral = e/T_i dt`` each call, not ``+=``), so BSM1CL is a
    proportional controller around its offsets (K_La 144, Q_intr 18500) with its own gains
    (K = 25, Q_intr K = 10000), sensor and actuator lags; its averages are those of another
    loop. A PI of our own here, on bsm2-python's plant, is the like-for-like loop."""
    if control.no3_sensor_delay or control.no3_sensor_sigma:
        raise ValueError("control: bsm2_python_default_control runs ideal sensors (no3_sensor_delay = sigma = 0)")
    if np.asarray(x0).shape != (NX,):
        raise ValueError(f"x0: need {NX} values")
    from bsm2_python.bsm1_base import BSM1Base

    path = _influent_path(kind)
    from .influent import read_influent_file

    days = min(days, float(read_influent_file(path)[-1, 0]))
    m = BSM1Base(data_in=path, timestep=timestep, endtime=days)
    layout = BSM1_LAYOUT
    m.qintr = q_intr_0
    _set_state(m, np.asarray(x0, dtype=float), q_intr_0, layout.q_r, float(m.y_in[0, Q]))
    n = min(len(m.simtime), len(m.timesteps))
    kla = np.array(layout.kla, dtype=float)
    c = control
    i_o, i_n = float(kla5_0), float(q_intr_0)
    kla5_log = np.zeros(n)
    qintr_log = np.zeros(n)
    t0 = time.time()
    for i in range(n):
        h = float(m.timesteps[i])
        aw_o, aw_n = 1.0 - np.exp(-h / c.tt_o), 1.0 - np.exp(-h / c.tt_n)
        e_o = c.so5_ref - m.y_out5[SO]
        v = c.k_o * e_o + i_o
        u = min(max(v, 0.0), c.kla5_max)
        i_o += h * c.k_o / c.ti_o * e_o + aw_o * (u - v)
        kla[4] = u
        e_n = c.sno2_ref - m.y_out2[SNO]
        v = c.k_n * e_n + i_n  # more recycle brings more nitrate to the anoxic zone
        u = min(max(v, 0.0), c.q_intr_max)
        i_n += h * c.k_n / c.ti_n * e_n + aw_n * (u - v)
        m.qintr = u
        m.klas = kla.copy()
        kla5_log[i], qintr_log[i] = kla[4], m.qintr
        BSM1Base.step(m, i)
    out = _result(m, n, time.time() - t0)
    out["kla5"], out["q_intr"] = kla5_log, qintr_log
    return out


def effluent_averages(t: np.ndarray, eff21: np.ndarray, window=(7.0, 14.0)) -> dict:
    """Flow-weighted averages over ``window`` of bsm2-python's effluent rows."""
    sel = (t >= window[0] - 1e-9) & (t < window[1] - 1e-9)
    qe = eff21[sel, Q]
    names = {"S_NH": SNH, "S_NO": SNO, "S_S": SS, "TSS": TSS}
    return {k: float(np.sum(eff21[sel, c] * qe) / np.sum(qe)) for k, c in names.items()}


def looplab_averages(res, window=(7.0, 14.0)) -> dict:
    """The same averages of a looplab run (effluent flow Q_in - Q_w)."""
    t = res.time
    sel = (t >= window[0] - 1e-9) & (t < window[1] - 1e-9)
    eff = effluent(res.states[:, sel].T)
    qe = res.signals["Q_in"][sel] - res.signals["Q_w_applied"][sel]
    return {k: float(np.sum(eff[k] * qe) / np.sum(qe)) for k in ("S_NH", "S_NO", "S_S", "TSS")}
