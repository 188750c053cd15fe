"""A rubric graded in *this* process, for trusted code only: the course's own reference
solutions (``wblab check``), the benchmark's baseline and the tests' fast path.

Never for students' code: the grader runs that in its sandboxed child (``engine.py``). What this
module replaces is the process boundary and nothing else. The sessions below answer the engines
(:func:`wblab.grade.engine.grade_submission`'s flights, the labs 1–4 engine's function calls) with
the child's own adapters (:mod:`~wblab.grade.sandbox.child_adapters`,
:mod:`~wblab.grade.sandbox.child_functions`) and the runner's own wrapping of a call
(:func:`wblab.grade.sandbox.runner.attempt`), so a reference scores here what it scores in the
sandbox; ``tests/test_course.py`` compares the two routes on every bundled pair. There are no
budgets: trusted code that loops forever hangs the caller, as any library call would.
"""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path
from typing import Callable, Sequence

from wblab.grade.checks import score_rubric
from wblab.grade.results import CheckResult, StudentResult
from wblab.grade.rubric import Rubric

#: What reports say about the isolation of a reference graded here (``wblab check``'s option
#: value for choosing this route is :data:`wblab.course.IN_PROCESS`).
TRUSTED_ISOLATION = "in-process (trusted)"


def fly_in_process(make_controller: Callable, rubric: Rubric) -> dict[str, list[tuple]]:
    """``{scenario: [(trajectory, ended, nonfinite) per noise realization]}`` for
    :func:`score_rubric`. ``make_controller(params, ts)`` is called once per flight with what the
    grader's child gives a ``Controller`` (the rubric's nominal parameters by name).

    A controller that raises or returns a non-finite command ends that flight (every check of
    it scores 0, as in the grader); the message is this module's, not the sandbox's."""
    from wblab.controllers.loader import contract_params
    from wblab.grade.engine import realization_seeds
    from wblab.sensors import SensorSpec
    from wblab.sim import ControllerError, PlantDiverged, simulate

    params = contract_params(rubric.controller_params)
    flown: dict[str, list[tuple]] = {}
    for scen in rubric.scenarios:
        runs = []
        for seed in realization_seeds(rubric, scen):
            try:
                traj = simulate(make_controller(params, scen.ts), scen.plant,
                                duration=scen.duration, ts=scen.ts, x0=scen.x0,
                                theta_ref=scen.theta_ref, psi_ref=scen.psi_ref, model=scen.model,
                                substeps=scen.substeps, seed=seed,
                                noise=SensorSpec(scen.noise_angle, scen.noise_rate))
                runs.append((traj, None, False))
            except (ControllerError, PlantDiverged) as exc:
                runs.append((None, str(exc), getattr(exc, "kind", "") == "bad_output"))
        flown[scen.name] = runs
    return flown


def score_in_process(make_controller: Callable, rubric: Rubric) -> list[CheckResult]:
    """Every check of ``rubric`` for ``make_controller``, flown here and scored as the grader scores."""
    return score_rubric(rubric, fly_in_process(make_controller, rubric))


# Sessions: the sandboxed sessions' interface, answered in this process ---------------------------

class _Trusted:
    """What the engines read of a session besides its calls (``record_usage``, the isolation)."""

    isolation = TRUSTED_ISOLATION
    stdout = ""
    stderr = ""
    cpu_used = 0.0
    machine_busy = False
    #: What the sandbox's runner seeds ``random`` with before it loads the file (the sessions'
    #: ``options["seed"]``, 0 unless given): a reference that draws from ``random`` gets the
    #: same numbers here, whatever this process drew before it.
    seed = 0

    def __init__(self, submission: Path, copy_kind: str, entry: str | None) -> None:
        from wblab.grade.sandbox.private_copy import entry_name

        # The file the child would load, named as the private copy names it (one file keeps its name).
        submission = Path(submission)
        self.entry = entry_name(submission, copy_kind, entry)
        self.root = str(submission if submission.is_dir() else submission.parent)
        self._stack = contextlib.ExitStack()

    def __enter__(self):
        self._stack.enter_context(_restored_import_state(self.root))
        self._stack.enter_context(_seeded_random(self.seed))
        return self

    def __exit__(self, *exc) -> None:
        self._stack.close()

    def _start(self, load: Callable) -> list:
        from wblab.grade.sandbox.child_adapters import StartFailure
        from wblab.grade.sandbox.verdict import SubmissionFailed, Verdict

        try:
            return load()
        except StartFailure as exc:
            raise SubmissionFailed(Verdict(exc.kind, exc.message)) from None


@contextlib.contextmanager
def _restored_import_state(root: str):
    """Undo what running a file as a module does to the interpreter (``exec_module`` puts its
    folder first on ``sys.path`` and registers the module): the next reference must not import
    this one's helpers, nor find ``controller`` already loaded. A module the caller had under a
    name the reference took (``exec_module`` registers ``controller`` whether or not one is
    loaded) is put back, not left replaced by the reference's."""
    path, before = list(sys.path), dict(sys.modules)
    try:
        yield
    finally:
        sys.path[:] = path
        inside = os.path.realpath(root) + os.sep
        for name, mod in list(sys.modules.items()):
            if name in before and before[name] is mod:
                continue
            file = getattr(mod, "__file__", None) or ""
            if name in before:
                sys.modules[name] = before[name]
            elif not file or os.path.realpath(file).startswith(inside):
                sys.modules.pop(name, None)


