"""PrairieLearn: ``wblab autograder prairielearn`` writes an externally graded question, and
``wblab grade --prairielearn`` grades inside PrairieLearn's grading container.

From PrairieLearn's "External Grading" documentation (PrairieLearn/PrairieLearn
``docs/externalGrading.md``) and its question schema (``schemas/schemas/infoQuestion.json``):

* a question folder holds ``info.json`` (``uuid``, ``type: v3``, ``title``, ``topic``;
  ``gradingMethod: External``; ``externalGradingOptions`` with ``enabled``, ``image``,
  ``entrypoint``, ``timeout``, ``enableNetworking``) and ``question.html``; its ``tests/``
  folder is copied to ``/grade/tests`` in the grading container;
* the student's files are in ``/grade/student``, the question's data in
  ``/grade/data/data.json``; the entrypoint must write ``/grade/results/results.json``:
  ``score`` in [0, 1], optional ``gradable`` (false: "invalid, not gradable", no attempt used),
  ``message``, ``output``, and ``tests`` (``name``, ``description``, ``points``, ``max_points``,
  ``message``, ``output``) for ``<pl-external-grader-results>``; any other keys are kept.

The question written here::

    DIR/info.json
    DIR/question.html              a file upload (.py, .m, gains.toml) and the results panel
    DIR/tests/run.sh               the entrypoint: wblab grade --prairielearn
    DIR/tests/wblab-<v>-py3-none-any.whl
    DIR/tests/rubric/<rubric>.toml (and the parameter files it names)

``run.sh`` installs the wheel when wblab is not in the image, which needs the network
(``enableNetworking: true``, the pip install only; the student's code still runs with no network
under bubblewrap, and in the process fallback only where ``unshare -n`` works). With an image that
already has wblab, set ``enableNetworking`` to false. It honours ``WBLAB_PRAIRIELEARN_ROOT``
(instead of ``/grade``), ``WBLAB_PYTHON`` and ``WBLAB_SKIP_INSTALL`` for testing.
"""

from __future__ import annotations

import json
import shlex
import shutil
import uuid
from pathlib import Path
from typing import Any

from wblab.grade.reports.sanitize import clean_text, finite_or_none
from wblab.grade.results import StudentResult

PL_SCHEMA = "wblab-prairielearn/1"
IMAGE = "prairielearn/grader-python"
MAX_MESSAGE = 10_000
MAX_TEST_TEXT = 4_000

RUN_SH = """#!/usr/bin/env bash
# Built by `wblab autograder prairielearn`: the external grader's entrypoint.
set -u
root="${{WBLAB_PRAIRIELEARN_ROOT:-/grade}}"
python="${{WBLAB_PYTHON:-python3}}"
if [ -z "${{WBLAB_SKIP_INSTALL:-}}" ] && ! "$python" -c "import wblab" 2>/dev/null; then
    "$python" -m pip install --quiet --no-cache-dir "$root"/tests/wblab-*.whl \\
        || "$python" -m pip install --quiet --no-cache-dir --break-system-packages "$root"/tests/wblab-*.whl
fi
exec "$python" -m wblab grade --prairielearn --prairielearn-root "$root" \\
    --rubric "$root/tests/rubric/"{rubric} --results-dir "$root/wblab-results"
"""

# What the student uploads, by the rubric's kind: (the sentence, required names, optional patterns).
UPLOADS = {
    "controller": ("Upload your controller: a Python file that defines <code>class Controller</code> "
                   "(helper modules beside it are fine), or one MathScript <code>.m</code> file with "
                   "its <code>gains.toml</code>. It is flown on the reference whirlybird.",
                   "", "*.py, *.m, gains.toml"),
    "kinematics": ("Upload your <code>kinematics.py</code>: it defines <code>rotate(points, phi, "
                   "theta, psi)</code> and <code>key_points(phi, theta, psi, params)</code> (helper "
                   "modules beside it are fine). They are called at sampled poses.", "", "*.py"),
    "dynamics": ("Upload your <code>dynamics.py</code>: it defines <code>{signature}</code> (helper "
                 "modules beside it are fine). It is called at sampled states and flown with no "
                 "input to check its energy.", "", "*.py"),
    "answers": ("Upload your <code>answers.toml</code> (<code>wblab answers template --lab 4</code> "
                "writes one with every key and no values).", "answers.toml", ""),
}


def upload_text(rub) -> tuple[str, str, str]:
    """What a student of this rubric uploads: the sentence, required names, optional patterns."""
    from wblab.grade.discovery.finder import target_of

    text, names, patterns = UPLOADS.get(rub.kind, UPLOADS["controller"])
    if rub.kind == "dynamics":
        text = text.format(signature=target_of(rub.submission_kind).defines.removeprefix("defines "))
    return text, names, patterns


