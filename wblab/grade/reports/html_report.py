"""``--report-dir``'s HTML: ``index.html`` for the class (staff) and ``<id>/index.html`` per
student (the student's own), each one self-contained file.

Self-contained means a page opened from disk, mailed, or uploaded to an LMS shows everything
with no network: the CSS and the little JavaScript are inline, every picture is a base64
``data:`` URI, there are no web fonts, and a Content-Security-Policy forbids loading anything
else (so a stray URL in a student's string could not fetch either) and running any script but
the class page's sorter (by its hash). The bytes depend only on
the results (no timestamp, no host name, sorted where order is not the rubric's), so a regrade
that changes nothing changes no file.

* **The student's page** shows their score, verdict, message, the checks and the scenario PNGs
  :func:`wblab.grade.reports.student_report.write_student_report` drew beside it. Checks whose
  visibility is ``hidden`` are listed as hidden with their points possible only, as in
  ``summary.md``; nothing of a classmate and no class statistic appears on it. With
  ``show_hidden=True`` (``wblab grade --show-hidden``) it is a staff copy: hidden checks in full,
  and the submission's printed output.
* **The class page** is for staff: a table of every student (id, score, verdict, each check's
  result; sortable by clicking a column's header, in id order without JavaScript), each
  check's pass rate, a histogram of the scores (inline SVG), the statistics of
  :mod:`wblab.grade.reports.class_stats`, and a link to each student's page.

Every string a student could have chosen (ids from folder names, messages quoting their
exceptions, printed output) goes through :func:`_h`: cleaned of control and bidi characters,
then :func:`html.escape` d, so ``<script>`` in an id is text. Folder names come from
:func:`~wblab.grade.reports.student_report.student_dir`, so an id like ``../x`` stays inside
the report folder, and links are percent-encoded.
"""

from __future__ import annotations

import base64
import hashlib
import html
from pathlib import Path
from typing import Any, Sequence
from urllib.parse import quote

from wblab.grade.reports.atomic import atomic_write_text
from wblab.grade.reports.check_text import bound_cell, measured_cell
from wblab.grade.reports.class_stats import (NOT_SCORED_NOTE, new_shape_groups, rate_text,
                                             statistics_markdown)
from wblab.grade.reports.sanitize import clean_text, fmt_number, points_text
from wblab.grade.reports.student_report import is_visible, pictured, png_names, student_dir
from wblab.grade.results import CheckResult, GradeRun, StudentResult, check_status

INDEX = "index.html"
MAX_PNG = 20 * 1024 * 1024  # a picture larger than this is not embedded (it is not ours)
MAX_OUTPUT = 20_000          # printed output shown on a staff page, per stream

# Nothing is fetched: pictures are data: URIs, style and script inline. Scripts: none on a
# student's page, and on the class page only its own sorter, allowed by its hash, so markup of a
# student's that escaped the escaping would still run nothing (no inline script, no onerror=).
_CSP = ("default-src 'none'; img-src data:; style-src 'unsafe-inline'; script-src {scripts}; "
        "base-uri 'none'; form-action 'none'")


def _csp(script: str) -> str:
    """The page's Content-Security-Policy: ``script`` (the page's one inline script, or "")
    allowed by its SHA-256, nothing else."""
    if not script:
        return _CSP.format(scripts="'none'")
    digest = base64.b64encode(hashlib.sha256(script.encode("utf-8")).digest()).decode("ascii")
    return _CSP.format(scripts=f"'sha256-{digest}'")

