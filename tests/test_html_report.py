"""``--report-dir``'s HTML pages: what a student's page may and may not show, escaping and
folder safety for hostile ids, self-containment and deterministic bytes — and, in a real headless
Chromium driven over the DevTools protocol, that the pages load from disk with no console error
or exception, every image decodes, the class table lists the run's students, and clicking a
header sorts it.

Chromium (Debian's ``chromium``) is skipped with a reason when absent, except under CI (the
environment variable ``CI`` set), where its absence is a failure: CI installs it (.ci/run)."""

from __future__ import annotations

import base64
import html.parser
import io
import json
import os
import queue
import re
import shutil
import subprocess
import threading
import time
from pathlib import Path
from urllib.parse import unquote

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from cli_helpers import assert_one_line_error, run

from wblab.grade.reports.class_stats import class_statistics
from wblab.grade.reports.html_report import (class_html, histogram_svg, student_href, student_html,
                                             write_class_report, write_student_page)
from wblab.grade.results import CheckResult, GradeRun, StudentResult

ROOT = Path(__file__).resolve().parents[1]
HOSTILE = '<script>alert("x")</script>'
# A folder name cannot hold "/": an unclosed <script> would swallow the rest of the page if it
# were not escaped, and the quote and the onerror break out of an attribute.
HOSTILE_DIR = '<script>alert("x")<img src=x onerror=alert(1)>'
EVENT_TIMEOUT = 90.0  # seconds: a busy 2-core machine shared by several runs


def _check(name, scen, passed, vis="visible", msg=None, measured=1.25):
    return CheckResult(name, scen, 5.0 if passed else 0.0, 5.0, passed, measured, 2.0,
                       msg or f"{name} measured {measured}", visibility=vis)


def _student(sid="alice", **kw):
    checks = [_check("rise", "pitch step", True), _check("secret bound", "yaw step", False, "hidden",
                                                         msg="SECRET-MESSAGE 7.77", measured=7.77)]
    return StudentResult(sid, 5.0, 10.0, "ok", kw.pop("message", "ran"), checks,
                         stdout=kw.pop("stdout", "printed PRINTED-LINE"), **kw)


# The student's page, without a browser ----------------------------------------------------------

def test_a_students_page_withholds_hidden_checks_unless_show_hidden():
    page = student_html(_student())
    assert "secret bound" in page and "hidden / 5" in page  # listed, with the points possible
    assert "SECRET-MESSAGE" not in page and "7.77" not in page
    assert "PRINTED-LINE" not in page  # the program's output is for staff
    staff = student_html(_student(), show_hidden=True)
    assert "SECRET-MESSAGE 7.77" in staff and "PRINTED-LINE" in staff and "Staff copy" in staff


def test_a_students_page_gives_measured_values_and_bounds_with_units_and_not_scored_apart():
    """The page says what summary.md says: each metric's unit beside the number, and a check a
    stopped scenario skipped as "not scored", never as failed."""
    from wblab.grade.results import NOT_SCORED

    checks = [CheckResult("rise", "pitch step", 15.0, 15.0, True, 0.7123, 1.0, "rise time 0.712 s ≤ 1 s",
                          metric="rise_time", signal="theta"),
              CheckResult("overshoot", "pitch step", 0.0, 10.0, False, 23.5, 15.0, "overshoot 23.5 % > 15 %",
                          metric="overshoot", signal="theta"),
              CheckResult("settle", "yaw step", 0.0, 10.0, False, None, 4.0,
                          f"{NOT_SCORED}: the scenario stopped at t = 2.00 s", metric="settling_time")]
    page = student_html(StudentResult("s", 15.0, 35.0, "exception", "stopped", checks))
    assert "0.7123 s" in page and "≤ 1 s" in page and "23.5 %" in page and "≤ 15 %" in page
    assert '<td class="not_scored">not scored</td>' in page
    assert page.count('<td class="failed">failed</td>') == 1


