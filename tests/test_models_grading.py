"""Grading labs 1–4 end to end, through the CLI and the real sandbox: the bundled class's
per-lab work (one correct student and the typical mistakes), the messages and diagnoses a
student reads, the reports' formats, and a student flying or drawing their own model."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.cli_helpers import grade_ok, run, students_of
from tests.test_report_contracts import DOCS, TESTS, junit_valid, validate

ROOT = Path(__file__).resolve().parent.parent
CLASS = ROOT / "submissions"


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    """The bundled class on each labs 1–4 rubric: lab → students by id."""
    tmp = tmp_path_factory.mktemp("labs14")
    out = {}
    for rubric in ("lab1", "lab2", "lab3-dynamics", "lab4"):
        grade_ok(CLASS, "--rubric", rubric, "--results-dir", tmp / rubric, "-f", "json",
                 "-o", tmp / f"{rubric}.json", "-f", "junit", "-o", tmp / f"{rubric}.xml")
        out[rubric] = students_of(tmp / f"{rubric}.json")
        out[rubric + ".paths"] = (tmp / f"{rubric}.json", tmp / f"{rubric}.xml")
    return out


def _failed(student: dict) -> dict[str, str]:
    return {c["name"]: c["message"] for c in student["checks"] if not c["passed"]}


def test_the_correct_student_scores_full_marks_on_every_lab(graded):
    for rubric in ("lab1", "lab2", "lab3-dynamics", "lab4"):
        alice = graded[rubric]["alice_good"]
        assert (alice["verdict"], alice["score"], alice["max_score"]) == ("ok", 100.0, 100.0), rubric


def test_lab1_says_which_mistake_the_rotation_has(graded):
    bob, carol = graded["lab1"]["bob_underdamped"], graded["lab1"]["carol_saturates"]
    assert bob["verdict"] == carol["verdict"] == "ok" and bob["score"] == carol["score"] == 0.0
    assert "applied yaw, then pitch, then roll (R = Rx(φ)Ry(θ)Rz(ψ))" in _failed(bob)["rotation R = Rz(ψ)Ry(θ)Rx(φ)"]
    assert "converted the angles to radians (×π/180), but they already are in radians" in _failed(carol)["rotation R = Rz(ψ)Ry(θ)Rx(φ)"]
    # the key points inherit the rotation's mistake, and say so
    assert "your key points' rotation applied yaw, then pitch, then roll" in _failed(bob)["head"]
    # a file that does not parse is not taken for a kinematics.py it was never meant to be
    assert graded["lab1"]["frank_syntax"]["verdict"] == "no_submission"
    # students without a kinematics.py are listed, never skipped
    assert graded["lab1"]["grace_hangs"]["verdict"] == "no_submission"
    assert "no kinematics.py" in graded["lab1"]["grace_hangs"]["message"]


def test_lab2_scores_each_equation_apart_and_a_raise_is_that_students_verdict(graded):
    dave, erin = graded["lab2"]["dave_wrong_fe"], graded["lab2"]["erin_raises"]
    failed = _failed(dave)
    assert set(failed) == {"roll equation (2.7)"}, failed  # the yaw equation does not see τ
    assert dave["score"] == 70.0
    assert "your roll torque has the wrong sign, as if the motors were swapped" in failed["roll equation (2.7)"]
    # Bob handed in Lab 3's f only: not graded as Lab 2's, and told why
    bob = graded["lab2"]["bob_underdamped"]
    assert bob["verdict"] == "no_submission" and "f(state, pwm, params), Lab 3's" in bob["message"], bob["message"]
    assert erin["verdict"] == "exception"
    msg = _failed(erin)["roll equation (2.7)"]
    assert "dynamics.py:" in msg and "ValueError" in msg and "roll beyond 45 degrees" in msg
    # each scenario says where in it the raise happened: the energy flights roll past 45° too
    energy = next(c for c in erin["checks"] if c["metric"] == "energy")
    assert "flights of 'free flights' with zero input" in energy["message"], energy


def test_lab3_finds_the_guides_c2_sign_and_the_missing_pwm_limits(graded):
    bob, carol = graded["lab3-dynamics"]["bob_underdamped"], graded["lab3-dynamics"]["carol_saturates"]
    failed = _failed(bob)
    pitch = failed["pitch acceleration"]
    assert "is the guide's printed −2φ̇θ̇(J_z − J_y)s_φc_φ, a sign typo" in pitch, pitch
    # each equation is scored on its own row: the pitch row's typo costs the pitch check, the
    # energy it breaks, and nothing that Bob got right (his yaw row, his PWM limits)
    assert set(failed) == {"pitch acceleration", "ẋ where the flights start",
                           "energy conserved with the motors off"}, set(failed)
    assert bob["score"] == 60.0
    assert set(_failed(carol)) == {"PWM limited to [0, 100]"}
    msg = _failed(carol)["PWM limited to [0, 100]"]
    assert msg.count("it does not limit u_l and u_r to [0, 100] itself") == 1, msg
    assert carol["score"] == 90.0


def test_lab4_names_the_wrong_entry_and_never_the_expected_value(graded):
    dave = graded["lab4"]["dave_wrong_fe"]
    failed = _failed(dave)
    assert failed["equilibrium force F_e"] == "F_e has the wrong sign"
    assert "degrees for radians" in failed["b_ψ (eq. 4.14)"]
    assert failed["A_lat (eq. 4.10)"] == ("A_lat: entry (4, 1) is off by 2 to 10 times the bound "
                                          "(bound 0.5 % of the matrix's largest entry)")
    assert dave["score"] == 55.0
    assert graded["lab4"]["erin_raises"]["verdict"] == "no_submission"
    # a .m's gains.toml is never taken for answers
    assert graded["lab4"]["heidi_mathscript"]["verdict"] == "no_submission"


def test_the_reports_of_labs_1_4_validate_against_their_consumers_schemas(graded):
    for rubric in ("lab1", "lab2", "lab3-dynamics", "lab4"):
        report, junit = graded[rubric + ".paths"]
        validate(json.loads(report.read_text()), DOCS / "wblab-grade-1.schema.json")
        junit_valid(junit)


def test_gradescope_results_for_a_dynamics_submission_validate(tmp_path):
    out = tmp_path / "results.json"
    grade_ok(CLASS / "bob_underdamped", "--rubric", "lab3-dynamics", "-f", "gradescope", "-o", out,
             "--results-dir", tmp_path / "r")
    doc = json.loads(out.read_text())
    validate(doc, TESTS / "gradescope-results.schema.json")
    assert any("φ̇θ̇" in t.get("output", "") for t in doc["tests"])


def test_the_same_grades_with_any_jobs(tmp_path, graded):
    grade_ok(CLASS, "--rubric", "lab3-dynamics", "--jobs", "1", "--results-dir", tmp_path / "r1",
             "-f", "json", "-o", tmp_path / "one.json")
    one = students_of(tmp_path / "one.json")
    many = graded["lab3-dynamics"]
    for sid, s in one.items():
        assert (s["score"], s["verdict"]) == (many[sid]["score"], many[sid]["verdict"]), sid
        assert [c["message"] for c in s["checks"]] == [c["message"] for c in many[sid]["checks"]], sid


def test_simulate_flies_a_students_model_beside_the_reference(tmp_path):
    common = ("simulate", "--controller", "slc", "--theta-ref", "step:20@0.5", "--psi-ref", "step:40@0.5",
              "--duration", "4", "--json")
    good = run(*common, "--dynamics", CLASS / "alice_good" / "lab3" / "dynamics.py")
    assert good.exit_code == 0, good.stdout + good.stderr
    diff = json.loads(good.stdout)["your_model"]["largest_difference_deg"]
    assert max(diff.values()) < 1e-9, diff  # the same model: the same flight
    plot = tmp_path / "cmp.png"
    bad = run(*common, "--dynamics", CLASS / "bob_underdamped" / "lab3" / "dynamics.py", "--plot", plot)
    assert bad.exit_code == 0, bad.stdout + bad.stderr
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the guide's c₂ sign couples roll and pitch rates: small here, but not zero
    # the guide's c₂ sign acts where roll and pitch move together (the yaw step rolls the head)
    assert json.loads(bad.stdout)["your_model"]["largest_difference_deg"]["theta"] > 1e-3


def test_simulate_reports_a_students_model_that_raises_in_one_line(tmp_path):
    r = run("simulate", "--model", "simplified", "--x0", "60,0,0,0,0,0", "--duration", "1",
            "--dynamics", CLASS / "erin_raises" / "lab2" / "dynamics.py")
    assert r.exit_code == 2 and "Traceback" not in r.stderr + r.stdout
    assert "--dynamics" in r.stderr and "roll beyond 45 degrees" in r.stderr


def test_animate_draws_a_students_key_points(tmp_path):
    out = tmp_path / "pose.png"
    r = run("animate", "--phi", "30", "--theta", "20", "--psi", "40", "--out", out,
            "--kinematics", CLASS / "carol_saturates" / "lab1" / "kinematics.py")
    assert r.exit_code == 0, r.stdout + r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "largest distance from the reference's" in r.stdout and " 0 mm" not in r.stdout
    ok = run("animate", "--phi", "30", "--theta", "20", "--psi", "40", "--out", tmp_path / "a.png",
             "--kinematics", CLASS / "alice_good" / "lab1" / "kinematics.py")
    assert ok.exit_code == 0 and "largest distance from the reference's 0 mm" in ok.stdout, ok.stdout
    needs_out = run("animate", "--kinematics", CLASS / "alice_good" / "lab1" / "kinematics.py")
    assert needs_out.exit_code == 2 and "give --out" in needs_out.stderr


def test_a_students_model_gets_the_pwm_as_commanded_so_its_own_limits_show(tmp_path):
    """Lab 3's f limits the PWM itself (item 4): simulate must not clip it first."""
    ctl = tmp_path / "controller.py"
    ctl.write_text("class Controller:\n    def __init__(self, params, ts):\n        pass\n\n"
                   "    def update(self, t, state, ref):\n        return 120.0, 60.0\n")
    flown = {}
    for who in ("alice_good", "carol_saturates"):
        r = run("simulate", "--controller", ctl, "--duration", "1", "--json",
                "--dynamics", CLASS / who / "lab3" / "dynamics.py")
        assert r.exit_code == 0, r.stdout + r.stderr
        flown[who] = json.loads(r.stdout)["your_model"]["largest_difference_deg"]
    assert max(flown["alice_good"].values()) < 1e-9
    assert flown["carol_saturates"]["phi"] > 1.0  # 120 − 60 PWM of roll torque instead of 100 − 60