QUESTION_HTML = """<pl-question-panel>
  <p>{title}</p>
  <p>{upload} It is scored on {n} checks ({points:g} points).</p>
  <pl-file-upload file-names="{names}" optional-file-patterns="{patterns}"></pl-file-upload>
</pl-question-panel>

<pl-submission-panel>
  <pl-external-grader-results></pl-external-grader-results>
  <pl-file-preview></pl-file-preview>
</pl-submission-panel>
"""


def _timeout(rubric) -> int:
    """PrairieLearn's job timeout: three times the rubric's whole CPU budget (a wall clock runs
    slower than CPU seconds on a shared machine) plus start-up, in seconds."""
    from wblab.grade.sandbox.limits import from_rubric

    lim = from_rubric(rubric.limits)  # the validated budgets, as the grader will use them
    return int(min(600, max(60, 3 * (lim.wall_backstop or lim.cpu_total) + 60)))


def build_question(rubric_path: Path, out: Path) -> list[str]:
    """Write the question folder ``out`` (new or empty); return the files written."""
    from wblab.errors import WblabError
    from wblab.grade.autograder import rubric_files
    from wblab.grade.autograder.wheel import build_wheel
    from wblab.grade.rubric import load_rubric

    rub = load_rubric(rubric_path)
    files = rubric_files(rubric_path)
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise WblabError(f"--out {out}: exists and is not an empty folder (a question folder is "
                         "written whole)")
    try:
        (out / "tests" / "rubric").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise WblabError(f"--out {out}: cannot create it ({exc.strerror})") from None
    info = {
        # From the rubric's name only: rebuilt after the rubric is edited, it is the same question
        # to PrairieLearn (whose records follow the uuid), not a new one.
        "uuid": str(uuid.uuid5(uuid.NAMESPACE_URL, f"wblab:prairielearn:{rub.name}")),
        "title": rub.name,
        "topic": "Whirlybird",
        "tags": ["wblab", f"lab{rub.lab}"],
        "type": "v3",
        "singleVariant": True,
        "gradingMethod": "External",
        "externalGradingOptions": {
            "enabled": True,
            "image": IMAGE,
            "entrypoint": "/grade/tests/run.sh",
            "timeout": _timeout(rub),
            "enableNetworking": True,
        },
    }
    (out / "info.json").write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
    from html import escape

    upload, names, patterns = upload_text(rub)
    (out / "question.html").write_text(QUESTION_HTML.format(
        title=escape(rub.name), upload=upload, n=len(rub.checks), points=rub.max_score, names=names,
        patterns=patterns), encoding="utf-8")
    run = out / "tests" / "run.sh"
    run.write_text(RUN_SH.format(rubric=shlex.quote(files[0][0])), encoding="utf-8")
    run.chmod(0o755)
    build_wheel(out / "tests")
    for name, path in files:
        target = out / "tests" / "rubric" / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, target)
    return sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file())


def prairielearn_paths(root: Path | str = "/grade") -> tuple[Path, Path]:
    """``(student_dir, results_path)`` under PrairieLearn's ``/grade``."""
    base = Path(root)
    return base / "student", base / "results" / "results.json"


def prairielearn_results(student: StudentResult) -> dict[str, Any]:
    """The ``results.json`` for ``<pl-external-grader-results>``; hidden checks keep their points
    but not what was measured (PrairieLearn shows every test)."""
    from wblab.grade.reports.gradescope import summary_output

    max_score = finite_or_none(student.max_score) or 0.0
    score = finite_or_none(student.score) or 0.0
    tests = []
    for c in student.checks:
        hidden = c.visibility != "visible"
        tests.append({
            "name": clean_text(f"{c.scenario}: {c.name}", 200),
            "description": "" if hidden else clean_text(c.metric, 80),
            "points": finite_or_none(c.score) or 0.0,
            "max_points": finite_or_none(c.max_score) or 0.0,
            "message": "not shown until the assignment is reviewed" if hidden
                       else clean_text(c.message, MAX_TEST_TEXT),
            "output": "",
        })
    gradable = student.verdict not in ("no_submission", "infrastructure")
    # PrairieLearn shows the score itself, hidden tests or not.
    message = summary_output(student, hide_score_while_hidden=False)
    results: dict[str, Any] = {
        "schema": PL_SCHEMA,
        "gradable": gradable,
        "score": min(1.0, max(0.0, score / max_score)) if max_score > 0 else 0.0,
        "message": clean_text(message, MAX_MESSAGE, multiline=True),
        "output": "",
        "tests": tests,
    }
    return results


def write_prairielearn(student: StudentResult, path: Path | str) -> None:
    from wblab.grade.reports.atomic import atomic_write_text
    from wblab.grade.reports.json_report import dumps

    atomic_write_text(path, dumps(prairielearn_results(student)))
