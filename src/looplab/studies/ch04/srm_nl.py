"""The nonlinear SRM of chapter 4 (Eqs. 12-13, ``plants.srm.nonlinear``) under the chapter's C-PID
and FPID: Fig. 16's run on the model the chapter describes but simulates only linearised, and
Eq. 13's slope k_w of Eq. 12 against the printed k_w.

The chapter runs Fig. 16 on the small-signal loop (Eq. 14); its claims about Fig. 16 are judged
there (``srm.py``). Here the same comparison on the nonlinear model is looplab's addition (origin
``looplab``). The one source row: the printed k_w = 0.05 is Eq. 13 of Eq. 12, which at any
steady state of Eq. 15 gives ``k_w = 2 (B + T_L / w)`` (2 at Fig. 16's no-load point)."""

from __future__ import annotations

import numpy as np

from ...controllers.fpid import CPID, FPID, FPIDParams, fpid
from ...controllers.fpid import S as FPID_S
from ...engine.mimo import simulate_system
from ...plants.srm import FIG16, SRMNonlinear, SRMNonlinearParams
from ...plants.srm.nonlinear import CALIBRATIONS, KW, OMEGA_OP
from ...report.claims import claim_row, verdict, within_printed
from . import srm as S
from .metrics import load_figures, step_figures
from .replay import replay

REF = FIG16["omega_ref"]
T_LOAD = FIG16["t_load"]
PLANT = "SRM, nonlinear (Eq. 12)"

#: the default calibration, named before anything runs: k_u (the printed slope that ties Eq. 12's
#: scale to the inverter's) at Fig. 16's own no-load operating point (a steady state of Eq. 15);
#: k_w cannot be matched there by any parameter values (module docstring of plants.srm.nonlinear)
DEFAULT = "ku"
DEFAULT_WHY = (
    "Eq. 12 scaled so that Eq. 13's dT/dU_s is the printed k_u = 22.45 N m/V at Fig. 16's no-load "
    "operating point (100 rad/s, T = B w = 100 N m), a steady state of Eq. 15; the printed k_w cannot "
    "hold at any steady state (k_w = 2 (B + T_L/w) >= 2 there), so it is not matched"
)
LABELS = {
    "ku": "nonlinear: k_u at Fig. 16's point",
    "ku-kw": "nonlinear: k_u and k_w at one point (not a steady state)",
}


def _run_one(params: SRMNonlinearParams, fuzzy: bool, backend: str):
    model = SRMNonlinear()
    sc = model.scenario()
    ctrl = FPID() if fuzzy else CPID()
    cp = FPIDParams()
    rec = model.records(params, ctrl, cp, sc)
    return simulate_system(*rec, backend=backend), rec, cp, sc


def run(quick: bool, backend: str) -> dict:
    """C-PID and FPID (the default FPID reading) under each calibration: figures, gains, claims.
    The grid is small (4 runs); ``quick`` runs it whole."""
    rows, traces = [], {}
    for cal in CALIBRATIONS:
        prm = SRMNonlinearParams.calibrated(cal)
        base = None
        for fuzzy in (False, True):
            r, rec, cp, sc = _run_one(prm, fuzzy, backend)
            row = {
                "calibration": cal,
                "reading": LABELS[cal],
                "fpid": fuzzy,
                "controller": "FPID" if fuzzy else "C-PID",
                "status": r.status,
            }
            if r.status == "ok":
                w = r["omega"]
                row.update(step_figures(r.time, w, REF, T_LOAD))
                row.update(load_figures(r.time, w, REF, T_LOAD))
                row["U_s_max"] = float(r["U_s"].max())
                # the share of the last 5 s with the command at a PWM limit (a limit cycle shows here)
                tail = r.time >= FIG16["duration"] - 5.0
                u = r["u_asr"][tail]
                lim = (u <= 1e-9) | (u >= prm.u_max() * (1 - 1e-12))
                row["u_at_limit_pct"] = float(100.0 * np.mean(lim))
                g = None
                if fuzzy:
                    g = replay(
                        fpid(cp, sc.Ts, rec[0]), r, {"Kp": FPID_S.kp, "Ki": FPID_S.ki, "Kd": FPID_S.kd}, backend=backend
                    )
                    k0 = {"Kp": cp.kp0, "Ki": cp.ki0, "Kd": cp.kd0}
                    before = r.time < T_LOAD
                    row["gain_dev"] = {
                        k: float(max(abs(g[k][before][-1] - k0[k]), abs(g[k][-1] - k0[k])) / k0[k]) for k in k0
                    }
                    row["gain_moved"] = {k: float((g[k].max() - g[k].min()) / k0[k]) for k in k0}
                    row["replay_mismatch"] = g["max_command_mismatch"]
                traces[(cal, fuzzy)] = (r, g)
            rows.append(row)
            if not fuzzy:
                base = row
            else:
                assert base is not None  # the C-PID runs first
                row["claims"] = S.claims(row, base)
    return {"rows": rows, "traces": traces}


def claim_rows(res: dict, label_default: str = "default") -> list[dict]:
    """looplab's rows: Fig. 16-17's claims on the nonlinear model, per calibration."""
    out = []
    rows = res["rows"]
    for cal in CALIBRATIONS:
        c = next(r for r in rows if r["calibration"] == cal and not r["fpid"])
        f = next(r for r in rows if r["calibration"] == cal and r["fpid"])
        label = label_default if cal == DEFAULT else LABELS[cal]
        for row in S.claim_rows(f, c, label, origin="looplab", plant=PLANT):
            row["claim"] = "on the nonlinear SRM: " + row["claim"]
            row["variant"] = LABELS[cal]
            if row["key"] == "no_overshoot" and c["status"] == "ok" and S.no_overshoot(c["overshoot_pct"]):
                note = f"the C-PID does not overshoot either ({c['overshoot_pct']:.2f} %): no advantage here"
                row["why"] = "; ".join(x for x in (row["why"], note) if x)
            out.append(row)
    return out


