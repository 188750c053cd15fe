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
    isolation: str = typer.Option("auto", "--isolation", help="auto | bubblewrap | process."),
) -> None:
    """Every rubric parses, every reference solution passes its rubric, every quoted number holds."""
    from wblab.course import check_course

    report = check_course(labs, rubrics, isolation)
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
