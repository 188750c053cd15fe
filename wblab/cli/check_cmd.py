"""``wblab check``: the course material still holds (for maintainers and CI)."""

from __future__ import annotations

from pathlib import Path

import typer

from wblab.cli.common import console, friendly


def register(app: typer.Typer) -> None:
    app.command("check")(check)


@friendly
def check(
    labs: Path = typer.Argument(Path("labs"), help="Folder of labs (each lab has a lab.toml)."),
    rubrics: Path = typer.Argument(Path("rubrics"), help="Folder of rubrics (*.toml)."),
    jobs: int = typer.Option(0, "--jobs", "-j", help="Labs checked at once (default: the number of cores).", show_default=False),
    isolation: str = typer.Option("in-process", "--isolation", help="in-process: grade the reference solutions here (they are the course's own code); auto | bubblewrap | process: grade them in the sandbox a student's file gets."),
) -> None:
    """Every rubric parses, every reference solution passes its rubric, every quoted number holds."""
    from wblab.course import IN_PROCESS, check_course
    from wblab.errors import WblabError
    from wblab.grade.sandbox.sandboxed import ISOLATIONS

    choices = (IN_PROCESS, *ISOLATIONS)  # the sandbox's own list, so the two cannot drift apart
    if isolation not in choices:
        raise WblabError(f"--isolation: expected {', '.join(choices[:-1])} or {choices[-1]}, "
                         f"got {isolation!r}")

    if jobs < 0:
        raise WblabError(f"--jobs: expected a positive number, got {jobs}")
    report = check_course(labs, rubrics, isolation, jobs=jobs or None)
    c = console()
    c.soft_wrap = True  # one finding per line, unbroken, so CI logs stay greppable
    for line in report.passed:
        c.print(f"[green]ok[/]   {line}")
    for line in report.problems:
        c.print(f"[red]FAIL[/] {line}")
    n = len(report.problems)
    c.print(f"{len(report.passed)} ok, {n} problem{'s' * (n != 1)}")
    if not report.ok:
        raise typer.Exit(1)
