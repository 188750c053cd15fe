"""One rule for finding a student's controller, in every mode (class folder, one submission,
Gradescope, PrairieLearn, LMS downloads):

* the controller is the one Python file that **defines** ``class Controller`` (found by parsing
  with :mod:`ast`, never by importing), wherever it sits among the student's files, or the one
  ``.m`` file; helper modules beside it are fine;
* if no file defines the class, a file named ``controller.py`` is it (it may import the class, or
  not parse: the sandbox then reports the syntax error), or the only ``.py`` file there is;
* a file whose ``Controller`` another candidate imports is that one's helper, not a candidate;
* two candidates (two ``Controller`` classes, two ``.m`` files, a ``.py`` and a ``.m``) is
  ``no_submission`` with a message naming them, unless the rubric's ``kind`` picks one (then a
  note names what was graded);
* a submission more than 8 folders deep, with too many files or bytes, is refused
  (``import_error``) before anything is read.

The sandbox copies the controller's **own folder** (so helpers beside it import) and loads the
controller by its file name (``Submission.entry``). Every byte is read by
:mod:`.safe_io`: no link followed, regular single-link files only, sizes checked first.
"""

from __future__ import annotations

import ast
import hashlib
import os
import re
import stat
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

from wblab.grade.discovery.safe_io import Listed, Listing, Unreadable, read_regular, walk
from wblab.grade.sandbox.private_copy import MAX_BYTES

MAX_PARSE = 1 << 20   # a .py larger than this is not parsed for ``class Controller``
MAX_GAINS = 64 * 1024


@dataclass(frozen=True)
class Submission:
    """One student's submission. ``problem`` is set when there is nothing gradable, with the
    verdict it gets (``no_submission``, or ``import_error`` for a refused one)."""

    id: str
    path: Path            # what the sandbox copies: the controller's folder, or the one file
    kind: str             # "python" | "mathscript" | "" (nothing found)
    hash: str
    problem: str | None = None
    gains: tuple[float, ...] | None = None  # MathScript Gain1…Gain9 from a gains.toml beside it
    note: str | None = None  # something the student should know that is not a failure
    entry: str | None = None  # the controller's file name inside ``path`` (a folder)
    verdict: str = "no_submission"  # the verdict of a ``problem``
    source: str = ""      # the student's entry as found (folder, file, or LMS name), for reports
    meta: tuple[tuple[str, str], ...] = ()  # LMS facts: name, user id, submission id, …
    infrastructure: bool = False  # ``problem`` is the grader's failure to read it, not the student's
    other_lab: bool = False  # ``problem``: only the other lab's f is there (Lab 2's for Lab 3, …)

    @property
    def meta_dict(self) -> dict[str, str]:
        return dict(self.meta)


def _hash_update(h, rel: str, data: bytes | None) -> None:
    h.update(rel.encode("utf-8", "surrogateescape") + b"\0")
    h.update(b"<unreadable>" if data is None else data)
    h.update(b"\0")


def content_hash(path: Path) -> str:
    """sha256 over the relative names and contents of every regular file, following no link,
    iteratively (any depth), reading at most MAX_BYTES in all."""
    h = hashlib.sha256()
    path = Path(path)
    try:
        st = os.lstat(path)
    except OSError:
        return ""
    if not stat.S_ISDIR(st.st_mode):
        try:
            data = read_regular(path, MAX_BYTES, st)
        except Unreadable:
            data = None
        _hash_update(h, path.name, data)
        return h.hexdigest()
    listing = walk(path)
    return _listing_hash(listing)


def _listing_hash(listing: Listing) -> str:
    h = hashlib.sha256()
    budget = MAX_BYTES
    for f in listing.files:
        data = None
        if f.st.st_size <= budget:
            try:
                data = read_regular(f.path, budget, f.st)
                budget -= len(data)
            except Unreadable:
                data = None
        _hash_update(h, f.rel, data)
    if listing.refused:
        _hash_update(h, "<refused>", listing.refused.encode())
    return h.hexdigest()


