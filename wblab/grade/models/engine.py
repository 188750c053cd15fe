"""Grading one labs 1–4 submission: the student's ``kinematics.py`` or ``dynamics.py`` is called
in its sandbox at every sampled input of each scenario (one round trip per scenario and function,
whatever the number of samples), or their ``answers.toml`` is read as data; then every check is
scored here, in the trusted process, against the reference.

Only numbers come back from the sandbox; what they mean (finite or not, right or wrong, which
mistake they look like) is decided here.
"""

from __future__ import annotations

import time

import numpy as np

from wblab.grade.checks import apply_requirements, result_fields, unscored
from wblab.grade.models import calls, measure
from wblab.grade.models import reference as ref
from wblab.grade.models.schema import MODEL_METRICS, AnswerSet, SampleSet
from wblab.grade.results import CheckResult, StudentResult
from wblab.grade.verdicts import failure_verdict, record_usage, refusal, student_result

def convention_of(rubric, metric: str) -> str:
    """The sandbox convention a metric of ``rubric`` calls (``f_full`` or ``f_simplified`` for f)."""
    conv = MODEL_METRICS[metric][2]
    return f"f_{rubric.model}" if conv == "f" else conv


def _energy_drift(session, rubric, scen: SampleSet, what: str) -> measure.Measured:
    """Fly every sampled state of ``scen`` with zero input by classical RK4 on the student's own
    f (all flights in one round trip per RK4 stage) and return the largest relative change of
    the energy the model must conserve (:func:`reference.energy`)."""
    p, model = rubric.controller_params, rubric.model
    x = scen.rows[:, :6].copy()
    zeros = np.zeros((len(x), 2))
    e0 = np.array([ref.energy(model, p, s) for s in x])
    scale = np.array([ref.energy_scale(model, p, s) for s in x])
    conv, h = f"f_{model}", scen.ts
    steps = int(round(scen.duration / h))
    worst = np.zeros(len(x))

    def f(state):
        return calls.values(session, conv, np.hstack([state, zeros]), what)

    for _ in range(steps):
        k1 = f(x)
        k2 = f(x + 0.5 * h * k1)
        k3 = f(x + 0.5 * h * k2)
        k4 = f(x + h * k3)
        x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        if not np.all(np.isfinite(x)):
            return measure.Measured(None, why="your model's flight diverged (its state became non-finite)")
        e = np.array([ref.energy(model, p, s) for s in x])
        worst = np.maximum(worst, np.abs(e - e0) / scale)
    i = int(np.argmax(worst))
    return measure.Measured(float(worst[i]), i)


def _diagnoses(rubric, scen: SampleSet, convention: str, student: np.ndarray) -> dict[str, list[str]]:
    """The mistakes the student's answers look like, by the equation they are in."""
    from wblab.grade.models import diagnose

    n = len(scen.rows)
    p = rubric.controller_params
    if convention == "rotate":
        found = diagnose.diagnose_rotation(scen.rows[:, :3], scen.points, student.reshape(n, 3, -1))
    elif convention == "key_points":
        s = student.reshape(n, len(ref.KEY_POINTS), 3)
        found = diagnose.diagnose_key_points(scen.rows[:, :3],
                                             {k: s[:, i, :] for i, k in enumerate(ref.KEY_POINTS)}, p)
    else:
        found = diagnose.diagnose_dynamics(rubric.model, p, scen.rows[:, :6], scen.rows[:, 6:8], student)
    out: dict[str, list[str]] = {}
    for d in found:
        out.setdefault(d.equation, []).append(d.message)
    return out


def _for_check(metric: str, by_equation: dict[str, list[str]]) -> list[str]:
    """The diagnoses that bear on one check: its own equation's, all three accelerations' for
    ``accelerations``, every one for ``energy`` (any wrong term can break conservation)."""
    if metric == "energy":
        return list(dict.fromkeys(m for ms in by_equation.values() for m in ms))
    names = {"accelerations": ("roll", "pitch", "yaw"), "rotation": ("rotation",),
             "key_points": ("key_points", "rotation")}.get(metric, (metric,))
    return list(dict.fromkeys(m for n in names for m in by_equation.get(n, [])))


