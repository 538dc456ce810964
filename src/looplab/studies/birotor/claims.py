"""The claims of the paper's simulation sections (and the experiment claims, shown beside
our simulation), each a predicate on measured numbers, judged by the one rule of
docs/claims.md (:mod:`looplab.report.claims`).

A claim's verdict is never written by hand: :func:`evaluate` runs its predicate on the
measurements of one reading of the paper (the dict that
:func:`looplab.studies.birotor.reproduce.measure` returns) and gives one
:func:`~looplab.report.claims.claim_row` per claim and reading. Each qualitative word of the
text is judged by its margin in :data:`looplab.report.claims.MARGINS` ("unaffected" 5 %,
"about" 20 %, "much" 2x, "significantly" 10 % and 3 standard errors, "very low quality" 5x
the good reference it is contrasted with, "increases with" Spearman 0.9, "stable" no run
diverged); a printed number within its printed digits. The constants below are only those
that are not a qualitative word's margin, each with its reason.

Where the text leaves a reading open, each reading of it is a row (docs/claims.md, sections
2 and 4), the default named here before any run: S12's "very low quality" is read against
the CTC's nominal tracking (the default: the sentence contrasts the PID-FF with the CTC)
and against the PID-FF's own nominal run; S11's "loses its stability" is read by the rule's
margin of "stable" (the default: a run diverged) and as "no longer settles" (a sustained
oscillation, bounded by the saturation, 30 s after the last step).

The experiment claims (E1-E5) are the rig's: the paper measured them on hardware we do not
have, so they are ``not testable`` (docs/claims.md, section 1); our simulation's value is
in the row beside them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from scipy.stats import spearmanr

from ...report.claims import NOISY_STANDARD_ERRORS as RULE_STANDARD_ERRORS
from ...report.claims import NOT_TESTABLE, claim_row, margin, margin_text, printed_tolerance, verdict

# -- constants that are not a qualitative word's margin ---------------------------------------
#: Eq. 24 integrates |e| over 5-85 s: a mean |e| is Eq. 24 over this span
EQ24_SPAN_S = 80.0
#: S1's "good trajectory tracking": the rule's 'good_tracking' margin (docs/claims.md), mean
#: |e| at most 5 % of the trajectory's 40 deg step, i.e. Eq. 24 <= 160 deg s
GOOD_STEP_FRACTION = margin("good_tracking").value
TRAJECTORY_STEP_DEG = 40.0
GOOD_MEAN_ABS_DEG = GOOD_STEP_FRACTION * TRAJECTORY_STEP_DEG
#: the "3 standard errors" of MARGINS["significant"] where the runs are noisy
NOISY_STANDARD_ERRORS = RULE_STANDARD_ERRORS
#: the values the paper states (as printed)
S5_OPTIMUM = "2.25"  # 1/s, Fig. 9, simulation
E1_OPTIMUM = "2.75"  # 1/s, Fig. 9, experiment
RECOVERY_ABOUT_S = 10.0  # "a transition period of about 10 s"
NATURAL_AROUND_HZ = 0.5  # "around 0.5 Hz"
LOSS_ONSET_HZ = (0.75, 0.8)  # "stability loss is occurring around 0.75-0.8 Hz"

#: S12's contrast: what "very low quality" tracking of the PID-FF at tau x 2.5 is measured
#: against. The default, stated before any run: the CTC's nominal tracking, because the
#: sentence contrasts the two controllers ("While the CTC scheme was unaffected ... the
#: PID-FF still remains stable with very low quality trajectory tracking") and
#: docs/claims.md measures "very low quality" against the good tracking it is contrasted with.
S12_CONTRASTS = {
    "vs-ctc-nominal": "the CTC's mean Eq. 24 on the nominal plant (the good tracking the sentence contrasts it with)",
    "vs-own-nominal": "the PID-FF's own mean Eq. 24 on the nominal plant (quality lost to the longer dead time)",
}
S12_DEFAULT_CONTRAST = "vs-ctc-nominal"

#: S11's "loses its stability". The default, stated before any run, is the rule's margin of
#: "stable" (MARGINS["stable"]: no run diverged), negated; the other reading counts a loop
#: that no longer settles (fig16_robustness's settling check: max |e| over 105-115 s at
#: least 5 deg, 10 noise sigmas) as unstable, as a saturated limit cycle is in control terms
S11_READINGS = {
    "diverges": "some run at tau x 2.5 diverged (not 'stable' by the rule's margin)",
    "no-longer-settles": "some run diverged, or max |e| over 105-115 s (30 s after the last step) >= 5 deg",
}
S11_DEFAULT_READING = "diverges"


@dataclass(frozen=True)
class Claim:
    """One published claim and the predicate that checks it.

    ``variant`` names the claim's own reading where the text leaves one open (S11's
    "loses stability", S12's contrast), None where it leaves none; ``default`` marks the
    variant the headline counts."""

    id: str
    claim: str
    where: str  # where in the paper
    source_value: str  # what the paper states, as printed
    kind: str  # "simulation", "experiment" (the rig's; beside our simulation) or "model"
    criterion: str  # what is measured
    tolerance: str  # the margin (margin_text) or the printed digits' half unit
    check: Callable[[dict], tuple[str, bool | None, str]]  # measurements -> (ours, ok, why)
    variant: str | None = None
    default: bool = True


def reading_of(paper_reading: str, claim: Claim) -> str:
    """The row's reading: the paper's reading, with the claim's variant where it is not the
    default one (``"delay/consistent; S12 vs-own-nominal"``)."""
    return paper_reading if claim.default else f"{paper_reading}; {claim.id} {claim.variant}"


def _f(x, nd=1):
    return "n/a" if x is None else (f"{x:.{nd}f}" if math.isfinite(x) else str(x))


def _pct(x):
    return f"{100 * x:+.0f} %"


# -- predicates --------------------------------------------------------------------------
def _good_tracking(m):
    bound = GOOD_MEAN_ABS_DEG * EQ24_SPAN_S
    parts, ok = [], True
    for r in m["fig09"]["rows"]:
        if r["n_diverged"] or r["mean"] is None:
            parts.append(f"{r['lambda']:g}: {r['n_diverged']}/{r['n']} diverged")
            ok = False
        else:
            parts.append(f"{r['lambda']:g}: {r['mean']:.0f}")
            ok &= r["mean"] <= bound
    why = "" if ok else f"some Lambda above {bound:.0f} deg s or diverged"
    return "Eq. 24 mean [deg s] per Lambda: " + ", ".join(parts), ok, why


def _fluctuating(m):
    x = margin("much").value
    ratios = [r["fluctuation_ratio"] for r in m["fig08"]["rows"]]
    if any(r is None for r in ratios):
        return "a run diverged", False, "a run diverged, no ratio"
    ok = min(ratios) >= x
    return (
        f"TV(u) / TV(u, noise-free) = {min(ratios):.0f} ... {max(ratios):.0f}",
        ok,
        "" if ok else f"ratio {min(ratios):.2f} below {x:g}",
    )


def _monotone(key, label):
    rho_min = margin("monotone").value

    def check(m):
        rows = m["fig08"]["rows"]
        vals = [r[key] for r in rows]
        if any(v is None for v in vals):
            return "a run diverged", False, "a run diverged"
        rho = float(spearmanr([r["lambda"] for r in rows], vals).statistic)
        ok = rho >= rho_min and vals[-1] > vals[0]
        fmt = (lambda v: f"{100 * v:.1f} %") if key == "sat_fraction" else (lambda v: f"{v:.2f} s")
        return (
            f"{label} {fmt(vals[0])} (Lambda {rows[0]['lambda']:g}) -> {fmt(vals[-1])} "
            f"(Lambda {rows[-1]['lambda']:g}); Spearman rho = {rho:.2f}",
            ok,
            "" if ok else f"rho {rho:.2f} below {rho_min:g} or last not beyond first",
        )

    return check


def _optimum(printed):
    tol = printed_tolerance(printed)
    target = float(printed)

    def check(m):
        f9 = m["fig09"]
        best = f9["best_lambda"]
        rk = ", ".join(f"{x:g}" for x in f9["ranking"])
        sep = {True: "clearly ahead of", False: "within 2 standard errors of", None: "vs"}[f9["separated"]]
        txt = f"best {best} 1/s ({sep} runner-up {f9['runner_up']}); ranking {rk}; {f9['seeds']} seeds"
        ok = best is not None and abs(best - target) <= tol * (1 + 1e-12)
        return txt, ok, "" if ok else f"best Lambda is {best}, not {printed}"

    return check


def _about(value):
    """'about value': the range of MARGINS['about'] around it."""
    a = margin("about").value
    return value * (1 - a), value * (1 + a)


def _recovery(duration):
    lo, hi = _about(RECOVERY_ABOUT_S)

    def check(m):
        c = next(c for c in m["fig12"]["cases"] if abs(c["duration_s"] - duration) < 1e-9)
        on, off = c["recovery_onset_s"], c["recovery_removal_s"]
        if on is None or off is None:
            return f"run {c['status']}", False, "a run diverged"
        ok = lo <= on <= hi and lo <= off <= hi
        txt = (
            f"after onset {_f(on)} s, after removal {_f(off)} s (peak deviation "
            f"{_f(c['peak_deviation_deg'])} deg, threshold {m['fig12']['threshold_deg']:g} deg)"
        )
        bad = [n for n, v in (("onset", on), ("removal", off)) if not lo <= v <= hi]
        return txt, ok, "" if ok else f"{' and '.join(bad)} outside {lo:g}-{hi:g} s"

    return check


def _cases(m, prefixes):
    return [c for c in m["fig16"]["cases"] if any(c["case"].startswith(p) for p in prefixes)]


def _ctc_unaffected(m):
    rel_max = margin("unaffected").value
    bad, parts = [], []
    for c in _cases(m, ("theta", "d ", "tau +", "tau -", "static")):
        s = c["ctc"]
        if s["n_diverged"] or s["rel_change"] is None:
            parts.append(f"{c['case']}: {s['n_diverged']} diverged")
            bad.append(c["case"])
            continue
        parts.append(f"{c['case']}: {_pct(s['rel_change'])}")
        if abs(s["rel_change"]) > rel_max:
            bad.append(c["case"])
    ok = not bad
    return (
        "change of mean Eq. 24 vs nominal: " + ", ".join(parts),
        ok,
        "" if ok else f"beyond +-{100 * rel_max:g} %: {', '.join(bad)}",
    )


def _pid_sensitive(par):
    rel_min = margin("significant").value

    def check(m):
        parts, hits = [], []
        for c in _cases(m, (par,)):
            s = c["pid-ff"]
            if s["n_diverged"]:
                parts.append(f"{c['case']}: {s['n_diverged']}/{s['n']} diverged")
                hits.append(c["case"])
                continue
            parts.append(f"{c['case']}: {_pct(s['rel_change'])} (z = {s['z']:.0f})")
            if abs(s["rel_change"]) >= rel_min and abs(s["z"]) > NOISY_STANDARD_ERRORS:
                hits.append(c["case"])
        ok = bool(hits)
        why = "" if ok else f"no case with |change| >= {100 * rel_min:g} % and beyond {NOISY_STANDARD_ERRORS:g} s.e."
        return "PID-FF change vs nominal: " + ", ".join(parts), ok, why

    return check


def _settle(m, case_prefix, ctrl):
    return next(s for s in m["fig16"]["settling"] if s["case"].startswith(case_prefix) and s["controller"] == ctrl)


def _settle_text(s):
    if s["late_max_e_n_diverged"]:
        return f"{s['late_max_e_n_diverged']}/{s['late_max_e_n']} runs diverged to 115 s"
    return f"no run diverged to 115 s; max |e| over 105-115 s = {_f(s['late_max_e_mean'])} deg"


def _diverged(m, ctrl):
    """Runs of ``ctrl`` at tau x 2.5 that left the plant's bounds (the Fig. 16 runs to 85 s
    and the settling runs to 115 s), and the text that says so."""
    case = _cases(m, ("tau x",))[0][ctrl]
    s = _settle(m, "tau x", ctrl)
    n = case["n_diverged"] + s["late_max_e_n_diverged"]
    txt = f"{case['n_diverged']}/{case['n']} runs diverged to 85 s; {_settle_text(s)}"
    return n, txt


def _ctc_unstable(variant):
    def check(m):
        # "loses its stability": not "stable" by MARGINS["stable"] (a run diverged); under
        # "no-longer-settles" also a loop still oscillating 30 s after the last step
        n, txt = _diverged(m, "ctc")
        if variant == "diverges":
            ok = n > 0
            return txt, ok, "" if ok else "no CTC run diverged at tau x 2.5 (bounded: 'stable' by the rule's margin)"
        s = _settle(m, "tau x", "ctc")
        ok = n > 0 or not s["stable"]
        return txt, ok, "" if ok else "the CTC settles at tau x 2.5"

    return check


def _pid_stable_poor(contrast):
    x_min = margin("very_low_quality").value

    def check(m):
        # "still remains stable with very low quality trajectory tracking": stable (no run
        # diverged) and the Eq. 24 at tau x 2.5 at least x_min times the reference of the
        # contrast (S12_CONTRASTS)
        n, txt = _diverged(m, "pid-ff")
        case = _cases(m, ("tau x",))[0]["pid-ff"]
        nom = _cases(m, ("nominal",))[0]
        ref = nom["ctc"] if contrast == "vs-ctc-nominal" else nom["pid-ff"]
        who = "the CTC's" if contrast == "vs-ctc-nominal" else "the PID-FF's own"
        stable = n == 0
        usable = stable and case["mean"] and ref["mean"] and not ref["n_diverged"]
        x = case["mean"] / ref["mean"] if usable else None
        poor = x is not None and x >= x_min
        why = []
        if not stable:
            why.append("PID-FF diverges at tau x 2.5")
        if stable and x is None:
            why.append(f"no reference: {who} nominal runs diverged")
        elif stable and not poor:
            why.append(f"Eq. 24 at tau x 2.5 is x {_f(x, 2)} {who} nominal, below x {x_min:g}")
        ours = (
            f"{txt}; Eq. 24 = {_f(case['mean'], 0)} deg s vs {_f(ref['mean'], 0)} deg s, {who} nominal (x {_f(x, 2)})"
        )
        return ours, stable and poor, "; ".join(why)

    return check


def _much_less_accurate(m):
    x_min = margin("much").value
    nom = _cases(m, ("nominal",))[0]
    a, b = nom["ctc"], nom["pid-ff"]
    if a["mean"] is None or b["mean"] is None or a["n_diverged"] or b["n_diverged"]:
        return f"CTC {a['n_diverged']} / PID-FF {b['n_diverged']} runs diverged", False, "a run diverged"
    x = b["mean"] / a["mean"]
    ok = x >= x_min
    return (
        f"Eq. 24: PID-FF {b['mean']:.0f} vs CTC {a['mean']:.0f} deg s (x {x:.1f}; {m['fig16']['seeds']} seeds)",
        ok,
        "" if ok else f"ratio {x:.2f} below {x_min:g}",
    )


def _overshoots(m):
    # "a considerable amount of over- or undershoots": MARGINS["significant"] on the
    # overshoot itself (a relative difference from the new level, as a fraction of the
    # step), beyond 3 standard errors over the seeds where a standard error is measured
    rel_min = margin("significant").value
    f = m["fig15"]
    p, c = f["pid-ff"]["overshoot_rel_mean"], f["ctc"]["overshoot_rel_mean"]
    if p is None or c is None:
        return "a run diverged", False, "a run diverged"
    sem = f["pid-ff"].get("overshoot_rel_sem")
    z_ok = sem is None or sem == 0 or p / sem > NOISY_STANDARD_ERRORS
    ok = p >= rel_min and z_ok
    se_txt = "" if sem is None else f" (s.e. {100 * sem:.1f} %)"
    return (
        f"mean overshoot: PID-FF {100 * p:.0f} %{se_txt} vs CTC {100 * c:.0f} % of the step ({f['seeds']} seeds)",
        ok,
        "" if ok else f"below {100 * rel_min:g} % of the step or within {NOISY_STANDARD_ERRORS:g} s.e.",
    )


def _not_testable(reason):
    def check(m):
        return reason, None, reason

    return check


def _natural(m):
    f = m["free"]["measured_hz"]
    lo, hi = _about(NATURAL_AROUND_HZ)
    ok = f is not None and lo <= f <= hi
    return (
        f"free oscillation {_f(f, 3)} Hz (linearised {m['free']['linearised_hz']:.3f} Hz)",
        ok,
        "" if ok else f"outside {lo:g}-{hi:g} Hz",
    )


def _experiment(inner):
    """An experiment claim: ``not testable`` (the rig's hardware), our simulation's value beside it."""

    def check(m):
        txt, ok, why = inner(m)
        said = {True: "agrees with", False: "differs from", None: "cannot be compared with"}[ok]
        note = f"measured on the rig, which we do not have; our simulation {said} it" + (f" ({why})" if why else "")
        return txt, None, note

    return check


def _chirp_band(lo_hz, stated):
    def check(m):
        sw = next(s for s in m["fig11"]["sweeps"] if abs(s["f1"] - 0.8) < 1e-9)
        band = next(b for b in sw["paper_bands"] if abs(b["band_hz"][0] - lo_hz) < 1e-9)
        short = next((s for s in m["fig11"]["sweeps"] if abs(s["f1"] - 0.57) < 1e-9), None)
        extra = ""
        if short is not None:
            sb = next((b for b in short["paper_bands"] if abs(b["band_hz"][0] - lo_hz) < 1e-9), None)
            if sb is not None:
                extra = f"; 0.57 Hz sweep: {sb['class']} ({_f(sb['rms_error'])} deg)"
        ok = band["class"] == stated
        return (
            f"simulated: {band['class']} (RMS {_f(band['rms_error'])}, max {_f(band['max_abs_error'])} deg){extra}",
            ok,
            "" if ok else f"simulated {band['class']}",
        )

    return check


def _loss_onset(m):
    sw = next(s for s in m["fig11"]["sweeps"] if abs(s["f1"] - 0.8) < 1e-9)
    f = sw["loss_onset_hz"]
    lo, hi = _about(LOSS_ONSET_HZ[0])[0], _about(LOSS_ONSET_HZ[1])[1]
    ok = f is not None and lo <= f <= hi
    txt = "simulated: no stability loss up to 0.8 Hz" if f is None else f"simulated: stability loss from {f:.3f} Hz"
    if sw["status"] != "ok":
        txt += f" (diverged at {sw['f_stop']:.3f} Hz)"
    return txt, ok, "" if ok else f"onset not within {lo:g}-{hi:g} Hz"


_bound = f"{GOOD_MEAN_ABS_DEG * EQ24_SPAN_S:.0f}"
_GOOD_TOL = (
    f"'good tracking': mean |e| <= {100 * GOOD_STEP_FRACTION:g} % of the "
    f"{TRAJECTORY_STEP_DEG:g} deg step (Eq. 24 <= {_bound} deg s), no run diverged"
)
_EXPERIMENT_TOL = "none: an experiment on the rig (docs/claims.md section 1: hardware we do not have)"
_S12_WHERE, _S12_TEXT = "Sec. 4, Fig. 16", "PID-FF stays stable at tau = 0.2 s, with very low quality tracking"


def _s12(contrast: str) -> Claim:
    return Claim(
        "S12",
        _S12_TEXT,
        _S12_WHERE,
        "still remains stable with very low quality trajectory tracking",
        "simulation",
        f"at tau x 2.5 no run diverges, and the PID-FF's mean Eq. 24 is at least "
        f"{margin('very_low_quality').value:g} x {S12_CONTRASTS[contrast]}",
        f"{margin_text('very_low_quality')}; {margin_text('stable')}",
        _pid_stable_poor(contrast),
        variant=contrast,
        default=contrast == S12_DEFAULT_CONTRAST,
    )


def _s11(variant: str) -> Claim:
    return Claim(
        "S11",
        "CTC loses stability when tau is 2.5 x 0.08 = 0.2 s",
        "Sec. 4, Fig. 16",
        "loses its stability when dead-time is increased by factor 2.5",
        "simulation",
        f"CTC at tau x 2.5: {S11_READINGS[variant]} (Fig. 16 runs to 85 s, settling runs to 115 s)",
        f"not {margin_text('stable')}"
        if variant == "diverges"
        else "not settled: max |e| over 105-115 s >= 5 deg (10 noise sigmas; looplab's settling check), or diverged",
        _ctc_unstable(variant),
        variant=variant,
        default=variant == S11_DEFAULT_READING,
    )


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "S1",
        "Good trajectory tracking for all six Lambda values",
        "Sec. 4, Fig. 8",
        "good quality trajectory tracking",
        "simulation",
        "mean Eq. 24 of every Lambda, Fig. 9 Monte Carlo",
        _GOOD_TOL,
        _good_tracking,
    ),
    Claim(
        "S2",
        "u(t) is highly fluctuating for all Lambda",
        "Sec. 4, Fig. 8",
        "highly fluctuating control signals for all scenarios",
        "simulation",
        "total variation of u against that of the noise-free run, every Lambda",
        f"{margin_text('much')} (the closest key for 'highly')",
        _fluctuating,
    ),
    Claim(
        "S3",
        "The fluctuation of u grows with Lambda",
        "Sec. 4, Fig. 8",
        "as Lambda increases, fluctuations become more and more significant",
        "simulation",
        "Spearman rho(Lambda, TV(u)), TV(3.0) against TV(1.75)",
        margin_text("monotone"),
        _monotone("tv_u", "TV(u)"),
    ),
    Claim(
        "S4",
        "u saturates more often as Lambda grows",
        "Sec. 4, Fig. 8",
        "u(t) more likely tending to saturate",
        "simulation",
        "Spearman rho(Lambda, saturated fraction), sat(3.0) against sat(1.75)",
        margin_text("monotone"),
        _monotone("sat_fraction", "saturated"),
    ),
    Claim(
        "S5",
        "The optimal Lambda by Eq. 24 is 2.25 1/s in simulation",
        "Sec. 4, Fig. 9",
        S5_OPTIMUM,
        "simulation",
        "the Lambda of the lowest mean Eq. 24 over the seeds (no diverged run), grid 1.75-3.0",
        f"+-{printed_tolerance(S5_OPTIMUM):g} 1/s (printed digits)",
        _optimum(S5_OPTIMUM),
    ),
    Claim(
        "S6",
        "About 10 s to recover after onset and after removal of a 10 s disturbance (1/3 max torque)",
        "Sec. 4, Fig. 12",
        "about 10 s",
        "simulation",
        "recovery after onset and after removal: deviation from the undisturbed run below the threshold",
        f"{margin_text('about')}: {_about(RECOVERY_ABOUT_S)[0]:g}-{_about(RECOVERY_ABOUT_S)[1]:g} s",
        _recovery(10.0),
    ),
    Claim(
        "S7",
        "About 10 s to recover after onset and after removal of a 1 s disturbance",
        "Sec. 4, Fig. 12",
        "about 10 s",
        "simulation",
        "recovery after onset and after removal",
        f"{margin_text('about')}: {_about(RECOVERY_ABOUT_S)[0]:g}-{_about(RECOVERY_ABOUT_S)[1]:g} s",
        _recovery(1.0),
    ),
    Claim(
        "S8",
        "CTC is unaffected by +-25 % in Theta, d, tau and the static set",
        "Sec. 4, Fig. 16",
        "unaffected by all types of investigated model alternations",
        "simulation",
        "change of the CTC's mean Eq. 24 against the nominal plant, each of the 8 cases",
        margin_text("unaffected") + "; no run diverged",
        _ctc_unaffected,
    ),
    Claim(
        "S9",
        "PID-FF behaves significantly differently when Theta changes by +-25 %",
        "Sec. 4, Fig. 16",
        "significantly different ... when the inertial parameters were changed",
        "simulation",
        "change of the PID-FF's mean Eq. 24, Theta +25 % or -25 % (a diverged run counts as different)",
        margin_text("significant"),
        _pid_sensitive("theta"),
    ),
    Claim(
        "S10",
        "PID-FF behaves significantly differently when the static set changes by +-25 %",
        "Sec. 4, Fig. 16",
        "significantly different ... when the static parameters were changed",
        "simulation",
        "change of the PID-FF's mean Eq. 24, static +25 % or -25 % (a diverged run counts as different)",
        margin_text("significant"),
        _pid_sensitive("static"),
    ),
    _s11("diverges"),
    _s11("no-longer-settles"),
    _s12("vs-ctc-nominal"),
    _s12("vs-own-nominal"),
    Claim(
        "S13",
        "PID-FF tracking is much less accurate than CTC",
        "Sec. 4, Fig. 15",
        "much less accurate relative to the CTC results",
        "simulation",
        "mean Eq. 24 of PID-FF against that of CTC (Lambda 2.25), nominal plant",
        margin_text("much"),
        _much_less_accurate,
    ),
    Claim(
        "S14",
        "PID-FF reaches the constant sections with considerable over- or undershoots",
        "Sec. 4, Fig. 15",
        "a considerable amount of over- or undershoots",
        "simulation",
        "mean over- or undershoot at the trajectory's steps, as a fraction of the step",
        margin_text("significant"),
        _overshoots,
    ),
    Claim(
        "S15",
        "A less aggressive PID set removes the peaks but settles in 7-8 s",
        "Sec. 4, text on Fig. 15",
        "7-8 s",
        "simulation",
        "needs the less aggressive gains",
        "+-0.5 s (printed digits)",
        _not_testable("the paper gives no gains for that set (birotor-compare tests it on a grid of looplab's)"),
    ),
    Claim(
        "M1",
        "The free (uncontrolled) natural frequency is around 0.5 Hz",
        "Sec. 4, text on Fig. 11",
        "around 0.5 Hz",
        "model",
        "free oscillation of the model (u = 0, no noise)",
        f"{margin_text('about')}: {_about(NATURAL_AROUND_HZ)[0]:g}-{_about(NATURAL_AROUND_HZ)[1]:g} Hz",
        _natural,
    ),
    Claim(
        "E1",
        "The optimal Lambda in the experiment is 2.75 1/s",
        "Sec. 4, Fig. 9 (experiment)",
        E1_OPTIMUM,
        "experiment",
        "our simulation's best Lambda, beside the rig's",
        _EXPERIMENT_TOL,
        _experiment(_optimum(E1_OPTIMUM)),
    ),
    Claim(
        "E2",
        "Chirp (Lambda 2.75): almost perfect tracking up to 0.3 Hz",
        "Sec. 4, Fig. 11 (experiment)",
        "almost perfect up to 0.3 Hz",
        "experiment",
        "class of the 0.001-0.3 Hz band (RMS <= 5 % of 30 deg) in the simulated 0.8 Hz sweep",
        _EXPERIMENT_TOL,
        _experiment(_chirp_band(0.001, "almost perfect")),
    ),
    Claim(
        "E3",
        "Chirp: still acceptable up to 0.45 Hz",
        "Sec. 4, Fig. 11 (experiment)",
        "acceptable up to 0.45 Hz",
        "experiment",
        "class of the 0.3-0.45 Hz band (5 % < RMS <= 15 % of 30 deg), simulated",
        _EXPERIMENT_TOL,
        _experiment(_chirp_band(0.3, "acceptable")),
    ),
    Claim(
        "E4",
        "Chirp: low-grade fidelity from 0.45 to 0.65-0.7 Hz",
        "Sec. 4, Fig. 11 (experiment)",
        "low-grade from 0.45 to 0.65-0.7 Hz",
        "experiment",
        "class of the 0.45-0.65 Hz band (RMS > 15 % of 30 deg, bounded), simulated",
        _EXPERIMENT_TOL,
        _experiment(_chirp_band(0.45, "low-grade")),
    ),
    Claim(
        "E5",
        "Chirp: stability loss around 0.75-0.8 Hz",
        "Sec. 4, Fig. 11 (experiment)",
        "around 0.75-0.8 Hz",
        "experiment",
        "first 0.025 Hz bin with |e| >= 30 deg or divergence, simulated",
        _EXPERIMENT_TOL,
        _experiment(_loss_onset),
    ),
)


def evaluate(measurements: dict[str, dict]) -> list[dict]:
    """Every claim under every reading: ``measurements`` maps a reading of the paper to its
    measurements.

    Returns one :func:`~looplab.report.claims.claim_row` per claim and reading (S11 and S12
    twice, once per variant), in the order of :data:`CLAIMS` within each reading. Besides the
    rule's fields a row has ``id``, ``kind``, ``criterion``, ``paper_reading`` (the reading of
    the paper it was measured under) and ``variant`` (S11's, S12's, else None).
    """
    out = []
    for paper_reading, m in measurements.items():
        for c in CLAIMS:
            try:
                ours, ok, why = c.check(m)
            except (KeyError, StopIteration, TypeError, IndexError) as exc:  # a study missing for this reading
                ours, ok, why = f"not measured ({type(exc).__name__}: {exc})", None, "not measured"
            out.append(
                claim_row(
                    c.claim,
                    where=c.where,
                    origin="source",
                    reading=reading_of(paper_reading, c),
                    source_value=c.source_value,
                    ours=ours,
                    tolerance=c.tolerance,
                    verdict=verdict(ok) if ok is not None else NOT_TESTABLE,
                    why=why,
                    id=c.id,
                    kind=c.kind,
                    criterion=c.criterion,
                    paper_reading=paper_reading,
                    variant=c.variant,
                )
            )
    return out