def test_a_group_grades_against_its_own_machine(tmp_path):
    """grade --params: the k_m from the group's balance test (and any parameter of its file) is
    the nominal machine: Lab 4's answers are then due at that machine's numbers, and the rubric
    hash changes, so --resume never mixes the two."""
    machine = tmp_path / "ours.toml"
    base = tmp_path / "base.toml"
    base.write_text("m1 = 0.95\n")  # a heavier head than Appendix A's 0.891 kg
    r = run("params", "--km-from-pwm", "52,52", "--params", base, "-o", machine)
    assert r.exit_code == 0, r.stdout + r.stderr
    alice = CLASS / "alice_good" / "lab4" / "answers.toml"
    grade_ok(alice, "--rubric", "lab4", "--results-dir", tmp_path / "a", "-f", "json", "-o", tmp_path / "a.json")
    grade_ok(alice, "--rubric", "lab4", "--params", machine, "--results-dir", tmp_path / "b",
             "-f", "json", "-o", tmp_path / "b.json")
    nominal, ours = (json.loads((tmp_path / f).read_text()) for f in ("a.json", "b.json"))
    assert nominal["students"][0]["score"] == 100.0
    failed = {c["name"] for c in ours["students"][0]["checks"] if not c["passed"]}
    assert "equilibrium force F_e" in failed  # Alice answered for Appendix A's m1
    assert nominal["rubric"]["hash"] != ours["rubric"]["hash"]
    lab3 = ROOT / "labs" / "lab3" / "controller.py"  # told the group's k_m, it holds their machine level
    grade_ok(lab3, "--rubric", "lab3", "--params", machine, "--results-dir", tmp_path / "c",
             "-f", "json", "-o", tmp_path / "c.json")
    assert json.loads((tmp_path / "c.json").read_text())["students"][0]["score"] == 50.0


