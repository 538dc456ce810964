"""``index.html`` of ``looplab reproduce all``: one row per target linking its report, with
its claims score.

A study's payload carries its claims as ``claims``: a list of rows with a ``verdict`` (a
word, or ``{reading: word}`` with the payload's ``default_reading`` the one scored) or a
boolean ``holds``; a study may give ``claims_score`` ``{"matched": k, "total": n}`` itself.
"""

from __future__ import annotations

from pathlib import Path

from .document import Document, to_html, to_markdown

#: verdict words that count as the claim reproduced (the start of the verdict text)
POSITIVE = ("matched", "match", "reproduced", "holds", "agrees", "ok", "pass", "confirmed", "within")


def _positive(v) -> bool:
    if isinstance(v, bool):
        return v
    text = str(v).strip().lower()
    return text.startswith(POSITIVE) and not text.startswith(("not", "no "))


def claims_score(payload: dict) -> dict | None:
    """``{"matched", "total", "text"}`` of a study's payload, or None if it states no claims."""
    if not isinstance(payload, dict):
        return None
    given = payload.get("claims_score")
    if isinstance(given, dict) and "matched" in given and "total" in given:
        # the study scored itself by the one rule (report.claims.score): print its own text
        k, n = int(given["matched"]), int(given["total"])
        return {"matched": k, "total": n, "text": given.get("text") or f"{k}/{n} claims reproduced"}
    claims = payload.get("claims")
    if not isinstance(claims, list) or not claims:
        return None
    reading = payload.get("default_reading")
    k = 0
    for c in claims:
        if not isinstance(c, dict):
            continue
        if "holds" in c:
            k += _positive(c["holds"])
            continue
        v = c.get("verdict")
        if isinstance(v, dict):
            v = v.get(reading, next(iter(v.values()), "")) if v else ""
        k += _positive(v)
    n = len(claims)
    where = f" (reading {reading})" if reading else ""
    return {"matched": k, "total": n, "text": f"{k}/{n} claims reproduced{where}"}


#: the line each report of ``reproduce all`` carries under its title (HTML, Markdown)
BACK_HTML = "<p class='back'><a href='../index.html'>← every reproduction (the index)</a></p>"
BACK_MD = "[← every reproduction (the index)](../index.md) ([HTML](../index.html))"


def link_to_index(folder: Path) -> list[Path]:
    """Put a link back to ``../index.html`` (``../index.md`` in Markdown) under the title of
    ``folder``'s report.html and report.md, as ``reproduce all`` writes them next to its index
    (a report written alone, with no index beside it, has none: its link would lead nowhere).
    Once per file; returns the files changed."""
    from ..core.interrupt import check

    changed = []
    for name in ("report.html", "report.md"):
        f = Path(folder) / name
        if not f.is_file():
            continue
        text = f.read_text(encoding="utf-8")
        if "../index.html" in text:
            continue
        if name == "report.html":  # after the <h1> title (else at the top of the body)
            tag = "</h1>" if "</h1>" in text else "<body>"
            at = text.find(tag)
            if at < 0:
                continue
            new = text[: at + len(tag)] + "\n" + BACK_HTML + text[at + len(tag) :]
        else:  # a paragraph of its own under the "# title" line
            lines = text.split("\n")
            at = 1 if lines[0].startswith("# ") else 0
            head = lines[:at] + ([""] if at else [])
            rest = lines[at:]
            if at and rest and rest[0] == "":
                rest = rest[1:]
            new = "\n".join([*head, BACK_MD, "", *rest])
        check()  # nothing rewritten after a Ctrl-C
        f.write_text(new, encoding="utf-8")
        changed.append(f)
    return changed


def write_index(rows: list[dict], out: Path, quick: bool = False) -> dict:
    """Write ``out/index.html`` and ``out/index.md``; ``rows`` as ``looplab reproduce all``
    makes them (target, summary, folder, wall_s, error, score). Returns both paths."""
    out = Path(out)
    doc = Document("looplab: every reproduction")
    doc.p(
        "Each row is a `looplab reproduce TARGET` run; its report, figures and data are in the target's folder. "
        + (
            "Made with `--quick` (fewer seeds, shorter sweeps): the scores are a first look, not the published run."
            if quick
            else "Full runs."
        )
    )
    table = []
    for r in rows:
        folder = out / r["folder"]
        links = []
        for name in ("report.html", "report.md"):
            if (folder / name).is_file():
                links.append(f"[{name}]({r['folder']}/{name})")
        sc = r["score"]
        status = f"failed: {r['error']}" if r["error"] else ("no report written" if not links else "ok")
        table.append(
            [
                f"**{r['target']}**",
                r["summary"],
                " ".join(links) or "-",
                "-" if sc is None else sc["text"],
                status,
                f"{r['wall_s']:.1f}",
            ]
        )
    doc.table(["target", "what", "report", "claims", "status", "wall time [s]"], table)
    md = out / "index.md"
    html = out / "index.html"
    out.mkdir(parents=True, exist_ok=True)
    md.write_text(to_markdown(doc))
    html.write_text(to_html(doc, out, embed=False))
    return {"md": md, "html": html}