def kw_row(label_default: str = "default") -> dict:
    """The source's k_w = 0.05 (Sect. 6.1) against Eq. 13 of Eq. 12 at Fig. 16's no-load steady
    state. Independent of the assumed geometry and of the calibration: Eq. 12 is C U^2 / w^2, so
    -dT/dw = 2 T / w, and a steady state of Eq. 15 has T = B w + T_L."""
    prm = SRMNonlinearParams()
    s0 = prm.steady_state(0.0, OMEGA_OP)
    s1 = prm.steady_state(FIG16["load"], OMEGA_OP)
    printed = f"{KW:g}"
    ok, tol = within_printed(s0["kw"], printed)
    return claim_row(
        "k_w = 0.05: Eq. 14's speed slope, 'obtained' from Eq. 12 by Eq. 13",
        where="Sect. 4.2 (Eqs. 12-14), 6.1",
        origin="source",
        reading=label_default,
        source_value=printed,
        ours=f"{s0['kw']:.2f} N m s/rad at 100 rad/s, no load ({s1['kw']:.2f} under the 50 N m load)",
        tolerance=f"+-{tol:g} (printed digits)",
        verdict=verdict(ok),
        why=(
            "Eq. 12 is C U_s^2 / w_r^2, so Eq. 13's -dT/dw_r = 2 T / w_r, and a steady state of Eq. 15 has "
            "T = B w_r + T_L: k_w = 2 (B + T_L / w_r) >= 2 B = 2 at any steady state, whatever the "
            "unprinted geometry, voltage and inductances; 0.05 would need T = 2.5 N m at 100 rad/s, "
            "where Eq. 15 needs 100 N m"
        ),
        key="kw_from_eq12",
        plant="SRM (Eqs. 12-14)",
        variant="any calibration",
    )


def fig_characteristics(path, params: SRMNonlinearParams = SRMNonlinearParams()) -> None:
    """The quasi-linear flux-linkage psi(th, i) and torque T(th, i) characteristics of one phase."""
    import matplotlib.pyplot as plt

    p = params
    assert p.i_sat is not None and p.i_lim is not None  # set by the calibration (SRMNonlinearParams.__post_init__)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    i = np.linspace(0, 1.1 * p.i_lim, 300)
    for frac in (0.0, 0.25, 0.5, 0.75, 1.0):
        th = p.theta_1 + frac * p.beta
        axes[0].plot(
            i, 1e3 * p.flux_linkage(th, i), lw=1.1, label=f"theta - theta_1 = {np.degrees(frac * p.beta):.2f} deg"
        )
    axes[0].axvline(p.i_sat, color="k", lw=0.6, ls=":")
    axes[0].set_xlabel("phase current i [A]")
    axes[0].set_ylabel("flux linkage psi [mWb]")
    axes[0].set_title(f"quasi-linear psi(theta, i); knee i_sat = {p.i_sat:.0f} A (dotted)")
    ths = np.linspace(p.theta_1 - 5 * np.pi / 180, p.theta_1 + 2 * p.beta + 5 * np.pi / 180, 600)
    for cur in (0.5 * p.i_sat, p.i_sat, 0.5 * (p.i_sat + p.i_lim), p.i_lim):
        axes[1].plot(np.degrees(ths - p.theta_1), p.phase_torque(ths, cur), lw=1.1, label=f"i = {cur:.0f} A")
    axes[1].axvline(np.degrees(p.theta_on - p.theta_1), color="g", lw=0.6, ls="--", label="theta_on")
    axes[1].axvline(np.degrees(p.theta_off - p.theta_1), color="r", lw=0.6, ls="--", label="theta_off")
    axes[1].set_xlabel("rotor angle theta - theta_1 [deg, mechanical]")
    axes[1].set_ylabel("phase torque T [N m]")
    axes[1].set_title("torque characteristic dW'/dtheta at constant current")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig_speed(res: dict, small_signal: dict, path) -> None:
    """Fig. 16 on the nonlinear SRM, both calibrations, with the small-signal C-PID for reference."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for (cal, fuzzy), (r, _) in res["traces"].items():
        lab = f"{'FPID' if fuzzy else 'C-PID'}, {LABELS[cal]}"
        for ax in axes:
            ax.plot(r.time, r["omega"], lw=1.1, ls="-" if fuzzy else "--", label=lab)
    for lab, r in small_signal.items():
        for ax in axes:
            ax.plot(r.time, r["omega"], lw=0.9, color="0.5", label=lab)
    axes[0].axhline(REF, color="k", lw=0.6, ls=":")
    axes[0].set_xlim(0, FIG16["duration"])
    axes[1].set_xlim(T_LOAD - 0.5, T_LOAD + 5)
    axes[1].set_ylim(REF - 12, REF + 3)
    axes[0].set_title("Fig. 16 on the nonlinear SRM (Eq. 12): 100 rad/s, 50 N m at 10 s")
    axes[1].set_title("the load step (zoom)")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.set_ylabel("speed omega [rad/s]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


__all__ = ["DEFAULT", "DEFAULT_WHY", "LABELS", "claim_rows", "kw_row", "run"]
