"""Fig. 9 of the paper: the six Lambda values ranked by Eq. 24, noise as a Monte Carlo.

The runs themselves are :func:`looplab.studies.birotor.sweep.lambda_sweep`; this module
adds the ranking, the standard error of each mean and whether the best Lambda is
distinguishable from the runner-up, then draws and tabulates it.
"""

from __future__ import annotations

import math

import pandas as pd

from ...plants.birotor.setup import PAPER_LAMBDAS, BirotorScenario
from .sweep import lambda_sweep


def run(base: BirotorScenario, seeds=100, lambdas=PAPER_LAMBDAS, backend: str = "numba") -> dict:
    """Eq. 24 per Lambda over ``seeds`` noise seeds, ranked.

    Returns
    -------
    dict
        :func:`lambda_sweep`'s result plus, per row, ``sem`` (standard error of the mean,
        deg s) and ``rank`` (1 = lowest mean; diverged Lambdas rank last), and
        ``ranking`` (Lambdas best first), ``runner_up`` and ``separated`` (the best and the
        runner-up means differ by more than twice their combined standard error).
    """
    res = lambda_sweep(lambdas, seeds, base=base, backend=backend)
    for row in res["rows"]:
        ok = row["n"] - row["n_diverged"]
        row["sem"] = row["std"] / math.sqrt(ok) if (row["std"] is not None and ok > 0) else None

    def key(row):
        return (row["n_diverged"] > 0 or row["mean"] is None, row["mean"] if row["mean"] is not None else 0.0)

    ranked = sorted(res["rows"], key=key)
    for i, row in enumerate(ranked):
        row["rank"] = i + 1
    res["ranking"] = [r["lambda"] for r in ranked]
    res["runner_up"] = ranked[1]["lambda"] if len(ranked) > 1 else None
    sep = None
    if len(ranked) > 1 and not key(ranked[0])[0] and not key(ranked[1])[0]:
        a, b = ranked[0], ranked[1]
        sep = (b["mean"] - a["mean"]) > 2.0 * math.hypot(a["sem"] or 0.0, b["sem"] or 0.0)
    res["separated"] = sep
    return res


def table(result: dict) -> pd.DataFrame:
    cols = ["lambda", "mean", "std", "sem", "min", "max", "n", "n_diverged", "first_divergence_s", "rank"]
    df = pd.DataFrame([{c: r.get(c) for c in cols} for r in result["rows"]])
    return df.rename(
        columns={
            "lambda": "lambda_1_per_s",
            "mean": "eq24_mean_deg_s",
            "std": "eq24_std_deg_s",
            "sem": "eq24_sem_deg_s",
            "min": "eq24_min_deg_s",
            "max": "eq24_max_deg_s",
        }
    )


def plot(result: dict, title_extra: str = ""):
    """Mean Eq. 24 per Lambda with +-1 std bars and the min-max range over seeds."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4.2), layout="constrained")
    ax = fig.subplots()
    for row in result["rows"]:
        lam = row["lambda"]
        if row["mean"] is None:
            ax.annotate(
                "all runs diverged",
                (lam, 0),
                rotation=90,
                fontsize=8,
                ha="center",
                va="bottom",
                xycoords=("data", "axes fraction"),
            )
            continue
        ax.plot([lam, lam], [row["min"], row["max"]], color="0.6", lw=6, solid_capstyle="butt")
        ax.errorbar(lam, row["mean"], yerr=row["std"], fmt="o", color="C0", capsize=4)
        if row["n_diverged"]:
            ax.annotate(
                f"{row['n_diverged']} diverged",
                (lam, row["max"]),
                fontsize=7,
                ha="center",
                xytext=(0, 4),
                textcoords="offset points",
                color="C3",
            )
    best = result.get("best_lambda")
    if best is not None:
        ax.axvline(best, color="C2", ls=":", lw=1, label=rf"best $\Lambda$ = {best:g} 1/s")
    ax.axvline(2.25, color="k", ls="--", lw=0.8, label=r"paper's simulation optimum 2.25 1/s")
    ax.set_xlabel(r"$\Lambda$ [1/s]")
    ax.set_ylabel("Eq. 24: $\\int_5^{85} |\\alpha^N - \\alpha|\\,dt$ [deg s]")
    ax.set_xticks(result["lambdas"])
    ax.legend(fontsize=8, loc="best")
    ax.set_title(
        f"Fig. 9: Eq. 24 over {result['seeds']} noise seeds (dot: mean, bar: +-1 std, grey: min-max){title_extra}",
        fontsize=9,
    )
    return fig
