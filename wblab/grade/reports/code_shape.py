"""Whether two submissions are the same program after renaming and reformatting: the graded
file (the ``.py`` or ``.m`` the rubric grades) reduced to a normal form, for the class statistics.

The names a file binds become placeholders in order of appearance; docstrings, comments and
layout are dropped. Names it only reads (builtins, ``params.m1``) keep their spelling, and
constants count: a changed gain is another shape. A file that does not parse (or cannot be read)
is not compared, and the reason is kept.
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
from collections import defaultdict
from pathlib import Path
from typing import Any, Iterable

MAX_SOURCE = 1 << 20  # a graded file larger than this is not read for its shape


class _Bound(ast.NodeVisitor):
    """The names a Python module binds itself (assigned, parameters, defs, imports, loop and
    except targets) and the attributes it assigns (``self.kp = …``): the student's own names.
    Names it only reads (builtins like ``min``, attributes like ``params.m1``) keep their
    spelling, since they are what the code does: ``min(max(…))`` is not ``max(min(…))``."""

    def __init__(self) -> None:
        self.names: set[str] = set()
        self.attrs: set[str] = set()

    def visit_Name(self, node: ast.Name) -> None:
        if not isinstance(node.ctx, ast.Load):
            self.names.add(node.id)

    def visit_Attribute(self, node: ast.Attribute) -> None:
        if not isinstance(node.ctx, ast.Load):
            self.attrs.add(node.attr)
        self.generic_visit(node)

    def visit_arg(self, node: ast.arg) -> None:
        self.names.add(node.arg)
        self.generic_visit(node)

    def _def(self, node) -> None:
        self.names.add(node.name)
        self.generic_visit(node)

    visit_FunctionDef = visit_AsyncFunctionDef = visit_ClassDef = _def

    def visit_alias(self, node: ast.alias) -> None:
        self.names.add(node.asname or node.name.split(".")[0])

    def visit_ExceptHandler(self, node: ast.ExceptHandler) -> None:
        if node.name:
            self.names.add(node.name)
        self.generic_visit(node)

    def visit_Global(self, node) -> None:
        self.names.update(node.names)

    visit_Nonlocal = visit_Global


class _Rename(ast.NodeTransformer):
    """Each bound name → ``n<k>``, each assigned attribute → ``a<k>``, k in order of first
    appearance in a fixed traversal, so two programs that differ only by a consistent renaming
    get the same tree. Docstrings are dropped."""

    def __init__(self, bound: _Bound) -> None:
        self.bound = bound
        self.names: dict[str, str] = {}
        self.attrs: dict[str, str] = {}

    def _n(self, name: str) -> str:
        if name not in self.bound.names:
            return name
        return self.names.setdefault(name, f"n{len(self.names)}")

    def _a(self, attr: str) -> str:
        if attr not in self.bound.attrs:
            return attr
        return self.attrs.setdefault(attr, f"a{len(self.attrs)}")

    def generic_visit(self, node: ast.AST) -> ast.AST:
        body = getattr(node, "body", None)
        if (isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
                and body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                and isinstance(body[0].value.value, str)):
            node.body = body[1:] or [ast.Pass()]  # a docstring says nothing about the code
        return super().generic_visit(node)

    def visit_Name(self, node: ast.Name) -> ast.AST:
        node.id = self._n(node.id)
        return node

    def visit_Attribute(self, node: ast.Attribute) -> ast.AST:
        self.generic_visit(node)
        node.attr = self._a(node.attr)
        return node

    def visit_arg(self, node: ast.arg) -> ast.AST:
        node.arg = self._n(node.arg)
        node.type_comment = None
        return self.generic_visit(node)

    def _def(self, node):
        node.name = self._n(node.name)
        return self.generic_visit(node)

    visit_FunctionDef = visit_AsyncFunctionDef = visit_ClassDef = _def

    def visit_alias(self, node: ast.alias) -> ast.AST:
        binding = node.asname or node.name.split(".")[0]
        new = self._n(binding)
        if node.asname:
            node.asname = new
        elif new != binding:  # ``import math``: keep the module, bind it under the placeholder
            node.asname = new
        return node

    def visit_keyword(self, node: ast.keyword) -> ast.AST:
        if node.arg is not None:
            node.arg = self._n(node.arg)  # a keyword naming the file's own parameter
        return self.generic_visit(node)

    def visit_ExceptHandler(self, node: ast.ExceptHandler) -> ast.AST:
        if node.name:
            node.name = self._n(node.name)
        return self.generic_visit(node)

    def visit_Global(self, node):
        node.names = [self._n(x) for x in node.names]
        return node

    visit_Nonlocal = visit_Global


def python_shape(source: str | bytes) -> str:
    """The normalised form of a Python module: ``ast.dump`` after :class:`_Rename` (names bound
    in the file → placeholders in order of appearance, docstrings dropped; comments and layout
    are gone with the parse). Raises SyntaxError (or ValueError) when it does not parse."""
    tree = ast.parse(source)
    bound = _Bound()
    bound.visit(tree)
    return ast.dump(_Rename(bound).visit(tree))


def mathscript_shape(source: str) -> str:
    """The normalised form of a MathScript program, from wblab's own parser
    (:func:`wblab.mathscript.parser.parse`; comments are gone there): the node's terminals
    (``Roll``, ``CommandL``, ``Gain1``…) and built-in calls keep their names, every other variable
    becomes ``v<k>`` in order of appearance, positions are dropped, numbers are their values
    (``1`` and ``1.0`` alike). Raises MathScriptError when it does not parse."""
    from wblab.mathscript import nodes as n
    from wblab.mathscript.interface import BY_NAME
    from wblab.mathscript.parser import parse

    stmts = parse(source)
    local: dict[str, str] = {}

    def var(name: str) -> str:
        if name in BY_NAME:
            return name
        return local.setdefault(name, f"v{len(local)}")

    assigned = {s.target if isinstance(s, n.Assign) else s.var
                for s in n.statements(stmts) if isinstance(s, (n.Assign, n.For))}

    def form(node: Any) -> Any:
        if isinstance(node, tuple):
            return tuple(form(x) for x in node)
        if isinstance(node, n.Num):
            return ("Num", repr(float(node.value)))
        if isinstance(node, n.Name):
            return ("Name", var(node.name) if node.name in assigned else node.name)
        if isinstance(node, (n.Assign, n.For)):
            key = "target" if isinstance(node, n.Assign) else "var"
            rest = [form(getattr(node, f.name)) for f in dataclasses.fields(node)
                    if f.name not in ("line", "column", key)]
            return (type(node).__name__, var(getattr(node, key)), *rest)
        if dataclasses.is_dataclass(node):
            return (type(node).__name__, *[form(getattr(node, f.name)) for f in dataclasses.fields(node)
                                           if f.name not in ("line", "column")])
        return node

    return repr(form(stmts))


def _graded_file(sub) -> Path | None:
    """The file the rubric grades for ``sub`` (a folder and its ``entry``, or the one file)."""
    path = Path(sub.path)
    return path / sub.entry if sub.entry else path


def submission_shape(sub) -> tuple[str | None, str | None]:
    """(digest of the normalised program, None) for ``sub``'s graded file, or (None, why it
    is not compared). The file is read as discovery reads it: no link followed, bounded."""
    from wblab.grade.discovery.safe_io import Unreadable, read_regular

    if sub.problem:
        return None, "nothing graded"
    path = _graded_file(sub)
    suffix = path.suffix.lower()
    if suffix not in (".py", ".m"):
        return None, f"not code ({path.name})"
    try:
        data = read_regular(path, MAX_SOURCE)
    except Unreadable as exc:
        return None, f"{path.name} {exc}"
    from wblab.errors import WblabError

    try:
        if suffix == ".py":
            shape = "py:" + python_shape(data)
        else:
            shape = "m:" + mathscript_shape(data.decode("utf-8", "replace"))
    except (SyntaxError, ValueError, WblabError):  # WblabError: the MathScript parser's
        return None, f"{path.name} does not parse"
    except (RecursionError, MemoryError):
        return None, f"{path.name} is nested too deeply to compare"
    except Exception as exc:  # a student's file must never end the class's report
        return None, f"{path.name} could not be compared ({type(exc).__name__})"
    return hashlib.sha256(shape.encode("utf-8", "surrogatepass")).hexdigest(), None


def shape_groups(submissions: Iterable) -> tuple[list[list[str]], list[dict[str, str]]]:
    """(groups of two or more ids whose graded files have the same shape, the submissions not
    compared with why), both sorted."""
    by_shape: dict[str, list[str]] = defaultdict(list)
    skipped = []
    for sub in submissions:
        digest, why = submission_shape(sub)
        if digest is None:
            skipped.append({"id": sub.id, "reason": why})
        else:
            by_shape[digest].append(sub.id)
    groups = sorted(sorted(ids) for ids in by_shape.values() if len(ids) > 1)
    return groups, sorted(skipped, key=lambda d: d["id"])
