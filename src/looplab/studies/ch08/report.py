"""report.md (and its figures) of ``looplab reproduce ch08``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...report.markdown import claims_section, write_markdown


def _fig16(sw, sur, path):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogy(sw["kvc"], sw["criterion"], "o", ms=4, label="simulator")
    if sur is not None:
        c = sur["net_curve"]
        ax.semilogy(c["kvc"], c["criterion"], "-", lw=1.2, label="network (seed 0)")
    ax.set_xlabel("K_vc")
    ax.set_ylabel("criterion  int delta^2 e^t dt  [m^2 s]")
    ax.set_title("Fig. 16 on our arm: M_t 0.5 kg, theta_ref 24 deg, Kp 600, Kd 400", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def _fig17(resp, path):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for label, r in resp.items():
        tr = r["trace"]
        name = f"{label} (K_vc {r['kvc']:.4g})"
        ax[0].plot(tr["t"], np.degrees(tr["theta"]), lw=1, label=name)
        ax[1].plot(tr["t"], 1e3 * tr["delta"], lw=1, label=name)
        ax[2].plot(tr["t"], tr["u"], lw=1, label=name)
    ax[0].set_ylabel("theta [deg]")
    ax[1].set_ylabel("tip deflection [mm]")
    ax[2].set_ylabel("u [V]")
    ax[2].set_xlabel("t [s]")
    ax[0].legend(fontsize=7)
    for a in ax:
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_report(payload, resp, sw, sur, out: Path) -> dict:
    out = Path(out)
    f17 = out / "responses.png"
    _fig17(resp, f17)
    b = payload["beam"]
    L = [
        "# Book chapter 8: neural-network tuning of the MPID's vibration gain (flexible arm)",
        "",
        "Plant `flexible-arm` (the chapter gives no number of its arm: each parameter is tagged text, "
        "adopted, derived or assumed; docs/ch08.md). Criterion Eq. 15 over t_s = 10 s.",
        "",
        f"Default reading: `{payload['default_reading']}`"
        + (" (--quick: 2 modes, 2 ms period, 3 runs)" if payload["quick"] else ""),
        "",
        "## Beam",
        "",
        "| check | value |",
        "|---|---|",
        "| beta_L clamped-free (textbook 1.8751, 4.6941, 7.8548) | "
        + ", ".join(f"{v:.5f}" for v in b["beta_L_clamped_free"])
        + " |",
        "| beta_L with the 0.5 kg tip mass | " + ", ".join(f"{v:.5f}" for v in b["beta_L_with_tip_mass"]) + " |",
        f"| modes | {b['modes']} |",
        "| clamped frequencies, Hz | " + ", ".join(f"{v:.4g}" for v in b["clamped_frequencies_hz"]) + " |",
        "",
        "Convergence in the number of modes (the final run, K_vc = 17600):",
        "",
        "| modes | first hub-free frequency, Hz | criterion |",
        "|---|---|---|",
    ]
    conv = b["convergence"]
    cs = conv.get("criterion")
    for i, n in enumerate(conv["modes"]):
        L.append(
            f"| {n} | {conv['first_frequency_hz'][i]:.6g} | {cs[i]:.6g} |"
            if cs
            else f"| {n} | {conv['first_frequency_hz'][i]:.6g} | (full run) |"
        )
    paths = {"responses": f17}
    if sw is not None:
        f16 = out / "criterion_vs_kvc.png"
        _fig16(sw, sur, f16)
        paths["criterion"] = f16
        L += ["", "## Criterion against K_vc (Fig. 16)", "", f"![criterion]({f16.name})", ""]
        L.append(f"The simulator's {len(sw['kvc'])} runs took {sw['wall_s']:.3g} s (compiled batch).")
    if payload["table1"]:
        L += [
            "",
            "## Table 1's patterns on our arm",
            "",
            "The printed criteria are of the chapter's arm; ours cannot match them (another arm).",
            "",
            "| theta_ref | M_t | Kp | Kd | K_vc | printed | ours |",
            "|---|---|---|---|---|---|---|",
        ]
        for p in payload["table1"]:
            L.append(
                f"| {p['theta_deg']:g} | {p['m_t']:g} | {p['kp']:g} | {p['kd']:g} | {p['kvc']:g} | {p['printed']} | {p['ours']:.4g} |"
            )
    L += ["", "## Responses (Figs. 17-19)", "", f"![responses]({f17.name})", ""]
    L += [
        "| run | K_vc | criterion | overshoot % | RMS deflection, m | max deflection after 2 s, m | max deflection, m |",
        "|---|---|---|---|---|---|---|",
    ]
    for k, r in payload["responses"].items():
        L.append(
            f"| {k} | {r['kvc']:.4g} | {r['criterion']:.4g} | {r['overshoot_pct']:.3g} | "
            f"{r['rms_deflection_m']:.3g} | {r['residual_vibration_m']:.3g} | {r['max_deflection_m']:.3g} |"
        )
    s = payload["surrogate"]
    if s is not None:
        L += [
            "",
            "## Surrogate (5-5-7-1 tanh, 80 weights, SCG)",
            "",
            f"{s['n_train']} training and {s['n_test']} held-out patterns (Latin hypercubes), target {s['target']}. "
            f"Simulating them took {s['dataset_wall_s']:.3g} s.",
            "",
            "| seed | train NMSE | train r | test NMSE | test r | K_vc opt (network) | SCG steps |",
            "|---|---|---|---|---|---|---|",
        ]
        for d in s["seeds"]:
            L.append(
                f"| {d['seed']} | {d['train_nmse']:.4g} | {d['train_r']:.4f} | {d['test_nmse']:.4g} | {d['test_r']:.4f} | "
                f"{d['kvc_opt_network']:.4g} | {d['iterations']} |"
            )
        L += ["", f"Simulator's K_vc optimum: {s['kvc_opt_simulator']:.4g}. Speed ratio: {payload['speed_ratio']:.3g}."]
        sk = s["sklearn"]
        if sk.get("available"):
            L.append(
                f"scikit-learn MLPRegressor((5, 7), tanh, L-BFGS): test NMSE {sk['test_nmse']:.4g}, r {sk['test_r']:.4f}."
            )
    L += ["", *claims_section(payload["claims"], payload["claims_score"]["text"])]
    p, h = write_markdown(out, L)
    return {"report_md": p, "report_html": h, **paths}
