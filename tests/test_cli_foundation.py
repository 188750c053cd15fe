"""End-to-end runs of params, simulate and linearize, and their bad-input behaviour."""

import csv
import json
import math
import subprocess
import sys

import pytest
from cli_helpers import assert_one_line_error, run, run_process

from wblab.trajectory import CSV_HEADER


def test_help_imports_no_heavy_library():
    code = ("import sys, wblab.cli.app; wblab.cli.app.app; "  # the whole application, every command
            "print([m for m in ('numpy', 'scipy', 'control', 'matplotlib') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
    r = run_process("--help")
    assert r.returncode == 0 and "simulate" in r.stdout


def test_each_command_is_registered_by_the_module_the_lazy_app_imports():
    """``wblab X`` imports X's module alone; the map that says which module that is must be the
    modules' own registrations, every command in it, none twice."""
    import importlib

    import typer

    from wblab.cli import app as cli

    seen: dict[str, str] = {}
    for module in cli.MODULES:
        t = typer.Typer()
        importlib.import_module(f"wblab.cli.{module}").register(t)
        names = [c.name for c in t.registered_commands] + [g.name for g in t.registered_groups]
        for name in names:
            assert name not in seen, f"{name} registered by {seen.get(name)} and {module}"
            seen[name] = module
    assert seen == cli.COMMAND_MODULE
    assert cli.command_of(["--debug", "design", "slc"]) == "design"
    assert cli.command_of(["--help"]) is None and cli.command_of(["dessign"]) is None
    assert cli.command_of([]) is None and cli.command_of(["--version"]) is None


def test_a_command_imports_its_own_module_only_and_prints_what_the_whole_app_prints():
    code = ("import sys; sys.argv = ['wblab', 'design', 'slc', '--json']\n"
            "from wblab.cli.app import main, MODULES\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print('LOADED', sorted(m for m in MODULES if 'wblab.cli.' + m in sys.modules), file=sys.stderr)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**__import__("os").environ, "COLUMNS": "100"})
    # design_cmd uses params_cmd's help text; nothing else of the CLI is imported
    assert "LOADED ['design_cmd', 'params_cmd']" in out.stderr, out.stderr
    whole = run("design", "slc", "--json")
    assert whole.exit_code == 0 and "kp_theta" in out.stdout
    assert json.loads(out.stdout) == json.loads(whole.stdout)


def test_params_table_and_json():
    r = run("params")
    assert r.exit_code == 0 and "5.223" in r.stdout and "47.83" in r.stdout
    j = json.loads(run("params", "--json").stdout)
    for k in ("g", "l1", "l2", "m1", "m2", "d", "h", "r", "Jx", "Jy", "Jz", "km", "sigma_gyro",
              "sigma_pixel", "F_e", "pwm_e", "b_theta", "b_phi", "b_psi"):
        assert k in j
    assert j["F_e"] == pytest.approx(5.223, abs=1e-3) and j["b_psi"] == pytest.approx(5.993, abs=1e-3)


def test_params_override(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("km = 0.06\n")
    j = json.loads(run("params", "--params", f, "--json").stdout)
    assert j["km"] == 0.06 and j["pwm_e"] == pytest.approx(j["F_e"] / 0.12)


def test_simulate_open_loop_writes_csv_and_plot(tmp_path):
    out, png = tmp_path / "run.csv", tmp_path / "run.png"
    r = run("simulate", "--controller", "open-loop", "--duration", "2", "--out", out, "--plot", png)
    assert r.exit_code == 0, r.stdout + r.stderr
    assert "clipped in 0.0 %" in r.stdout
    rows = list(csv.reader(out.open()))
    assert tuple(rows[0]) == CSV_HEADER and len(rows) == 1 + 201
    assert float(rows[-1][0]) == pytest.approx(2.0)
    assert abs(float(rows[-1][2])) < 1e-12  # still level
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_simulate_json_summary_and_simplified_model():
    j = json.loads(run("simulate", "--controller", "none", "--model", "simplified",
                       "--x0", "20,0,30,0,0,0", "--duration", "1", "--json").stdout)
    assert j["model"] == "simplified"
    # Lab 2's initial condition with zero force: the model has θ̈ = 0, roll and yaw stay put.
    assert j["final_deg"][:3] == pytest.approx([20, 0, 30], abs=1e-9)


def test_simulate_student_controller(tmp_path):
    f = tmp_path / "controller.py"
    f.write_text(
        "class Controller:\n"
        "    def __init__(self, params, ts):\n"
        "        self.u = (params.m1 * params.l1 - params.m2 * params.l2) * params.g / params.l1 / (2 * params.km)\n"
        "    def update(self, t, state, ref):\n"
        "        return self.u, self.u\n"
    )
    j = json.loads(run("simulate", "--controller", tmp_path, "--duration", "1", "--json").stdout)
    assert max(j["max_abs_deg"]) < 1e-9


BAD_CONTROLLERS = {
    "syntax": ("class Controller(:\n", "syntax error"),
    "missing": ("x = 1\n", "defines no class 'Controller'"),
    "raises": ("class Controller:\n def __init__(s, p, ts): pass\n def update(s, t, x, r): raise ValueError('boom')\n",
               "ValueError: boom"),
    "nan": ("class Controller:\n def __init__(s, p, ts): pass\n def update(s, t, x, r): return float('nan'), 0\n",
            "non-finite"),
    "one": ("class Controller:\n def __init__(s, p, ts): pass\n def update(s, t, x, r): return 5\n",
            "must return two numbers"),
}


@pytest.mark.parametrize("kind", sorted(BAD_CONTROLLERS))
def test_bad_controller_files(tmp_path, kind):
    src, needle = BAD_CONTROLLERS[kind]
    f = tmp_path / "controller.py"
    f.write_text(src)
    assert_one_line_error(run("simulate", "--controller", f, "--duration", "0.5"), needle)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["simulate", "--x0", "1,2,3"], "--x0"),
        (["simulate", "--x0", "1,2,3,a,5,6"], "--x0"),
        (["simulate", "--theta-ref", "square:15"], "--theta-ref"),
        (["simulate", "--model", "linear"], "--model"),
        (["simulate", "--duration", "-1"], "--duration"),
        (["simulate", "--ts", "0"], "--ts"),
        (["simulate", "--controller", "nosuch"], "--controller"),
        (["simulate", "--params", "/no/such.toml"], "not found"),
        (["params", "--params", "/no/such.toml"], "not found"),
        (["linearize", "--theta-e", "95"], "--theta-e"),
    ],
)
def test_bad_flags(args, needle):
    assert_one_line_error(run(*args), needle)


