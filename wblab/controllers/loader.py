"""Loading a student's ``controller.py`` into this process, for a student's own ``simulate`` runs.

The grader never uses this: it runs submissions in a child process (``wblab.grade``). Every way a
file can fail to give a usable ``Controller`` becomes one :class:`WblabError` line naming the file.
"""

from __future__ import annotations

import sys
import types
from pathlib import Path

from wblab.errors import WblabError


def contract_params(params) -> types.SimpleNamespace:
    """What a student's ``Controller(params, ts)`` is given: the Appendix A values by name, with
    attribute access (SPEC.md) — exactly what the grader's sandboxed child gives, so a controller
    that runs under ``simulate`` runs the same under ``grade``."""
    return types.SimpleNamespace(**params.values())


def controller_path(spec: str | Path) -> Path:
    """The ``controller.py`` a ``--controller`` path names (a file, or a folder holding one)."""
    path = Path(spec)
    if path.is_dir():
        path = path / "controller.py"
    if not path.is_file():
        raise WblabError(f"--controller: {path}: no such file (expected a controller.py)")
    return path


def load_controller_class(spec: str | Path) -> type:
    """Compile and run the file and return its ``Controller`` class."""
    path = controller_path(spec)
    try:
        source = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise WblabError(f"{path}: cannot read the controller ({exc})") from None
    try:
        code = compile(source, str(path), "exec")
    except SyntaxError as exc:
        raise WblabError(f"{path}:{exc.lineno}: syntax error: {exc.msg}") from None
    module = types.ModuleType("student_controller")
    module.__file__ = str(path)
    # Its own folder first on the import path, as the grader's runner does, so a controller
    # that imports a helper module beside it runs in simulate as it runs when graded.
    folder = str(path.resolve().parent)
    if folder not in sys.path:
        sys.path.insert(0, folder)
    try:
        exec(code, module.__dict__)
    except Exception as exc:  # the student's import-time code may raise anything
        raise WblabError(f"{path}: running the file raised {type(exc).__name__}: {exc}") from None
    cls = getattr(module, "Controller", None)
    if not isinstance(cls, type):
        raise WblabError(
            f"{path}: defines no class 'Controller' (expected Controller(params, ts) with "
            "update(t, state, ref) -> (u_left, u_right))"
        )
    if not callable(getattr(cls, "update", None)):
        raise WblabError(f"{path}: class Controller has no update(t, state, ref) method")
    return cls
