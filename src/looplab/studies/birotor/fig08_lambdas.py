"""Fig. 8 of the paper: CTC tracking and command u for the six Lambda values.

One recorded run per Lambda (seed ``seed``) gives the traces of the figure; a short
metrics-only Monte Carlo (``seeds``) gives the command's fluctuation (total variation of
u over the run) and the fraction of control periods spent in saturation, and one
noise-free run per Lambda gives the fluctuation the trajectory alone needs, so that
"highly fluctuating" can be stated as a ratio.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...plants.birotor.monte_carlo import monte_carlo, summarize
from ...plants.birotor.setup import PAPER_LAMBDAS, BirotorScenario, simulate


def run(base: BirotorScenario, lambdas=PAPER_LAMBDAS, seed: int = 1, seeds=5, backend: str = "numba") -> dict:
    """Traces and u statistics of the CTC for each Lambda.

    Parameters
    ----------
    base : BirotorScenario
        Reading, plant and noise; ``controller`` and ``lam`` are set here.
    lambdas : sequence of float
        CTC gains, 1/s.
    seed : int
        Noise seed of the recorded runs shown in the figure.
    seeds : int or sequence of int
        Seeds of the Monte Carlo behind the u statistics.

    Returns
    -------
    dict
        ``lambdas``; ``runs`` (one :class:`SystemResult` per Lambda, not JSON);
        ``rows`` (per Lambda: ``lambda``, ``iae`` of the shown run, ``status``,
        ``tv_u`` and ``sat_fraction`` means over the seeds, ``tv_u_noise_free`` and
        ``fluctuation_ratio`` = tv_u / tv_u_noise_free).
    """
    lams = [float(x) for x in lambdas]
    seed_list = list(range(seeds)) if isinstance(seeds, int) else list(seeds)
    scen = [base.replace(controller="ctc", lam=lam) for lam in lams]
    runs = [simulate(s, seed=seed, backend=backend) for s in scen]
    quiet = [simulate(s.replace(sigma=0.0), seed=None, backend=backend, record=False) for s in scen]
    mc = monte_carlo(scen, seed_list, backend=backend)
    rows = []
    for lam, r, q, mets in zip(lams, runs, quiet, mc):
        tv = summarize(mets, "total_variation_u")
        sat = summarize(mets, "saturated_fraction")
        tv0 = q.metrics["inputs"]["u"]["total_variation"] if q.status == "ok" else None
        ratio = tv["mean"] / tv0 if (tv["mean"] is not None and tv0) else None
        rows.append(
            {
                "lambda": lam,
                "iae": r.metrics["iae"],
                "status": r.status,
                "t_stop": r.metrics["t_stop"],
                "tv_u": tv["mean"],
                "sat_fraction": sat["mean"],
                "n_diverged": tv["n_diverged"],
                "tv_u_noise_free": tv0,
                "fluctuation_ratio": ratio,
            }
        )
    return {
        "lambdas": lams,
        "seed": seed,
        "seeds": len(seed_list),
        "runs": runs,
        "rows": rows,
        "scenario": base.describe(),
    }


def table(result: dict) -> pd.DataFrame:
    """The traces behind the figure: time, reference and, per Lambda, alpha and u."""
    runs = result["runs"]
    n = max(len(r.time) for r in runs)
    longest = max(runs, key=lambda r: len(r.time))
    cols = {"time_s": longest.time, "ref_deg": longest["alpha_ref"]}
    for lam, r in zip(result["lambdas"], runs):
        pad = n - len(r.time)  # a diverged run stops early: pad with NaN, marked as such
        cols[f"alpha_deg_L{lam:g}"] = np.concatenate([r["alpha"], np.full(pad, np.nan)])
        cols[f"u_s_L{lam:g}"] = np.concatenate([r["u"], np.full(pad, np.nan)])
    return pd.DataFrame(cols)


def plot(result: dict, u_max: float = 6e-4):
    """Six rows (one per Lambda): tracking on the left, the command u on the right."""
    from matplotlib.figure import Figure

    from ...report.figures import plain_ticks

    runs = result["runs"]
    fig = Figure(figsize=(12, 2.0 * len(runs) + 0.8), layout="constrained")
    axes = fig.subplots(len(runs), 2, sharex=True, squeeze=False)
    for i, (lam, r, row) in enumerate(zip(result["lambdas"], runs, result["rows"])):
        a, b = axes[i]
        a.plot(r.time, r["alpha_ref"], "k--", lw=0.9, label=r"$\alpha^N$ (reference)")
        a.plot(r.time, r["alpha"], "C0", lw=0.8, label=r"$\alpha$ (true)")
        a.set_ylabel(r"$\alpha$ [deg]")
        iae = f"diverged at {row['t_stop']:.1f} s" if row["status"] != "ok" else f"Eq. 24 = {row['iae']:.0f} deg s"
        a.set_title(rf"$\Lambda$ = {lam:.2f} 1/s: {iae}", fontsize=9, loc="left")
        b.plot(r.time, r["u"], "C1", lw=0.4, label="u (saturated)")
        for lim in (u_max, -u_max):
            b.axhline(lim, color="k", ls="--", lw=0.8)
        b.set_ylabel("u [s]")
        plain_ticks(b.yaxis)
        b.set_title(f"saturated {100 * (row['sat_fraction'] or 0):.1f} % of periods", fontsize=9, loc="left")
        if i == 0:
            a.legend(loc="upper right", fontsize=7)
            b.legend(loc="upper right", fontsize=7)
    axes[-1][0].set_xlabel("time [s]")
    axes[-1][1].set_xlabel("time [s]")
    fig.suptitle(f"Fig. 8: CTC with six Lambda values (seed {result['seed']}); dashed: u limits")
    return fig
