"""A study's report written as markdown lines: the claims section every chapter prints the same
way (the source's claims apart from looplab's additions, docs/claims.md), and the report.md /
report.html pair."""

from __future__ import annotations

from pathlib import Path

#: the two tables of a claims section: (row origin, heading)
ORIGINS = (("source", "The chapter's claims"), ("looplab", "looplab's additions"))


def claims_section(rows: list[dict], score_text: str, where: bool = False) -> list[str]:
    """``## Claims (score)`` and one table per origin that has rows (claim, [where,] reading,
    source, ours, margin, verdict, why), each followed by a blank line."""
    head = ["claim", *(["where"] if where else []), "reading", "source", "ours", "margin", "verdict", "why"]
    keys = ["claim", *(["where"] if where else []), "reading", "source_value", "ours", "tolerance", "verdict", "why"]
    out = [f"## Claims ({score_text})", ""]
    for origin, title in ORIGINS:
        mine = [r for r in rows if r["origin"] == origin]
        if not mine:
            continue
        out += [f"### {title}", "", "| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
        out += ["| " + " | ".join(str(r[k]) for k in keys) + " |" for r in mine]
        out.append("")
    return out


def write_markdown(out: Path, lines: list[str]) -> tuple[Path, Path]:
    """``report.md`` (the lines) and ``report.html`` (the same document, figures embedded) in
    ``out``; returns both paths."""
    from .document import from_markdown, to_html

    text = "\n".join(lines) + "\n"
    md = out / "report.md"
    md.write_text(text)
    html = out / "report.html"
    html.write_text(to_html(from_markdown(text), out), encoding="utf-8")
    return md, html


__all__ = ["ORIGINS", "claims_section", "write_markdown"]
