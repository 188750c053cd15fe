"""Checking a parsed program against the subset and deciding what each name means, before compiling.

Refuses what the node refuses (unknown or forbidden functions, wrong arity, strings, indexing) and
every read of a variable that surely runs before any assignment of it; decides variable versus
constant. A read that no path can have assigned yet but that may not run at all (in a branch, a
loop body, after && or ||) is valid MATLAB: a warning now, and an error naming the line and the
variable if a call does run it (MATLAB's own behaviour).
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from typing import Collection

from wblab.mathscript import nodes as n
from wblab.mathscript.builtins import (
    BUILTINS,
    CONSTANTS,
    REFUSED_FUNCTIONS,
    REFUSED_KEYWORDS,
    unknown_function_message,
)
from wblab.mathscript.errors import MathScriptError

# Limits far beyond any controller that keep the generated Python inside CPython's own limits
# (20 nested loops per function, 100 indentation levels, 200 nested parentheses).
MAX_EXPRESSION_DEPTH = 60
MAX_LOOP_DEPTH = 16
MAX_BLOCK_DEPTH = 40


@dataclass(frozen=True)
class Resolution:
    """What the names of a program mean, for one set of inputs."""

    inputs: frozenset[str]
    variables: frozenset[str]  # every name that is a variable (assigned somewhere, or an input)
    assigned: tuple[str, ...]  # names the program assigns, in order of first assignment
    used: tuple[str, ...]  # variables the program reads, in order of first read
    # names read only where the read may not run, that neither the inputs nor the program define
    undefined: frozenset[str] = frozenset()
    warnings: tuple[MathScriptError, ...] = ()  # reads that fail if they run (see _Flow)


def resolve(
    body: tuple[n.Stmt, ...],
    inputs: Collection[str],
    *,
    filename: str = "<mathscript>",
    inputs_label: str = "the inputs",
) -> Resolution:
    """Check ``body`` given the names that arrive as inputs; a MathScriptError at the first problem."""
    inputs = frozenset(inputs)
    first: dict[str, tuple[int, int]] = {}
    _collect_assignments(body, inputs, first)
    variables = inputs | frozenset(first)
    checker = _Checker(filename, variables, inputs_label)
    checker.block(body, loops=0, blocks=0)
    flow = _Flow(checker, first)
    flow.block(body, set(inputs), report=True, sure=True)
    return Resolution(inputs, variables, tuple(first), tuple(checker.used),
                      frozenset(checker.undefined), tuple(flow.warnings.values()))


def _assigns_ans(stmt: n.ExprStmt, variables: Collection[str]) -> bool:
    """MATLAB stores an expression statement in ans, except a bare variable (it only shows it)."""
    return not (isinstance(stmt.expr, n.Name) and stmt.expr.name in variables)


def _collect_assignments(body, inputs, first: dict[str, tuple[int, int]]) -> None:
    expression_statements: list[n.ExprStmt] = []
    for s in n.statements(body):
        if isinstance(s, n.Assign):
            first.setdefault(s.target, (s.line, s.column))
        elif isinstance(s, n.For):
            first.setdefault(s.var, (s.line, s.column))
        elif isinstance(s, n.ExprStmt):
            expression_statements.append(s)
    known = inputs | set(first)
    for s in expression_statements:
        if _assigns_ans(s, known):
            first.setdefault("ans", (s.line, s.column))
            return


class _Checker:
    """One walk in source order: every name, call and limit of the subset."""

    def __init__(self, filename: str, variables: frozenset[str], inputs_label: str) -> None:
        self.filename = filename
        self.variables = variables
        self.inputs_label = inputs_label
        self.used: dict[str, None] = {}
        self.undefined: dict[str, n.Name] = {}  # names neither input nor assigned: _Flow judges

    def fail(self, message: str, node) -> MathScriptError:
        return MathScriptError(message, filename=self.filename, line=node.line, column=node.column)

    def block(self, stmts, loops: int, blocks: int) -> None:
        for s in stmts:
            self.statement(s, loops, blocks)

    def statement(self, s, loops: int, blocks: int) -> None:
        if isinstance(s, (n.If, n.For, n.While)) and blocks >= MAX_BLOCK_DEPTH:
            raise self.fail(f"blocks nest more than {MAX_BLOCK_DEPTH} deep; flatten the program", s)
        if isinstance(s, n.Assign):
            self.target(s.target, s)
            self.expr(s.value)
        elif isinstance(s, n.ExprStmt):
            self.expr(s.expr)
        elif isinstance(s, n.If):
            for cond, branch in s.branches:
                self.expr(cond)
                self.block(branch, loops, blocks + 1)
            self.block(s.orelse, loops, blocks + 1)
        elif isinstance(s, n.For):
            self.target(s.var, s)
            for part in (s.start, s.step, s.stop):
                if part is not None:
                    self.expr(part)
            self.loop_body(s, loops, blocks)
        elif isinstance(s, n.While):
            self.expr(s.cond)
            self.loop_body(s, loops, blocks)
        elif isinstance(s, (n.Break, n.Continue)) and loops == 0:
            word = "break" if isinstance(s, n.Break) else "continue"
            raise self.fail(f"{word} outside a for or while loop", s)

    def loop_body(self, s, loops: int, blocks: int) -> None:
        if loops + 1 > MAX_LOOP_DEPTH:
            raise self.fail(f"loops nest more than {MAX_LOOP_DEPTH} deep; flatten the program", s)
        self.block(s.body, loops + 1, blocks + 1)

    def target(self, name: str, node) -> None:
        if name in REFUSED_KEYWORDS:
            raise self.fail(REFUSED_KEYWORDS[name], node)

    def expr(self, e, depth: int = 1) -> None:
        if depth > MAX_EXPRESSION_DEPTH:
            raise self.fail(f"the expression nests more than {MAX_EXPRESSION_DEPTH} levels deep; "
                            "split it into several assignments", e)
        if isinstance(e, n.Name):
            self.name(e)
        elif isinstance(e, n.Str):
            raise self.fail("strings are not supported by wblab's MathScript subset (scalars only)", e)
        elif isinstance(e, n.Call):
            self.call(e)
        for sub in n.sub_expressions(e):
            self.expr(sub, depth + 1)

    def name(self, e: n.Name) -> None:
        name = e.name
        if name in REFUSED_KEYWORDS:
            raise self.fail(REFUSED_KEYWORDS[name], e)
        if name in self.variables:
            self.used.setdefault(name)
        elif name in CONSTANTS:
            pass
        elif name in BUILTINS:
            raise self.fail(f"{name} is a function: call it with its arguments, "
                            f"{BUILTINS[name].usage}", e)
        elif name in REFUSED_FUNCTIONS:
            raise self.fail(REFUSED_FUNCTIONS[name], e)
        else:
            self.undefined.setdefault(name, e)

    def undefined_message(self, name: str) -> str:
        message = f"{name} is undefined: it is not one of {self.inputs_label} and the program never assigns it"
        close = difflib.get_close_matches(name, sorted(self.variables), n=1)
        return message + (f" (did you mean {close[0]}?)" if close else "")

    def call(self, e: n.Call) -> None:
        name = e.name
        if name in REFUSED_KEYWORDS:
            raise self.fail(REFUSED_KEYWORDS[name], e)
        if name in self.variables:
            raise self.fail(f"{name}(...) indexes the variable {name}, but wblab's MathScript subset has "
                            f"scalars only: write {name}", e)
        if name in CONSTANTS:
            if e.args:
                raise self.fail(f"{name} takes no arguments", e)
            return
        builtin = BUILTINS.get(name)
        if builtin is None:
            raise self.fail(REFUSED_FUNCTIONS.get(name) or unknown_function_message(name), e)
        if len(e.args) != builtin.arity:
            count = f"{builtin.arity} argument{'s' if builtin.arity > 1 else ''}"
            raise self.fail(f"{name} takes {count} here ({builtin.usage}), not {len(e.args)}", e)


class _Flow:
    """Which variables some path may have assigned at each read. A read that none can have
    assigned is an error where the read surely runs (``sure``: not inside a branch or a loop body,
    not after a short-circuiting operator, not an elseif condition) and a warning elsewhere."""

    def __init__(self, checker: _Checker, first: dict[str, tuple[int, int]]) -> None:
        self.checker = checker
        self.first = first
        self.known = checker.variables | frozenset(checker.undefined)
        self.warnings: dict[tuple[int, int], MathScriptError] = {}

    def unassigned(self, e: n.Name, maybe: set[str], sure: bool) -> None:
        name = e.name
        if name in self.checker.undefined:
            message = self.checker.undefined_message(name)
        else:
            line, _ = self.first[name]
            message = f"{name} is used before it is assigned (its first assignment is at line {line})"
        if sure:
            raise self.checker.fail(message, e)
        warning = self.checker.fail(
            f"{message}; MATLAB runs the program, and fails here only if this line runs", e)
        self.warnings.setdefault((e.line, e.column), warning)

    def reads(self, e, maybe: set[str], report: bool, sure: bool) -> None:
        stack = [(e, sure)]
        while stack:
            e, sure = stack.pop()
            if isinstance(e, n.Name) and e.name in self.known and e.name not in maybe and report:
                self.unassigned(e, maybe, sure)
            if isinstance(e, n.Binary) and e.op in ("&&", "||"):
                stack += [(e.right, False), (e.left, sure)]  # the right side may not run
            else:
                stack.extend((sub, sure) for sub in reversed(n.sub_expressions(e)))

    def condition(self, e, maybe: set[str], report: bool, sure: bool) -> None:
        """An if/while condition: a chain of & and | at its top short-circuits too (codegen)."""
        if isinstance(e, n.Binary) and e.op in ("&", "|"):
            self.condition(e.left, maybe, report, sure)
            self.condition(e.right, maybe, report, False)
        else:
            self.reads(e, maybe, report, sure)

    def block(self, stmts, maybe: set[str], report: bool, sure: bool = False) -> set[str]:
        for s in stmts:
            maybe = self.statement(s, maybe, report, sure)
        return maybe

    def statement(self, s, maybe: set[str], report: bool, sure: bool) -> set[str]:
        if isinstance(s, n.Assign):
            self.reads(s.value, maybe, report, sure)
            return maybe | {s.target}
        if isinstance(s, n.ExprStmt):
            self.reads(s.expr, maybe, report, sure)
            return maybe | {"ans"} if _assigns_ans(s, self.checker.variables) else maybe
        if isinstance(s, n.If):
            after: set[str] = set()
            for k, (cond, branch) in enumerate(s.branches):
                self.condition(cond, maybe, report, sure and k == 0)
                after |= self.block(branch, maybe, report)
            return after | self.block(s.orelse, maybe, report)
        if isinstance(s, n.For):
            for part in (s.start, s.step, s.stop):
                if part is not None:
                    self.reads(part, maybe, report, sure)
            return self.loop(s.body, maybe | {s.var}, None, report, sure)
        if isinstance(s, n.While):
            return self.loop(s.body, maybe, s.cond, report, sure)
        return maybe  # break, continue

    def loop(self, body, maybe: set[str], cond, report: bool, sure: bool) -> set[str]:
        # The first test of a while condition runs before anything in the body.
        if cond is not None:
            self.condition(cond, maybe, report, sure)
        # What one iteration assigns is there at the next: grow to the fixed point, then check.
        while True:
            grown = maybe | self.block(body, maybe, report=False)
            if grown == maybe:
                break
            maybe = grown
        if cond is not None:
            self.condition(cond, maybe, report, False)
        self.block(body, maybe, report)
        return maybe
