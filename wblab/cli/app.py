"""The ``wblab`` typer application: the global options and the list of subcommands."""

from __future__ import annotations

import typer

from wblab import __version__
from wblab.cli import (animate_cmd, check_cmd, design_cmd, export_cmd, grade_cmd, linearize_cmd,
                       params_cmd, simulate_cmd)
from wblab.cli.common import STATE

app = typer.Typer(
    name="wblab",
    help="Lab tool and autograder for the BYU whirlybird course (labs 1–7).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"wblab {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    debug: bool = typer.Option(False, "--debug", help="Show a traceback instead of a one-line error."),
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    STATE["debug"] = debug


# The order of `wblab --help`: the labs' order, then grading.
for module in (animate_cmd, params_cmd, simulate_cmd, linearize_cmd, design_cmd, export_cmd, grade_cmd,
               check_cmd):
    module.register(app)


def main() -> None:
    """Console-script entry point."""
    app()
