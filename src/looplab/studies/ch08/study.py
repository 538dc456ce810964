"""Chapter 8's reproduction (Mansour, Konno & Uchiyama): the beam's checks, Table 1's
patterns on our arm, the criterion against K_vc (Fig. 16), the responses with K_vc = 0, the
maximum and the optimum (Figs. 17-19), the 5-5-7-1 surrogate trained by SCG, and the claims
table (docs/claims.md).

The chapter prints no number of its arm, so no printed criterion can be matched: ours is
another arm (plants/flexible_arm, docs/ch08.md). What can be judged are its qualitative claims.

**Default reading** (named before anything runs): ``g`` of Eq. 10 is the tip deflection, the
sign as printed (exact), the network's target ``log10 C`` standardised (the chapter says
"normalized" only). K_vc's range is our arm's, not the text's: the criterion's minimum on our
arm lies near 3e5 (in the controller's V per m^2 s), about 17 times the text's 17600, so the sweep runs to
:data:`KVC_MAX` = 1e6 (12.5 x the text's maximum 80000), which plays the part of the text's
"maximum K_vc" in Figs. 17-19. The text's own values (17600, 80000) are run too, as rows of their own.

Under ``looplab reproduce ch08 --scheduler local|tcp://HOST:PORT`` the surrogate's data set (chunks
of design points) and its network seeds (one training each) run as Dask tasks, with the same numbers
bit for bit; the K_vc sweeps stay one compiled batch here, since the sweep's wall time is the
simulator's side of the speed claim.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.jsonable import to_jsonable
from ...report.claims import (
    NOT_REPRODUCED,
    NOT_RUN_QUICK,
    NOT_TESTABLE,
    REPRODUCED,
    at_least,
    claim_row,
    margin,
    margin_text,
    score,
)

if TYPE_CHECKING:
    from .network import Surrogate

DEFAULT_READING = "deflection-sign"
#: the other readings of Eq. 10 run in full (controller settings): the smoothed sign (an option
#: of the controller, run as a reading where the exact sign chatters) and the root strain as g
#: with the strain as g, K_vc's range is scaled by (delta / strain)^2 of the static cantilever,
#: (2 L^2 / (3 h))^2 (the term is quadratic in g), so that the same sweep spans the same effect
READINGS: dict[str, dict[str, Any]] = {
    "deflection-tanh": {"sign": "tanh", "eps": 0.01},
    "strain-sign": {"signal": "strain"},
}


def kvc_scale(reading: str) -> float:
    """The factor on K_vc's range under ``reading`` (1 with the tip deflection as g)."""
    if READINGS.get(reading, {}).get("signal") != "strain":
        return 1.0
    p = _models()[0].params()
    return (2.0 * p.L**2 / (3.0 * p.thickness)) ** 2


#: the final run (Sect. 6): M_t, theta_ref, Kp, Kd (text)
FINAL = {"m_t": 0.5, "theta_deg": 24.0, "kp": 600.0, "kd": 400.0}
#: the text's K_vc values: its two optima (Fig. 16, Sect. 6) and its maximum
TEXT_KVC = {"optimum_fig16": 22500.0, "optimum_final": 17600.0, "maximum": 80000.0}
#: our arm's maximum K_vc (assumed: where our arm overshoots, as the text's 80000 does on its arm)
KVC_MAX = 1.0e6
#: the simulator's K_vc grid of Fig. 16 (full run), and the network's finer one
SWEEP_POINTS = 41
NET_POINTS = 401
#: the data set's ranges (Table 1's: theta_ref 5-25 deg, M_t 0.25-0.5 kg, Kp 300-800, Kd 100-400; K_vc ours)
RANGES = {
    "theta_deg": (5.0, 25.0),
    "m_t": (0.25, 0.5),
    "kp": (300.0, 800.0),
    "kd": (100.0, 400.0),
    "kvc": (0.0, KVC_MAX),
}
INPUTS = ("theta_deg", "m_t", "kp", "kd", "kvc")
N_TRAIN, N_TEST = 220, 60
DATA_SEEDS = {"train": 8, "test": 9}
NET_SEEDS = (0, 1, 2, 3, 4)
#: Table 1 as printed: theta_ref, M_t, K_p, K_d, K_vc, criterion (patterns 4 and 5 identical as printed)
TABLE1 = (
    (5, 0.5, 300, 100, 20000, "0.0129"),
    (15, 0.25, 800, 300, 80000, "7.242"),
    (10, 0.25, 600, 200, 0, "1.21"),
    (25, 0.5, 600, 200, 10000, "0.1825"),
    (25, 0.5, 600, 200, 10000, "0.1825"),
    (15, 0.25, 600, 150, 70000, "4.56"),
)
#: the mode counts of the convergence check
CONVERGENCE_MODES = (2, 3, 4, 6, 8)
#: residual vibration: max |delta| after this time (the hub's move is over by then), s
VIBRATION_FROM = 2.0
#: --quick: a reduced model (2 modes, 2 ms period), interpreted, three runs; its K_vc "optimum"
#: is the full run's region (assumed; the quick run has no sweep)
QUICK = {"modes": 2, "Ts": 0.002, "substeps": 2, "kvc_mid": 3.0e5}
#: the text's timing: simulator 1738 s, network 6 s
TEXT_TIMES = ("1738", "6")


