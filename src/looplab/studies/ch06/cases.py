"""One operating point of chapter 6: the QDR PID, the variance-optimal PID and the MV LQG
benchmark for a noise setting, an analog filter and a sampling period.

Table 2 of the chapter (wide-band noise, ``std{n} = 1``, ``h = 0.2``) is :data:`TABLE2`.
"""

from __future__ import annotations

import math

import numpy as np

from ...analysis.sampled_variance import SampledPlant, lqg_variance, pid_variance
from ...controllers.lqg import MVLQG, design_mv_lqg
from ...plants.ch06.model import Ch06Params, Ch06System, analog_filter, build_system, control_path
from ...tuning.reaction_curve import qdr_settings, two_point_fit
from ...tuning.variance_optimal import optimal_pid

#: Table 2 as printed (strings: the printed digits set each cell's tolerance), per filter and
#: half (QDR rule, optimum): k_P, T_I, T_D, std{y_i}; typed from the seed text
TABLE2_TEXT = {
    "none": {
        "rule": {"k_P": "2.8146", "T_I": "0.7045", "T_D": "0.1761", "std_y": "0.78"},
        "optimal": {"k_P": "0.9383", "T_I": "0.9647", "T_D": "0.2199", "std_y": "0.50"},
    },
    "butterworth": {
        "rule": {"k_P": "2.2328", "T_I": "0.8843", "T_D": "0.2211", "std_y": "0.71"},
        "optimal": {"k_P": "0.9293", "T_I": "0.9486", "T_D": "0.2427", "std_y": "0.50"},
    },
    "kalman": {
        "rule": {"k_P": "1.8621", "T_I": "1.6319", "T_D": "0.4080", "std_y": "0.55"},
        "optimal": {"k_P": "1.4118", "T_I": "1.5648", "T_D": "0.6619", "std_y": "0.53"},
    },
}
#: the same as numbers: (k_P, T_I, T_D, std{y_i}) of the QDR rule and of the optimum
TABLE2 = {
    f: {half: tuple(float(v[k]) for k in ("k_P", "T_I", "T_D", "std_y")) for half, v in halves.items()}
    for f, halves in TABLE2_TEXT.items()
}
TABLE2_H = 0.2
TABLE2_PARAMS = Ch06Params(sigma_n=1.0, noise="wide")
KEYS = ("k_P", "T_I", "T_D")


def open_loop_path(p: Ch06Params, filter: str, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``K_OL = K_c K_f`` (the reaction curve's system) as ``(A, b, c)``."""
    kc = control_path(p)
    kf = analog_filter(p, filter, h)
    if kf is None:
        return kc.A, kc.b, kc.c
    n1, n2 = kc.n, kf.n
    A = np.zeros((n1 + n2, n1 + n2))
    A[:n1, :n1], A[n1:, n1:] = kc.A, kf.A
    A[n1:, :n1] = np.outer(kf.b, kc.c)
    return A, np.r_[kc.b, np.zeros(n2)], np.r_[np.zeros(n1), kf.c]


def qdr(p: Ch06Params, filter: str, h: float, levels: str = "printed") -> dict:
    """QDR PID settings of the chapter (two-point fit of ``K_c K_f``, ``L = tau + h/2``)."""
    fit = two_point_fit(*open_loop_path(p, filter, h), levels=levels)
    s = qdr_settings(fit, h, "PID")
    return {"k_P": s["k_P"], "T_I": s["T_I"], "T_D": s["T_D"], "L": s["L"], "k": fit.k, "T": fit.T, "tau": fit.tau}


def sampled(sys: Ch06System) -> SampledPlant:
    return SampledPlant.build(sys.A, sys.b, sys.C, sys.d_y, sys.d, sys.h)


def lqg_for(sys: Ch06System) -> MVLQG:
    return design_mv_lqg(sys.A, sys.b, sys.C, sys.d_y, sys.d, sys.plant_indices(), sys.h)


def _settings(x, var) -> dict:
    d = {"k_P": x[0], "T_I": x[1], "T_D": x[2]}
    d.update(var.as_dict())
    return d


def evaluate(p: Ch06Params, filter: str, h: float, objective: str = "sampled", start=None) -> dict:
    """QDR, optimal PID and LQG at one point.

    ``objective``: ``"sampled"`` minimises ``var{y_i}`` (Eq. 22, the chapter's), or
    ``"continuous"`` the period-averaged ``var y(t)``. ``start``: the optimiser's initial
    settings (default: the QDR settings, as the chapter).
    """
    if objective not in ("sampled", "continuous"):
        raise ValueError(f"objective={objective!r}: allowed sampled, continuous")
    sys = build_system(p, filter, h)
    sp = sampled(sys)
    q = qdr(p, filter, h)
    x_rule = (q["k_P"], q["T_I"], q["T_D"])
    v_rule = pid_variance(sp, *x_rule)
    attr = "var_y" if objective == "sampled" else "var_y_cont"
    cont = objective == "continuous"
    f = lambda kp, ti, td: getattr(pid_variance(sp, kp, ti, td, continuous=cont), attr)  # noqa: E731
    x0 = x_rule if start is None else start
    if not math.isfinite(f(*x0)):
        x0 = x_rule
    if not math.isfinite(f(*x0)):
        # the rule can give an unstable loop (long h, heavy filter): back off the gain
        kp = x0[0]
        while not math.isfinite(f(kp, *x0[1:])) and kp > 1e-3:
            kp *= 0.7
        x0 = (kp, x0[1], x0[2])
    opt = optimal_pid(f, x0)
    x_opt = (opt.k_P, opt.T_I, opt.T_D)
    v_opt = pid_variance(sp, *x_opt)
    lq = lqg_for(sys)
    v_lqg = lqg_variance(lq, sp)
    return {
        "filter": filter,
        "h": h,
        "noise": p.noise,
        "sigma_n": p.sigma_n,
        "rule": _settings(x_rule, v_rule),
        "rule_fit": q,
        "optimal": _settings(x_opt, v_opt),
        "optimal_evaluations": opt.n_evaluations,
        "lqg": v_lqg.as_dict(),
    }


def table2(objective: str = "sampled") -> list[dict]:
    """Table 2 rows: ours, the printed values, and the std at the printed settings."""
    rows = []
    for filt, printed in TABLE2.items():
        r = evaluate(TABLE2_PARAMS, filt, TABLE2_H, objective)
        sp = sampled(build_system(TABLE2_PARAMS, filt, TABLE2_H))
        at_printed = {}
        for half in ("rule", "optimal"):
            k_P, T_I, T_D, _ = printed[half]
            at_printed[half] = pid_variance(sp, k_P, T_I, T_D).as_dict()
        r["printed"] = {half: dict(zip((*KEYS, "std_y"), printed[half], strict=True)) for half in ("rule", "optimal")}
        r["at_printed_settings"] = at_printed
        rows.append(r)
    return rows
