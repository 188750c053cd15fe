"""The ``wblab`` typer application: the global options and the list of subcommands.

A command's module is imported only when that command runs: ``wblab design slc`` builds an
application holding ``design`` alone, so it never pays for importing (and typer for building)
the other eleven (about 40 ms of a 0.25 s command; issue 15). ``wblab --help``, a bare ``wblab``,
an unknown command and :data:`app` (what the tests and ``python -m`` callers import) hold them all.
"""

from __future__ import annotations

import functools
import importlib

import typer

from wblab import __version__
from wblab.cli.common import STATE

# Each top-level command, and the module that registers it (tests/test_cli_foundation.py checks
# this against what the modules really register), in the order of `wblab --help`: the labs'
# order, then grading.
COMMAND_MODULE = {"animate": "animate_cmd", "fly": "animate_cmd", "params": "params_cmd",
                  "simulate": "simulate_cmd", "linearize": "linearize_cmd", "answers": "answers_cmd",
                  "design": "design_cmd", "export": "export_cmd", "grade": "grade_cmd",
                  "rubrics": "rubrics_cmd", "autograder": "autograder_cmd", "check": "check_cmd"}

# The modules, each once, in that order.
MODULES = tuple(dict.fromkeys(COMMAND_MODULE.values()))

# The root's own flags, which may come before the command (none takes a value).
_ROOT_FLAGS = ("--debug",)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"wblab {__version__}")
        raise typer.Exit()


def _root(
    debug: bool = typer.Option(False, "--debug", help="Show a traceback instead of a one-line error."),
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    STATE["debug"] = debug


@functools.lru_cache(maxsize=None)
def make_app(only: str | None = None) -> typer.Typer:
    """The application with every command, or with the command ``only`` alone (its module is
    the only one imported)."""
    application = typer.Typer(
        name="wblab",
        help="Lab tool and autograder for the BYU whirlybird course (labs 1–7).",
        no_args_is_help=True,
        add_completion=False,
        pretty_exceptions_enable=False,
        context_settings={"help_option_names": ["-h", "--help"]},
    )
    application.callback()(_root)
    for name in (COMMAND_MODULE[only],) if only in COMMAND_MODULE else MODULES:
        importlib.import_module(f"wblab.cli.{name}").register(application)
    return application


def command_of(args: list[str]) -> str | None:
    """The command ``args`` runs (``["--debug", "design", "slc"]`` → ``"design"``), or None when
    they ask for the root's help or version, or name no known command (all are then needed, for
    the list of commands or click's "No such command")."""
    for arg in args:
        if arg in _ROOT_FLAGS:
            continue
        return arg if arg in COMMAND_MODULE else None
    return None


def __getattr__(name: str):
    if name == "app":  # the whole application, built on first use
        return make_app(None)  # the same object main() runs for an unknown command
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _click_exceptions():
    """click's exception classes: typer >= 0.20 carries its own copy of click, older typer uses
    click itself."""
    try:
        from typer._click import exceptions as clicks
    except ImportError:  # pragma: no cover - older typer
        from click import exceptions as clicks
    return clicks


def _exception_types(name: str, *modules) -> tuple[type, ...]:
    """The classes called ``name`` in ``modules`` (any may lack it: typer 0.29 moved ``Abort`` out
    of its vendored click into ``typer.exceptions``), for an ``except`` clause that never fails."""
    found = []
    for module in modules:
        cls = getattr(module, name, None)
        if isinstance(cls, type) and issubclass(cls, BaseException) and cls not in found:
            found.append(cls)
    return tuple(found)


EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE: what a shell reports for a writer whose reader left


def _stdout_to_devnull() -> None:
    """The reader of stdout is gone (``wblab params | head -1``): send what is still buffered to
    /dev/null, so neither this exit nor the interpreter's final flush raises again."""
    import os
    import sys

    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _stdout_gone() -> bool:
    """Whether stdout is a pipe whose reader has left (poll says POLLERR on its write end): a
    BrokenPipeError from anywhere else (a worker's pipe) is a real error, not ``| head``."""
    import select
    import sys

    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(events & select.POLLERR for _, events in poller.poll(0))
    except (OSError, ValueError, AttributeError):
        return False


def _stdout_is_devnull() -> bool:
    import os
    import sys

    try:
        out, null = os.fstat(sys.stdout.fileno()), os.stat(os.devnull)
    except (OSError, ValueError, AttributeError):
        return False
    return (out.st_dev, out.st_ino) == (null.st_dev, null.st_ino)


def _broken_pipe(exc: BaseException) -> bool:
    """Whether ``exc`` is, or was raised while handling, a write to a closed pipe (rich turns a
    BrokenPipeError into SystemExit(1))."""
    seen = 0
    while exc is not None and seen < 8:
        if isinstance(exc, BrokenPipeError):
            return True
        exc, seen = exc.__context__, seen + 1
    return False


def main() -> None:
    """Console-script entry point: click's usage errors (an unknown flag, a value that is not a
    number) become the same one line on stderr, exit status 2, as every other bad input. A closed
    stdout (``| head``) ends quietly with status 141; an unexpected error is one line (exit status
    1) unless ``--debug`` asks for the traceback."""
    import sys

    from wblab.cli.common import error_line

    was_devnull = _stdout_is_devnull()
    clicks = _click_exceptions()
    aborts = _exception_types("Abort", typer, getattr(typer, "exceptions", None), clicks)
    no_args = _exception_types("NoArgsIsHelpError", clicks)
    usage = _exception_types("UsageError", clicks)
    click_errors = _exception_types("ClickException", clicks)
    try:
        code = make_app(command_of(sys.argv[1:]))(standalone_mode=False)
    except no_args as exc:  # `wblab` or `wblab design` alone: the help
        exc.show()
        code = 0
    except usage as exc:
        hint = f" (see '{exc.ctx.command_path} --help')" if exc.ctx is not None else ""
        error_line(f"{exc.format_message()}{hint}")
        code = 2
    except click_errors as exc:
        error_line(exc.format_message())
        code = exc.exit_code
    except aborts:
        error_line("aborted")
        code = 130
    except SystemExit as exc:
        # typer and rich both answer a BrokenPipeError with SystemExit(1) (rich moves stdout to
        # /dev/null first): quiet when it was stdout's reader that left, one line when it was not
        if _broken_pipe(exc):
            if _stdout_gone() or (_stdout_is_devnull() and not was_devnull):
                _stdout_to_devnull()
                sys.exit(EXIT_BROKEN_PIPE)
            error_line("internal error: BrokenPipeError: a pipe between the grader's own processes "
                       "broke (a bug or a dying worker, not your input)")
            sys.exit(1)
        raise
    except Exception as exc:  # a bug in wblab: one line, the traceback only when asked for
        if _broken_pipe(exc) and _stdout_gone():  # `wblab ... | head`
            _stdout_to_devnull()
            sys.exit(EXIT_BROKEN_PIPE)
        if STATE["debug"] or "--debug" in sys.argv[1:]:
            raise
        error_line(f"internal error: {type(exc).__name__}: {exc} (a bug in wblab, not in your "
                   "input; 'wblab --debug ...' shows the traceback)")
        code = 1
    try:
        sys.stdout.flush()
    except BrokenPipeError:  # (a flush can only fail on stdout itself)
        _stdout_to_devnull()
        sys.exit(EXIT_BROKEN_PIPE)
    sys.exit(code if isinstance(code, int) else 0)
