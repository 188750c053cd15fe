"""``wblab answers template|check``: Lab 4's answers file, written empty and checked for form."""

from __future__ import annotations

from pathlib import Path

import typer

from wblab.cli.common import console, equilibrium_pitch, friendly

DEFAULT_FILE = "answers.toml"
THETA_E_HELP = "The equilibrium pitch θ_e the answers are at (degrees): the one your rubric names."


def register(app: typer.Typer) -> None:
    sub = typer.Typer(help="Lab 4: the answers file — template (write it empty), check (its form).",
                      no_args_is_help=True)
    sub.command("template")(template)
    sub.command("check")(check)
    app.add_typer(sub, name="answers")


@friendly
def template(
    lab: int = typer.Option(..., "--lab", help="The lab (only Lab 4 has an answers file)."),
    theta_e: float = typer.Option(0.0, "--theta-e", help=THETA_E_HELP),
    out: str = typer.Option(DEFAULT_FILE, "--out", "-o", help="Where to write it ('-' prints it)."),
    force: bool = typer.Option(False, "--force", help="Overwrite the file if it exists."),
) -> None:
    """Write the answers file with every key and no values: fill in each "" and hand it in.

    Each key has a comment with its meaning, unit, state order and θ_e. 'wblab answers check'
    then says whether every key is filled in, in its shape."""
    from wblab.cli.common import write_new_file
    from wblab.errors import WblabError
    from wblab.grade.models.answers import ANSWER_KEYS, ANSWERS_LAB, template_text

    if lab != ANSWERS_LAB:
        raise WblabError(f"--lab: only Lab {ANSWERS_LAB} has an answers file, got {lab} (labs 1–3 "
                         "hand in kinematics.py and dynamics.py, labs 5–7 a controller)")
    text = template_text(lab, equilibrium_pitch(theta_e))
    written = write_new_file(out, text, force, "answers file")
    if written is not None:
        console().print(f"wrote {written}: {len(ANSWER_KEYS)} keys to fill in at θ_e = {theta_e:g}°; "
                        f"then check its form with: wblab answers check {written}")


@friendly
def check(
    file: Path = typer.Argument(..., help="The answers file (TOML)."),
    theta_e: float = typer.Option(0.0, "--theta-e", help=THETA_E_HELP + " Shown in the title; "
                                  "the form does not depend on it."),
) -> None:
    """Check an answers file's form before you hand it in: is every key answered, in its shape?

    It does not say whether the numbers are right (the grader does). Exit status 0 when every key
    is answered in its shape, 1 when one is not, 2 when the file cannot be read as TOML."""
    from rich.markup import escape
    from rich.table import Table

    from wblab.cli.common import for_terminal, warning_line
    from wblab.errors import WblabError
    from wblab.grade.models.answers import (ANSWER_KEYS, ANSWERED, MAX_BYTES, UNANSWERED,
                                            read_answers)

    equilibrium_pitch(theta_e)
    answers = read_answers(_read_bounded(file, MAX_BYTES), str(file))
    if answers.file_problem:
        raise WblabError(answers.file_problem)
    if answers.note:
        warning_line(answers.note)
    t = Table(title=f"{escape(for_terminal(file, 200))}: Lab 4 answers at θ_e = {theta_e:g}° "
                    "(form only, not graded)")
    t.add_column("key")
    t.add_column("expected")
    t.add_column("answered?")
    t.add_column("shape ok?")
    t.add_column("what to fix")
    style = {ANSWERED: "green", UNANSWERED: "yellow"}
    for name, key in ANSWER_KEYS.items():
        status = answers.status(name)
        answered = "yes" if status != UNANSWERED else "no"
        shape = {ANSWERED: "yes", UNANSWERED: "—"}.get(status, "no")
        fix = answers.problems.get(name, "fill it in" if status == UNANSWERED else "")
        # the row already names the key and the form expected
        fix = fix.removeprefix(f"{name}: ").removeprefix(f"expected {key.form()}, ")
        t.add_row(name, key.form(), f"[{style.get(status, 'red')}]{answered}[/]",
                  f"[{style.get(status, 'red')}]{shape}[/]", escape(for_terminal(fix)))
    c = console()
    c.print(t)
    done = sum(answers.status(k) == ANSWERED for k in ANSWER_KEYS)
    c.print(f"{done} of {len(ANSWER_KEYS)} keys answered in their shape"
            + ("" if answers.complete else "; fix the rest before you hand the file in"))
    if not answers.complete:
        raise typer.Exit(1)


def _read_bounded(path: Path, limit: int) -> bytes:
    """At most ``limit`` bytes of ``path``, or a one-line error: missing, a folder, unreadable, or
    larger than any answers file."""
    from wblab.errors import WblabError

    try:
        with path.open("rb") as fh:
            raw = fh.read(limit + 1)
    except FileNotFoundError:
        raise WblabError(f"{path}: answers file not found") from None
    except IsADirectoryError:
        raise WblabError(f"{path}: is a directory; expected an answers file (TOML)") from None
    except OSError as exc:
        raise WblabError(f"{path}: cannot read the answers file ({exc.strerror or exc})") from None
    if len(raw) > limit:
        raise WblabError(f"{path}: larger than {limit // 1024} KiB; an answers file is a few KB "
                         "of TOML ('wblab answers template --lab 4' writes one)")
    return raw
