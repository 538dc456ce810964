"""Fig. 12 of the paper: CTC (Lambda = 2.25) under an external torque of one third of the
maximal control torque, lasting 10 s and 1 s.

The paper gives neither the onset time nor the sign; both are parameters here
(defaults: onset at 40 s, inside the +20 deg section of the main trajectory, sign +,
i.e. along +alpha). The magnitude is ``BirotorParams.max_torque / 3`` of the plant.

Recovery is measured on the *deviation caused by the disturbance*: the disturbed run
minus an undisturbed run with the same noise seed, so that the trajectory's own steps
and the noise do not count as disturbance. It is the time from the event until the
deviation stays below ``threshold`` (default 1 deg, two noise sigmas), measured with
:func:`looplab.analysis.metrics.recovery_time`:

* a disturbance of ``LONG_S`` (5 s) or longer (the 10 s one): after onset within
  [t_on, t_off), after removal from t_off;
* a shorter one (the 1 s one): after onset from t_on through the whole transient (the disturbance
  ends before any recovery), after removal from t_off.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ...analysis.metrics import recovery_time
from ...plants.birotor.setup import BirotorScenario, simulate

DIST_LAMBDA = 2.25
ONSET_S = 40.0
DURATIONS_S = (10.0, 1.0)
THRESHOLD_DEG = 1.0
#: a disturbance at least this long has its onset recovery measured inside its window
LONG_S = 5.0
#: thresholds of the sensitivity table (the claim uses ``threshold``)
SENSITIVITY_DEG = (0.5, 1.0, 2.0)


def run(
    base: BirotorScenario,
    seed: int = 1,
    lam: float = DIST_LAMBDA,
    onset: float = ONSET_S,
    durations=DURATIONS_S,
    sign: float = 1.0,
    fraction: float = 1.0 / 3.0,
    threshold: float = THRESHOLD_DEG,
    backend: str = "numba",
) -> dict:
    """Disturbed and undisturbed runs and the recovery times.

    Returns
    -------
    dict
        ``torque_nm``, ``onset_s``, ``sign``, ``threshold_deg``, ``nominal`` (the
        undisturbed SystemResult, not JSON) and ``cases``: per duration ``duration_s``,
        ``t_on``, ``t_off``, ``run`` (SystemResult), ``status``, ``peak_deviation_deg``,
        ``recovery_onset_s`` and ``recovery_removal_s`` (``inf``: not recovered in the
        window; None: a run diverged).
    """
    if sign not in (1.0, -1.0, 1, -1):
        raise ValueError(f"sign={sign!r}: allowed +1 or -1")
    for name, v in (("onset", onset), ("fraction", fraction), ("threshold", threshold)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name}={v!r}: must be a finite number > 0")
    s0 = base.replace(controller="ctc", lam=lam, disturbance=())
    torque = sign * fraction * s0.plant.max_torque
    nominal = simulate(s0, seed=seed, backend=backend)
    cases = []
    for dur in durations:
        t_on, t_off = float(onset), float(onset + dur)
        if t_off >= s0.duration:
            raise ValueError(f"onset={onset!r}: the {dur:g} s disturbance must end before {s0.duration:g} s")
        r = simulate(s0.replace(disturbance=((t_on, t_off, torque),)), seed=seed, backend=backend)
        row = {
            "duration_s": float(dur),
            "t_on": t_on,
            "t_off": t_off,
            "run": r,
            "status": r.status,
            "peak_deviation_deg": None,
            "recovery_onset_s": None,
            "recovery_removal_s": None,
            "sensitivity": [],
        }
        if r.status == "ok" and nominal.status == "ok":
            dev = r["alpha"] - nominal["alpha"]
            long_window = dur >= LONG_S
            row["peak_deviation_deg"] = float(np.max(np.abs(dev)))
            row["recovery_onset_s"] = recovery_time(r.time, dev, t_on, threshold, t_off if long_window else None)
            row["recovery_removal_s"] = recovery_time(r.time, dev, t_off, threshold)
            row["sensitivity"] = [
                {
                    "threshold_deg": thr,
                    "recovery_onset_s": recovery_time(r.time, dev, t_on, thr, t_off if long_window else None),
                    "recovery_removal_s": recovery_time(r.time, dev, t_off, thr),
                }
                for thr in SENSITIVITY_DEG
            ]
        cases.append(row)
    return {
        "lambda": lam,
        "seed": seed,
        "torque_nm": torque,
        "max_torque_nm": s0.plant.max_torque,
        "onset_s": float(onset),
        "sign": float(sign),
        "threshold_deg": threshold,
        "nominal": nominal,
        "cases": cases,
    }


def table(result: dict) -> pd.DataFrame:
    """Traces: time, reference, undisturbed alpha and, per duration, alpha, deviation, torque."""
    nom = result["nominal"]
    cols = {"time_s": nom.time, "ref_deg": nom["alpha_ref"], "alpha_undisturbed_deg": nom["alpha"]}
    for c in result["cases"]:
        r = c["run"]
        n = len(nom.time)
        pad = lambda v, n=n: np.concatenate([v[:n], np.full(max(0, n - len(v)), np.nan)])  # noqa: E731
        tag = f"{c['duration_s']:g}s"
        cols[f"alpha_deg_{tag}"] = pad(r["alpha"])
        cols[f"deviation_deg_{tag}"] = pad(r["alpha"]) - nom["alpha"]
        cols[f"torque_nm_{tag}"] = pad(r["torque"])
    return pd.DataFrame(cols)


def summary(result: dict) -> pd.DataFrame:
    keys = ("duration_s", "t_on", "t_off", "status", "peak_deviation_deg", "recovery_onset_s", "recovery_removal_s")
    return pd.DataFrame([{k: c[k] for k in keys} for c in result["cases"]])


def plot(result: dict):
    """Per duration: tracking; the disturbance torque against the control torque limits;
    the deviation from the undisturbed run with the threshold and the recovery times."""
    from matplotlib.figure import Figure

    cases = result["cases"]
    nom = result["nominal"]
    fig = Figure(figsize=(12, 8), layout="constrained")
    axes = fig.subplots(3, len(cases), sharex="col", squeeze=False)
    thr = result["threshold_deg"]
    for j, c in enumerate(cases):
        r = c["run"]
        a, b, d = axes[:, j]
        a.plot(r.time, r["alpha_ref"], "k--", lw=0.8, label=r"$\alpha^N$")
        a.plot(nom.time, nom["alpha"], color="0.6", lw=0.7, label="undisturbed")
        a.plot(r.time, r["alpha"], "C0", lw=0.8, label="disturbed")
        a.set_ylabel(r"$\alpha$ [deg]")
        a.set_title(
            f"{c['duration_s']:g} s disturbance of {result['torque_nm']:+.4f} N m from {c['t_on']:g} s",
            fontsize=9,
            loc="left",
        )
        a.legend(fontsize=7, loc="upper right")
        b.plot(r.time, r["torque"], "C3", lw=1.0, label="disturbance torque")
        for k, lim in enumerate((result["max_torque_nm"], -result["max_torque_nm"])):
            b.axhline(lim, color="k", ls="--", lw=0.8, label="largest control torque" if k == 0 else None)
        b.set_ylabel("torque [N m]")
        b.legend(fontsize=7, loc="upper right")
        if c["status"] == "ok":
            dev = r["alpha"] - nom["alpha"][: len(r.time)]
            d.plot(r.time, dev, "C0", lw=0.8, label="disturbed - undisturbed")
            for k, lim in enumerate((thr, -thr)):
                d.axhline(lim, color="g", ls=":", lw=0.8, label=f"+-{thr:g} deg recovery threshold" if k == 0 else None)
            texts = []
            for t_ev, rec, lab, col in (
                (c["t_on"], c["recovery_onset_s"], "after onset", "C2"),
                (c["t_off"], c["recovery_removal_s"], "after removal", "C4"),
            ):
                if rec is not None and math.isfinite(rec):
                    d.axvline(
                        t_ev + rec,
                        color=col,
                        lw=0.9,
                        ls="-" if col == "C2" else "--",
                        label=f"recovered {lab} ({rec:.1f} s)",
                    )
                    texts.append(f"recovered {rec:.1f} s {lab} (at {t_ev + rec:.1f} s)")
                else:
                    texts.append(f"not recovered {lab}" if rec is not None else f"{lab}: run diverged")
            d.text(
                0.99,
                0.05,
                "\n".join(texts),
                transform=d.transAxes,
                ha="right",
                va="bottom",
                fontsize=7,
                bbox={"facecolor": "white", "alpha": 0.8, "lw": 0},
            )
            d.legend(fontsize=7, loc="upper right")
        d.set_ylabel("deviation [deg]")
        d.set_xlabel("time [s]")
        d.set_xlim(c["t_on"] - 5, min(nom.time[-1], c["t_off"] + 20))
    fig.suptitle(
        rf"Fig. 12: CTC, $\Lambda$ = {result['lambda']:g} 1/s, seed {result['seed']}; "
        "dashed: largest control torque"
    )
    return fig