def test_everything_a_student_chose_is_escaped():
    s = _student(HOSTILE, message='<img src=x onerror="alert(1)"> & co', stdout="</pre><script>1</script>")
    for page in (student_html(s, show_hidden=True), class_html(_run([s]), class_statistics(_run([s])))):
        assert "<script>alert" not in page and "<img src=x" not in page and "</pre><script>" not in page
        assert "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;" in page
        assert len(re.findall(r"<script>", page)) <= 1  # only the class page's own sorter


def test_pages_load_nothing_from_anywhere(tmp_path):
    s = _student(message="see http://example.com/x.png")
    for page in (student_html(s), class_html(_run([s]), class_statistics(_run([s])))):
        tags = re.findall(r"<(?:img|script|link|iframe|object|embed|source)\b[^>]*>", page)
        for tag in tags:
            for url in re.findall(r'(?:src|href)="([^"]*)"', tag):
                assert url.startswith("data:"), tag
        assert "<link" not in page and "@import" not in page and "url(" not in page
        assert "default-src 'none'" in page  # and the CSP forbids what slipped through


def test_hostile_ids_stay_in_the_report_folder_and_links_find_their_page(tmp_path):
    out = tmp_path / "R"
    ids = ["../x", HOSTILE, "a b%2F", "index.html", "ok"]
    students = [_student(i) for i in ids]
    for s in students:
        page = write_student_page(out, s, [])
        assert page.resolve().parent.parent == out.resolve()  # R/<one folder>/index.html
    index = write_class_report(out, _run(students), class_statistics(_run(students)))
    assert index.parent == out and index.name != "index.html"  # a student's folder took the name
    assert not (tmp_path / "x").exists()
    hrefs = re.findall(r'<a href="([^"]+)">', index.read_text())
    assert len(hrefs) == len(ids)
    for href in hrefs:
        assert "/" not in unquote(href.rsplit("/", 1)[0])  # one folder down, no ../
        target = out / unquote(href)
        assert target.is_file(), href
    assert {student_href(i) for i in ids} == set(hrefs)


def test_the_class_page_links_only_pages_that_were_written(tmp_path):
    """A student whose report could not be written (the grader failed there: 'infrastructure')
    has no index.html; the class page linked it anyway, a dead link on the page staff use to
    find them. Their row stays, with the id as text and why there is no page."""
    out = tmp_path / "R"
    written, missing = _student("alice"), _student("bob", infrastructure_error=True)
    write_student_page(out, written, [])
    run_ = _run([written, missing])
    index = write_class_report(out, run_, class_statistics(run_)).read_text()
    hrefs = re.findall(r'<a href="([^"]+)">', index)
    assert hrefs == [student_href("alice")]
    rows = _Rows()
    rows.feed(index)
    assert rows.ids == ["alice", "bob"]
    assert "bob (no page: its report was not written)" in index


def test_the_same_results_give_the_same_bytes(tmp_path):
    students = [_student("b"), _student("a", submission_hash="h"), _student("c", submission_hash="h")]
    one, two = tmp_path / "one", tmp_path / "two"
    for out, order in ((one, students), (two, students[::-1])):
        run_ = _run(order)
        write_class_report(out, run_, class_statistics(run_))
        for s in order:
            write_student_page(out, s, [])
    for f in sorted(p.relative_to(one) for p in one.rglob("*.html")):
        assert (one / f).read_bytes() == (two / f).read_bytes(), f


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0, 100, allow_nan=False) | st.sampled_from(
    [float(np.nextafter(10.0 * k, d)) for k in range(11) for d in (-1, 200)
     if 0 <= np.nextafter(10.0 * k, d) <= 100] + [10.0 * k for k in range(11)]), max_size=40))