@dataclass(frozen=True)
class Target:
    """What a rubric grades in a student's files: the names a candidate defines at its top level
    (any one of them), the file name that is the candidate when none does, and how to say it."""

    names: frozenset[str]
    file_name: str
    defines: str   # "defines class Controller"
    noun: str      # "Python controller"
    arity: int | None = None  # positional parameters of the function graded, where labs share a name

    def with_arity(self, arity: int, signature: str) -> "Target":
        from dataclasses import replace

        return replace(self, arity=arity, defines=f"defines {signature}")


TARGETS = {
    "controller": Target(frozenset({"Controller"}), "controller.py", "defines class Controller",
                         "Python controller"),
    "kinematics": Target(frozenset({"rotate", "key_points"}), "kinematics.py",
                         "defines rotate or key_points", "kinematics file"),
    "dynamics": Target(frozenset({"f"}), "dynamics.py", "defines f", "dynamics file"),
}
ANSWERS_FILE = "answers.toml"


# Labs 2 and 3 both submit dynamics.py with an f: the signature tells a student's two apart.
SIGNATURES = {"simplified": (4, "f(state, force, torque, params)"), "full": (3, "f(state, pwm, params)")}


def target_of(kind: str) -> Target:
    """The Python file a rubric's ``submission_kind`` grades (controllers for python, mathscript
    and any); ``dynamics:simplified`` and ``dynamics:full`` pick Lab 2's or Lab 3's f."""
    kind, _, model = kind.partition(":")
    target = TARGETS.get(kind, TARGETS["controller"])
    if kind == "dynamics" and model in SIGNATURES:
        target = target.with_arity(*SIGNATURES[model])
    return target


