"""The one error a MathScript program can give: what is wrong, and where (``file:line:col: message``).

Parse, check and run-time failures all become :class:`MathScriptError`, so a caller catches one type.
"""

from __future__ import annotations

from wblab.errors import WblabError


class MathScriptError(WblabError):
    """A MathScript program outside the node's subset, or one that failed while it ran.

    ``line`` and ``column`` are 1-based and ``None`` when the problem has no single place
    (an output that no statement assigns, say); ``message`` is the text without the location.
    """

    def __init__(
        self,
        message: str,
        *,
        filename: str = "<mathscript>",
        line: int | None = None,
        column: int | None = None,
    ) -> None:
        self.message = message
        self.filename = filename
        self.line = line
        self.column = column
        super().__init__(self.formatted())

    def formatted(self) -> str:
        """``file:line:col: message`` (or ``file: message`` when there is no place)."""
        if self.line is None:
            return f"{self.filename}: {self.message}"
        return f"{self.filename}:{self.line}:{self.column or 1}: {self.message}"
