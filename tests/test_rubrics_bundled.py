"""Rubrics ship with wblab: by name from any folder, listed by `wblab rubrics`, in the wheel
(and the labs' reference solutions are not)."""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from cli_helpers import assert_one_line_error, run

from wblab.rubrics import FOLDER, bundled, resolve

ROOT = Path(__file__).resolve().parents[1]
ALICE = ROOT / "submissions" / "alice_good"


def _wblab(*args, cwd):
    return subprocess.run([sys.executable, "-m", "wblab", *map(str, args)], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


def test_one_copy_of_the_rubrics():
    assert (ROOT / "rubrics").resolve() == FOLDER
    assert set(bundled()) == {"lab1", "lab2", "lab3", "lab3-dynamics", "lab4", "lab5", "lab6", "lab7",
                              "lab7-mathscript"}


def test_rubrics_lists_each_with_points_and_scenarios():
    r = run("rubrics")
    assert r.exit_code == 0, r.stdout
    for name in bundled():
        assert name in r.stdout
    assert "pitch step" in r.stdout and "100" in r.stdout and "50" in r.stdout


def test_the_default_rubric_works_from_any_folder(tmp_path):
    r = _wblab("grade", ALICE, "--results-dir", tmp_path / "res", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "100.0/100" in r.stdout and "Lab 6" in r.stdout
    r = _wblab("grade", ALICE, "--rubric", "lab7-mathscript", "--results-dir", tmp_path / "r7",
               cwd=tmp_path)
    assert r.returncode == 0 and "no_submission" in r.stdout  # alice is Python; the rubric takes .m


def test_a_path_still_works_and_a_bad_name_is_one_line(tmp_path):
    assert resolve(ROOT / "rubrics" / "lab5.toml") == ROOT / "rubrics" / "lab5.toml"
    assert resolve("lab5").resolve() == FOLDER / "lab5.toml"
    assert resolve("lab5.toml").resolve() == FOLDER / "lab5.toml"
    assert_one_line_error(run("grade", ALICE, "--rubric", "lab9"), "--rubric", "lab9", "lab6")
    assert_one_line_error(run("grade", ALICE, "--rubric", tmp_path), "--rubric", "folder")


def test_check_parses_the_bundled_rubrics():
    from wblab.course import CheckReport, check_rubrics

    report = CheckReport()
    check_rubrics(ROOT / "rubrics", report)
    assert not report.problems and len(report.passed) == len(bundled())


def test_the_wheel_ships_rubrics_not_reference_solutions(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    for f in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / f, src / f)
    shutil.copytree(ROOT / "wblab", src / "wblab", ignore=shutil.ignore_patterns("__pycache__"))
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                        "-q", "-w", str(tmp_path / "dist"), str(src)], capture_output=True, text=True,
                       timeout=600, env={**os.environ, "PIP_NO_INDEX": "1"})
    assert r.returncode == 0, r.stderr
    (wheel,) = (tmp_path / "dist").glob("wblab-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for name in bundled():
        assert f"wblab/rubrics/{name}.toml" in names
    assert not [n for n in names if n.startswith(("labs/", "submissions/", "rubrics/"))]
    # No lab's reference solution is in it under any name.
    solutions = {f.read_bytes() for f in (ROOT / "labs").rglob("*") if f.suffix in (".py", ".m")}
    with zipfile.ZipFile(wheel) as z:
        assert not [n for n in names if z.read(n) in solutions]