@contextlib.contextmanager
def _seeded_random(seed: int):
    """``random`` seeded as the sandbox's runner seeds it, and this process's own state put back
    afterwards (the caller's draws neither change a reference's nor are changed by it)."""
    import random

    state = random.getstate()
    random.seed(seed)
    try:
        yield
    finally:
        random.setstate(state)


class TrustedSteps(_Trusted):
    """:class:`~wblab.grade.sandbox.session.SandboxSession`'s ``start``/``step``/``failures``,
    with the controller built and called here by the child's adapters."""

    def __init__(self, submission: Path, *, kind: str, controller_params: dict[str, float], ts: float,
                 n_scenarios: int, options: dict | None = None, entry: str | None = None, **_) -> None:
        super().__init__(submission, kind, entry)
        self.kind, self.ts, self.n = kind, float(ts), int(n_scenarios)
        self.params = {str(k): float(v) for k, v in controller_params.items()}
        self.options = dict(options or {})
        self.seed = int(self.options.get("seed", 0))  # as SandboxSession passes it to the runner
        self.failures: dict = {}
        self._steppers: list = []

    def start(self) -> None:
        """Load the controller file (one stepper per scenario), as the child does; a file that
        does not load is :class:`~wblab.grade.sandbox.verdict.SubmissionFailed`, as in the
        sandbox."""
        from wblab.grade.sandbox import child_adapters as A

        if self.kind == "mathscript":
            load = lambda: A.load_mathscript(self.root, self.entry, self.ts, self.n, self.options)  # noqa: E731
        else:
            load = lambda: A.load_python(self.root, self.entry, self.params, self.ts, self.n)  # noqa: E731
        self._steppers = self._start(load)

    def step(self, obs: Sequence[Sequence[float]], active: Sequence[bool]) -> list:
        """One loop period of every active scenario: its PWM command, or None for a scenario
        that is not active or has failed (why is in :attr:`failures`, worded as the child's)."""
        from wblab.grade.sandbox import child_adapters as A
        from wblab.grade.sandbox import protocol as P
        from wblab.grade.sandbox.runner import attempt
        from wblab.grade.sandbox.verdict import Verdict, clean

        out = []
        for i, (row, a) in enumerate(zip(obs, active)):
            if not a or i in self.failures:
                out.append(None)
                continue
            row = tuple(float(v) for v in row)
            status, command, message = attempt(lambda: A.to_pwm(self._steppers[i](row)), A, P,
                                               self.root, "update()", "a controller")
            if status == P.S_OK:
                out.append(command)
            else:
                self.failures[i] = Verdict(P.STATUS_NAMES[status],
                                           clean(f"scenario {i}, t = {row[0]:.3f} s: {message}"), i)
                out.append(None)
        return out


class TrustedFunctions(_Trusted):
    """:class:`~wblab.grade.sandbox.functions.FunctionSession`'s ``start``/``call``, with the
    functions loaded and called here by the child's own code."""

    def __init__(self, submission: Path, *, conventions: Sequence[str], params: dict[str, float],
                 entry: str | None = None, **_) -> None:
        from wblab.grade.sandbox.functions import ENTRY_OF

        if entry is None and Path(submission).is_dir():
            entry = ENTRY_OF[conventions[0]]  # the engine names it when the conventions' files differ
        super().__init__(submission, "python", entry)
        self.conventions = tuple(conventions)
        self.params = {str(k): float(v) for k, v in params.items()}
        self._calls: list = []

    def start(self) -> None:
        """Load the file's functions for the conventions, as the child does."""
        from wblab.grade.sandbox import child_functions as F

        self._calls = self._start(lambda: F.load_functions(self.root, self.entry, self.params,
                                                           self.conventions))

    def call(self, convention: str, rows: Sequence[Sequence[float]], what: str = ""):
        """The function of ``convention`` at each row, stopping at the first failure, returned as
        :class:`~wblab.grade.sandbox.functions.FunctionSession` returns it."""
        from wblab.grade.sandbox import child_adapters as A
        from wblab.grade.sandbox import protocol as P
        from wblab.grade.sandbox.functions import batch_result
        from wblab.grade.sandbox.runner import attempt

        call, doing = self._calls[self.conventions.index(convention)], P.function_label(convention)
        values, status, message = [], P.S_OK, None
        for row in rows:
            row = tuple(float(v) for v in row)
            status, out, message = attempt(lambda: call(row), A, P, self.root, doing, doing)
            if status != P.S_OK:
                break
            values.append(tuple(out))
        return batch_result(status, values, message, len(rows), what)


def grade_trusted(sub, rubric: Rubric) -> StudentResult:
    """Grade a *trusted* submission (a course's reference solution) in this process, by the
    grader's own engines and rules: what :func:`wblab.grade.engine.grade_submission` gives in
    the sandbox, but without spawning one (``wblab check`` in well under a second per lab)."""
    from wblab.grade import engine
    from wblab.grade.models import engine as models

    if rubric.grades_models:
        result, _ = models.grade_model_submission(sub, rubric, open_session=TrustedFunctions)
    else:
        result, _ = engine.grade_submission(sub, rubric, open_session=TrustedSteps)
    return result
