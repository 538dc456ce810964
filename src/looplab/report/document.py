"""A small report document rendered to Markdown and to self-contained HTML.

A report is a list of blocks (headings, paragraphs, lists, tables, figures, code). The
same blocks render to both formats, so the two never disagree. Hand-written because the
environment has no Markdown library and the subset needed is small; text is escaped for
HTML, and ``**bold**``, ``*italic*``, ``code`` and ``[link](href)`` spans in paragraphs and
cells are converted. :func:`from_markdown` reads that subset back (for reports written as
Markdown, such as chapter 6's), so that they get their HTML too.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path

from ..core.interrupt import check as check_interrupt


@dataclass
class Document:
    title: str
    blocks: list = field(default_factory=list)

    def h(self, level: int, text: str):
        self.blocks.append(("h", level, text))

    def p(self, text: str):
        self.blocks.append(("p", text))

    def items(self, items):
        self.blocks.append(("ul", list(items)))

    def table(self, header, rows):
        self.blocks.append(("table", list(header), [list(r) for r in rows]))

    def figure(self, path: str, caption: str):
        """``path`` relative to the report's folder."""
        self.blocks.append(("fig", path, caption))

    def code(self, text: str):
        self.blocks.append(("code", text))


def anchor(heading: str) -> str:
    """The id of a heading in the HTML (and GitHub's Markdown anchor for plain text): lower
    case, runs of other characters as one ``-``. Link a section as ``[text](#anchor)``."""
    return re.sub(r"[^a-z0-9]+", "-", heading.lower()).strip("-")


def _md_cell(x) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def to_markdown(doc: Document) -> str:
    check_interrupt()  # a report is made to be written: none after a Ctrl-C
    out = [f"# {doc.title}", ""]
    for b in doc.blocks:
        kind = b[0]
        if kind == "h":
            out += ["#" * (b[1] + 1) + " " + b[2], ""]
        elif kind == "p":
            out += [b[1], ""]
        elif kind == "ul":
            out += [f"- {it}" for it in b[1]] + [""]
        elif kind == "table":
            header, rows = b[1], b[2]
            out.append("| " + " | ".join(_md_cell(h) for h in header) + " |")
            out.append("|" + "|".join("---" for _ in header) + "|")
            out += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows]
            out.append("")
        elif kind == "fig":
            out += [f"![{b[2]}]({b[1]})", "", f"*{b[2]}*", ""]
        elif kind == "code":
            out += ["```", b[1], "```", ""]
    return "\n".join(out)


_BOLD = re.compile(r"\*\*(.+?)\*\*")
_ITALIC = re.compile(r"(?<![*\w])\*(?![\s*])([^*]+?)(?<!\s)\*(?![*\w])")
_CODE = re.compile(r"`([^`]+)`")
_LINK = re.compile(r"\[([^\]]+)\]\(([^)\s]+)\)")


def _spans(s: str) -> str:
    s = _LINK.sub(r"<a href='\2'>\1</a>", s)
    s = _BOLD.sub(r"<strong>\1</strong>", s)
    return _ITALIC.sub(r"<em>\1</em>", s)


def _inline(text: str) -> str:
    """Escaped text with ``code``, **bold**, *italic* and [links](href) (none inside code;
    a bold or italic span may hold code: ``**see `x`**``)."""
    s = html.escape(str(text), quote=False)
    parts = _CODE.split(s)  # odd items are code spans: kept out as placeholders while spans convert
    held = [f"<code>{t}</code>" for t in parts[1::2]]
    marked = "".join(f"\x00{i // 2}\x00" if i % 2 else t for i, t in enumerate(parts))
    return re.sub(r"\x00(\d+)\x00", lambda m: held[int(m.group(1))], _spans(marked))


_CSS = """body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;line-height:1.45}
table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #bbb;padding:3px 6px;
vertical-align:top}th{background:#eee}figure{margin:1.5em 0}img{max-width:100%}figcaption{font-style:italic}
code,pre{background:#f4f4f4}pre{padding:0.6em;overflow-x:auto}"""


