"""The course material holds: ``wblab check`` on labs/ and rubrics/ (the project's CI runs it here)."""

import shutil
from pathlib import Path

from cli_helpers import run

ROOT = Path(__file__).resolve().parents[1]


def test_course_material_checks_out():
    r = run("check", ROOT / "labs", ROOT / "rubrics")
    assert r.exit_code == 0, r.stdout
    assert "0 problems" in r.stdout
    assert "reference solution scores 100/100" in r.stdout


def test_check_lists_what_no_longer_holds(tmp_path):
    labs, rubrics = tmp_path / "labs", tmp_path / "rubrics"
    shutil.copytree(ROOT / "rubrics", rubrics)
    (labs / "lab6").mkdir(parents=True)
    shutil.copy(ROOT / "labs" / "lab6" / "controller.py", labs / "lab6")
    (labs / "lab6" / "lab.toml").write_text(
        'lab = 6\nrubric = "../../rubrics/lab6.toml"\nsolution = "controller.py"\n'
        '[numbers]\nF_e = 1.73\n"slc.kp_theta" = 10.88\nnonsense = 1\n')
    (rubrics / "broken.toml").write_text("[rubric]\nname = 'x'\n")
    r = run("check", labs, rubrics)
    assert r.exit_code == 1
    out = r.stdout
    assert "F_e = 1.73" in out and "off by" in out
    assert "unknown quantity 'nonsense'" in out
    assert "broken.toml" in out and "rubric.lab" in out
    assert "slc.kp_theta = 10.88" in out  # still holds, listed as ok


def test_check_notices_a_page_that_no_longer_quotes_its_number(tmp_path):
    labs = tmp_path / "labs"
    (labs / "lab4").mkdir(parents=True)
    (labs / "lab4.md").write_text("b_θ = 1.1517 and b_ψ = 6.1\n")
    (labs / "lab4" / "lab.toml").write_text('lab = 4\npage = "../lab4.md"\n[numbers]\n'
                                            'b_theta = 1.1517\nb_psi = 5.993\n')
    r = run("check", labs, ROOT / "rubrics")
    assert r.exit_code == 1
    assert "b_psi = 5.993 is not quoted" in r.stdout and "b_theta = 1.1517 (wblab" in r.stdout
