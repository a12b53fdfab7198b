"""The report: every study runs (quick version), and the page's images, links and captions
are all there."""

from __future__ import annotations

from html.parser import HTMLParser
from pathlib import Path

import pytest

from auvctl.report import build_report
from auvctl.studies import STUDIES


class _PageParser(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.images: list[str] = []
        self.links: list[str] = []
        self.figures = 0
        self.captions = 0
        self._in_caption = False
        self.caption_texts: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.images.append(a["src"])
            assert a.get("alt"), "image without alt text"
        elif tag == "a" and "href" in a:
            self.links.append(a["href"])
        elif tag == "figure":
            self.figures += 1
        elif tag == "figcaption":
            self.captions += 1
            self._in_caption = True
            self.caption_texts.append("")

    def handle_endtag(self, tag):
        if tag == "figcaption":
            self._in_caption = False

    def handle_data(self, data):
        if self._in_caption:
            self.caption_texts[-1] += data


def _pages(outcome) -> list[Path]:
    """The summary page first, then each study's page."""
    root = outcome.index.parent
    return [outcome.index] + [root / r.key / "index.html" for r in outcome.results] + [
        root / key / "index.html" for key in outcome.failures]


@pytest.fixture(scope="module")
def report_run(tmp_path_factory):
    # Every study's quick version, two at a time in worker processes (as `auvctl report`
    # runs them): the slowest fixture of the suite, built once for all the tests below, and
    # at the same time the test of the parallel build (order kept, progress across
    # processes).
    out = tmp_path_factory.mktemp("report")
    steps = []
    outcome = build_report(out, quick=True, on_step=lambda key, msg: steps.append((key, msg)),
                           workers=2)
    return outcome, steps


@pytest.fixture(scope="module")
def report(report_run):
    return report_run[0]


def test_progress_names_each_study_and_counts_its_work(report_run):
    _, steps = report_run
    started = [key for key, msg in steps if msg == "started"]
    assert sorted(started) == sorted(STUDIES)  # each once; two at a time, so in any order
    # Every step of a study comes after that study's "started" (from its worker process).
    first = {key: steps.index((key, "started")) for key in STUDIES}
    assert all(i > first[key] for i, (key, msg) in enumerate(steps) if msg != "started")
    messages = {key: [m for k, m in steps if k == key and m != "started"] for key in STUDIES}
    assert all(messages[key] for key in STUDIES), messages
    # The campaigns count their runs up to the total, the paper's cases count the four runs.
    assert messages["paper_cases"][:4] == [f"run {i}/4: {label}" for i, (label, _, _)
                                           in enumerate(__import__(
                                               "auvctl.studies.paper_cases",
                                               fromlist=["RUNS"]).RUNS, start=1)]
    hf = [m for m in messages["campaign"] if m.startswith("horizontal-faults:")]
    total = int(hf[0].split("/")[1].split()[0])
    assert hf[-1] == f"horizontal-faults: {total}/{total} runs" and len(hf) == total


def test_progress_lines_for_a_log_file(monkeypatch):
    import io

    from auvctl.cli import report as cli_report

    now = [0.0]
    monkeypatch.setattr(cli_report.time, "perf_counter", lambda: now[0])
    buf = io.StringIO()
    lines = cli_report._Lines(["a", "b"], buf)
    for t, msg in ((0.0, "started"), (1.0, "1/3 runs"), (2.9, "2/3 runs"), (3.1, "3/3 runs")):
        now[0] = t
        lines.step("a", msg)
    now[0] = 3.2
    lines.done("a")
    out = buf.getvalue().splitlines()
    # Start and end always; between them at most one line per LINE_INTERVAL_S (3 s).
    assert [o.split(": ", 1)[1] for o in out] == ["started", "3/3 runs", "done"]
    assert out[0] == "report [1/2] a (0 s; 0 s in all): started"
    assert out[1] == "report [1/2] a (3 s; 3 s in all): 3/3 runs"


def test_every_study_runs(report):
    assert not report.failures, report.failures
    assert [r.key for r in report.results] == STUDIES  # the page's order, not the finish's


def test_progress_of_studies_in_this_process(tmp_path):
    # workers=1 (the library's default): one study after the other in this process, so each
    # step is reported while its own study runs. Two stand-in studies: the real ones are
    # covered by the fixture above.
    import auvctl.report as report_module

    class Study:
        TITLE = "a stand-in"

        def __init__(self, key):
            self.key = key

        def run(self, out, quick=False, progress=None):
            from auvctl.studies import StudyResult

            for i in (1, 2):
                progress(f"{self.key} {i}/2")
            return StudyResult(key=self.key, title=self.TITLE, intro="")

    steps = []
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(report_module, "load_study", Study)
        build_report(tmp_path, quick=True, studies=["a", "b"],
                     on_step=lambda key, msg: steps.append((key, msg)))
    assert steps == [("a", "started"), ("a", "a 1/2"), ("a", "a 2/2"),
                     ("b", "started"), ("b", "b 1/2"), ("b", "b 2/2")]


def test_page_references_exist_and_figures_have_captions(report):
    n_images = 0
    for path in _pages(report):
        page = _PageParser()
        page.feed(path.read_text())
        folder = path.parent
        for src in page.images:
            img = folder / src
            assert img.exists() and img.stat().st_size > 5_000, src
        for href in page.links:
            target = href.split("#")[0]
            if target:
                assert (folder / target).exists(), (path, href)
        assert page.figures == page.captions == len(page.images)
        assert all(len(t.strip()) > 20 for t in page.caption_texts)
        n_images += len(page.images)
    assert n_images == sum(len(r.figures) for r in report.results) > 0


def test_summary_rows_are_the_study_tables_numbers(report):
    from auvctl.tables import format_value

    findings = {(r.key, f.question): f for r in report.results for f in r.findings}
    # One row per claim the summary answers (paper figures, fault table, strategies).
    questions = " ".join([q for _, q in findings]
                         + [o.question for r in report.results for o in r.outcomes])
    for topic in ("Fig. 5", "Fig. 9", "Fig. 12", "Fault table", "Strategies"):
        assert topic in questions, topic
    for (key, _), f in findings.items():
        # Look the cell up again from the study's table, by a second route (the CSV the
        # study wrote): the summary's number is that cell, exactly.
        import csv

        path = report.index.parent / key / f"{f.table}.csv"
        with path.open(newline="") as fh:
            rows = list(csv.DictReader(fh))
        n_key = len(f.row)
        first = list(rows[0])[:n_key]
        match = [r for r in rows
                 if tuple(format_value(_num(r[c])) for c in first) == f.row]
        assert len(match) == 1, (f.table, f.row)
        # Exactly: the CSV writes floats as repr, which reads back to the same float.
        assert float(match[0][f.column]) == f.value, f
        assert f.reproduced == (f.low <= f.value <= f.high)
    page = report.index.read_text()
    assert page.index("id='summary'") < page.index("id='studies'")
    for f in findings.values():
        assert f.ours in page and f.question.replace("'", "&#x27;") in page
    # The paper's own words against physics that cannot give them: Fig. 5's thrust is
    # reproduced (Eq. 13 with Table I), Case 2's heading is not (T2 and T3 cannot push
    # sideways without turning, module text of paper_cases).
    by_start = {q.split(":")[0] + ":" + q.split(":")[1][:16]: f for (_, q), f in findings.items()}
    assert next(f for q, f in by_start.items() if q.startswith("Fig. 5")).reproduced
    heading12 = next(f for (_, q), f in findings.items()
                     if q.startswith("Fig. 12") and "heading" in q)
    assert not heading12.reproduced and heading12.value > 1.0
    assert "Success criterion" in page


def _csv_rows(report, key: str, stem: str) -> list[dict]:
    import csv

    with (report.index.parent / key / f"{stem}.csv").open(newline="") as fh:
        return list(csv.DictReader(fh))


def test_summary_outcomes_are_the_study_tables_words(report):
    # Every strategy row of the summary says what the criterion table says (its outcome
    # column, read again from the CSV), in the criterion's words; the map's counts add up to
    # its table, outcome by outcome; the sweep's counts are its "inside" columns.
    import html

    from auvctl.studies import outcome_words
    from auvctl.success import OUTCOMES

    results = {r.key: r for r in report.results}
    page = report.index.read_text()
    ft = results["fault_tolerance"]
    criterion = {r["strategy"]: r for r in _csv_rows(report, "fault_tolerance",
                                                     "case2_criterion")}
    assert len(ft.outcomes) == len(criterion) == 3
    for o in ft.outcomes:
        row = criterion[o.question.split(": ", 1)[1]]
        assert o.verdict == outcome_words(row["outcome"])
        assert o.good == (row["outcome"] == "pass")
        assert f"cross-track {float(row['max cross-track [m]']):.3g} m" in o.ours
        assert html.escape(o.verdict) in page and html.escape(o.why) in page
    # The words cover every outcome and never repeat (one vocabulary).
    assert len({outcome_words(x) for x in OUTCOMES}) == len(OUTCOMES)
    fm = results["fault_map"]
    assert [t.link for t in fm.tallies] == ["fault-map-paper_heatmap",
                                            "fault-map-bluerov2_heatmap"]
    for t in fm.tallies:
        rows = _csv_rows(report, "fault_map", t.link.replace("_heatmap", "_table"))
        cols = t.table.columns
        n_sets = len({r["fault set"] for r in rows})
        for line in t.table.rows:
            mine = [r["outcome"] for r in rows if r["strategy"] == line[0]]
            assert line[-1] == n_sets == sum(line[1:-1])
            for col, n in zip(cols[1:-1], line[1:-1], strict=True):
                if col == "not run [count]":
                    assert n == n_sets - len(mine)
                else:
                    assert n == sum(outcome_words(x) + " [count]" == col for x in mine)
        assert html.escape(t.title) in page
    (sw,) = results["case2_sweep"].outcomes
    rows = _csv_rows(report, "case2_sweep", "case2_sweep")
    k = sum(r["inside (point)"] == "yes" for r in rows)
    j = sum(r["inside (path)"] == "yes" for r in rows)
    assert sw.ours == f"{k} of {len(rows)} with the error from the point, {j} of {len(rows)} from the path"
    assert sw.good == bool(k or j)


def _num(text: str):
    try:
        return float(text)
    except ValueError:
        return text


def test_every_figure_is_a_200_dpi_png_beside_its_svg(report):
    import re

    from PIL import Image

    for r in report.results:
        for fig in r.figures:
            stem = report.index.parent / r.key / fig.stem
            with Image.open(f"{stem}.png") as im:
                dpi = im.info["dpi"]
                width_px = im.size[0]
            assert dpi == pytest.approx((200, 200), abs=0.01), (fig.stem, dpi)
            # Pixel size against the SVG's size in points (1/72 in) at 200 dpi; 3 px (about
            # 1 pt) for the tight bounding box, which each renderer measures from its own text
            # extents and rounds (measured: at most 2.05 px, the heat maps' rotated tick
            # labels; 0.75 px for every other figure).
            svg = Path(f"{stem}.svg").read_text()[:2000]
            width_pt = float(re.search(r'<svg[^>]*width="([\d.]+)pt"', svg, re.S).group(1))
            assert abs(width_px - width_pt / 72 * 200) <= 3, (fig.stem, width_px, width_pt)


def test_table_headers_are_labels_with_units(report):
    import re

    for path in _pages(report):
        heads = re.findall(r"<th[^>]*>(.*?)</th>", path.read_text(), re.S)
        heads = [re.sub(r"<[^>]+>", "", h).strip() for h in heads]
        raw = [h for h in heads if re.fullmatch(r"[A-Za-z0-9.]+(_[A-Za-z0-9.]+)+", h)]
        assert raw == [], (path, raw)
        # A column of numbers says its unit ([-] if none, [count] for a count).
        # (The verdict and comparison tables hold numbers of many units, each with its
        # unit in the cell.)
        cells = re.findall(r"<table(?! class=.(?:summary|comparisons))[^>]*>.*?</table>",
                           path.read_text(), re.S)
        for table in cells:
            names = [re.sub(r"<[^>]+>", "", h).strip()
                     for h in re.findall(r"<th[^>]*>(.*?)</th>", table, re.S)]
            body = re.findall(r"<tr>(.*?)</tr>", table.split("</thead>")[-1], re.S)
            values = [re.findall(r"<td[^>]*>(.*?)</td>", row, re.S) for row in body]
            for k, name in enumerate(names):
                column = [v[k] for v in values if len(v) == len(names)]
                numeric = column and all(re.fullmatch(r"-?[0-9][0-9.e+-]*|—|inf", c)
                                         for c in column) and set(column) != {"—"}
                if numeric and not re.search(r"\[[^]]+\]", name) and name != "rank":
                    raise AssertionError((path.name, path.parent.name, name, column[:3]))


def test_each_study_wrote_what_it_lists(report):
    for r in report.results:
        folder = Path(report.index.parent, r.key)
        for fig in r.figures:
            assert (folder / f"{fig.stem}.png").exists()
            assert (folder / f"{fig.stem}.svg").exists()
        for t in r.tables:
            assert (folder / f"{t.stem}.csv").exists() and (folder / f"{t.stem}.md").exists()


def test_a_failing_study_loses_nothing_else(tmp_path, monkeypatch):
    import auvctl.report as report_module

    def fake_load(key):
        if key == "broken":
            class Broken:
                TITLE = "broken"

                @staticmethod
                def run(out, quick=False):
                    raise RuntimeError("the solver exploded")
            return Broken
        assert key == "fine"

        class Fine:  # a stand-in that writes a file (the real studies: the fixture above)
            TITLE = "fine"

            @staticmethod
            def run(out, quick=False):
                from auvctl.studies import StudyResult

                (out / "written.txt").write_text("the study's output")
                return StudyResult(key="fine", title="fine", intro="")
        return Fine

    monkeypatch.setattr(report_module, "load_study", fake_load)
    done = []
    outcome = build_report(tmp_path, quick=True, studies=["broken", "fine"],
                           progress=done.append)
    assert done == ["broken", "fine"]
    assert outcome.failures == {"broken": "RuntimeError: the solver exploded"}
    assert [r.key for r in outcome.results] == ["fine"]
    page = outcome.index.read_text()
    assert "broken: failed" in page and "the solver exploded" in page
    assert "Traceback" in (tmp_path / "broken" / "error.txt").read_text()
    assert (tmp_path / "fine" / "written.txt").exists()


# --- The page as a reader sees it: a real headless browser ---------------------------------

#: Appended to a copy of the page: once everything has loaded, write what a reader would
#: notice into the DOM (which ``--dump-dom`` prints): images that did not load, and tables
#: wider than the page or than their own column of text.
_PROBE = """<script>
window.addEventListener("load", () => {
  document.querySelectorAll("details").forEach(d => { d.open = true; });  // folded tables
  const page = document.documentElement.clientWidth;
  const pageScroll = document.documentElement.scrollWidth;
  const images = [...document.images].map(i => ({src: i.getAttribute("src"),
      ok: i.complete && i.naturalWidth > 0}));
  const tables = [...document.querySelectorAll("table")].map(t => ({
      caption: (t.caption ? t.caption.textContent : "").slice(0, 60),
      right: t.getBoundingClientRect().right, page: page,
      top: t.getBoundingClientRect().top + window.scrollY,
      width: t.scrollWidth, room: t.parentElement.clientWidth,
      boxRight: t.parentElement.getBoundingClientRect().right}));
  const headings = [...document.querySelectorAll("h1, h2")].map(h => h.textContent);
  const firstTable = document.querySelector("table");
  const firstTableClass = firstTable ? firstTable.className : "";
  const link = document.querySelector("a[href]");
  const firstLink = link ? link.getAttribute("href") : "";
  const pre = document.createElement("pre");
  pre.id = "probe";
  pre.textContent = JSON.stringify({images, tables, page, pageScroll, headings,
                                    firstTableClass, firstLink});
  document.body.appendChild(pre);
});
</script>"""


def _chromium() -> str | None:
    import shutil

    return shutil.which("chromium") or shutil.which("chromium-browser")


def _browse(page: Path, width: int, screenshot: Path | None = None) -> dict:
    """Open ``page`` in headless chromium at ``width`` px; return what the probe saw."""
    import html as _html
    import json
    import re
    import subprocess

    probe = page.with_name("_probe.html")   # same folder: same relative links
    probe.write_text(page.read_text().replace("</body>", _PROBE + "</body>"))
    # Offline by construction: the page must need nothing from the network, and the flags
    # keep chromium itself from reaching out.
    flags = [_chromium(), "--headless", "--no-sandbox", "--disable-gpu",
             "--disable-background-networking", "--disable-component-update",
             "--disable-sync", "--no-first-run", "--hide-scrollbars",
             f"--window-size={width},900", "--virtual-time-budget=20000"]
    try:
        out = subprocess.run([*flags, "--dump-dom", probe.as_uri()], capture_output=True,
                             text=True, timeout=180, check=True).stdout
        if screenshot is not None:  # the page as it is, without the probe
            subprocess.run([*flags, f"--screenshot={screenshot}", page.as_uri()],
                           capture_output=True, timeout=180, check=True)
    finally:
        probe.unlink()
    found = re.search(r'<pre id="probe">(.*?)</pre>', out, re.S)
    assert found, "the probe did not run: " + out[-500:]
    return json.loads(_html.unescape(found.group(1)))


@pytest.mark.skipif(_chromium() is None,
                    reason="no chromium on this machine (.ci/run installs Debian's where it "
                           "runs as root)")
@pytest.mark.parametrize("width", [1280, 820])
def test_report_in_a_real_browser_opens_on_its_summary_and_every_page_reads(report, width):
    # Screenshots of the summary and of one study page stay beside the report, for a
    # reader of the test run to look at.
    shots = report.index.parent / "_screenshots"
    shots.mkdir(exist_ok=True)
    n_images = 0
    for page in _pages(report):
        shot = (shots / f"{page.parent.name if page != report.index else 'summary'}_{width}.png"
                if page == report.index or page.parent.name == "paper_cases" else None)
        seen = _browse(page, width, shot)
        n_images += len(seen["images"])
        assert [i["src"] for i in seen["images"] if not i["ok"]] == [], page
        # The page never scrolls sideways, and every table's box ends inside it (1 px:
        # sub-pixel rounding of the layout).
        assert seen["pageScroll"] <= seen["page"] + 1, page
        assert [t for t in seen["tables"] if t["boxRight"] > t["page"] + 1] == [], page
        if width >= 1280:
            # In a laptop-sized window every table fits its column: text wraps, wide tables
            # are set smaller, none needs its own scroll bar. (Narrower, a table of 18
            # numeric columns may scroll inside its box; numbers are never broken.)
            wide = [t for t in seen["tables"]
                    if t["right"] > t["page"] + 1 or t["width"] > t["room"] + 1]
            assert wide == [], (page, wide)
        if page == report.index:
            # The first screen (900 px high) is the summary: its heading, and the top of
            # the verdict table, come before anything else and inside the first screen.
            assert seen["headings"][:2] == [
                "auvctl report: thruster fault-tolerant control of the paper's AUV",
                "Summary: the paper's claims against auvctl"], seen["headings"]
            assert seen["tables"][0]["top"] < 900
            assert seen["tables"][0]["caption"] == "" and seen["firstTableClass"] == "summary"
        else:
            assert seen["firstLink"] == "../index.html", page   # back to the summary
        if shot is not None:
            assert shot.stat().st_size > 10_000
    # One image per figure, each on its study's page.
    assert n_images == sum(len(r.figures) for r in report.results)


def test_report_links_only_to_its_own_folder(report):
    # Self-contained: every link and image is a relative path that exists inside the folder
    # (so the folder opens offline, wherever it is copied); no script or remote resource.
    root = report.index.parent.resolve()
    for path in _pages(report):
        page = path.read_text()
        assert "http://" not in page and "https://" not in page
        assert "<script" not in page
        parser = _PageParser()
        parser.feed(page)
        for ref in parser.images + [h.split("#")[0] for h in parser.links
                                    if not h.startswith("#")]:
            target = (path.parent / ref).resolve()
            assert target.is_relative_to(root) and target.exists(), (path, ref)


def test_inner_progress_crossed_the_worker_processes(report_run):
    # The fixture ran the studies in worker processes; their inner progress came back.
    _, steps = report_run
    assert ("allocation", "fault cases (1/3)") in steps


# --- The summary and the headers, without running the studies -----------------------------
def _fake_results():
    from auvctl.studies import FigureOut, StudyResult, TableOut, add_finding
    from auvctl.tables import Table

    a = StudyResult("thruster", "Thruster", "intro of a")
    a.tables.append(TableOut("steady", Table(["voltage [V]", "thrust [N]", "tau_formula_s"],
                                             rows=[[12.0, 20.5, 0.1], [24.0, 79.2, 0.05]])))
    a.figures.append(FigureOut("fig", "A caption long enough to be a caption."))
    add_finding(a, "Fig. 5: thrust at 24 V", "around 80 N", table="steady", row="24",
                column="thrust [N]", unit="N", low=76, high=84, why="Eq. 13.", figure="fig")
    b = StudyResult("paper_cases", "Cases", "intro of b")
    b.tables.append(TableOut("metrics", Table(["run", "max |heading| [rad]"],
                                              rows=[["Case 2, pinv", 3.11]])))
    add_finding(b, "Fig. 12: heading", "slight", table="metrics", row="Case 2, pinv",
                column="max |heading| [rad]", unit="rad", low=0, high=0.2, why="T1 lost.")
    b.criterion = "the path is kept"
    from auvctl.studies import Outcome, Tally

    b.outcomes.append(Outcome("Strategies (Case 2): a strategy", "path tracked",
                              "cross-track 0.5 m", "path lost", False,
                              "path: cross-track 0.5 m (bound 0.1).", "metrics"))
    b.tallies.append(Tally("Map: outcomes per strategy",
                           Table(["strategy", "path lost [count]"], rows=[["s", 3]]),
                           "metrics"))
    return a, b


def test_findings_read_their_cell_and_judge_it():
    from auvctl.exceptions import InputError
    from auvctl.studies import table_cell

    a, b = _fake_results()
    (f5,) = a.findings
    (f12,) = b.findings
    # The value is the table's cell (row "24" is the second row, column 2).
    assert f5.value == a.tables[0].table.rows[1][1] == 79.2
    assert f5.reproduced and f5.ours == "79.2 N"
    assert f12.value == 3.11 and not f12.reproduced
    with pytest.raises(InputError, match="no column 'thrust'"):
        table_cell(a.tables, "steady", "24", "thrust")
    with pytest.raises(InputError, match="found 0"):
        table_cell(a.tables, "steady", "36", "thrust [N]")
    with pytest.raises(InputError, match="no table 'x'; the study has steady"):
        table_cell(a.tables, "x", "24", "thrust [N]")
    with pytest.raises(InputError, match="expected a number"):
        table_cell(b.tables, "metrics", "Case 2, pinv", "run")


def test_summary_page_comes_first_and_each_study_page_leads_back(tmp_path):
    from auvctl.report import ReportOutcome, write_index

    a, b = _fake_results()
    for key in ("thruster", "paper_cases", "broken"):
        (tmp_path / key).mkdir()
    outcome = ReportOutcome(index=tmp_path / "index.html", results=[b, a],
                            failures={"broken": "RuntimeError: no"})
    page = write_index(outcome, quick=True).read_text()
    # The summary table is the first thing after the title; Fig. 5 comes before Fig. 12
    # whatever the order of the studies; the failure is listed with its message.
    assert page.index("<h2>Summary") < page.index("<table") < page.index("<h2>Studies")
    assert page.index("Fig. 5") < page.index("Fig. 12")
    assert "reproduced</span>" in page and "differs</span>" in page
    assert "a run passes when the path is kept." in page
    assert "broken: failed" in page and "RuntimeError: no" in page
    assert "href='thruster/index.html#fig'" in page
    # An outcome row comes after the numbered claims, in its own words, linked to its
    # table; a tally under its linked title, after the success criterion.
    assert page.index("Fig. 12") < page.index("Strategies (Case 2): a strategy")
    assert "<span class='verdict no'>path lost</span>" in page
    assert "href='paper_cases/index.html#table-metrics'>Strategies" in page
    assert (page.index("Success criterion") < page.index(
        "<h3><a href='paper_cases/index.html#metrics'>Map: outcomes per strategy</a></h3>")
        < page.index("<h2>Studies"))
    assert "<th>path lost [count]</th>" in page
    study = (tmp_path / "thruster" / "index.html").read_text()
    assert "href='../index.html'" in study and "<img src=\"fig.png\"" in study
    assert "<th>τ formula [s]</th>" in study and "tau_formula_s" not in study
    assert "Back to the summary" in (tmp_path / "broken" / "index.html").read_text()


@pytest.mark.parametrize(("name", "label"), [
    ("max |x| [m]", "max |x| [m]"),                   # a label already
    ("rank", "rank"),
    ("tau_formula_s", "τ formula [s]"),
    ("omega_n_decoupled_rad_s", "ω_n decoupled [rad/s]"),
    ("V0_V", "V0 [V]"),
    ("pole_1_s", "pole [1/s]"),
    ("stiffness_N_m_per_rad", "stiffness [N m/rad]"),
    ("gain_margin", "gain margin [-]"),
    ("gain_margin_dB", "gain margin [dB]"),
    ("zeta", "ζ [-]"),
    ("w_gc_rad_s", "ω_gc [rad/s]"),
    ("dT_dV_N_per_V", "dT/dV [N/V]"),
    ("pm_zoh_0.1s_deg", "phase margin, ZOH 0.1 s [deg]"),
    ("gm_zoh_0.05s_dB", "gain margin, ZOH 0.05 s [dB]"),
    ("us per call", "time per call [µs]"),               # a label without its unit
])
def test_column_labels(name, label):
    from auvctl.report import column_label

    assert column_label(name) == label


def test_saved_figures_are_200_dpi(tmp_path):
    import matplotlib.pyplot as plt
    from PIL import Image

    from auvctl.plotting._style import save_figure, style

    with style():
        fig = plt.figure(figsize=(2.0, 1.0))
        fig.add_axes((0, 0, 1, 1)).set_axis_off()
    # Cropped to what is drawn: an empty axes set off draws nothing, so the PNG is at most
    # the 2 x 1 in canvas (400 x 200 px) and the margin of PAD_IN on each side.
    from auvctl.plotting._style import PAD_IN

    save_figure(fig, tmp_path / "f", dpi=None)
    with Image.open(tmp_path / "f.png") as im:
        assert im.info["dpi"] == pytest.approx((200, 200), abs=0.01)
        assert im.size[0] <= 400 + 2 * PAD_IN * 200


def test_log_axis_tick_labels_are_drawn_as_mathtext(tmp_path):
    # The style turns mathtext off for text of ours (a name with "$" stays as written);
    # the log formatter's labels ("$\\mathdefault{10^{1}}$") must still be typeset. Drawn
    # as written, they add the glyphs of "\\mathdefault{}" (at least 9 distinct ones: the
    # SVG defines each glyph once) to those of the typeset figure.
    import matplotlib.pyplot as plt

    from auvctl.plotting._style import save_figure, style

    def figure():
        with style():
            fig, ax = plt.subplots()
            ax.set_xscale("log")
            ax.plot([1, 10, 100], [1, 2, 3])
            ax.set_title("costs $5 and $10")
        return fig

    import re

    def glyphs(path):
        return set(re.findall(r'id="(DejaVuSans[^"]*)"', path.read_text()))

    save_figure(figure(), tmp_path / "ours")
    control = figure()  # the same figure saved without save_figure: the markup is drawn
    with style():
        control.savefig(tmp_path / "plain.svg")
    plt.close(control)
    ours, plain = glyphs(tmp_path / "ours.svg"), glyphs(tmp_path / "plain.svg")
    assert ours < plain and len(plain - ours) >= 9, (sorted(ours), sorted(plain))


def test_parallel_studies_start_longest_first():
    from auvctl.report import STUDY_SECONDS, longest_first
    from auvctl.studies import STUDIES

    assert set(STUDY_SECONDS) == set(STUDIES)  # every study has a recorded time
    order = longest_first(list(STUDIES))
    assert sorted(order) == sorted(STUDIES)
    times = [STUDY_SECONDS[k] for k in order]
    assert times == sorted(times, reverse=True)
    # A study without a record may be long: it starts first.
    assert longest_first(["thruster", "new_study", "fault_map"])[0] == "new_study"


def test_error_figure_shows_round_off_as_such():
    # A straight leg along x: y and heading never move, their errors are round-off (1e-19 m)
    # or exactly 0. Their panels are drawn on a fixed +-1e-9 axis, every tick label short
    # (no 20-digit numbers), the scale as an offset text.
    import matplotlib.pyplot as plt

    import auvctl as ac
    from auvctl.plotting.simulation import error_plot

    r = ac.load_scenario("paper-case1", ["path.waypoints=[[0,0,0],[3,0,0]]",
                                         "duration=60"]).run()
    assert 0 < abs(r.error()[:, 1]).max() < 1e-15
    fig = error_plot(r)
    fig.canvas.draw()
    for ax in fig.axes:
        labels = [t.get_text() for t in ax.get_yticklabels()]
        assert max(len(t) for t in labels) <= 7, (ax.get_ylabel(), labels)
    y_axis = next(ax for ax in fig.axes if ax.get_ylabel().startswith("y error"))
    assert y_axis.get_ylim() == (-1e-9, 1e-9)
    assert "(round-off)" in " ".join(t.get_text() for t in y_axis.texts)
    plt.close(fig)


def test_map_tally_counts_every_outcome_including_new_ones():
    # Counted from the table's outcome column: one column per outcome of the criterion in
    # its order ("error" only where a run stopped with one), then any outcome the table has
    # that the criterion's list does not (a vocabulary added later), so no run is lost.
    from auvctl.studies import outcome_words
    from auvctl.studies.fault_map import outcome_tally
    from auvctl.success import OUTCOMES
    from auvctl.tables import Table

    t = Table(["fault set", "strategy", "outcome"], rows=[
        ["T1", "a", "pass"], ["T1+T2", "a", "fail: path"], ["T1+T4", "a", "not applicable"],
        ["T1", "b", "heading not controlled"], ["T1+T2", "b", "fail: path"],
        ["T1+T4", "b", "fail: energy"]])  # an outcome the criterion does not list (yet)
    tally = outcome_tally(t)
    shown = [o for o in OUTCOMES if o != "error"] + ["fail: energy"]
    assert tally.columns == ["strategy", *(f"{outcome_words(o)} [count]" for o in shown),
                             "fault sets [count]"]
    assert tally.rows == [["a", 1, 0, 0, 1, 1, 0, 3], ["b", 0, 1, 0, 1, 0, 1, 3]]
    # A strategy the campaign does not fly: every fault set "not run", a count apart.
    tally = outcome_tally(t, ["a", "b", "c"])
    assert tally.columns[-2:] == ["not run [count]", "fault sets [count]"]
    assert tally.rows[2] == ["c", 0, 0, 0, 0, 0, 0, 3, 3] and tally.rows[0][-2] == 0
