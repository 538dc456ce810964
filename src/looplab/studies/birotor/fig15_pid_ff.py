"""Fig. 15 of the paper: PID with nonlinear feedforward (Table 3) against the CTC
(Lambda = 2.25) on the same trajectory, smoother and noise.

Besides Eq. 24, the over- and undershoot at the constant sections is measured: for each
step of the rough schedule (levels L0 -> L1 at t_s) the largest excursion of the true
angle beyond L1, ``max sign(L1 - L0) (alpha - L1)`` over the section [t_s, t_s + 10 s),
as a fraction of the step |L1 - L0|.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pandas as pd

from ...plants.birotor.setup import BirotorScenario, simulate
from ...signals.reference import PAPER_SCHEDULE

CTC_LAMBDA = 2.25
CONTROLLERS = ("ctc", "pid-ff")


def overshoots(t, y, steps=PAPER_SCHEDULE, section: float = 10.0) -> list[dict]:
    """Over/undershoot of ``y`` at each step of ``steps`` ((start, level) pairs)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    out = []
    for (_t0, l0), (t1, l1) in itertools.pairwise(steps):
        step = l1 - l0
        if step == 0:
            continue
        m = (t >= t1 - 1e-9) & (t < t1 + section - 1e-9)
        if not np.any(m):
            continue
        over = max(0.0, float(np.max(np.sign(step) * (y[m] - l1))))
        out.append(
            {"t_step_s": t1, "from_deg": l0, "to_deg": l1, "overshoot_deg": over, "overshoot_rel": over / abs(step)}
        )
    return out


def run(base: BirotorScenario, seed: int = 1, seeds=5, lam: float = CTC_LAMBDA, backend: str = "numba") -> dict:
    """Both controllers under ``seeds`` (recorded runs); traces of ``seed`` for the figure.

    Returns
    -------
    dict
        Per controller (``"ctc"``, ``"pid-ff"``): ``run`` (SystemResult of ``seed``, not
        JSON), ``iae_mean``/``iae_std`` over the seeds (None if any diverged),
        ``n_diverged``, ``overshoot_rel_mean`` (mean over steps and seeds),
        ``overshoot_rel_sem`` (the standard error of that mean over the seeds: the
        per-seed means' standard deviation over sqrt(seeds); None below 2 seeds) and
        ``overshoots`` (per step, seed ``seed``).
    """
    seed_list = list(range(seeds)) if isinstance(seeds, int) else list(seeds)
    # mixed values: the settings, then one dict per controller
    out: dict[str, Any] = {"seed": seed, "seeds": len(seed_list), "lambda": lam}
    for ctrl in CONTROLLERS:
        s = base.replace(controller=ctrl, lam=lam)
        shown = simulate(s, seed=seed, backend=backend)
        iaes, rel, per_seed, ndiv = [], [], [], 0
        for sd in seed_list:
            r = shown if sd == seed else simulate(s, seed=sd, backend=backend)
            if r.status != "ok":
                ndiv += 1
                continue
            iaes.append(r.metrics["iae"])
            mine = [o["overshoot_rel"] for o in overshoots(r.time, r["alpha"])]
            rel.extend(mine)
            if mine:
                per_seed.append(float(np.mean(mine)))
        out[ctrl] = {
            "run": shown,
            "status": shown.status,
            "n_diverged": ndiv,
            "iae_mean": float(np.mean(iaes)) if iaes and not ndiv else None,
            "iae_std": float(np.std(iaes, ddof=1)) if len(iaes) > 1 and not ndiv else None,
            "overshoot_rel_mean": float(np.mean(rel)) if rel else None,
            "overshoot_rel_sem": float(np.std(per_seed, ddof=1) / np.sqrt(len(per_seed)))
            if len(per_seed) > 1
            else None,
            "overshoots": overshoots(shown.time, shown["alpha"]) if shown.status == "ok" else [],
        }
    return out


def table(result: dict) -> pd.DataFrame:
    a, b = result["ctc"]["run"], result["pid-ff"]["run"]
    n = min(len(a.time), len(b.time) // 2)  # PID-FF runs at half the CTC period
    tb = b.time[: 2 * n : 2]
    return pd.DataFrame(
        {
            "time_s": a.time[:n],
            "ref_deg": a["alpha_ref"][:n],
            "alpha_ctc_deg": a["alpha"][:n],
            "u_ctc_s": a["u"][:n],
            "time_pidff_s": tb,
            "alpha_pidff_deg": b["alpha"][: 2 * n : 2],
            "u_pidff_s": b["u"][: 2 * n : 2],
        }
    )


def plot(result: dict, u_max: float = 6e-4):
    from matplotlib.figure import Figure

    from ...report.figures import plain_ticks

    fig = Figure(figsize=(11, 6.5), layout="constrained")
    a, b, c = fig.subplots(3, 1, sharex=True)
    ctc, pid = result["ctc"], result["pid-ff"]
    a.plot(ctc["run"].time, ctc["run"]["alpha_ref"], "k--", lw=0.8, label=r"$\alpha^N$")
    for name, d, col in (("CTC", ctc, "C0"), ("PID-FF", pid, "C1")):
        lab = (
            f"{name}: Eq. 24 = {d['iae_mean']:.0f} deg s (mean of {result['seeds']} seeds)"
            if d["iae_mean"] is not None
            else f"{name}: diverged in {d['n_diverged']} seeds"
        )
        a.plot(d["run"].time, d["run"]["alpha"], col, lw=0.8, label=lab)
    a.set_ylabel(r"$\alpha$ [deg]")
    a.legend(fontsize=7, loc="upper right")
    b.plot(ctc["run"].time, ctc["run"]["u"], "C0", lw=0.4, label=rf"CTC u ($\Lambda$ = {result['lambda']:g})")
    c.plot(pid["run"].time, pid["run"]["u"], "C1", lw=0.4, label="PID-FF u (Table 3)")
    for ax in (b, c):
        for lim in (u_max, -u_max):
            ax.axhline(lim, color="k", ls="--", lw=0.8)
        ax.set_ylabel("u [s]")
        plain_ticks(ax.yaxis)
        ax.legend(fontsize=7, loc="upper right")
    c.set_xlabel("time [s]")
    fig.suptitle(f"Fig. 15: PID with nonlinear feedforward vs CTC (seed {result['seed']}); dashed: u limits")
    return fig
