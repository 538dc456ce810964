"""Two stored runs side by side (the paper's Fig. 8: simulation against experiment).

Eq. 24 of each run is recomputed from its trace (rectangle rule over the window, the
engine's rule) next to the figure stored with it; their difference is reported, and
the RMS difference of the two angle traces on the first run's time grid.
"""

from __future__ import annotations

import numpy as np

from ..analysis import metrics as M
from .rig_log import iae_samples
from .runs import RunStore


def _angle(df):
    """The angle a run's error is taken on: the true angle where the run recorded it
    (simulation, simulated rig), else the measured one (hardware)."""
    y = df["y"].to_numpy(dtype=float) if "y" in df else None
    ym = df["y_meas"].to_numpy(dtype=float) if "y_meas" in df else None
    if y is not None and np.isfinite(y).any() and (ym is None or np.all(np.isfinite(y[np.isfinite(ym)]))):
        return y, "y"
    if ym is not None:
        return ym, "y_meas"
    raise ValueError("trace: needs a 'y' or 'y_meas' column")


def _one_output(df):
    """A general engine's trace (``<out>``, ``<out>_ref``, ``<out>_meas`` per output: any
    plant's) in the layout compared here (``y``, ``ref``, ``y_meas``): its output with a
    reference, where it has one only."""
    if "ref" in df:
        return df
    refs = [c for c in df.columns if c.endswith("_ref") and c[:-4] in df.columns]
    if len(refs) != 1 or "y" in df or "y_meas" in df:
        return df
    o = refs[0][:-4]
    return df.rename(columns={refs[0]: "ref", o: "y", f"{o}_meas": "y_meas"})


def run_summary(df, rec, window):
    df = _one_output(df)
    for col in ("time", "ref"):
        if col not in df:
            raise ValueError(f"run {rec['id']}: trace has no {col!r} column")
    t = df["time"].to_numpy(dtype=float)
    y, which = _angle(df)
    e = df["ref"].to_numpy(dtype=float) - y
    have = np.isfinite(e)
    t0, t1 = window
    win = (t >= t0 - 1e-9) & (t < t1 - 1e-9)
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    note = None
    if len(t) < 2 or t[-1] < t1 - 1.5 * dt or t[0] > t0 + 1e-9:
        # a run that stopped early (diverged, link lost) has no Eq. 24 over the window
        note = f"trace covers {t[0]:g}..{t[-1]:g} s, not the window {t0:g}..{t1:g} s"
        iae = None
    else:
        e0 = np.where(have, e, 0.0)
        even = np.all(np.abs(np.diff(t) - dt) <= 1e-9 * max(1.0, dt))
        # a board's log may skip deadlines (overruns): then each sample weighs its own dt
        iae = M.iae(t, e0, t0, t1) if even else iae_samples(t, e0, t0, t1)
    return {
        "id": rec["id"],
        "kind": rec["kind"],
        "controller": rec["controller"],
        "status": rec["status"],
        "iae_stored": rec["iae"],
        "iae_trace": iae,
        "angle": which,
        "note": note,
        "coverage": float(np.count_nonzero(have & win) / max(1, win.sum())),
        "t": t,
        "y": y,
        "df": df,
    }


def compare_runs(store: RunStore, a: str, b: str, window=(5.0, 85.0), plot=None) -> dict:
    """Compare runs ``a`` and ``b``; ``plot``: path of a PNG overlay to write."""
    t0, t1 = window
    if not t1 > t0:
        raise ValueError(f"--window={window!r}: need start < end")
    ra = run_summary(*store.load(a), window)
    rb = run_summary(*store.load(b), window)
    # B's angle on A's grid, over the window where both exist
    m = (ra["t"] >= t0 - 1e-9) & (ra["t"] < t1 - 1e-9) & (ra["t"] >= rb["t"][0]) & (ra["t"] <= rb["t"][-1])
    ok_b = np.isfinite(rb["y"])
    yb = np.interp(ra["t"][m], rb["t"][ok_b], rb["y"][ok_b]) if ok_b.any() else np.full(m.sum(), np.nan)
    d = ra["y"][m] - yb
    d = d[np.isfinite(d)]
    rms = float(np.sqrt(np.mean(d * d))) if len(d) else None
    out = {
        "window": [t0, t1],
        "a": {k: v for k, v in ra.items() if k not in ("t", "y", "df")},
        "b": {k: v for k, v in rb.items() if k not in ("t", "y", "df")},
        "iae_difference": (ra["iae_trace"] - rb["iae_trace"])
        if None not in (ra["iae_trace"], rb["iae_trace"])
        else None,
        "rms_angle_difference": rms,
    }
    if plot:
        out["plot"] = str(_plot(ra, rb, plot))
    return out


def _plot(ra, rb, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(10, 5.5))
    da = ra["df"]
    ax[0].plot(da["time"], da["ref"], "k--", lw=0.9, label="reference (A)")

    def name(tag, r):  # what the run is, not only its id
        return f"{tag}: {r['kind']}, {r['controller'] or 'controller ?'} ({r['id']})"

    # B dashed and drawn first under A, so that two equal traces stay both visible
    for tag, r, style, col in (("B", rb, "--", "C1"), ("A", ra, "-", "C0")):
        iae = r["iae_trace"]
        lab = name(tag, r) + (f", Eq. 24 {iae:.1f} deg s" if iae is not None else ", Eq. 24 not defined")
        ax[0].plot(
            r["t"], r["y"], style, color=col, lw=0.9 if tag == "A" else 1.3, label=lab, zorder=3 if tag == "A" else 2
        )
        if "u" in r["df"]:
            ax[1].plot(r["t"], r["df"]["u"], style, color=col, lw=0.7, label=name(tag, r))
    ax[0].set_ylabel(f"angle ({ra['angle']}) [deg]")
    ax[1].set_ylabel("u [s]")
    ax[1].set_xlabel("time [s]")
    for a in ax:
        a.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        a.grid(alpha=0.3)
    ax[0].set_title(f"A {ra['id']} against B {rb['id']}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
