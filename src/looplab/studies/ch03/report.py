"""report.md/html and the figures of ``looplab reproduce ch03``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...report.markdown import claims_section, write_markdown

LABELS = {"passive": "passive", "pid": "PID", "pid_rmr": "PID + RMR"}
COLOURS = {"passive": "0.45", "pid": "tab:blue", "pid_rmr": "tab:red"}


def _traces(runs, path):
    import matplotlib.pyplot as plt

    from .filtering import butter

    sigs = (
        ("phi", "roll [deg]", np.degrees),
        ("phi_dot", "roll rate [deg/s]", np.degrees),
        ("Z_s_ddot", "vertical acc. [m/s^2]", lambda x: x),
        ("Z_s", "heave [mm]", lambda x: 1000.0 * x),
    )
    fig, ax = plt.subplots(4, 2, figsize=(11, 9), sharex=True)
    for j, (man, title) in enumerate((("step_steer", "step steer 180 deg, 50 km/h"), ("dlc", "DLC, 80 km/h"))):
        for i, (k, ylab, f) in enumerate(sigs):
            a = ax[i, j]
            for lab, r in runs[man].items():
                tr = r["trace"]
                a.plot(tr["t"], f(butter(tr[k])), color=COLOURS[lab], lw=1, label=LABELS[lab])
            a.set_ylabel(ylab, fontsize=8)
            a.grid(alpha=0.3)
        ax[0, j].set_title(title, fontsize=9)
        ax[-1, j].set_xlabel("t [s]")
    ax[0, 0].legend(fontsize=7)
    fig.suptitle("Figs. 22-29 (5 Hz 5th-order Butterworth, zero phase)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _plan_view(runs, path):
    """The path seen from above, a car outline every second coloured by its body roll."""
    import matplotlib.pyplot as plt
    from matplotlib import cm, colors

    fig, ax = plt.subplots(2, 1, figsize=(11, 7.5), layout="constrained")
    norm = colors.Normalize(-5.0, 5.0)
    cmap = plt.get_cmap("coolwarm")
    for a, man in zip(ax, ("step_steer", "dlc")):
        for lab, r in runs[man].items():
            tr = r["trace"]
            a.plot(tr["X"], tr["Y"], color=COLOURS[lab], lw=1, label=LABELS[lab])
        tr = runs[man]["passive"]["trace"]
        t, psi = tr["t"], tr["psi"]
        for k in range(0, len(t), 100):
            c, s = np.cos(psi[k]), np.sin(psi[k])
            box = np.array([[2.0, 0.8], [2.0, -0.8], [-2.0, -0.8], [-2.0, 0.8], [2.0, 0.8]])
            xy = box @ np.array([[c, s], [-s, c]]) + [tr["X"][k], tr["Y"][k]]
            a.fill(xy[:, 0], xy[:, 1], color=cmap(norm(np.degrees(tr["phi"][k]))), alpha=0.6, lw=0)
        if man == "step_steer":  # the DLC's 3 m over 200 m is seen only stretched
            a.set_aspect("equal", adjustable="datalim")
        a.set_xlabel("X [m]")
        a.set_ylabel("Y [m]")
        stretched = "" if man == "step_steer" else ", Y stretched"
        a.set_title(
            f"{man.replace('_', ' ')}: path (car outlines: the passive body's roll each second{stretched})", fontsize=9
        )
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=list(ax), label="roll [deg]")
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_report(payload, runs, out: Path) -> dict:
    out = Path(out)
    fig1, fig2 = out / "traces.png", out / "plan_view.png"
    _traces(runs, fig1)
    _plan_view(runs, fig2)
    t = payload["tyre"]
    L = [
        "# Book chapter 3: PID with roll-moment rejection for a pneumatic active roll control",
        "",
        "Plant `vehicle` (14-DOF ride + handling, Calspan 155SR13 tyre, ISO 8855; the values the "
        "chapter leaves out are adopted or assumed: docs/ch03.md). Default reading: "
        f"`{payload['default_reading']}` (Eqs. 43-44 as printed: the outside actuators make 2 M_r).",
        "",
        "## Tyre and vehicle",
        "",
        "| figure | value |",
        "|---|---|",
    ]
    L += [f"| {k.replace('_', ' ')} | {v:.5g} |" for k, v in t.items()]
    L += ["", "## Runs (default reading)", "", f"![traces]({fig1.name})", "", f"![plan view]({fig2.name})", ""]
    cols = (
        ("roll_peak_deg", "roll peak [deg]"),
        ("roll_rate_peak_deg_s", "roll rate peak [deg/s]"),
        ("heave_acc_rms_m_s2", "vert. acc. RMS [m/s^2]"),
        ("heave_peak_mm", "heave peak [mm]"),
        ("roll_rms_deg", "roll RMS [deg]"),
        ("heave_acc_peak_m_s2", "vert. acc. peak [m/s^2]"),
        ("a_y_peak_m_s2", "a_y peak [m/s^2]"),
        ("lateral_offset_max_m", "max lateral offset [m]"),
        ("speed_end_km_h", "speed at the end [km/h]"),
    )
    keys = tuple(k for k, _ in cols)
    for man, d in payload["manoeuvres"].items():
        L += [f"### {man.replace('_', ' ')}", "", "| controller | " + " | ".join(h for _, h in cols) + " |"]
        L.append("|---" * (len(keys) + 1) + "|")
        for lab, r in d.items():
            L.append(f"| {LABELS[lab]} | " + " | ".join(f"{r[k]:.4g}" for k in keys) + " |")
        L.append("")
    if payload["other_readings"]:
        L += [
            "### PID + RMR under the other readings",
            "",
            "| reading | manoeuvre | " + " | ".join(h for _, h in cols[:4]) + " |",
        ]
        L.append("|---" * 6 + "|")
        for reading, d in payload["other_readings"].items():
            for man, r in d.items():
                L.append(f"| {reading} | {man} | " + " | ".join(f"{r[k]:.4g}" for k in keys[:4]) + " |")
        L.append("")
    if payload["solver"]:
        L += [
            "## Solver",
            "",
            "| controller | Heun 0.01 s bounded | Heun max roll error [deg] | RK4 0.01 s max roll error [deg] |",
        ]
        L.append("|---|---|---|---|")
        for lab, r in payload["solver"]["heun"].items():
            L.append(
                f"| {LABELS[lab]} | {r['heun_bounded']} | {r['heun_max_roll_error_deg']:.3g} | {r['rk4_max_roll_error_deg']:.3g} |"
            )
        chk = payload["solver"]["rk4_step_check"]
        L += [
            "",
            f"Engine convergence check (PID + RMR, step steer): RK4 x{chk['substeps']}, observed order "
            f"{chk['observed_order']:.3g}, error estimate {chk['error_estimate']:.3g} (tolerance {chk['tolerance']:.3g}): "
            f"{'ok' if chk['ok'] else 'not converged'}. Errors against RK4 at 0.0025 s.",
            "",
        ]
    L += claims_section(payload["claims"], payload["claims_score"]["text"])
    p, h = write_markdown(out, L)
    return {"report_md": p, "report_html": h, "figures": [fig1, fig2]}