def _models():
    from ... import registry as R

    pm = R.plant("flexible-arm")
    return pm, R.controller("mpid", pm)


def _records(point: dict, quick: bool, modes: int | None = None, ctrl: dict | None = None):
    """The engine's records of one pattern (``point``: theta_deg, m_t, kp, kd, kvc)."""
    pm, cm = _models()
    pp = pm.params(m_t=float(point["m_t"]), **({"modes": modes} if modes else {}))
    if quick:
        pp = replace(pp, modes=QUICK["modes"])
    sc = pm.scenario()
    sc = replace(sc, reference={"theta": math.radians(float(point["theta_deg"]))})
    if quick:
        sc = replace(sc, Ts=QUICK["Ts"], substeps=QUICK["substeps"])
    cp = cm.Params(kp=float(point["kp"]), kd=float(point["kd"]), kvc=float(point["kvc"]), **(ctrl or {}))
    return pm.records(pp, cm, cp, sc)


def run_points(
    points: list, backend: str, quick: bool = False, record: bool = False, modes: int | None = None, ctrl=None
):
    """Every pattern as one batch of the engine (interpreted: one after the other); returns the
    results (final states carry the criterion) and the wall time."""
    from ...engine.mimo import run_system_batch

    jobs = [(*_records(p, quick, modes, ctrl), 0) for p in points]
    t0 = time.perf_counter()
    res = run_system_batch(jobs, backend=backend, record=record, progress=False)
    return res, time.perf_counter() - t0


def criterion(res) -> float:
    return float(res.final_state["criterion"])


def design(n: int, seed: int) -> list:
    """A Latin hypercube over :data:`RANGES` (scipy.stats.qmc, seeded)."""
    from scipy.stats import qmc

    u = qmc.LatinHypercube(d=len(INPUTS), seed=seed).random(n)
    lo = np.array([RANGES[k][0] for k in INPUTS])
    hi = np.array([RANGES[k][1] for k in INPUTS])
    X = lo + u * (hi - lo)
    return [dict(zip(INPUTS, row)) for row in X]


