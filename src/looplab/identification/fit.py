"""Identify any plant from a rig log: its named parameters fitted to the recorded outputs.

A log is a CSV file with a ``time`` column and one column per plant input and output,
named as the plant names them (the DC motor of docs/rig.md: ``time, V, omega``).
:func:`playback` drives the plant open loop by the recorded inputs through the general
engine's own loop (dead times, integration, saturation, sensors: nothing of the model is
retyped); :func:`fit_parameters` chooses the named plant parameters that make the
simulated outputs meet the logged ones in the least-squares sense
(``scipy.optimize.least_squares`` in log-parameters: positive parameters, scale-free
steps). Before the first period every input is the engine's 0, so a log should start at
rest with the input at 0 (or give ``x0``).
"""

from __future__ import annotations

import csv
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.kernel import kernel
from ..engine.system import Run, Sensors, SystemController, SystemPlant


@kernel
def playback_frame(s, p, frame, u):
    """Open loop: the inputs of the period ``s[0]`` from the table ``p = [nu, n, rows]``
    (the last row holds after the table)."""
    nu = int(p[0])
    n = int(p[1])
    k = int(s[0])
    if k > n - 1:
        k = n - 1
    for j in range(nu):
        u[j] = p[2 + k * nu + j]
    s[0] = s[0] + 1.0


@dataclass(frozen=True)
class Log:
    """A rig log: ``time`` (n,), ``inputs`` (n, nu) and ``outputs`` (n, ny) by name."""

    time: np.ndarray
    inputs: np.ndarray
    outputs: np.ndarray
    input_names: tuple
    output_names: tuple
    path: str = ""

    @property
    def period(self) -> float:
        dt = np.diff(self.time)
        ts = float(np.median(dt))
        if not (ts > 0 and np.all(np.abs(dt - ts) <= 1e-6 * max(ts, 1.0))):
            raise ValueError(f"{self.path or 'log'}: time is not evenly sampled (median step {ts!r})")
        return ts


def read_log(path, plant: SystemPlant) -> Log:
    """The log at ``path`` with the columns ``time`` and the plant's inputs and outputs."""
    with open(path, newline="") as fh:
        rows = [r for r in csv.reader(line for line in fh if not line.startswith("#")) if r]
    if not rows:
        raise ValueError(f"{path}: empty log")
    head = [h.strip() for h in rows[0]]
    need = ("time", *plant.inputs, *plant.outputs)
    missing = [n for n in need if n not in head]
    if missing:
        raise ValueError(f"{path}: no column {missing[0]!r} (need {', '.join(need)}; found {', '.join(head)})")
    try:
        data = np.array([[float(r[head.index(n)]) for n in need] for r in rows[1:]])
    except (ValueError, IndexError):
        raise ValueError(f"{path}: a row with a missing or non-numeric field") from None
    if len(data) < 3 or not np.isfinite(data).all():
        raise ValueError(f"{path}: need at least 3 rows of finite numbers")
    nu = len(plant.inputs)
    return Log(data[:, 0], data[:, 1 : 1 + nu], data[:, 1 + nu :], plant.inputs, plant.outputs, str(path))


