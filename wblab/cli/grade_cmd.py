"""``wblab grade``: a class's controllers against a rubric on the reference plant, with reports."""

from __future__ import annotations

import os
from pathlib import Path
from typing import List, Optional

import typer

from wblab.cli.common import console, error_line, for_terminal, friendly

DEFAULT_RUBRIC = "lab6"


def register(app: typer.Typer) -> None:
    app.command("grade")(grade)


@friendly
def grade(
    paths: Optional[List[Path]] = typer.Argument(None, help="Submission folders or files (a folder of folders grades a class)."),
    rubric: str = typer.Option(DEFAULT_RUBRIC, "--rubric", "-r", help="A bundled rubric's name (lab6, lab7-mathscript: see `wblab rubrics`) or a rubric TOML file (schema in docs/grading.md)."),
    jobs: Optional[int] = typer.Option(None, "--jobs", "-j", help="Submissions graded in parallel (default: the number of cores).", show_default=False),
    formats: Optional[List[str]] = typer.Option(None, "--format", "-f", help="json | gradescope | csv | canvas | junit; repeat for several, paired with --out."),
    outs: Optional[List[Path]] = typer.Option(None, "--out", "-o", help="Where each --format goes, in order ('-': standard output, the table then goes to stderr)."),
    report_dir: Optional[Path] = typer.Option(None, "--report-dir", help="Per student: a PNG per scenario, summary.md and a self-contained index.html to hand to the student (hidden checks withheld); for staff: the class index.html (every student, sortable, statistics) and the class summary.md."),
    show_hidden: bool = typer.Option(False, "--show-hidden", help="With --report-dir: show hidden checks (and the program's output) on each student's pages and pictures too, a staff copy not to hand to students."),
    results_dir: Optional[Path] = typer.Option(None, "--results-dir", help="Per-student results, written as each is known (default wblab-results/<rubric file name without .toml>/)."),
    resume: bool = typer.Option(False, "--resume", help="Skip students whose submission, rubric and wblab version are unchanged."),
    isolation: str = typer.Option("auto", "--isolation", help="auto | bubblewrap | process (see docs/grading.md)."),
    gradescope: bool = typer.Option(False, "--gradescope", help="Gradescope mode: read /autograder/submission, write /autograder/results/results.json."),
    gradescope_root: Path = typer.Option(Path("/autograder"), "--gradescope-root", help="Root of Gradescope's layout (for testing)."),
    prairielearn: bool = typer.Option(False, "--prairielearn", help="PrairieLearn mode: read /grade/student, write /grade/results/results.json."),
    prairielearn_root: Path = typer.Option(Path("/grade"), "--prairielearn-root", help="Root of PrairieLearn's /grade layout (for testing)."),
    assignment: str = typer.Option("", "--assignment", help="Assignment title for the Canvas CSV (default: the rubric name)."),
    roster: Optional[Path] = typer.Option(None, "--roster", help="CSV mapping ids to Canvas ID, SIS login and name for the Canvas CSV (Canvas's gradebook export works)."),
    params_file: Optional[Path] = typer.Option(None, "--params", help="A parameter file (e.g. from `wblab params --km-from-pwm`) for Appendix A: what the scenarios fly and the students' code is told, unless the rubric names files of its own."),
) -> None:
    """Grade a class against a rubric (controllers; labs 1–4's kinematics.py, dynamics.py, answers.toml).

    Prints the class table; --format/--out and --report-dir write the reports."""
    from wblab.errors import WblabError
    from wblab.grade.classroom import grade_class
    from wblab.grade.rubric import load_rubric
    from wblab.grade.discovery import discover_class

    if isolation not in ("auto", "bubblewrap", "process"):
        raise WblabError(f"--isolation: expected auto, bubblewrap or process, got {isolation!r}")
    if jobs is not None and jobs < 1:
        raise WblabError(f"--jobs: expected a positive number, got {jobs}")
    from wblab.cli.common import warning_line
    from wblab.grade.sandbox.isolation import bubblewrap_available

    if isolation == "bubblewrap" and not bubblewrap_available():
        raise WblabError("--isolation bubblewrap: bubblewrap is not usable here (install the "
                         "'bubblewrap' package, or allow user namespaces); --isolation process "
                         "runs the weaker fallback")
    from wblab.rubrics import resolve

    from wblab.params import load_params

    rubric = resolve(rubric)
    machine = None
    if params_file is not None:
        try:
            machine = load_params(params_file)
        except WblabError as exc:
            raise WblabError(f"--params: {exc}") from None
    rub = load_rubric(rubric, params=machine)
    if show_hidden and report_dir is None:
        raise WblabError("--show-hidden: only with --report-dir (it shows the hidden checks on "
                         "the per-student pages)")
    if resume and report_dir is not None:
        raise WblabError("--resume and --report-dir: the per-student pictures need every flight, "
                         "so nothing could be skipped; run --report-dir without --resume")
    if results_dir is None:
        results_dir = Path("wblab-results") / rubric.stem
    _same_rubric_or_empty(results_dir, rub)
    formats, outs = list(formats or []), list(outs or [])
    if gradescope and prairielearn:
        raise WblabError("--gradescope and --prairielearn: choose one")
    if prairielearn:
        from wblab.grade.autograder.prairielearn import prairielearn_paths

        pl_student, pl_results = prairielearn_paths(prairielearn_root)
        paths = [pl_student]
    if gradescope:
        from wblab.grade.reports.gradescope import gradescope_paths

        sub_dir, results_path = gradescope_paths(str(gradescope_root))
        paths = [Path(sub_dir)]
        formats.append("gradescope")
        outs.append(Path(results_path))
    if not paths:
        raise WblabError("no submissions given (e.g. wblab grade submissions/)")
    if len(formats) != len(outs):
        raise WblabError(f"--format and --out pair up: got {len(formats)} --format and {len(outs)} --out")
    from wblab.grade.reports import FORMATS

    for f in formats:
        if f not in FORMATS:
            raise WblabError(f"--format: unknown format {f!r}; expected one of {', '.join(FORMATS)}")
    from wblab.grade.reports.outputs import STDOUT, check_outs, check_report_dir, write_out

    check_outs(formats, outs)
    if report_dir is not None:
        check_report_dir(report_dir)
    roster_rows = None
    if roster is not None:
        from wblab.grade.lms.roster import load_roster

        roster_rows = load_roster(roster)
    to_stdout = any(str(o) == STDOUT for o in outs)
    if gradescope:
        from wblab.grade.autograder.gradescope import submission_identity

        sid, meta = submission_identity(gradescope_root)
        subs, not_graded = _gradescope_submission(Path(paths[0]), rub.submission_kind, sid, meta), []
    elif prairielearn:
        subs, not_graded = _gradescope_submission(Path(paths[0]), rub.submission_kind), []
    else:
        found = discover_class(paths, rub.submission_kind)
        subs, not_graded = found.submissions, found.not_graded
    if "gradescope" in formats and len(subs) != 1:
        raise WblabError(f"--format gradescope writes one submission's results.json; "
                         f"{len(subs)} submissions were found")
    if results_dir.exists() and not results_dir.is_dir():
        raise WblabError(f"--results-dir {results_dir}: not a folder")
    from wblab.grade.sandbox.preflight import NO_SANDBOX, PreflightError, preflight

    try:  # before any student's code runs
        label = preflight(isolation, sum(1 for s in subs if not s.problem))
    except PreflightError as exc:
        error_line(str(exc))
        raise typer.Exit(exc.exit_code) from None
    if label == NO_SANDBOX:
        warning_line("process isolation without root is no sandbox: the submission runs as you and "
                     f"can reach all you can; every report says 'isolation: {NO_SANDBOX}'")
    elif isolation == "auto" and not bubblewrap_available():
        warning_line("bubblewrap is not usable here: submissions run with the weaker process "
                     "isolation (see docs/grading.md); every report says 'isolation: process'")
    kept: list[str] = []
    if resume:  # the decision grade_class makes, asked of the same store beforehand to report it
        from wblab.grade.classroom import ResultStore

        store = ResultStore(results_dir, rub)
        kept = [sub.id for sub in subs if store.previous(sub) is not None]
    if to_stdout:  # the report owns stdout: the table and the log lines go to stderr
        from rich.console import Console

        c = Console(stderr=True, highlight=False)
    else:
        c = console()
    import datetime
    import socket

    started = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S")
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    with Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                  TimeElapsedColumn(), console=c, transient=True) as bar:
        task = bar.add_task(f"grading on {for_terminal(rub.name, 80)}", total=max(len(subs), 1))

        def on_result(result, done, total):
            bar.update(task, completed=done, description=f"graded {for_terminal(result.id, 60)}")

        per_student = None
        if report_dir is not None:
            from wblab.grade.reports.html_report import write_student_page
            from wblab.grade.reports.student_report import scenario_order, write_student_report

            def per_student(result, trajs):  # as each is known; a failure is that student's
                write_student_report(report_dir, result, trajs, show_hidden=show_hidden)
                # The page embeds the PNGs just written, in the order the report drew them.
                write_student_page(report_dir, result, scenario_order(result, trajs),
                                   show_hidden=show_hidden)

        try:
            run, _ = grade_class(subs, rub, jobs=jobs or os.cpu_count(), results_dir=results_dir,
                                 resume=resume, isolation=isolation, on_result=on_result,
                                 report=per_student)
        except KeyboardInterrupt:
            bar.stop()
            error_line(f"interrupted: every finished student is saved in {results_dir}/ "
                       "(summary.json says complete: false); run the same command with --resume "
                       "to finish")
            raise typer.Exit(130) from None
    run.not_graded = [n.to_dict() for n in not_graded]
    meta = {s.id: s.meta_dict for s in subs if s.meta}
    for s in run.students:
        if s.id in meta:
            s.meta = meta[s.id]
    run.timestamp = started
    try:
        run.hostname = socket.gethostname()
    except OSError:
        run.hostname = ""
    stats = None
    if not (gradescope or prairielearn):  # one submission: no class to describe
        from wblab.grade.reports.class_stats import safe_class_statistics

        stats, why = safe_class_statistics(run, subs)
        run.statistics = stats
        if why is not None:
            warning_line(why)
    if results_dir is not None:  # the summary again, with what only the command knows
        from wblab.grade.classroom import ResultStore

        ResultStore(results_dir, rub).write_summary(run)
    for fmt, out in zip(formats, outs):
        kwargs = {"assignment": assignment or rub.name, "roster": roster_rows} if fmt == "canvas" else {}
        write_out(fmt, run, out, **kwargs)
    if prairielearn:
        from wblab.grade.autograder.prairielearn import write_prairielearn

        write_prairielearn(run.students[0], pl_results)
    class_index = None
    if report_dir is not None and stats is not None:
        from wblab.grade.reports.html_report import write_class_report

        try:
            class_index = write_class_report(report_dir, run, stats)
        except OSError as exc:  # every student's result and page is already saved
            raise WblabError(f"--report-dir {report_dir}: cannot write the class report "
                             f"({exc.strerror or exc})") from None
    _class_table(c, run)
    if resume:
        _resume_line(c, kept, [sub.id for sub in subs if sub.id not in set(kept)])
    for fmt, out in zip(formats, outs):
        c.print(f"wrote {fmt}: {for_terminal(out)}")
    if prairielearn:
        c.print(f"wrote prairielearn: {for_terminal(pl_results)}")
    if report_dir is not None:
        c.print(f"wrote per-student reports: {for_terminal(report_dir)}/")
    if class_index is not None:
        c.print(f"wrote the class report: {for_terminal(class_index)}")
    c.print(f"results: {for_terminal(results_dir)}/summary.json")
    broken = [s.id for s in run.students if s.infrastructure_error]
    if broken:
        error_line(f"{len(broken)} submission(s) could not be graded because of the grader itself "
                   f"(not the students): {', '.join(broken)}; fix the cause and rerun with --resume")
        raise typer.Exit(1)