def test_a_do_nothing_f_scores_nothing_and_gaming_the_flights_gains_nothing(tmp_path):
    """An f returning zeros never moves, so its "own energy" never changes and it clips nothing;
    the bundled rubrics' 0-point guards take those points away, and an f that returns zeros only
    where the energy flights fly (PWM 0, |φ| < 46°) loses them instead of gaining them."""
    zero = tmp_path / "zero"
    zero.mkdir()
    (zero / "dynamics.py").write_text("import numpy as np\n\ndef f(state, pwm, params):\n"
                                      "    return np.zeros(6)\n")
    lab2 = tmp_path / "zero2"
    lab2.mkdir()
    (lab2 / "dynamics.py").write_text("def f(state, force, torque, params):\n    return [0.0] * 6\n")
    guide = (CLASS / "bob_underdamped" / "lab3" / "dynamics.py").read_text()
    game = tmp_path / "game"
    game.mkdir()
    (game / "dynamics.py").write_text(guide.replace(
        "    P = params\n",
        "    P = params\n    if pwm[0] == 0 and pwm[1] == 0 and abs(state[0]) < 0.8:\n"
        "        return np.zeros(6)\n", 1))
    scores = {}
    for name, folder, rubric in (("zero", zero, "lab3-dynamics"), ("zero2", lab2, "lab2"),
                                 ("game", game, "lab3-dynamics"),
                                 ("bob", CLASS / "bob_underdamped" / "lab3", "lab3-dynamics")):
        out = tmp_path / f"{name}.json"
        grade_ok(folder, "--rubric", rubric, "--results-dir", tmp_path / f"r-{name}", "-f", "json", "-o", out)
        scores[name] = json.loads(out.read_text())["students"][0]["score"]
    assert scores["zero"] == scores["zero2"] == 0.0
    assert scores["game"] <= scores["bob"], scores