def test_bad_input_in_a_real_process_exits_2_without_traceback():
    r = run_process("simulate", "--x0", "1,2")
    assert_one_line_error(r, "--x0")


def test_linearize_json_matches_design_models():
    j = json.loads(run("linearize", "--json").stdout)
    for k in ("A_lon", "B_lon", "C_lon", "A_lat", "B_lat", "C_lat", "F_e", "A_full", "B_full"):
        assert k in j
    assert j["max_difference"] < 1e-6
    assert j["B_full"][4][0] == pytest.approx(j["B_lon"][1][0], rel=1e-6)
    assert j["A_full"][5][0] == pytest.approx(j["A_lat"][3][0], rel=1e-6)
    tf = j["transfer_functions"]["theta/F_tilde"]
    assert tf["den"] == pytest.approx([1, 0, 0], abs=1e-9) and tf["num"][-1] == pytest.approx(1.1517, abs=1e-4)


def test_linearize_away_from_level():
    r = run("linearize", "--theta-e", "20")
    assert r.exit_code == 0 and "θ = 0" in r.stdout
    j = json.loads(run("linearize", "--theta-e", "20", "--json").stdout)
    assert j["F_e"] == pytest.approx(5.223 * math.cos(math.radians(20)), abs=1e-3)
    assert j["A_full"][4][1] == pytest.approx(j["A_lon"][1][0], rel=1e-6)


def test_student_controllers_get_the_same_params_as_in_the_grader(tmp_path):
    """simulate hands a student's Controller the Appendix A names only, as the sandbox does."""
    f = tmp_path / "controller.py"
    f.write_text(
        "class Controller:\n"
        "    def __init__(self, params, ts):\n"
        "        self.b = params.b_theta\n"
        "    def update(self, t, state, ref):\n"
        "        return 50, 50\n")
    assert_one_line_error(run("simulate", "--controller", f, "--duration", "0.1"), "b_theta")


def test_signal_syntax_reads_right_in_help():
    out = run("simulate", "--help").stdout
    assert "square:AMP:HZ" in " ".join(out.split()) and "\U0001f170" not in out  # no 🅰 emoji


def test_sensor_noise_is_seeded(tmp_path):
    def final(*extra):
        return json.loads(run("simulate", "--controller", "pid", "--theta-ref", "step:10@0.5",
                              "--duration", "2", "--json", *extra).stdout)["final_deg"]

    a, b = final("--noise", "0.1,1", "--seed", "3"), final("--noise", "0.1,1", "--seed", "3")
    c, clean = final("--noise", "0.1,1", "--seed", "4"), final()
    assert a == b and a != c and a != clean
    assert_one_line_error(run("simulate", "--noise", "0.1"), "--noise")
    assert_one_line_error(run("simulate", "--noise", "-1,0"), "--noise")


def test_a_controller_may_import_a_helper_beside_it(tmp_path):
    (tmp_path / "helpers.py").write_text("def fe(p):\n    return (p.m1*p.l1 - p.m2*p.l2)*p.g/p.l1\n")
    (tmp_path / "controller.py").write_text(
        "from helpers import fe\nclass Controller:\n"
        "    def __init__(self, p, ts): self.u = fe(p) / (2 * p.km)\n"
        "    def update(self, t, s, r): return self.u, self.u\n")
    j = json.loads(run("simulate", "--controller", tmp_path, "--duration", "1", "--json").stdout)
    assert max(j["max_abs_deg"]) < 1e-9


