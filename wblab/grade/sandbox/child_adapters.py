"""The student's side of a loop period, inside the runner: load the submission, build one controller
per scenario, call it, and turn what comes back into two floats or a message the student can act on.

Child side: standard library only (``wblab.mathscript`` for MathScript submissions, imported by the
runner before the student's code is read). Messages name the student's own file and line, never the
runner's paths: the traceback is filtered to frames inside the submission folder.
"""

from __future__ import annotations

import os
import sys
import traceback
import types
from typing import Any, Callable, Sequence

Stepper = Callable[[Sequence[float]], Any]  # one observation (N_OBS floats) -> raw command


class StartFailure(Exception):
    """The submission cannot be loaded or built; ``kind`` is a verdict kind."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind
        self.message = message


class BadOutput(Exception):
    """What update() returned is not two numbers."""


# --- describing what went wrong, in the student's terms -------------------------------------------

def _safe_str(exc: BaseException, limit: int = 200) -> str:
    try:  # the student's __str__ may raise; an endless one is the parent's timeout
        text = str(exc)
    except BaseException:
        text = "<the exception's message could not be printed>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _rel(path: str, root: str) -> str:
    return os.path.relpath(path, root) if path.startswith(root + os.sep) else os.path.basename(path)


def where(tb, root: str) -> str | None:
    """``file:line`` of the innermost traceback frame in the student's own files, if any."""
    last = None
    for frame, lineno in traceback.walk_tb(tb):
        filename = frame.f_code.co_filename
        if isinstance(filename, str) and filename.startswith(root + os.sep):
            last = f"{_rel(filename, root)}:{lineno}"
    return last


def describe(exc: BaseException, root: str, doing: str, who: str = "a controller") -> str:
    """One line: where, what was being done, the exception type and message (``who`` is what
    must return instead of exiting)."""
    loc = where(exc.__traceback__, root)
    prefix = f"{loc}: " if loc else ""
    name = type(exc).__name__
    if isinstance(exc, SystemExit):
        return f"{prefix}{doing} called sys.exit({_safe_str(exc)}); {who} must return, not exit"
    if isinstance(exc, SyntaxError) and isinstance(exc.filename, str):
        return f"{_rel(exc.filename, root)}:{exc.lineno}: syntax error: {exc.msg}"
    return f"{prefix}{doing} raised {name}: {_safe_str(exc)}"


def kind_of(value: Any) -> str:
    """What a value is, without calling any of its (student-defined) methods."""
    if value is None:
        return "None"
    if isinstance(value, (tuple, list)):
        return f"a {type(value).__name__} of {len(value)} values"
    return f"a {type(value).__name__}"


# --- the return value -----------------------------------------------------------------------------

TEXT = (str, bytes, bytearray, memoryview)


def not_numbers(value: Any) -> bool:
    """Whether ``value`` is of a kind no numeric answer may be, whatever it holds: None, text
    (``float("50")`` would accept it), mappings and sets (unordered; also what a fake
    ``{"score": 100}`` is)."""
    return value is None or isinstance(value, (*TEXT, dict, set, frozenset)) or hasattr(type(value), "keys")


def to_pwm(value: Any) -> tuple[float, float]:
    """Two Python floats from update()'s return value, or :class:`BadOutput`.

    Accepted: any iterable of exactly two real numbers (tuple, list, numpy array, ...). Rejected:
    text (``float("50")`` would accept it), mappings and sets (unordered; also what a fake
    ``{"score": 100}`` is), complex numbers, objects whose ``__float__`` raises or does not return
    a float. NaN and infinities pass through: the grader decides what they mean.
    """
    expected = "update() must return two numbers (u_left, u_right)"
    if not_numbers(value):
        raise BadOutput(f"{expected}, got {kind_of(value)}")
    try:
        iterator = iter(value)
        items = []
        for item in iterator:  # at most three: a generator may be endless
            items.append(item)
            if len(items) > 2:
                break
    except MemoryError:
        raise
    except BaseException:
        raise BadOutput(f"{expected}, got {kind_of(value)}") from None
    if len(items) != 2:
        more = " with more than 2 values" if len(items) > 2 else ""
        raise BadOutput(f"{expected}, got {kind_of(value)}{more}")
    out = []
    for item in items:
        if isinstance(item, TEXT) or isinstance(item, complex):
            raise BadOutput(f"{expected}, got {kind_of(item)} among them")
        try:
            number = float(item)
        except MemoryError:
            raise
        except BaseException:
            raise BadOutput(f"{expected}; {kind_of(item)} could not be converted to a number") from None
        if type(number) is not float:  # float() of a subclass instance is exact; belt and braces
            raise BadOutput(f"{expected}; {kind_of(item)} did not convert to a plain float")
        out.append(number)
    return out[0], out[1]


# --- Python submissions ----------------------------------------------------------------------------