def _gradescope_submission(folder: Path, kind: str = "any", sid: str = "submission", meta: tuple = ()):
    """Gradescope (or PrairieLearn) hands over one student's upload, found by the same rule as a
    class's entries (wblab.grade.discovery); a problem still gives the student a results file
    (score 0) saying what was wrong."""
    from wblab.grade.discovery import find_submission

    return [find_submission(sid, folder, kind, where="in your upload", meta=meta)]


def _same_rubric_or_empty(results_dir: Path, rub) -> None:
    """Refuse a results folder that holds another rubric's results (they would be overwritten)."""
    import json

    from wblab.errors import WblabError

    try:
        old = json.loads((results_dir / "summary.json").read_text())["rubric"]
    except (OSError, ValueError, KeyError, TypeError):
        return
    if old.get("name") != rub.name or Path(str(old.get("path", ""))).name != Path(rub.path).name:
        raise WblabError(f"--results-dir {results_dir}: holds results of another rubric "
                         f"({old.get('name')!r}); give another folder")


def _note_of(message: str) -> str:
    """The grader's "(note: …)" at the end of a student's message, or ""."""
    _, sep, tail = message.rpartition(" (note: ")
    return tail[:-1] if sep and tail.endswith(")") else ""


def _resume_line(c, kept: list[str], regraded: list[str]) -> None:
    """Which students --resume kept from the earlier run and which it graded again."""
    def names(ids: list[str]) -> str:
        shown = ", ".join(ids[:10])
        return f" ({shown}{f', and {len(ids) - 10} more' if len(ids) > 10 else ''})" if ids else ""

    # ids are folder names a student chose: one line each, no escape sequence (for_terminal)
    c.print(for_terminal(f"--resume: kept {len(kept)} unchanged since the earlier run{names(kept)}; "
                         f"regraded {len(regraded)}{names(regraded)}"), highlight=False, soft_wrap=True)


