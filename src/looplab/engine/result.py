"""Simulation results: named time series and metrics (python-control's TimeResponseData
is the convention: ``.time``, ``.outputs``, ``.inputs``, ``.states``, ``to_pandas()``, ``plot()``)."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

# the single-output loop's traces (then the plant states) and metrics vector, as
# :func:`looplab.engine.simulate.tuned_arrays` lays out the general engine's
(TR_T, TR_R, TR_RD, TR_RDD, TR_Y, TR_YM, TR_V, TR_U, TR_UA, TR_DIST) = range(10)
N_TR = 10
TRACE_NAMES = ("t", "ref", "ref_d", "ref_dd", "y", "y_meas", "v_est", "u", "u_applied", "disturbance")
(M_IAE, M_ISE, M_ITAE, M_MAXE, M_SATFRAC, M_TV, M_STATUS, M_TSTOP, M_NREC, M_IAE_ALL) = range(10)
N_MET = 10
STATUS_OK, STATUS_DIVERGED = 0.0, 1.0

METRIC_NAMES = {
    M_IAE: "iae",
    M_ISE: "ise",
    M_ITAE: "itae",
    M_MAXE: "max_abs_error",
    M_SATFRAC: "saturated_fraction",
    M_TV: "total_variation_u",
    M_IAE_ALL: "iae_control",
}


#: units of the single-output records' traces per plant (their plant record carries none);
#: "output", "rate", "accel", "command", "disturbance", then the states by name
_UNITS = {
    "birotor": {
        "output": "deg",
        "rate": "deg/s",
        "accel": "deg/s^2",
        "command": "s",
        "disturbance": "N m",
        "alpha": "deg",
        "alpha_dot": "deg/s",
        "a1": "s",
        "a2": "s",
    },
}
_KIND = {
    "ref": "output",
    "y": "output",
    "y_meas": "output",
    "ref_d": "rate",
    "v_est": "rate",
    "ref_dd": "accel",
    "u": "command",
    "u_applied": "command",
    "disturbance": "disturbance",
}
#: what each trace is, for legends and axis labels
TRACE_LABELS = {
    "ref": "reference",
    "ref_d": "reference rate",
    "ref_dd": "reference acceleration",
    "y": "output (true)",
    "y_meas": "output (measured)",
    "v_est": "rate estimate",
    "u": "command u",
    "u_applied": "command after the dead time",
    "disturbance": "disturbance",
}


def trace_units(plant_name: str, names) -> dict:
    """Unit of each trace of a single-output run (``""`` where unknown), ``time`` in s."""
    table = _UNITS.get(plant_name, {})
    out = {"time": "s"}
    for n in names:
        out[n] = table.get(_KIND.get(n, n), table.get(n, ""))
    return out


#: ``"alpha [deg]"`` -> name ``alpha``, unit ``deg`` (the axis-label style of the plots)
_UNIT_HEADER = re.compile(r"^\s*(?P<name>.*?\S)\s*\[(?P<unit>[^\[\]]*)\]\s*$")


def column_header(name: str, unit: str | None) -> str:
    """A CSV column header with its unit, as the plots label their axes: ``"alpha [deg]"``;
    the bare name where the unit is unknown (``""``) or none."""
    return f"{name} [{unit}]" if unit else name


def split_header(header: str) -> tuple[str, str | None]:
    """``"alpha [deg]"`` -> ``("alpha", "deg")``; a header without a unit -> ``(header, None)``."""
    m = _UNIT_HEADER.match(header)
    return (m["name"], m["unit"].strip()) if m else (header.strip(), None)


def write_trace_csv(result, path) -> None:
    """Write ``result.to_pandas()`` (a :class:`SimResult` or a ``SystemResult``) as CSV, each
    column header carrying its unit (``time [s]``, ``alpha [deg]``; :func:`column_header`).
    :func:`read_trace_csv` reads it back with the bare names and ``attrs["units"]``."""
    df = result.to_pandas()
    units = df.attrs.get("units", {})
    df = df.copy()
    df.index.name = column_header(df.index.name or "time", units.get(df.index.name or "time", ""))
    df.columns = [column_header(c, units.get(c, "")) for c in df.columns]
    df.to_csv(path)


def read_trace_csv(path):
    """A trace CSV (:func:`write_trace_csv`, or one with bare headers) as a DataFrame indexed
    by ``time``, the columns by their bare names; ``df.attrs["units"]`` maps each to the unit
    its header gave (``""`` where none)."""
    import pandas as pd

    df = pd.read_csv(path)
    parts = [split_header(str(c)) for c in df.columns]
    names = [n for n, _ in parts]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"{path}: column {dup[0]!r} appears twice (with different units)")
    df.columns = names
    if "time" not in names:
        raise ValueError(f"{path}: no column 'time'; header has {', '.join(map(str, df.columns))}")
    units = {n: (u or "") for n, u in parts}
    df = df.set_index("time")
    df.attrs["units"] = units
    return df


def metrics_dict(met: np.ndarray) -> dict:
    """Named metrics of a kernel metrics vector; error metrics are None if the run diverged."""
    diverged = met[M_STATUS] == STATUS_DIVERGED
    out: dict[str, object] = {}
    for idx, name in METRIC_NAMES.items():
        out[name] = None if diverged else float(met[idx])
    out["status"] = "diverged" if diverged else "ok"
    out["t_stop"] = float(met[M_TSTOP])
    return out


def siso_metrics(m: dict) -> dict:
    """A general-engine metrics dict (:attr:`looplab.engine.mimo.SystemResult.metrics`) of a loop
    with one output and one input in the layout of :func:`metrics_dict` (a command that is not
    finite counts as diverged there too)."""
    ok = m["status"] == "ok"
    (o,) = m["outputs"].values()
    (u,) = m["inputs"].values()
    return {
        "iae": o["iae"],
        "ise": o["ise"],
        "itae": o["itae"],
        "max_abs_error": o["max_abs_error"],
        "saturated_fraction": u["saturated_fraction"] if ok else None,
        "total_variation_u": u["total_variation"] if ok else None,
        "iae_control": o["iae_control"],
        "status": "ok" if ok else "diverged",
        "t_stop": m["t_stop"],
    }


@dataclass
class SimResult:
    """One closed-loop run.

    Attributes
    ----------
    time : ndarray
        Controller ticks recorded, s.
    signals : dict
        Named traces: ``ref, ref_d, ref_dd`` (the nominal trajectory), ``y`` (true
        output), ``y_meas``, ``v_est``, ``u`` (saturated command), ``u_applied`` (after
        the dead time), ``disturbance`` and the plant states by name.
    metrics : dict
        ``iae`` over the metric window (Eq. 24 for the paper's set-up), ``ise``,
        ``itae``, ``max_abs_error``, ``saturated_fraction``, ``total_variation_u``,
        ``status`` (``"ok"`` or ``"diverged"``) and ``t_stop``.
    """

    time: np.ndarray
    signals: dict
    metrics: dict
    meta: dict = field(default_factory=dict)
    state_names: tuple = ()
    units: dict = field(default_factory=dict)

    @classmethod
    def from_kernel(cls, trace, met, plant, ctrl, loop, meta):
        nrec = int(met[M_NREC])
        tr = trace[:nrec]
        names = plant.state_names or tuple(f"x{i}" for i in range(len(plant.x0)))
        sig = {name: tr[:, i].copy() for i, name in enumerate(TRACE_NAMES) if name != "t"}
        for i, name in enumerate(names):
            sig[name] = tr[:, N_TR + i].copy()
        m = metrics_dict(met)
        info = {"plant": plant.name, "controller": ctrl.name, "Ts": ctrl.Ts, **ctrl.info, **meta}
        return cls(tr[:, TR_T].copy(), sig, m, info, tuple(names), trace_units(plant.name, sig))

    @classmethod
    def from_system(cls, res, plant, state_names: tuple = (), meta: dict | None = None) -> SimResult:
        """The single-output view of the general-engine result ``res`` of ``plant`` (a
        :class:`~looplab.engine.system.SystemPlant` with one output, one input and one
        channel): its traces under this class's names, the states renamed ``state_names``
        in order (default: the plant's own names)."""
        (o,), (i,) = plant.outputs, plant.inputs
        sig = res.signals
        names = tuple(state_names) or tuple(plant.states)
        out = {
            "ref": sig[f"{o}_ref"],
            "ref_d": sig[f"{o}_ref_d"],
            "ref_dd": sig[f"{o}_ref_dd"],
            "y": sig[o],
            "y_meas": sig[f"{o}_meas"],
            "v_est": sig[f"{o}_meas_rate"],
            "u": sig[i],
            "u_applied": sig[plant.channel_names[0]],
            "disturbance": sig[plant.disturbances[0]] if plant.disturbances else np.zeros_like(res.time),
        }
        for new, old in zip(names, plant.states):
            out[new] = sig[old]
        info = {**res.meta, **(meta or {})}
        return cls(res.time, out, siso_metrics(res.metrics), info, names, trace_units(plant.name, out))

    # python-control style accessors
    @property
    def t(self):
        return self.time

    @property
    def outputs(self):
        return self.signals["y"]

    @property
    def inputs(self):
        return self.signals["u"]

    @property
    def states(self):
        return (
            np.vstack([self.signals[n] for n in self.state_names])
            if self.state_names
            else np.zeros((0, len(self.time)))
        )

    @property
    def error(self):
        return self.signals["ref"] - self.signals["y"]

    @property
    def status(self) -> str:
        return self.metrics["status"]

    def __getitem__(self, name):
        return self.time if name == "t" else self.signals[name]

    def to_pandas(self):
        """A DataFrame indexed by time; ``df.attrs["units"]`` maps each column to its unit."""
        import pandas as pd

        df = pd.DataFrame({"time": self.time, **self.signals})
        df = df.set_index("time")
        df.attrs["units"] = {k: self.units.get(k, "") for k in ["time", *self.signals]}
        return df

    def step_metrics(self, band: float = 0.02) -> dict:
        """Rise and settling time, overshoot, undershoot and steady-state error of every
        step of the reference after control starts (:mod:`looplab.analysis.step_metrics`),
        on the true output; ``summary`` the worst over the steps. Times in s."""
        from ..analysis.step_metrics import response_steps, step_summary

        t0 = float((self.meta.get("scenario") or {}).get("t_control", 0.0) or 0.0)
        k = int(np.searchsorted(self.time, t0 - 1e-9))
        steps = response_steps(self.time[k:], self.signals["y"][k:], self.signals["ref"][k:], band=band)
        return {"y": {"unit": self.units.get("y", ""), "steps": steps, "summary": step_summary(steps)}}

    def _label(self, name: str) -> str:
        u = self.units.get(name, "")
        return TRACE_LABELS.get(name, name) + (f" [{u}]" if u else "")

    def plot(self, ax=None, signals=("ref", "y", "u"), title=None):
        """Reference and output on one axis, the command below, labelled with their units;
        the title names plant, controller and its parameters. Returns the figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
        else:
            axes = ax
            fig = axes[0].figure
        styles = {"ref": dict(ls="--", lw=1.2, color="k"), "y_meas": dict(lw=0.5, alpha=0.6)}
        for name in signals:
            a = axes[1] if name in ("u", "u_applied") else axes[0]
            a.plot(self.time, self.signals[name], **{"lw": 0.9, **styles.get(name, {})}, label=self._label(name))
        out_u = self.units.get("y", "")
        cmd_u = self.units.get("u", "")
        axes[0].set_ylabel("output" + (f" [{out_u}]" if out_u else ""))
        axes[1].set_ylabel("command" + (f" [{cmd_u}]" if cmd_u else ""))
        axes[1].set_xlabel("time [s]")
        for a in axes:
            a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
            a.grid(alpha=0.3)
        m = self.meta
        params = {k: m[k] for k in ("lambda", "kp", "ki", "kd", "td") if k in m}
        default = (
            f"{m.get('plant', 'plant')} under {m.get('controller', 'controller')}"
            + ("".join(f", {k} = {v:g}" for k, v in params.items() if isinstance(v, (int, float))))
            + (f", Ts = {m['Ts'] * 1000:g} ms" if "Ts" in m else "")
            + (f", seed {m['seed']}" if m.get("seed") is not None else ", no noise")
        )
        axes[0].set_title(title or default, fontsize=10)
        fig.tight_layout()
        return fig
