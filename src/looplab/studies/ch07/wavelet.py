"""Chapter 7, Sect. 4.2 and Figs. 4-5: the filters' impulse response ``psi(t)`` against the
Daubechies wavelet db10 (from PyWavelets).

The text: "The impulse response psi(t) of psi^(s) with alpha = 0.5 is shown in Fig. 4, and the
graph of -phi_db10(-t) is shown in Fig. 5 for the Daubechies wavelet db10 ... alpha = 0.5 is the
value with which psi(t) can be close to -phi_db10(-t)." Its ``phi_db10`` is the *mother wavelet*
(Fig. 5's caption; PyWavelets' ``psi``, support [0, 19]). Fig. 5 draws ``-phi_db10(-tau)`` on
tau in [0, 20]: the reversed wavelet moved onto [0, 19], ``-psi_db10(19 - tau)`` here.

How close two shapes are does not depend on where or at what scale they are drawn (a wavelet is a
family of dilations and shifts), so the comparison is the normalised correlation after the best
dilation ``a``, shift ``b`` and amplitude: ``rho = max_{a, b} <psi, g_ab>/(||psi|| ||g_ab||)``
with ``g_ab(t) = w((t - b)/a)``; its relative L2 distance is ``sqrt(1 - rho^2)`` (the best
amplitude's residual). The sign of ``rho`` is not kept: a shift by half an oscillation flips it.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

#: Daubechies' db10 scaling filter (Daubechies 1992, Ten Lectures on Wavelets, Table 6.1, N = 10:
#: the first six of the 20 coefficients, normalised to sum sqrt(2)), typed from the table; the
#: tests hold PyWavelets' filter against them
DB10_FIRST = (0.026670057901, 0.188176800078, 0.527201188932, 0.688459039454, 0.281172343661, -0.249846424327)
SUPPORT = 19.0  # db10's wavelet lives on [0, 2N - 1] = [0, 19]
#: the comparison's grids: time step and window of psi(t) (s at w_i = 1 rad/s), dilations
DT = 0.02
T_END = 100.0
DILATIONS = tuple(np.geomspace(1.0, 8.0, 60))
ALPHAS = tuple(round(0.3 + 0.05 * k, 2) for k in range(15))  # 0.3 .. 1.0
TEXT_ALPHA = 0.5


@lru_cache(maxsize=2)
def db10(level: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """``(x, psi)``: PyWavelets' db10 mother wavelet on [0, 19] (cascade algorithm at ``level``)."""
    import pywt

    _phi, psi, x = pywt.Wavelet("db10").wavefun(level=level)
    return np.asarray(x, dtype=float), np.asarray(psi, dtype=float)


def fig5_curve(level: int = 10) -> tuple[np.ndarray, np.ndarray]:
    """Fig. 5: ``(tau, -psi_db10(19 - tau))``, the reversed wavelet on [0, 19]."""
    x, psi = db10(level)
    return x, -psi[::-1]


def psi_impulse(alpha: float, t: np.ndarray) -> np.ndarray:
    """The impulse response of ``psi^(s) = (s/((s + alpha)^2 + 1))^4`` (Eq. 47; Fig. 4)."""
    import scipy.signal as ss

    if not (math.isfinite(alpha) and alpha > 0):
        raise ValueError(f"alpha={alpha!r}: must be > 0")
    sec_num, sec_den = np.array([1.0, 0.0]), np.array([1.0, 2.0 * alpha, 1.0 + alpha**2])
    num, den = np.array([1.0]), np.array([1.0])
    for _ in range(4):
        num, den = np.polymul(num, sec_num), np.polymul(den, sec_den)
    _, y = ss.impulse((num, den), T=t)
    return np.asarray(y, dtype=float)


def _template(a: float, reverse: bool) -> np.ndarray:
    x, psi = db10()
    tau = np.arange(0.0, SUPPORT * a, DT) / a
    w = np.interp(SUPPORT - tau, x, psi) if reverse else np.interp(tau, x, psi)
    return -w


