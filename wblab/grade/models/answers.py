"""Lab 4's ``answers.toml``: the keys a student fills in (F_e, b_θ, b_φ, b_ψ and the design models'
A and B), their reference values, reading an untrusted file, scoring one answer, and the template.

A student's file is text from outside: it is parsed here, on the trusted side, and never run.
"""

from __future__ import annotations

import difflib
import math
import textwrap
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from wblab.grade.checks import linear_credit
from wblab.grade.reports.sanitize import clean_text
from wblab.params import Params

#: The one lab that hands in an answers file (labs 1–3 hand in code, labs 5–7 a controller).
ANSWERS_LAB = 4
#: A size a caller may read an answers file up to: a filled-in one is about 2 KB.
MAX_BYTES = 64 * 1024

_LON = ("θ", "θ̇")
_LAT = ("φ", "ψ", "φ̇", "ψ̇")
# The factor a number picks up when degrees are taken for radians (or the other way round).
_DEG = 180.0 / math.pi


@dataclass(frozen=True)
class AnswerKey:
    """One key of the answers file: its shape (``()`` a number, ``(rows, columns)`` a matrix), its
    SI unit, what it is (with the guide's equation), and the state each matrix row and column is
    (row i of A and B is the time derivative of state i)."""

    name: str
    shape: tuple[int, ...]
    unit: str
    meaning: str
    states: tuple[str, ...] = ()
    input: str = ""  # the input a B matrix's one column multiplies

    @property
    def is_matrix(self) -> bool:
        return bool(self.shape)

    def form(self) -> str:
        """The expected form in words: "a number", "a 4×4 matrix (rows φ, ψ, φ̇, ψ̇)"."""
        if not self.shape:
            return "a number"
        r, c = self.shape
        what = "column" if c == 1 else "matrix"
        return f"a {r}×{c} {what} (rows {', '.join(self.states)})"


ANSWER_KEYS: dict[str, AnswerKey] = {k.name: k for k in (
    AnswerKey("F_e", (), "N",
              "total force f_l + f_r that holds the pitch at θ_e: the moment balance "
              "ℓ1F = (m1ℓ1 − m2ℓ2)g cos θ_e (guide §4.1.2, Lab 4 item 1; Lab 5)"),
    AnswerKey("b_theta", (), "1/(kg·m), i.e. rad/s² per N",
              "pitch gain of θ/F̃ = b_θ/s² (guide eq. 4.6)"),
    AnswerKey("b_phi", (), "1/(kg·m²), i.e. rad/s² per N·m",
              "roll gain of φ/τ = b_φ/s² (guide eq. 4.13)"),
    AnswerKey("b_psi", (), "1/s², i.e. rad/s² of yaw per rad of roll",
              "yaw gain of ψ/φ = b_ψ/s² (guide eq. 4.14), at level flight (§4.2 takes θ = 0)"),
    AnswerKey("A_lon", (2, 2), "SI (x in rad and rad/s, ẋ in rad/s and rad/s²)",
              "longitudinal state matrix, ẋ_lon = A_lon x̃_lon + B_lon F̃ about (θ_e, 0) "
              "(guide eq. 4.4)", _LON),
    AnswerKey("B_lon", (2, 1), "rad/s² per N",
              "longitudinal input matrix, input F̃ = F − F_e (guide eq. 4.5)", _LON, "F̃"),
    AnswerKey("A_lat", (4, 4), "SI (x in rad and rad/s, ẋ in rad/s and rad/s²)",
              "lateral state matrix, ẋ_lat = A_lat x_lat + B_lat τ about the origin "
              "(guide eq. 4.10; §4.2 takes θ = 0, whatever θ_e)", _LAT),
    AnswerKey("B_lat", (4, 1), "rad/s² per N·m",
              "lateral input matrix, input τ (guide eq. 4.11)", _LAT, "τ"),
)}