def beam_checks(quick: bool, backend: str) -> dict:
    from scipy.linalg import eigh

    from ...plants.flexible_arm.beam import roots

    pm, _ = _models()
    p = pm.params()
    freqs = []
    for n in CONVERGENCE_MODES:
        m = replace(p, modes=n).galerkin()
        w = np.sqrt(np.abs(eigh(m.K, m.M, eigvals_only=True)))
        freqs.append(float(w[1] / (2 * math.pi)))
    conv: dict[str, Any] = {"modes": list(CONVERGENCE_MODES), "first_frequency_hz": freqs}
    out: dict[str, Any] = {
        "beta_L_clamped_free": [float(v) for v in roots(3, 0.0)],
        "beta_L_with_tip_mass": [float(v) for v in roots(3, p.m_t / (p.rho * p.L))],
        "modes": int(p.modes),
        "clamped_frequencies_hz": [float(v) for v in p.galerkin().omega / (2 * math.pi)],
        "convergence": conv,
    }
    if not quick:
        point = {**FINAL, "kvc": TEXT_KVC["optimum_final"]}
        cs = []
        for n in CONVERGENCE_MODES:
            res, _ = run_points([point], backend, modes=n)
            cs.append(criterion(res[0]))
        pm, cm = _models()
        chk = pm.step_check(pm.params(), cm, cm.Params(), pm.scenario(), backend=backend)
        out["step_check"] = {
            k: chk[k] for k in ("substeps", "integrator", "observed_order", "error_estimate", "tolerance", "ok")
        }
        i4, i8 = CONVERGENCE_MODES.index(4), CONVERGENCE_MODES.index(8)
        conv["criterion"] = cs
        conv["criterion_rel_change_4_to_8"] = abs(cs[i4] / cs[i8] - 1)
    return out


def responses(kvcs: dict, quick: bool, backend: str, ctrl=None) -> dict:
    """Figs. 17-19: the final run at each K_vc (label -> value), recorded."""
    labels = list(kvcs)
    pts = [{**FINAL, "kvc": kvcs[k]} for k in labels]
    res, _ = run_points(pts, backend, quick=quick, record=True, ctrl=ctrl)
    out = {}
    ref = math.radians(FINAL["theta_deg"])
    pm_ts = _models()[0].params().t_s
    for k, r in zip(labels, res):
        t = np.asarray(r.time)
        th = np.asarray(r.signals["theta"])
        d = np.asarray(r.signals["delta_tip"])
        late = t >= VIBRATION_FROM
        out[k] = {
            "kvc": kvcs[k],
            "status": r.status,
            "criterion": criterion(r),
            "overshoot_pct": float(max(0.0, (th.max() - ref) / ref * 100)),
            "residual_vibration_m": float(np.max(np.abs(d[late]))),
            "rms_deflection_m": float(np.sqrt(np.mean(d[t <= pm_ts] ** 2))),
            "max_deflection_m": float(np.max(np.abs(d))),
            "trace": {"t": t, "theta": th, "delta": d, "u": np.asarray(r.signals["u"])},
        }
    return out


def sweep(backend: str, ctrl=None, scale: float = 1.0) -> dict:
    kv = np.linspace(0.0, KVC_MAX * scale, SWEEP_POINTS)
    res, wall = run_points([{**FINAL, "kvc": float(k)} for k in kv], backend, ctrl=ctrl)
    return {"kvc": kv, "criterion": np.array([criterion(r) for r in res]), "wall_s": wall}


def _table1(backend: str, quick: bool) -> list:
    pts = [dict(zip(INPUTS, row[:5])) for row in TABLE1]
    res, _ = run_points(pts, backend, quick=quick)
    return [{**p, "printed": row[5], "ours": criterion(r)} for p, row, r in zip(pts, TABLE1, res)]


#: design points per Dask task of the data set under ``reproduce --scheduler`` (~2 s of compiled runs)
DATA_CHUNK = 32


def criteria(points: list, backend: str, quick: bool = False) -> list[float]:
    """The criterion of each pattern, from one batch of the engine (a job of
    :func:`looplab.engine.distributed.map_batches`: its records are built where it runs)."""
    res, _ = run_points(points, backend, quick=quick)
    return [criterion(r) for r in res]


def dataset(points: list, backend: str, quick: bool = False) -> tuple[np.ndarray, float]:
    """The criteria of the design ``points`` and the wall time: one compiled batch here, chunks of
    :data:`DATA_CHUNK` patterns as Dask tasks under ``reproduce --scheduler`` (each run is its own,
    so the numbers are the same bit for bit)."""
    from ...engine.distributed import map_batches

    t0 = time.perf_counter()
    c = map_batches(criteria, points, (backend, quick), chunk=DATA_CHUNK)
    return np.array(c), time.perf_counter() - t0


def net_grid() -> tuple[np.ndarray, np.ndarray]:
    """The network's K_vc grid of the final run: the K_vc values and the network's inputs there."""
    kv = np.linspace(0.0, KVC_MAX, NET_POINTS)
    return kv, np.array([[FINAL["theta_deg"], FINAL["m_t"], FINAL["kp"], FINAL["kd"], k] for k in kv])


