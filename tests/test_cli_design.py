"""End-to-end runs of ``design pd|slc|pid`` and the gains file into ``simulate``."""

import json

import pytest
from cli_helpers import assert_one_line_error, run

KEYS = ("kp_theta", "kd_theta", "kp_phi", "kd_phi", "kp_psi", "kd_psi", "wn_theta", "wn_phi",
        "wn_psi", "tr_theta", "tr_phi", "tr_psi", "separation")


@pytest.mark.parametrize("cmd", ["pd", "slc", "pid"])
def test_json_has_the_documented_keys(cmd):
    r = run("design", cmd, "--json")
    assert r.exit_code == 0, r.stderr
    j = json.loads(r.stdout)
    for k in KEYS:
        assert isinstance(j[k], float), k
    if cmd == "pid":
        assert j["ki_theta"] > 0 and j["ki_psi"] > 0
        assert len(j["poles_theta"]) == 3 and all(len(pair) == 2 for pair in j["poles_theta"])


def test_slc_flags_change_the_design():
    a = json.loads(run("design", "slc", "--json").stdout)
    b = json.loads(run("design", "slc", "--zeta-phi", "0.9", "--a-theta", "15", "--json").stdout)
    assert b["kp_theta"] == pytest.approx(2 * a["kp_theta"])
    assert b["kd_phi"] == pytest.approx(a["kd_phi"] * 0.9 / 0.707)
    e = json.loads(run("design", "slc", "--limits", "exact", "--json").stdout)
    assert e["tau_max"] < a["tau_max"]


def test_pd_loops_and_tables():
    r = run("design", "pd", "--wn", "3", "--zeta", "0.8")
    assert r.exit_code == 0 and "poles" in r.stdout and "characteristic polynomial" in r.stdout
    j = json.loads(run("design", "pd", "--loop", "roll", "--wn", "15", "--json").stdout)
    assert j["kp_phi"] == pytest.approx(15**2 * 0.0047)


def test_gains_file_round_trip_into_simulate(tmp_path):
    g = tmp_path / "gains.toml"
    r = run("design", "pid", "--ki-theta", "0.5", "--ki-psi", "0.02", "--out", g)
    assert r.exit_code == 0 and g.exists()
    text = g.read_text()
    assert "ki_theta = 0.5" in text and "[design]" in text
    r = run("simulate", "--controller", "pid", "--gains", g, "--theta-ref", "step:20@1",
            "--duration", "8", "--json")
    j = json.loads(r.stdout)
    assert j["final_deg"][1] == pytest.approx(20, abs=0.5)
    step = j["steps"]["theta"][0]
    assert step["rise_time"] is not None
    assert step["step"] == pytest.approx(20.0) and step["r"] == pytest.approx(20.0)  # degrees
    assert step["angle_unit"] == "deg"


def test_pid_plot(tmp_path):
    png = tmp_path / "rl.png"
    assert run("design", "pid", "--plot", png).exit_code == 0
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20_000


def test_verify_reports_four_columns():
    r = run("design", "slc", "--verify", "--json")
    assert r.exit_code == 0
    (pitch, yaw) = json.loads(r.stdout)["verify"]
    for row in (pitch, yaw):
        assert set(row) >= {"predicted", "linear", "cascade", "nonlinear"}
    assert "linear cascade" in run("design", "slc", "--verify").stdout


@pytest.mark.parametrize(
    "args, needle",
    [
        (["design", "pd", "--zeta", "0"], "--zeta"),
        (["design", "pd", "--wn", "-2"], "--wn"),
        (["design", "pd", "--wn", "2", "--tr", "1"], "choose one"),
        (["design", "pd", "--tr", "0.1"], "unreachable"),
        (["design", "pd", "--loop", "roll2"], "--loop"),
        (["design", "slc", "--a-theta", "0"], "--a-theta"),
        (["design", "slc", "--zeta-psi", "-1"], "--zeta-psi"),
        (["design", "slc", "--a-phi", "95"], "unreachable"),
        (["design", "slc", "--limits", "loose"], "--limits"),
        (["design", "pid", "--zeta-floor", "0.8"], "unreachable"),
        (["design", "pid", "--ki-theta", "-1"], "--ki-theta"),
    ],
)
def test_bad_design_input(args, needle):
    assert_one_line_error(run(*args), needle)


@pytest.mark.parametrize(
    "text, needle",
    [
        ("[gains]\nkp_theta = 1\n", "missing gain"),
        ("[gains]\nkp_theta = 1\nkd_theta = 1\nkp_phi = 1\nkd_phi = 1\nkp_psi = 1\nkd_psi = 1\nkq = 2\n",
         "unknown gain 'kq'"),
        ("[gain]\n", "unknown table"),
        ("kp_theta = 1\n", "unknown key 'kp_theta'"),
        ("[gains]\nkp_theta = 'x'\n", "finite number"),
    ],
)
def test_bad_gains_files(tmp_path, text, needle):
    g = tmp_path / "g.toml"
    g.write_text(text)
    assert_one_line_error(run("simulate", "--controller", "pid", "--gains", g), needle)


