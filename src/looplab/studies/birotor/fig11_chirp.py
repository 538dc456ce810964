"""Fig. 11 of the paper: CTC (Lambda = 2.75) tracking a chirp, quality by frequency band.

The paper's chirp is an *experiment* (Fig. 11); we run it in simulation. It states a
linear sweep 0.001 -> 0.57 Hz of +-30 deg, but describes bands up to 0.8 Hz, so both
sweeps are run: to the stated 0.57 Hz and to 0.8 Hz. The duration is not stated; both
sweeps use the same rate, ``(0.57 - 0.001) Hz / 120 s`` (so a band lasts equally long
in both), which makes the 0.8 Hz sweep 168.5 s long.

Each 0.025 Hz bin of the instantaneous reference frequency gets a class, with the
criteria stated as module constants (relative to the amplitude A = 30 deg):

* ``almost perfect``: RMS error <= 5 % of A (1.5 deg);
* ``acceptable``: RMS error <= 15 % of A (4.5 deg);
* ``low-grade``: worse, but still bounded;
* ``stability loss``: |e| reaches A in the bin, or the run diverged before or in it.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd

from ...analysis.metrics import band_errors
from ...plants.birotor.setup import BirotorScenario, simulate
from ...signals.reference import Chirp

CHIRP_LAMBDA = 2.75
STATED_F1 = 0.57
EXTENDED_F1 = 0.8
BASE_DURATION = 120.0  # s for 0.001 -> 0.57 Hz; not stated in the paper
BIN_HZ = 0.025
PERFECT_RMS = 0.05  # x amplitude
ACCEPTABLE_RMS = 0.15  # x amplitude
LOSS_MAX = 1.0  # x amplitude
CLASSES = ("almost perfect", "acceptable", "low-grade", "stability loss")
#: the paper's bands (Hz) and the class it states for each
PAPER_BANDS = (
    ((0.001, 0.3), "almost perfect"),
    ((0.3, 0.45), "acceptable"),
    ((0.45, 0.65), "low-grade"),
    ((0.75, 0.8), "stability loss"),
)


def sweep_chirp(f1: float, f0: float = 0.001, amplitude: float = 30.0) -> Chirp:
    """A chirp to ``f1`` at the rate of the stated 0.57 Hz / 120 s sweep."""
    rate = (STATED_F1 - f0) / BASE_DURATION
    return Chirp(f0=f0, f1=f1, duration=(f1 - f0) / rate, amplitude=amplitude)


def classify(rms, max_abs, amplitude: float, lost: bool) -> str:
    """The class of one band from its RMS and peak error (deg)."""
    if lost or (max_abs is not None and max_abs >= LOSS_MAX * amplitude):
        return "stability loss"
    if rms is None:
        return "stability loss"
    if rms <= PERFECT_RMS * amplitude:
        return "almost perfect"
    if rms <= ACCEPTABLE_RMS * amplitude:
        return "acceptable"
    return "low-grade"


def _bands_of(res, chirp: Chirp, t_control: float, bands) -> list[dict]:
    t = res.time
    m = t >= t_control - 1e-9
    freq = chirp.frequency(t[m] - t_control)
    out = band_errors(t[m], (res["alpha_ref"] - res["alpha"])[m], freq, bands)
    f_stop = None
    if res.status != "ok":
        f_stop = float(chirp.frequency(res.metrics["t_stop"] - t_control))
    for b in out:
        _lo, hi = b["band_hz"]
        lost = f_stop is not None and f_stop < hi
        b["class"] = classify(b["rms_error"], b["max_abs_error"], chirp.amplitude, lost)
    return out


def run(
    base: BirotorScenario,
    seed: int = 1,
    lam: float = CHIRP_LAMBDA,
    f1s=(STATED_F1, EXTENDED_F1),
    backend: str = "numba",
) -> dict:
    """Both sweeps: traces, 0.025 Hz bins with their class, and the paper's bands.

    Returns
    -------
    dict
        ``sweeps``: per end frequency ``f1``, ``run`` (SystemResult, not JSON), ``status``,
        ``t_stop``, ``f_stop`` (instantaneous frequency where a diverged run stopped),
        ``bins`` and ``paper_bands`` (``band_errors`` rows plus ``class``), ``loss_onset_hz``
        (lowest bin classed as stability loss; None if none) and the chirp record.
    """
    out = []
    for f1 in f1s:
        ch = sweep_chirp(f1)
        s = base.replace(controller="ctc", lam=lam, reference="chirp", chirp=ch)
        r = simulate(s, seed=seed, backend=backend)
        edges = np.arange(0.0, f1 + 1e-9, BIN_HZ)
        if edges[-1] < f1 - 1e-9:
            edges = np.append(edges, f1)
        bins = [
            (float(a), float(b) + (1e-9 if i == len(edges) - 2 else 0.0))
            for i, (a, b) in enumerate(itertools.pairwise(edges))
        ]
        binrows = _bands_of(r, ch, s.t_control, bins)
        paper = [((lo, min(hi, f1 + 1e-9)), cls) for (lo, hi), cls in PAPER_BANDS if lo < f1]
        prow = _bands_of(r, ch, s.t_control, [b for b, _ in paper])
        for row, (_, stated) in zip(prow, paper):
            row["stated"] = stated
        onset = next((b["band_hz"][0] for b in binrows if b["class"] == "stability loss"), None)
        f_stop = float(ch.frequency(r.metrics["t_stop"] - s.t_control)) if r.status != "ok" else None
        out.append(
            {
                "f1": f1,
                "chirp": {"f0": ch.f0, "f1": ch.f1, "duration_s": ch.duration, "amplitude_deg": ch.amplitude},
                "run": r,
                "status": r.status,
                "t_stop": r.metrics["t_stop"],
                "f_stop": f_stop,
                "bins": binrows,
                "paper_bands": prow,
                "loss_onset_hz": onset,
            }
        )
    return {
        "lambda": lam,
        "seed": seed,
        "sweeps": out,
        "criteria": {
            "bin_hz": BIN_HZ,
            "almost_perfect_rms_le": f"{PERFECT_RMS:.0%} of A",
            "acceptable_rms_le": f"{ACCEPTABLE_RMS:.0%} of A",
            "stability_loss": "|e| >= A in the bin or the run diverged",
        },
    }


def table(result: dict) -> pd.DataFrame:
    """Per sweep and 0.025 Hz bin: RMS and peak error and the class."""
    rows = []
    for sw in result["sweeps"]:
        for b in sw["bins"]:
            rows.append(
                {
                    "sweep_f1_hz": sw["f1"],
                    "f_lo_hz": b["band_hz"][0],
                    "f_hi_hz": round(b["band_hz"][1], 6),
                    "rms_error_deg": b["rms_error"],
                    "max_abs_error_deg": b["max_abs_error"],
                    "class": b["class"],
                    "samples": b["n"],
                }
            )
    return pd.DataFrame(rows)


def traces(result: dict) -> pd.DataFrame:
    """The traces of both sweeps (long format)."""
    frames = []
    for sw in result["sweeps"]:
        r = sw["run"]
        t0 = 5.0
        frames.append(
            pd.DataFrame(
                {
                    "sweep_f1_hz": sw["f1"],
                    "time_s": r.time,
                    "ref_deg": r["alpha_ref"],
                    "alpha_deg": r["alpha"],
                    "u_s": r["u"],
                    "freq_hz": np.where(r.time >= t0, _freq(sw, r.time - t0), 0.0),
                }
            )
        )
    return pd.concat(frames, ignore_index=True)


def _freq(sw, t):
    c = sw["chirp"]
    return np.where(t > c["duration_s"], c["f1"], c["f0"] + (c["f1"] - c["f0"]) * np.clip(t, 0, None) / c["duration_s"])


def plot(result: dict):
    """Top: each sweep against the instantaneous frequency; bottom: RMS error per bin."""
    from matplotlib.figure import Figure

    sw = result["sweeps"]
    fig = Figure(figsize=(11, 3.0 * (len(sw) + 1)), layout="constrained")
    axes = fig.subplots(len(sw) + 1, 1, squeeze=False)[:, 0]
    colors = {"almost perfect": "#d9f0d3", "acceptable": "#fff7bc", "low-grade": "#fdd0a2", "stability loss": "#fcbba1"}
    for ax, s in zip(axes, sw):
        r = s["run"]
        m = r.time >= 5.0
        f = _freq(s, r.time[m] - 5.0)
        ax.plot(f, r["alpha_ref"][m], "k-", lw=0.5, label=r"$\alpha^N$ (chirp)")
        ax.plot(f, r["alpha"][m], "C0", lw=0.5, label=r"$\alpha$ (true)")
        for b in s["bins"]:
            ax.axvspan(b["band_hz"][0], b["band_hz"][1], color=colors[b["class"]], lw=0, zorder=0)
        status = "" if s["status"] == "ok" else f"; diverged at {s['t_stop']:.1f} s ({s['f_stop']:.3f} Hz)"
        ax.set_title(
            f"sweep 0.001 -> {s['f1']:g} Hz in {s['chirp']['duration_s']:.1f} s, "
            rf"$\Lambda$ = {result['lambda']:g} 1/s, seed {result['seed']}{status}",
            fontsize=9,
            loc="left",
        )
        ax.set_ylabel(r"$\alpha$ [deg]")
        ax.set_xlabel("instantaneous reference frequency [Hz] (background: class of each 0.025 Hz bin)")
        ax.set_ylim(-60, 60)
        ax.legend(loc="lower left", fontsize=7)
    ax = axes[-1]
    for i, s in enumerate(sw):
        x = [0.5 * (b["band_hz"][0] + b["band_hz"][1]) for b in s["bins"]]
        y = [b["rms_error"] if b["rms_error"] is not None else np.nan for b in s["bins"]]
        ax.plot(x, y, "o-", ms=3, color=f"C{i}", label=f"sweep to {s['f1']:g} Hz")
    amp = sw[0]["chirp"]["amplitude_deg"]
    ax.axhline(PERFECT_RMS * amp, color="g", ls="--", lw=0.8, label=f"almost perfect <= {PERFECT_RMS * amp:g} deg")
    ax.axhline(
        ACCEPTABLE_RMS * amp, color="orange", ls="--", lw=0.8, label=f"acceptable <= {ACCEPTABLE_RMS * amp:g} deg"
    )
    for (lo, _hi), _cls in PAPER_BANDS:
        ax.axvline(lo, color="0.5", ls=":", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("frequency [Hz] (dotted: the paper's band edges 0.3, 0.45, 0.75 Hz)")
    ax.set_ylabel("RMS tracking error [deg]")
    ax.legend(fontsize=7, loc="upper left")
    fig.suptitle("Fig. 11: chirp tracking by frequency band (simulation of the paper's experiment)")
    return fig


def free_oscillation(base: BirotorScenario, duration: float = 60.0, backend: str = "numba") -> dict:
    """The uncontrolled arm (u = 0 throughout, no noise) released at ``base.alpha0``:
    its oscillation frequency from upward zero crossings about the mean, and the
    linearised value of :meth:`BirotorParams.natural_frequency`."""
    # control starts one period before the end, so no command reaches the plant (dead
    # time) within the analysed [0, duration)
    s = base.replace(
        controller="ctc",
        reference="paper",
        duration=duration + base.Ts,
        t_control=duration,
        sigma=0.0,
        metric_window=(0.0, duration),
    )
    r = simulate(s, seed=None, backend=backend)
    if r.status != "ok":
        return {"measured_hz": None, "linearised_hz": base.plant.natural_frequency(), "status": r.status}
    keep = r.time < duration - 1e-9
    t, y = r.time[keep], r["alpha"][keep]
    y = y - np.mean(y)
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    if len(up) < 2:
        f = None
    else:
        # crossing instants by linear interpolation between the samples around them
        tc = t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])
        f = float((len(tc) - 1) / (tc[-1] - tc[0]))
    return {
        "measured_hz": f,
        "linearised_hz": base.plant.natural_frequency(),
        "status": r.status,
        "amplitude_deg": float(np.ptp(y) / 2),
        "rest_angle_deg": base.plant.rest_angle(),
    }