def _rho_at(y: np.ndarray, a: float, reverse: bool) -> tuple[float, float, float]:
    """``(|rho|, shift, amplitude)`` of the best shift of the template dilated by ``a``."""
    import scipy.signal as ss

    g = _template(a, reverse)
    c = ss.correlate(y, g, "full", method="fft")
    k = int(np.argmax(np.abs(c)))
    gg = float(np.dot(g, g))
    return float(abs(c[k]) / (np.linalg.norm(y) * math.sqrt(gg))), (k - (len(g) - 1)) * DT, float(c[k] / gg)


def fit(alpha: float, reverse: bool = True) -> dict:
    """The best dilation and shift of ``-psi_db10(-t)`` (``reverse``) or ``-psi_db10(t)`` onto
    ``psi(t)``: ``{"rho", "distance", "dilation", "shift"}`` (a grid over :data:`DILATIONS`,
    refined by a bounded scalar search)."""
    from scipy.optimize import minimize_scalar

    t = np.arange(0.0, T_END, DT)
    y = psi_impulse(alpha, t)
    r = [_rho_at(y, a, reverse)[0] for a in DILATIONS]
    i = int(np.argmax(r))
    lo, hi = DILATIONS[max(i - 1, 0)], DILATIONS[min(i + 1, len(DILATIONS) - 1)]
    res = minimize_scalar(
        lambda a: -_rho_at(y, a, reverse)[0], bounds=(lo, hi), method="bounded", options={"xatol": 1e-4}
    )
    a = float(res.x) if -res.fun >= r[i] else float(DILATIONS[i])
    rho, b, amp = _rho_at(y, a, reverse)
    return {
        "alpha": float(alpha),
        "rho": rho,
        "distance": math.sqrt(max(0.0, 1.0 - rho * rho)),
        "dilation": a,
        "shift": b,
        "amplitude": amp,
    }


def alpha_scan(alphas=ALPHAS) -> dict:
    """``rho`` against alpha (reversed db10), the best alpha (refined between its grid
    neighbours), and the fit at the text's alpha = 0.5 reversed and not reversed."""
    from scipy.optimize import minimize_scalar

    rows = [fit(a) for a in alphas]
    i = int(np.argmax([r["rho"] for r in rows]))
    lo, hi = alphas[max(i - 1, 0)], alphas[min(i + 1, len(alphas) - 1)]
    res = minimize_scalar(lambda a: -fit(a)["rho"], bounds=(lo, hi), method="bounded", options={"xatol": 2e-3})
    best = fit(float(res.x)) if -res.fun >= rows[i]["rho"] else rows[i]
    return {
        "scan": rows,
        "best": best,
        "text_alpha": TEXT_ALPHA,
        "at_text_alpha": fit(TEXT_ALPHA),
        "at_text_alpha_not_reversed": fit(TEXT_ALPHA, reverse=False),
    }


