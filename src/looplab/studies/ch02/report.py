"""report.md/html and figures of ``looplab reproduce ch02``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...report.markdown import claims_section, write_markdown


def _fig12_13(runs, out: Path) -> tuple[Path, Path]:
    import matplotlib.pyplot as plt

    names = ("without K_I", "with K_I")
    f12, ax12 = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    f13, ax13 = plt.subplots(2, 2, figsize=(11, 6), sharex=True)
    for j, name in enumerate(names):
        tr = runs[name]["trace"]
        for i, lab in enumerate(("x_i", "y_i")):
            a = ax12[i, j]
            a.plot(tr.t, tr.ref[:, i], "k--", lw=0.8, label="desired")
            a.plot(tr.t, tr.Xi[:, i], lw=1.0, label="measured")
            a.set_ylabel(f"{lab} [px]")
            a.grid(alpha=0.3)
            b = ax13[i, j]
            b.plot(tr.t, tr.ref[:, i] - tr.Xi[:, i], lw=0.8)
            b.set_ylim(-5, 5)
            b.set_ylabel(f"error {lab} [px]")
            b.grid(alpha=0.3)
        ax12[0, j].set_title(name, fontsize=9)
        ax13[0, j].set_title(name + " (zoom +-5 px)", fontsize=9)
        ax12[1, j].set_xlabel("t [s]")
        ax13[1, j].set_xlabel("t [s]")
    ax12[0, 0].legend(fontsize=7)
    p12, p13 = out / "fig12_positions.png", out / "fig13_errors.png"
    for f, p in ((f12, p12), (f13, p13)):
        f.tight_layout()
        f.savefig(p, dpi=100)
        plt.close(f)
    return p12, p13


def _fig3(wmap, out: Path) -> Path:
    import matplotlib.pyplot as plt

    from ...plants.rrr3 import kinematics as kin
    from ...plants.rrr3.params import Rrr3Params

    xs, ys, reach, min_sin, smin = wmap
    A = kin.base_points(Rrr3Params().d)
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.6))
    for a, data, title in (
        (ax[0], min_sin, "min |sin alpha_i| (0: a leg stretched or folded)"),
        (ax[1], smin, "sigma_min of the distal directions (0: all parallel)"),
    ):
        m = a.pcolormesh(xs, ys, np.where(reach, data, np.nan), shading="auto", cmap="viridis")
        a.plot(*np.vstack((A, A[:1])).T, "r-o", ms=4, lw=0.8)
        a.set_aspect("equal")
        a.set_title(title + ", branch a", fontsize=9)
        a.set_xlabel("x [m]")
        a.set_ylabel("y [m]")
        fig.colorbar(m, ax=a)
    fig.tight_layout()
    p = out / "fig3_workspace.png"
    fig.savefig(p, dpi=100)
    plt.close(fig)
    return p


def _fig4(out: Path) -> Path:
    import matplotlib.pyplot as plt

    from ...plants.rrr3 import kinematics as kin
    from ...plants.rrr3.params import Rrr3Params

    p = Rrr3Params()
    A = kin.base_points(p.d)
    X = kin.centre(p.d)
    fig, ax = plt.subplots(2, 4, figsize=(12, 6))
    for b, a in enumerate(ax.flat):
        th, _ = kin.inverse(X, A, p.L, b)
        P = kin.passive_points(th, A, p.L)
        for i in range(3):
            a.plot([A[i, 0], P[i, 0], X[0]], [A[i, 1], P[i, 1], X[1]], "-o", ms=3)
        a.plot(*np.vstack((A, A[:1])).T, "k:", lw=0.6)
        a.set_aspect("equal")
        a.set_title(f"{kin.branch_name(b)}: signs {kin.BRANCHES[b]}", fontsize=8)
        a.set_xlim(-0.12, p.d + 0.12)
        a.set_ylim(-0.12, p.d + 0.05)
        a.tick_params(labelsize=6)
    ax[1, 0].set_xlabel("x [m]")
    ax[1, 0].set_ylabel("y [m]")
    fig.tight_layout()
    path = out / "fig4_branches.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _snapshots(tr, out: Path) -> Path:
    """The mechanism at six instants of the run with integral action (branch a)."""
    import matplotlib.pyplot as plt

    from ...plants.rrr3 import kinematics as kin
    from ...plants.rrr3.params import Rrr3Params

    p = Rrr3Params()
    A = kin.base_points(p.d)
    idx = np.linspace(0, len(tr.t) - 1, 6).astype(int)
    fig, ax = plt.subplots(1, 6, figsize=(14, 2.8), sharey=True)
    for a, i in zip(ax, idx):
        X = tr.X[i]
        th, _ = kin.inverse(X, A, p.L, int(p.branch))
        P = kin.passive_points(th, A, p.L)
        for j in range(3):
            a.plot([A[j, 0], P[j, 0], X[0]], [A[j, 1], P[j, 1], X[1]], "-o", ms=3)
        a.plot(*np.vstack((A, A[:1])).T, "k:", lw=0.6)
        a.set_aspect("equal")
        a.set_title(f"t = {tr.t[i]:.2f} s", fontsize=8)
        a.set_xlabel("x [m]", fontsize=7)
        a.tick_params(labelsize=6)
    ax[0].set_ylabel("y [m]", fontsize=7)
    fig.tight_layout()
    path = out / "mechanism_snapshots.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_report(payload, runs, wmap, out: Path) -> dict:
    out = Path(out)
    p12, p13 = _fig12_13(runs, out)
    p3 = _fig3(wmap, out)
    p4 = _fig4(out)
    ps = _snapshots(runs["with K_I"]["trace"], out)
    k = payload["kinematics"]
    L = [
        "# Book chapter 2: stable visual PID control of a redundant planar parallel robot",
        "",
        "Plant `rrr3` (3-RRR, L = 0.15 m; the values the chapter does not give are adopted or assumed: docs/ch02.md). "
        f"Default reading: `{payload['default_reading']}`." + (" **--quick**: short runs." if payload["quick"] else ""),
        "",
        "## Kinematics (Eqs. 4-14)",
        "",
        f"FK(IK(X)) over {k['poses']} poses and all {k['branches']} branches: max error {k['fk_ik_max_error_m']:.2e} m.",
        "",
        "| branch | signs | theta (deg) at home | alpha (deg) at home |",
        "|---|---|---|---|",
    ]
    for name, v in k["branches_at_home"].items():
        L.append(f"| {name} | {v['signs']} | {v['theta_deg']} | {v['alpha_deg']} |")
    w = payload["workspace"]
    L += [
        "",
        f"![branches]({p4.name})",
        "",
        "## Workspace and singularities (Fig. 3)",
        "",
        f"Reachable area {w['reachable_area_m2'] * 1e4:.1f} cm^2 ({w['grid']}^2 grid), "
        f"{w['area_min_sin_alpha_over_0.2_m2'] * 1e4:.1f} cm^2 of it with every |sin alpha_i| > 0.2.",
        "",
        f"![workspace]({p3.name})",
        "",
        "## Proposition 2's conditions (47)-(48)",
        "",
        payload["stability"]["note"] + ".",
        "",
        "| region | lambda_max(M) kg | k_C1 kg/m | (47) lhs / rhs | (48) lhs / rhs | hold |",
        "|---|---|---|---|---|---|",
    ]
    for name, c in payload["stability"].items():
        if not (isinstance(c, dict) and "eq47" in c):
            continue
        L.append(
            f"| {name} | {c['lambda_max_M_kg']:.4g} | {c['k_C1_kg_per_m']:.4g} | "
            f"{c['eq47']['lhs_min_KD_V_s_per_m']:.4g} / {c['eq47']['rhs']:.4g} | "
            f"{c['eq48']['lhs_min_KP_V_per_px']:.4g} / {c['eq48']['rhs']:.4g} | "
            f"{c['eq47']['holds'] and c['eq48']['holds']} |"
        )
    lin = payload["stability"].get("linearised_loop")
    if lin:
        L += [
            "",
            "The sampled loop with its 5 ms vision delay, linearised at the first set point (`looplab analyze rrr3`, "
            "single-rate), loop at each input with the others closed:",
            "",
            "| K_D reading | closed loop | phase margins (deg) | gain crossovers (rad/s) |",
            "|---|---|---|---|",
        ]
        for name, v in lin.items():
            L.append(
                f"| {name} | {'stable' if v['closed_loop_stable'] else 'unstable'} | "
                f"{', '.join(f'{x:.3g}' for x in v['phase_margin_deg'])} | "
                f"{', '.join(f'{x:.3g}' for x in v['gain_crossover_rad_s'])} |"
            )
    L += [
        "",
        "## Square-wave runs (Figs. 12-13)",
        "",
        "16 px square waves, 0.2 Hz in x and 0.4 Hz in y; vision 5 ms with a 5 ms delay, master 0.5 ms, absolute encoders 15 ms.",
        "",
        f"![positions]({p12.name})",
        "",
        f"![errors]({p13.name})",
        "",
        f"![snapshots]({ps.name})",
        "",
        "| run | settled mean abs e (px) | abs mean e (px) | overshoot (first x step) | rise 10-90 % | diverged at |",
        "|---|---|---|---|---|---|",
    ]
    for name, r in payload["runs"].items():
        if "segments" not in r:
            continue
        L.append(
            f"| {name} | {r.get('settled_mean_abs_px', float('nan')):.3g} | {r.get('settled_abs_mean_px', float('nan')):.3g} | "
            f"{r.get('first_x_step_overshoot_pct', float('nan')):.3g} % | {r.get('first_x_step_rise_s', float('nan')) * 1e3:.3g} ms | "
            f"{r['diverged_at_s']} |"
        )
    for key in ("held step", "held step, no quantisation"):
        if key in payload["runs"]:
            h = payload["runs"][key]
            L += [
                "",
                f"Held +16 px step in x and y for {h['duration_s']:g} s with K_I, image quantum "
                f"{h['pixel_quantum_px']:g} px: mean error over the last tenth "
                f"{[round(v, 3) for v in h['last_tenth_mean_px']]} px.",
            ]
    L += ["", *claims_section(payload["claims"], payload["claims_score"]["text"], where=True)]
    L += [
        "What can be compared: the trends (integral action, stability). What cannot: the 0.5 px figure and the",
        "size of the error without K_I, which come from the rig's friction, camera and quantisation.",
    ]
    p, h = write_markdown(out, L)
    return {"report_md": p, "report_html": h}