def parse_module(source: bytes) -> tuple[dict[str, int | None] | None, frozenset[str]]:
    """(the class and function names the module defines at its top level — also inside a
    top-level ``if``/``try`` —, each function's number of positional parameters (None for a
    class), the module names it imports anywhere); (None, ∅) if it does not parse."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError, MemoryError, RecursionError):
        return None, frozenset()
    defined: dict[str, int | None] = {}
    todo = list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, ast.ClassDef):
            defined[node.name] = None
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            a = node.args
            defined[node.name] = len(a.posonlyargs) + len(a.args)
        if isinstance(node, (ast.If, ast.Try)):
            todo.extend(node.body)
            todo.extend(node.orelse)
            if isinstance(node, ast.Try):
                todo.extend(node.finalbody)
                for handler in node.handlers:
                    todo.extend(handler.body)
    imports: set[str] = set()
    try:
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                imports.update(a.name.split(".")[-1] for a in node.names)
                imports.update(a.name.split(".")[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                if node.module:
                    imports.update((node.module.split(".")[-1], node.module.split(".")[0]))
                else:  # from . import x
                    imports.update(a.name for a in node.names)
    except RecursionError:
        pass
    return defined, frozenset(imports)


def defines_target(source: bytes, target: Target) -> bool | None:
    """True if the module defines one of the target's names at its top level (also inside a
    top-level ``if``/``try``), False if not, None if it does not parse."""
    defined = parse_module(source)[0]
    return None if defined is None else bool(set(defined) & target.names)


@dataclass
class _Scan:
    defining: list[Listed] = field(default_factory=list)   # .py defining class Controller
    matching: list[Listed] = field(default_factory=list)   # ... with the target's signature
    named: list[Listed] = field(default_factory=list)      # controller.py (any case)
    broken: list[Listed] = field(default_factory=list)     # .py that does not parse
    unparsed: list[str] = field(default_factory=list)      # .py not parsed, with why
    py: list[Listed] = field(default_factory=list)
    m: list[Listed] = field(default_factory=list)
    imports: dict[str, frozenset[str]] = field(default_factory=dict)  # rel → modules it imports
    links: list[str] = field(default_factory=list)         # .py/.m/gains.toml that are links etc.


def _scan(listing: Listing, target: Target) -> _Scan:
    s = _Scan()
    for f in listing.files:
        suffix = PurePosixPath(f.rel).suffix.lower()
        if suffix == ".m":
            s.m.append(f)
        elif suffix == ".py":
            s.py.append(f)
            if PurePosixPath(f.rel).name.lower() == target.file_name:
                s.named.append(f)
            try:
                defined, imports = parse_module(read_regular(f.path, MAX_PARSE, f.st))
            except Unreadable as exc:
                s.unparsed.append(f"{f.rel} {exc}")
                continue
            s.imports[f.rel] = imports
            if defined is None:
                s.broken.append(f)
            elif set(defined) & target.names:
                s.defining.append(f)
                if target.arity is not None and any(defined.get(n) == target.arity for n in target.names):
                    s.matching.append(f)
    for o in listing.others:
        if PurePosixPath(o.rel).suffix.lower() in (".py", ".m", ".toml"):
            s.links.append(o.rel)
    return s


def _names(items: list[Listed]) -> str:
    return ", ".join(i.rel for i in items)


def _python_choice(s: _Scan, target: Target) -> tuple[list[Listed], str]:
    """The Python candidates and how they were found."""
    if s.defining:
        # A file that defines a Controller another candidate imports is that one's helper (e.g.
        # ``class Controller(Base)`` over ``base.py``'s own ``Controller``), not a second controller.
        stems = {f.rel: PurePosixPath(f.rel).stem for f in s.defining}
        kept = [f for f in s.defining
                if not any(stems[f.rel] in s.imports.get(g.rel, ()) for g in s.defining if g is not f)]
        if target.arity is not None:  # Lab 2's f beside Lab 3's: only the rubric's signature counts
            return s.matching, target.defines
        return (kept if len(kept) == 1 else s.defining), target.defines
    if len(s.named) == 1:
        return s.named, f"named {target.file_name}"
    if not s.named and len(s.py) == 1 and s.broken and target is TARGETS["controller"]:
        return s.py, "the only .py file"
    return [], ""


NOTHING = "no controller.py, no other .py file defining class Controller and no .m file"


def _nothing_message(s: _Scan, where: str, target: Target) -> str:
    extra = []
    what = target.defines.removeprefix("defines ")
    if s.broken:
        extra.append(f"these .py files do not parse, so none could be checked for {what}: "
                     f"{_names(s.broken)}")
    if s.unparsed:
        extra.append("not read: " + "; ".join(s.unparsed))
    if s.links:
        extra.append("links are not followed: " + ", ".join(s.links))
    if len(s.named) > 1:
        extra.append(f"several files named {target.file_name} and none {target.defines}: "
                     f"{_names(s.named)}")
    other = [f for f in s.defining if f not in s.matching]
    if target.arity is not None and other:
        extra.append(f"{_names(other)} {'defines' if len(other) == 1 else 'define'} "
                     f"{other_lab(target)}")
        nothing = f"no .py file {target.defines}"
    else:
        nothing = (NOTHING if target is TARGETS["controller"] else
                   f"no {target.file_name} and no other .py file that {target.defines}")
    return f"{nothing} {where}" + (f" ({'; '.join(extra)})" if extra else "")


def other_lab(target: Target) -> str:
    """The other lab's f, as a message says it: "f(state, force, torque, params), Lab 2's"."""
    lab = {4: "Lab 2's", 3: "Lab 3's"}
    arity, sig = next(v for v in SIGNATURES.values() if v[0] != target.arity)
    return f"{sig}, {lab[arity]}"


def _wrong_signature(path: Path, st: os.stat_result, target: Target) -> str | None:
    """Why a single .py given for a dynamics rubric is the other lab's f, or None."""
    try:
        defined = parse_module(read_regular(path, MAX_PARSE, st))[0]
    except Unreadable:
        return None
    if not defined or not set(defined) & target.names:
        return None
    if any(defined.get(n) == target.arity for n in target.names):
        return None
    return f"{path.name} defines {other_lab(target)}; expected {target.defines.removeprefix('defines ')}"