def train_seed(
    X: np.ndarray, C: np.ndarray, Xt: np.ndarray, Ct: np.ndarray, sw: dict, seed: int
) -> tuple[dict, Surrogate]:
    """One network seed (a job of :func:`looplab.engine.distributed.map_runs`): the network
    trained on ``(X, C)`` from the weights of ``seed``, and its row (fit, held-out fit, its K_vc
    optimum and what that costs on the simulated sweep ``sw``: ``kvc`` and ``criterion``)."""
    from .network import nmse_r, train

    net = train(X, C, seed=seed)
    a = nmse_r(net.predict_target(X), net.scaling.target(C))
    b = nmse_r(net.predict_target(Xt), net.scaling.target(Ct))
    kv, Xs = net_grid()
    k_net = float(kv[int(np.argmin(net.predict(Xs)))])
    row = {
        "seed": seed,
        "train_nmse": a[0],
        "train_r": a[1],
        "test_nmse": b[0],
        "test_r": b[1],
        "kvc_opt_network": k_net,
        # the simulated criterion at the network's K_vc (the sweep interpolated) over its minimum
        "regret": float(np.interp(k_net, sw["kvc"], sw["criterion"]) / sw["criterion"].min() - 1),
        "iterations": int(getattr(net.result, "nit", 0)),
    }
    return row, net


def train_seeds(
    X: np.ndarray, C: np.ndarray, Xt: np.ndarray, Ct: np.ndarray, sw: dict, seeds: Iterable[int] = NET_SEEDS
) -> tuple[list[dict], list[Surrogate]]:
    """:func:`train_seed` for each of ``seeds``: one after the other here, one Dask task each
    under ``reproduce --scheduler`` (a training draws only from its seed: the same numbers bit for
    bit). Returns the rows and the networks, in seed order."""
    from ...engine.distributed import map_runs

    curve = {"kvc": np.asarray(sw["kvc"]), "criterion": np.asarray(sw["criterion"])}  # not the wall time
    out = map_runs(train_seed, [(X, C, Xt, Ct, curve, int(s)) for s in seeds])
    return [r for r, _ in out], [n for _, n in out]


def surrogate(backend: str, sw: dict) -> dict:
    train_pts, test_pts = design(N_TRAIN, DATA_SEEDS["train"]), design(N_TEST, DATA_SEEDS["test"])
    C, wall_train = dataset(train_pts, backend)
    Ct, wall_test = dataset(test_pts, backend)
    X = np.array([[p[k] for k in INPUTS] for p in train_pts])
    Xt = np.array([[p[k] for k in INPUTS] for p in test_pts])
    kv, Xs = net_grid()
    kvc_sim = float(sw["kvc"][int(np.argmin(sw["criterion"]))])
    seeds, nets = train_seeds(X, C, Xt, Ct, sw)
    first = seeds[0]
    # the speed ratio: the simulator's 41-point sweep (compiled batch, warm) against the
    # network's prediction of the same 41 points (best of many repeats: it takes microseconds)
    Xg = np.array([[FINAL["theta_deg"], FINAL["m_t"], FINAL["kp"], FINAL["kd"], k] for k in sw["kvc"]])
    reps = 2000
    t0 = time.perf_counter()
    for _ in range(reps):
        nets[0].predict(Xg)
    t_net = (time.perf_counter() - t0) / reps
    out = {
        **{k: first[k] for k in ("train_nmse", "train_r", "test_nmse", "test_r", "kvc_opt_network")},
        "kvc_opt_simulator": kvc_sim,
        "target": "standardised log10 C",
        "seeds": seeds,
        "n_train": N_TRAIN,
        "n_test": N_TEST,
        "n_weights": int(nets[0].theta.size),
        "dataset_wall_s": wall_train + wall_test,
        "sim_sweep_s": sw["wall_s"],
        "net_sweep_s": t_net,
        "net_curve": {"kvc": kv, "criterion": nets[0].predict(Xs)},
    }
    out["sklearn"] = _sklearn_check(X, C, Xt, Ct, nets[0])
    return out