def test_the_histogram_counts_as_numpy_does(scores):
    """numpy.histogram's bins are half-open but the last, closed, as the page's are; values a
    rounding away from an edge are where a plain s / top * bins goes wrong."""
    svg = histogram_svg(scores, 100.0)
    counts = [int(c) for c in re.findall(r'class="bin" data-count="(\d+)"', svg)]
    expected, _ = np.histogram(scores, bins=10, range=(0.0, 100.0))
    assert counts == expected.tolist()


def test_show_hidden_needs_a_report_dir(tmp_path):
    r = run("grade", ROOT / "submissions" / "frank_syntax", "--show-hidden",
            "--results-dir", tmp_path / "res")
    assert_one_line_error(r, "--show-hidden", "--report-dir")


def test_a_report_dir_that_cannot_be_a_folder_is_refused_before_anyone_is_graded(tmp_path):
    """As --out is: a --report-dir that is a file (or under one) was found only after the whole
    class was graded, and every student's record said 'infrastructure' (their reports could
    not be written); it is one line, exit status 2, and no result is written."""
    afile = tmp_path / "afile"
    afile.write_text("x")
    for bad, why in ((afile, "not a folder"), (afile / "R", "is a file")):
        r = run("grade", ROOT / "submissions" / "alice_good", "--report-dir", bad,
                "--results-dir", tmp_path / "res")
        assert_one_line_error(r, f"--report-dir {bad}", why)
        assert not (tmp_path / "res").exists()


def test_the_class_pages_say_a_check_requires_skipped_is_not_scored_too():
    """On Lab 6, dave_wrong_fe's "PWM within limits (pitch)" is not scored because the pitch
    rise time it requires earned nothing, although his code ran to the end: the class page and
    summary.md said not scored meant "the code did not run that far", which a TA would take as
    a crash that did not happen."""
    from wblab.grade.reports.class_stats import statistics_markdown

    skipped = CheckResult("pwm", "pitch step", 0.0, 5.0, False, 0.0, None,
                          "not scored: 'pitch rise time' earned no credit (PWM commands stayed in [0, 100])",
                          metric="pwm_limits")
    run_ = _run([StudentResult("dave", 0.0, 5.0, "ok", "ran to the end of every scenario", [skipped])])
    stats = class_statistics(run_)
    assert stats["checks"][0]["not_scored"] == 1
    for text in (class_html(run_, stats), statistics_markdown(stats)):
        note = re.search(r"Not scored: [^<\n]*", text)[0]
        assert "requires" in note and "did not run that far" not in note, note


def test_a_failing_code_comparison_still_leaves_the_class_page(tmp_path, monkeypatch):
    """The comparison of the students' code is the statistic that reads their files; when it
    failed, the run warned and wrote no class page at all (no table of the students, no score
    statistics). Now the rest of the statistics and the page are written, "not compared"."""
    import wblab.grade.reports.class_stats as cs

    def broken(submissions):
        raise RuntimeError("comparison broke")

    monkeypatch.setattr(cs, "shape_groups", broken)
    r = run("grade", ROOT / "submissions" / "alice_good", "--report-dir", tmp_path / "R",
            "--results-dir", tmp_path / "res", "-f", "json", "-o", tmp_path / "c.json")
    assert r.exit_code == 0, r.stdout + r.stderr
    assert "comparison broke" in r.stderr
    page = (tmp_path / "R" / "index.html").read_text()
    assert "alice_good" in page and "not compared" in page
    stats = json.loads((tmp_path / "c.json").read_text())["statistics"]
    assert stats["scores"]["count"] == 1 and stats["compared"] is False


def _run(students):
    return GradeRun("Lab 6 <b>", "rubrics/lab6.toml", "0" * 64, 6, "0.1.0", list(students))


# A real class, graded once for the module -------------------------------------------------------

