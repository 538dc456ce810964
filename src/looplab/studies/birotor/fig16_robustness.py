"""Fig. 16 of the paper: CTC (Lambda = 2.25) and PID-FF (Table 3) on a plant altered by
+-25 % in Theta, d, tau and the static set (A, c0..c4 together), and tau x 2.5, with
both controllers keeping the Table 2 model.

The runs are :func:`looplab.studies.birotor.robustness.robustness_table`. This module
adds, per case and controller, the change of mean Eq. 24 against the nominal plant
(relative, and in units of its standard error), and a *settling* check for the
stability claims: the same run extended to 115 s (the reference holds its last level,
0 deg, from 75 s on) and the largest |e| over [105, 115) s, 30 s after the last step.
A stable loop has settled there to the noise level (the slowest PID-FF error pole,
-0.38 1/s, has decayed by e^-11); one that has lost stability keeps oscillating
(bounded by the saturation) or leaves the sensor range (the run stops as diverged).
"""

from __future__ import annotations

import math

import pandas as pd

from ...plants.birotor.monte_carlo import monte_carlo, summarize
from ...plants.birotor.setup import BirotorScenario
from .robustness import CONTROLLERS, ROBUSTNESS_LAMBDA, robustness_cases, robustness_table

SETTLE_DURATION = 115.0
SETTLE_WINDOW = (105.0, 115.0)
#: largest |e| (deg) over SETTLE_WINDOW that still counts as settled (10 noise sigmas)
SETTLED_MAX_DEG = 5.0


def _change(row, nom):
    if row["mean"] is None or nom["mean"] is None or row["n_diverged"] or nom["n_diverged"]:
        return None, None
    rel = (row["mean"] - nom["mean"]) / nom["mean"]
    se = math.hypot(row["std"] / math.sqrt(row["n"]), nom["std"] / math.sqrt(nom["n"]))
    return rel, (row["mean"] - nom["mean"]) / se if se > 0 else math.inf


def run(
    base: BirotorScenario,
    seeds=100,
    factor: float = 0.25,
    tau_factor: float = 2.5,
    settle_seeds=10,
    backend: str = "numba",
) -> dict:
    """The robustness table with changes against nominal and the settling check.

    Returns
    -------
    dict
        :func:`robustness_table`'s result; each case's controller summary gains
        ``rel_change`` ((mean - nominal mean) / nominal mean; None if either has a
        diverged run) and ``z`` (that change over its standard error). ``settling``:
        for the nominal and the tau x ``tau_factor`` cases and each controller, the
        summary of max |e| over ``SETTLE_WINDOW`` (``settle_seeds`` seeds) and
        ``stable`` (no run diverged and the mean of that max below ``SETTLED_MAX_DEG``).
    """
    res = robustness_table(seeds, base=base, backend=backend, factor=factor, tau_factor=tau_factor)
    nominal = next(c for c in res["cases"] if c["case"] == "nominal")
    for case in res["cases"]:
        for ctrl in CONTROLLERS:
            rel, z = _change(case[ctrl], nominal[ctrl])
            case[ctrl]["rel_change"] = rel
            case[ctrl]["z"] = z
    # the settling check: the same cases with the metric window at the end of the run
    picked = [(n, f) for n, f in robustness_cases(factor, tau_factor) if n == "nominal" or n.startswith("tau x")]
    scen, keys = [], []
    for name, factors in picked:
        for ctrl in CONTROLLERS:
            scen.append(
                base.replace(
                    plant=base.plant.scaled(**factors),
                    model=base.plant,
                    controller=ctrl,
                    lam=ROBUSTNESS_LAMBDA,
                    duration=SETTLE_DURATION,
                    metric_window=SETTLE_WINDOW,
                )
            )
            keys.append((name, ctrl))
    nset = list(range(settle_seeds)) if isinstance(settle_seeds, int) else list(settle_seeds)
    mc = monte_carlo(scen, nset, backend=backend)
    settling = []
    for (name, ctrl), mets in zip(keys, mc):
        sm = summarize(mets, "max_abs_error")
        stable = sm["n_diverged"] == 0 and sm["mean"] is not None and sm["mean"] < SETTLED_MAX_DEG
        settling.append(
            {"case": name, "controller": ctrl, **{f"late_max_e_{k}": v for k, v in sm.items()}, "stable": stable}
        )
    res["settling"] = settling
    res["settle_window_s"] = list(SETTLE_WINDOW)
    res["settled_max_deg"] = SETTLED_MAX_DEG
    return res


def table(result: dict) -> pd.DataFrame:
    rows = []
    for c in result["cases"]:
        for ctrl in CONTROLLERS:
            s = c[ctrl]
            rows.append(
                {
                    "case": c["case"],
                    "controller": ctrl,
                    "eq24_mean_deg_s": s["mean"],
                    "eq24_std_deg_s": s["std"],
                    "eq24_min_deg_s": s["min"],
                    "eq24_max_deg_s": s["max"],
                    "n": s["n"],
                    "n_diverged": s["n_diverged"],
                    "first_divergence_s": s["first_divergence_s"],
                    "rel_change_vs_nominal": s["rel_change"],
                    "z_vs_nominal": s["z"],
                }
            )
    return pd.DataFrame(rows)


def plot(result: dict):
    """Mean Eq. 24 (+-1 std) per case for both controllers; diverged cases marked."""
    import numpy as np
    from matplotlib.figure import Figure

    cases = result["cases"]
    fig = Figure(figsize=(11, 4.8), layout="constrained")
    ax = fig.subplots()
    x = np.arange(len(cases))
    w = 0.38
    faded = False
    for j, (ctrl, col) in enumerate((("ctc", "C0"), ("pid-ff", "C1"))):
        label = rf"CTC $\Lambda$ = {result['lambda']:g}" if ctrl == "ctc" else "PID-FF (Table 3)"
        for i, c in enumerate(cases):
            s = c[ctrl]
            xi = x[i] + (j - 0.5) * w
            if s["mean"] is None or s["n_diverged"]:
                ax.annotate(
                    f"{s['n_diverged']}/{s['n']}\ndiverged",
                    (xi, 0.03),
                    xycoords=("data", "axes fraction"),
                    ha="center",
                    fontsize=7,
                    color=col,
                )
            if s["mean"] is not None:
                faded = faded or bool(s["n_diverged"])
                ax.bar(
                    xi,
                    s["mean"],
                    w,
                    yerr=s["std"],
                    color=col,
                    capsize=3,
                    label=label if i == 0 else None,
                    alpha=0.5 if s["n_diverged"] else 1.0,
                )
        ax.bar(0, 0, 0, color=col, label=label)  # legend entry even if the first case diverged
    ax.set_yscale("log")
    from ...report.figures import plain_log_ticks

    plain_log_ticks(ax.yaxis)
    ax.set_xticks(x, [c["case"] for c in cases], rotation=30, ha="right")
    ax.set_ylabel("Eq. 24 [deg s] (log)")
    h, lab = ax.get_legend_handles_labels()
    uniq = dict(zip(lab, h))
    ax.legend(uniq.values(), uniq.keys(), fontsize=8, loc="upper left")
    ax.set_title(
        f"Fig. 16: altered plant, controllers keep Table 2; {result['seeds']} noise seeds per bar "
        "(+-1 std)" + ("; faded: mean of the runs that did not diverge" if faded else ""),
        fontsize=9,
    )
    return fig