def _sklearn_check(X, C, Xt, Ct, net) -> dict:
    """An independent surrogate: scikit-learn's MLPRegressor((5, 7), tanh, L-BFGS) on the
    same scaled data, where scikit-learn is installed (a test reference, not a dependency)."""
    try:
        from sklearn.neural_network import MLPRegressor
    except ImportError:
        return {"available": False}
    from .network import nmse_r

    sc = net.scaling
    m = MLPRegressor(
        hidden_layer_sizes=(5, 7), activation="tanh", solver="lbfgs", max_iter=5000, random_state=0, alpha=0.0
    )
    m.fit(sc.inputs(X), sc.target(C))
    a = nmse_r(m.predict(sc.inputs(X)), sc.target(C))
    b = nmse_r(m.predict(sc.inputs(Xt)), sc.target(Ct))
    return {"available": True, "train_nmse": a[0], "train_r": a[1], "test_nmse": b[0], "test_r": b[1]}


def _spearman(a, b) -> float:
    from scipy.stats import spearmanr

    if len(a) < 2:
        return float("nan")
    return float(spearmanr(a, b).statistic)


def claims(beam: dict, resp: dict, sw: dict | None, sur: dict | None, table1: list, quick: bool) -> list:
    R = DEFAULT_READING
    rows = _table1_rows(table1, R) + reading_rows(resp, sw, R)
    rows += _text_kvc_rows(resp) + _surrogate_rows(sur, R) + _convergence_rows(beam, R)
    return rows


def _table1_rows(table1, R) -> list:
    rows = []
    # Table 1: printed criteria of another arm
    for i, p in enumerate(table1, 1):
        rows.append(
            claim_row(
                f"Table 1 pattern {i}: criterion sum delta^2 e^t (theta_ref {p['theta_deg']:g}, M_t {p['m_t']:g}, "
                f"Kp {p['kp']:g}, Kd {p['kd']:g}, K_vc {p['kvc']:g})",
                where="Table 1",
                source_value=p["printed"],
                ours=f"{p['ours']:.4g}",
                tolerance="printed digits",
                verdict=NOT_TESTABLE,
                reading=R,
                why="the chapter's arm is not given (another arm: docs/ch08.md)",
            )
        )
    return rows


