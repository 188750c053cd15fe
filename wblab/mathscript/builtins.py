"""The words of wblab's MathScript subset: the built-in functions and constants it accepts, and
the MATLAB words it refuses, each refusal with the reason a student needs to fix the program."""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass

from wblab.mathscript.interface import STATE_NAMES_TEXT


@dataclass(frozen=True)
class Builtin:
    """An elementary function the node accepts: its arity, its runtime helper, and its usage."""

    name: str
    usage: str
    helper: str
    # Helpers that can meet a complex result (sqrt(-1)) take the call's site to say where.
    needs_site: bool = False

    @property
    def arity(self) -> int:
        """How many scalar arguments the function takes."""
        return self.usage.count(",") + 1


def _b(usage: str, needs_site: bool = False) -> Builtin:
    name = usage.split("(", 1)[0]
    return Builtin(name, usage, f"_{name}", needs_site)


BUILTINS: dict[str, Builtin] = {
    b.name: b
    for b in (
        _b("sin(x)"), _b("cos(x)"), _b("tan(x)"),
        _b("asin(x)", True), _b("acos(x)", True), _b("atan(x)"), _b("atan2(y, x)"),
        _b("sinh(x)"), _b("cosh(x)"), _b("tanh(x)"),
        _b("abs(x)"), _b("sqrt(x)", True), _b("exp(x)"), _b("log(x)", True), _b("log10(x)", True),
        _b("min(a, b)"), _b("max(a, b)"), _b("sign(x)"),
        _b("floor(x)"), _b("ceil(x)"), _b("round(x)"), _b("fix(x)"),
        _b("mod(x, y)"), _b("rem(x, y)"), _b("hypot(x, y)"),
    )
}

BUILTIN_LIST = ", ".join(sorted(BUILTINS))

# Names that mean a number unless the program assigns them (then they are variables throughout).
CONSTANTS: dict[str, float] = {
    "pi": math.pi,
    "true": 1.0,
    "false": 0.0,
    "Inf": math.inf,
    "inf": math.inf,
    "NaN": math.nan,
    "nan": math.nan,
    "eps": 2.0**-52,
}

_PRINTS = (
    "{name} prints; the node's controller runs at the loop rate and must not print: remove it "
    "(wblab's plots show every signal)"
)
_FILES = "{name} reads or writes files; the MathScript node's controller may not: remove it"
_EVAL = "{name} runs text as code; the MathScript node does not allow it: write the code itself"
_COMMAND = "{name} is a MATLAB command, not part of a controller: remove it"
_STOPS = "{name} would stop the controller in flight; handle the case with if/else instead"
_MATRIX = "{name} makes arrays; matrices are not supported by wblab's MathScript subset (scalars only)"
_KEYWORD = "{name} is not part of wblab's MathScript subset; use if/elseif/else, for and while"
_IMAGINARY = (
    "{name} is the imaginary unit in MATLAB and complex numbers are not supported; "
    "assign {name} first (for {name} = 1:n) or choose another name"
)

# MATLAB keywords outside the subset: refused wherever they appear (they can never be variables).
REFUSED_KEYWORDS: dict[str, str] = {
    "function": (
        "function definitions are not allowed in the MathScript node; write the controller as "
        "straight-line code using only the built-in functions"
    ),
    "persistent": (
        f"the MathScript node has no persistent variables; keep state in {STATE_NAMES_TEXT}"
    ),
    "global": f"the MathScript node has no global variables; keep state in {STATE_NAMES_TEXT}",
    "return": "return is not part of wblab's MathScript subset; put the rest of the code under if/else",
    **{w: _KEYWORD.format(name=w)
       for w in ("switch", "case", "otherwise", "try", "catch", "parfor", "spmd", "classdef")},
}

# MATLAB functions a controller must not call, refused where the name is not a variable of the
# program (a student may well call a variable sum or input).
REFUSED_FUNCTIONS: dict[str, str] = {
    "i": _IMAGINARY.format(name="i"),
    "j": _IMAGINARY.format(name="j"),
    **{w: _PRINTS.format(name=w) for w in ("disp", "display", "fprintf", "printf", "sprintf", "num2str")},
    **{w: _FILES.format(name=w) for w in ("fopen", "fclose", "fread", "fwrite", "fscanf", "fgetl",
                                          "fgets", "load", "save", "input", "dlmread", "csvread")},
    **{w: _EVAL.format(name=w) for w in ("eval", "feval", "evalin", "evalc", "assignin", "str2func",
                                         "inline", "builtin", "run")},
    **{w: _COMMAND.format(name=w) for w in ("clc", "clear", "close", "clf", "figure", "plot", "hold",
                                            "format", "tic", "toc", "pause", "keyboard")},
    **{w: _STOPS.format(name=w) for w in ("error", "exit", "quit")},
    **{w: _MATRIX.format(name=w) for w in ("zeros", "ones", "eye", "rand", "randn", "linspace",
                                           "size", "length", "numel", "sum", "prod", "cumsum")},
}


def unknown_function_message(name: str) -> str:
    """Why ``name(...)`` is refused: not a built-in, with the list, a likely fix and a close match."""
    message = f"{name} is not a MathScript built-in; the node accepts only {BUILTIN_LIST}"
    lowered = name.lower()
    if "sat" in lowered or any(w in lowered for w in ("clip", "clamp", "limit", "bound")):
        return message + "; write the saturation with if/else or min/max"
    close = difflib.get_close_matches(name, [*BUILTINS, *CONSTANTS], n=1)
    return message + (f"; did you mean {close[0]}?" if close else "")