def reference_answers(p: Params, theta_e: float) -> dict[str, float | np.ndarray]:
    """The right answers at pitch θ_e (rad): exactly the numbers ``wblab linearize --json
    --theta-e`` prints, since both come from :func:`wblab.design_models.linearize`. The gains are
    read off the models: b_θ = B_lon[1][0], b_φ = B_lat[2][0], b_ψ = A_lat[3][0]."""
    from wblab.design_models import linearize

    lin = linearize(p, theta_e)
    return {
        "F_e": float(lin.F_e),
        "b_theta": float(lin.lon.B[1, 0]),
        "b_phi": float(lin.lat.B[2, 0]),
        "b_psi": float(lin.lat.A[3, 0]),
        "A_lon": lin.lon.A.copy(), "B_lon": lin.lon.B.copy(),
        "A_lat": lin.lat.A.copy(), "B_lat": lin.lat.B.copy(),
    }


# --- reading a student's file --------------------------------------------------------------------

ANSWERED, UNANSWERED, PROBLEM = "answered", "not answered", "problem"


@dataclass(frozen=True)
class Answers:
    """What a student's answers file says, key by key.

    ``values`` holds each key answered in the right shape (a float, or a float array of the
    key's shape: a column is always rows×1); ``unanswered`` the keys missing or left as the
    template's ``""``; ``problems`` a one-line message for each key that is neither. When the file
    cannot be read at all (not UTF-8, not TOML), ``file_problem`` says why and where, and no key
    is anything else. ``unknown`` lists the top-level keys that are not answers (a note, not an
    error), made safe to print.
    """

    where: str
    values: Mapping[str, float | np.ndarray] = field(default_factory=dict)
    unanswered: tuple[str, ...] = ()
    problems: Mapping[str, str] = field(default_factory=dict)
    file_problem: str | None = None
    unknown: tuple[str, ...] = ()

    def status(self, key: str) -> str:
        """:data:`ANSWERED`, :data:`UNANSWERED` or :data:`PROBLEM` (also when the whole file is)."""
        if key in self.values:
            return ANSWERED
        if key in self.problems or self.file_problem:
            return PROBLEM
        return UNANSWERED

    @property
    def complete(self) -> bool:
        """Whether every key is answered in its shape (what ``wblab answers check`` asks)."""
        return self.file_problem is None and all(k in self.values for k in ANSWER_KEYS)

    @property
    def note(self) -> str | None:
        """One line about the keys that were ignored, with a likely meant key for each, or None."""
        if not self.unknown:
            return None
        shown = self.unknown[:8]
        parts = []
        for k in shown:
            meant = _meant_key(k)
            parts.append(f"{k} (did you mean {meant}?)" if meant else k)
        more = f" and {len(self.unknown) - len(shown)} more" if len(self.unknown) > len(shown) else ""
        return (f"{self.where}: ignored key{'s' if len(self.unknown) > 1 else ''} "
                f"{', '.join(parts)}{more}; the answers are {', '.join(ANSWER_KEYS)}")


def _meant_key(name: str) -> str | None:
    lowered = {k.lower(): k for k in ANSWER_KEYS}
    hit = difflib.get_close_matches(name.lower(), list(lowered), n=1, cutoff=0.75)
    return lowered[hit[0]] if hit else None