def reading_rows(resp: dict, sw: dict | None, R: str) -> list:
    """The rows of Figs. 16-19 under one reading."""
    rows = []
    if sw is None:
        rows.append(
            claim_row(
                "the criterion is U-shaped in K_vc (falls to a minimum, then rises)",
                where="Sect. 5.3, Figs. 4 and 16",
                source_value="minimum at K_vc = 22500",
                ours="",
                tolerance=margin_text("monotone") + ", on each side of the minimum",
                verdict=NOT_RUN_QUICK,
                reading=R,
            )
        )
    else:
        c, k = sw["criterion"], sw["kvc"]
        i = int(np.argmin(c))
        left = _spearman(k[: i + 1], c[: i + 1]) if i >= 1 else float("nan")
        right = _spearman(k[i:], c[i:]) if i < len(c) - 1 else float("nan")
        th = margin("monotone").value
        ok = 0 < i < len(c) - 1 and at_least(-left, th) and at_least(right, th)
        rows.append(
            claim_row(
                "the criterion is U-shaped in K_vc (falls to a minimum, then rises)",
                where="Sect. 5.3, Figs. 4 and 16",
                source_value="minimum at K_vc = 22500",
                ours=f"minimum at K_vc = {k[i]:.4g}; Spearman {left:.3f} before, {right:.3f} after",
                tolerance=margin_text("monotone") + ", on each side of the minimum",
                verdict=REPRODUCED if ok else NOT_REPRODUCED,
                reading=R,
                why="" if ok else "no interior minimum with monotone sides",
            )
        )
    # Figs. 17-19
    opt, zero, big = resp["optimum"], resp["zero"], resp["maximum"]
    ok = opt["rms_deflection_m"] < zero["rms_deflection_m"]
    rows.append(
        claim_row(
            "the tuned K_vc suppresses the tip vibration against K_vc = 0 (RMS tip deflection over t_s)",
            where="Sect. 6, Fig. 18",
            source_value="smaller (no number printed)",
            ours=f"{opt['rms_deflection_m']:.3g} m vs {zero['rms_deflection_m']:.3g} m",
            tolerance=margin_text("direction"),
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=R,
            why="" if ok else "the optimum's RMS tip deflection is not smaller",
        )
    )
    ok = opt["residual_vibration_m"] < zero["residual_vibration_m"]
    rows.append(
        claim_row(
            f"the tuned K_vc leaves less residual tip deflection than K_vc = 0 (max abs(delta) after {VIBRATION_FROM:g} s)",
            where="",
            source_value="",
            ours=f"{opt['residual_vibration_m']:.3g} m vs {zero['residual_vibration_m']:.3g} m",
            tolerance=margin_text("direction"),
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=R,
            origin="looplab",
            why="" if ok else "the tuned run is still moving (its overshoot) after the untuned one has settled",
        )
    )
    zero_err = 100 * margin("zero_error").value
    ok = big["overshoot_pct"] > zero_err
    rows.append(
        claim_row(
            f"the maximum K_vc ({big['kvc']:g}) makes the joint overshoot",
            where="Sect. 6, Fig. 17 (dash-dot); Fig. 4",
            source_value="overshoot (K_vc = 80000 on the chapter's arm)",
            ours=f"{big['overshoot_pct']:.3g} %",
            tolerance=f"more than {zero_err:g} % (the 'no overshoot' margin's bound)",
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=R,
            why="" if ok else "no overshoot beyond the margin",
        )
    )
    ok = opt["overshoot_pct"] <= zero_err
    rows.append(
        claim_row(
            f"the tuned K_vc ({opt['kvc']:.4g}) avoids that overshoot",
            where="Sect. 6, Fig. 17",
            source_value="no overshoot",
            ours=f"{opt['overshoot_pct']:.3g} %",
            tolerance=margin_text("zero_error"),
            verdict=REPRODUCED if ok else NOT_REPRODUCED,
            reading=R,
            why="" if ok else "the optimum overshoots",
        )
    )
    return rows


def _text_kvc_rows(resp) -> list:
    rows = []
    zero_err = 100 * margin("zero_error").value
    if "text-80000" in resp:
        t80 = resp["text-80000"]
        ok = t80["overshoot_pct"] > zero_err
        rows.append(
            claim_row(
                "K_vc = 80000 (the text's value) makes the joint overshoot",
                where="Sect. 6, Fig. 17",
                source_value="overshoot",
                ours=f"{t80['overshoot_pct']:.3g} %",
                tolerance=f"more than {zero_err:g} %",
                verdict=REPRODUCED if ok else NOT_REPRODUCED,
                reading="text-kvc-values",
                why="" if ok else "K_vc's scale is the arm's: on ours 80000 is below the optimum",
            )
        )
    return rows


