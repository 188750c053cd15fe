"""Reports their consumers accept as they are: every JSON file the grader writes carries a
``schema`` tag and validates against its published JSON Schema (docs/schemas); JUnit validates
against the strict Ant XSD; Gradescope's results.json against a schema written from its spec;
Canvas's SIS login is never altered; --out is checked before anyone is graded, and - is stdout."""

import csv
import io
import json
import shutil
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
from cli_helpers import assert_one_line_error, run
from referencing import Registry, Resource

from wblab.grade.reports.csv_report import canvas_csv_text
from wblab.grade.results import GradeRun, StudentResult

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs" / "schemas"
TESTS = Path(__file__).parent / "schemas"


def _schema(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def _registry() -> Registry:
    resources = [(s["$id"], Resource.from_contents(s)) for s in map(_schema, DOCS.glob("*.json"))]
    return Registry().with_resources(resources)


def validate(doc: dict, schema_file: Path) -> None:
    schema = _schema(schema_file)
    jsonschema.Draft202012Validator.check_schema(schema)
    jsonschema.Draft202012Validator(schema, registry=_registry()).validate(doc)


def junit_valid(path: Path) -> None:
    import xmlschema

    xmlschema.XMLSchema(str(TESTS / "JUnit.xsd")).validate(str(path))


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("contracts")
    cls = tmp / "class"
    for name in ("alice_good", "erin_raises", "frank_syntax", "heidi_mathscript"):
        shutil.copytree(ROOT / "submissions" / name, cls / name)  # with the students' lab folders
    (cls / "notes.txt").write_text("not a submission")
    r = run("grade", cls, "--results-dir", tmp / "res", "-f", "json", "-o", tmp / "c.json",
            "-f", "junit", "-o", tmp / "c.xml", "-f", "canvas", "-o", tmp / "canvas.csv")
    assert r.exit_code == 0, r.stdout + r.stderr
    return tmp


def test_the_class_json_and_the_summary_validate(graded):
    for f in (graded / "c.json", graded / "res" / "summary.json"):
        doc = json.loads(f.read_text())
        assert doc["schema"] == "wblab-grade/1"
        validate(doc, DOCS / "wblab-grade-1.schema.json")
        (entry,) = doc["not_graded"]
        assert set(entry) == {"entry", "reason"} and entry["entry"] == "notes.txt"
        # the class statistics (validated with the rest): the four students, frank's .py not parsed
        assert doc["statistics"]["scores"]["count"] + len(doc["statistics"]["scores"]["excluded"]) == 4
        assert {d["id"] for d in doc["statistics"]["not_compared"]} >= {"frank_syntax"}
        assert "not a submission" in entry["reason"]


def test_every_student_record_validates(graded):
    records = list((graded / "res" / "students").glob("*.json"))
    assert len(records) == 4
    for f in records:
        doc = json.loads(f.read_text())
        assert doc["schema"] == "wblab-result/1"
        validate(doc, DOCS / "wblab-result-1.schema.json")


def test_the_class_junit_validates_against_the_strict_ant_schema(graded):
    junit_valid(graded / "c.xml")
    text = (graded / "c.xml").read_text()
    assert "<skipped" in text  # frank's checks could not run


def test_gradescope_results_validate_against_the_spec(tmp_path):
    root = tmp_path / "ag"
    (root / "submission").mkdir(parents=True)
    (root / "submission" / "controller.py").write_bytes(
        (ROOT / "submissions" / "erin_raises" / "controller.py").read_bytes())
    r = run("grade", "--gradescope", "--gradescope-root", root, "--results-dir", tmp_path / "res")
    assert r.exit_code == 0, r.stdout + r.stderr
    doc = json.loads((root / "results" / "results.json").read_text())
    validate(doc, TESTS / "gradescope-results.schema.json")
    assert doc["extra_data"]["schema"] == "wblab-gradescope/1"
    measured = [t["extra_data"] for t in doc["tests"]]
    assert all({"measured", "bound", "metric"} <= set(m) for m in measured)
    assert any(m["measured"] is not None for m in measured)


def test_the_canvas_login_is_never_altered_but_other_cells_are_guarded():
    run_ = GradeRun("Lab 6", "lab6.toml", "f" * 64, 6, "0.1.0")
    run_.students = [StudentResult("=cmd|x", 50.0, 100.0, "ok", "")]
    text = canvas_csv_text(run_, "=Lab 6", sis_login_ids={"=cmd|x": "-jdoe@byu.edu"})
    header, _, row = list(csv.reader(io.StringIO(text)))
    assert header[5] == "'=Lab 6"
    assert row[0] == "'=cmd|x" and row[3] == "-jdoe@byu.edu"


@pytest.mark.parametrize("out, needle", [("DIR", "a folder"), ("FILE/x.json", "is a file, not a folder"),
                                         ("SAME", "given twice")])
def test_a_bad_out_is_refused_before_anyone_is_graded(tmp_path, out, needle):
    (tmp_path / "afile").write_text("x")
    target = {"DIR": str(tmp_path), "FILE/x.json": str(tmp_path / "afile" / "x.json"),
              "SAME": str(tmp_path / "same.json")}[out]
    args = ["-f", "json", "-o", target]
    if out == "SAME":
        args += ["-f", "json", "-o", target]
    r = run("grade", ROOT / "submissions" / "grace_hangs", "--results-dir", tmp_path / "res", *args)
    assert_one_line_error(r, "--out", needle)
    assert not (tmp_path / "res").exists()  # refused before grading


def test_out_dash_writes_the_report_to_stdout(tmp_path):
    r = subprocess.run([sys.executable, "-m", "wblab", "grade", str(ROOT / "submissions" / "alice_good"),
                        "--results-dir", str(tmp_path / "res"), "-f", "json", "-o", "-"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    validate(doc, DOCS / "wblab-grade-1.schema.json")
    assert doc["students"][0]["score"] == 100
    assert "alice_good" in r.stderr  # the table went to stderr
    assert_one_line_error(run("grade", ROOT / "submissions" / "alice_good", "-f", "json", "-o", "-",
                              "-f", "csv", "-o", "-"), "--out -")
