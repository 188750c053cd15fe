"""What every subcommand shares: one-line errors with exit status 2, and parsing of common flags.

Nothing here imports numpy, scipy, control or matplotlib: ``wblab --help`` must stay fast.
"""

from __future__ import annotations

import contextlib
import functools
import json
import math
import sys
from typing import Any, Callable

import typer

from wblab.errors import WblabError

STATE = {"debug": False}
EXIT_BAD_INPUT = 2


def for_terminal(text: object, limit: int = 2000) -> str:
    """Text that may come from a student (an id is a folder name, a message quotes its code),
    ready for rich: one line, no control characters or escape sequences, markup escaped."""
    from rich.markup import escape

    from wblab.grade.reports.sanitize import terminal_text

    return escape(terminal_text(text, limit))


def error_line(message: str) -> None:
    """Print one error line to stderr."""
    from rich.console import Console

    # The message may quote a student's text or a path: never read it as markup or controls.
    Console(stderr=True, highlight=False, soft_wrap=True).print(f"[bold red]error:[/] {for_terminal(message)}")


def warning_line(message: str) -> None:
    """Print one warning line to stderr (the command goes on)."""
    from rich.console import Console

    Console(stderr=True, highlight=False, soft_wrap=True).print(f"[bold yellow]warning:[/] {for_terminal(message)}")


def friendly(func: Callable) -> Callable:
    """Turn a :class:`WblabError` raised by a command into one line on stderr and exit status 2."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any):
        try:
            return func(*args, **kwargs)
        except WblabError as exc:
            if STATE["debug"]:
                raise
            error_line(str(exc))
            raise typer.Exit(EXIT_BAD_INPUT) from None

    return wrapper


def parse_numbers(text: str, n: int, flag: str, what: str) -> list[float]:
    """``n`` comma-separated finite numbers, or a one-line error naming ``flag``."""
    parts = [s.strip() for s in text.split(",")]
    if len(parts) != n:
        raise WblabError(f"{flag}: expected {n} comma-separated numbers ({what}), got {text!r}")
    out = []
    for s in parts:
        try:
            v = float(s)
        except ValueError:
            raise WblabError(f"{flag}: {s!r} is not a number (expected {what})") from None
        if not math.isfinite(v):
            raise WblabError(f"{flag}: {s!r} is not finite (expected {what})")
        out.append(v)
    return out


def parse_x0(text: str | None) -> list[float]:
    """``--x0``: six numbers in degrees and degrees per second, state order (φ, θ, ψ, φ̇, θ̇, ψ̇)."""
    if text is None:
        return [0.0] * 6
    return [math.radians(v) for v in parse_numbers(text, 6, "--x0", "φ,θ,ψ in ° and φ̇,θ̇,ψ̇ in °/s")]


def positive(value: float, flag: str) -> float:
    """A strictly positive finite number, or a one-line error naming ``flag``."""
    if not (math.isfinite(value) and value > 0):
        raise WblabError(f"{flag}: expected a positive number, got {value:g}")
    return value


def write_new_file(path, text: str, force: bool, what: str) -> str | None:
    """Write ``text`` to ``path`` (``-``: to stdout) and return the path written (None for
    stdout). An existing file is kept unless ``force``: a one-line error naming it and --force."""
    from pathlib import Path

    if str(path) == "-":
        sys.stdout.write(text)
        return None
    p = Path(path)
    if p.is_dir():
        raise WblabError(f"{p}: is a directory; expected a {what} to write")
    try:
        # "x" refuses an existing file in the same call that creates it (no check-then-write race)
        with p.open("w" if force else "x", encoding="utf-8") as fh:
            fh.write(text)
    except FileExistsError:
        raise WblabError(f"{p}: already exists; --force overwrites it, -o writes elsewhere") from None
    except OSError as exc:
        raise WblabError(f"{p}: cannot write the {what} ({exc.strerror or exc})") from None
    return str(p)


def equilibrium_pitch(value: float, flag: str = "--theta-e") -> float:
    """An equilibrium pitch in degrees, in (−90, 90) (cos θ = 0 at ±90°: no equilibrium force),
    or a one-line error naming ``flag``."""
    if not math.isfinite(value) or abs(value) >= 90:
        raise WblabError(f"{flag}: expected a pitch in (−90, 90) degrees, got {value:g}")
    return value


def print_json(obj: Any) -> None:
    """One JSON object on stdout (numpy values turned into plain numbers)."""

    def default(o: Any):
        if hasattr(o, "tolist"):
            return o.tolist()
        raise TypeError(f"not JSON serializable: {type(o).__name__}")

    sys.stdout.write(json.dumps(obj, default=default, indent=2) + "\n")


def console():
    """The stdout console for tables."""
    from rich.console import Console

    return Console(highlight=False)


@contextlib.contextmanager
def progress_bar(label: str, enabled: bool = True):
    """A progress bar on stderr, only on a terminal (a log or a pipe gets nothing), gone once the
    work is done; yields ``progress(done, total)`` to call as the work goes."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeRemainingColumn

    err = Console(stderr=True)
    with Progress(label, BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(), console=err,
                  transient=True, disable=not (enabled and err.is_terminal)) as bar:
        task = bar.add_task(label, total=None)

        def progress(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        yield progress
