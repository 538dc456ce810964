"""One browsable set of reports (issue 16): ``looplab reproduce all`` writes every target's
report.md and report.html and an index.html linking them with each claims score; a real
headless browser (Debian's ``chromium``) checks that every image loads, every link and
anchor resolves and nothing reaches the console, and keeps a screenshot. The figures
explain themselves (the defects of the issue, each checked here).

The browser part skips, saying why, where no chromium is installed (``apt-get install -y
chromium``). The targets: ``LOOPLAB_BROWSER_TARGETS`` (comma-separated; default ``all``, every
registered study in its ``--quick`` mode, few seeds); the screenshot goes to ``LOOPLAB_TEST_OUTPUT`` (default: the
pytest temporary folder, printed).
"""

from __future__ import annotations

import base64
import html
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

TARGETS = os.environ.get("LOOPLAB_BROWSER_TARGETS", "all")
if TARGETS == "all":
    from looplab.registry import studies as _studies

    TARGETS = ",".join(sorted(_studies()))
#: the width of the browser window a reader had (issue 26: chapter 4's table was cut off at 1280 px)
PAGE_PX = 1280
CHROMIUM = next((p for p in ("chromium", "chromium-browser", "/usr/bin/chromium") if shutil.which(p)), None)

HARNESS = """<!DOCTYPE html><html><head><meta charset="utf-8"><title>harness</title></head><body>
<pre id="out">running</pre><script>
const pages = %s;
async function check(url) {
  return new Promise(resolve => {
    const f = document.createElement("iframe");
    f.style.width = "%dpx"; f.style.height = "900px"; f.style.border = "0";
    f.onload = async () => {
      const d = f.contentDocument, r = {images: [], links: [], stars: [], wide: []};
      if (!d) { resolve({error: "no access to " + url}); return; }
      // literal ** in the text a reader sees (code and pre blocks may hold Python's power)
      const walk = d.createTreeWalker(d.body, NodeFilter.SHOW_TEXT);
      for (let n = walk.nextNode(); n; n = walk.nextNode()) {
        if (n.parentElement.closest("code, pre, script, style")) continue;
        if (n.nodeValue.includes("**")) r.stars.push(n.nodeValue.trim().slice(0, 80));
      }
      // a table wider than the page is cut off or scrolls the whole page sideways
      const page = d.documentElement.clientWidth;
      r.page = [page, d.documentElement.scrollWidth];
      d.querySelectorAll("table").forEach((t, i) => {
        const right = t.getBoundingClientRect().right;
        if (right > page + 1 || t.scrollWidth > t.clientWidth + 1)
          r.wide.push([i, Math.round(right), page, (t.rows[0] ? t.rows[0].innerText : "").slice(0, 60)]);
      });
      for (const img of d.images)
        r.images.push([img.getAttribute("src").slice(0, 80), img.complete && img.naturalWidth > 0,
                       img.getAttribute("alt"), img.naturalWidth]);
      for (const a of d.querySelectorAll("a[href]")) {
        const h = a.getAttribute("href");
        if (h.startsWith("#")) { r.links.push([h, !!d.getElementById(decodeURIComponent(h.slice(1)))]); continue; }
        try { const x = await fetch(new URL(h, f.contentWindow.location.href)); r.links.push([h, x.ok]); }
        catch (e) { r.links.push([h, false]); }
      }
      resolve(r);
    };
    f.src = url; document.body.appendChild(f);
  });
}
(async () => { const res = {}; for (const p of pages) res[p] = await check(p);
  document.getElementById("out").textContent = "RESULT " + JSON.stringify(res) + " END"; })();
</script></body></html>"""


#: issue 31's new figures, per chapter: the file each report must show (typed from the issue:
#: ch01 Figs. 2, 5, 7, 12; ch04 the nonlinear SRM, the differential-evolution tuning and the
#: chapter's BLDC reading; ch06 Figs. 4-5; ch07 Fig. 5's db10 and the hovering experiment);
#: under --quick too, ch01's from shortened runs (studies/ch01/quick_figures.py)
ISSUE31_FIGURES = {
    "ch01": ("fig2_identification.png", "fig5_case2_constant.png", "fig7_case2_dry.png", "fig12_case1_do.png"),
    "ch04": (
        "figures/srm_nonlinear_characteristics.png",
        "figures/fig16_srm_nonlinear.png",
        "figures/tuning_de.png",
        "figures/fig18_bldc_plants.png",
    ),
    "ch06": ("fig4_open_loop_wide.png", "fig5_open_loop_narrow.png"),
    "ch07": ("fig05_db10.png", "fig19_22_hover_data.png", "fig23_26_hover_steps.png"),
}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _issue31_targets() -> dict:
    """The issue-31 chapters among the targets that run (LOOPLAB_BROWSER_TARGETS)."""
    return {t: ISSUE31_FIGURES[t] for t in TARGETS.split(",") if t in ISSUE31_FIGURES}


