"""The paper's whole simulation study under every reading, and the claims table.

:func:`measure` runs every figure's study for one reading; :func:`reproduce` runs it for
all six readings (the default reading, :data:`readings.DEFAULT_READING`, named before the
run, with the full Monte Carlo; the others with fewer seeds), evaluates the claims by the
rule of docs/claims.md, scores the default reading (the headline, ``claims_score``) and each
other reading apart (a best-of-6 figure is labelled as such), and adds the headline numbers
under the paper's own integration (explicit Euler at 0.016 s). Writing the report is
:mod:`looplab.report`'s job.
"""

from __future__ import annotations

import datetime as _dt
import platform
import time

from ...core.parallel import default_jobs, map_processes
from ...plants.birotor.monte_carlo import monte_carlo, summarize
from ...plants.birotor.setup import BirotorScenario
from ...report.claims import readings_summary, score
from . import claims as claims_mod
from . import fig08_lambdas, fig09_ranking, fig11_chirp, fig12_disturbance, fig15_pid_ff, fig16_robustness
from .readings import DEFAULT_INTEGRATION, DEFAULT_READING_REASON, READINGS, default_reading, parse, scenario
from .sweep import lambda_sweep

FIGURE_SEED = 1  # the noise seed of the traces shown in the figures
FIG8_SEEDS = 5  # seeds behind the u statistics of Fig. 8
FIG15_SEEDS = 5
SETTLE_SEEDS = 10


def _check_count(name, v, lo=1):
    if not (isinstance(v, int) and not isinstance(v, bool) and v >= lo):
        raise ValueError(f"{name}={v!r}: must be a whole number >= {lo}")
    return v


def measure(
    reading: str,
    seeds: int = 100,
    backend: str = "numba",
    integration: str = DEFAULT_INTEGRATION,
    base: BirotorScenario | None = None,
    quick: bool = False,
) -> dict:
    """Every study of the paper's simulation sections under ``reading``.

    ``seeds`` drives the Monte Carlo figures (Fig. 9, Fig. 16); ``quick`` shortens the
    other studies' seed counts to 2 (for tests). Returns the studies' results by name
    (``fig08`` ... ``fig16``, ``free``) and ``timing_s``.
    """
    parse(reading)
    _check_count("seeds", seeds)
    s = scenario(reading, base, integration)
    few = 2 if quick else None
    t0 = time.perf_counter()
    timing = {}
    out = {"reading": reading, "integration": integration, "seeds": seeds}

    def timed(name, fn):
        t = time.perf_counter()
        out[name] = fn()
        timing[name] = time.perf_counter() - t

    timed("fig08", lambda: fig08_lambdas.run(s, seed=FIGURE_SEED, seeds=few or FIG8_SEEDS, backend=backend))
    timed("fig09", lambda: fig09_ranking.run(s, seeds=seeds, backend=backend))
    timed("fig11", lambda: fig11_chirp.run(s, seed=FIGURE_SEED, backend=backend))
    timed("free", lambda: fig11_chirp.free_oscillation(s, backend=backend))
    timed("fig12", lambda: fig12_disturbance.run(s, seed=FIGURE_SEED, backend=backend))
    timed("fig15", lambda: fig15_pid_ff.run(s, seed=FIGURE_SEED, seeds=few or FIG15_SEEDS, backend=backend))
    timed("fig16", lambda: fig16_robustness.run(s, seeds=seeds, settle_seeds=few or SETTLE_SEEDS, backend=backend))
    timing["total"] = time.perf_counter() - t0
    out["timing_s"] = timing
    return out


