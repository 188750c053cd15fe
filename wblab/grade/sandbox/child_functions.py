"""The student's side of a batch of function calls (Labs 1-3), inside the runner: find the functions
the contracts name in ``kinematics.py`` / ``dynamics.py``, call one per row of a CALL in its
calling convention, and turn what comes back into a fixed number of floats or a message the
student can act on.

Child side: the standard library, numpy (students use it; the runner imports this module, and
with it numpy, before HELLO and before the uid drop) and its siblings. The conventions and their
row layouts are ``protocol.CONVENTIONS``; the contracts are docs/grading.md's "Labs 1-4".
"""

from __future__ import annotations

import os
import types
from typing import Any, Callable, Sequence

import numpy as np

try:  # in the runner, its siblings are top-level modules (the runner's own BadOutput, ...)
    from child_adapters import TEXT, BadOutput, StartFailure, exec_module, kind_of, not_numbers
    from protocol import FUNCTION_NAMES, KEY_POINTS
except ImportError:  # in the grader's process (its tests): the same modules through the package
    from wblab.grade.sandbox.child_adapters import (TEXT, BadOutput, StartFailure, exec_module, kind_of,
                                                    not_numbers)
    from wblab.grade.sandbox.protocol import FUNCTION_NAMES, KEY_POINTS

# The signature the contracts give each convention's function (for messages).
SIGNATURE = {"rotate": "rotate(points, phi, theta, psi)", "key_points": "key_points(phi, theta, psi, params)",
             "f_simplified": "f(state, force, torque, params)", "f_full": "f(state, pwm, params)"}

Call = Callable[[Sequence[float]], list[float]]  # one row of a CALL -> that row's answer, flat


# --- what the student's function returned ---------------------------------------------------------

def _leaves_above(value: Any, limit: int) -> bool:
    """Whether the nested lists/tuples/arrays ``value`` hold more than ``limit`` numbers, counted
    without converting anything, and stopping as soon as the count passes ``limit`` (so a list of
    10**8 values costs as little as one of ten). Deep nests of empty lists count too: an answer of
    at most two dimensions has at most ``2 * limit + 1`` lists and numbers in all."""
    leaves = nodes = 0
    todo = [value]
    while todo:
        item = todo.pop()
        nodes += 1
        if isinstance(item, np.ndarray):
            leaves += item.size
        elif isinstance(item, (list, tuple)):
            if len(item) > limit:
                return True
            todo.extend(item)
        else:
            leaves += 1
        if leaves > limit or nodes > 2 * limit + 2:
            return True
    return False


_HELD = {"c": "complex numbers", "U": "text", "S": "bytes", "O": "Python objects", "M": "dates",
         "m": "time spans", "V": "records"}


def _describe(value: Any, array: np.ndarray) -> str:
    """What came back (``value``, seen as ``array``), in the student's terms, without calling any
    of its methods."""
    what = f"an array of shape {array.shape}" if isinstance(value, np.ndarray) else kind_of(value)
    if isinstance(value, (list, tuple)) and array.ndim > 1:
        what += f" of shape {array.shape}"
    held = _HELD.get(array.dtype.kind)
    return f"{what} holding {held}" if held else what


def numbers(value: Any, shapes: Sequence[tuple[int, ...]], expected: str) -> list[float]:
    """The floats of ``value`` in row-major order, when it is an array-like of one of ``shapes``
    (all of one size) holding real numbers; else :class:`BadOutput` saying what came back.

    None, text, mappings and sets are refused before anything is converted; so is anything holding
    more numbers than the shapes do (a 10**8-element answer is refused by its size, never
    converted). Complex numbers and text inside are refused; NaN and infinities pass through (the
    grader decides what they mean)."""
    size = int(np.prod(shapes[0]))

    def bad(what: str) -> BadOutput:
        return BadOutput(f"{expected}, got {what}")

    if not_numbers(value):
        raise bad(kind_of(value))
    if isinstance(value, (list, tuple)):
        if _leaves_above(value, size):
            raise bad(f"{kind_of(value)} holding more than {size} numbers")
    elif not (isinstance(value, np.ndarray) or hasattr(type(value), "__array__")):
        raise bad(kind_of(value))  # a number, a generator, an object of the student's own
    try:
        array = np.asarray(value)  # subclasses (np.matrix) become plain arrays; no copy of an array
    except MemoryError:
        raise
    except BaseException:  # a ragged list, a student's __array__ that raises
        raise bad(f"{kind_of(value)} that is not an array of numbers") from None
    if not isinstance(array, np.ndarray):
        raise bad(kind_of(value))
    if array.size != size or tuple(array.shape) not in shapes:
        raise bad(_describe(value, array))
    kind = array.dtype.kind
    if kind in "biuf":
        return array.astype(float).ravel().tolist()
    if kind != "O":
        raise bad(_describe(value, array))
    # Numbers of the student's own types (Fraction, a sympy Float): each must become a real float.
    items = array.ravel().tolist()
    if any(isinstance(x, (*TEXT, complex, np.complexfloating)) for x in items):
        raise bad(f"{_describe(value, array)}, some of them text or complex numbers")
    try:
        flat = [float(x) for x in items]
    except MemoryError:
        raise
    except BaseException:
        raise bad(f"{_describe(value, array)} that are not all numbers") from None
    if any(type(x) is not float for x in flat):  # float() of a subclass instance is exact; belt and braces
        raise bad(f"{_describe(value, array)} that did not all convert to plain floats")
    return flat


