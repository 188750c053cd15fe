"""wblab's MathScript: the subset of MATLAB that LabVIEW's MathScript node runs on the whirlybird,
parsed, checked and compiled to Python so a controller's text runs exactly, and fast, off the hardware.

``compile_mathscript(text)`` gives a :class:`~wblab.mathscript.compiler.Program`; the node's terminal
names live in :mod:`wblab.mathscript.interface`. Importing this package loads nothing heavy (lark
is imported on the first parse).
"""

from __future__ import annotations

from wblab.mathscript.errors import MathScriptError

__all__ = ["MathScriptError", "Program", "compile_mathscript"]


def __getattr__(name: str):
    if name in ("Program", "compile_mathscript"):
        from wblab.mathscript import compiler

        return getattr(compiler, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