def _load(path: Path):
    """A bundled (trusted) student file, imported here for an independent route."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(f"m{abs(hash(str(path)))}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _namespace():
    import types

    from wblab.params import Params

    return types.SimpleNamespace(**Params().values())


def test_the_energy_drift_the_grader_prints_is_scipys(graded):
    """The grader's RK4 flights of Bob's own f (the guide's c₂ sign) against scipy's DOP853 flying
    the same f from the same starting states: the same largest relative drift of K + P."""
    import numpy as np
    from scipy.integrate import solve_ivp

    from wblab.dynamics import kinetic_energy, total_energy
    from wblab.grade.rubric import load_rubric
    from wblab.params import Params
    from wblab.rubrics import resolve

    p, ns = Params(), _namespace()
    bob = _load(CLASS / "bob_underdamped" / "lab3" / "dynamics.py")
    scen = load_rubric(resolve("lab3-dynamics")).scenario("free flights")
    worst = 0.0
    for x0 in scen.rows[:, :6]:
        sol = solve_ivp(lambda t, x: bob.f(x, (0.0, 0.0), ns), (0.0, scen.duration), x0,
                        method="DOP853", rtol=1e-12, atol=1e-12, t_eval=np.linspace(0, scen.duration, 101))
        scale = kinetic_energy(p, tuple(x0)) + abs(p.m1 * p.l1 - p.m2 * p.l2) * p.g
        e = [total_energy(p, tuple(x)) for x in sol.y.T]
        worst = max(worst, max(abs(v - e[0]) for v in e) / scale)
    check = next(c for c in graded["lab3-dynamics"]["bob_underdamped"]["checks"] if c["metric"] == "energy")
    measured = float(check["message"].split("relative drift ")[1].split()[0])  # as printed
    assert measured == pytest.approx(worst, rel=2e-3)
    alice = next(c for c in graded["lab3-dynamics"]["alice_good"]["checks"] if c["metric"] == "energy")
    assert alice["measured"] < 1e-6 and worst > 1e-3


def test_the_rotation_error_the_grader_prints_is_numpys(graded):
    """Bob rotates yaw first (Rx Ry Rz): the largest relative error Lab 1's rotation check prints,
    and the pose it names, recomputed with numpy from the guide's R = Rz(ψ)Ry(θ)Rx(φ) at the
    rubric's own samples, relative to the largest body point."""
    import math

    import numpy as np

    from wblab.grade.rubric import load_rubric
    from wblab.rubrics import resolve

    def R(phi, theta, psi):
        cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                  math.cos(psi), math.sin(psi))
        rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]])
        ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
        rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
        return rz @ ry @ rx

    bob = _load(CLASS / "bob_underdamped" / "lab1" / "kinematics.py")
    scen = load_rubric(resolve("lab1")).scenario("random poses")
    pts = np.asarray(scen.points, dtype=float)
    err = np.array([np.max(np.abs(np.asarray(bob.rotate(pts.copy(), *a)) - R(*a) @ pts))
                    for a in scen.rows[:, :3]]) / np.max(np.linalg.norm(pts, axis=0))
    message = _failed(graded["lab1"]["bob_underdamped"])["rotation R = Rz(ψ)Ry(θ)Rx(φ)"]
    printed = float(message.split("largest relative error ")[1].split()[0])
    assert printed == pytest.approx(err.max(), rel=2e-3)  # printed to 3 digits
    phi, theta, psi = np.degrees(scen.rows[int(np.argmax(err)), :3])
    assert f"(φ, θ, ψ) = ({phi:.4g}°, {theta:.4g}°, {psi:.4g}°)" in message