# --- the four calling conventions ---------------------------------------------------------------

def _rotate(fn: Callable, params: types.SimpleNamespace) -> Call:
    def call(row: Sequence[float]) -> list[float]:
        n = (len(row) - 3) // 3
        points = np.array(row[3:], dtype=float).reshape(3, n)  # fresh each call: mutating it is harmless
        out = fn(points, row[0], row[1], row[2])
        return numbers(out, [(3, n)], f"rotate() must return the 3×{n} world-frame points "
                                       f"(a 3×{n} array, one column per point, like the points it was given)")
    return call


def _key_points(fn: Callable, params: types.SimpleNamespace) -> Call:
    expected = "key_points() must return a mapping with " + ", ".join(KEY_POINTS)

    def call(row: Sequence[float]) -> list[float]:
        out = fn(row[0], row[1], row[2], params)
        if not (isinstance(out, dict) or hasattr(type(out), "keys")):
            got = _describe(out, out) if isinstance(out, np.ndarray) else kind_of(out)
            raise BadOutput(f"{expected}, got {got}")
        flat: list[float] = []
        for name in KEY_POINTS:
            try:
                point = out[name]
            except KeyError:
                raise BadOutput(f"key_points() returned no '{name}' ({expected}, each a 3-vector)") from None
            except MemoryError:
                raise
            except BaseException:
                raise BadOutput(f"{expected}; its '{name}' could not be read") from None
            flat += numbers(point, [(3,), (3, 1), (1, 3)],
                            f"key_points()['{name}'] must be a 3-vector (x, y, z) in metres")
        return flat
    return call


_F_EXPECTED = "f() must return the 6 numbers of ẋ"
_F_SHAPES = [(6,), (6, 1), (1, 6)]


def _f_simplified(fn: Callable, params: types.SimpleNamespace) -> Call:
    def call(row: Sequence[float]) -> list[float]:
        return numbers(fn(np.array(row[:6], dtype=float), row[6], row[7], params), _F_SHAPES, _F_EXPECTED)
    return call


def _f_full(fn: Callable, params: types.SimpleNamespace) -> Call:
    def call(row: Sequence[float]) -> list[float]:
        return numbers(fn(np.array(row[:6], dtype=float), np.array(row[6:8], dtype=float), params),
                       _F_SHAPES, _F_EXPECTED)
    return call


_MAKERS = {"rotate": _rotate, "key_points": _key_points, "f_simplified": _f_simplified, "f_full": _f_full}


def module_name(entry: str) -> str:
    """The module name the student's file runs as: its own (``dynamics``), so a helper that
    imports it by name finds the same module."""
    return os.path.splitext(entry)[0]


def load_functions(root: str, entry: str, params: dict[str, float], conventions: Sequence[str]) -> list[Call]:
    """Run the student's ``entry`` and return one row caller per convention, in order. A function
    the contracts name that is missing or not callable is an ``import_error`` naming it. Each
    convention gets its own params namespace, built once (what one function does to it cannot
    reach another)."""
    module = exec_module(root, entry, module_name(entry))
    calls = []
    for convention in conventions:
        fn = module.__dict__.get(FUNCTION_NAMES[convention])
        if not callable(fn):
            raise StartFailure("import_error", f"{entry} defines no function {SIGNATURE[convention]}")
        calls.append(_MAKERS[convention](fn, types.SimpleNamespace(**params)))
    return calls