def _figure_captions(md: Path) -> list:
    """(caption, file) of every figure of a report.md (``![caption](file)``, one a line)."""
    return re.findall(r"^!\[(.*)\]\((\S+?)\)$", md.read_text(), re.M)


def _png_width(path: Path) -> int:
    """A PNG's width in pixels, from its IHDR chunk (bytes 16-19, big-endian)."""
    head = path.read_bytes()[:24]
    assert head[:8] == PNG_MAGIC and head[12:16] == b"IHDR", (path, "not a PNG")
    return int.from_bytes(head[16:20], "big")


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    from looplab.cli.main import main

    out = tmp_path_factory.mktemp("reports") / "results"
    argv = ["reproduce", "all", "--only", TARGETS, "--out", str(out), "--quick", "--json"]
    argv += ["--seeds", "2", "--other-seeds", "1", "--euler-seeds", "0"]
    assert main(argv) == 0
    return out


# the module fixture runs `reproduce all --quick`: on a cold cache that alone can pass the suite's
# 600 s per-test limit on 2 cores, and it is charged to the first test that uses it
@pytest.mark.timeout(2400)
def test_all_writes_every_report_and_an_index(reports):
    idx = (reports / "index.md").read_text()
    index_html = (reports / "index.html").read_text()
    for t in TARGETS.split(","):
        assert (reports / t / "report.md").is_file() and (reports / t / "report.html").is_file(), t
        assert f"{t}/report.html" in index_html and f"{t}/report.md" in idx
        # every report links back to the index (issue 26, item 10), once, under its title
        md = (reports / t / "report.md").read_text().splitlines()
        assert md[0].startswith("# ") and "](../index.md)" in md[2] and "(../index.html)" in md[2], (t, md[:3])
        rep_html = (reports / t / "report.html").read_text()
        assert rep_html.count("href='../index.html'") == 1, t
    # issue 31's figures by name: in report.md as a figure, the file a PNG, and in report.html
    # embedded (its bytes, base64) or linked
    for t, names in _issue31_targets().items():
        captions = _figure_captions(reports / t / "report.md")
        rep_html = (reports / t / "report.html").read_text()
        for name in names:
            assert name in [f for _, f in captions], (t, name, "not a figure of report.md")
            png = reports / t / name
            _png_width(png)
            embedded = "src='data:image/png;base64," + base64.b64encode(png.read_bytes()).decode() + "'"
            assert embedded in rep_html or f"src='{name}'" in rep_html, (t, name, "not in report.html")
    assert re.search(r"\d+/\d+ claims reproduced", idx)
    assert "--quick" in idx  # says the scores are a first look
    rep = (reports / TARGETS.split(",")[0] / "report.html").read_text()
    assert not re.search(r"(?<![\w*])\*[A-Z][a-z]+\*(?![\w*])", rep)  # no literal *Emphasis*