def test_a_mathscript_folder_flies_with_its_gains(tmp_path):
    from pathlib import Path

    src = Path(__file__).resolve().parents[1] / "submissions" / "heidi_mathscript"
    r = run("simulate", "--controller", src, "--theta-ref", "step:20@1", "--duration", "6", "--json")
    assert r.exit_code == 0 and "warning" not in r.stderr
    assert json.loads(r.stdout)["final_deg"][1] == pytest.approx(20, abs=0.5)


@pytest.mark.parametrize("args, needle", [(["simulate", "--duraton", "5"], "--duraton"),
                                          (["animate", "--phi", "abc"], "--phi"),
                                          (["design", "pd", "--zeta"], "--zeta")])
def test_usage_errors_are_one_line_too(args, needle):
    assert_one_line_error(run_process(*args), needle)


def test_simulate_flies_the_machine_every_rubric_flies(tmp_path):
    """Issue 12: simulate's default plant has the stops every bundled rubric flies (one
    definition, params.MACHINE_STOPS_DEG), so a controller that lets the head fall lies on the
    table at -49.9°, as in the grader; --no-stops lifts them and the head swings through."""
    from pathlib import Path

    from wblab.grade.rubric import load_rubric
    from wblab.params import MACHINE_STOPS_DEG

    lo, hi = MACHINE_STOPS_DEG["theta"]
    flown = 0
    for path in sorted((Path(__file__).resolve().parents[1] / "rubrics").glob("*.toml")):
        rubric = load_rubric(path)
        if rubric.grades_models:  # labs 1–4 call functions at sampled inputs: nothing flies
            continue
        for s in rubric.scenarios:
            assert s.plant.stop_theta == pytest.approx((math.radians(lo), math.radians(hi))), path
            flown += 1
    assert flown, "no bundled rubric flies a scenario: the check above checked nothing"
    fall = ("simulate", "--controller", "none", "--theta-ref", "step:20@1", "--duration", "3", "--json")
    j = json.loads(run(*fall).stdout)
    assert j["final_deg"][1] == pytest.approx(lo, abs=1e-9)
    assert j["max_abs_deg"][1] == pytest.approx(-lo, abs=1e-9)
    free = run(*fall, "--no-stops")
    assert free.exit_code == 0 and json.loads(free.stdout)["max_abs_deg"][1] > 90
    table = run(*fall[:-1])
    assert "went past 85°" not in table.stdout  # it never did: it lies on the table
    assert "went past 85°" in run(*fall[:-1], "--no-stops").stdout
    # A parameter file's own [stops] are its machine's.
    f = tmp_path / "p.toml"
    f.write_text("[stops]\ntheta = [-30, 40]\n")
    j = json.loads(run(*fall, "--params", f).stdout)
    assert j["final_deg"][1] == pytest.approx(-30, abs=1e-9)


def test_rubric_stops_default_to_the_machine_and_an_empty_table_frees_them(tmp_path):
    from wblab.grade.rubric import load_rubric

    text = ('[rubric]\nname = "t"\nlab = 6\n{stops}[[scenario]]\nname = "s"\nduration = 2.0\n'
            'theta_ref = "step:10@1"\n[[check]]\nname = "c"\nscenario = "s"\n'
            'metric = "rise_time"\nmax = 1.0\npoints = 1\n')
    f = tmp_path / "r.toml"
    f.write_text(text.format(stops=""))
    assert load_rubric(f).scenarios[0].plant.stop_theta is not None
    f.write_text(text.format(stops="stops = {}\n"))
    assert load_rubric(f).scenarios[0].plant.stop_theta is None


@pytest.mark.parametrize("args, needles", [
    (["--theta-ref", "step:300@1"], ["--theta-ref step:300@1", "θ = 300°", "[-49.9°, 89°]", "--no-stops"]),
    (["--theta-ref", "square:60:0.1"], ["--theta-ref square:60:0.1", "θ = -60°", "[-49.9°, 89°]"]),
    (["--theta-ref", "step:300@1", "--no-stops"], ["--theta-ref step:300@1", "θ = 300°", "(-90°, 90°)"]),
    (["--theta-ref", "step:90@1", "--no-stops"], ["θ = 90°", "(-90°, 90°)"]),
])
def test_simulate_refuses_a_pitch_the_machine_cannot_reach(args, needles):
    assert_one_line_error(run("simulate", "--controller", "pd", "--duration", "2", *args), *needles)


def test_simulate_flies_a_reference_at_the_edge_of_the_stops():
    r = run("simulate", "--controller", "pd", "--theta-ref", "step:-49.9@1", "--duration", "2", "--json")
    assert r.exit_code == 0, r.stderr