def _folder_submission(sid: str, root: Path, listing: Listing, kind: str, digest: str,
                       source: str, where: str) -> Submission:
    def sub(**kw: Any) -> Submission:
        return Submission(sid, root, hash=digest, source=source, **kw)

    if listing.refused:
        return sub(kind="", problem=listing.refused, verdict="import_error")
    if kind == "answers":
        return _answers_submission(sid, root, listing, digest, source, where)
    target = target_of(kind)
    kind = kind.partition(":")[0]
    s = _scan(listing, target)
    py, how = _python_choice(s, target)
    ms = s.m if target is TARGETS["controller"] else []  # labs 1–4 are Python files
    note = None
    if kind == "python" and py and ms:
        note = f"graded {py[0].rel}: this rubric grades Python controllers (not read: {_names(ms)})"
        ms = []
    elif kind == "mathscript" and py and ms:
        note = f"graded {ms[0].rel}: this rubric grades .m controllers (not read: {_names(py)})"
        py = []
    if len(py) > 1:
        return sub(kind="python", problem=f"several {target.noun}s ({_names(py)} each {how}): "
                                          "submit exactly one")
    if len(ms) > 1:
        return sub(kind="mathscript", problem=f"several .m files ({_names(ms)}): submit one")
    if py and ms:
        return sub(kind="", problem=f"both a Python controller ({py[0].rel}) and a .m file "
                                    f"({ms[0].rel}): submit one of them")
    if not py and not ms:
        return sub(kind="", problem=_nothing_message(s, where, target),
                   other_lab=target.arity is not None and bool(s.defining))
    chosen = (py or ms)[0]
    rel = PurePosixPath(chosen.rel)
    folder = root.joinpath(*rel.parent.parts) if rel.parent.parts else root
    if py:
        return Submission(sid, folder, "python", digest, note=note, entry=rel.name, source=source)
    gains, gnote = mathscript_gains(folder, chosen)
    notes = "; ".join(n for n in (note, gnote) if n) or None
    return Submission(sid, folder, "mathscript", digest, gains=gains, note=notes, entry=rel.name,
                      source=source)


def _answers_submission(sid: str, root: Path, listing: Listing, digest: str, source: str,
                        where: str) -> Submission:
    """Lab 4: the file named answers.toml, wherever it sits, or else the only .toml file."""
    # gains.toml belongs to a .m controller (Lab 7): never a student's answers
    tomls = [f for f in listing.files if PurePosixPath(f.rel).suffix.lower() == ".toml"
             and PurePosixPath(f.rel).name.lower() != "gains.toml"]
    named = [f for f in tomls if PurePosixPath(f.rel).name.lower() == ANSWERS_FILE]
    chosen = named or (tomls if len(tomls) == 1 else [])
    if len(chosen) > 1:
        return Submission(sid, root, "answers", digest, source=source,
                          problem=f"several {ANSWERS_FILE} files ({_names(chosen)}): submit one")
    if not chosen:
        links = [o.rel for o in listing.others if PurePosixPath(o.rel).suffix.lower() == ".toml"]
        extra = f" (links are not followed: {', '.join(links)})" if links else ""
        many = f" (several .toml files and none is named {ANSWERS_FILE}: {_names(tomls)})" if tomls else ""
        return Submission(sid, root, "", digest, source=source,
                          problem=f"no {ANSWERS_FILE} {where}{many}{extra}")
    rel = PurePosixPath(chosen[0].rel)
    folder = root.joinpath(*rel.parent.parts) if rel.parent.parts else root
    return Submission(sid, folder, "answers", digest, entry=rel.name, source=source)