def read_answers(raw: bytes, where: str) -> Answers:
    """Parse an answers file's bytes (the caller bounds their size, e.g. :data:`MAX_BYTES`).

    Never raises for anything the bytes hold: text that is not UTF-8 or not TOML is one
    ``file_problem`` naming the line and column; each key is then a value of its shape (numbers;
    integers are fine; no booleans, strings, NaN or infinities), unanswered (missing, or the
    template's ``""``, whole or in every entry), or a one-line problem saying what was expected.
    A column may be written as ``[[a], [b]]`` or flat, ``[a, b]``. Every value is SI (rad, rad/s):
    nothing is converted.
    """
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        # in characters, as TOML's own messages count: the line up to the bad byte is valid UTF-8
        column = len(raw[raw.rfind(b"\n", 0, exc.start) + 1:exc.start].decode("utf-8")) + 1
        return Answers(where, file_problem=f"{where}: not UTF-8 text (byte 0x{raw[exc.start]:02x} "
                                           f"at line {line}, column {column}); save it as UTF-8")
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]
    try:
        # A byte-order mark is how some Windows editors begin UTF-8; TOML does not allow one.
        data = tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        return Answers(where, file_problem=f"{where}: not valid TOML ({exc})")
    except RecursionError:
        return Answers(where, file_problem=f"{where}: not readable as answers (arrays or tables "
                                           "nested too deeply)")
    values: dict[str, float | np.ndarray] = {}
    unanswered: list[str] = []
    problems: dict[str, str] = {}
    for key in ANSWER_KEYS.values():
        if key.name not in data:
            unanswered.append(key.name)
            continue
        status, got = _read_key(key, data[key.name])
        if status == ANSWERED:
            values[key.name] = got
        elif status == UNANSWERED:
            unanswered.append(key.name)
        else:
            problems[key.name] = f"{key.name}: {got}"
    unknown = tuple(clean_text(k, 40) for k in data if k not in ANSWER_KEYS)
    return Answers(where, values, tuple(unanswered), problems, None, unknown)


def _describe(v: Any) -> str:
    """What a TOML value is, in words, without quoting it (a student's text is not echoed)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, (int, float)):
        return "a number"
    if isinstance(v, str):
        return "an empty string" if v == "" else "a string"
    if isinstance(v, list):
        return f"a list of {len(v)}"
    if isinstance(v, dict):
        return "a table"
    return "a date or time"


def _number(v: Any) -> float | None:
    """``v`` as a finite float, or None if it is not a finite number (a bool is not a number)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        x = float(v)
    except OverflowError:  # TOML integers are unbounded in tomllib; 10**400 has no float
        return None
    return x if math.isfinite(x) else None


def _cell(i: int, j: int) -> str:
    return f"({i + 1}, {j + 1})"


def _read_key(key: AnswerKey, v: Any) -> tuple[str, Any]:
    """(ANSWERED, value) | (UNANSWERED, None) | (PROBLEM, message without the key's name)."""
    if isinstance(v, str) and v == "":
        return UNANSWERED, None
    if not key.is_matrix:
        x = _number(v)
        if x is None:
            return PROBLEM, f"expected a finite number, got {_describe(v)}"
        return ANSWERED, x
    rows, cols = key.shape
    expected = f"expected {key.form()}"
    if not isinstance(v, list):
        return PROBLEM, f"{expected}, got {_describe(v)}"
    if cols == 1 and v and not any(isinstance(e, list) for e in v):
        v = [[e] for e in v]  # a column written flat, [a, b]
    elif cols > 1 and v and not any(isinstance(e, list) for e in v):
        return PROBLEM, f"{expected}, got a flat list of {len(v)} (write one list per row)"
    if not all(isinstance(e, list) for e in v):
        bad = next(i for i, e in enumerate(v) if not isinstance(e, list))
        return PROBLEM, f"{expected}, got row {bad + 1} as {_describe(v[bad])}, not a list"
    lengths = [len(e) for e in v]
    if len(v) != rows or any(n != cols for n in lengths):
        if not v:
            got = "an empty list"
        elif len(set(lengths)) == 1:
            got = f"{len(v)} row{'s' if len(v) != 1 else ''} of {lengths[0]}"
        else:
            shown = ", ".join(map(str, lengths[:8])) + (", …" if len(lengths) > 8 else "")
            got = f"rows of {shown} entries"
        return PROBLEM, f"{expected}, got {got}"
    out = np.empty((rows, cols))
    empty, bad = [], []
    for i, row in enumerate(v):
        for j, e in enumerate(row):
            if isinstance(e, str) and e == "":
                empty.append((i, j))
                continue
            x = _number(e)
            if x is None:
                bad.append((i, j, e))
            else:
                out[i, j] = x
    if bad:
        i, j, e = bad[0]
        more = f" (and {len(bad) - 1} more entr{'ies' if len(bad) > 2 else 'y'})" if len(bad) > 1 else ""
        return PROBLEM, f"entry {_cell(i, j)} is {_describe(e)}; expected a finite number{more}"
    if len(empty) == rows * cols:
        return UNANSWERED, None
    if empty:
        cells = ", ".join(_cell(i, j) for i, j in empty[:4]) + (", …" if len(empty) > 4 else "")
        return PROBLEM, (f"entr{'ies' if len(empty) > 1 else 'y'} {cells} still empty; fill in every "
                         "entry (or leave them all empty to not answer)")
    return ANSWERED, out