def _surrogate_rows(sur, R) -> list:
    rows = []
    if sur is None:
        for what in ("held-out r > 0.95", "the network's K_vc optimum is close to the simulator's"):
            rows.append(
                claim_row(
                    f"the surrogate: {what}",
                    where="Sect. 5.3, Figs. 13-16",
                    source_value="",
                    ours="",
                    tolerance="see the full run",
                    verdict=NOT_RUN_QUICK,
                    reading=R,
                )
            )
    else:
        n_ok = sum(s["test_r"] > 0.95 for s in sur["seeds"])
        ok = n_ok > len(sur["seeds"]) / 2
        rows.append(
            claim_row(
                "the surrogate generalises: held-out r > 0.95 (the text: 0.9664 on a new data set)",
                where="Sect. 5.3",
                source_value="0.9664",
                ours=f"r = {sur['test_r']:.4f} (seed 0); > 0.95 in {n_ok} of {len(sur['seeds'])} seeds",
                tolerance="r > 0.95; more than half of the network seeds (unprinted initial weights)",
                verdict=REPRODUCED if ok else NOT_REPRODUCED,
                reading=R,
                why="" if ok else f"only {n_ok} seeds reach r > 0.95",
            )
        )
        for key, printed in (
            ("train_nmse", "0.0054"),
            ("train_r", "0.9973"),
            ("test_nmse", "0.0956"),
            ("test_r", "0.9664"),
        ):
            rows.append(
                claim_row(
                    f"surrogate {key.replace('_', ' ')}",
                    where="Sect. 5.3",
                    source_value=printed,
                    ours=f"{sur[key]:.4g}",
                    tolerance="printed digits",
                    verdict=NOT_TESTABLE,
                    reading=R,
                    why="another arm's data set (and the text's normalisation is not given)",
                )
            )
        b = sur["kvc_opt_simulator"]
        tol = margin("about").value
        near = [abs(d["kvc_opt_network"] - b) <= tol * b for d in sur["seeds"]]
        ok = b > 0 and sum(near) > len(near) / 2
        rows.append(
            claim_row(
                "the network's K_vc optimum is close to the simulator's (Fig. 16: the two curves)",
                where="Sect. 5.3, Fig. 16",
                source_value="the network's curve follows the simulation's",
                ours="network "
                + ", ".join(f"{d['kvc_opt_network']:.3g}" for d in sur["seeds"])
                + f" (seeds {NET_SEEDS[0]}-{NET_SEEDS[-1]}) vs simulator {b:.3g}; within 20 % in {sum(near)} of {len(near)}",
                tolerance=margin_text("about") + "; more than half of the network seeds",
                verdict=REPRODUCED if ok else NOT_REPRODUCED,
                reading=R,
                why="" if ok else f"only {sum(near)} of {len(near)} seeds within 20 %",
            )
        )
        regret = [d["regret"] for d in sur["seeds"]]
        ok = sum(r <= margin("slight").value for r in regret) > len(regret) / 2
        rows.append(
            claim_row(
                "the network's K_vc costs at most slightly more than the simulator's optimum (the simulated "
                "criterion at the network's K_vc against its minimum)",
                where="",
                source_value="",
                ours=", ".join(f"{100 * r:.2g} %" for r in regret),
                tolerance=margin_text("slight") + "; more than half of the network seeds",
                verdict=REPRODUCED if ok else NOT_REPRODUCED,
                reading=R,
                origin="looplab",
            )
        )
        ratio = sur["sim_sweep_s"] / sur["net_sweep_s"]
        rows.append(
            claim_row(
                "the network is approximately 290 times faster than the simulation (1738 s vs 6 s)",
                where="Sect. 5.3, Fig. 16; Conclusions",
                source_value="290",
                ours=f"{ratio:.3g} x ({sur['sim_sweep_s']:.3g} s vs {sur['net_sweep_s'] * 1e3:.3g} ms for {SWEEP_POINTS} points)",
                tolerance=margin_text("about"),
                verdict=NOT_TESTABLE,
                reading=R,
                why="a timing of the chapter's MATLAB/Simulink on its computer; ours is another implementation",
            )
        )
        ok = ratio > margin("much").value
        rows.append(
            claim_row(
                "the network evaluates the K_vc sweep much faster than the simulator",
                where="Sect. 5.3",
                source_value="faster (290 x)",
                ours=f"{ratio:.3g} x",
                tolerance=margin_text("much"),
                verdict=REPRODUCED if ok else NOT_REPRODUCED,
                reading=R,
                origin="looplab",
                why="" if ok else "not twice as fast",
            )
        )
        if sur["sklearn"].get("available"):
            sk = sur["sklearn"]
            ok = sk["test_r"] > 0.95
            rows.append(
                claim_row(
                    "an independent surrogate (scikit-learn MLPRegressor (5, 7), tanh, L-BFGS) also has held-out r > 0.95",
                    where="",
                    source_value="",
                    ours=f"r = {sk['test_r']:.4f} (SCG's: {sur['test_r']:.4f})",
                    tolerance="r > 0.95",
                    verdict=REPRODUCED if ok else NOT_REPRODUCED,
                    reading=R,
                    origin="looplab",
                )
            )
    return rows