def headline_integration(readings, seeds: int, backend: str = "numba", integration: str = "euler-16ms") -> dict:
    """Eq. 24 of the CTC (all six Lambda, best Lambda) and of PID-FF under ``integration``,
    per reading: the numbers the paper's Euler script would have produced."""
    out = {}
    for rd in readings:
        s = scenario(rd, integration=integration)
        sw = lambda_sweep([1.75, 2.0, 2.25, 2.5, 2.75, 3.0], seeds, base=s, backend=backend)
        pid = summarize(monte_carlo([s.replace(controller="pid-ff")], list(range(seeds)), backend=backend)[0])
        ctc225 = next(r for r in sw["rows"] if abs(r["lambda"] - 2.25) < 1e-9)
        out[rd] = {
            "ctc_2_25": ctc225,
            "best_lambda": sw["best_lambda"],
            "rows": sw["rows"],
            "pid_ff": pid,
            "seeds": seeds,
            "integration": integration,
        }
    return out


def families(readings) -> list[list[str]]:
    """``readings`` grouped by the plant kernels they run, in order of first appearance.

    Why: the compiled loops of a run are keyed by its kernels and sizes, not by parameter
    values, and inside a family the controllers, references and integrators share one loop
    (:func:`_measure_family`), so what is left is the plant kernel: the actuator readings
    ``delay`` and ``lag`` and both inverse gains run the same one, ``taylor`` another (it
    reads the command's rate). One family per process compiles its loop once, and two
    families compile theirs side by side on two cores."""
    from ...plants.birotor.system import birotor_system

    out: dict[str, list[str]] = {}
    for rd in readings:
        key = birotor_system(scenario(rd).plant).deriv.__qualname__
        out.setdefault(key, []).append(rd)
    return list(out.values())


def _measure_family(group, seeds, other_seeds, default, backend, quick, euler_seeds, say=None):
    """:func:`measure` of each reading of ``group`` and its Euler headline (a piece of
    :func:`reproduce`, run in a process of its own or in this one): ``(measurements,
    euler, Euler seconds)``."""
    from ...engine.mimo import shared_bindings
    from ...plants.birotor.one_loop import together

    say = say or (lambda msg: None)
    meas = {}
    # one compiled loop per plant kernel (the same bits): Fig. 12's torque input, Fig. 16's
    # fractional dead times and the paper's Euler run in the loops of the other runs
    # (shared_bindings), and both controllers and both references in one loop (together)
    with shared_bindings(), together():
        for rd in group:
            n = seeds if rd == default else other_seeds
            say(f"reading {rd}: {n} seeds")
            meas[rd] = measure(rd, seeds=n, backend=backend, quick=quick)
        euler, t_euler = {}, 0.0
        if euler_seeds:
            say(f"Euler at 0.016 s ({', '.join(group)}): {euler_seeds} seeds")
            t = time.perf_counter()
            euler = headline_integration(group, euler_seeds, backend=backend)
            t_euler = time.perf_counter() - t
    return meas, euler, t_euler


def versions() -> dict:
    import matplotlib
    import numba
    import numpy
    import scipy

    from ... import __version__

    return {
        "looplab": __version__,
        "python": platform.python_version(),
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "matplotlib": matplotlib.__version__,
        "platform": platform.platform(),
    }


