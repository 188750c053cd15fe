"""The autograders an instructor uploads, run as their platforms run them: Gradescope's zip
unpacked into a stand-in /autograder and its run_autograder run there; PrairieLearn's question
folder with its entrypoint run on a stand-in /grade. Outputs validated against schemas written
from each platform's published spec (tests/schemas)."""

import json

import pytest
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import jsonschema
from cli_helpers import assert_one_line_error, run

ROOT = Path(__file__).resolve().parents[1]
SCHEMAS = Path(__file__).parent / "schemas"
ERIN = (ROOT / "submissions" / "erin_raises" / "controller.py").read_bytes()


def _valid(doc, name):
    schema = json.loads((SCHEMAS / name).read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.Draft202012Validator(schema).validate(doc)


def _env(**extra):
    env = {k: v for k, v in os.environ.items() if not k.startswith("WBLAB_")}
    return {**env, "WBLAB_PYTHON": sys.executable, "WBLAB_SKIP_INSTALL": "1", **extra}


def test_the_gradescope_zip_runs_as_gradescope_runs_it(tmp_path):
    zpath = tmp_path / "autograder.zip"
    r = run("autograder", "gradescope", "--rubric", "lab6", "--out", zpath)
    assert r.exit_code == 0, r.stdout + r.stderr
    root = tmp_path / "autograder"
    with zipfile.ZipFile(zpath) as z:
        names = z.namelist()
        assert {"setup.sh", "run_autograder", "rubric/lab6.toml"} <= set(names)
        assert [n for n in names if n.endswith(".whl")] == ["wblab-0.1.0-py3-none-any.whl"]
        assert (z.getinfo("run_autograder").external_attr >> 16) & 0o111
        z.extractall(root / "source")
    for script in ("setup.sh", "run_autograder"):
        (root / "source" / script).chmod(0o755)
    shutil.copy(root / "source" / "run_autograder", root / "run_autograder")  # as the harness does
    (root / "submission" / "lab6").mkdir(parents=True)
    (root / "submission" / "lab6" / "my_ctrl.py").write_bytes(ERIN)
    (root / "submission_metadata.json").write_text(json.dumps({
        "id": 987654, "created_at": "2026-12-01T10:00:00-07:00",
        "assignment": {"title": "Lab 6", "id": 25828, "course_id": 1234, "total_points": "100.0"},
        "submission_method": "upload",
        "users": [{"email": "erin@byu.edu", "id": 4242, "name": "Erin Raises"}],
        "previous_submissions": []}))
    setup = subprocess.run(["bash", str(root / "source" / "setup.sh")], capture_output=True, text=True,
                           env=_env(), timeout=60)
    assert setup.returncode == 0 and "installing nothing" in setup.stdout
    done = subprocess.run([str(root / "run_autograder")], cwd=root, capture_output=True, text=True,
                          env=_env(WBLAB_GRADESCOPE_ROOT=str(root)), timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    res = json.loads((root / "results" / "results.json").read_text())
    _valid(res, "gradescope-results.schema.json")
    assert res["score"] == 55 and "IndexError" in res["output"]
    rise = next(t for t in res["tests"] if t["name"] == "pitch step: pitch rise time")
    assert rise["extra_data"]["bound"] == 1.0 and 0 < rise["extra_data"]["measured"] < 1
    summary = json.loads((root / "wblab-results" / "summary.json").read_text())
    (student,) = summary["students"]
    assert student["id"] == "4242" and student["meta"]["name"] == "Erin Raises"


def test_the_wheel_in_the_zip_installs_and_carries_the_rubrics(tmp_path):
    from wblab.grade.autograder.wheel import build_wheel

    wheel = build_wheel(tmp_path / "w")
    target = tmp_path / "site"
    r = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-index", "-q",
                        "--target", str(target), str(wheel)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (target / "wblab" / "rubrics" / "lab6.toml").is_file()
    assert (target / "bin" / "wblab").is_file()  # the console script from entry_points.txt
    names = zipfile.ZipFile(wheel).namelist()
    assert not [n for n in names if "__pycache__" in n or n.startswith(("labs/", "submissions/"))]
    meta = zipfile.ZipFile(wheel).read("wblab-0.1.0.dist-info/METADATA").decode()
    assert "Requires-Dist: numpy" in meta and "Requires-Dist: pytest" not in meta


def _pl_job(tmp_path, files, rubric="lab6"):
    q = tmp_path / "question"
    r = run("autograder", "prairielearn", "--rubric", rubric, "--out", q)
    assert r.exit_code == 0, r.stdout + r.stderr
    grade = tmp_path / "grade"
    shutil.copytree(q / "tests", grade / "tests")  # PrairieLearn copies the question's tests/
    (grade / "student").mkdir(parents=True)
    (grade / "data").mkdir()
    (grade / "data" / "data.json").write_text(json.dumps({"params": {}, "submitted_answers": {}}))
    for name, data in files.items():
        (grade / "student" / name).write_bytes(data)
    done = subprocess.run([str(grade / "tests" / "run.sh")], cwd=grade, capture_output=True, text=True,
                          env=_env(WBLAB_PRAIRIELEARN_ROOT=str(grade)), timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    return q, json.loads((grade / "results" / "results.json").read_text())


def test_the_prairielearn_question_and_its_grader(tmp_path):
    q, res = _pl_job(tmp_path, {"ctl.py": ERIN})
    info = json.loads((q / "info.json").read_text())
    _valid(info, "prairielearn-info-question.schema.json")
    assert info["gradingMethod"] == "External" and info["externalGradingOptions"]["entrypoint"] == "/grade/tests/run.sh"
    assert "<pl-file-upload" in (q / "question.html").read_text()
    assert os.access(q / "tests" / "run.sh", os.X_OK)
    _valid(res, "prairielearn-results.schema.json")
    assert res["gradable"] and abs(res["score"] - 0.55) < 1e-9
    assert sum(t["max_points"] for t in res["tests"]) == 100
    assert "IndexError" in res["message"]
    hidden = [t for t in res["tests"] if "not shown" in t["message"]]
    assert hidden  # lab6's hidden check keeps its points, not what was measured


def test_prairielearn_with_nothing_to_grade_is_not_gradable(tmp_path):
    _, res = _pl_job(tmp_path, {"notes.txt": b"hello"})
    _valid(res, "prairielearn-results.schema.json")
    assert res["gradable"] is False


def test_autograder_bad_input_is_one_line(tmp_path):
    assert_one_line_error(run("autograder", "gradescope", "--rubric", "lab99", "--out", tmp_path / "a.zip"),
                          "--rubric")
    assert_one_line_error(run("autograder", "gradescope", "--out", tmp_path), "--out", "folder")
    (tmp_path / "q").mkdir()
    (tmp_path / "q" / "x").write_text("x")
    assert_one_line_error(run("autograder", "prairielearn", "--out", tmp_path / "q"), "--out", "empty")


def test_the_questions_upload_element_is_one_prairielearn_accepts(tmp_path):
    """pl-file-upload as PrairieLearn's own element code reads it (elements/pl-file-upload/
    pl-file-upload.py: a strict attribute set, comma lists read by csv with skipinitialspace, no
    '/' in any name): the controller files a student uploads all match its optional patterns."""
    import csv
    import fnmatch
    import io
    from html.parser import HTMLParser

    q, _ = _pl_job(tmp_path, {"ctl.py": ERIN})
    found = []

    class Uploads(HTMLParser):
        def handle_starttag(self, tag, attrs):
            if tag == "pl-file-upload":
                found.append(dict(attrs))

    Uploads().feed((q / "question.html").read_text())
    (attrs,) = found
    assert set(attrs) <= {"file-names", "optional-file-names", "file-patterns", "optional-file-patterns"}

    def names(raw):
        if not raw:
            return []
        return next(csv.reader(io.StringIO(raw), delimiter=",", escapechar="\\", quoting=csv.QUOTE_NONE,
                               skipinitialspace=True, strict=True))

    required = names(attrs.get("file-names")) + names(attrs.get("file-patterns"))
    optional = names(attrs.get("optional-file-names")) + names(attrs.get("optional-file-patterns"))
    assert required == [] and optional and not any("/" in n for n in optional)
    for upload in ("controller.py", "my_ctrl.py", "mixer.py", "whirlybird_ctrl.m", "gains.toml"):
        assert any(fnmatch.fnmatch(upload, p) for p in optional), upload


@pytest.mark.parametrize("rubric, upload, score, needle", [
    ("lab1", ("kinematics.py", ROOT / "submissions" / "bob_underdamped" / "lab1" / "kinematics.py"), 0.0,
     "yaw, then pitch, then roll"),
    ("lab3-dynamics", ("dynamics.py", ROOT / "labs" / "lab3" / "dynamics.py"), 1.0, ""),
    ("lab4", ("answers.toml", ROOT / "submissions" / "dave_wrong_fe" / "lab4" / "answers.toml"), 0.55,
     "F_e has the wrong sign"),
])
def test_prairielearn_grades_labs_1_to_4_uploads(tmp_path, rubric, upload, score, needle):
    """The question asks for the file the rubric grades, and its grader scores it."""
    name, src = upload
    q, res = _pl_job(tmp_path, {name: src.read_bytes()}, rubric)
    _valid(res, "prairielearn-results.schema.json")
    assert res["gradable"] and abs(res["score"] - score) < 1e-9, res
    assert needle in json.dumps(res, ensure_ascii=False)
    html = (q / "question.html").read_text()
    assert "class Controller" not in html and name in html
