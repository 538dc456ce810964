"""The chapter's claims under the one rule (docs/claims.md, :mod:`looplab.report.claims`).

Two kinds of rows, every one built by :func:`~looplab.report.claims.claim_row`:

* **Table 2's printed numbers** (:func:`table2_claims`). A printed number is reproduced when
  ours rounds to it (half a unit of its last digit). The optimal settings get more: the
  chapter stops Powell's search at ``||p^j - p^(j-1)|| < eps = 0.01`` (Eq. 23), so a printed
  optimum is only fixed to that step; its tolerance is ``eps`` plus the printed half unit.
  The QDR settings come from a rule with no search: printed digits only.
* **Sect. 4.2's qualitative sentences** (:func:`check_claims`), each a predicate on the
  measured numbers with the margin of its word from :data:`~looplab.report.claims.MARGINS`
  ("very small" -> ``slight``, "do not depend" -> ``unaffected``, "very poor" ->
  ``very_low_quality``, "close to" / "very similar" -> ``about``). A plain comparative
  ("worse", "less robust") has no word in the table: it is judged in its direction only.

Every number is an exact computation (discrete Lyapunov equations, no Monte Carlo), so no
row needs a noise band. Each row keeps ``id``, ``holds``, ``note`` (= ``why``) and
``evidence`` (every number the predicate read) beside the rule's fields.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...report.claims import (
    NOT_REPRODUCED,
    NOT_RUN_QUICK,
    REPRODUCED,
    claim_row,
    margin,
    margin_text,
    printed_tolerance,
    verdict,
    within_printed,
)

#: the one reading the chapter is judged under, named before anything runs. The lost and
#: ambiguous parts are read as docs/ch06.md says (the state-space blocks rebuilt, Butterworth
#: of order 2, Table 2 on the wide-band K_n^1 at std{n} = 1, the sampled std{y_i} of Eq. 24,
#: the mixed noise as the sum of two equal-variance parts): the readings that give Table 2's
#: std{y_i} and its optimum; no claim is judged under another one
DEFAULT_READING = "default"

#: the chapter's own stop of Powell's search, Eq. 23 (||p^j - p^(j-1)|| < eps)
POWELL_EPS = 0.01

#: the margins of the words (one per word, docs/claims.md)
SMALL_GAIN = margin("slight").value  # "very small improvement": more than 0, less than 10 %
SAME_U = margin("unaffected").value  # "do not depend on the type of filter": each within 5 % of the reference
CLOSE = margin("about").value  # "close to the LQG benchmark", "very similar": within 20 %
POOR = margin("very_low_quality").value  # "very poor": an error measure >= 5 x the good reference

#: a plain comparative has no word in docs/claims.md: judged in its direction only
DIRECTION = "plain comparative ('{word}'; no qualifying word, not in docs/claims.md): strictly in the stated direction"

FILTER_NAMES = {"none": "PID", "butterworth": "PID;B", "kalman": "PID;K"}
HALF_NAMES = {"rule": "QDR", "optimal": "optimal"}
SECT = "Sect. 4.2"


def _get(df, setting, h, filt, ctrl, col="std_y"):
    sel = df[(df.setting == setting) & np.isclose(df.h, h) & (df["filter"] == filt) & (df.controller == ctrl)]
    return float(sel[col].iloc[0]) if len(sel) else None


def _row(cid, claim, where, source_value, ours, tolerance, ok, why, predicate, evidence, every_h=None):
    """A row; ``every_h`` (the periods judged) for a claim 'at every h' judged on a shortened grid:
    a failure there is a counterexample, a pass needs the full grid (``not run (--quick)``)."""
    v = verdict(ok)
    if every_h is not None and ok:
        v = NOT_RUN_QUICK
        why += f" [quick grid: holds at h = {', '.join(f'{h:g}' for h in every_h)}; 'at every h' needs the full grid]"
    return claim_row(
        claim,
        where=where,
        origin="source",
        reading=DEFAULT_READING,
        source_value=source_value,
        ours=ours,
        tolerance=tolerance,
        verdict=v,
        why=why,
        id=cid,
        predicate=predicate,
        holds=v == REPRODUCED,
        note=why,
        evidence=evidence,
    )


# -- Table 2 ---------------------------------------------------------------------------------
def table2_tolerance(half: str, key: str, printed: str) -> tuple[float, str]:
    """``(tolerance, text)`` of one Table 2 cell: the printed half unit, plus the chapter's
    Powell stop for the optimal settings."""
    half_unit = printed_tolerance(printed)
    if half == "optimal" and key != "std_y":
        return POWELL_EPS + half_unit, (
            f"+-{POWELL_EPS + half_unit:.5g} (the chapter's Powell stop eps = {POWELL_EPS:g}, Eq. 23, "
            f"+ {half_unit:g} printed digits)"
        )
    return half_unit, f"+-{half_unit:g} (printed digits)"


def table2_claims(rows: list[dict]) -> list[dict]:
    """One row per printed cell of Table 2 (24): our setting or std{y_i} against the printed
    one, within the tolerance of :func:`table2_tolerance`. ``rows``: :func:`.cases.table2`."""
    from .cases import KEYS, TABLE2_TEXT

    out = []
    for r in rows:
        f = r["filter"]
        for half in ("rule", "optimal"):
            for key in (*KEYS, "std_y"):
                printed = TABLE2_TEXT[f][half][key]
                ours = float(r[half][key])
                tol, text = table2_tolerance(half, key, printed)
                extra = tol - printed_tolerance(printed)
                ok, _ = within_printed(ours, printed, extra)
                src = float(printed)
                diff = ours - src
                if ok:
                    why = (
                        f"{ours:.5g} rounds to {printed}" if extra == 0 else f"{ours:.5g} is {diff:+.4g} from {printed}"
                    )
                else:
                    why = f"{ours:.5g} is {diff:+.4g} ({diff / src:+.2%}) from {printed}, outside +-{tol:.5g}"
                if half == "optimal" and key != "std_y":
                    at_printed = r["at_printed_settings"][half]["std_y"]
                    why += (
                        f"; std{{y_i}} is {r[half]['std_y']:.5f} at ours and {at_printed:.5f} at the printed settings"
                    )
                    if not ok and f == "butterworth":
                        why += " (a flat optimum: the printed point is as good as ours, but further than the stop)"
                if half == "rule" and key != "std_y" and not ok:
                    why += "; the two-point fit is exact here (a test checks it against the analytic step response): cause not found"
                quantity = "std{y_i}" if key == "std_y" else key
                out.append(
                    _row(
                        f"table2-{f}-{half}-{key}",
                        f"Table 2, {FILTER_NAMES[f]} {HALF_NAMES[half]} {quantity}",
                        "Table 2 (std{n} = 1, h = 0.2)",
                        printed,
                        ours,
                        text,
                        ok,
                        why,
                        f"|ours - {printed}| <= {tol:.5g}",
                        {
                            "filter": f,
                            "half": half,
                            "quantity": key,
                            "printed": printed,
                            "ours": ours,
                            "rel_diff": diff / src,
                        },
                    )
                )
    return out


# -- Sect. 4.2 --------------------------------------------------------------------------------
def _worse(df, setting, hs, ctrls, filters):
    ev = []
    for h in hs:
        for c in ctrls:
            a = _get(df, setting, h, "none", c)
            for f in filters:
                b = _get(df, setting, h, f, c)
                if a is None or b is None:
                    continue
                ev.append({"h": h, "controller": c, "filter": f, "std_y_none": a, "std_y_filter": b, "worse": b > a})
    bad = [e for e in ev if not e["worse"]]
    rel = [(e["std_y_filter"] - e["std_y_none"]) / e["std_y_none"] for e in ev]
    return ev, bad, rel


def check_claims(
    df: pd.DataFrame, robustness: dict | None = None, h_table: float = 0.2, complete: bool = True
) -> list[dict]:
    """The rows of Sect. 4.2's sentences that the sweep ``df`` (and the modulus margins
    ``robustness``) can judge. ``complete=False``: ``df`` is a shortened grid of periods (the
    quick mode), so a claim 'at every h' that holds on it is ``not run (--quick)``."""
    hs = sorted(df.h.unique())
    every = None if complete else hs
    settings = set(df.setting)
    out = []
    # 1. noiseless: every controller worse with the Butterworth filter, at every h
    if "noiseless" in settings:
        ev, bad, rel = _worse(df, "noiseless", hs, ("rule", "optimal", "lqg"), ("butterworth",))
        ok = bool(ev) and not bad
        why = (
            f"worse at all {len(ev)} points, by {min(rel):+.1%} to {max(rel):+.1%}"
            if ok
            else "; ".join(f"not worse at h={e['h']:g} ({e['controller']})" for e in bad)
        )
        out.append(
            _row(
                "filters-hurt-noiseless",
                "all control systems behave worse when the anti-aliasing filter is used in the noiseless case",
                f"{SECT}, Fig. 6",
                "worse with the filter",
                f"std{{y}} {min(rel):+.1%} to {max(rel):+.1%} with the filter",
                DIRECTION.format(word="worse"),
                ok,
                why,
                "std{n} = 0: std{y} with Butterworth > without, for QDR PID, optimal PID and LQG at every h",
                ev,
                every,
            )
        )
    # 2. small noise and PID: both filters hurt
    if "negligible" in settings:
        ev, bad, rel = _worse(df, "negligible", hs, ("rule", "optimal"), ("butterworth", "kalman"))
        ok = bool(ev) and not bad
        why = (
            f"worse at all {len(ev)} points"
            if ok
            else "; ".join(
                f"fails at h={e['h']:g} ({e['controller']}, {e['filter']}: "
                f"{e['std_y_filter']:.4f} vs {e['std_y_none']:.4f})"
                for e in bad
            )
            + f"; worse at the other {len(ev) - len(bad)} of {len(ev)} points"
        )
        out.append(
            _row(
                "filters-hurt-small-noise-pid",
                "this is also true in the case of small noise level and PID controllers",
                f"{SECT}, Fig. 9",
                "worse with either filter",
                f"worse at {len(ev) - len(bad)} of {len(ev)} points",
                DIRECTION.format(word="worse"),
                ok,
                why,
                "std{n} = 0.01: std{y} of QDR and optimal PID with either filter > without, at every h",
                ev,
                every,
            )
        )
    if "wide" in settings:
        out += _wide_claims(df, hs, h_table, every)
    # 6. optimal PID without filter close to LQG, at h = 0.2 for each noise type
    ev = []
    for s in ("wide", "mixed", "narrow"):
        if s in settings:
            o, lq = _get(df, s, h_table, "none", "optimal"), _get(df, s, h_table, "none", "lqg")
            if o is not None and lq is not None:
                ev.append({"noise": s, "std_y_optimal_pid": o, "std_y_lqg": lq, "ratio": o / lq})
    if ev:
        ok = all(abs(e["ratio"] - 1) <= CLOSE for e in ev)
        worst = max(ev, key=lambda e: e["ratio"])
        out.append(
            _row(
                "optimal-pid-close-to-lqg",
                "even at large noise level very good results close to the LQG benchmark can be obtained without any "
                "analog filter",
                f"{SECT}, Fig. 7",
                "close to the LQG benchmark",
                "std{y} ratio " + ", ".join(f"{e['noise']} {e['ratio']:.3f}" for e in ev),
                margin_text("about"),
                ok,
                f"largest ratio {worst['ratio']:.3f} ({worst['noise']} noise)"
                + ("" if ok else f", beyond {1 + CLOSE:.2f}"),
                f"h = {h_table:g}, std{{n}} = 1, no filter: optimal-PID std{{y}} within {CLOSE:.0%} of LQG std{{y}}, "
                "for each noise type",
                ev,
            )
        )
    if robustness:
        out.append(_robustness_claim(robustness, h_table))
    return out


def _wide_claims(df, hs, h_table, every=None):
    out = []
    # 3. "Very small improvement is attained in MV LQG system at very high noise level and longer
    # sampling periods": at the longer periods (h above the Table 2 period) an improvement that is
    # there (> 0) and very small ('slight': < 10 %); at the shorter ones no more than that either
    ev = []
    for h in hs:
        a, b = _get(df, "wide", h, "none", "lqg"), _get(df, "wide", h, "kalman", "lqg")
        ev.append({"h": h, "std_y_none": a, "std_y_kalman": b, "improvement": (a - b) / a})
    short = [e for e in ev if e["h"] <= h_table + 1e-9]
    long = [e for e in ev if e["h"] > h_table + 1e-9]
    imp = [e["improvement"] for e in ev]
    short_ok = all(e["improvement"] < SMALL_GAIN for e in short)
    long_ok = bool(long) and all(0.0 < e["improvement"] < SMALL_GAIN for e in long)
    too_big = [e for e in ev if e["improvement"] >= SMALL_GAIN]
    none_ = [e for e in long if e["improvement"] <= 0.0]
    note = f"largest improvement {max(imp):.1%} at h = {ev[int(np.argmax(imp))]['h']:g}"
    if not long:
        note += f"; no sampling period above h = {h_table:g} in the grid: the longer periods are not tested"
    if too_big:
        note += f"; above {SMALL_GAIN:.0%} at h = " + ", ".join(f"{e['h']:g} ({e['improvement']:.1%})" for e in too_big)
    if none_:
        note += "; no improvement at h = " + ", ".join(f"{e['h']:g}" for e in none_)
    out.append(
        _row(
            "kalman-barely-helps-lqg",
            "very small improvement is attained in MV LQG system at very high noise level and longer sampling periods",
            f"{SECT}, Fig. 10",
            "very small improvement (longer h)",
            f"improvement {min(imp):+.1%} to {max(imp):+.1%}",
            margin_text("slight") + " ('very small': the closest word in docs/claims.md)",
            short_ok and long_ok,
            note,
            f"wide-band noise, std{{n}} = 1: LQG std{{y}} improves with the CT Kalman filter by more than 0 and less "
            f"than {SMALL_GAIN:.0%} at every longer period h > {h_table:g}, and by less than {SMALL_GAIN:.0%} at "
            f"h <= {h_table:g}",
            ev,
            every,
        )
    )
    # 4. LQG control magnitude independent of the filter: each filter's std{u} within 5 % of the
    # std{u} without a filter (the reference), at every h
    ev = []
    for h in hs:
        us = {f: _get(df, "wide", h, f, "lqg", "std_u") for f in ("none", "butterworth", "kalman")}
        dev = max(abs(us[f] - us["none"]) / us["none"] for f in ("butterworth", "kalman"))
        ev.append({"h": h, "std_u": us, "max_rel_dev": dev, "spread": max(us.values()) / min(us.values()) - 1.0})
    bad = [e for e in ev if e["max_rel_dev"] > SAME_U]
    worst = max(ev, key=lambda e: e["max_rel_dev"])
    ok = not bad
    within = [e["h"] for e in ev if e["max_rel_dev"] <= SAME_U]
    why = f"largest deviation {worst['max_rel_dev']:.1%} at h = {worst['h']:g}"
    if bad:
        why += f"; beyond {SAME_U:.0%} at h = " + ", ".join(f"{e['h']:g} ({e['max_rel_dev']:.1%})" for e in bad)
        why += "; within it at h = " + (", ".join(f"{h:g}" for h in within) if within else "none")
    out.append(
        _row(
            "lqg-u-independent-of-filter",
            "the characteristic feature of MV LQG is that the control magnitudes do not depend on the type of filter used",
            f"{SECT}, Fig. 10",
            "does not depend on the filter",
            f"largest deviation {worst['max_rel_dev']:.1%} (h = {worst['h']:g})",
            margin_text("unaffected") + "; reference: std{u} without a filter",
            ok,
            why,
            f"wide-band noise, std{{n}} = 1: LQG std{{u}} with Butterworth and with Kalman within {SAME_U:.0%} of "
            "std{u} without a filter, at every h",
            ev,
            every,
        )
    )
    # 5. filters help QDR PID at high noise ...
    a = _get(df, "wide", h_table, "none", "rule")
    b = _get(df, "wide", h_table, "butterworth", "rule")
    k = _get(df, "wide", h_table, "kalman", "rule")
    out.append(
        _row(
            "filters-help-qdr",
            "analog filtering makes restricted sense only for PID controllers with QDR tuning and high noise level",
            f"{SECT}, Fig. 7",
            "better with a filter",
            f"std{{y}} {a:.4f} without, {b:.4f} Butterworth, {k:.4f} Kalman",
            DIRECTION.format(word="makes sense"),
            b < a and k < a,
            f"Butterworth {(b - a) / a:+.1%}, Kalman {(k - a) / a:+.1%} against no filter",
            f"h = {h_table:g}, std{{n}} = 1: QDR std{{y}} with Butterworth and with Kalman < without",
            {"qdr_none": a, "qdr_butterworth": b, "qdr_kalman": k},
        )
    )
    # ... but the quality stays very poor: the contrast is open (the LQG benchmark, or the
    # optimally tuned PID of the next sentence), so each is a row
    best = min(b, k)
    refs = {
        "the MV LQG benchmark": min(_get(df, "wide", h_table, f, "lqg") for f in ("none", "butterworth", "kalman")),
        "the optimal PID without a filter": _get(df, "wide", h_table, "none", "optimal"),
    }
    for name, ref in refs.items():
        ratio = best / ref
        ok = ratio >= POOR
        out.append(
            _row(
                "filters-help-qdr-but-poor" + ("" if "LQG" in name else "-vs-optimal-pid"),
                "the quality of control remains then very poor, even if the continuous-time Kalman filter is applied "
                f"(against {name})",
                f"{SECT}, Fig. 7",
                "very poor",
                f"std{{y}} ratio {ratio:.3f} (variance {ratio**2:.3f})",
                margin_text("very_low_quality"),
                ok,
                f"the better filtered QDR PID has std{{y}} = {best:.4f}, {ratio:.2f} x {name} ({ref:.4f})"
                + ("" if ok else f": not {POOR:g} x"),
                f"h = {h_table:g}, std{{n}} = 1: the better filtered QDR std{{y}} >= {POOR:g} x {name}",
                {"qdr_best_filtered": best, "reference": ref, "ratio": ratio},
            )
        )
    # 6b. over h: "the quality of disturbance attenuation of optimally tuned PID controllers is
    # very similar to that of MV LQG controller" (Fig. 7 'for various values of h')
    ev = []
    for h in hs:
        o, lq = _get(df, "wide", h, "none", "optimal"), _get(df, "wide", h, "none", "lqg")
        ev.append({"h": h, "std_y_optimal_pid": o, "std_y_lqg": lq, "ratio": o / lq})
    ok = all(abs(e["ratio"] - 1) <= CLOSE for e in ev)
    worst = max(ev, key=lambda e: e["ratio"])
    out.append(
        _row(
            "optimal-pid-similar-to-lqg-over-h",
            "the quality of disturbance attenuation of optimally tuned PID controllers is very similar to that of MV "
            "LQG controller (for various values of h)",
            f"{SECT}, Fig. 7",
            "very similar to MV LQG",
            f"std{{y}} ratio {min(e['ratio'] for e in ev):.3f} to {worst['ratio']:.3f}",
            margin_text("about") + " ('very similar': the closest word in docs/claims.md)",
            ok,
            f"largest ratio {worst['ratio']:.3f} at h = {worst['h']:g}" + ("" if ok else f", beyond {1 + CLOSE:.2f}"),
            f"wide-band noise, std{{n}} = 1, no filter: optimal-PID std{{y}} within {CLOSE:.0%} of LQG std{{y}} at "
            "every h",
            ev,
            every,
        )
    )
    return out


# -- Sect. 4.1 (open loop, Figs. 4-5) ------------------------------------------------------
SECT41 = "Sect. 4.1"
MONOTONE = margin("monotone").value  # "increases with", "decreases with": Spearman rho >= 0.9
GREAT = margin("significant").value  # "greatly improved": at least 10 % ('greatly': closest word)


def _curve(ol: pd.DataFrame, noise: str, sigma: float, filt: str, col: str) -> pd.DataFrame:
    sel = ol[(ol.noise == noise) & np.isclose(ol.sigma_n, sigma) & (ol["filter"] == filt)].sort_values("h")
    return sel[["h", col]].rename(columns={col: "value"})


def _monotone(c: pd.DataFrame, sign: int) -> tuple[bool, float, str]:
    """``(ok, rho, text)``: the curve moves with h in the direction ``sign`` by the monotone margin."""
    from scipy.stats import spearmanr

    from ...report.claims import at_least

    v = c["value"].to_numpy()
    rho = float(spearmanr(c["h"], v).statistic) if len(v) > 2 else float("nan")
    ok = bool(len(v) > 2 and at_least(sign * rho, MONOTONE) and sign * (v[-1] - v[0]) > 0)
    text = f"rho = {rho:+.3f}, {v[0]:.4g} at h = {c['h'].iloc[0]:g} -> {v[-1]:.4g} at h = {c['h'].iloc[-1]:g} s"
    return ok, rho, text


def _ol_row(cid, claim, where, source_value, ours, tolerance, ok, why, predicate, evidence, origin="source"):
    row = _row(cid, claim, where, source_value, ours, tolerance, ok, why, predicate, evidence)
    row["origin"] = origin
    return row


def open_loop_claims(ol: pd.DataFrame, small: float, high: float) -> list[dict]:
    """The rows of Sect. 4.1's sentences on Figs. 4-5, judged on the exact open-loop variances
    ``ol`` (:func:`.open_loop.sweep`) at the small noise level ``small`` and the high one
    ``high``; then looplab's comparisons on the same curves (origin ``looplab``).

    Every sentence of Sect. 4.1 is about Fig. 4, the wide-band noise. "Filtration error" is
    ``std(Delta d*)`` of the Butterworth filter (the only analog filter whose error moves with
    h; the CT Kalman filter does not depend on h); the "influence of noise" and the
    "deformation of the useful signal" are its two exact parts (:mod:`.open_loop`)."""
    out = []
    hs = sorted(ol.h.unique())
    span = f"h = {hs[0]:g} to {hs[-1]:g} s ({len(hs)} periods)"
    # 1. small noise: the error grows with h
    c = _curve(ol, "wide", small, "butterworth", "std_raw")
    ok, rho, text = _monotone(c, +1)
    out.append(
        _ol_row(
            "ol-small-noise-error-grows",
            "for small level of noise the only result is that filtration error increases with increasing sampling "
            "period h",
            f"{SECT41}, Fig. 4a",
            "increases with h",
            text,
            margin_text("monotone"),
            ok,
            f"Butterworth, std{{n}} = {small:g}: std(Delta d*) {text}",
            f"wide-band noise, std{{n}} = {small:g}, Butterworth at pi/h: std(Delta d*) = std{{d_i - s_i}} increases "
            f"with h over {span}",
            {"curve": c.to_dict("records"), "rho": rho},
        )
    )
    # 2. ... because of the signal deformation: the part of the error the disturbance leaves
    # grows, the noise's part does not
    sig = _curve(ol, "wide", small, "butterworth", "std_raw_signal")
    noi = _curve(ol, "wide", small, "butterworth", "std_raw_noise")
    ok_s, rho_s, text_s = _monotone(sig, +1)
    noise_up = noi["value"].iloc[-1] > noi["value"].iloc[0]
    grow_sig = sig["value"].iloc[-1] ** 2 - sig["value"].iloc[0] ** 2
    grow_tot = c["value"].iloc[-1] ** 2 - c["value"].iloc[0] ** 2
    out.append(
        _ol_row(
            "ol-small-noise-due-to-deformation",
            "this is due to the signal deformation caused by filtering",
            f"{SECT41}, Fig. 4a",
            "the growth is the signal's deformation",
            f"signal part {text_s}; noise part {noi['value'].iloc[0]:.4g} -> {noi['value'].iloc[-1]:.4g}",
            margin_text("monotone") + " (the signal's part); the noise's part does not grow",
            ok_s and not noise_up,
            f"std{{n}} = {small:g}: the deformation part of std(Delta d*) {text_s}, the noise part "
            f"{'grows' if noise_up else 'falls'} ({noi['value'].iloc[0]:.4g} -> {noi['value'].iloc[-1]:.4g}); the "
            f"deformation adds {grow_sig:.4g} of the error variance's growth {grow_tot:.4g}",
            f"wide-band noise, std{{n}} = {small:g}, Butterworth: the disturbance's part of var(Delta d*) increases "
            f"with h and the noise's part does not, over {span}",
            {"signal": sig.to_dict("records"), "noise": noi.to_dict("records"), "rho_signal": rho_s},
        )
    )
    # 3-4. high noise: two effects
    for cid, col, sign, claim, word in (
        (
            "ol-high-noise-noise-falls",
            "std_raw_noise",
            -1,
            "at high noise levels there are two effects: decreasing influence of noise with increasing sampling period",
            "decreases with h",
        ),
        (
            "ol-high-noise-deformation-grows",
            "std_raw_signal",
            +1,
            "... accompanied by increasing deformation of the useful signal",
            "increases with h",
        ),
    ):
        c = _curve(ol, "wide", high, "butterworth", col)
        ok, rho, text = _monotone(c, sign)
        part = "noise's" if "noise" in col else "disturbance's (deformation)"
        out.append(
            _ol_row(
                cid,
                claim,
                f"{SECT41}, Fig. 4a",
                word,
                text,
                margin_text("monotone"),
                ok,
                f"Butterworth, std{{n}} = {high:g}: the {part} part of std(Delta d*) {text}",
                f"wide-band noise, std{{n}} = {high:g}, Butterworth: the {part} part of std(Delta d*) {word} over {span}",
                {"curve": c.to_dict("records"), "rho": rho},
            )
        )
    # 5. "greatly improved" by the discrete Kalman filter after the Butterworth filter (Fig. 4b)
    b = _curve(ol, "wide", high, "butterworth", "std_raw")
    k = _curve(ol, "wide", high, "butterworth", "std_dtk")
    rel = (b["value"].to_numpy() - k["value"].to_numpy()) / b["value"].to_numpy()
    ok = bool(np.all(rel >= GREAT))
    i_min = int(np.argmin(rel))
    out.append(
        _ol_row(
            "ol-dt-kalman-greatly-improves",
            "this situation becomes greatly improved when Butterworth filter is followed by a discrete-time Kalman "
            "filter of (47)-(48)",
            f"{SECT41}, Fig. 4b",
            "greatly improved",
            f"std(Delta d) below std(Delta d*) by {rel.min():.1%} to {rel.max():.1%}",
            margin_text("significant") + " ('greatly': the closest word in docs/claims.md)",
            ok,
            f"std{{n}} = {high:g}: the smallest improvement is {rel[i_min]:.1%} at h = {b['h'].iloc[i_min]:g} s "
            f"({k['value'].iloc[i_min]:.4f} against {b['value'].iloc[i_min]:.4f})"
            + ("" if ok else f", below {GREAT:.0%}"),
            f"wide-band noise, std{{n}} = {high:g}: std(Delta d) of Butterworth + DT Kalman at least {GREAT:.0%} below "
            f"std(Delta d*) of Butterworth alone, at every h of {span}",
            {"butterworth": b.to_dict("records"), "butterworth_dt_kalman": k.to_dict("records")},
        )
    )
    # looplab's additions on the same curves (the text says nothing about them)
    for noise, fig in (("wide", "Fig. 4a"), ("narrow", "Fig. 5a")):
        kal = _curve(ol, noise, high, "kalman", "std_raw")
        b = _curve(ol, noise, high, "butterworth", "std_raw")
        better = kal["value"].to_numpy() < b["value"].to_numpy()
        bad = [float(h) for h, ok_ in zip(b["h"], better, strict=True) if not ok_]
        out.append(
            _ol_row(
                f"ol-ct-kalman-vs-butterworth-{noise}",
                f"{noise}-band noise, std{{n}} = {high:g}: the CT Kalman filter's std(Delta d*) is smaller than the "
                "Butterworth filter's at every h",
                f"{fig} (looplab's comparison)",
                "smaller",
                f"CT Kalman {kal['value'].iloc[0]:.4f} (every h); Butterworth {b['value'].min():.4f} to "
                f"{b['value'].max():.4f}",
                DIRECTION.format(word="smaller"),
                not bad,
                "smaller at every h" if not bad else "not smaller at h = " + ", ".join(f"{h:g}" for h in bad),
                f"{noise}-band noise, std{{n}} = {high:g}: std(Delta d*) CT Kalman < Butterworth at every h of {span}",
                {"kalman": kal.to_dict("records"), "butterworth": b.to_dict("records")},
                origin="looplab",
            )
        )
    b = _curve(ol, "narrow", high, "butterworth", "std_raw")
    k = _curve(ol, "narrow", high, "butterworth", "std_dtk")
    rel = (b["value"].to_numpy() - k["value"].to_numpy()) / b["value"].to_numpy()
    bad = [float(h) for h, r in zip(b["h"], rel, strict=True) if not r > 0]
    out.append(
        _ol_row(
            "ol-dt-kalman-improves-narrow",
            f"narrow-band noise, std{{n}} = {high:g}: the discrete Kalman filter after the Butterworth filter lowers "
            "the error at every h (Fig. 5b, where the text says nothing)",
            "Fig. 5b (looplab's comparison)",
            "lower",
            f"std(Delta d) below std(Delta d*) by {rel.min():.1%} to {rel.max():.1%}",
            DIRECTION.format(word="lower"),
            not bad,
            f"smallest improvement {rel.min():.1%} at h = {b['h'].iloc[int(np.argmin(rel))]:g} s"
            + ("" if not bad else "; not lower at h = " + ", ".join(f"{h:g}" for h in bad)),
            f"narrow-band noise, std{{n}} = {high:g}: std(Delta d) < std(Delta d*) of the Butterworth filter at every h "
            f"of {span}",
            {"butterworth": b.to_dict("records"), "butterworth_dt_kalman": k.to_dict("records")},
            origin="looplab",
        )
    )
    return out


def _robustness_claim(mm: dict, h_table: float) -> dict:
    # 7. robustness: PID less robust than LQG, and the filters reduce the modulus margin
    less = all(mm["lqg"][f] > mm["optimal"][f] for f in ("none", "butterworth", "kalman"))
    worse = mm["optimal"]["none"] > max(mm["optimal"]["butterworth"], mm["optimal"]["kalman"]) and mm["lqg"][
        "none"
    ] > max(mm["lqg"]["butterworth"], mm["lqg"]["kalman"])
    fails = []
    if not less:
        fails.append("PID not below LQG for every filter")
    if not worse:
        fails.append("a filter does not lower the margin")
    return _row(
        "filters-reduce-robustness",
        "PID systems are less robust than the MV LQG ones; the usage of anti-aliasing filters makes this even worse",
        f"{SECT}, Fig. 8",
        "less robust; worse with filters",
        "min|1+L| optimal PID "
        + ", ".join(f"{f} {mm['optimal'][f]:.3f}" for f in ("none", "butterworth", "kalman"))
        + "; LQG "
        + ", ".join(f"{f} {mm['lqg'][f]:.3f}" for f in ("none", "butterworth", "kalman")),
        DIRECTION.format(word="less robust"),
        less and worse,
        "; ".join(fails) if fails else "both directions hold",
        f"h = {h_table:g}, std{{n}} = 1: modulus margin min|1+L| of optimal PID and of LQG is largest without a "
        "filter, and LQG's exceeds optimal PID's for every filter",
        mm,
    )


__all__ = [
    "CLOSE",
    "DEFAULT_READING",
    "NOT_REPRODUCED",
    "POOR",
    "POWELL_EPS",
    "REPRODUCED",
    "SAME_U",
    "SMALL_GAIN",
    "check_claims",
    "open_loop_claims",
    "table2_claims",
    "table2_tolerance",
]