@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """alice_good, frank_syntax and a byte-for-byte copy of alice under a hostile id, graded on
    lab6 (one hidden check) with --report-dir and a JSON report to compare against."""
    tmp = tmp_path_factory.mktemp("html")
    cls = tmp / "class"
    for name in ("alice_good", "frank_syntax"):
        shutil.copytree(ROOT / "submissions" / name, cls / name)
    shutil.copytree(ROOT / "submissions" / "alice_good", cls / HOSTILE_DIR)
    r = run("grade", cls, "--results-dir", tmp / "res", "-f", "json", "-o", tmp / "class.json",
            "--report-dir", tmp / "R")
    assert r.exit_code == 0, r.stdout + r.stderr
    doc = json.loads((tmp / "class.json").read_text())
    return tmp, doc


class _Rows(html.parser.HTMLParser):
    """The data-id of every row of the class table, in source order (what a browser without
    JavaScript shows)."""

    def __init__(self):
        super().__init__()
        self.ids, self.inside = [], False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self.inside = a.get("id") == "class-table"
        if tag == "tr" and self.inside and "data-id" in a:
            self.ids.append(a["data-id"])


def test_the_report_dir_holds_the_class_and_student_pages(graded):
    tmp, doc = graded
    R = tmp / "R"
    ids = [s["id"] for s in doc["students"]]
    rows = _Rows()
    rows.feed((R / "index.html").read_text())
    assert rows.ids == sorted(ids)  # the default order with JavaScript off
    assert (R / "summary.md").is_file()
    stats = doc["statistics"]
    assert stats["identical"] == [sorted(["alice_good", HOSTILE_DIR])]
    assert stats["same_shape"] == [sorted(["alice_good", HOSTILE_DIR])]
    summary = (R / "summary.md").read_text()
    assert r"frank\_syntax (controller.py does not parse)" in summary  # not compared
    assert summary.count("alice\\_good") == 1  # the identical pair, not listed again as same shape
    for s in doc["students"]:
        folder = R / unquote(student_href(s["id"])).rsplit("/", 1)[0]
        page = (folder / "index.html").read_text()
        pngs = sorted(folder.glob("*.png"))
        assert page.count("data:image/png;base64,") == len(pngs)
        for p in pngs:  # each picture embedded is the file the student report drew
            assert base64.b64encode(p.read_bytes()).decode() in page
        # never a classmate, never a statistic
        for other in ids:
            if other != s["id"]:
                assert _esc(other) not in page
        assert "Identical" not in page and "Pass rate" not in page
        hidden = [c for c in s["checks"] if c["visibility"] == "hidden"]
        assert hidden, "lab6 has a hidden check"
        for c in hidden:
            assert c["message"] not in page
    staff_json = (tmp / "res" / "summary.json").read_text()
    assert '"statistics"' in staff_json


def _esc(text):
    import html as h

    return h.escape(text, quote=True)


def test_show_hidden_writes_a_staff_copy(tmp_path):
    r = run("grade", ROOT / "submissions" / "alice_good", "--results-dir", tmp_path / "res",
            "-f", "json", "-o", tmp_path / "c.json", "--report-dir", tmp_path / "R", "--show-hidden")
    assert r.exit_code == 0, r.stdout + r.stderr
    (s,) = json.loads((tmp_path / "c.json").read_text())["students"]
    page = (tmp_path / "R" / "alice_good" / "index.html").read_text()
    hidden = [c for c in s["checks"] if c["visibility"] == "hidden"]
    assert hidden and all(_esc(c["message"]) in page for c in hidden)
    assert "Staff copy" in page


# The browser --------------------------------------------------------------------------------------