def _score_scenario(session, rubric, scen: SampleSet, checks) -> list[CheckResult]:
    """Every check of one sampled scenario, in rubric order (raises calls.CallFailed)."""
    kind = rubric.kind
    results: dict[str, CheckResult] = {}
    by_convention: dict[str, list] = {}
    for c in checks:
        by_convention.setdefault(convention_of(rubric, c.metric), []).append(c)
    n = len(scen.rows)
    for conv, mine in by_convention.items():
        # Every check of this function, the energy's too, is scored on one batch at the scenario's
        # own samples: the mistakes a message names come from it.
        label = "poses" if conv in ("rotate", "key_points") else "states"
        what = f"{n} {label} of '{scen.name}'"
        student = calls.values(session, conv, measure.call_rows(scen, conv), what)
        reference = measure.reference_values(kind, rubric.model, rubric.controller_params, scen, conv)
        metrics = {c.metric for c in mine}
        # the second batch and the flights, once however many checks read them
        clipped = (calls.values(session, conv, measure.clipped_rows(scen),
                                f"{n} states of '{scen.name}' with the PWM limited to [0, 100]")
                   if "clipping" in metrics else None)
        drift = (_energy_drift(session, rubric, scen, f"{n} flights of '{scen.name}' with zero input")
                 if "energy" in metrics else None)
        rows = (measure.row_errors(rubric.model, rubric.controller_params, scen, student, reference)
                if metrics & measure.ROW_METRICS else None)
        measured = {}
        for c in mine:
            if c.metric == "energy":
                measured[c.name] = drift
            elif c.metric == "clipping":
                measured[c.name] = measure.clipping_error(student, clipped, reference)
            else:
                measured[c.name] = measure.sampled_error(c, scen, student, reference, rows)
        failing = [c for c in mine if measured[c.name].value is None or measured[c.name].value > c.bound]
        by_equation = _diagnoses(rubric, scen, conv, student) if failing else {}
        for c in mine:
            m = measured[c.name]
            at = ""
            if m.row is not None:
                at = measure.where(scen, m.row, kind, rubric.model, states_only=c.metric == "energy")
                at = f"the flight from {at}" if c.metric == "energy" else at
            results[c.name] = measure.score(c, m, at=at, calls=0 if c.metric == "energy" else n,
                                            diagnoses=_for_check(c.metric, by_equation))
    return [results[c.name] for c in checks]


def _answers_results(sub, rubric) -> tuple[list[CheckResult], list[tuple[str, str, str]], str | None]:
    """Lab 4: the answers file read as data (bounded, no link followed) and every key scored
    against :func:`answers.reference_answers` at the rubric's θ_e. Returns the checks, the
    failures (a file that cannot be read or is not TOML) and a note (keys that were ignored)."""
    import os

    from wblab.grade.discovery.safe_io import Unreadable, read_regular
    from wblab.grade.models import answers

    scen: AnswerSet = rubric.scenarios[0]
    path = sub.path / sub.entry if sub.entry else sub.path
    try:
        raw = read_regular(path, answers.MAX_BYTES, os.lstat(path))
    except (OSError, Unreadable) as exc:
        why = f"{path.name} {exc}" if isinstance(exc, Unreadable) else f"{path.name}: cannot be read"
        return [unscored(c, why) for c in rubric.checks], [(scen.name, why, "import_error")], None
    given = answers.read_answers(raw, path.name)
    if given.file_problem:
        return ([unscored(c, given.file_problem) for c in rubric.checks],
                [(scen.name, given.file_problem, "syntax_error")], None)
    expected = answers.reference_answers(rubric.controller_params, scen.theta_e)
    keys = [c.key for c in rubric.checks]
    missing = [k for k in dict.fromkeys(keys) if k not in given.values]
    results = []
    for c in rubric.checks:
        base = result_fields(c)
        if c.key in given.problems:
            results.append(CheckResult(score=0.0, passed=False, measured=None,
                                       message=given.problems[c.key], **base))
            continue
        passed, frac, measured, message = answers.score_answer(
            given.values.get(c.key), expected[c.key], c.bound, c.partial, key=c.key)
        results.append(CheckResult(score=round(c.points * frac, 6), passed=passed, measured=measured,
                                   message=message, **base))
    note = given.note
    if missing:  # said in the message, beside "the answers file was read"
        said = f"not answered or not usable: {', '.join(missing)}"
        note = f"{said}; {note}" if note else said
    return apply_requirements(rubric.checks, results), [], note


