"""Issue 12, part 1: identical code gets identical measurements. The noise comes from the rubric
and the scenario, never from the student id, so byte-identical copies under different names get
the same records on every bundled rubric, and a regrade, ``--jobs``, Gradescope mode and a
one-student run all give the same numbers."""

import json
import shutil
from pathlib import Path

import pytest
from cli_helpers import grade_ok, students_of

ROOT = Path(__file__).resolve().parents[1]
LAB7 = ROOT / "rubrics" / "lab7.toml"
TIMING = ("id", "execution_time", "cpu_seconds")  # what the machine measured, not what was graded


def _reference(rubric: str) -> Path:
    """The reference solution a lab's lab.toml names for this rubric."""
    from wblab.course import solution_pairs
    from wblab.params import read_toml

    for lab in sorted((ROOT / "labs").glob("*/lab.toml")):
        for pair in solution_pairs(read_toml(lab)):  # a lab may grade several files ([[graded]])
            if Path(pair.get("rubric", "")).name == rubric:
                return (lab.parent / pair["solution"]).resolve()
    raise AssertionError(rubric)


def _copies(dest: Path, solution: Path, ids) -> Path:
    for i in ids:
        if solution.is_dir():
            shutil.copytree(solution, dest / i)
        else:
            (dest / i).mkdir(parents=True)
            shutil.copy(solution, dest / i / solution.name)
    return dest


_grade, _records = grade_ok, students_of  # (shared with the other grading tests)


def _without(record, keys=TIMING):
    return {k: v for k, v in record.items() if k not in keys}


@pytest.mark.parametrize("rubric", sorted(p.name for p in (ROOT / "rubrics").glob("*.toml")))
def test_identical_copies_get_identical_records_on_every_bundled_rubric(tmp_path, rubric):
    cls = _copies(tmp_path / "class", _reference(rubric), ["ann", "zed_is_another_name"])
    out = tmp_path / "r.json"
    _grade(cls, "--rubric", ROOT / "rubrics" / rubric, "--results-dir", tmp_path / "res",
           "--jobs", "2", "-f", "json", "-o", out)
    a, b = _records(out).values()
    assert a["id"] != b["id"]
    assert _without(a) == _without(b)


def _checks(record):
    return [(c["scenario"], c["name"], c["score"], c["measured"], c["message"])
            for c in record["checks"]]


def test_regrade_jobs_gradescope_and_a_local_run_give_the_same_numbers(tmp_path):
    cls = _copies(tmp_path / "class", _reference("lab7.toml"), ["s1", "s2", "s3", "s4"])
    runs = {}
    for name, extra in (("jobs1", ["--jobs", "1"]), ("jobs2", ["--jobs", "2"]),
                        ("regrade", ["--jobs", "2"])):
        out = tmp_path / f"{name}.json"
        _grade(cls, "--rubric", LAB7, "--results-dir", tmp_path / ("res" if name != "jobs1" else "r1"),
               *extra, "-f", "json", "-o", out)
        runs[name] = _records(out)
    out = tmp_path / "local.json"
    _grade(cls / "s3", "--rubric", LAB7, "--results-dir", tmp_path / "rl", "-f", "json", "-o", out)
    local = _records(out)["s3"]
    reference = _checks(runs["jobs1"]["s1"])
    for name, recs in runs.items():
        for sid, rec in recs.items():
            assert _checks(rec) == reference, (name, sid)
    assert _checks(local) == reference

    root = tmp_path / "autograder"
    shutil.copytree(cls / "s2", root / "submission")
    (root / "results").mkdir()
    _grade("--gradescope", "--gradescope-root", root, "--rubric", LAB7, "--results-dir", tmp_path / "rg")
    tests = {t["name"]: (t["score"], t["output"])
             for t in json.loads((root / "results" / "results.json").read_text())["tests"]}
    assert tests == {f"{s}: {n}": (score, msg) for s, n, score, _, msg in reference}


def _noisy_rubric(tmp_path, how: str, realizations: int = 3) -> Path:
    """Lab 7 with 100 times the noise on the angles and the yaw error bound at 0.4°: the
    reference solution's yaw steady-state error then passes in some draws and not in others."""
    text = LAB7.read_text().replace(
        'noise = { angle_deg = 0.01, rate_deg_s = 0.1 }',
        f'noise = {{ angle_deg = 1.0, rate_deg_s = 3.0 }}\nnoise_realizations = {realizations}\n'
        f'noise_score = "{how}"').replace("\nmax = 0.5\n", "\nmax = 0.4\n")
    assert "max = 0.4" in text
    f = tmp_path / f"lab7-{how}.toml"
    f.write_text(text)
    return f


def test_noise_realizations_are_scored_worst_or_mean_as_the_rubric_says(tmp_path):
    """Three seeded noise draws per scenario: 'worst' keeps each check's lowest score, 'mean' its
    average; both say so in the message, and the in-process path scores them the same."""
    from wblab.controllers.loader import load_controller_class
    from wblab.grade.inprocess import score_in_process
    from wblab.grade.rubric import load_rubric

    sol = _reference("lab7.toml")
    cls = _copies(tmp_path / "class", sol, ["s"])
    got = {}
    for how in ("worst", "mean"):
        rub = _noisy_rubric(tmp_path, how)
        out = tmp_path / f"{how}.json"
        _grade(cls, "--rubric", rub, "--results-dir", tmp_path / how, "-f", "json", "-o", out)
        got[how] = {(c["scenario"], c["name"]): c for c in _records(out)["s"]["checks"]}
        inproc = score_in_process(load_controller_class(sol), load_rubric(rub))
        assert [(c.name, c.score, c.measured, c.message) for c in inproc] == [
            (c["name"], c["score"], c["measured"], c["message"]) for c in got[how].values()]
    one = tmp_path / "one.toml"
    one.write_text(_noisy_rubric(tmp_path, "worst", 1).read_text())
    single = score_in_process(load_controller_class(sol), load_rubric(one))
    assert any("noise realizations" in c["message"] for c in got["worst"].values())
    yaw = ("yaw step, weak motors", "yaw steady-state error")
    assert got["worst"][yaw]["score"] == 0 and 0 < got["mean"][yaw]["score"] < 15
    for key, worst in got["worst"].items():
        mean = got["mean"][key]
        assert worst["message"].startswith("worst of 3 noise realizations (#")
        assert mean["message"].startswith("mean of 3 noise realizations")
        assert worst["score"] <= mean["score"] + 1e-9
    # The first realization is the one-realization flight (same seed), so worst ≤ it.
    for c in single:
        assert got["worst"][(c.scenario, c.name)]["score"] <= c.score + 1e-9
