"""Simulation results: named time series and metrics (python-control's TimeResponseData
is the convention: ``.time``, ``.outputs``, ``.inputs``, ``.states``, ``to_pandas()``, ``plot()``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import loop as L

METRIC_NAMES = {
    L.M_IAE: "iae",
    L.M_ISE: "ise",
    L.M_ITAE: "itae",
    L.M_MAXE: "max_abs_error",
    L.M_SATFRAC: "saturated_fraction",
    L.M_TV: "total_variation_u",
    L.M_IAE_ALL: "iae_control",
}


def metrics_dict(met: np.ndarray) -> dict:
    """Named metrics of a kernel metrics vector; error metrics are None if the run diverged."""
    diverged = met[L.M_STATUS] == L.STATUS_DIVERGED
    out: dict[str, object] = {}
    for idx, name in METRIC_NAMES.items():
        out[name] = None if diverged else float(met[idx])
    out["status"] = "diverged" if diverged else "ok"
    out["t_stop"] = float(met[L.M_TSTOP])
    return out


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

    @classmethod
    def from_kernel(cls, trace, met, plant, ctrl, loop, meta):
        nrec = int(met[L.M_NREC])
        tr = trace[:nrec]
        names = plant.state_names or tuple(f"x{i}" for i in range(len(plant.x0)))
        sig = {name: tr[:, i].copy() for i, name in enumerate(L.TRACE_NAMES) if name != "t"}
        for i, name in enumerate(names):
            sig[name] = tr[:, L.N_TR + i].copy()
        m = metrics_dict(met)
        info = {"plant": plant.name, "controller": ctrl.name, "Ts": ctrl.Ts, **ctrl.info, **meta}
        return cls(tr[:, L.TR_T].copy(), sig, m, info, tuple(names))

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
        import pandas as pd

        df = pd.DataFrame({"time": self.time, **self.signals})
        return df.set_index("time")

    def plot(self, ax=None, signals=("ref", "y", "u"), title=None):
        """Reference and output on one axis, the command below; returns the figure."""
        import matplotlib.pyplot as plt

        if ax is None:
            fig, axes = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
        else:
            axes = ax
            fig = axes[0].figure
        for name in signals:
            if name in ("u", "u_applied"):
                axes[1].plot(self.time, self.signals[name], lw=0.7, label=name)
            else:
                axes[0].plot(self.time, self.signals[name], lw=1.0, label=name)
        axes[0].legend(loc="best", fontsize=8)
        axes[1].legend(loc="best", fontsize=8)
        axes[1].set_xlabel("time [s]")
        if title:
            axes[0].set_title(title)
        return fig
