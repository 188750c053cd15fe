"""The labs 1–4 rubric schema, its sampled inputs, and how a student's files are found for it.

The grading itself (sandboxed calls, scores, diagnoses in messages) is in
tests/test_models_grading.py; the sandbox's batch protocol in tests/test_sandbox_functions.py.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from wblab.errors import WblabError
from wblab.grade.discovery import discover, discover_class
from wblab.grade.models import reference as ref
from wblab.grade.models.sampling import draw, sample_seed
from wblab.grade.rubric import load_rubric
from wblab.params import Params
from wblab.rubrics import resolve

ROOT = Path(__file__).resolve().parent.parent


def _rubric(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "r.toml"
    p.write_text(text, encoding="utf-8")
    return p


DYN = '''[rubric]
name = "x"
lab = 3
kind = "dynamics"
model = "full"
seed = 3
[[scenario]]
name = "s"
{scenario}
[[check]]
name = "c"
scenario = "s"
metric = "{metric}"
max = 1e-6
points = 10
{check}
'''


@pytest.mark.parametrize("scenario, metric, check, needle", [
    ("", "energy", "", "check[0].metric: energy needs scenario 's' to give duration and ts"),
    ("duration = 1.0", "roll", "", "scenario[0].ts: an energy flight needs both duration and ts"),
    ("force = [0, 1]", "roll", "", "scenario[0].force: unknown key"),
    ("phi = [10, -10]", "roll", "", "scenario[0].phi: expected low ≤ high"),
    ("samples = 3000", "roll", "", "scenario[0].samples: expected an integer 0–2000"),
    ("", "rotation", "", "check[0].metric: expected one of rates, roll, pitch, yaw, accelerations, clipping, energy"),
    ("", "roll", 'point = "head"', "check[0].point: only key_points checks name a point"),
    ("", "roll", "requires = 3", "check[0].requires: expected a list of check names of the same scenario"),
    ("pwm = 0\nphi = [-1, 1]\ntheta=[-1,1]\npsi=[-1,1]\nphi_dot=[-1,1]\ntheta_dot=[-1,1]\npsi_dot=[-1,1]\nsamples = 0\ncorners = false",
     "roll", "", "scenario[0].samples: no samples and no corners"),
])
def test_a_mistake_in_a_labs_1_4_rubric_is_one_line_naming_the_key(tmp_path, scenario, metric, check, needle):
    with pytest.raises(WblabError) as e:
        load_rubric(_rubric(tmp_path, DYN.format(scenario=scenario, metric=metric, check=check)))
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_rubric_level_mistakes(tmp_path):
    base = '[rubric]\nname = "x"\nlab = 2\nkind = "{kind}"\n{extra}\n[[check]]\nname = "c"\nmetric = "answer"\nkey = "F_e"\nmax = 0.01\npoints = 1\n'
    cases = [("dynamics", "", "rubric.model: required for kind = \"dynamics\""),
             ("kinematics", 'model = "full"', "rubric.model: only dynamics rubrics name a model"),
             ("kinematics", "theta_e = 3", "rubric.theta_e: only answers rubrics have an equilibrium"),
             ("answers", "theta_e = 95", "rubric.theta_e: expected a pitch in (−90, 90) degrees"),
             ("answers", '[[scenario]]\nname = "s"', "scenario: an answers rubric has no [[scenario]]")]
    for kind, extra, needle in cases:
        with pytest.raises(WblabError) as e:
            load_rubric(_rubric(tmp_path, base.format(kind=kind, extra=extra)))
        assert needle in str(e.value), (kind, extra, str(e.value))


def test_three_points_are_refused_because_a_transposed_answer_would_look_right(tmp_path):
    text = ('[rubric]\nname = "x"\nlab = 1\nkind = "kinematics"\n[[scenario]]\nname = "s"\n'
            'points = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n[[check]]\nname = "c"\nscenario = "s"\n'
            'metric = "rotation"\nmax = 1e-6\npoints = 1\n')
    with pytest.raises(WblabError, match="scenario\\[0\\].points: give 1, 2 or at least 4 points"):
        load_rubric(_rubric(tmp_path, text))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31), n=st.integers(0, 30),
       ranges=st.lists(st.tuples(st.floats(-100, 100), st.floats(0, 50)), min_size=1, max_size=6))
def test_draws_are_inside_the_ranges_deterministic_and_end_with_every_corner(seed, n, ranges):
    box = [(lo, lo + w) for lo, w in ranges]
    rows = draw(seed, box, n, corners=True)
    varying = sum(1 for lo, hi in box if hi > lo)
    assert rows.shape == (n + 2 ** varying, len(box))
    lo, hi = np.array(box).T
    assert np.all(rows >= lo) and np.all(rows <= hi)
    assert np.array_equal(rows, draw(seed, box, n, corners=True))  # same seed, same inputs
    corners = rows[n:]
    for j, (a, b) in enumerate(box):
        assert set(np.unique(corners[:, j])) <= {a, b}
    assert len({tuple(r) for r in corners}) == 2 ** varying  # every corner once


def test_the_draws_come_from_the_rubric_and_the_scenario_never_the_student():
    import hashlib

    # the rule the docs state: sha256 of the rubric's seed and the scenario's name, nothing else
    digest = hashlib.sha256(b"samples\x003\x00general states").digest()
    assert sample_seed(3, "general states") == int.from_bytes(digest[:8], "little")
    assert len({sample_seed(3, "a"), sample_seed(3, "b"), sample_seed(4, "a")}) == 3
    r1 = load_rubric(resolve("lab3-dynamics"))
    r2 = load_rubric(resolve("lab3-dynamics"))
    for a, b in zip(r1.scenarios, r2.scenarios):
        assert np.array_equal(a.rows, b.rows)


def test_bundled_rubrics_sample_what_they_say():
    lab3 = load_rubric(resolve("lab3-dynamics"))
    sat = lab3.scenario("saturated motors")
    pwm = sat.rows[:, 6:8]
    assert (pwm < 0).any() and (pwm > 100).any() and ((pwm >= 0) & (pwm <= 100)).any()
    general = lab3.scenario("general states")
    corners = general.rows[general.n_drawn:]
    # large roll and pitch together, every rate non-zero, at every corner
    assert np.all(np.abs(corners[:, 0]) == math.radians(60)) and np.all(np.abs(corners[:, 1]) == math.radians(45))
    assert np.all(corners[:, 3:6] != 0)
    flights = lab3.scenario("free flights")
    assert flights.duration == 0.5 and np.all(flights.rows[:, 6:8] == 0)


def test_the_simplified_models_energy_is_conserved_symbolically():
    """d/dt of reference.energy("simplified") along eqs. 2.7–2.8 with F = τ = 0 is zero."""
    phi, dphi, dpsi, Jx, Jy, Jz, m1, m2, l1, l2 = sp.symbols("phi dphi dpsi Jx Jy Jz m1 m2 l1 l2")
    s, c = sp.sin(phi), sp.cos(phi)
    inertia = m1 * l1**2 + m2 * l2**2 + Jy * s**2 + Jz * c**2
    E = Jx * dphi**2 / 2 + inertia * dpsi**2 / 2
    ddphi = dpsi**2 * s * c * (Jy - Jz) / Jx                       # eq. 2.7, τ = 0
    ddpsi = -2 * dpsi * dphi * s * c * (Jy - Jz) / inertia          # eq. 2.8, F = 0
    dE = sp.diff(E, phi) * dphi + sp.diff(E, dphi) * ddphi + sp.diff(E, dpsi) * ddpsi
    assert sp.simplify(dE) == 0
    p = Params()
    x = (0.3, 0.0, 0.0, 0.7, 0.0, -1.1)
    subs = {phi: x[0], dphi: x[3], dpsi: x[5], Jx: p.Jx, Jy: p.Jy, Jz: p.Jz, m1: p.m1, m2: p.m2,
            l1: p.l1, l2: p.l2}
    assert math.isclose(float(E.subs(subs)), ref.energy("simplified", p, x), rel_tol=1e-12)


def test_lab2_and_lab3_dynamics_are_told_apart_by_the_signature_of_f():
    alice = ROOT / "submissions" / "alice_good"
    (lab2,) = discover([alice], load_rubric(resolve("lab2")).submission_kind)
    (lab3,) = discover([alice], load_rubric(resolve("lab3-dynamics")).submission_kind)
    assert (lab2.path.name, lab2.entry) == ("lab2", "dynamics.py")
    assert (lab3.path.name, lab3.entry) == ("lab3", "dynamics.py")
    (ctrl,) = discover([alice], "python")
    assert ctrl.entry == "controller.py" and ctrl.path == alice
    (kin,) = discover([alice], "kinematics")
    (ans,) = discover([alice], "answers")
    assert (kin.path.name, kin.entry, ans.path.name, ans.entry, ans.kind) == (
        "lab1", "kinematics.py", "lab4", "answers.toml", "answers")


def test_every_entry_is_accounted_for_on_a_labs_1_4_rubric(tmp_path):
    cls = tmp_path / "cls"
    (cls / "ann").mkdir(parents=True)
    (cls / "ann" / "kinematics.py").write_text("def rotate(p, a, b, c):\n    return p\n")
    (cls / "ben").mkdir()
    (cls / "ben" / "controller.py").write_text("class Controller: pass\n")
    (cls / "cat.py").write_text("def key_points(a, b, c, p):\n    return {}\n")
    (cls / "notes.txt").write_text("x")
    (cls / "dan").mkdir()
    (cls / "dan" / "a.py").write_text("def rotate(p, a, b, c): return p\n")
    (cls / "dan" / "b.py").write_text("def key_points(a, b, c, p): return {}\n")
    found = discover_class([cls], "kinematics")
    subs = {s.id: s for s in found.submissions}
    assert subs["ann"].entry == "kinematics.py" and subs["cat"].kind == "python"
    assert "no kinematics.py and no other .py file that defines rotate or key_points" in subs["ben"].problem
    assert "several kinematics files (a.py, b.py each defines rotate or key_points)" in subs["dan"].problem
    assert [n.entry for n in found.not_graded] == ["notes.txt"]
    assert "a .py file" in found.not_graded[0].reason


def test_clipping_is_lab_3s(tmp_path):
    text = DYN.format(scenario="", metric="clipping", check="").replace('model = "full"', 'model = "simplified"')
    with pytest.raises(WblabError, match="check\\[0\\].metric: clipping is Lab 3's"):
        load_rubric(_rubric(tmp_path, text))


def test_a_class_of_answers_files(tmp_path):
    cls = tmp_path / "cls"
    (cls / "eve").mkdir(parents=True)
    (cls / "eve" / "answers.toml").write_text('F_e = 5.2\n')
    (cls / "fay.toml").write_text('F_e = 5.2\n')
    (cls / "gus").mkdir()
    (cls / "gus" / "a.toml").write_text("")
    (cls / "gus" / "b.toml").write_text("")
    (cls / "hal").mkdir()
    (cls / "hal" / "answers.toml").symlink_to(cls / "eve" / "answers.toml")
    found = discover_class([cls], "answers")
    subs = {s.id: s for s in found.submissions}
    assert subs["eve"].entry == "answers.toml" and subs["fay"].kind == "answers"
    assert "several .toml files and none is named answers.toml: a.toml, b.toml" in subs["gus"].problem
    assert "links are not followed: answers.toml" in subs["hal"].problem
