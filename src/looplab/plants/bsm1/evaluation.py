"""The BSM1 performance evaluation over a window (days 7-14 of a dynamic influent).

Definitions (Copp 2002, *The COST Simulation Benchmark*; Alex et al. 2008, Sect. 5):

* ``EQ`` effluent quality index, kg poll. units/d:
  ``1/(1000 T) int (2 TSS + COD + 30 S_NKj + 10 S_NO + 2 BOD5) Q_e dt`` with
  ``COD = S_S + S_I + X_S + X_I + X_BH + X_BA + X_P``,
  ``S_NKj = S_NH + S_ND + X_ND + i_XB (X_BH + X_BA) + i_XP (X_P + X_I)``,
  ``BOD5 = 0.25 (S_S + X_S + (1 - f_P)(X_BH + X_BA))`` (effluent).
* ``AE`` aeration energy, kWh/d, two readings:
  ``"cost2002"``: the chapter's Eq. 35, ``24/T int sum_i [0.4032 K_La,i^2 + 7.8408 K_La,i] dt``
  with K_La in **1/h** (0.4032 = 0.0007 * 24^2, 7.8408 = 0.3267 * 24: with K_La in 1/d the
  same energy is ``24/T int sum [0.0007 K_La^2 + 0.3267 K_La] (V_i/1333)``, the COST
  evaluation's form; read literally with 1/d, Eq. 35 gives millions of kWh/d);
  ``"bsm1-2008"``: ``S_O,sat/(1.8 * 1000 T) int sum_i V_i K_La,i dt`` (Alex et al. 2008;
  bsm2-python's ``aerationenergy_step``).
* ``PE`` pumping energy, kWh/d: ``"cost2002"`` ``0.04/T int (Q_intr + Q_r + Q_w) dt``;
  ``"bsm1-2008"`` ``1/T int (0.004 Q_intr + 0.008 Q_r + 0.05 Q_w) dt`` (bsm2-python).
* Effluent averages: flow-weighted, ``int C Q_e dt / int Q_e dt``, g/m3.
* Violations of the effluent limits (N_tot 18, COD 100, S_NH 4, TSS 30, BOD5 10 g/m3):
  time above the limit (d and % of the window) and the number of times it is crossed.

Integrals are rectangle sums over the recorded controller ticks ``t`` in ``[t0, t1)``.
"""

from __future__ import annotations

import numpy as np

from .model import effluent
from .params import ASM1_15C, BSM1_LAYOUT, ASM1Params, PlantLayout

LIMITS = {"N_tot": 18.0, "COD": 100.0, "S_NH": 4.0, "TSS": 30.0, "BOD5": 10.0}
AE_READINGS = ("cost2002", "bsm1-2008")


def effluent_quantities(eff: dict, asm1: ASM1Params = ASM1_15C) -> dict:
    """COD, S_NKj, N_tot and BOD5 of effluent concentrations ``eff`` (arrays or floats)."""
    cod = eff["S_S"] + eff["S_I"] + eff["X_S"] + eff["X_I"] + eff["X_BH"] + eff["X_BA"] + eff["X_P"]
    snkj = (
        eff["S_NH"]
        + eff["S_ND"]
        + eff["X_ND"]
        + asm1.i_XB * (eff["X_BH"] + eff["X_BA"])
        + asm1.i_XP * (eff["X_P"] + eff["X_I"])
    )
    bod5 = 0.25 * (eff["S_S"] + eff["X_S"] + (1.0 - asm1.f_P) * (eff["X_BH"] + eff["X_BA"]))
    return {"COD": cod, "S_NKj": snkj, "N_tot": snkj + eff["S_NO"], "BOD5": bod5, "TSS": eff["TSS"]}


def aeration_energy(kla: np.ndarray, dt: float, T: float, reading: str, layout: PlantLayout = BSM1_LAYOUT) -> float:
    """AE in kWh/d of K_La samples ``kla`` (n, 5) in 1/d held ``dt`` d each over ``T`` d."""
    vol = np.asarray(layout.volumes)
    if reading == "cost2002":
        kh = kla / 24.0  # Eq. 35's coefficients are for K_La in 1/h
        return float(24.0 / T * np.sum((0.4032 * kh**2 + 7.8408 * kh) * (vol / 1333.0)) * dt)
    if reading == "bsm1-2008":
        return float(layout.so_sat / (1.8 * 1000.0 * T) * np.sum(vol * kla) * dt)
    raise ValueError(f"ae reading={reading!r}: allowed {', '.join(AE_READINGS)}")


def pumping_energy(q_intr, q_r, q_w, dt: float, T: float, reading: str) -> float:
    """PE in kWh/d of flow samples (m3/d) held ``dt`` d each over ``T`` d."""
    if reading == "cost2002":
        return float(0.04 / T * np.sum(q_intr + q_r + q_w) * dt)
    if reading == "bsm1-2008":
        return float(1.0 / T * np.sum(0.004 * q_intr + 0.008 * q_r + 0.05 * q_w) * dt)
    raise ValueError(f"pe reading={reading!r}: allowed {', '.join(AE_READINGS)}")


