"""report.md (and a figure) of ``looplab reproduce ch11``."""

from __future__ import annotations

from pathlib import Path

from ...report.markdown import claims_section, write_markdown


def _figure(runs, path):
    import matplotlib.pyplot as plt

    keys = list(runs)
    fig, ax = plt.subplots(len(keys) // 2, 2, figsize=(11, 2.2 * (len(keys) // 2)), sharex=True, squeeze=False)
    for a, key in zip(ax.flat, keys):
        for label, r in runs[key].items():
            a.plot(r["trace"]["t"], r["trace"]["r"] - r["trace"]["y"], label=label, lw=0.8)
        a.set_title(key, fontsize=9)
        a.set_ylabel("e [deg]")
        a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=7)
    for a in ax[-1]:
        a.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def write_report(payload, runs, out: Path) -> dict:
    out = Path(out)
    fig = out / "errors.png"
    _figure(runs, fig)
    ref = payload["references"]
    L = [
        "# Book chapter 11: online DNN gain-scheduling PID on a pneumatic-muscle arm",
        "",
        "Plant `pam-arm`: a surrogate (the chapter gives no plant model; docs/ch11.md tags every value). "
        f"References of amplitude {ref['amplitude_deg']:g} deg (assumed), runs of {ref['duration_s']:g} s; "
        f"the band is {ref['band']}.",
        "",
        f"Gradient check (Eqs. 10-12 against finite differences): max relative error "
        f"{payload['gradient_check_max_rel_error']:.2e}.",
        "",
        f"## Error bands, default reading `{payload['default_reading']}` (ours beside the printed hardware bands)",
        "",
        f"![errors]({fig.name})",
        "",
        "| reference @ payload | controller | ours (+-deg) | printed (hardware) | status |",
        "|---|---|---|---|---|",
    ]
    for key, d in payload["runs"].items():
        printed = payload["printed_bands"][key]
        for label, r in d.items():
            p = printed.get(label)
            ptxt = "(not stated)" if p is None else (f"+-{p}" if p[0].isdigit() else p)
            L.append(f"| {key} | {label} | {r['band_deg']:.3g} | {ptxt} | {r['status']} |")
    if payload["other_readings"]:
        L += [
            "",
            "## Other readings (bands, +-deg)",
            "",
            "| reading | reference @ payload | controller | band |",
            "|---|---|---|---|",
        ]
        for name, rr in payload["other_readings"].items():
            for key, d in rr.items():
                for label, b in d.items():
                    L.append(f"| {name} | {key} | {label} | {b:.3g} |")
    L += ["", *claims_section(payload["claims"], payload["claims_score"]["text"])]
    p, h = write_markdown(out, L)
    return {"report_md": p, "report_html": h, "figure": fig}