# --- scoring one answer ---------------------------------------------------------------------------

# The denominator's floor: only an all-zero expected matrix gets near it (none of Lab 4's is).
_TINY = 1e-12


def _band(measured: float, bound: float) -> str:
    """How far off, in bands of the bound, never the exact error: an exact "off by 4.3 %" of a
    wrong 5.0 gives the right answer, 5.0/(1 − 0.043), at the next submission."""
    if measured <= 2.0 * bound:
        return "by more than the bound but less than twice it"
    if measured <= 10.0 * bound:
        return "by 2 to 10 times the bound"
    return "by more than 10 times the bound"


def score_answer(given: Any, expected: Any, bound: float, partial: float | None,
                 *, key: str = "the answer") -> tuple[bool, float, float | None, str]:
    """Score one answer: (passed, fraction of the points, measured, message).

    ``measured`` is the relative error max|given − expected| / max(max|expected|, tiny) over the
    key's entries. A matrix is scaled by its largest entry, not entry by entry, because most of its
    entries are exact zeros and ones: an error relative to a zero entry has no size (any answer but
    0 would be infinitely wrong), and an error in a small entry is small on the scale the model
    acts on. So a zero entry answered as 0.06 in A_lat counts as 0.06/b_ψ, and an all-zero
    expected matrix (none in Lab 4) would compare absolutely, through the tiny floor.
    Credit is :func:`linear_credit` with ``bound`` (a fraction: 0.01 is 1 %) and ``partial``,
    the rule of the controller checks. ``given`` None is "not answered", 0 points; a wrong shape
    is 0 points. The message names the worst entry and how far off it is in bands of the bound,
    never the exact error or the expected value (a student would work it back or copy it): "A_lat:
    entry (4, 1) is off by 2 to 10 times the bound (bound 1 % of the matrix's largest entry)", "b_psi is off by a factor of 57.3 (180/π): degrees for radians?",
    "F_e has the wrong sign".
    """
    if given is None:
        return False, 0.0, None, f"{key}: not answered"
    e = np.asarray(expected, dtype=float)
    try:
        g = np.asarray(given, dtype=float)
    except (TypeError, ValueError, OverflowError):
        return False, 0.0, None, f"{key}: not a number or a matrix of numbers"
    matrix = e.ndim > 0
    if g.shape != e.shape:
        got = "a number" if g.ndim == 0 else "×".join(map(str, g.shape))
        want = "a number" if not matrix else "a " + "×".join(map(str, e.shape)) + " matrix"
        return False, 0.0, None, f"{key}: expected {want}, got {got}"
    if not np.all(np.isfinite(g)):
        return False, 0.0, None, f"{key}: not every entry is a finite number"
    with np.errstate(all="ignore"):
        scale = max(float(np.max(np.abs(e))), _TINY)
        err = np.abs(g - e) / scale
        measured = float(np.max(err))
        k = np.unravel_index(int(np.argmax(err)), e.shape) if matrix else ()
    bound_text = f"bound {100 * bound:g} %"
    if not math.isfinite(measured):  # entries near 1e308 overflow the difference
        return False, 0.0, None, f"{key} is off by far more than the bound ({bound_text})"
    passed, frac = linear_credit("max", bound, partial, measured)
    if passed:
        return True, frac, measured, f"{key} is within the bound ({bound_text})"
    label = f"{key}: entry {_cell(*k)}" if matrix else key
    of = " of the matrix's largest entry" if matrix else ""
    message = (_diagnosis(key, label, g, e, k, scale, bound)
               or f"{label} is off {_band(measured, bound)} ({bound_text}{of})")
    return False, frac, measured, message


