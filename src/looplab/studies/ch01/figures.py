"""Chapter 1's Figs. 2, 5, 7 and 12 from our runs (the chapter's figures are not in the
text; only their captions are): each returns ``(file name, caption)`` or None when its
runs are missing. Units on every axis."""

from __future__ import annotations

from pathlib import Path

COLORS = {"M1": "C0", "M2": "C1", "M3": "C2", "M4": "C3"}


def _noted(note: str) -> str:
    """A caption's note (``--quick``'s shortening) after it, or nothing."""
    return f" ({note})" if note else ""


def _plt():
    import matplotlib.pyplot as plt

    return plt


def fig2(case1: dict | None, case2c: dict | None, out: Path, note: str = ""):
    """Fig. 2: model against plant over the validation quarter: (a) Case 1 dry, DO4; (b)
    Case 1 rain, DO4; (c) Case 2 dry, S_NO,2 and DO5 (deviations from the trend)."""
    if not case1 and not case2c:
        return None
    plt = _plt()
    fig, ax = plt.subplots(4, 1, figsize=(9, 10))
    # (title, y label, the run's data or None, output column or None for a 1-output model)
    panels: list[tuple[str, str, dict | None, int | None]] = []
    for kind, lab in (("dry", "a"), ("rain", "b")):
        panels.append(
            (f"({lab}) Case 1, {kind} weather: DO4 = S_O,4", "DO4 deviation [mg/l]", (case1 or {}).get(kind), None)
        )
    for i, (name, unit) in enumerate((("S_NO,2", "S_NO2 deviation [mg N/l]"), ("S_O,5", "DO5 deviation [mg/l]"))):
        panels.append((f"(c) Case 2, dry weather: {name}", unit, case2c, i))
    for a, (title, ylab, d, col) in zip(ax, panels):
        if d is None:
            a.set_title(title + " (not run)", fontsize=9)
            continue
        y = d["y"] if col is None else d["y"][:, col]
        yh = d["yhat"] if col is None else d["yhat"][:, col]
        a.plot(d["t"], y, color="k", lw=0.8, label="plant (BSM1)")
        a.plot(d["t"], yh, color="C3", lw=0.8, ls="--", label="identified model (u+d, from x = 0)")
        a.set_ylabel(ylab)
        a.set_title(title, fontsize=9)
        a.legend(fontsize=7)
    ax[-1].set_xlabel("time [d of the influent file]")
    fig.suptitle(
        "Fig. 2: the identified models against the plant, held-out quarter (mean and trend removed)"
        + (f"\n{note}" if note else ""),
        fontsize=10,
    )
    fig.tight_layout()
    name = "fig2_identification.png"
    fig.savefig(out / name, dpi=100)
    plt.close(fig)
    return (
        name,
        "Fig. 2: identified models against BSM1 on the validation data: (a) Case 1 dry DO4, (b) Case 1 rain DO4, (c) Case 2 dry S_NO,2 and DO5"
        + _noted(note),
    )


_ROWS2 = (
    ("r2.S_NO", "S_NO,2 [mg N/l]", 1.0),
    ("r5.S_O", "DO5 = S_O,5 [mg/l]", 2.0),
    ("Q_intr", "Q_intr [m3/d]", None),
    ("KLa5", "K_La5 [1/d]", None),
)


def fig5(traces: dict | None, out: Path, label: str, step_t: float, note: str = ""):
    """Fig. 5: Case 2 under the constant influent, (a) set-point tracking, (b) disturbance
    rejection (case2_study.fig5_runs), time in hours after the step at ``step_t`` (d)."""
    if not traces or not any(traces.values()):
        return None
    plt = _plt()
    fig, ax = plt.subplots(4, 2, figsize=(11, 9), sharex=True)
    for c, (test, title) in enumerate(
        (
            ("tracking", "(a) set-point tracking: from u2's equilibrium to S_NO,2 1, DO5 2 mg/l"),
            ("rejection", "(b) disturbance rejection: influent flow +20 % at the set points"),
        )
    ):
        for meth, d in traces.get(test, {}).items():
            th = (d["t"] - step_t) * 24
            for r, (key, _, _) in enumerate(_ROWS2):
                ax[r, c].plot(th, d[key], color=COLORS[meth], lw=0.9, label=meth)
        for r, (_, ylab, sp) in enumerate(_ROWS2):
            if sp is not None:
                ax[r, c].axhline(sp, color="k", lw=0.5, ls="--")
            ax[r, c].set_ylabel(ylab)
        ax[0, c].set_title(title, fontsize=9)
        ax[-1, c].set_xlabel("time after the step [h]")
        ax[0, c].legend(fontsize=8)
    fig.suptitle(f"Fig. 5: Case 2, constant influent, {label}" + (f"\n{note}" if note else ""), fontsize=10)
    fig.tight_layout()
    name = "fig5_case2_constant.png"
    fig.savefig(out / name, dpi=100)
    plt.close(fig)
    return (
        name,
        f"Fig. 5: Case 2 under the constant influent, (a) set-point tracking, (b) disturbance rejection ({label})"
        + _noted(note),
    )