def grade_model_submission(sub, rubric, *, isolation: str = "auto", limits=None, open_session=None
                           ) -> tuple[StudentResult, dict]:
    """Call the student's functions at every scenario's samples and score every check (or read
    and score their answers). Returns the result and no trajectories (nothing is flown).
    ``open_session`` replaces the sandbox for *trusted* code only
    (:class:`wblab.grade.inprocess.TrustedFunctions`)."""
    from wblab.grade.sandbox.limits import from_rubric

    t0 = time.monotonic()
    refused = refusal(sub, rubric)
    if refused is not None:
        return refused, {}
    info: dict = {}
    notes = [sub.note] if sub.note else []
    if rubric.kind == "answers":
        checks, failed, note = _answers_results(sub, rubric)
        notes += [note] if note else []
        info["isolation"] = ""  # nothing ran: a data file, read by the grader
    else:
        checks, failed = _function_results(sub, rubric, isolation,
                                           limits if limits is not None else from_rubric(rubric.limits), info,
                                           open_session)
    verdict, message = failure_verdict(failed, "every function answered every call"
                                       if rubric.kind != "answers" else "the answers file was read")
    if notes:
        message += f" (note: {'; '.join(notes)})"
    result = student_result(sub, rubric, checks, verdict, message, info, t0)
    return result, {}


def _function_results(sub, rubric, isolation: str, limits, info: dict, open_session=None
                      ) -> tuple[list[CheckResult], list[tuple[str, str, str]]]:
    """The checks of a kinematics or dynamics rubric, from one sandboxed session."""
    from wblab.grade.sandbox import FunctionSession
    from wblab.grade.sandbox.preflight import isolation_label
    from wblab.grade.sandbox.verdict import SubmissionFailed

    conventions = tuple(dict.fromkeys(convention_of(rubric, c.metric) for c in rubric.checks))
    by_scenario: dict[str, list[CheckResult]] = {}
    failed: list[tuple[str, str, str]] = []
    try:
        with (open_session or FunctionSession)(
                sub.path, conventions=conventions, params=rubric.controller_params.values(),
                limits=limits, isolation=isolation, entry=sub.entry) as session:
            info["isolation"] = isolation_label(session.isolation)
            try:
                session.start()
                for scen in rubric.scenarios:
                    mine = [c for c in rubric.checks if c.scenario == scen.name]
                    if not mine:
                        continue
                    try:
                        by_scenario[scen.name] = apply_requirements(
                            mine, _score_scenario(session, rubric, scen, mine))
                    except calls.CallFailed as exc:
                        by_scenario[scen.name] = [unscored(c, exc.message) for c in mine]
                        failed.append((scen.name, exc.message, exc.kind))
            except SubmissionFailed as exc:
                for scen in rubric.scenarios:
                    if scen.name not in by_scenario:
                        by_scenario[scen.name] = [unscored(c, exc.verdict.message)
                                                  for c in rubric.checks if c.scenario == scen.name]
                        failed.append((scen.name, exc.verdict.message, exc.verdict.kind))
            finally:
                record_usage(info, session)
    except SubmissionFailed as exc:  # refused before it ran (unreadable or oversized submission)
        failed = [(s.name, exc.verdict.message, exc.verdict.kind) for s in rubric.scenarios]
        by_scenario = {s.name: [unscored(c, exc.verdict.message) for c in rubric.checks
                                if c.scenario == s.name] for s in rubric.scenarios}
    order = {(c.scenario, c.name): i for i, c in enumerate(rubric.checks)}
    checks = sorted((r for rs in by_scenario.values() for r in rs), key=lambda r: order[(r.scenario, r.name)])
    return checks, failed