@pytest.mark.skipif(
    CHROMIUM is None, reason="no headless browser: install Debian's chromium (apt-get install -y chromium)"
)
@pytest.mark.timeout(2400)
def test_reports_in_a_real_browser(reports, tmp_path):
    pages = ["index.html"] + [f"{t}/report.html" for t in TARGETS.split(",")]
    harness = reports / "_harness.html"
    harness.write_text(HARNESS % (json.dumps(pages), PAGE_PX))
    flags = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--allow-file-access-from-files"]
    run = subprocess.run(
        [*flags, "--enable-logging=stderr", "--v=0", "--virtual-time-budget=20000", "--dump-dom", harness.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
    )
    m = re.search(r'<pre id="out">RESULT (.*?) END</pre>', run.stdout, re.S)
    assert m, run.stdout[-2000:] + run.stderr[-2000:]
    res = json.loads(html.unescape(m.group(1)))
    for page in pages:
        r = res[page]
        assert "error" not in r, r
        bad_img = [src for src, ok, *_ in r["images"] if not ok]
        bad_link = [h for h, ok in r["links"] if not ok]
        assert not bad_img, (page, bad_img)
        assert not bad_link, (page, bad_link)
        # issue 26, item 10: the report defects a reader saw at 1280 px
        assert not r["stars"], (page, "literal ** in the text", r["stars"])
        assert not r["wide"], (page, "tables wider than the page [index, right edge, page width, header]", r["wide"])
        assert r["page"][1] <= r["page"][0] + 1, (page, "the page scrolls sideways", r["page"])
        if page != "index.html":
            assert any(h == "../index.html" and ok for h, ok in r["links"]), (page, "no link back to the index")
    assert res["index.html"]["links"], "the index links no report"
    assert any(res[p]["images"] for p in pages[1:]), "no report has figures"
    # issue 31's figures by name: the image captioned as the file in report.md loaded, at the
    # file's own pixel width (so it is that file, not another figure with the same caption)
    for t, names in _issue31_targets().items():
        loaded = {alt: width for _src, ok, alt, width in res[f"{t}/report.html"]["images"] if ok}
        captions = _figure_captions(reports / t / "report.md")
        for name in names:
            cap = next(c for c, f in captions if f == name)
            assert loaded.get(cap) == _png_width(reports / t / name), (t, name, "not loaded in the browser")
    console = [ln for ln in run.stderr.splitlines() if "CONSOLE" in ln]
    assert not console, console
    shots = Path(os.environ.get("LOOPLAB_TEST_OUTPUT", tmp_path))
    shots.mkdir(parents=True, exist_ok=True)
    for page in pages:
        png = shots / (page.replace("/", "_").replace(".html", "") + ".png")
        subprocess.run(
            [*flags, f"--screenshot={png}", f"--window-size={PAGE_PX},1800", (reports / page).as_uri()],
            capture_output=True,
            timeout=120,
        )
        assert png.is_file() and png.stat().st_size > 5000, png
    print(f"screenshots in {shots}")


# -- figures that explain themselves ---------------------------------------------------


def _legend_outside(ax) -> bool:
    fig = ax.figure
    fig.canvas.draw()
    leg = ax.get_legend().get_window_extent()
    box = ax.get_window_extent()
    return leg.x0 >= box.x1 - 1


def test_quick_plots_have_units_titles_and_legends_that_hide_nothing():
    import matplotlib

    matplotlib.use("Agg")
    from looplab import registry as R
    from looplab.plants.birotor.setup import BirotorScenario, simulate

    fig = simulate(BirotorScenario(duration=8.0, metric_window=(5.0, 8.0)), seed=1).plot()
    a, b = fig.axes
    assert a.get_ylabel() == "output [deg]" and b.get_ylabel() == "command [s]" and b.get_xlabel() == "time [s]"
    title = a.get_title()
    assert "birotor" in title and "ctc" in title and "lambda = 2.25" in title and "seed 1" in title
    assert _legend_outside(a) and _legend_outside(b)
    res = R.simulate("wood-berry", "pi", backend="python", duration=20.0)
    fig = res.plot()
    a, b = fig.axes
    assert "[mol %]" in a.get_ylabel() and "[lb/min]" in b.get_ylabel() and b.get_xlabel() == "time [min]"
    assert "wood-berry under pi" in a.get_title() and "kp = (0.375, -0.075)" in a.get_title()
    assert _legend_outside(a)


def test_readings_fig12_fig16_defects(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from looplab.report.figures import readings_figure

    rows = [{"lambda": x, "mean": 40 + x, "n_diverged": 0} for x in (1.75, 2.0, 2.25)]
    m = {rd: {"fig09": {"rows": rows, "seeds": 2}} for rd in ("delay/consistent", "lag/printed")}
    fig = readings_figure(m, "delay/consistent")
    ax = fig.axes[0]
    assert _legend_outside(ax)  # it covered the default reading's curve
    assert any("default" in t.get_text() for t in ax.get_legend().get_texts())
    # Fig. 16: plain numbers on the log axis (not only 10^2 and 10^3), "faded" only when drawn
    from looplab.studies.birotor.fig16_robustness import plot as fig16

    st = lambda m, nd=0: {"mean": m, "std": 1.0, "n": 2, "n_diverged": nd}  # noqa: E731
    res = {"lambda": 2.25, "seeds": 2, "cases": [{"case": "nominal", "ctc": st(40.0), "pid-ff": st(250.0)}]}
    f = fig16(res)
    ax = f.axes[0]
    f.canvas.draw()
    labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    assert len(labels) >= 3 and all("10^" not in t and "$" not in t for t in labels), labels
    assert "faded" not in ax.get_title()
    res["cases"][0]["ctc"] = st(40.0, nd=1)
    assert "faded" in fig16(res).axes[0].get_title()


def test_compare_overlay_names_the_runs_and_hides_no_trace(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    import pandas as pd

    from looplab.store.compare import _plot

    t = np.linspace(0, 10, 50)
    df = pd.DataFrame({"time": t, "ref": t * 0, "u": t * 0})

    def run(i, kind):
        return {
            "id": i,
            "kind": kind,
            "controller": "ctc",
            "iae_trace": 1.0,
            "angle": "alpha",
            "t": t,
            "y": t,
            "df": df,
        }

    monkeypatch.setattr(plt, "close", lambda *a: None)  # keep the figure to read it
    _plot(run("A1", "simulation"), run("B2", "hil"), tmp_path / "c.png")
    ax = plt.gcf().axes[0]
    labels = [x.get_text() for x in ax.get_legend().get_texts()]
    assert any("simulation, ctc (A1)" in x for x in labels) and any("hil, ctc (B2)" in x for x in labels)
    assert _legend_outside(ax)
    styles = {ln.get_label().split(":")[0]: ln.get_linestyle() for ln in ax.get_lines()}
    assert styles["A"] != styles["B"]  # identical runs stay two visible traces


def test_report_html_renders_emphasis_and_links():
    from looplab.report.document import Document, anchor, from_markdown, to_html

    d = Document("T")
    d.h(1, "Integration: RK4 (ours)")
    d.p("see *Integration* and [the section](#" + anchor("Integration: RK4 (ours)") + ")")
    html = to_html(d, Path("."))
    assert "<em>Integration</em>" in html and "*Integration*" not in html
    assert f"id='{anchor('Integration: RK4 (ours)')}'" in html and "<a href='#integration-rk4-ours'>" in html
    md = "# Title\n\nText with **bold**.\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n![cap](f.png)\n"
    doc = from_markdown(md)
    assert doc.title == "Title" and [b[0] for b in doc.blocks] == ["p", "table", "fig"]


def test_all_iterates_the_registry_scores_claims_and_survives_a_failed_target(cli, tmp_path, monkeypatch):
    from looplab import registry as R
    from looplab.report.document import Document, to_html, to_markdown

    class Fine(R.Study):
        name, summary, default_out = "zz-fine", "a study that works", "results/zz-fine"

        def run(self, args):
            out = Path(args.out)
            out.mkdir(parents=True, exist_ok=True)
            doc = Document("fine")
            doc.p("ok")
            (out / "report.md").write_text(to_markdown(doc))
            (out / "report.html").write_text(to_html(doc, out))
            claims = [{"verdict": "matched"}, {"verdict": "not matched: too slow"}, {"holds": True}]
            return {"claims": claims}, "done"

    class Broken(R.Study):
        name, summary, default_out = "zz-broken", "a study that fails", "results/zz-broken"

        def run(self, args):
            raise RuntimeError("boom")

    monkeypatch.setitem(R._STUDIES, "zz-fine", Fine())
    monkeypatch.setitem(R._STUDIES, "zz-broken", Broken())
    rc, out, err = cli("reproduce", "all", "--only", "zz-fine,zz-broken", "--out", tmp_path / "res", "--json")
    assert rc == 1, err
    rows = {r["target"]: r for r in json.loads(out)["targets"]}
    assert rows["zz-fine"]["score"]["matched"] == 2 and rows["zz-fine"]["score"]["total"] == 3
    assert rows["zz-broken"]["error"] == "RuntimeError: boom"
    index = (tmp_path / "res" / "index.md").read_text()
    assert "2/3 claims reproduced" in index and "failed: RuntimeError: boom" in index
    assert "[report.html](zz-fine/report.html)" in index


def test_a_report_links_back_to_the_index_once_under_its_title(tmp_path):
    from looplab.report.document import Document, to_html, to_markdown
    from looplab.report.index import link_to_index

    doc = Document("A study")
    doc.p("Its **findings**.")
    (tmp_path / "report.md").write_text(to_markdown(doc))
    (tmp_path / "report.html").write_text(to_html(doc, tmp_path))
    assert sorted(p.name for p in link_to_index(tmp_path)) == ["report.html", "report.md"]
    assert link_to_index(tmp_path) == []  # once
    md = (tmp_path / "report.md").read_text().splitlines()
    assert md[:4] == ["# A study", "", "[← every reproduction (the index)](../index.md) ([HTML](../index.html))", ""]
    assert md[4] == "Its **findings**."
    page = (tmp_path / "report.html").read_text()
    assert page.count("href='../index.html'") == 1
    assert page.index("</h1>") < page.index("href='../index.html'") < page.index("<strong>findings</strong>")


def test_bold_that_holds_code_renders_as_bold():
    """Chapter 9's quick-mode note printed literal ** around a code span."""
    from looplab.report.document import _inline

    got = _inline("**Quick mode: rows are `not run (--quick)`, not judged.**")
    assert got == "<strong>Quick mode: rows are <code>not run (--quick)</code>, not judged.</strong>"
    assert _inline("`x**2` and **y**") == "<code>x**2</code> and <strong>y</strong>"  # none inside code