def _diagnosis(key: str, label: str, g: np.ndarray, e: np.ndarray, k: tuple, scale: float,
               bound: float) -> str | None:
    """The known mistake that explains a failed answer exactly, or None: the whole answer's sign,
    the worst entry's sign, or the worst entry off by 180/π (degrees for radians)."""
    tol = max(bound, 1e-3)  # the factor itself, rounded as students round it
    with np.errstate(all="ignore"):
        # One nonzero entry flipped is that entry's sign (said below, with where it is).
        if np.count_nonzero(e) > (1 if e.ndim else 0) and float(np.max(np.abs(-g - e))) / scale <= tol:
            return f"{key} has the wrong sign"
        gk, ek = float(g[k]), float(e[k])
        if ek == 0:
            return None
        if e.ndim > 0 and abs(-gk - ek) / scale <= tol:
            return f"{label} has the wrong sign"
        ratio = gk / ek
        if abs(ratio / _DEG - 1) <= tol:
            return f"{label} is off by a factor of {_DEG:.1f} (180/π): degrees for radians?"
        if abs(ratio * _DEG - 1) <= tol:
            return f"{label} is off by a factor of 1/{_DEG:.1f} (π/180): degrees for radians?"
    return None


# --- the template ----------------------------------------------------------------------------------

def template_text(lab: int, theta_e_deg: float) -> str:
    """An answers file with every key and no values: ``""`` placeholders in each key's shape
    (``A_lon = [["", ""], ["", ""]]``), each key commented with its meaning, unit, state order and
    the θ_e it is at. :func:`read_answers` reads it as all unanswered.

    ``lab`` must be :data:`ANSWERS_LAB` and ``theta_e_deg`` a finite pitch in (−90°, 90°): the
    CLI says so to a user; here a wrong one is a ``ValueError``.
    """
    if lab != ANSWERS_LAB:
        raise ValueError(f"only Lab {ANSWERS_LAB} has an answers file, not Lab {lab}")
    if not (math.isfinite(theta_e_deg) and abs(theta_e_deg) < 90):
        raise ValueError(f"θ_e must be a pitch in (−90°, 90°), got {theta_e_deg!r}")
    at = f"θ_e = {theta_e_deg:g}° ({math.radians(theta_e_deg):.6g} rad)"
    lines = [
        f"# Lab {lab} answers: the design models of guide §4, linearized at {at}.",
        "# Replace every empty string by a number. Everything is SI: angles in rad, rates in rad/s,",
        "# so there is nothing to convert (write no degrees). Integers are fine (0, 1).",
        "# A matrix is one list per row, rows and columns in the state order the key names; row i",
        "# holds the time derivative of state i. A column (B_lon, B_lat) may also be written flat:",
        "# [[a], [b]] and [a, b] are the same answer.",
        "# A key left empty (or deleted) is not answered and scores 0; a matrix filled in only in",
        "# part is an error. Check the file's form (not its numbers) before you hand it in:",
        "#     wblab answers check answers.toml",
        "",
    ]
    for key in ANSWER_KEYS.values():
        about = [f"{key.name}: {key.meaning}.", f"Unit: {key.unit}. At {at}."]
        if key.is_matrix:
            rows, cols = key.shape
            columns = (f"columns {', '.join(key.states)}" if cols > 1
                       else f"one column, the input {key.input}")
            about.append(f"Shape: {key.form()}; {columns}.")
        for i, sentence in enumerate(about):
            lines += textwrap.wrap(sentence, 96, initial_indent="# " if i == 0 else "#   ",
                                   subsequent_indent="#   ")
        if not key.is_matrix:
            lines += [f'{key.name} = ""', ""]
            continue
        lines.append(f"{key.name} = [")
        cell = ", ".join(['""'] * cols)
        lines += [f"  [{cell}],  # d/dt {s}" for s in key.states]
        lines += ["]", ""]
    return "\n".join(lines)
