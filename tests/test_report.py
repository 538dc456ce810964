"""The birotor report: files, the claims table in Markdown and HTML, the CLI and its JSON."""

import json

import pandas as pd
import pytest

from looplab.report.document import Document, to_html, to_markdown
from looplab.studies.birotor import claims
from looplab.studies.birotor.readings import default_reading
from looplab.studies.birotor.reproduce import reproduce

TWO = ["delay/consistent", "delay/printed"]


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    from looplab.studies.birotor.report import write_report

    res = reproduce(seeds=2, other_seeds=2, euler_seeds=1, readings=TWO, quick=True)
    out = tmp_path_factory.mktemp("birotor")
    return res, write_report(res, out, command="pytest"), out


def test_every_figure_has_its_png_and_csv(written):
    res, _paths, out = written
    for name in ("fig08", "fig09", "fig11", "fig12", "fig15", "fig16", "readings"):
        png = out / f"{name}.png"
        assert png.is_file() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in (
        "fig08",
        "fig09",
        "fig11",
        "fig11_traces",
        "fig12",
        "fig12_recovery",
        "fig15",
        "fig16",
        "readings_fig09",
        "claims",
        "euler_headline",
    ):
        df = pd.read_csv(out / f"{name}.csv")
        assert len(df) > 0
    long = pd.read_csv(out / "claims.csv")
    assert len(long) == len(claims.CLAIMS) * len(res["readings"])
    assert set(long["paper_reading"]) == set(res["readings"])
    assert {"tolerance", "reading", "origin", "verdict", "why"} <= set(long.columns)


def test_markdown_holds_the_claims_table_under_every_reading(written):
    res, paths, _out = written
    md = paths["report_md"].read_text()
    header = "| id | claim | where | paper | criterion | ours | tolerance | reading | verdict | why |"
    assert md.count(header) == 2  # the paper's claims, and looplab's additions: two tables
    assert "## The paper's claims" in md and "## looplab's additions" in md
    for c in claims.CLAIMS:
        assert f"| {c.id} |" in md
    assert "| id | kind | " + " | ".join(res["readings"]) + " |" in md
    # the headline is the payload's one score, and the best of the readings is labelled
    assert f"Headline: **{res['claims_score']['text']}**" in md
    assert f"best of {len(res['readings'])} readings" in md
    assert (
        "S12 (vs-own-nominal)" in md
        and "S11 (no-longer-settles)" in md
        and "| delay/consistent; S12 vs-own-nominal |" in md
    )
    for name in ("fig08.png", "fig09.png", "fig11.png", "fig12.png", "fig15.png", "fig16.png", "readings.png"):
        assert f"]({name})" in md
    assert "Euler at 0.016 s" in md and "Ambiguities" in md
    assert f"default reading `{default_reading()}`" in md


def test_html_is_self_contained(written):
    _res, paths, _out = written
    html = paths["report_html"].read_text()
    assert html.count("data:image/png;base64,") == 7
    assert "<table>" in html and "src='fig" not in html
    assert "**" not in html  # every bold span rendered (none broken across a code span)


def test_claims_json_shape(written):
    res, paths, out = written
    from looplab.report.claims import VERDICTS, score

    payload = json.loads((out / "claims.json").read_text())
    assert payload["default_reading"] == default_reading() and payload["default_reading_reason"]
    assert payload["report"] == str(paths["report_md"])
    assert len(payload["claims"]) == len(claims.CLAIMS) * len(res["readings"])
    for row in payload["claims"]:
        fields = {"claim", "where", "origin", "reading", "source_value", "ours", "tolerance", "verdict", "why"}
        assert fields <= set(row)
        assert row["verdict"] in VERDICTS and row["tolerance"]
    # one scoring path: the payload's score is the rule's score of its rows
    assert payload["claims_score"] == score(payload["claims"], payload["default_reading"])
    assert payload["best_of_readings"]["label"] == "best of 2 readings"
    assert set(payload["readings_scores"]) == set(res["readings"])


def test_document_renders_the_same_blocks_in_both_formats(tmp_path):
    d = Document("T")
    d.h(1, "Sec")
    d.p("a **b** `c` <d>")
    d.table(["x", "y|z"], [[1, "p|q"]])
    d.items(["one"])
    d.figure("missing.png", "cap")
    md = to_markdown(d)
    assert "## Sec" in md and "| x | y\\|z |" in md and "| 1 | p\\|q |" in md and "- one" in md
    html = to_html(d, tmp_path)
    assert "<strong>b</strong>" in html and "<code>c</code>" in html and "&lt;d&gt;" in html
    assert "src='missing.png'" in html  # a missing figure stays a relative link


def test_cli_reproduce_json_and_bad_input(cli, tmp_path):
    rc, out, err = cli(
        "reproduce",
        "birotor",
        "--out",
        tmp_path / "r",
        "--seeds",
        2,
        "--other-seeds",
        2,
        "--euler-seeds",
        0,
        "--readings",
        default_reading(),
        "--json",
    )
    assert rc == 0, err
    payload = json.loads(out)
    assert {"claims", "default_reading", "claims_score", "report"} <= set(payload)
    from looplab.report.index import claims_score

    # reproduce all's index prints the study's own score
    assert claims_score(payload)["text"] == payload["claims_score"]["text"]
    assert (tmp_path / "r" / "report.md").is_file() and payload["report"].endswith("report.md")
    for argv, words in (
        (["--seeds", "0"], ["--seeds", "'0'"]),
        (["--readings", "delay/foo"], ["delay/foo"]),
        (["--backend", "gpu"], ["gpu"]),
    ):
        rc, out, err = cli("reproduce", "birotor", "--out", tmp_path / "x", *argv)
        assert rc == 2 and out == ""
        assert len(err.strip().splitlines()) == 1 and all(w in err for w in words), err
    rc, out, err = cli("reproduce", "nothing")
    assert rc == 2 and "nothing" in err and "birotor" in err
