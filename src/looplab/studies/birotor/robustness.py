"""Fig. 16 of the paper: both controllers on an altered plant, keeping the nominal model.

The plant is changed by ``BirotorParams.scaled`` (Theta, d, tau by +-factor; the static
set A, c0..c4 together; tau by ``tau_factor``) while the controller keeps the base
scenario's plant as its model, as in the paper. CTC runs with Lambda = 2.25, PID-FF with
the Table 3 gains.
"""

from __future__ import annotations

import math

from ...plants.birotor.monte_carlo import monte_carlo, summarize
from ...plants.birotor.pid_ff import TABLE3
from ...plants.birotor.setup import BirotorScenario
from .sweep import _check_seeds

ROBUSTNESS_LAMBDA = 2.25
CONTROLLERS = ("ctc", "pid-ff")


def _pct(f: float) -> str:
    return f"{100 * f:g}%"


def robustness_cases(factor=0.25, tau_factor=2.5) -> list[tuple[str, dict]]:
    """The Fig. 16 cases: ``(name, factors for BirotorParams.scaled)``."""
    for name, v, lo in (("factor", factor, 0.0), ("tau_factor", tau_factor, 0.0)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > lo):
            raise ValueError(f"{name}={v!r}: must be a finite number > 0")
    if factor >= 1:
        raise ValueError(f"factor={factor!r}: must be < 1 (a plant parameter cannot shrink to <= 0)")
    cases: list[tuple[str, dict]] = [("nominal", {})]
    for par in ("theta", "d", "tau"):
        cases.append((f"{par} +{_pct(factor)}", {par: 1 + factor}))
        cases.append((f"{par} -{_pct(factor)}", {par: 1 - factor}))
    cases.append((f"static +{_pct(factor)}", {"static": 1 + factor}))
    cases.append((f"static -{_pct(factor)}", {"static": 1 - factor}))
    cases.append((f"tau x{tau_factor:g}", {"tau": tau_factor}))
    return cases


def robustness_table(
    seeds,
    base: BirotorScenario = BirotorScenario(),
    backend="numba",
    factor=0.25,
    tau_factor=2.5,
    progress=False,
    scheduler=None,
) -> dict:
    """Eq. 24 statistics of CTC and PID-FF on each altered plant.

    Parameters
    ----------
    seeds : int or sequence of int
        A count n (seeds 0 .. n-1) or the seeds themselves.
    base : BirotorScenario
        Its ``plant`` is the nominal model the controllers keep (and the plant before
        alteration); its ``model`` (if set) is ignored here. Actuator reading, noise,
        inverse gain and the reference come from it.
    factor, tau_factor : float
        Relative change (0.25: +-25 %) and the dead-time multiplier.

    Returns
    -------
    dict
        ``seeds`` (count), ``cases`` (one per case: ``case``, ``factors``, and for
        ``"ctc"`` and ``"pid-ff"`` the :func:`summarize` dict of Eq. 24), ``lambda``,
        ``pid_gains`` and ``scenario``.
    """
    seed_list = _check_seeds(seeds)
    nominal = base.plant
    cases = robustness_cases(factor, tau_factor)
    scenarios = []
    for _, factors in cases:
        altered = nominal.scaled(**factors)
        for ctrl in CONTROLLERS:
            scenarios.append(
                base.replace(plant=altered, model=nominal, controller=ctrl, lam=ROBUSTNESS_LAMBDA, pid=TABLE3)
            )
    results = monte_carlo(scenarios, seed_list, backend=backend, progress=progress, scheduler=scheduler)
    rows = []
    for i, (name, factors) in enumerate(cases):
        row = {"case": name, "factors": dict(factors)}
        for j, ctrl in enumerate(CONTROLLERS):
            row[ctrl] = summarize(results[2 * i + j], "iae")
        rows.append(row)
    return {
        "seeds": len(seed_list),
        "cases": rows,
        "lambda": ROBUSTNESS_LAMBDA,
        "pid_gains": {"kp": TABLE3.kp, "ki": TABLE3.ki, "kd": TABLE3.kd, "td": TABLE3.td, "Ts": TABLE3.Ts},
        "scenario": base.describe(),
    }
