"""The syntax tree of a MathScript program, as the parser builds it and the checker and compiler read it.

Every node keeps the 1-based line and column where it starts (for operators: of the operator).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator, Union


@dataclass(frozen=True, slots=True)
class Num:
    """A numeric literal, as written and as a double."""

    text: str
    value: float
    line: int
    column: int


@dataclass(frozen=True, slots=True)
class Name:
    """A bare name: a variable, or a constant such as ``pi`` (the checker decides which)."""

    name: str
    line: int
    column: int


@dataclass(frozen=True, slots=True)
class Str:
    """A quoted string; only ever an argument the checker refuses (``fprintf('...')``)."""

    text: str
    line: int
    column: int


@dataclass(frozen=True, slots=True)
class Call:
    """``name(args)``: a built-in call, or something the checker refuses."""

    name: str
    args: tuple[Expr, ...]
    line: int
    column: int


@dataclass(frozen=True, slots=True)
class Unary:
    """``-x``, ``+x``, ``~x``, or ``x'`` (the transpose, ``op`` "'" or ".'": a scalar's is itself)."""

    op: str
    operand: Expr
    line: int
    column: int


@dataclass(frozen=True, slots=True)
class Binary:
    """``left op right`` for every binary operator of the subset (MATLAB spelling of ``op``)."""

    op: str
    left: Expr
    right: Expr
    line: int
    column: int


Expr = Union[Num, Name, Str, Call, Unary, Binary]


@dataclass(frozen=True, slots=True)
class Assign:
    """``target = value``."""

    target: str
    value: Expr
    line: int
    column: int


@dataclass(frozen=True, slots=True)
class ExprStmt:
    """An expression on its own (MATLAB would display it and store it in ``ans``)."""

    expr: Expr
    line: int
    column: int


@dataclass(frozen=True, slots=True)
class If:
    """``if c1 ... elseif c2 ... else ... end``: the (condition, body) branches in order."""

    branches: tuple[tuple[Expr, tuple[Stmt, ...]], ...]
    orelse: tuple[Stmt, ...]
    line: int
    column: int


@dataclass(frozen=True, slots=True)
class For:
    """``for var = start:step:stop`` (``step`` None means 1), or ``for var = value`` when ``stop`` is None."""

    var: str
    start: Expr
    step: Expr | None
    stop: Expr | None
    body: tuple[Stmt, ...]
    line: int
    column: int


@dataclass(frozen=True, slots=True)
class While:
    """``while cond ... end``."""

    cond: Expr
    body: tuple[Stmt, ...]
    line: int
    column: int


@dataclass(frozen=True, slots=True)
class Break:
    """``break``."""

    line: int
    column: int


@dataclass(frozen=True, slots=True)
class Continue:
    """``continue``."""

    line: int
    column: int


Stmt = Union[Assign, ExprStmt, If, For, While, Break, Continue]


def statements(body) -> Iterator[Stmt]:
    """Every statement of ``body`` and of the blocks nested in it, in source order (an
    ``if``/``for``/``while`` before the statements of its blocks)."""
    for s in body:
        yield s
        if isinstance(s, (For, While)):
            yield from statements(s.body)
        elif isinstance(s, If):
            for _cond, branch in s.branches:
                yield from statements(branch)
            yield from statements(s.orelse)


def sub_expressions(expr: Expr) -> tuple[Expr, ...]:
    """The direct operands of an expression node."""
    if isinstance(expr, Binary):
        return (expr.left, expr.right)
    if isinstance(expr, Unary):
        return (expr.operand,)
    if isinstance(expr, Call):
        return expr.args
    return ()
