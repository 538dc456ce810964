"""The claims section every chapter's report prints (report/markdown.py): the source's claims
apart from looplab's additions (docs/claims.md), the lines typed here."""

from __future__ import annotations

from looplab.report.markdown import claims_section, write_markdown


def _row(origin, claim, **kw):
    base = dict(origin=origin, claim=claim, where="Sect. 4", reading="default", source_value="0.5 px")
    base.update(ours="0.52 px", tolerance="+-0.05", verdict="reproduced", why="")
    return {**base, **kw}


def test_two_tables_source_first_and_a_missing_origin_left_out():
    rows = [_row("looplab", "ours"), _row("source", "theirs", verdict="not reproduced", why="0.52 > 0.32")]
    assert claims_section(rows, "1/2 claims reproduced") == [
        "## Claims (1/2 claims reproduced)",
        "",
        "### The chapter's claims",
        "",
        "| claim | reading | source | ours | margin | verdict | why |",
        "|---|---|---|---|---|---|---|",
        "| theirs | default | 0.5 px | 0.52 px | +-0.05 | not reproduced | 0.52 > 0.32 |",
        "",
        "### looplab's additions",
        "",
        "| claim | reading | source | ours | margin | verdict | why |",
        "|---|---|---|---|---|---|---|",
        "| ours | default | 0.5 px | 0.52 px | +-0.05 | reproduced |  |",
        "",
    ]
    only = claims_section(rows[1:], "0/1", where=True)
    assert "### looplab's additions" not in only
    assert only[4:6] == ["| claim | where | reading | source | ours | margin | verdict | why |", "|---" * 8 + "|"]
    assert only[6].startswith("| theirs | Sect. 4 | default |")


def test_the_markdown_and_its_html_are_written(tmp_path):
    md, html = write_markdown(tmp_path, ["# Title", "", *claims_section([_row("source", "a")], "1/1")])
    assert md.read_text().startswith("# Title\n\n## Claims (1/1)\n")
    page = html.read_text()
    assert "<table" in page and ">The chapter's claims</h3>" in page
