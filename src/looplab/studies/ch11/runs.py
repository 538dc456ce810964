"""The chapter-11 runs: the four references (assumed shapes; the text gives none), one run of
the pam-arm under one controller, its error band, and the gradient check of Eqs. 10-15."""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

#: amplitude of every reference, deg (assumed: the text prints no amplitude)
AMPLITUDE = 10.0
#: period of the triangular and trapezoidal references, s (assumed: that of the 0.05 Hz sine)
PERIOD = 20.0
#: the references: name -> (label, kind, frequency in Hz for the sines)
REFERENCES = {
    "triangular": ("triangular (Figs. 8a-c)", "tri", 0.0),
    "trapezoidal": ("trapezoidal (Figs. 9a-c)", "trap", 0.0),
    "sine-0.05Hz": ("sinusoidal 0.05 Hz (Figs. 10a-c)", "sine", 0.05),
    "sine-0.2Hz": ("sinusoidal 0.2 Hz (Figs. 11a-b)", "sine", 0.2),
}
#: the payloads, kg (text)
PAYLOADS = (0.5, 2.0)
#: the controllers compared: label -> DNN-PID settings (the conventional PID: learning off,
#: the text's "initial values ... the same as that of conventional PID controller")
CONTROLLERS: dict[str, dict[str, Any]] = {
    "PID": {"learning": False},
    "DNN-PID-SIG": {"activation": "sig"},
    "DNN-PID-HYP": {"activation": "hyp"},
}


def reference_signal(name: str, t: np.ndarray, amplitude: float = AMPLITUDE) -> np.ndarray:
    """The reference ``name`` at times ``t`` (s), deg: each starts at 0 and rises (so the arm
    at rest at 0 deg starts on it)."""
    _, kind, f = REFERENCES[name]
    t = np.asarray(t, dtype=float)
    if kind == "sine":
        return amplitude * np.sin(2.0 * np.pi * f * t)
    ph = (t / PERIOD) % 1.0
    if kind == "tri":
        return amplitude * np.interp(ph, [0.0, 0.25, 0.75, 1.0], [0.0, 1.0, -1.0, 0.0])
    # trapezoid: ramps of an eighth of the period, holds of a quarter
    return amplitude * np.interp(ph, [0.0, 0.125, 0.375, 0.625, 0.875, 1.0], [0.0, 1.0, 1.0, -1.0, -1.0, 0.0])


def run(
    reference: str,
    payload: float,
    settings: dict,
    duration: float,
    backend: str = "python",
    plant_changes: dict | None = None,
    band_from: float | None = None,
) -> dict:
    """One run of the DNN-PID with ``settings`` (over the plant's defaults) on the pam-arm at
    ``payload`` tracking ``reference``: the error band (max |e| from ``band_from``, default
    half the run: after the learning transient), the first five seconds' max |e|, the status."""
    from ... import registry as R
    from ...engine.mimo import simulate_system
    from ...engine.references import recorded

    pm = R.plant("pam-arm")
    cm = R.controller("dnn-pid", pm)
    pp = pm.params(payload=payload, **(plant_changes or {}))
    cp = replace(cm.Params(), **{**pm.controller_defaults("dnn-pid"), **settings})
    sc = replace(pm.scenario(), duration=duration)
    plant, ctrl, _, run_, sens, dist = pm.records(pp, cm, cp, sc)
    ts = sc.Ts
    tt = np.arange(int(round(duration / ts)) + 2) * ts
    ref = recorded(plant.outputs, reference_signal(reference, tt)[:, None], ts)
    r = simulate_system(plant, ctrl, ref, run_, sens, dist, backend=backend)
    t = np.asarray(r.time)
    y = np.asarray(r.signals["theta"])
    yr = np.asarray(r.signals["theta_ref"])
    e = yr - y
    t0 = duration / 2.0 if band_from is None else band_from
    late = t >= t0 - 1e-9
    early = t <= 5.0
    ok = r.metrics["status"] == "ok" and bool(late.any())
    return {
        "status": r.metrics["status"],
        "band_deg": float(np.max(np.abs(e[late]))) if ok else float("inf"),
        "band_from_s": t0,
        "mean_abs_error_deg": float(np.mean(np.abs(e[late]))) if ok else float("inf"),
        "initial_max_error_deg": float(np.max(np.abs(e[early]))) if early.any() else float("inf"),
        "u_range_V": [float(np.min(r.signals["u"])), float(np.max(r.signals["u"]))],
        "trace": {"t": t, "y": y, "r": yr, "u": np.asarray(r.signals["u"])},
    }


def gradient_check(points: int = 200, seed: int = 11) -> dict:
    """The largest relative difference between the kernel's analytic gradients (Eqs. 10-12,
    K_d's corrected) and five-point central differences of E = (e_p - D (u(w) - u(w0)))^2 / 2, over
    ``points`` random weights and inputs, both activations."""
    from ...controllers import dnn_pid as D

    def u(w, ep, ei, ed, kind):
        f, _ = D.activation(w[1] * ep + w[2] * ei + w[3] * ed + w[4], kind)
        return w[0] * f + w[5]

    def energy(w, w0, ep, ei, ed, d, kind):
        return 0.5 * (ep - d * (u(w, ep, ei, ed, kind) - u(w0, ep, ei, ed, kind))) ** 2

    def shifted(w0, i, h):
        w = list(w0)
        w[i] += h
        return w

    rng = np.random.default_rng(seed)
    worst = {}
    for kind, name in ((D.ACT_HYP, "hyp"), (D.ACT_SIG, "sig")):
        m = 0.0
        for _ in range(points):
            w0 = list(rng.uniform(-1, 1, 6) * np.array([1.0, 0.2, 0.2, 0.1, 0.5, 0.5]))
            ep, ei, ed, d = rng.uniform(-3, 3), rng.uniform(-2, 2), rng.uniform(-20, 20), rng.uniform(-2, 2)
            # (mypy maps the list *w0 onto every parameter, then counts the six after it as too many)
            g = D.dnn_pid_gradients(*w0, ep, ei, ed, d, kind, D.KD_CORRECTED)[:6]  # type: ignore[call-arg]
            for i in range(6):
                # the five-point central difference: truncation ~h^4, rounding ~1e-16 / h
                h = 1e-3 * max(1.0, abs(w0[i]))
                e = [energy(shifted(w0, i, c * h), w0, ep, ei, ed, d, kind) for c in (-2, -1, 1, 2)]
                fd = (e[0] - 8.0 * e[1] + 8.0 * e[2] - e[3]) / (12.0 * h)
                m = max(m, abs(g[i] - fd) / max(abs(fd), 1e-6))
        worst[name] = float(m)
    return {"max_rel_error": float(max(worst.values())), "per_activation": worst, "points": points, "seed": seed}
