"""Writing TOML values as text: the gains files, the parameter files and the Lab 4 answers
template wblab writes, each of which ``tomllib`` must read back exactly."""

from __future__ import annotations

from typing import Any

# TOML basic strings may not hold a quotation mark, a backslash or a control character other than
# tab as they are (TOML 1.0, "String"); the short escapes where TOML has one, \uXXXX otherwise.
_SHORT_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\f": "\\f", "\n": "\\n", "\r": "\\r"}


def toml_string(s: str) -> str:
    """``s`` as a TOML basic string (quoted, escaped)."""
    out = []
    for ch in s:
        if ch in _SHORT_ESCAPES:
            out.append(_SHORT_ESCAPES[ch])
        elif (ord(ch) < 0x20 and ch != "\t") or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_value(v: Any) -> str:
    """A bool, number, string or list of them as TOML text; a number is written as a float with
    every digit (``repr``), so the file reads back to the same number."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v))  # inf and nan come out as TOML's own inf and nan
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")