def find_submission(sid: str, path: Path, kind: str = "any", *, source: str | None = None,
                    where: str = "in the submission", meta: tuple = ()) -> Submission:
    """The student's submission at ``path`` (a folder, or one ``.py``/``.m`` file)."""
    path = Path(path)
    source = source if source is not None else path.name
    try:
        st = os.lstat(path)
    except OSError:
        return Submission(sid, path, "", "", f"{path.name}: no such file or folder", source=source,
                          meta=meta)
    if stat.S_ISLNK(st.st_mode):
        return Submission(sid, path, "", "", f"{path.name} is a symbolic link (links are not followed)",
                          source=source, meta=meta)
    if stat.S_ISDIR(st.st_mode):
        listing = walk(path)
        digest = _listing_hash(listing)
        out = _folder_submission(sid, path, listing, kind, digest, source, where)
    else:
        out = _file_submission(sid, path, st, source, kind)
    if meta:
        from dataclasses import replace

        out = replace(out, meta=tuple(meta))
    return out


def _file_submission(sid: str, path: Path, st: os.stat_result, source: str,
                     kind: str = "any") -> Submission:
    from wblab.grade.discovery.safe_io import describe_lstat

    why = describe_lstat(st)
    if why:
        return Submission(sid, path, "", "", f"{path.name} {why}", source=source)
    if st.st_size > MAX_BYTES:
        return Submission(sid, path, "", "",
                          f"{path.name}: the submission is larger than {MAX_BYTES >> 20} MiB",
                          verdict="import_error", source=source)
    digest = content_hash(path)
    suffix = path.suffix.lower()
    if suffix == ".toml":
        return Submission(sid, path, "answers", digest, source=source)
    if suffix == ".py":
        target = target_of(kind)
        wrong = _wrong_signature(path, st, target) if target.arity is not None else None
        if wrong:
            return Submission(sid, path, "", digest, wrong, source=source, other_lab=True)
        return Submission(sid, path, "python", digest, source=source)
    if suffix == ".m":
        listed = Listed(path.name, path, st)
        gains, note = mathscript_gains(path.parent, listed)
        return Submission(sid, path, "mathscript", digest, gains=gains,
                          note=note and note.replace("beside it", f"beside {path.name}"),
                          source=source)
    return Submission(sid, path, "", digest, f"{path.name}: not a .py file, a .m file or an "
                      f"{ANSWERS_FILE}", source=source)


def mathscript_gains(folder: Path, m_file: Listed) -> tuple[tuple[float, ...] | None, str | None]:
    """Gain1…Gain9 from ``gains.toml`` beside the .m, and a note when they will be 0. Neither
    file is read through a link."""
    try:
        reads_gains = bool(re.search(rb"\bGain[1-9]\b", read_regular(m_file.path, MAX_BYTES, m_file.st)))
    except Unreadable:
        reads_gains = False
    g = folder / "gains.toml"
    try:
        gst = os.lstat(g)
    except OSError:
        return None, ("the .m reads Gain1..Gain9 but there is no gains.toml beside it, so they are 0"
                      if reads_gains else None)
    try:
        raw = read_regular(g, MAX_GAINS, gst)
    except Unreadable as exc:
        return None, f"gains.toml {exc} and was not read: Gain1..Gain9 are 0"
    return _parse_gains(raw)


def _parse_gains(raw: bytes) -> tuple[tuple[float, ...] | None, str | None]:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]
    from wblab.design.gains import gains_from_mapping
    from wblab.errors import WblabError
    from wblab.mathscript.exporter import gain_slots

    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        return None, "gains.toml could not be used (not UTF-8 text): Gain1..Gain9 are 0"
    except tomllib.TOMLDecodeError as exc:
        return None, f"gains.toml could not be used (not valid TOML: {exc}): Gain1..Gain9 are 0"
    unknown = sorted(set(data) - {"gains", "design", "wblab"})
    if unknown:
        return None, (f"gains.toml could not be used (unknown key '{unknown[0]}' at the top level; "
                      "gains go in a [gains] table): Gain1..Gain9 are 0")
    if not isinstance(data.get("gains"), dict):
        return None, "gains.toml could not be used (no [gains] table): Gain1..Gain9 are 0"
    try:
        return tuple(gain_slots(gains_from_mapping(data["gains"], "gains.toml"))), None
    except WblabError as exc:
        where = str(exc).removeprefix("gains.toml").lstrip(": ")
        return None, f"gains.toml could not be used ({where}): Gain1..Gain9 are 0"
