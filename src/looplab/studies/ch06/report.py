"""``report.md`` of the chapter-6 reproduction: every number comes from the result dict."""

from __future__ import annotations

from pathlib import Path

FILTER_NAMES = {"none": "PID", "butterworth": "PID;B", "kalman": "PID;K"}


def _f(x, d=4):
    return "-" if x is None else f"{x:.{d}f}"


def _open_loop_section(a, ol: dict) -> None:
    """Sect. 4.1 (Figs. 4-5): a few points of the exact curves and the Monte Carlo check."""
    a("## Open loop: filtering against the sampling period (Sect. 4.1, Figs. 4-5)\n")
    a(
        "No control (u = 0): the sampler sees s = K_f (d + n). std(Delta d*) = std{d_i - s_i} is the raw sample's "
        "error (no filter, the CT Butterworth filter at pi/h, the CT Kalman filter); std(Delta d) = std{d_i - "
        "d^_{i|i}} the error of the discrete Kalman filter of Eqs. 47-49 run on the samples. Both exact: the "
        "sampled model over h (Eqs. 44-46), the discrete Lyapunov equation, and the filtered error covariance of the "
        "filter Riccati equation (`looplab.studies.ch06.open_loop`). Each error splits exactly into the part the "
        "disturbance leaves (the deformation of the useful signal) and the part the noise leaves (the influence of "
        f"noise). Noise levels std{{n}} = {', '.join(f'{s:g}' for s in ol['sigmas'])} (Fig. 4's are lost with the "
        f"figure); {len(ol['h_grid'])} periods h = {ol['h_grid'][0]:g} to {ol['h_grid'][-1]:g} s. The signals are "
        "in the output's units (std d = 1). All points: `open_loop.csv`.\n"
    )
    rows = ol["curves"]
    pick = [ol["h_grid"][0], 0.2, 0.5, ol["h_grid"][-1]]
    a(
        "| noise | std{n} | h [s] | none | CT Butterworth (deformation, noise) | CT Kalman | Butterworth + DT Kalman | DT Kalman alone |"
    )
    a("|---|---|---|---|---|---|---|---|")
    for noise in ol["noises"]:
        for s in ol["sigmas"]:
            for h in pick:
                r = {
                    c["filter"]: c for c in rows if c["noise"] == noise and c["sigma_n"] == s and abs(c["h"] - h) < 1e-9
                }
                if len(r) < 3:
                    continue
                b = r["butterworth"]
                a(
                    f"| {noise} | {s:g} | {h:g} | {_f(r['none']['std_raw'])} | {_f(b['std_raw'])} "
                    f"({_f(b['std_raw_signal'])}, {_f(b['std_raw_noise'])}) | {_f(r['kalman']['std_raw'])} | "
                    f"{_f(b['std_dtk'])} | {_f(r['none']['std_dtk'])} |"
                )
    mcs = ol.get("monte_carlo") or []
    if mcs:
        m0 = mcs[0]
        a(
            f"\nMonte Carlo check (`looplab.studies.ch06.open_loop.monte_carlo`): {m0['paths']} independent paths of the "
            f"continuous system (wide-band noise, std{{n}} = 1), each stepped exactly {m0['substeps']} times a period "
            f"from rest, 40 s dropped, then {m0['samples']} samples; the discrete Kalman filter run on the samples. "
            "Standard error: the spread of the paths' means over sqrt(paths). Verdict: |MC - exact| <= "
            "4 standard errors.\n"
        )
        a("| h [s] | filter | quantity | exact var | MC var | std. error | z | verdict |")
        a("|---|---|---|---|---|---|---|---|")
        for m in mcs:
            a(
                f"| {m['h']:g} | {m['filter']} | {m['quantity']} | {m['var_exact']:.5g} | {m['var_mc']:.5g} | "
                f"{m['std_error']:.2g} | {m['z']:+.2f} | {'ok' if m['ok'] else 'FAIL'} |"
            )
        a(f"\nOpen-loop Monte Carlo overall: **{'agrees' if ol['monte_carlo_ok'] else 'DISAGREES'}**.\n")