# overflow-wrap: a student's text (an exception message, an id) may be one very long word; it
# wraps where it must instead of widening the page. Only the message column of a table gets it:
# on every cell, the browser would squeeze the short columns ("passed") to one letter a line.
_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,Helvetica,Arial,sans-serif;margin:1.5em;
color:#1b1b1b;background:#fff;line-height:1.4}
h1{font-size:1.5em}h2{font-size:1.2em;margin-top:1.6em}
table{border-collapse:collapse;margin:.5em 0}
th,td{border:1px solid #ccc;padding:.25em .5em;text-align:left;vertical-align:top}
th{background:#f2f2f2}
table.sortable th{cursor:pointer;user-select:none}
table.sortable th[aria-sort=ascending]::after{content:" \\25B2"}
table.sortable th[aria-sort=descending]::after{content:" \\25BC"}
td.num,th.num{text-align:right}
.passed{color:#11702a}.failed{color:#b00020;font-weight:600}.not_scored{color:#7a5d00}
.hidden{color:#666;font-style:italic}
pre{background:#f7f7f7;border:1px solid #ddd;padding:.5em;white-space:pre-wrap;overflow-wrap:anywhere}
img{max-width:100%;height:auto;border:1px solid #ddd}
.note{color:#555}
.wide{overflow-x:auto}
h1,p,li,figcaption,td.msg{overflow-wrap:anywhere}
#class-table td,#class-table th{font-size:.9em}
"""

# Sorts the class table by a clicked header: numbers by their data-sort value, text by locale;
# a second click reverses; ties keep the previous order (stable), so the default id order is
# the tie-break. Without JavaScript the rows simply stay in id order.
_SORT_JS = """
(function () {
  var table = document.getElementById("class-table");
  if (!table) { return; }
  var body = table.tBodies[0];
  var heads = table.tHead.rows[0].cells;
  function key(row, i) {
    var cell = row.cells[i];
    var v = cell.getAttribute("data-sort");
    if (v === null) { v = cell.textContent; }
    return v;
  }
  function sortBy(i) {
    var th = heads[i];
    var numeric = th.getAttribute("data-type") === "number";
    var asc = th.getAttribute("aria-sort") !== "ascending";
    for (var k = 0; k < heads.length; k++) { heads[k].removeAttribute("aria-sort"); }
    th.setAttribute("aria-sort", asc ? "ascending" : "descending");
    var rows = Array.prototype.slice.call(body.rows).map(function (r, n) { return [r, n]; });
    rows.sort(function (a, b) {
      var x = key(a[0], i), y = key(b[0], i), c;
      if (numeric) {
        x = parseFloat(x); y = parseFloat(y);
        if (isNaN(x)) { x = -Infinity; } if (isNaN(y)) { y = -Infinity; }
        c = x < y ? -1 : x > y ? 1 : 0;
      } else {
        c = x.localeCompare(y);
      }
      return (asc ? c : -c) || (a[1] - b[1]);
    });
    rows.forEach(function (p) { body.appendChild(p[0]); });
  }
  Array.prototype.forEach.call(heads, function (th, i) {
    th.tabIndex = 0;
    th.title = "sort by this column";
    th.addEventListener("click", function () { sortBy(i); });
    th.addEventListener("keydown", function (e) {
      if (e.key === "Enter" || e.key === " ") { e.preventDefault(); sortBy(i); }
    });
  });
})();
"""


def _h(text: object, limit: int = 2000, *, multiline: bool = False) -> str:
    """A student-controlled (or any) string as HTML text or attribute value: cleaned of
    characters that could disguise it, clipped, then escaped (quotes too)."""
    return html.escape(clean_text(text, limit, multiline=multiline), quote=True)


def _page(title: str, body: str, *, script: str = "") -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            f"<meta http-equiv=\"Content-Security-Policy\" content=\"{_csp(script)}\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            "<meta name=\"referrer\" content=\"no-referrer\">\n"
            f"<title>{title}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n{body}"
            + (f"<script>{script}</script>\n" if script else "") + "</body>\n</html>\n")


def _result_cell(c: CheckResult) -> tuple[str, str]:
    """(css class, text) of a check's result: passed, failed, or not scored."""
    status = check_status(c)
    return status, {"passed": "passed", "failed": "failed", "not_scored": "not scored"}[status]


# The student's page -----------------------------------------------------------------------------

def student_pictures(folder: Path, scenarios: Sequence[str]) -> list[tuple[str, bytes]]:
    """(scenario, PNG bytes) for each scenario whose picture is in ``folder``, in order. A
    missing or unreadable file (a scenario that did not fly) is left out, never guessed."""
    out = []
    for scen, name in png_names(list(scenarios)).items():
        path = folder / name
        try:
            if path.is_symlink() or not path.is_file() or path.stat().st_size > MAX_PNG:
                continue
            data = path.read_bytes()
        except OSError:
            continue
        if data.startswith(b"\x89PNG\r\n\x1a\n"):
            out.append((scen, data))
    return out


def student_html(student: StudentResult, pictures: Sequence[tuple[str, bytes]] = (), *,
                 show_hidden: bool = False) -> str:
    """The text of a student's ``index.html``: score, verdict, message, the checks and their
    messages, and ``pictures`` ((scenario, PNG bytes)) embedded. Hidden checks are listed as
    hidden (points possible only) unless ``show_hidden``."""
    sid = _h(student.id, 200)
    parts = [f"<h1>wblab grade: {sid}</h1>\n"]
    if show_hidden:
        parts.append("<p class=\"note\"><strong>Staff copy:</strong> hidden checks and the "
                     "program's output are shown; do not hand this page to the student.</p>\n")
    parts.append("<ul>\n"
                 f"<li><strong>Score:</strong> <span id=\"score\">{points_text(student.score)}</span> / "
                 f"{points_text(student.max_score)}</li>\n"
                 f"<li><strong>Verdict:</strong> {_h(student.verdict, 40)}</li>\n"
                 f"<li><strong>Isolation:</strong> {_h(student.isolation or 'none (nothing ran)', 40)}</li>\n"
                 f"<li><strong>Message:</strong> {_h(student.message, 4000)}</li>\n</ul>\n")
    if student.infrastructure_error:
        parts.append("<p><strong>The grader failed on this submission (not the student's fault).</strong></p>\n")
    rows = []
    for c in student.checks:
        if is_visible(c, show_hidden):
            cls, text = _result_cell(c)
            rows.append(f"<tr><td>{_h(c.scenario, 300)}</td><td>{_h(c.name, 300)}</td>"
                        f"<td class=\"{cls}\">{text}</td>"
                        f"<td class=\"num\">{_h(measured_cell(c))}</td>"
                        f"<td class=\"num\">{_h(bound_cell(c))}</td>"
                        f"<td class=\"num\">{points_text(c.score)} / {points_text(c.max_score)}</td>"
                        f"<td class=\"msg\">{_h(c.message, 1000)}</td></tr>")
        else:
            rows.append(f"<tr class=\"hidden\"><td>{_h(c.scenario, 300)}</td><td>{_h(c.name, 300)}</td>"
                        "<td>hidden</td><td class=\"num\">hidden</td><td class=\"num\">hidden</td>"
                        f"<td class=\"num\">hidden / {points_text(c.max_score)}</td><td class=\"msg\">hidden</td></tr>")
    parts.append("<h2>Checks</h2>\n<table id=\"checks\">\n<thead><tr><th>Scenario</th><th>Check</th>"
                 "<th>Result</th><th class=\"num\">Measured</th><th class=\"num\">Bound</th>"
                 "<th class=\"num\">Points</th><th>Message</th></tr></thead>\n<tbody>\n"
                 + "\n".join(rows) + "\n</tbody>\n</table>\n")
    if pictures:
        parts.append("<h2>Responses</h2>\n")
        for scen, data in pictures:
            uri = "data:image/png;base64," + base64.b64encode(data).decode("ascii")
            parts.append(f"<figure><img src=\"{uri}\" alt=\"{_h(scen, 300)}\">"
                         f"<figcaption>{_h(scen, 300)}</figcaption></figure>\n")
    if show_hidden and (student.stdout or student.stderr):
        for label, text in (("standard output", student.stdout), ("standard error", student.stderr)):
            if text:
                parts.append(f"<h2>The program's {label}</h2>\n"
                             f"<pre>{_h(text, MAX_OUTPUT, multiline=True)}</pre>\n")
    return _page(f"wblab grade: {sid}", "".join(parts))


def write_student_page(out_dir: Path | str, student: StudentResult, scenarios: Sequence[str], *,
                       show_hidden: bool = False) -> Path:
    """Write ``<out_dir>/<safe id>/index.html`` beside the PNGs the student report wrote for
    ``scenarios`` (embedded from there); returns its path."""
    folder = student_dir(out_dir, student.id)
    page = folder / INDEX
    # Names over every scenario, as the student report gives them; embedded, only the pictures
    # the student may see (a file left by an earlier staff copy is not one of them).
    allowed = set(pictured(student, list(scenarios), show_hidden))
    pictures = [(scen, data) for scen, data in student_pictures(folder, scenarios) if scen in allowed]
    atomic_write_text(page, student_html(student, pictures, show_hidden=show_hidden))
    return page


# The class page ---------------------------------------------------------------------------------

def histogram_svg(scores: Sequence[float], max_score: float, bins: int = 10) -> str:
    """An inline SVG bar chart of ``scores`` in ``bins`` equal bins over [0, max_score] (the top
    bin closed, so a full score counts). Scores outside the range are clipped into the end bins."""
    counts = [0] * bins
    top = max_score if max_score and max_score > 0 else max([*scores, 1.0])
    edges = [top * i / bins for i in range(bins + 1)]
    for s in scores:
        k = min(int(min(max(s / top, 0.0), 1.0) * bins), bins - 1)
        # s / top * bins rounds: 29.999999999999996 / 100 * 10 is 3.0; the edges decide.
        while k > 0 and s < edges[k]:
            k -= 1
        while k < bins - 1 and s >= edges[k + 1]:
            k += 1
        counts[k] += 1
    w, h, pad, bar = 480, 180, 28, 36
    tallest = max(counts) or 1
    parts = [f"<svg id=\"histogram\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" "
             f"height=\"{h + 2 * pad + 16}\" role=\"img\" aria-label=\"histogram of the scores\">"]
    for i, n in enumerate(counts):
        x = pad + i * (bar + 2)
        bh = round(h * n / tallest, 2)
        lo, hi = fmt_number(top * i / bins), fmt_number(top * (i + 1) / bins)
        parts.append(f"<rect class=\"bin\" data-count=\"{n}\" x=\"{x}\" y=\"{round(pad + h - bh, 2)}\" "
                     f"width=\"{bar}\" height=\"{bh}\" fill=\"#4878a8\">"
                     f"<title>{lo}–{hi}: {n}</title></rect>")
        if n:
            parts.append(f"<text x=\"{x + bar / 2}\" y=\"{round(pad + h - bh - 4, 2)}\" "
                         f"font-size=\"11\" text-anchor=\"middle\">{n}</text>")
        parts.append(f"<text x=\"{x}\" y=\"{pad + h + 14}\" font-size=\"10\" "
                     f"text-anchor=\"middle\">{lo}</text>")  # at the bin's lower edge
    right = pad + bins * (bar + 2) - 2
    parts.append(f"<text x=\"{right}\" y=\"{pad + h + 14}\" font-size=\"10\" text-anchor=\"middle\">"
                 f"{fmt_number(top)}</text>"
                 f"<text x=\"{pad + bins * (bar + 2) / 2}\" y=\"{pad + h + 28}\" font-size=\"11\" "
                 "text-anchor=\"middle\">score (the last bar includes the top score)</text>")
    parts.append(f"<line x1=\"{pad}\" y1=\"{pad + h}\" x2=\"{right}\" y2=\"{pad + h}\" "
                 "stroke=\"#333\"/></svg>")
    return "".join(parts)


def student_href(student_id: str) -> str:
    """The relative URL of a student's page from the class index: their folder (as
    :func:`student_dir` names it) percent-encoded, then ``index.html``."""
    return quote(student_dir(".", student_id).name, safe="") + "/" + INDEX


def _check_keys(run: GradeRun, stats: dict[str, Any]) -> list[tuple[str, str]]:
    keys = [(r["scenario"], r["name"]) for r in stats.get("checks", [])]
    seen = set(keys)
    for s in sorted(run.students, key=lambda s: s.id):  # a check only the grader's failures have
        for c in s.checks:
            if (c.scenario, c.name) not in seen:
                seen.add((c.scenario, c.name))
                keys.append((c.scenario, c.name))
    return keys


def _groups_html(groups: Sequence[Sequence[str]]) -> str:
    if not groups:
        return "<p>none</p>\n"
    return "<ul>\n" + "".join(f"<li>{', '.join(_h(i, 200) for i in g)}</li>\n" for g in groups) + "</ul>\n"


def class_html(run: GradeRun, stats: dict[str, Any], pages: set[str] | None = None) -> str:
    """The text of the class ``index.html`` (staff only: every student, every check).
    ``pages``: the ids whose own page exists (None: all); the others are not linked."""
    students = sorted(run.students, key=lambda s: (str(s.id), s.submission_hash))
    keys = _check_keys(run, stats)
    isolations = sorted({s.isolation for s in students if s.isolation})
    title = _h(run.rubric_name, 200)
    parts = [f"<h1>wblab grade: {title}</h1>\n",
             f"<p>{len(students)} submission{'s' if len(students) != 1 else ''}"
             + (f", {len(run.not_graded)} not graded" if run.not_graded else "")
             + (f"; isolation: {_h(', '.join(isolations), 200)}" if isolations else "")
             + f"; rubric <code>{_h(run.rubric_path, 300)}</code>; wblab {_h(run.wblab_version, 40)}."
             "</p>\n<p class=\"note\">For staff: this page shows every student and every check, "
             "hidden ones included. Each student's own page (linked) shows only what they may see.</p>\n"]
    head = ["<th data-type=\"text\">Student</th>", "<th data-type=\"number\" class=\"num\">Score</th>",
            "<th data-type=\"text\">Verdict</th>"]
    head += [f"<th data-type=\"number\" class=\"num\">{_h(name, 200)}<br><small>{_h(scen, 200)}</small></th>"
             for scen, name in keys]
    rows = []
    for s in students:
        by_key = {(c.scenario, c.name): c for c in s.checks}
        name = (f"<a href=\"{student_href(s.id)}\">{_h(s.id, 200)}</a>" if pages is None or s.id in pages
                else f"{_h(s.id, 200)} (no page: its report was not written)")
        cells = [f"<td data-sort=\"{_h(s.id, 200)}\">{name}</td>",
                 f"<td class=\"num\" data-sort=\"{fmt_number(s.score) or 0}\">{points_text(s.score)} / {points_text(s.max_score)}</td>",
                 f"<td>{_h(s.verdict, 40)}</td>"]
        for key in keys:
            c = by_key.get(key)
            if c is None:
                cells.append("<td class=\"num\" data-sort=\"-1\">—</td>")
                continue
            cls, text = _result_cell(c)
            cells.append(f"<td class=\"num {cls}\" data-sort=\"{fmt_number(c.score) or 0}\" "
                         f"title=\"{_h(c.message, 500)}\">{text} ({points_text(c.score)})</td>")
        rows.append(f"<tr data-id=\"{_h(s.id, 200)}\">" + "".join(cells) + "</tr>")
    parts.append("<h2>Students</h2>\n<p class=\"note\">Click a column's header to sort by it "
                 "(again to reverse).</p>\n<div class=\"wide\"><table id=\"class-table\" class=\"sortable\">\n"
                 "<thead><tr>" + "".join(head) + "</tr></thead>\n<tbody>\n" + "\n".join(rows)
                 + "\n</tbody>\n</table></div>\n")
    if run.not_graded:
        parts.append("<h2>Not graded</h2>\n<ul>\n" + "".join(
            f"<li>{_h(n.get('entry', ''), 200)}: {_h(n.get('reason', ''), 500)}</li>\n"
            for n in run.not_graded) + "</ul>\n")
    scores = [float(s.score) for s in students if not s.infrastructure_error]
    parts.append(statistics_html(stats, scores))
    return _page(f"wblab grade: {title}", "".join(parts), script=_SORT_JS)


def statistics_html(stats: dict[str, Any], scores: Sequence[float] = ()) -> str:
    """The class statistics as HTML: scores and the histogram of ``scores``, per-check pass
    rates, the checks most failed, identical and same-shape submissions."""
    sc = stats["scores"]
    parts = ["<h2>Scores</h2>\n<table id=\"score-stats\">\n"]
    rows = [("graded", str(sc["count"]))]
    if sc["count"]:
        rows += [("mean", points_text(sc["mean"])), ("median", points_text(sc["median"])),
                 ("standard deviation (population)", points_text(sc["stdev"])),
                 ("min", points_text(sc["min"])), ("max", points_text(sc["max"])),
                 ("out of", points_text(sc["max_score"]))]
    parts += [f"<tr><th>{k}</th><td class=\"num\">{v}</td></tr>\n" for k, v in rows]
    parts.append("</table>\n")
    if sc["excluded"]:
        parts.append("<p class=\"note\">Left out (the grader failed on them, so they have no real "
                     f"score): {', '.join(_h(i, 200) for i in sc['excluded'])}.</p>\n")
    parts.append(histogram_svg(scores, sc["max_score"] or 0) + "\n")
    parts.append("<h2>Checks</h2>\n<table id=\"check-rates\">\n<thead><tr><th>Scenario</th><th>Check</th>"
                 "<th class=\"num\">Passed</th><th class=\"num\">Failed</th><th class=\"num\">Not scored</th>"
                 "<th class=\"num\">Pass rate</th></tr></thead>\n<tbody>\n")
    for r in stats["checks"]:
        rate = rate_text(r["pass_rate"])
        parts.append(f"<tr><td>{_h(r['scenario'], 300)}</td><td>{_h(r['name'], 300)}</td>"
                     f"<td class=\"num\">{r['passed']}</td><td class=\"num\">{r['failed']}</td>"
                     f"<td class=\"num\">{r['not_scored']}</td><td class=\"num\">{rate}</td></tr>\n")
    parts.append(f"</tbody>\n</table>\n<p class=\"note\">{html.escape(NOT_SCORED_NOTE)}</p>\n"
                 "<h2>Most failed</h2>\n")
    mf = stats["most_failed"]
    parts.append("<ol>\n" + "".join(f"<li>{_h(r['scenario'], 300)} / {_h(r['name'], 300)}: failed by "
                                    f"{r['failed']} of {r['total']}</li>\n" for r in mf) + "</ol>\n"
                 if mf else "<p>none</p>\n")
    parts.append("<h2>Identical submissions</h2>\n<p class=\"note\">The same files, byte for byte "
                 "(the same submission hash).</p>\n<div id=\"identical\">" + _groups_html(stats["identical"])
                 + "</div>\n<h2>The same program after renaming and reformatting</h2>\n"
                 "<p class=\"note\">The graded file's syntax tree with the names it defines replaced "
                 "in order of appearance, comments, docstrings and layout ignored; a changed "
                 "constant makes another program. Identical submissions (above) are not listed "
                 "again.</p>\n<div id=\"same-shape\">")
    if not stats["compared"]:
        parts.append("<p>not compared (the submissions were not at hand)</p>\n")
    else:
        parts.append(_groups_html(new_shape_groups(stats)))
        if stats["not_compared"]:
            parts.append("<p>Not compared: " + "; ".join(
                f"{_h(d['id'], 200)} ({_h(d['reason'], 300)})" for d in stats["not_compared"]) + ".</p>\n")
    parts.append("</div>\n")
    return "".join(parts)


def _class_file(out: Path, name: str) -> Path:
    """``out/name``, unless a student's folder took that name (an id ``index.html`` is a legal
    folder name): then ``out/name`` with ``+class`` before the suffix, which no student folder
    can be called (:func:`safe_filename` never keeps a ``+``)."""
    path = out / name
    if path.is_dir() or path.is_symlink():
        stem, dot, suffix = name.rpartition(".")
        path = out / f"{stem}+class{dot}{suffix}"
    return path


def write_class_report(out_dir: Path | str, run: GradeRun, stats: dict[str, Any]) -> Path:
    """Write ``<out_dir>/index.html`` and ``<out_dir>/summary.md`` (the class statistics) for
    staff; returns the index's path."""
    out = Path(out_dir)
    index = _class_file(out, INDEX)
    # A student whose report failed (the grader's fault) has no page: no dead link to it.
    pages = {s.id for s in run.students if (student_dir(out, s.id) / INDEX).is_file()}
    atomic_write_text(index, class_html(run, stats, pages))
    atomic_write_text(_class_file(out, "summary.md"),
                      statistics_markdown(stats, rubric_name=run.rubric_name))
    return index