def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class DevTools:
    """A minimal Chrome DevTools Protocol client over one WebSocket (websocket-client): commands
    wait for their answer; events are queued for :meth:`wait_event` and kept in :attr:`events`."""

    def __init__(self, url: str):
        import websocket

        # suppress_origin: Chromium refuses a DevTools WebSocket that sends an Origin header.
        self.ws = websocket.create_connection(url, timeout=EVENT_TIMEOUT, suppress_origin=True)
        self.next_id = 0
        self.events: list[dict] = []
        self._pending: queue.Queue = queue.Queue()

    def send(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        self.ws.send(json.dumps(msg))
        deadline = time.monotonic() + EVENT_TIMEOUT
        while time.monotonic() < deadline:
            reply = json.loads(self.ws.recv())
            if reply.get("id") == self.next_id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            if "method" in reply:
                self.events.append(reply)
        raise TimeoutError(method)

    def wait_event(self, method: str, session: str, since: int) -> dict:
        """The first ``method`` event of ``session`` from index ``since`` of :attr:`events`."""
        deadline = time.monotonic() + EVENT_TIMEOUT
        k = since
        while True:
            while k < len(self.events):
                e = self.events[k]
                k += 1
                if e.get("method") == method and e.get("sessionId") == session:
                    return e
            if time.monotonic() > deadline:
                raise TimeoutError(f"no {method} within {EVENT_TIMEOUT} s")
            msg = json.loads(self.ws.recv())
            if "method" in msg:
                self.events.append(msg)


class Tab:
    """One page target of the browser, with the console errors and exceptions it raised."""

    def __init__(self, cdp: DevTools, *, javascript: bool = True):
        self.cdp = cdp
        target = cdp.send("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = cdp.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        self.target = target
        for domain in ("Page", "Runtime", "Log"):
            self.send(f"{domain}.enable")
        if not javascript:
            self.send("Emulation.setScriptExecutionDisabled", {"value": True})
        self.send("Emulation.setDeviceMetricsOverride",
                  {"width": 1280, "height": 900, "deviceScaleFactor": 1, "mobile": False})

    def send(self, method, params=None):
        return self.cdp.send(method, params, self.session)

    def open(self, path: Path) -> None:
        self.mark = len(self.cdp.events)
        self.send("Page.navigate", {"url": path.resolve().as_uri()})
        self.cdp.wait_event("Page.loadEventFired", self.session, self.mark)

    def js(self, expression: str):
        got = self.send("Runtime.evaluate", {"expression": expression, "returnByValue": True})
        assert "exceptionDetails" not in got, got
        return got["result"].get("value")

    def errors(self) -> list[str]:
        """Console errors, uncaught exceptions and browser log errors (a blocked or failed load,
        a CSP violation) since the last :meth:`open`."""
        out = []
        for e in self.cdp.events[self.mark:]:
            if e.get("sessionId") != self.session:
                continue
            p = e.get("params", {})
            if e["method"] == "Runtime.exceptionThrown":
                out.append("exception: " + json.dumps(p.get("exceptionDetails", {}))[:500])
            elif e["method"] == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append("console: " + json.dumps(p.get("args", []))[:500])
            elif e["method"] == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
                out.append("log: " + p["entry"].get("text", "")[:500])
        return out

    def click(self, selector: str) -> None:
        """A real mouse click (pressed and released) at the middle of ``selector``'s element."""
        x, y = self.js(f"(function(){{var e=document.querySelector({json.dumps(selector)});"
                       "e.scrollIntoView({block:'center'});var r=e.getBoundingClientRect();"
                       "return [r.left + r.width / 2, r.top + r.height / 2];})()")
        for kind in ("mousePressed", "mouseReleased"):
            self.send("Input.dispatchMouseEvent", {"type": kind, "x": x, "y": y, "button": "left",
                                                   "clickCount": 1})

    def screenshot(self) -> bytes:
        return base64.b64decode(self.send("Page.captureScreenshot", {"format": "png"})["data"])

    def images(self):
        return self.js("Array.from(document.images).map(i => [i.complete, i.naturalWidth])")


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    """One headless Chromium for the module, and its DevTools connection."""
    exe = _chromium()
    if exe is None:
        msg = "chromium is not installed (apt-get install chromium): the browser tests need it"
        if os.environ.get("CI"):
            pytest.fail(msg + "; CI installs it, so its absence there is a failure")
        pytest.skip(msg)
    try:
        import websocket  # noqa: F401
    except ImportError:
        msg = "websocket-client is not installed (pip install -e '.[test]')"
        if os.environ.get("CI"):
            pytest.fail(msg)
        pytest.skip(msg)
    profile = tmp_path_factory.mktemp("chromium-profile")
    # --no-sandbox: the browser's own sandbox cannot start as root (CI runs as root).
    proc = subprocess.Popen([exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                             "--no-default-browser-check", "--disable-extensions",
                             "--remote-debugging-port=0", f"--user-data-dir={profile}", "about:blank"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [lines.put(l) for l in proc.stderr], daemon=True).start()
    url, seen, deadline = None, [], time.monotonic() + EVENT_TIMEOUT
    while url is None and time.monotonic() < deadline:
        try:
            line = lines.get(timeout=1.0)
        except queue.Empty:
            if proc.poll() is not None:
                break
            continue
        seen.append(line)
        m = re.search(r"DevTools listening on (ws://\S+)", line)
        url = m.group(1) if m else None
    if url is None:
        proc.kill()
        pytest.fail("chromium did not print its DevTools address: " + "".join(seen[-20:]))
    cdp = DevTools(url)
    try:
        yield cdp
    finally:
        try:
            cdp.send("Browser.close")
        except Exception:
            pass
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _not_blank(png: bytes) -> None:
    from PIL import Image

    img = Image.open(io.BytesIO(png)).convert("L")
    assert img.size[0] >= 800 and img.size[1] >= 600
    colours = img.getcolors(maxcolors=1 << 16) or []
    assert len(colours) > 20, "the screenshot is (nearly) one colour"
    dark = sum(n for n, level in colours if level < 128)
    assert dark > 0.002 * img.size[0] * img.size[1], "hardly any text or lines on the page"


def test_the_harness_sees_errors_and_broken_images(browser, tmp_path):
    """The checks below mean something only if a broken page fails them."""
    bad = tmp_path / "bad.html"
    bad.write_text("<!DOCTYPE html><html><body><img src=\"missing.png\">"
                   "<script>console.error('boom'); throw new Error('thrown');</script></body></html>")
    tab = Tab(browser)
    tab.open(bad)
    assert [ok and w > 0 for ok, w in tab.images()] == [False]
    errors = tab.errors()
    assert any("thrown" in e for e in errors) and any("boom" in e for e in errors), errors


def test_the_class_page_in_a_browser(browser, graded):
    tmp, doc = graded
    tab = Tab(browser)
    tab.open(tmp / "R" / "index.html")
    ids = [s["id"] for s in doc["students"]]
    row_ids = "Array.from(document.querySelectorAll('#class-table tbody tr')).map(r => r.dataset.id)"
    assert tab.js(row_ids) == sorted(ids)
    assert all(ok and w > 0 for ok, w in tab.images())
    counted = tab.js("Array.from(document.querySelectorAll('#histogram rect.bin'))"
                     ".reduce((n, r) => n + Number(r.dataset.count), 0)")
    assert counted == sum(1 for s in doc["students"] if not s["infrastructure_error"])
    links = tab.js("Array.from(document.querySelectorAll('#class-table a')).map(a => a.href)")
    assert len(links) == len(ids)
    for link in links:  # each link resolves to a page that exists
        assert link.startswith("file://") and Path(unquote(link[len("file://"):])).is_file(), link
    _not_blank(tab.screenshot())

    # Clicking "Score" sorts ascending (ties keep the id order), again descending.
    by_score = sorted(doc["students"], key=lambda s: s["score"])  # stable on the id order
    tab.click("#class-table thead th:nth-child(2)")
    assert tab.js(row_ids) == [s["id"] for s in by_score]
    tab.click("#class-table thead th:nth-child(2)")
    descending = sorted(doc["students"], key=lambda s: -s["score"])
    assert tab.js(row_ids) == [s["id"] for s in descending]
    tab.click("#class-table thead th:nth-child(1)")
    assert tab.js(row_ids) == sorted(ids)
    assert tab.errors() == []


def test_the_class_page_without_javascript(browser, graded):
    tmp, doc = graded
    tab = Tab(browser, javascript=False)
    tab.open(tmp / "R" / "index.html")
    # Runtime.evaluate still runs with the page's scripts disabled; the sorter did not run
    # (it gives each header a title), and the rows are in id order.
    assert tab.js("Array.from(document.querySelectorAll('#class-table th')).every(th => !th.title)")
    assert tab.js("Array.from(document.querySelectorAll('#class-table tbody tr')).map(r => r.dataset.id)") \
        == sorted(s["id"] for s in doc["students"])
    assert tab.errors() == []


def test_each_students_page_in_a_browser(browser, graded):
    tmp, doc = graded
    tab = Tab(browser)
    for s in doc["students"]:
        page = tmp / "R" / unquote(student_href(s["id"]))
        tab.open(page)
        assert tab.errors() == [], s["id"]
        images = tab.images()
        assert len(images) == len(list(page.parent.glob("*.png")))
        assert all(ok and w > 0 for ok, w in images), (s["id"], images)
        assert tab.js("document.querySelector('h1').textContent") == f"wblab grade: {s['id']}"
        assert tab.js("document.getElementById('score').textContent") == \
            (f"{s['score']:g}" if s["score"] == int(s["score"]) else str(round(s["score"], 6)))
        if s["id"] == "alice_good":
            assert len(images) >= 2  # pitch and yaw step
            _not_blank(tab.screenshot())


def test_a_students_page_fits_the_window_whatever_the_student_wrote(browser, tmp_path):
    """An exception message is the student's text: one 1000-character word (or a 200-character
    id) must wrap inside the page, not push the checks table and the message off to the right
    (the page then needs sideways scrolling to read what cost the points)."""
    word = "A" * 5000
    checks = [CheckResult("rise", "pitch step", 0.0, 15.0, False, None, 1.0, f"not scored: {word}",
                          metric="rise_time", signal="theta")]
    s = StudentResult("B" * 200, 0.0, 15.0, "exception", f"raised ValueError: {word}", checks)
    page = write_student_page(tmp_path / "R", s, [])
    tab = Tab(browser)
    tab.open(page)
    assert tab.errors() == []
    width = tab.js("[document.documentElement.scrollWidth, window.innerWidth]")
    assert width[0] <= width[1], width
    # Still there, only wrapped.
    assert tab.js("document.querySelector('#checks tbody td:last-child').textContent").count("A") > 900


def test_the_pages_policy_runs_only_their_own_script(browser, tmp_path):
    """Escaping is the first defence against a student's text; the Content-Security-Policy is
    the second, and with script-src 'unsafe-inline' it stopped no inline script or handler at
    all. A student's page now runs no script, the class page only its own sorter (by hash):
    markup that got through would stay inert, and the sorter still sorts."""
    s = _student("alice")
    run_ = _run([s, _student("bob")])
    injected = ("<script>document.title = 'pwned';</script>"
                "<img src=\"data:,x\" onerror=\"document.title = 'pwned'\">")
    for name, page in (("student.html", student_html(s)),
                       ("class.html", class_html(run_, class_statistics(run_)))):
        path = tmp_path / name
        path.write_text(page.replace("<body>\n", "<body>\n" + injected, 1), encoding="utf-8")
        tab = Tab(browser)
        tab.open(path)
        assert tab.js("document.title") != "pwned", name
        if name == "class.html":
            assert tab.js("document.querySelector('#class-table th').title") == "sort by this column"
            tab.click("#class-table thead th:nth-child(2)")
            assert tab.js("document.querySelector('#class-table th:nth-child(2)')"
                          ".getAttribute('aria-sort')") == "ascending"
