"""``--quick``'s Figs. 2, 5, 7 and 12 (issue 31): the full run's new figures drawn from
shortened runs, so that the first look shows them too. Each caption says how its runs were
shortened. Nothing here feeds a claims row: the rows still say ``not run (--quick)``, and the
full run draws these figures from its own runs (``study._chapter_figures``, Fig. 12 in
``case1_study.case1_figures``).

Against the full run:

* Fig. 2: Case 1's dry and rain excitations 3 days of the full 4 (days 7-10, after the same
  7-day dry pre-run), identified from every 2nd sample (the identification's cost grows
  faster than its samples): the held-out quarter is 0.75 day; Case 2's dry identification as
  the full run's (700 samples);
* Fig. 5: the full run's 1-day tests as they are (they start from equilibria);
* Fig. 7: days 8-10 (the days it shows) from the set-point equilibrium at day 8, where the full
  run starts it at day 0 and runs 14 days; the benchmark's trace is left out;
* Fig. 12: days 7-8 of the full run's 7-10, from the same day-7 state.

The cost (two shared cores): 20-30 s once BSM1's compiled kernels are on disk (the full run's
own: the multivariable PI, the excitation, the default strategy); a cold cache compiles them
first, minutes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

FIG2_CASE1 = (7.0, 10.0)  # d of the influent file (full run: 7-11)
FIG2_EVERY = 2  # Case 1's samples kept (full run: every one, 0.001 d)
FIG7_FROM = 8.0  # d of the dry file (full run: from day 0, 14 days)
FIG12_WINDOW = (7.0, 8.0)  # d of the influent file (full run: 7-10)


def _fig2(x7, u_ol, x_u2, u_u2, out: Path, backend: str):
    from ...identification.subspace import detrend, identify
    from . import case1 as C1
    from . import case2 as C2
    from . import case2_study as S2
    from .case1_study import _fig2_traces
    from .figures import fig2

    # every FIG2_EVERY-th sample: nfoursid's SVDs grow faster than the samples
    ex = {
        k: {key: v[::FIG2_EVERY] for key, v in C1.excite(x7, u_ol, k, FIG2_CASE1, backend=backend).items()}
        for k in ("dry", "rain")
    }
    models = {}
    for k, d in ex.items():
        u = np.hstack([d["u"], d["d"]])
        n = int(len(u) * 0.75)  # the model from the first three quarters, as identify_case1
        models[k + "+d"] = identify(u[:n], d["y"][:n], C1.ORDERS[k], C1.SAMPLE * FIG2_EVERY)
    # Case 2: case2_study.identify_dry's path from the operating point already at hand
    x7_2 = C1.window_state(x_u2, u_u2, "dry", S2.DRY_WINDOW[0], backend=backend)
    e2 = C2.excite_window(x7_2, u_u2, "dry", S2.DRY_WINDOW, backend=backend)
    m2, _ = C2.identify_case2(e2["u"], e2["y"], d=e2["d"])
    n = int(len(e2["u"]) * 0.75)
    uv = detrend(np.hstack([e2["u"], e2["d"]])[n:])
    case2c = {"t": e2["t"][n:], "y": detrend(e2["y"][n:]), "yhat": m2.simulate(uv)}
    a, b = FIG2_CASE1
    note = (
        f"--quick: Case 1's excitations days {a:g}-{b:g} ({b - a:g} of 4 days), identified from every "
        f"{FIG2_EVERY}nd sample ({C1.SAMPLE * FIG2_EVERY:g} d); Case 2's as the full run's"
    )
    return fig2(_fig2_traces(ex, models), case2c, out, note=note)


def _fig5(x_u2, u_u2, x_cl, u_cl, out: Path, backend: str):
    from .case2_study import FIG5_STEP_T, fig5_runs, printed_gains
    from .figures import fig5

    _, traces = fig5_runs(printed_gains("constant"), x_u2, u_u2, x_cl, u_cl, backend=backend)
    return fig5(
        traces,
        out,
        "Table 4's printed constant gains",
        FIG5_STEP_T,
        note="--quick: the full run's own 1-day tests, not shortened",
    )


def _fig7(x_cl, u_cl, out: Path, backend: str):
    from ...plants.bsm1.influent import influent
    from . import case2 as C2
    from .case2_study import FIG7_DAYS, TRACE_KEYS, _loop, printed_gains
    from .figures import fig7

    sig, dt = influent("dry")
    signal = (np.ascontiguousarray(sig[int(round(FIG7_FROM / dt)) :]), dt)
    days = FIG7_DAYS[1] - FIG7_FROM
    traces = {}
    for meth, (kp, ki) in printed_gains("dry").items():
        gains = C2.gains_on_bsm1(np.asarray(kp), np.asarray(ki), None)
        res = _loop(gains, x_cl, u_cl, dict(C2.SET_POINTS), days, signal, backend, meth)
        if res.status == "ok":
            traces[meth] = {"t": res.time[::4] + FIG7_FROM, **{k: res.signals[k][::4] for k in TRACE_KEYS}}
    note = (
        f"--quick: days {FIG7_FROM:g}-{FIG7_DAYS[1]:g} run from the set-point equilibrium at day {FIG7_FROM:g} "
        "(the full run: 14 days from day 0), no benchmark trace"
    )
    return fig7(traces, out, "Table 4's printed dry gains", note=note)


def _fig12(x7, u_ol, out: Path, backend: str):
    from . import case1 as C1
    from .case1_study import FIG12_EXTRA, printed_gains
    from .figures import fig12

    start, end = FIG12_WINDOW
    sched = dict(zip(C1.Y1, C1.SET_POINTS, strict=True))
    rtraces: dict = {}
    for kind in ("dry", "rain"):
        kp, ki = printed_gains(kind)["M4"]
        try:
            res = C1.closed_loop(
                C1.gains_on_bsm1(kp, ki, u_ol), x7, u_ol, sched, end - start, kind, start, backend, "M4"
            )
        except RuntimeError:  # fig12 draws the panel as failed
            continue
        rtraces[f"{kind}/printed"] = {"M4": {"t": res.time + start, **{o: res.signals[o] for o in C1.Y1 + FIG12_EXTRA}}}
    note = f"--quick: days {start:g}-{end:g} of the full run's 7-10, from the same day-7 state"
    return fig12(rtraces, out, note=note)


def quick_figures(x_ol, out: Path, backend: str) -> list:
    """Figs. 2, 5, 7 and 12 from the shortened runs (module docstring): ``(file, caption)``
    each; a figure whose runs fail is left out (its runs are the full run's to judge)."""
    from ...plants.bsm1.simulate import DefaultControl, closed_loop_steady_state, open_loop_commands
    from . import case1 as C1
    from . import case2 as C2

    u_ol = open_loop_commands()
    x7 = C1.window_state(x_ol, u_ol, "dry", FIG2_CASE1[0], backend=backend)  # Case 1's day-7 state
    x_u2, u_u2 = C2.operating_point(x_ol)
    x_cl, kla5, q_intr = closed_loop_steady_state(x_ol, DefaultControl(), backend=backend)
    u_cl = u_u2.copy()
    u_cl[4], u_cl[5] = kla5, q_intr
    made = []
    for draw in (
        lambda: _fig2(x7, u_ol, x_u2, u_u2, out, backend),
        lambda: _fig5(x_u2, u_u2, x_cl, u_cl, out, backend),
        lambda: _fig7(x_cl, u_cl, out, backend),
        lambda: _fig12(x7, u_ol, out, backend),
    ):
        try:
            made.append(draw())
        except (RuntimeError, ValueError, np.linalg.LinAlgError):  # a quick figure must not sink the study
            continue
    return [m for m in made if m]
