"""Calling a student's own ``kinematics.py`` or ``dynamics.py`` in the sandbox, and checking what
comes back: for the grader (:mod:`wblab.grade.models.engine`) and for a student flying or drawing
their own model (``wblab simulate --dynamics``, ``wblab animate --kinematics``).

The file always runs in a sandbox, never in this process; only numbers cross, and whether they
are finite is decided here.
"""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import numpy as np

from wblab.errors import WblabError
from wblab.params import Params

OUTPUT_NAMES = {"rotate": "rotate()", "key_points": "key_points()", "f_simplified": "f()", "f_full": "f()"}


class CallFailed(Exception):
    """A call of the student's function failed: ``kind`` is the verdict kind, ``message`` why, in
    the student's terms."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind, self.message = kind, message


def values(session, convention: str, rows: np.ndarray, what: str) -> np.ndarray:
    """The student's answers for every row, in one round trip, or :class:`CallFailed`."""
    result = session.call(convention, np.asarray(rows, dtype=float).tolist(), what=what)
    if result.failure is not None:
        raise CallFailed(result.failure.kind, result.failure.message)
    out = np.array(result.values, dtype=float)
    bad = ~np.isfinite(out)
    if bad.any():
        row, col = (int(v) for v in np.argwhere(bad)[0])
        raise CallFailed("bad_output", f"{OUTPUT_NAMES[convention]} returned a non-finite value "
                                       f"({out[row, col]}) in output {col + 1} of call {row + 1} of {what}")
    return out


class StudentCodeError(WblabError):
    """A student's own file failed while wblab ran it for them (one line, exit status 2)."""


@contextmanager
def open_student_file(path: Path, kind: str, conventions: tuple[str, ...], params: Params,
                      flag: str, isolation: str = "auto") -> Iterator[object]:
    """A started sandbox session on the student's file at ``path`` (a file, or a folder found by
    the grader's own rule for ``kind``: ``kinematics``, ``dynamics:full``, ``dynamics:simplified``)."""
    from wblab.grade.discovery import find_submission
    from wblab.grade.sandbox import FunctionSession
    from wblab.grade.sandbox.verdict import SubmissionFailed

    path = Path(path)
    sub = find_submission(path.stem, path, kind, where=f"in {path}")
    if sub.problem:
        hint = ""
        if sub.other_lab:  # say which --model flies the f that is there
            hint = ("; give --model simplified to fly Lab 2's model" if kind == "dynamics:full"
                    else "; leave out --model simplified to fly Lab 3's model")
        raise WblabError(f"{flag} {path}: {sub.problem}{hint}")
    if sub.kind != "python":
        raise WblabError(f"{flag} {path}: expected a Python file ({'kinematics.py' if kind == 'kinematics' else 'dynamics.py'})")
    with FunctionSession(sub.path, conventions=conventions, params=params.values(),
                         isolation=isolation, entry=sub.entry) as session:
        try:
            session.start()
        except SubmissionFailed as exc:
            raise StudentCodeError(f"{flag} {path}: {exc.verdict.kind}: {exc.verdict.message}") from None
        yield session


def student_plant(session, model: str, p: Params, substeps: int, flag: str):
    """A :class:`wblab.plant.Plant` that integrates the student's own f with the plant's RK4 and
    stops. Lab 3's f is given the PWM as commanded, not clipped: limiting it to [0, 100] is part of
    the model the student wrote (Lab 3 item 4), so a model that forgets it flies differently."""
    from wblab.plant import Plant

    class StudentPlant(Plant):
        def forces(self, u_l: float, u_r: float) -> tuple[float, float]:
            if model == "full":
                return self.params.km * u_l, self.params.km * u_r
            return super().forces(u_l, u_r)  # Lab 2's f takes F and τ: the motors clip first

    return StudentPlant(p, model, substeps, accelerations=model_accelerations(session, model, p, flag))


def model_accelerations(session, model: str, p: Params, flag: str):
    """The accelerations of a student's f as a :class:`wblab.plant.Plant` integrates them:
    ``accel(p, x, f_l, f_r) -> (φ̈, θ̈, ψ̈)``, one sandbox round trip per RK4 stage. Lab 3's f is
    given the PWM back (f / k_m, as commanded: :func:`student_plant`), Lab 2's the force and
    torque (F = f_l + f_r, τ = d(f_l − f_r))."""
    from wblab.grade.sandbox.verdict import SubmissionFailed

    conv = f"f_{model}"

    def accel(_p, x, f_l, f_r):
        extra = (f_l / p.km, f_r / p.km) if model == "full" else (f_l + f_r, p.d * (f_l - f_r))
        try:
            out = values(session, conv, np.array([[*x, *extra]]), "the flight")
        except CallFailed as exc:
            raise StudentCodeError(f"{flag}: {exc.kind}: {exc.message}") from None
        except SubmissionFailed as exc:
            raise StudentCodeError(f"{flag}: {exc.verdict.kind}: {exc.verdict.message}") from None
        return float(out[0, 3]), float(out[0, 4]), float(out[0, 5])

    return accel
