"""k_m from Lab 3's balance test (guide §3.3): the formula, the parameter file it writes, and that
file flown by ``simulate`` like any other ``--params``."""

import dataclasses
import math
import tomllib

import pytest
from cli_helpers import assert_one_line_error, run
from hypothesis import assume, given
from hypothesis import strategies as st

from wblab.dynamics import accelerations_full
from wblab.errors import WblabError
from wblab.params import APPENDIX_A, Params, km_from_balance, load_params, params_toml

PWM = st.floats(0.0, 100.0)


def test_appendix_a_balances_at_pwm_e():
    """Appendix A: k_m = 0.0546 holds level at PWM_e = 47.83 per motor, so the balance test at
    47.83 each gives k_m back (to the 4 digits PWM_e is quoted with)."""
    assert km_from_balance(Params(), 47.83, 47.83) == pytest.approx(0.0546, rel=2e-4)
    p = Params()
    assert km_from_balance(p, p.pwm_e(), p.pwm_e()) == pytest.approx(p.km, rel=1e-12)


@given(PWM, PWM, st.floats(0.8, 1.5), st.floats(0.5, 1.2))
def test_the_plant_with_that_km_holds_level_at_the_balance_pwm(u_l, u_r, m1_scale, l2_scale):
    """Independent route: the full plant (eq. 3.3) flying the computed k_m at the balance PWM has
    no pitch acceleration at level, whatever the split between the motors."""
    assume(u_l + u_r >= 1.0)  # a discarded example, not one that passes without checking
    base = Params().with_overrides(m1=APPENDIX_A["m1"] * m1_scale, l2=APPENDIX_A["l2"] * l2_scale)
    km = km_from_balance(base, u_l, u_r)
    _, ddtheta, _ = accelerations_full(base, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), km * u_l, km * u_r)
    assert ddtheta == pytest.approx(0.0, abs=1e-9)


@given(st.one_of(st.floats(), st.integers(), st.booleans()), st.one_of(st.floats(), st.integers()))
def test_any_pair_is_a_km_or_a_wblab_error(u_l, u_r):
    try:
        km = km_from_balance(Params(), u_l, u_r)
    except WblabError as exc:
        assert "\n" not in str(exc)
    else:
        assert 0 <= u_l <= 100 and 0 <= u_r <= 100 and math.isfinite(km) and km > 0


def test_params_toml_round_trips_every_field(tmp_path):
    """A name that needs escaping, every Appendix A value changed, stops typed in degrees: what
    ``params_toml`` writes, ``load_params`` reads back equal."""
    src = tmp_path / "moe.toml"
    src.write_text('name = "Moe \\"the\\" bird\\t#2"\n'
                   + "".join(f"{k} = {v * 1.01!r}\n" for k, v in APPENDIX_A.items())
                   + "[stops]\ntheta = [-49.9, 35.3]\nphi = [-12.7, 45.0]\n")
    p = load_params(src)
    out = tmp_path / "copy.toml"
    out.write_text(params_toml(p, header=("a header\nover two lines",), notes={"km": "a note"}))
    q = load_params(out)
    assert q == p and q.stop_theta == p.stop_theta and q.name == p.name


def test_cli_writes_a_params_file_with_the_measured_km(tmp_path):
    """The printed k_m is the file's; every other value is the base file's; the comment names the
    PWM pair it came from."""
    base = tmp_path / "moe.toml"
    base.write_text('name = "Moe"\nm2 = 0.95\nJx = 0.005\n[stops]\ntheta = [-40, 60]\n')
    out = tmp_path / "moe-km.toml"
    r = run("params", "--km-from-pwm", "45.5,48.25", "--params", base, "-o", out)
    assert r.exit_code == 0, r.stdout + r.stderr
    b = load_params(base)
    km = (b.m1 * b.l1 - b.m2 * b.l2) * b.g / (b.l1 * (45.5 + 48.25))
    assert f"k_m = {km:.6g} N/PWM" in " ".join(r.stdout.split())
    got = load_params(out)
    assert got.km == pytest.approx(km, rel=1e-15)
    assert got == dataclasses.replace(b, km=got.km, name="Moe, k_m from the balance test")
    text = out.read_text()
    assert "u_l = 45.5, u_r = 48.25" in text and "§3.3" in text
    # every parameter is written, not only the ones that differ from Appendix A
    assert set(tomllib.loads(text)) == set(APPENDIX_A) | {"name", "stops"}


def test_default_file_and_simulate_flies_it(tmp_path, monkeypatch):
    """Without -o the file is params.toml (as --help says), and ``simulate --params`` flies it: the
    open-loop autopilot holds level at F_e/(2 k_m) per motor, which is the balance PWM itself."""
    monkeypatch.chdir(tmp_path)
    assert "params.toml" in " ".join(run("params", "--help").stdout.split())
    assert run("params", "--km-from-pwm", "40,40").exit_code == 0
    assert load_params(tmp_path / "params.toml").pwm_e() == pytest.approx(40.0, rel=1e-12)
    r = run("simulate", "--params", "params.toml", "--duration", "1")
    assert r.exit_code == 0, r.stdout + r.stderr
    assert "mean PWM (u_l, u_r) = (40.00, 40.00)" in r.stdout
    lin = run("linearize", "--params", "params.toml", "--json")
    assert lin.exit_code == 0 and '"F_e"' in lin.stdout


def test_existing_file_is_kept_unless_force(tmp_path):
    out = tmp_path / "p.toml"
    out.write_text("km = 0.05\n")
    r = run("params", "--km-from-pwm", "47.83,47.83", "-o", out)
    assert_one_line_error(r, str(out), "already exists", "--force")
    assert out.read_text() == "km = 0.05\n"
    assert run("params", "--km-from-pwm", "50,50", "-o", out, "--force").exit_code == 0
    assert load_params(out).km == pytest.approx(km_from_balance(Params(), 50, 50))


def test_dash_prints_the_file_and_nothing_else(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where a default params.toml would land: the check below sees it
    r = run("params", "--km-from-pwm", "50,50", "-o", "-")
    assert r.exit_code == 0
    assert tomllib.loads(r.stdout)["km"] == km_from_balance(Params(), 50, 50)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("pair, needle", [
    ("47.83", "expected 2 comma-separated numbers"),
    ("1,2,3", "expected 2 comma-separated numbers"),
    ("fast,47", "'fast' is not a number"),
    ("-1,50", "u_l = -1 is outside the PWM range [0, 100]"),
    ("50,100.5", "u_r = 100.5 is outside the PWM range [0, 100]"),
    ("0,0", "u_l + u_r must be positive"),
    ("nan,50", "'nan' is not finite"),
    ("50,1e999", "'1e999' is not finite"),
])
def test_bad_pairs_are_one_line(tmp_path, pair, needle):
    out = tmp_path / "p.toml"
    assert_one_line_error(run("params", "--km-from-pwm", pair, "-o", out), "--km-from-pwm", needle)
    assert not out.exists()


def test_out_without_km_is_an_error(tmp_path):
    assert_one_line_error(run("params", "-o", tmp_path / "p.toml"), "only with --km-from-pwm")
    assert_one_line_error(run("params", "--force"), "only with --km-from-pwm")