def _violations(c: np.ndarray, limit: float, dt: float, T: float) -> dict:
    over = c > limit
    crossings = int(np.count_nonzero(over[1:] & ~over[:-1]) + (1 if over.size and over[0] else 0))
    return {"time_d": float(over.sum() * dt), "percent": float(100.0 * over.sum() * dt / T), "count": crossings}


def evaluate(
    result,
    window=(7.0, 14.0),
    influent_signal=None,
    asm1: ASM1Params = ASM1_15C,
    layout: PlantLayout = BSM1_LAYOUT,
    sample_every: int = 1,
) -> dict:
    """The evaluation of a BSM1 run (a :class:`~looplab.engine.mimo.SystemResult` recorded
    every period) over ``window`` (d).

    ``influent_signal``: the run's ``(signal, dt)``; the influent flow at each tick is read
    from it (the trace's disturbance column holds the value of the period before).
    ``sample_every``: use every n-th recorded tick only, each standing for ``n`` periods
    (e.g. 30 with a 30 s period: the 15-min samples of an evaluation on the influent
    file's grid)."""
    if not (isinstance(sample_every, (int, np.integer)) and sample_every >= 1):
        raise ValueError(f"sample_every={sample_every!r}: must be a whole number >= 1")
    t = np.asarray(result.time)
    if t.size < 2:
        raise ValueError("evaluate: the run has fewer than 2 recorded ticks (record every period)")
    dt = float(t[1] - t[0])
    sel = (t >= window[0] - 1e-9) & (t < window[1] - 1e-9)
    if sample_every > 1:
        keep = np.zeros_like(sel)
        keep[np.flatnonzero(sel)[::sample_every]] = True
        sel = keep
        dt *= sample_every
    if not sel.any():
        raise ValueError(f"window={window!r}: no recorded tick inside (the run ends at {t[-1]:g} d)")
    T = float(sel.sum() * dt)
    x = result.states[:, sel].T
    eff = effluent(x, asm1)
    if influent_signal is not None:
        sig, sdt = influent_signal
        idx = np.minimum(np.floor(t[sel] / sdt + 1e-9).astype(int), len(sig) - 1)
        qin = np.asarray(sig)[idx, 13]
    else:
        qin = np.roll(result.signals["Q_in"], -1)[sel]
        if sel[-1]:
            qin[-1] = qin[-2]
    q_r = result.signals["Q_r_applied"][sel]
    q_w = result.signals["Q_w_applied"][sel]
    q_intr = result.signals["Q_intr_applied"][sel]
    qe = qin - q_w  # the settler's overflow: Q_f - Q_u = (Q_in + Q_r) - (Q_r + Q_w)
    kla = np.column_stack([result.signals[f"KLa{i}_applied"][sel] for i in range(1, 6)])
    extra = effluent_quantities(eff, asm1)
    eq = float(
        np.sum(
            (2.0 * extra["TSS"] + extra["COD"] + 30.0 * extra["S_NKj"] + 10.0 * eff["S_NO"] + 2.0 * extra["BOD5"]) * qe
        )
        * dt
        / (1000.0 * T)
    )
    qsum = float(np.sum(qe))
    avg = {k: float(np.sum(eff[k] * qe) / qsum) for k in ("S_NH", "S_NO", "S_S", "S_ND", "TSS")}
    avg.update({k: float(np.sum(extra[k] * qe) / qsum) for k in ("COD", "BOD5", "N_tot", "S_NKj")})
    time_avg = {k: float(np.mean(eff[k])) for k in ("S_NH", "S_NO", "TSS")}
    conc = {
        "N_tot": extra["N_tot"],
        "COD": extra["COD"],
        "S_NH": eff["S_NH"],
        "TSS": extra["TSS"],
        "BOD5": extra["BOD5"],
    }
    return {
        "window_d": [float(window[0]), float(window[1])],
        "eq": eq,
        "ae": aeration_energy(kla, dt, T, "cost2002", layout),
        "ae_bsm1_2008": aeration_energy(kla, dt, T, "bsm1-2008", layout),
        "pe": pumping_energy(q_intr, q_r, q_w, dt, T, "cost2002"),
        "pe_bsm1_2008": pumping_energy(q_intr, q_r, q_w, dt, T, "bsm1-2008"),
        "effluent_avg": avg,
        "effluent_time_avg": time_avg,
        "violations": {k: _violations(conc[k], LIMITS[k], dt, T) for k in LIMITS},
        "kla5_avg": float(kla[:, 4].mean()),
        "q_intr_avg": float(q_intr.mean()),
    }