def figure(scan: dict, path) -> None:
    """Fig. 5 (the reversed db10 from PyWavelets) and, beside it, Fig. 4's psi(t) at alpha = 0.5
    with the best-fitting dilated and shifted reversed db10."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tau, w = fig5_curve()
    f = scan["at_text_alpha"]
    t = np.arange(0.0, T_END, DT)
    y = psi_impulse(TEXT_ALPHA, t)
    g = _template(f["dilation"], True)
    tg = f["shift"] + DT * np.arange(len(g))
    amp = f["amplitude"]
    fig, ax = plt.subplots(1, 3, figsize=(14, 3.9))
    ax[0].plot(tau, w, "k-", lw=1.0)
    ax[0].set_xlabel("tau (wavelet time; support [0, 19])")
    ax[0].set_ylabel("-psi_db10(-tau)")
    ax[0].set_title("Fig. 5: mother wavelet db10, y = -phi_db10(-tau)\n(PyWavelets, moved onto [0, 19])")
    ax[1].plot(t, y, "b-", lw=1.2, label="psi(t), alpha = 0.5 (Fig. 4)")
    ax[1].plot(tg, amp * g, "r--", lw=1.0, label=f"db10 reversed, dilated x{f['dilation']:.2f}, rho = {f['rho']:.3f}")
    ax[1].set_xlim(0, 60)
    ax[1].set_xlabel("t [s] (the filter at w_i = 1 rad/s)")
    ax[1].set_ylabel("impulse response [1/s]")
    ax[1].set_title("psi(t) and the best-fitting reversed db10")
    ax[1].legend(fontsize=7)
    sc = scan["scan"]
    ax[2].plot([r["alpha"] for r in sc], [r["rho"] for r in sc], "k.-")
    ax[2].axvline(TEXT_ALPHA, color="b", ls=":", label="alpha = 0.5 (the text)")
    ax[2].axvline(scan["best"]["alpha"], color="r", ls="--", label=f"best alpha = {scan['best']['alpha']:.3f}")
    ax[2].set_xlabel("alpha (Eq. 47)")
    ax[2].set_ylabel("correlation rho after the best dilation and shift")
    ax[2].set_title("how close psi(t) comes to -phi_db10(-t)")
    ax[2].legend(fontsize=7)
    for a in ax:
        a.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# -- claims (docs/claims.md) -----------------------------------------------------------------
def claims_rows(scan: dict, readings=("noisy", "noise-free"), default_reading: str = "noisy") -> list[dict]:
    """Sect. 4.2's sentence "alpha = 0.5 is the value with which psi(t) can be close to
    -phi_db10(-t)" as two rows under the margin of 'close to' (``about``, within 20 %): the alpha
    that brings psi closest is about 0.5, and at alpha = 0.5 psi is close (a relative L2 distance
    within 20 %). They do not depend on the data, so each data reading has them alike. Then
    looplab's row: the time reversal is what makes the wavelet fit."""
    from ...report.claims import claim_row, margin, margin_text, verdict

    about = margin("about").value
    best, at = scan["best"], scan["at_text_alpha"]
    rel = (best["alpha"] - TEXT_ALPHA) / TEXT_ALPHA
    rows = []
    for reading in readings:
        ok = abs(rel) <= about
        rows.append(
            claim_row(
                "alpha = 0.5 is the value with which psi(t) can be close to -phi_db10(-t)",
                where="Sect. 4.2, Figs. 4-5",
                origin="source",
                reading=reading,
                source_value="alpha = 0.5",
                ours=f"best alpha {best['alpha']:.3f}",
                tolerance=margin_text("about") + " (of 0.5)",
                verdict=verdict(ok),
                why=f"the correlation of psi(t) with the reversed db10 (PyWavelets; best dilation and shift) peaks at "
                f"alpha = {best['alpha']:.3f} (rho = {best['rho']:.4f}), {rel:+.1%} from 0.5; rho = {at['rho']:.4f} "
                "at 0.5",
            )
        )
        ok = at["distance"] <= about
        rows.append(
            claim_row(
                "with alpha = 0.5, psi(t) is close to -phi_db10(-t)",
                where="Sect. 4.2, Figs. 4-5",
                origin="source",
                reading=reading,
                source_value="close",
                ours=f"relative L2 distance {at['distance']:.3f}",
                tolerance=margin_text("about")
                + " (the relative L2 distance after the best dilation, shift, amplitude)",
                verdict=verdict(ok),
                why=f"rho = {at['rho']:.4f} at the best dilation x{at['dilation']:.3f}: the residual is "
                f"{at['distance']:.1%} of psi's norm" + ("" if ok else f", beyond {about:.0%}"),
            )
        )
    nr = scan["at_text_alpha_not_reversed"]
    rows.append(
        claim_row(
            "the time reversal matters: psi(t) (alpha = 0.5) is closer to -phi_db10(-t) than to -phi_db10(t)",
            where="Sect. 4.2, Fig. 5 (looplab's comparison)",
            origin="looplab",
            reading=default_reading,
            source_value="closer reversed",
            ours=f"rho {at['rho']:.4f} reversed, {nr['rho']:.4f} not",
            tolerance=margin_text("direction"),
            verdict=verdict(at["rho"] > nr["rho"]),
            why=f"relative L2 distance {at['distance']:.3f} reversed against {nr['distance']:.3f} not reversed",
        )
    )
    return rows
