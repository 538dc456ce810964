"""Figures of the chapter-6 study (PNG; the data behind each go to CSV beside them)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

COLORS = {"rule": "tab:red", "optimal": "tab:blue", "lqg": "tab:green"}
STYLES = {"none": "-", "butterworth": "--", "kalman": ":"}
LABELS = {"rule": "QDR PID", "optimal": "optimal PID", "lqg": "MV LQG"}


def vs_h(df, setting: str, title: str, path) -> None:
    sub = df[df.setting == setting]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for (filt, ctrl), g in sub.groupby(["filter", "controller"]):
        g = g.sort_values("h")
        kw = dict(color=COLORS[ctrl], ls=STYLES[filt], marker=".", label=f"{LABELS[ctrl]}, {filt}")
        ax[0].plot(g.h, g.std_y, **kw)
        ax[1].plot(g.h, g.std_u, **kw)
    ax[0].set_ylabel("std{y_i}")
    ax[1].set_ylabel("std{u_i}")
    ax[1].set_yscale("log")
    for a in ax:
        a.set_xlabel("h [s]")
        a.grid(True, alpha=0.3)
    ax[0].legend(fontsize=7, ncol=1)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plane(df, h: float, path) -> None:
    """std{u} - std{y} plane at one h (Fig. 7), noiseless and std{n} = 1."""
    fig, ax = plt.subplots(figsize=(6.5, 5))
    for setting, mk in (("noiseless", "o"), ("wide", "s")):
        sub = df[(df.setting == setting) & np.isclose(df.h, h)]
        for _, r in sub.iterrows():
            ax.scatter(
                r.std_y,
                r.std_u,
                color=COLORS[r.controller],
                marker=mk,
                s=40,
                facecolors="none" if r["filter"] != "none" else COLORS[r.controller],
            )
            ax.annotate(
                f"{r['filter'][0].upper()}", (r.std_y, r.std_u), fontsize=7, xytext=(3, 3), textcoords="offset points"
            )
    for c, col in COLORS.items():
        ax.plot([], [], "o", color=col, label=LABELS[c])
    ax.plot([], [], "ko", label="std{n} = 0")
    ax.plot([], [], "ks", label="std{n} = 1 (wide band)")
    ax.set_xlabel("std{y_i}")
    ax.set_ylabel("std{u_i}")
    ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(f"h = {h:g} s (letters: N none, B Butterworth, K Kalman)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def nyquist(curves: dict, path) -> None:
    """``curves``: label -> complex loop gain on a frequency grid (Fig. 8)."""
    fig, ax = plt.subplots(figsize=(6, 6))
    for label, Lw in curves.items():
        ax.plot(Lw.real, Lw.imag, label=label, lw=1.2)
    ax.plot([-1.0], [0.0], "k+", ms=12)
    ax.set_xlim(-2.5, 1.5)
    ax.set_ylim(-2.5, 1.5)
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.set_xlabel("Re L")
    ax.set_ylabel("Im L")
    ax.legend(fontsize=7)
    ax.set_title("loop gains, h = 0.2, std{n} = 1 (-1 marked)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def realisations(traces: dict, path) -> None:
    """``traces``: label -> (t, y, u) from the engine (Figs. 13-14)."""
    fig, ax = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True)
    for label, (t, y, u) in traces.items():
        ax[0].plot(t, y, lw=0.8, label=label)
        ax[1].plot(t, u, lw=0.8, label=label)
    ax[0].set_ylabel("y(ih)")
    ax[1].set_ylabel("u_i")
    ax[1].set_xlabel("t [s]")
    for a in ax:
        a.grid(True, alpha=0.3)
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


SIGMA_COLORS = ("tab:green", "tab:orange", "tab:red", "tab:purple", "tab:brown")


def open_loop(ol, noise: str, title: str, path) -> None:
    """Figs. 4-5: (a) ``std(Delta d*) = std{d_i - s_i}`` of the raw sample against h for no
    filter, the CT Butterworth and the CT Kalman filter; (b) ``std(Delta d) = std{d_i -
    d^_{i|i}}`` after the discrete Kalman filter, with (a)'s Butterworth curve for comparison.
    One colour per noise level std{n}. ``ol``: :func:`.open_loop.sweep`."""
    sub = ol[ol.noise == noise]
    sigmas = sorted(sub.sigma_n.unique())
    fig, ax = plt.subplots(1, 2, figsize=(11.5, 4.4), sharey=True)
    for s, col in zip(sigmas, SIGMA_COLORS, strict=False):
        g = {
            f: sub[(sub.sigma_n == s) & (sub["filter"] == f)].sort_values("h")
            for f in ("none", "butterworth", "kalman")
        }
        lab = f"std{{n}} = {s:g}"
        ax[0].plot(
            g["butterworth"].h, g["butterworth"].std_raw, "-", color=col, marker=".", label=f"CT Butterworth, {lab}"
        )
        ax[0].plot(g["kalman"].h, g["kalman"].std_raw, "--", color=col, label=f"CT Kalman, {lab}")
        ax[0].plot(g["none"].h, g["none"].std_raw, ":", color=col, label=f"no filter, {lab}")
        ax[1].plot(
            g["butterworth"].h,
            g["butterworth"].std_dtk,
            "-",
            color=col,
            marker=".",
            label=f"Butterworth + DT Kalman, {lab}",
        )
        ax[1].plot(g["butterworth"].h, g["butterworth"].std_raw, "-", color=col, lw=0.6, alpha=0.5)
        ax[1].plot(g["none"].h, g["none"].std_dtk, "-.", color=col, label=f"DT Kalman alone, {lab}")
    ax[0].set_ylabel("standard deviation (output units; std d = 1)")
    ax[0].set_title("(a) std(Delta d*) = std{d_i - s_i}")
    ax[1].set_title("(b) std(Delta d) = std{d_i - d^_i|i} (thin: (a)'s Butterworth)")
    for a in ax:
        a.set_xlabel("sampling period h [s]")
        a.set_yscale("log")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=6.5, ncol=1)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
