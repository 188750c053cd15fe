"""Making grader records safe to put in a report: text that may come from a student (ids from
folder names, exception messages, printed output) and numbers that may not be finite.

Every writer in :mod:`wblab.grade.reports` goes through these helpers so that a hostile string
cannot break a file's syntax (XML, CSV, Markdown), disguise a line (bidi overrides), or escape a
directory (ids used as file names), and so that NaN/Inf never reach a JSON file.
"""

from __future__ import annotations

import hashlib
import math
import numbers
import re

# Characters XML 1.0 forbids (C0 controls but tab/LF/CR, lone surrogates, U+FFFE/U+FFFF), plus
# characters that are legal but can make text lie about itself: C1 controls, zero-width marks,
# the Unicode line/paragraph separators, bidi embeddings/overrides/isolates and the BOM.
_UNSAFE = re.compile(
    "[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]"
    "|[\u007f-\u009f\u200b-\u200f\u2028\u2029\u202a-\u202e\u2066-\u2069\ufeff]"
)
_NEWLINES = re.compile(r"\r\n|[\r\n\t]")
TRUNCATED = "… [truncated]"


def clean_text(text: object, limit: int, *, multiline: bool = False) -> str:
    """``text`` as a string with unsafe characters replaced by spaces, clipped to ``limit``.

    Parameters
    ----------
    text : object
        Anything; ``None`` becomes ``""``, other objects their ``str``.
    limit : int
        Maximum length in characters (the clip marker included).
    multiline : bool
        Keep line breaks (as ``\\n``) and tabs, for output logs; otherwise each becomes a space,
        since a message is one line in every report.
    """
    s = "" if text is None else str(text)
    s = _UNSAFE.sub(" ", s)
    # Line ends are normalized either way: XML parsers would turn a CR into LF anyway.
    s = _NEWLINES.sub(" ", s) if not multiline else s.replace("\r\n", "\n").replace("\r", "\n")
    if len(s) > limit:
        s = s[: max(0, limit - len(TRUNCATED))] + TRUNCATED
    return s


def terminal_text(text: object, limit: int = 2000) -> str:
    """``text`` made safe for a terminal, as one line: no escape sequence (ESC and every other
    control character become spaces, so colours, cursor moves and titles cannot be injected), no
    line break (a newline in an id cannot fake a table row), no bidi trick; clipped to ``limit``.
    The result is plain text: escape it before handing it to rich markup."""
    return clean_text(text, limit)


def finite_or_none(value: object) -> float | None:
    """``value`` as a float, or None when it is missing, not a number, NaN or infinite."""
    if value is None or isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    v = float(value)
    return v if math.isfinite(v) else None


def fmt_number(value: object) -> str:
    """A short, deterministic rendering of a number: ``10``, ``7.5``, ``0.333333``; ``""`` if
    not finite. Integral values lose the ``.0``; others are rounded to 6 decimals."""
    v = finite_or_none(value)
    if v is None:
        return ""
    if v == int(v) and abs(v) < 1e15:
        return str(int(v))
    return repr(round(v, 6))


# File-name safety --------------------------------------------------------------------------------

_KEEP = re.compile(r"[^A-Za-z0-9_.-]")
_HASHED = re.compile(r"-[0-9a-f]{12}$")
_RESERVED = {"CON", "PRN", "AUX", "NUL", *(f"COM{i}" for i in range(10)),
             *(f"LPT{i}" for i in range(10))}
NAME_LIMIT = 64


def safe_filename(name: str, limit: int = NAME_LIMIT) -> str:
    """A file name derived from ``name`` (a student id, a scenario name) that stays in its folder.

    Keeps ``[A-Za-z0-9_.-]``; anything else becomes ``_``, runs of dots become one dot, leading
    dots and dashes are dropped (no hidden files, no ``-option`` look-alikes) and Windows device
    names are avoided. When *anything* was changed, or the name is longer than ``limit``, the
    kept part is cut to ``limit − 13`` characters and ``-`` plus the first 12 hex digits of
    SHA-256 of the original are appended, so the result is never longer than ``limit``.

    The map is deterministic and collision-free in practice: unchanged names never end in
    ``-<12 hex>`` (a name that does is treated as changed and hashed too), so an unchanged name
    can never equal a hashed one, and two hashed names collide only if their 48-bit hash
    prefixes do. (Names differing only in letter case stay distinct strings, but would share a
    file on a case-insensitive file system.)
    """
    original = str(name)
    kept = _KEEP.sub("_", original)
    kept = re.sub(r"\.{2,}", ".", kept).lstrip(".-")
    stem = kept.split(".", 1)[0].upper()
    if (kept == original and 0 < len(kept) <= limit and stem not in _RESERVED
            and not _HASHED.search(kept)):
        return kept
    digest = hashlib.sha256(original.encode("utf-8", "surrogatepass")).hexdigest()[:12]
    return f"{kept[: max(1, limit - 13)] or '_'}-{digest}"


def points_text(value: object) -> str:
    """Points and scores for reading: to 0.01 (``41.06``, ``100``), "—" when not a number; the
    same on every page a person reads (summary.md, index.html, the class statistics); the records
    keep every digit."""
    v = finite_or_none(value)
    return "—" if v is None else fmt_number(round(v, 2))


_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>|~&#!$])")
MARKDOWN_CELL = 300  # characters of a markdown cell unless told otherwise


def markdown_text(text: object, limit: int = MARKDOWN_CELL) -> str:
    """Text safe inside a markdown table cell, list item or heading: one line, clipped, markdown
    and HTML metacharacters backslash-escaped (CommonMark allows it for any ASCII punctuation);
    both summary.md files use it."""
    return _MD_SPECIAL.sub(r"\\\1", clean_text(text, limit))