def to_html(doc: Document, base: Path, embed: bool = True) -> str:
    """HTML with the figures embedded as base64 PNG (``embed``) or linked relatively."""
    check_interrupt()
    out = [
        "<!DOCTYPE html>",
        "<html><head><meta charset='utf-8'>",
        f"<title>{html.escape(doc.title)}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>{_inline(doc.title)}</h1>",
    ]
    for b in doc.blocks:
        kind = b[0]
        if kind == "h":
            out.append(f"<h{b[1] + 1} id='{anchor(b[2])}'>{_inline(b[2])}</h{b[1] + 1}>")
        elif kind == "p":
            out.append(f"<p>{_inline(b[1])}</p>")
        elif kind == "ul":
            out.append("<ul>" + "".join(f"<li>{_inline(it)}</li>" for it in b[1]) + "</ul>")
        elif kind == "table":
            head = "".join(f"<th>{_inline(h)}</th>" for h in b[1])
            body = "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in b[2])
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
        elif kind == "fig":
            src = b[1]
            p = Path(base) / src
            if embed and p.is_file():
                src = "data:image/png;base64," + base64.b64encode(p.read_bytes()).decode()
            out.append(
                f"<figure><img src='{src}' alt='{html.escape(b[2], quote=True)}'>"
                f"<figcaption>{_inline(b[2])}</figcaption></figure>"
            )
        elif kind == "code":
            out.append(f"<pre><code>{html.escape(b[1])}</code></pre>")
    out.append("</body></html>")
    return "\n".join(out)


_TABLE_RULE = re.compile(r"^\|?\s*:?-{3,}")
_FIG = re.compile(r"^!\[([^\]]*)\]\(([^)\s]+)\)\s*$")


def _cells(line: str) -> list[str]:
    body = line.strip().removeprefix("|").removesuffix("|")
    return [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", body)]


def from_markdown(text: str) -> Document:
    """The :class:`Document` of Markdown in the subset :func:`to_markdown` writes: ``#``
    headings, paragraphs, ``-`` lists, pipe tables, ``![caption](file)`` figures and fenced
    code. The first ``#`` heading is the title."""
    lines = text.splitlines()
    doc = Document("report")
    titled = False
    para: list[str] = []
    i = 0

    def flush():
        if para:
            doc.p(" ".join(para))
            para.clear()

    while i < len(lines):
        line = lines[i]
        st = line.strip()
        if st.startswith("```"):
            flush()
            j = i + 1
            while j < len(lines) and not lines[j].strip().startswith("```"):
                j += 1
            doc.code("\n".join(lines[i + 1 : j]))
            i = j + 1
            continue
        if not st:
            flush()
        elif st.startswith("#"):
            flush()
            level = len(st) - len(st.lstrip("#"))
            title = st[level:].strip()
            if level == 1 and not titled:
                doc.title, titled = title, True
            else:
                doc.h(max(1, level - 1), title)
        elif st.startswith("|"):
            flush()
            rows = []
            while i < len(lines) and lines[i].strip().startswith("|"):
                if not _TABLE_RULE.match(lines[i].strip()):
                    rows.append(_cells(lines[i]))
                i += 1
            if rows:
                doc.table(rows[0], rows[1:])
            continue
        elif st.startswith(("- ", "* ")):
            flush()
            items = []
            while i < len(lines) and lines[i].strip().startswith(("- ", "* ")):
                items.append(lines[i].strip()[2:])
                i += 1
            doc.items(items)
            continue
        elif m := _FIG.match(st):
            flush()
            cap = m.group(1)
            # to_markdown repeats the caption in italics on the next paragraph line
            j = i + 1
            while j < len(lines) and not lines[j].strip():
                j += 1
            if j < len(lines) and lines[j].strip() == f"*{cap}*":
                i = j
            doc.figure(m.group(2), cap)
        else:
            para.append(st)
        i += 1
    flush()
    return doc
