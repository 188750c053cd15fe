"""Regenerate every picture the docs show (labs/img/*) by running the commands the pages show.

    python docs/make_pictures.py            # every picture
    python docs/make_pictures.py lab6-yaw.png lab7-rootlocus.png
    python docs/make_pictures.py --list     # which command makes which picture, nothing run
    python docs/make_pictures.py --outputs  # also diff each command's printed output against
                                            # the page's text block under it (pages untouched;
                                            # exit status 1 when one differs)

Where the commands come from, so a page's command and its picture cannot drift apart:

1. A ```console block of a page (labs/*.md, README.md) that writes into labs/img/: the whole
   block is run, in order (a block may first write the run it then draws).
2. An inline `wblab … labs/img/NAME` in a page's prose.
3. ``ELSEWHERE`` below: a picture whose command on the page writes somewhere else (the student's
   own folder, a report folder); the command must appear verbatim on that page, and the file it
   writes is copied to labs/img/.

Every command runs as ``python -m wblab …`` from a scratch folder in which labs/, rubrics/ and
submissions/ are links to this repository's, so labs/img/ is written in place and everything
else a command writes (my_lab7/, out/, wblab-results/) is thrown away.
"""

from __future__ import annotations

import argparse
import difflib
import glob
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAGES = ("README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "labs").glob("*.md")))
LINKED = ("labs", "rubrics", "submissions")  # what the commands read (and labs/img they write)
IMG = "labs/img/"

# name in labs/img → (page, the command exactly as the page shows it, the file it writes, a glob
# relative to the scratch folder)
ELSEWHERE = {
    "lab7-rootlocus.png": ("labs/lab7.md",
                           "wblab design pid --out my_lab7/gains.toml --plot my_lab7/rootlocus.png",
                           "my_lab7/rootlocus.png"),
    # The report's PNG is another part of wblab's (grade --report-dir); its look may change.
    "lab6-report-yaw.png": ("labs/lab6.md",
                            "wblab grade submissions/bob_underdamped/ --rubric rubrics/lab6.toml "
                            "--report-dir out/report",
                            "out/report/bob_underdamped/yaw_step-*.png"),
}

_BLOCK = re.compile(r"^```console\n(.*?)^```\n(?:\n```text\n(.*?)^```\n)?", re.M | re.S)
_INLINE = re.compile(r"`(wblab [^`]*?labs/img/[^`\s]+[^`]*)`")
_WRITES = re.compile(r"labs/img/([\w.-]+)")


@dataclass
class Job:
    """The commands that make one picture, where they are shown, and the page's printed output."""

    name: str
    page: str
    commands: list[str]
    copy_from: str | None = None  # a glob in the scratch folder, for ELSEWHERE
    printed: str | None = None  # the page's ```text block under the commands, if any
    also: list[str] = field(default_factory=list)  # other pictures the same block makes


def page_jobs(page: str, text: str) -> list[Job]:
    """The pictures ``text`` (the page ``page``) makes itself, from its console blocks and inline
    commands."""
    jobs: list[Job] = []
    for m in _BLOCK.finditer(text):
        commands = [ln.strip() for ln in m.group(1).splitlines() if ln.strip().startswith("wblab ")]
        names = [n for c in commands for n in _WRITES.findall(c)]
        for n in dict.fromkeys(names):
            jobs.append(Job(n, page, commands, printed=m.group(2), also=[x for x in names if x != n]))
    prose = _BLOCK.sub("", text)
    for m in _INLINE.finditer(prose):
        for n in _WRITES.findall(m.group(1)):
            jobs.append(Job(n, page, [m.group(1)]))
    return jobs


def pictures(root: Path = ROOT) -> dict[str, Job]:
    """Every picture the script makes, by its name in labs/img, with how."""
    jobs: dict[str, Job] = {}
    for page in PAGES:
        for job in page_jobs(page, (root / page).read_text(encoding="utf-8")):
            jobs.setdefault(job.name, job)  # the first page that shows it (README repeats labs)
    for name, (page, command, produced) in ELSEWHERE.items():
        text = (root / page).read_text(encoding="utf-8")
        if command not in text:
            raise SystemExit(f"{page}: no longer shows `{command}`, the command that makes "
                             f"labs/img/{name}: update ELSEWHERE in {Path(__file__).name}")
        printed = next((m.group(2) for m in _BLOCK.finditer(text) if command in m.group(1)), None)
        jobs[name] = Job(name, page, [command], copy_from=produced, printed=printed)
    return jobs


def referenced(root: Path = ROOT) -> set[str]:
    """The labs/img files the pages show or link to."""
    names: set[str] = set()
    for page in PAGES:
        text = (root / page).read_text(encoding="utf-8")
        names.update(re.findall(r"\]\((?:labs/)?img/([\w.-]+)\)", text))
    return names


def shown_matches(shown: str, printed: str) -> bool:
    """Whether a page's text block is the command's output, where a line "..." on the page
    stands for lines left out: the pieces between them must appear, whole and in order."""
    lines = [ln.rstrip() for ln in printed.splitlines()]
    at = 0
    pieces, piece = [], []
    for ln in shown.splitlines():
        if ln.strip() == "...":
            pieces.append(piece)
            piece = []
        else:
            piece.append(ln.rstrip())
    pieces.append(piece)
    for piece in (p for p in pieces if p):
        for start in range(at, len(lines) - len(piece) + 1):
            if lines[start:start + len(piece)] == piece:
                at = start + len(piece)
                break
        else:
            return False
    return True


def _scratch() -> Path:
    tmp = Path(tempfile.mkdtemp(prefix="wblab-pictures-"))
    for name in LINKED:
        os.symlink(ROOT / name, tmp / name)
    return tmp


def run_job(job: Job, cwd: Path) -> str:
    """Run the job's commands in ``cwd``; returns what they printed. Stops at the first failure."""
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
           "COLUMNS": "80", "TERM": "dumb", "MPLBACKEND": "Agg"}
    printed = []
    for command in job.commands:
        argv = shlex.split(command, comments=True)
        proc = subprocess.run([sys.executable, "-m", "wblab", *argv[1:]], cwd=cwd, env=env,
                              capture_output=True, text=True)
        # grade exits 1 when a student fails a check; that is the point of the page's example
        if proc.returncode not in (0, 1) or (proc.returncode and argv[1] != "grade"):
            raise SystemExit(f"{job.page}: `{command}` failed (exit {proc.returncode}):\n"
                             f"{proc.stderr.strip()}")
        printed.append(proc.stdout)
    if job.copy_from:
        found = sorted(glob.glob(str(cwd / job.copy_from)))
        if len(found) != 1:
            raise SystemExit(f"{job.page}: `{job.commands[0]}` wrote {len(found)} files matching "
                             f"{job.copy_from}, expected one")
        shutil.copyfile(found[0], ROOT / IMG / job.name)
    return "".join(printed)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="only these pictures (names in labs/img)")
    ap.add_argument("--list", action="store_true", help="print which command makes which picture")
    ap.add_argument("--outputs", action="store_true",
                    help="diff each command's output against the page's text block")
    a = ap.parse_args(argv)
    jobs = pictures()
    unknown = [n for n in a.names if n not in jobs]
    if unknown:
        print(f"error: no page makes {', '.join(unknown)}; known: {', '.join(sorted(jobs))}",
              file=sys.stderr)
        return 2
    chosen = [jobs[n] for n in (a.names or sorted(jobs))]
    if a.list:
        for job in chosen:
            print(f"{job.name}  ({job.page})\n" + "".join(f"    {c}\n" for c in job.commands))
        return 0
    cwd, done, differ = _scratch(), set(), []
    try:
        for job in chosen:
            if job.name in done:
                continue
            out = run_job(job, cwd)
            done.update([job.name, *job.also])
            print(f"made labs/img/{job.name}" + (f" (and {', '.join(job.also)})" if job.also else "")
                  + f"  ← {job.page}")
            if a.outputs and job.printed is not None and not shown_matches(job.printed, out):
                differ.append(job.page)
                sys.stdout.writelines(difflib.unified_diff(
                    job.printed.splitlines(True), out.splitlines(True),
                    f"{job.page} (shown)", "now printed"))
    finally:
        shutil.rmtree(cwd, ignore_errors=True)
    if differ:  # a status, not only a diff on the screen: CI runs --outputs and must fail on it
        print(f"error: printed output differs from {', '.join(dict.fromkeys(differ))}",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