def write_report(res: dict, out: Path) -> Path:
    L: list[str] = []
    a = L.append
    a("# Chapter 6: sampled-data PID, anti-aliasing filters and the MV LQG benchmark\n")
    a(
        f"Source: {res['source']}. Produced by `looplab reproduce ch06` "
        f"(`looplab.studies.ch06.reproduce`) in {res['seconds']} s.\n"
    )
    if res.get("mode_note"):
        a(
            f"**This is the quick mode.** {res['mode_note'][0].upper()}{res['mode_note'][1:]} Run without `--quick` for the full study.\n"
        )
    a(
        "Readings (see `docs/ch06.md`): the lost state-space blocks rebuilt as "
        "y = K_c u + K_d xi_d, y_2 = y + K_n xi_n, z = K_f y_2; Butterworth of order 2 at pi/h; "
        "Table 2 uses the wide-band noise K_n^1 with std{n} = 1 at h = 0.2; std{y} is the sampled "
        "std{y_i} of Eq. 24.\n"
    )
    sc = res.get("claims_score") or {"text": "no claims"}
    a(
        f"**Claims (docs/claims.md): {sc['text']}**, counted over the source's claims of the default reading "
        f"(`{res.get('default_reading', 'default')}`: the readings below, named in "
        "`looplab.studies.ch06.claims.DEFAULT_READING` before anything runs). Every number is an exact "
        "computation, so no row needs a noise band.\n"
    )
    a("## Table 2\n")
    a(
        "Each printed cell is a claim (the first rows of the claims table below): ours rounds to the printed value "
        "(half a unit of its last digit). The optimal settings are fixed only to the chapter's own stop of "
        "Powell's search, ||p^j - p^(j-1)|| < 0.01 (Eq. 23): their tolerance is 0.01 plus the printed half unit. "
        "The QDR settings come from a rule, with no search: printed digits only.\n"
    )
    t2 = [c for c in res["claims"] if str(c.get("id", "")).startswith("table2-")]
    a("| row | half | quantity | printed | ours | diff | tolerance | verdict |")
    a("|---|---|---|---|---|---|---|---|")
    for c in t2:
        e = c["evidence"]
        a(
            f"| {FILTER_NAMES[e['filter']]} | {'QDR' if e['half'] == 'rule' else 'optimal'} | {e['quantity']} | "
            f"{c['source_value']} | {_f(c['ours'])} | {100 * e['rel_diff']:+.2f} % | {c['tolerance']} | "
            f"{c['verdict']} |"
        )
    n_ok = sum(c["verdict"] == "reproduced" for c in t2)
    a(f"\nTable 2: **{n_ok}/{len(t2)} printed cells reproduced**.\n")
    a(
        "std{y_i} at the *printed* settings, std{u_i} and the period-averaged continuous std y(t) at ours "
        "(not in the book), and the MV LQG benchmark at the same conditions:\n"
    )
    a(
        "| row | std{y_i} at printed QDR | at printed optimum | std{u_i} QDR | std{u_i} optimum | "
        "std y(t) QDR | std y(t) optimum | LQG std{y_i} | LQG std{u_i} |"
    )
    a("|---|---|---|---|---|---|---|---|---|")
    for r in res["table2"]:
        a(
            f"| {FILTER_NAMES[r['filter']]} | {_f(r['at_printed_settings']['rule'])} | "
            f"{_f(r['at_printed_settings']['optimal'])} | {_f(r['std_u']['rule'], 3)} | {_f(r['std_u']['optimal'], 3)} | "
            f"{_f(r['std_y_cont']['rule'])} | {_f(r['std_y_cont']['optimal'])} | {_f(r['lqg']['std_y'])} | "
            f"{_f(r['lqg']['std_u'], 3)} |"
        )
    d = res["definition_check"]
    a("\n### Which std{y}?\n")
    a(
        "Optimal PID without filter when minimising the sampled var{y_i} (Eq. 22) and when minimising "
        "the period average of the continuous var y(t):\n"
    )
    a("| objective | k_P | T_I | T_D | largest deviation from the printed settings |")
    a("|---|---|---|---|---|")
    a(f"| printed | {d['printed']['k_P']:g} | {d['printed']['T_I']:g} | {d['printed']['T_D']:g} | |")
    for k in ("sampled", "continuous"):
        o = d[k]
        a(f"| {k} | {_f(o['k_P'])} | {_f(o['T_I'])} | {_f(o['T_D'])} | {100 * d['max_rel_dev_' + k]:.2f} % |")
    a(f"\nThe **{d['reproduces']}** variance reproduces Table 2.\n")
    ol = res.get("open_loop")
    if ol:
        _open_loop_section(a, ol)
    a("## Claims\n")
    a(
        "The source's claims (Table 2's cells, Sect. 4.1's and Sect. 4.2's sentences) and looplab's additions, apart; "
        "each with the tolerance or the margin of its word (docs/claims.md) and the reading it was judged under. "
        "The headline counts the source's rows of the default reading.\n"
    )
    for origin, title in (("source", "The source's claims"), ("looplab", "looplab's additions")):
        rows = [c for c in res["claims"] if c.get("origin", "source") == origin]
        a(f"### {title}\n")
        if not rows:
            a("None: the chapter's study adds no comparison of its own to the claims.\n")
            continue
        a("| claim | where | reading | source | ours | tolerance / margin | verdict | why |")
        a("|---|---|---|---|---|---|---|---|")
        for c in rows:
            ours = _f(c["ours"]) if isinstance(c["ours"], float) else c["ours"]
            a(
                f"| {c['claim']} | {c['where']} | {c['reading']} | {c['source_value']} | {ours} | {c['tolerance']} | "
                f"**{c['verdict']}** | {c['why']} |"
            )
        a("")
    a(
        "Each row's predicate and the numbers behind it are in `result.json` (`claims[].predicate`, `.evidence`) and `sweep.csv`.\n"
    )
    mm = res["robustness"]
    a("Modulus margins min |1 + L(e^{jwh})| at h = 0.2, std{n} = 1:\n")
    a("| controller | none | Butterworth | Kalman |")
    a("|---|---|---|---|")
    for k, lab in (("rule", "QDR PID"), ("optimal", "optimal PID"), ("lqg", "MV LQG")):
        a(f"| {lab} | {_f(mm[k]['none'], 3)} | {_f(mm[k]['butterworth'], 3)} | {_f(mm[k]['kalman'], 3)} |")
    if res["monte_carlo"]:
        m0 = res["monte_carlo"][0]
        a("\n## Monte Carlo check in looplab's engine\n")
        a(
            f"Each loop simulated on the general engine, every seed of every loop in one compiled batch "
            f"(`looplab.engine.mimo.run_system_batch`; the plant `ch06`: LTI kernels, looplab's PID / the LQG "
            f"step behind the frame signature; RK4 with {m0['substeps']} inner steps per period; white noise as "
            f"the engine's in-loop process noise, one normal per inner step dt held at variance 1/dt), "
            f"{len(m0['seeds'])} seeds x {m0['duration']:g} s, first {m0['warmup']:g} s dropped "
            f"({m0['samples_per_seed']} samples per seed). The estimate is compared with the exact variance of "
            "the model the engine integrates (held-sample noise); 'bias' is how far that model's variance is "
            "from the continuous model's. Standard error from the exact autocovariance; verdict: "
            "|MC - model| <= 4 standard errors.\n"
        )
        a("| loop | signal | MC var | engine-model var | continuous-model var | std. error | z | bias | verdict |")
        a("|---|---|---|---|---|---|---|---|---|")
        for m in res["monte_carlo"]:
            for s in ("y", "u"):
                v = m[s]
                a(
                    f"| {m['case']} | {s} | {v['var_mc']:.4g} | {v['var_engine_model']:.4g} | {v['var_exact']:.4g} | "
                    f"{v['std_error']:.2g} | {v['z']:+.2f} | {100 * v['bias_rel']:+.3f} % | {'ok' if v['ok'] else 'FAIL'} |"
                )
        a(f"\nMonte Carlo overall: **{'agrees' if res['monte_carlo_ok'] else 'DISAGREES'}**.\n")
    a("## Figures\n")
    for f in res["files"]:
        if f.endswith(".png"):
            a(f"![{f}]({f})\n")
    a("Data of each figure: the CSV of the same name; all points: `sweep.csv`.\n")
    path = out / "report.md"
    text = "\n".join(L)
    path.write_text(text)
    # the same text as HTML (figures embedded), so that every target has its report.html
    from ...report.document import from_markdown, to_html

    (out / "report.html").write_text(to_html(from_markdown(text), out))
    return path