def exec_module(root: str, entry: str, name: str) -> types.ModuleType:
    """Run the student's ``entry`` (below ``root``) as the module ``name``; StartFailure with the
    student's file and line when it does not parse or raises. Its folder goes first on the import
    path: a submission folder may hold helper modules next to the entry."""
    path = os.path.join(root, entry)
    try:
        with open(path, "rb") as f:
            source = f.read()
    except OSError as exc:
        raise StartFailure("import_error", f"{entry}: cannot read the file ({exc.strerror})") from None
    try:
        code = compile(source, path, "exec", dont_inherit=True)
    except SyntaxError as exc:
        raise StartFailure("syntax_error", describe(exc, root, "")) from None
    except (ValueError, UnicodeDecodeError) as exc:  # NUL bytes, undecodable text
        raise StartFailure("syntax_error", f"{entry}: not valid Python source ({_safe_str(exc)})") from None

    module = types.ModuleType(name)
    module.__file__ = path
    sys.modules[name] = module
    sys.path.insert(0, root)
    try:
        exec(code, module.__dict__)
    except MemoryError:
        raise
    except SyntaxError as exc:  # in a helper module the student imports
        raise StartFailure("syntax_error", describe(exc, root, "")) from None
    except ImportError as exc:
        raise StartFailure("import_error", describe(exc, root, f"running {entry}")) from None
    except BaseException as exc:
        raise StartFailure("exception", describe(exc, root, f"running {entry}")) from None
    return module


CONTROLLER_MODULE = "controller"  # the module name a controller's file runs as, whatever its file name


def load_python(root: str, entry: str, params: dict[str, float], ts: float, n: int) -> list[Stepper]:
    """Run the student's ``entry`` (below ``root``) and build one ``Controller(params, ts)`` per
    scenario, each with its own params namespace (so one scenario cannot change another's)."""
    module = exec_module(root, entry, CONTROLLER_MODULE)
    cls = module.__dict__.get("Controller")
    try:
        ok = isinstance(cls, type) and callable(getattr(cls, "update", None))
    except MemoryError:
        raise
    except BaseException:
        ok = False
    if not ok:
        raise StartFailure(
            "import_error",
            f"{entry} defines no class 'Controller' with a method update(t, state, ref) "
            "(expected Controller(params, ts) and update(t, state, ref) -> (u_left, u_right))",
        )
    steppers: list[Stepper] = []
    for _ in range(n):
        try:
            controller = cls(types.SimpleNamespace(**params), ts)
        except MemoryError:
            raise
        except BaseException as exc:
            raise StartFailure("exception", describe(exc, root, "Controller(params, ts)")) from None

        def step(obs, c=controller):
            return c.update(obs[0], tuple(obs[1:7]), (obs[7], obs[8]))

        steppers.append(step)
    return steppers


# --- MathScript controllers (Lab 7) ---------------------------------------------------------------

class StepFailure(Exception):
    """A loop period failed with a message already in the student's terms (e.g. a MathScript
    run-time error, which names its own line)."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


def _node_inputs(obs: Sequence[float], ts: float) -> dict[str, float]:
    """The node's inputs for one observation, by the WBRT emulation's own mapping
    (:func:`wblab.mathscript.wbrt.node_inputs`), so ``simulate`` and ``grade`` feed a .m alike.
    Gains and Variable1..4 are added by the stepper."""
    from wblab.mathscript.wbrt import node_inputs

    return node_inputs(obs[0], obs[1:7], obs[7:9], obs[9:12], obs[12:15], ts)


def warm_up_mathscript() -> None:
    """Import the MathScript compiler and its parser (trusted code) before any student input is
    read and before the uid drop; a failure here is the grader's, not the student's."""
    from wblab.mathscript import compile_mathscript

    compile_mathscript("CommandL = 0;\nCommandR = 0;\n", "warm-up.m")


def load_mathscript(root: str, entry: str, ts: float, n: int, options: dict) -> list[Stepper]:
    """Compile the student's .m text with ``wblab.mathscript`` and make one stepper per scenario.

    This is the one place that knows the MathScript package's API (``compile_mathscript(text,
    filename)``, ``Program.make_fast(inputs, outputs)``, ``interface``'s name tables)."""
    from wblab.mathscript import compile_mathscript, interface

    path = os.path.join(root, entry)
    try:
        with open(path, "rb") as f:
            text = f.read().decode("utf-8")
    except OSError as exc:
        raise StartFailure("import_error", f"{entry}: cannot read the file ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise StartFailure("syntax_error", f"{entry}: not UTF-8 text") from None
    gain_names = [name for name in interface.INPUT_NAMES if name.startswith("Gain")]
    gains = [float(g) for g in (options.get("gains") or [])][: len(gain_names)]
    gains += [0.0] * (len(gain_names) - len(gains))
    outputs = ("CommandL", "CommandR", *interface.STATE_NAMES)
    try:
        program = compile_mathscript(text, entry)
        fast = program.make_fast(interface.INPUT_NAMES, outputs)
    except MemoryError:
        raise
    except Exception as exc:  # MathScriptError: "file:line:col: message", already the student's terms
        raise StartFailure("syntax_error", _safe_str(exc, 300)) from None
    fixed = dict(zip(gain_names, gains))
    return [mathscript_stepper(fast, interface.INPUT_NAMES, interface.STATE_NAMES, fixed, ts)
            for _ in range(n)]


def mathscript_stepper(fast, input_names, state_names, fixed: dict[str, float], ts: float) -> Stepper:
    """One scenario's node: carries Variable1..4 from one call to the next (0 at start) and returns
    (CommandL, CommandR)."""
    state = {name: 0.0 for name in state_names}

    def step(obs):
        inputs = _node_inputs(obs, ts)
        inputs.update(fixed)
        inputs.update(state)
        try:
            out = fast(*(inputs[name] for name in input_names))
        except MemoryError:
            raise
        except Exception as exc:
            raise StepFailure(_safe_str(exc, 300)) from None
        state.update(zip(state_names, out[2:]))
        return out[0], out[1]

    return step
