"""report.md / report.html and the figures of ``looplab reproduce ch05``."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ...report.markdown import claims_section, write_markdown

DOFS = ("surge", "sway", "heave", "roll", "pitch", "yaw")


def _scale(d):
    return (1e3, "mm") if d < 3 else (180.0 / math.pi, "deg")


def _traces(runs, path, title):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 3, figsize=(12, 6.5), sharex=True)
    for d, a in enumerate(ax.flat):
        s, unit = _scale(d)
        ref = None
        for ctrl, style in (("pid", "-"), ("pdgc", "-")):
            if d not in runs.get(ctrl, {}) or "trace" not in runs[ctrl][d]:
                continue
            t, y, r = runs[ctrl][d]["trace"]
            a.plot(t, y * s, style, lw=1, label="classical PID" if ctrl == "pid" else "PDGC")
            ref = (t, r)
        if ref is not None:
            a.plot(ref[0], ref[1] * s, "k--", lw=0.8, label="desired")
        a.set_title(DOFS[d], fontsize=9)
        a.set_ylabel(f"{DOFS[d]} [{unit}]")
        a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=7)
    for a in ax[1]:
        a.set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _snapshot(path):
    """The mechanism at home and at a tilted pose (matplotlib 3-D)."""
    import matplotlib.pyplot as plt

    from ...plants.parallel import rot_zyx
    from ...plants.stewart.kinematics import Geometry

    geo = Geometry()
    fig = plt.figure(figsize=(10, 4.5))
    for k, (q, name) in enumerate(
        ((np.zeros(6), "home"), (np.array([0.1, -0.05, 0.1, 0.1, -0.08, 0.2]), "surge 0.1 m, heave 0.1 m, tilted"))
    ):
        a = fig.add_subplot(1, 2, k + 1, projection="3d")
        R = rot_zyx(q[3], q[4], q[5])
        top = (R @ geo.A.T).T + q[:3]
        for i in range(6):
            a.plot(*zip(geo.B[i], top[i]), color="tab:blue", lw=2)
        for pts, c in ((geo.B, "gray"), (top, "tab:orange")):
            loop = np.vstack([pts, pts[:1]])
            a.plot(loop[:, 0], loop[:, 1], loop[:, 2], color=c)
        a.set_xlabel("x [m]")
        a.set_ylabel("y [m]")
        a.set_zlabel("z [m]")
        a.set_title(name, fontsize=9)
        a.set_box_aspect((1, 1, 0.8))
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_report(payload, steps, sines, out: Path) -> dict:
    out = Path(out)
    figs = {"steps": out / "steps.png", "snapshot": out / "mechanism.png"}
    _traces(steps, figs["steps"], f"steps of each DOF (0.02 m, 2 deg), reading {payload['default_reading']}")
    _snapshot(figs["snapshot"])
    if sines is not None:
        figs["sines"] = out / "sinusoids.png"
        _traces(sines, figs["sines"], "Fig. 7's sinusoids")
    kin, st = payload["kinematics"], payload["statics"]
    L = [
        "# Book chapter 5: PD with gravity compensation for a hydraulic 6-DOF Gough-Stewart platform",
        "",
        "Plant `stewart` (Table 1's geometry and masses; the joint layout, the legs and every hydraulic value "
        "assumed or adopted: docs/ch05.md). The chapter's results are from its rig: the numbers are shown beside ours, "
        "the trends are judged.",
        "",
        f"![mechanism]({figs['snapshot'].name})",
        "",
        "## Kinematics and statics",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| FK(IK) max error over {kin['poses']} poses | {kin['fk_ik_max_error_m']:.2e} (m or rad) |",
        f"| Newton iterations, at most | {kin['max_newton_iterations']} |",
        f"| neutral height h0 | {st['home_height_m']:.4f} m |",
        f"| legs' horizontal reach | {st['horizontal_reach_m']:.4f} m |",
        f"| cond(J_l) at home | {st['jacobian_condition_home']:.3f} |",
        f"| leg force at home (13 bodies) | {st['leg_force_home_N'][0]:.1f} N |",
        f"| leg force at home, massless legs / m_p g l0 / (6 h0) | {st['leg_force_home_massless_legs_N']:.1f} / {st['statics_formula_N']:.1f} N |",
        "",
        f"## Steps (horizon {payload['horizon_s']:g} s, steady-state error = mean over its last tenth)",
        "",
        f"![steps]({figs['steps'].name})",
        "",
        "| DOF | PID (ours) | PDGC (ours) | unit |",
        "|---|---|---|---|",
    ]
    sse = payload["steady_state_error"]
    for d, name in enumerate(DOFS):
        unit = "mm" if d < 3 else "deg"
        L.append(f"| {name} | {sse['pid'][f'{name}_{unit}']:.4g} | {sse['pdgc'][f'{name}_{unit}']:.4g} | {unit} |")
    other = {k: v for k, v in payload["steady_state_error_by_reading"].items() if k != payload["default_reading"]}
    if other:
        L += ["", "The other readings (steady-state error, PID / PDGC):", ""]
        L += ["| DOF | " + " | ".join(other) + " | unit |", "|---" * (len(other) + 2) + "|"]
        for d, name in enumerate(DOFS):
            unit = "mm" if d < 3 else "deg"
            k = f"{name}_{unit}"
            L.append(
                f"| {name} | "
                + " | ".join(f"{v['pid'][k]:.4g} / {v['pdgc'][k]:.4g}" for v in other.values())
                + f" | {unit} |"
            )
    L += ["", "The rig's values (Sect. 4, Fig. 6) beside ours:", "", "| figure | rig | ours |", "|---|---|---|"]
    for r in payload["claims"]:
        if r["verdict"] == "not testable" and "steady-state" in r["claim"]:
            L.append(f"| {r['claim']} | {r['source_value']} | {r['ours']} |")
    if payload["sines"] is not None:
        L += ["", "## Sinusoids (Fig. 7) and the +12 % payload (Fig. 8)", "", f"![sinusoids]({figs['sines'].name})", ""]
        L += [
            "| DOF | PID max abs error | PDGC max abs error | PDGC dB / rad | PDGC 112 % dB / rad |",
            "|---|---|---|---|---|",
        ]
        for name in DOFS:
            a, b = payload["sines"]["pid"][name], payload["sines"]["pdgc"][name]
            h = payload["payload"]["heavy"][name]
            L.append(
                f"| {name} | {a['max_abs_error']:.4g} {a['unit']} | {b['max_abs_error']:.4g} {b['unit']} | "
                f"{b['amplitude_dB']:.3f} / {b['phase_rad']:.4f} | {h['amplitude_dB']:.3f} / {h['phase_rad']:.4f} |"
            )
    L += ["", *claims_section(payload["claims"], payload["claims_score"]["text"])]
    p, h = write_markdown(out, L)
    return {"report_md": p, "report_html": h, **figs}
