"""report.md (and a figure) of ``looplab reproduce ch10``."""

from __future__ import annotations

from pathlib import Path

from ...report.markdown import claims_section, write_markdown


def _figure(runs, path):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for a, key in zip(ax.flat, ("step", "step-load", "sine", "sine-load")):
        for label, r in runs[key].items():
            a.plot(r["trace"]["t"], r["trace"]["y"], label=label, lw=1)
        first = next(iter(runs[key].values()))
        a.plot(first["trace"]["t"], first["trace"]["r"], "k--", lw=0.8, label="reference")
        a.set_title(key, fontsize=9)
        a.set_ylabel("y_pot [V]")
        a.grid(alpha=0.3)
    ax[0, 0].legend(fontsize=7)
    for a in ax[1]:
        a.set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write_report(payload, runs, out: Path) -> dict:
    out = Path(out)
    fig = out / "tracking.png"
    _figure(runs, fig)
    L = [
        "# Book chapter 10: pre-compensation for a hybrid fuzzy PID of a proportional hydraulic system",
        "",
        "Plant `hydraulic-cylinder` (Table 3's rig; the values the chapter does not print are assumed: docs/ch10.md).",
        "",
        "## Model checks",
        "",
        "| check | max error |",
        "|---|---|",
    ]
    L += [f"| {k} | {v:.3e} |" for k, v in payload["model_checks"].items()]
    L += ["", "## Valve and cylinder", "", "| figure | value |", "|---|---|"]
    L += [f"| {k} | {v:.5g} |" for k, v in payload["valve"].items()]
    L += ["", "## Runs (default reading)", "", f"![tracking]({fig.name})", ""]
    for key, d in payload["runs"].items():
        L += [
            f"### {key}",
            "",
            "| controller | " + " | ".join(k for k in next(iter(d.values())) if k != "status") + " | status |",
        ]
        L.append("|---" * (len(next(iter(d.values()))) + 1) + "|")
        for label, r in d.items():
            vals = " | ".join(f"{v:.4g}" for k, v in r.items() if k != "status")
            L.append(f"| {label} | {vals} | {r['status']} |")
        L.append("")
    L += claims_section(payload["claims"], payload["claims_score"]["text"])
    p, h = write_markdown(out, L)
    return {"report_md": p, "report_html": h, "figure": fig}