def fig7(traces: dict | None, out: Path, label: str, bench: dict | None = None, note: str = ""):
    """Fig. 7: Case 2, days 8-10 of the dry influent (the Table 6 runs)."""
    if not traces:
        return None
    plt = _plt()
    fig, ax = plt.subplots(4, 1, figsize=(9, 9), sharex=True)
    for meth, d in traces.items():
        for r, (key, _, _) in enumerate(_ROWS2):
            ax[r].plot(d["t"], d[key], color=COLORS[meth], lw=0.8, label=meth)
    if bench is not None:
        for r, (key, _, _) in enumerate(_ROWS2):
            ax[r].plot(bench["t"], bench[key], color="0.5", lw=0.6, label="benchmark (default PI)")
    for r, (_, ylab, sp) in enumerate(_ROWS2):
        if sp is not None:
            ax[r].axhline(sp, color="k", lw=0.5, ls="--")
        ax[r].set_ylabel(ylab)
    ax[0].legend(fontsize=8, ncol=4)
    ax[-1].set_xlabel("time [d of the dry influent]")
    ax[0].set_title(
        f"Fig. 7: Case 2, disturbance rejection under the dry influent, days 8-10 ({label})"
        + (f"\n{note}" if note else ""),
        fontsize=9,
    )
    fig.tight_layout()
    name = "fig7_case2_dry.png"
    fig.savefig(out / name, dpi=100)
    plt.close(fig)
    return name, f"Fig. 7: Case 2 disturbance rejection under the dry influent, days 8-10 ({label})" + _noted(note)


def fig12(rtraces: dict, out: Path, note: str = ""):
    """Fig. 12: Case 1, the DO of every tank, the effluent and the underflow under M4 with
    Table 3's printed gains, (a) dry, (b) rain."""
    runs = {k: rtraces.get(f"{k}/printed", {}).get("M4") for k in ("dry", "rain")}
    if not any(runs.values()):
        return None
    plt = _plt()
    fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    curves = (
        ("r1.S_O", "tank 1", "C7", "-"),
        ("r2.S_O", "tank 2", "C8", "-"),
        ("r3.S_O", "tank 3 (DO3)", "C0", "-"),
        ("r4.S_O", "tank 4 (DO4)", "C1", "-"),
        ("r5.S_O", "tank 5 (DO5)", "C3", "-"),
        ("settler.S_O[1]", "effluent (settler top layer)", "k", "--"),
        ("settler.S_O[10]", "underflow (settler bottom layer)", "C2", ":"),
    )
    for a, (kind, d), lab in zip(ax, runs.items(), "ab"):
        if d is None:
            a.set_title(f"({lab}) {kind}: M4's run failed", fontsize=9)
            continue
        for key, name, c, ls in curves:
            a.plot(d["t"], d[key], color=c, ls=ls, lw=0.8, label=name)
        a.set_ylabel("dissolved oxygen S_O [mg/l]")
        a.set_title(f"({lab}) {kind} influent: M4 with Table 3's printed {kind} gains", fontsize=9)
    ax[0].legend(fontsize=7, ncol=2)
    ax[-1].set_xlabel("time [d of the influent file]")
    if note:
        fig.suptitle(note, fontsize=9)
    fig.tight_layout()
    name = "fig12_case1_do.png"
    fig.savefig(out / name, dpi=100)
    plt.close(fig)
    return (
        name,
        "Fig. 12: Case 1 plant DO (tanks 1-5, effluent, underflow), (a) dry, (b) rain; M4, Table 3's printed gains"
        + _noted(note),
    )


__all__ = ["fig2", "fig5", "fig7", "fig12"]