def test_the_key_point_distance_animate_prints_is_numpys(tmp_path):
    """Carol converts radians to radians again: her points are the guide's rotation at the angles
    × π/180, computed here with numpy from the guide's matrices."""
    import math
    import re

    import numpy as np

    from wblab.params import Params

    p = Params()
    r = run("animate", "--phi", "30", "--theta", "20", "--psi", "40", "--out", tmp_path / "c.png",
            "--kinematics", CLASS / "carol_saturates" / "lab1" / "kinematics.py")
    printed = float(re.search(r"reference's ([\d.]+) mm", r.stdout).group(1))

    def R(phi, theta, psi):
        cf, sf, ct, st, cp, sp = (math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta),
                                  math.cos(psi), math.sin(psi))
        rz = np.array([[cp, -sp, 0], [sp, cp, 0], [0, 0, 1]])
        ry = np.array([[ct, 0, st], [0, 1, 0], [-st, 0, ct]])
        rx = np.array([[1, 0, 0], [0, cf, -sf], [0, sf, cf]])
        return rz @ ry @ rx

    body = np.array([[p.l1, p.l1, p.l1, -p.l2], [0, -p.d, p.d, 0], [0, 0, 0, 0]])
    angles = np.radians([30.0, 20.0, 40.0])
    d = np.linalg.norm(R(*angles) @ body - R(*np.radians(angles)) @ body, axis=0)
    assert printed == pytest.approx(1000 * d.max(), rel=2e-3)  # printed to 3 digits
    assert "left_rotor" in r.stdout and int(np.argmax(d)) == 1


def test_the_difference_simulate_prints_is_scipys(tmp_path):
    """simulate --dynamics flies Carol's unclipped f under a controller that commands (120, 60):
    scipy's DOP853 flying her f and the reference's, with the same held commands, gives the same
    largest roll difference."""
    import numpy as np
    from scipy.integrate import solve_ivp

    from wblab.grade.models import reference as ref
    from wblab.params import Params

    ctl = tmp_path / "controller.py"
    ctl.write_text("class Controller:\n    def __init__(self, params, ts):\n        pass\n\n"
                   "    def update(self, t, state, ref):\n        return 120.0, 60.0\n")
    r = run("simulate", "--controller", ctl, "--duration", "0.5", "--no-stops", "--json",
            "--dynamics", CLASS / "carol_saturates" / "lab3" / "dynamics.py")
    assert r.exit_code == 0, r.stdout + r.stderr
    printed = json.loads(r.stdout)["your_model"]["largest_difference_deg"]["phi"]
    carol, p, ns = _load(CLASS / "carol_saturates" / "lab3" / "dynamics.py"), Params(), _namespace()
    t = np.linspace(0.0, 0.5, 51)
    kw = dict(method="DOP853", rtol=1e-11, atol=1e-11, t_eval=t)
    theirs = solve_ivp(lambda _, x: carol.f(x, (120.0, 60.0), ns), (0, 0.5), np.zeros(6), **kw).y
    ours = solve_ivp(lambda _, x: ref.f_full(x, (120.0, 60.0), p), (0, 0.5), np.zeros(6), **kw).y
    assert printed == pytest.approx(np.degrees(np.max(np.abs(theirs[0] - ours[0]))), rel=1e-4)