def _class_table(c, run) -> None:
    """The class table. Every cell is text a student may have chosen (the id is a folder name,
    a message quotes an exception): one line each, no escape sequence reaches the terminal."""
    from rich.markup import escape
    from rich.table import Table

    from wblab.grade.reports.sanitize import terminal_text

    isolations = sorted({s.isolation for s in run.students if s.isolation})
    n = len(run.students)
    skipped = list(getattr(run, "not_graded", []) or [])
    t = Table(title=f"{for_terminal(run.rubric_name, 200)} — {n} submission{'s' if n != 1 else ''}"
                    + (f", {len(skipped)} not graded" if skipped else "")
                    + (f" (isolation: {for_terminal(', '.join(isolations), 200)})" if isolations else ""))
    t.add_column("student", overflow="fold")
    t.add_column("score", justify="right")
    t.add_column("verdict")
    t.add_column("failed checks / message")
    for s in run.students:
        failed = [ch.name for ch in s.checks if not ch.passed]
        if s.verdict != "ok":
            note = s.message
        else:
            note = ", ".join(failed) or "—"
            explains = _note_of(s.message)
            if explains:  # e.g. no gains.toml, so every GainN is 0: why the checks failed
                note = f"note: {explains}" + (f"; failed: {note}" if failed else "")
        style = "green" if s.verdict == "ok" and not failed else "yellow" if s.verdict == "ok" else "red"
        note = terminal_text(note, len(note) + 16)  # one line, no escape sequence
        t.add_row(for_terminal(s.id, 200), f"{s.score:.1f}/{s.max_score:g}",
                  f"[{style}]{for_terminal(s.verdict, 40)}[/]",
                  escape(note if len(note) <= 200 else note[:197] + "..."))
    for entry in skipped:
        t.add_row(for_terminal(entry["entry"], 200), "—", "[dim]not graded[/]", for_terminal(entry["reason"], 300))
    c.print(t)