def _convergence_rows(beam, R) -> list:
    rows = []
    conv = beam["convergence"]
    if "criterion_rel_change_4_to_8" in conv:
        ch = conv["criterion_rel_change_4_to_8"]
        ok = ch < 0.01
        rows.append(
            claim_row(
                "the criterion has converged in the number of modes (4 against 8)",
                where="",
                source_value="",
                ours=f"{ch * 100:.3g} % change",
                tolerance="below 1 %",
                verdict=REPRODUCED if ok else NOT_REPRODUCED,
                reading=R,
                origin="looplab",
            )
        )
    return rows


def reproduce(out: Path, quick: bool = False, backend: str = "numba"):
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    beam = beam_checks(quick, backend)
    sw = sur = None
    if quick:
        kvcs = {"zero": 0.0, "optimum": QUICK["kvc_mid"], "maximum": KVC_MAX}
        table1: list = []
    else:
        sw = sweep(backend)
        sur = surrogate(backend, sw)
        kvcs = {
            "zero": 0.0,
            "optimum": sur["kvc_opt_network"],
            "maximum": KVC_MAX,
            "text-17600": TEXT_KVC["optimum_final"],
            "text-80000": TEXT_KVC["maximum"],
        }
        table1 = _table1(backend, quick)
    resp = responses(kvcs, quick, backend)
    rows = claims(beam, resp, sw, sur, table1, quick)
    others = {}
    if not quick:
        for name, ctrl in READINGS.items():
            f = kvc_scale(name)
            osw = sweep(backend, ctrl, f)
            kopt = float(osw["kvc"][int(np.argmin(osw["criterion"]))])
            ores = responses({"zero": 0.0, "optimum": kopt, "maximum": KVC_MAX * f}, quick, backend, ctrl)
            rows += reading_rows(ores, osw, name)
            others[name] = {
                "controller": ctrl,
                "kvc_scale": f,
                "sweep": {"kvc": osw["kvc"], "criterion": osw["criterion"]},
                "responses": {k: {m: v for m, v in r.items() if m != "trace"} for k, r in ores.items()},
            }
    sc = score(rows, DEFAULT_READING)
    payload = {
        "study": "ch08",
        "default_reading": DEFAULT_READING,
        "beam": beam,
        "table1": table1,
        "sweep": None if sw is None else {"kvc": sw["kvc"], "criterion": sw["criterion"], "wall_s": sw["wall_s"]},
        "responses": {k: {m: v for m, v in r.items() if m != "trace"} for k, r in resp.items()},
        "surrogate": None if sur is None else {k: v for k, v in sur.items() if k != "net_curve"},
        "readings": others,
        "speed_ratio": None if sur is None else sur["sim_sweep_s"] / sur["net_sweep_s"],
        "claims": rows,
        "claims_score": sc,
        "quick": quick,
        "backend": backend,
    }
    from .report import write_report

    paths = write_report(payload, resp, sw, sur, out)
    payload["wall_s"] = time.perf_counter() - t0
    payload["report_md"] = str(paths["report_md"])
    (out / "ch08.json").write_text(json.dumps(to_jsonable(payload), indent=1))
    b = beam["beta_L_clamped_free"]
    lines = [
        f"report: {paths['report_md']}",
        f"beam: beta_L clamped-free {b[0]:.4f}, {b[1]:.4f}, {b[2]:.4f}; first hub-free mode "
        f"{beam['convergence']['first_frequency_hz'][-1]:.4g} Hz",
        "responses: "
        + ", ".join(
            f"{k} K_vc={r['kvc']:.4g}: C={r['criterion']:.4g}, overshoot {r['overshoot_pct']:.3g} %"
            for k, r in resp.items()
        ),
    ]
    if sur is not None:
        lines.append(
            f"surrogate: train NMSE {sur['train_nmse']:.4g} r {sur['train_r']:.4f}, test NMSE {sur['test_nmse']:.4g} "
            f"r {sur['test_r']:.4f}; K_vc opt network {sur['kvc_opt_network']:.4g} vs simulator "
            f"{sur['kvc_opt_simulator']:.4g}; speed ratio {payload['speed_ratio']:.3g}"
        )
    lines.append(f"claims: {sc['text']}")
    return payload, "\n".join(lines)