def write_log(path, log: Log) -> Path:
    """Write ``log`` as CSV (repr: every double round-trips)."""
    out = Path(path)
    with open(out, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", *log.input_names, *log.output_names])
        for t, u, y in zip(log.time, log.inputs, log.outputs):
            w.writerow([repr(float(t)), *(repr(float(v)) for v in u), *(repr(float(v)) for v in y)])
    return out


def playback(
    plant: SystemPlant,
    Ts: float,
    u,
    substeps: int = 10,
    integrator: str = "rk4",
    sensors: Sensors = Sensors(),
    seed=0,
    backend: str = "python",
):
    """The general engine's open-loop run of ``plant`` under the inputs ``u`` (one row per
    period ``Ts``, one column per input): a :class:`~looplab.engine.mimo.SystemResult` of
    ``len(u)`` periods (measured outputs ``<name>_meas`` carry the ``sensors``' noise)."""
    from ..engine.mimo import simulate_system
    from ..engine.references import steps

    u = np.asarray(u, dtype=float).reshape(len(u), -1)
    if u.shape[1] != len(plant.inputs):
        raise ValueError(f"u: {u.shape[1]} columns for {len(plant.inputs)} inputs ({', '.join(plant.inputs)})")
    if not (math.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts={Ts!r}: the period must be > 0")
    n = len(u)
    ctrl = SystemController(
        playback_frame, np.concatenate([[u.shape[1], n], u.ravel()]), np.zeros(1), Ts, name="playback"
    )
    # n periods: the engine counts floor(duration / Ts + 1e-9)
    run = Run(duration=n * Ts, substeps=substeps, integrator=integrator, t_control=0.0)
    return simulate_system(plant, ctrl, steps(plant.outputs, {}), run, sensors, seed=seed, backend=backend)


def synthetic_log(plant: SystemPlant, Ts: float, u, sensors: Sensors = Sensors(), seed=0, **kw) -> Log:
    """A log of ``plant`` driven by ``u``: the measured outputs (with the ``sensors``' noise)."""
    res = playback(plant, Ts, u, sensors=sensors, seed=seed, **kw)
    n = len(res.time)
    y = np.column_stack([res[f"{o}_meas"] for o in plant.outputs])
    u = np.asarray(u, dtype=float).reshape(len(u), -1)[:n]
    return Log(np.asarray(res.time, float), u, y, plant.inputs, plant.outputs)


@dataclass(frozen=True)
class Fit:
    """The fitted parameters (``params``: the plant's parameter record), their values by
    name, the RMS residual per output and the optimiser's report."""

    params: object
    values: dict
    rmse: dict
    nfev: int
    message: str

    def summary(self) -> dict:
        return {"values": dict(self.values), "rmse": dict(self.rmse), "nfev": self.nfev, "optimizer": self.message}


def fit_parameters(
    model,
    log: Log,
    names,
    start=None,
    substeps: int | None = None,
    integrator: str | None = None,
    backend: str = "python",
) -> Fit:
    """Fit the named parameters ``names`` of the plant ``model`` (a registered name or a
    :class:`~looplab.registry.PlantModel`) to ``log``, from ``start`` (the parameter record;
    default the plant's nominal one). Each parameter must be > 0 at the start (the search
    runs in log-parameters)."""
    from scipy.optimize import least_squares

    from .. import registry as R

    pm = R.as_model(model)
    p0 = start if start is not None else pm.Params()
    names = tuple(names)
    if not names:
        raise ValueError("fit: name at least one plant parameter")
    known = {f.name for f in dataclasses.fields(p0)}
    for n in names:
        if n not in known:
            raise ValueError(f"fit: {n!r} is not a parameter of {pm.name} (allowed: {', '.join(sorted(known))})")
        v = getattr(p0, n)
        if not (isinstance(v, (int, float)) and v > 0):
            raise ValueError(f"fit: {n}={v!r} at the start: a fitted parameter must be a number > 0")
    s = pm.scenario()
    sub = substeps if substeps is not None else s.substeps
    integ = integrator or s.integrator
    Ts = log.period
    plant0 = pm.system(p0)
    if tuple(log.input_names) != plant0.inputs or tuple(log.output_names) != plant0.outputs:
        raise ValueError(f"log: columns {log.input_names + log.output_names} are not {pm.name}'s inputs and outputs")
    scale = np.maximum(np.std(log.outputs, axis=0), 1e-12)
    z0 = np.log([float(getattr(p0, n)) for n in names])

    def params_at(z):
        return dataclasses.replace(p0, **{n: float(v) for n, v in zip(names, np.exp(z))})

    def simulated(z):
        res = playback(pm.system(params_at(z)), Ts, log.inputs, substeps=sub, integrator=integ, backend=backend)
        y = np.column_stack([res[o] for o in plant0.outputs])
        if len(y) < len(log.time):  # diverged: pad so residuals stay defined
            y = np.vstack([y, np.full((len(log.time) - len(y), y.shape[1]), 1e6)])
        return y

    def residuals(z):
        return ((simulated(z) - log.outputs) / scale).ravel()

    sol = least_squares(residuals, z0, method="lm", xtol=1e-12, ftol=1e-12)
    p = params_at(sol.x)
    err = simulated(sol.x) - log.outputs
    rmse = {o: float(np.sqrt(np.mean(err[:, i] ** 2))) for i, o in enumerate(plant0.outputs)}
    return Fit(p, {n: float(getattr(p, n)) for n in names}, rmse, int(sol.nfev), str(sol.message))