def test_gains_only_for_reference_controllers(tmp_path):
    g = tmp_path / "g.toml"
    g.write_text("[gains]\n")
    assert_one_line_error(run("simulate", "--controller", "open-loop", "--gains", g), "--gains")


def test_an_unstable_integrator_is_called_unstable():
    r = run("design", "pid", "--ki-theta", "100")
    assert r.exit_code == 0 and "pitch loop is unstable" in " ".join(r.stdout.split())
    j = json.loads(run("design", "pid", "--ki-theta", "100", "--json").stdout)
    assert j["stable_theta"] is False and j["stable_psi"] is True


def test_pid_prints_the_integrators_tail_and_takes_a_settling_bound(tmp_path):
    r = run("design", "pid")
    assert r.exit_code == 0, r.stderr
    assert "2 % settling 7.93 s" in r.stdout and "time constant 6.71 s" in r.stdout
    j = json.loads(run("design", "pid", "--json").stdout)
    assert j["overshoot_pid_theta"] <= 10.0 and j["settling_pid_theta"] == pytest.approx(7.9267, abs=1e-3)
    assert j["slow_pole_theta"] == pytest.approx(-0.14894, abs=1e-4)
    fast = json.loads(run("design", "pid", "--max-settling", "6", "--json").stdout)
    assert fast["settling_pid_theta"] <= 6.0 and fast["ki_theta"] < j["ki_theta"]
    assert "settling time ≤ 6 s" in fast["criterion_theta"]
    g = tmp_path / "g.toml"
    assert run("design", "pid", "--max-settling", "6", "--out", g).exit_code == 0
    assert "max_settling = 6.0" in g.read_text()
    assert_one_line_error(run("design", "pid", "--max-settling", "0.01"), "--max-settling", "unreachable")
    assert_one_line_error(run("design", "pid", "--max-settling", "-1"), "--max-settling")


def test_verify_calls_an_unstable_design_model_unstable():
    """k_I,θ = 60 is past eq. 7.1's jω crossing: the prediction and the design model's run are
    'unstable', not 'not reached' and a 'measured' overshoot of a diverging run; the controller
    flown (dirty derivative) is stable there and keeps its numbers."""
    r = run("design", "pid", "--ki-theta", "60", "--verify")
    assert r.exit_code == 0, r.stdout
    rows = [ln for ln in r.stdout.splitlines() if ln.startswith("│") and "step:" in ln]
    pitch, yaw = [ln for ln in rows if "pitch" in ln], [ln for ln in rows if "yaw" in ln]
    assert len(pitch) == 2 and all(ln.count("unstable") == 2 for ln in pitch)
    assert all(any(ch.isdigit() for ch in ln.split("unstable")[-1]) for ln in pitch)
    assert yaw and not any("unstable" in ln for ln in yaw)
    j = json.loads(run("design", "pid", "--ki-theta", "60", "--verify", "--json").stdout)
    assert [v["design_stable"] for v in j["verify"]] == [False, True]


def test_verify_calls_an_unstable_cascade_unstable():
    """k_I,ψ = 1.7 is past the flown yaw cascade's own crossing (≈ 1.653: dirty derivative and
    roll loop; lab7.md) as well as eq. 7.2's (1.609); 1.63 is past eq. 7.2's only."""
    for ki, cascade in (("1.7", False), ("1.63", True)):
        j = json.loads(run("design", "pid", "--ki-psi", ki, "--verify", "--json").stdout)
        yaw = [v for v in j["verify"] if v["loop"] == "yaw"]
        assert yaw and all(v["design_stable"] is False and v["cascade_stable"] is cascade for v in yaw)
    rows = [ln for ln in run("design", "pid", "--ki-psi", "1.7", "--verify").stdout.splitlines()
            if ln.startswith("│") and "yaw" in ln and "step:" in ln]
    assert rows and all(ln.count("unstable") == 3 for ln in rows)


@pytest.mark.parametrize("cmd", ["slc", "pid"])
def test_a_design_imports_no_scipy_control_or_matplotlib(cmd):
    """The design commands compute with closed forms, numpy and wblab.roots so they start fast
    (issue 15): running one must not import scipy, python-control or matplotlib."""
    import subprocess
    import sys

    code = (f"import sys; sys.argv = ['wblab', 'design', {cmd!r}]\n"
            "from wblab.cli.app import main\n"
            "try:\n    main()\nexcept SystemExit as e:\n    assert not e.code, e.code\n"
            "print('HEAVY', sorted(m for m in ('scipy', 'control', 'matplotlib') if m in sys.modules),"
            " file=sys.stderr)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "k_" in out.stdout  # it printed its design
    assert "HEAVY []" in out.stderr, out.stderr