def reproduce(
    seeds: int = 100,
    other_seeds: int = 20,
    backend: str = "numba",
    readings=READINGS,
    euler_seeds: int | None = None,
    quick: bool = False,
    progress=None,
    jobs: int | None = None,
) -> dict:
    """Run the study under each reading and evaluate the claims.

    Parameters
    ----------
    seeds : int
        Monte Carlo seeds under the default reading (Fig. 9 and Fig. 16).
    other_seeds : int
        Seeds under the other readings.
    euler_seeds : int or None
        Seeds of the Euler/0.016 s headline (default: ``other_seeds``); 0 skips it.
    progress : callable or None
        Called with a one-line status per step.
    jobs : int or None
        Processes for the reading families (:func:`families`: readings that share their
        compiled loops stay together); default :func:`looplab.core.parallel.default_jobs`.
        The numbers do not depend on it.

    Returns
    -------
    dict
        ``measurements`` {reading: :func:`measure` result}, ``claims`` (rows of
        :func:`claims.evaluate`), ``default_reading`` (:data:`readings.DEFAULT_READING`,
        named before the run) and its ``default_reading_reason``, ``claims_score`` (the
        headline: ``report.claims.score`` of the default reading), ``readings_scores``
        (every reading of the paper scored apart) and ``best_of_readings`` (the best of
        them, labelled "best of N readings": never the headline), ``euler``, ``seeds``,
        ``other_seeds``, ``versions``, ``date``, ``timing_s``.
    """
    _check_count("seeds", seeds)
    _check_count("other_seeds", other_seeds)
    readings = list(dict.fromkeys(READINGS if readings is None else readings))
    for r in readings:
        parse(r)
    default = default_reading()
    if default not in readings:
        readings.insert(0, default)
    say = progress or (lambda msg: None)
    t0 = time.perf_counter()
    ne = other_seeds if euler_seeds is None else euler_seeds
    order = [default] + [r for r in readings if r != default]
    groups = families(order)
    pieces = [(g, seeds, other_seeds, default, backend, quick, ne) for g in groups]
    jobs = min(default_jobs() if jobs is None else jobs, len(pieces))
    if jobs > 1:
        say(f"{len(order)} readings in {jobs} processes: " + "; ".join(", ".join(g) for g in groups))
        parts = map_processes(_measure_family, pieces, jobs)
    else:
        parts = []
        for p in pieces:
            parts.append(_measure_family(*p, say=say))
    meas = {rd: m for part in parts for rd, m in part[0].items()}
    meas = {rd: meas[rd] for rd in order}
    rows = claims_mod.evaluate({rd: meas[rd] for rd in readings})
    per, best = paper_readings_scores(rows, readings, default)
    euler = {}
    if ne:
        found = {rd: e for part in parts for rd, e in part[1].items()}
        euler = {rd: found[rd] for rd in readings}
        euler["_timing_s"] = sum(part[2] for part in parts)  # summed over the processes
    return {
        "measurements": meas,
        "claims": rows,
        "default_reading": default,
        "default_reading_reason": DEFAULT_READING_REASON,
        "claims_score": score(rows, default),
        "readings_scores": per,
        "best_of_readings": best,
        "readings": readings,
        "euler": euler,
        "seeds": seeds,
        "other_seeds": other_seeds,
        "backend": backend,
        "versions": versions(),
        "date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "timing_s": time.perf_counter() - t0,
    }


def paper_readings_scores(rows: list[dict], readings, default: str) -> tuple[dict, dict]:
    """Every reading of the paper scored apart (``report.claims.readings_summary`` over the
    rows of the paper's readings; the other variants of S11 and S12 are rows of their own, not a reading
    of the whole table), and the best of them, labelled ``"best of N readings"``: ties go
    to the default, then to the order of ``readings``. Never the headline."""
    order = list(readings)
    per = readings_summary([r for r in rows if r["reading"] in order], default)
    per = {rd: per[rd] for rd in order if rd in per}
    name = max(per, key=lambda rd: (per[rd]["matched"], rd == default, -order.index(rd)))
    best = {
        "label": f"best of {len(per)} readings",
        "reading": name,
        "score": per[name],
        "text": f"best of {len(per)} readings: {name}, {per[name]['text'].split(' (')[0]} (not the headline)",
    }
    return per, best


def claims_json(result: dict, report_path=None) -> dict:
    """The ``--json`` payload: the claims rows (every reading), the default reading and its
    reason, the headline ``claims_score``, every reading's score and the labelled best of
    them, and the report path."""
    return {
        "claims": result["claims"],
        "default_reading": result["default_reading"],
        "default_reading_reason": result["default_reading_reason"],
        "s12_default_contrast": claims_mod.S12_DEFAULT_CONTRAST,
        "claims_score": result["claims_score"],
        "readings_scores": result["readings_scores"],
        "best_of_readings": result["best_of_readings"],
        "seeds": {"default_reading": result["seeds"], "other_readings": result["other_seeds"]},
        "report": None if report_path is None else str(report_path),
        "timing_s": result["timing_s"],
    }
