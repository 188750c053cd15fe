"""Lab 4's answers file: the reference values against independent routes, reading hostile files,
scoring, the template, and ``wblab answers template|check`` end to end."""

import json
import math
import re

import numpy as np
import pytest
from cli_helpers import assert_one_line_error, run
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from wblab.grade.models.answers import (ANSWER_KEYS, ANSWERED, MAX_BYTES, PROBLEM, UNANSWERED,
                                        read_answers, reference_answers, score_answer,
                                        template_text)
from wblab.params import Params
from wblab.toml_text import toml_string

THETAS_DEG = (-20.0, 0.0, 10.0, 35.0)


# --- the reference values ------------------------------------------------------------------------

def test_reference_at_level_is_params_derived_quantities():
    p = Params()
    ref = reference_answers(p, 0.0)
    assert ref["F_e"] == p.F_e() and ref["b_theta"] == p.b_theta
    assert ref["b_phi"] == p.b_phi and ref["b_psi"] == p.b_psi
    assert set(ref) == set(ANSWER_KEYS)
    for name, key in ANSWER_KEYS.items():
        assert np.shape(ref[name]) == key.shape


@pytest.mark.parametrize("theta_e_deg", THETAS_DEG)
def test_reference_is_what_linearize_json_prints(theta_e_deg):
    r = run("linearize", "--json", "--theta-e", str(theta_e_deg))
    assert r.exit_code == 0, r.stderr
    printed = json.loads(r.stdout)
    ref = reference_answers(Params(), math.radians(theta_e_deg))
    assert ref["F_e"] == printed["F_e"]
    for name in ("A_lon", "B_lon", "A_lat", "B_lat"):
        assert ref[name].tolist() == printed[name], name
    assert ref["b_theta"] == printed["B_lon"][1][0]
    assert ref["b_phi"] == printed["B_lat"][2][0]
    assert ref["b_psi"] == printed["A_lat"][3][0]


def _jacobian(f, x0, u0, eps=1e-6):
    """Central differences of f(x, u) at (x0, u0): (∂f/∂x, ∂f/∂u as one column)."""
    x0 = np.asarray(x0, dtype=float)
    A = np.column_stack([(f(x0 + d, u0) - f(x0 - d, u0)) / (2 * eps) for d in np.eye(len(x0)) * eps])
    B = ((f(x0, u0 + eps) - f(x0, u0 - eps)) / (2 * eps)).reshape(-1, 1)
    return A, B


@pytest.mark.parametrize("theta_e_deg", THETAS_DEG)
def test_reference_is_the_jacobian_of_the_guides_nonlinear_models(theta_e_deg):
    """Independent route: eq. 4.3 (f_lon) and eqs. 4.7–4.8 (f_lat, with F = F_e at level) typed in
    from the guide here, differentiated numerically; F_e from eq. 4.3's θ̈ = 0 at θ_e."""
    p = Params()
    J_lon = p.m1 * p.l1**2 + p.m2 * p.l2**2 + p.Jy
    F_e = (p.m1 * p.l1 - p.m2 * p.l2) * p.g * math.cos(math.radians(theta_e_deg)) / p.l1
    F_level = (p.m1 * p.l1 - p.m2 * p.l2) * p.g / p.l1

    def f_lon(x, F):
        return np.array([x[1], ((p.m2 * p.l2 - p.m1 * p.l1) * p.g * math.cos(x[0]) + p.l1 * F) / J_lon])

    def f_lat(x, tau):
        phi, _psi, dphi, dpsi = x
        s, c = math.sin(phi), math.cos(phi)
        ddphi = (dpsi**2 * (p.Jy - p.Jz) * s * c + tau) / p.Jx
        ddpsi = ((2 * dpsi * dphi * (p.Jz - p.Jy) * s * c + p.l1 * F_level * s)
                 / (p.m1 * p.l1**2 + p.m2 * p.l2**2 + p.Jy * s**2 + p.Jz * c**2))
        return np.array([dphi, dpsi, ddphi, ddpsi])

    theta_e = math.radians(theta_e_deg)
    assert f_lon([theta_e, 0.0], F_e)[1] == pytest.approx(0.0, abs=1e-12)
    A_lon, B_lon = _jacobian(f_lon, [theta_e, 0.0], F_e)
    A_lat, B_lat = _jacobian(f_lat, [0.0, 0.0, 0.0, 0.0], 0.0)
    ref = reference_answers(p, theta_e)
    assert ref["F_e"] == pytest.approx(F_e, rel=1e-12)
    for name, want in (("A_lon", A_lon), ("B_lon", B_lon), ("A_lat", A_lat), ("B_lat", B_lat)):
        np.testing.assert_allclose(ref[name], want, rtol=1e-6, atol=1e-6, err_msg=name)


# --- reading a file ------------------------------------------------------------------------------

def _code_part(line: str) -> tuple[str, str]:
    i = line.find("#")
    return (line, "") if i < 0 else (line[:i], line[i:])


def fill(template: str, values: dict) -> str:
    """The template with each "" (outside comments) replaced, in order, by the numbers of
    ``values`` key by key, row-major: what a student does by hand."""
    numbers = iter([repr(float(x)) for name in ANSWER_KEYS for x in np.ravel(values[name])])
    out = []
    for line in template.splitlines():
        code, comment = _code_part(line)
        out.append(re.sub('""', lambda _: next(numbers), code) + comment)
    assert next(numbers, None) is None, "the template has fewer blanks than the answers have entries"
    return "\n".join(out) + "\n"


@pytest.mark.parametrize("theta_e_deg", THETAS_DEG)
def test_template_reads_as_unanswered_and_filled_in_scores_full_marks(theta_e_deg):
    text = template_text(4, theta_e_deg)
    blank = read_answers(text.encode(), "answers.toml")
    assert blank.file_problem is None and not blank.problems and not blank.values
    assert blank.unanswered == tuple(ANSWER_KEYS) and blank.note is None and not blank.complete
    assert f"θ_e = {theta_e_deg:g}°" in text
    ref = reference_answers(Params(), math.radians(theta_e_deg))
    filled = read_answers(fill(text, ref).encode(), "answers.toml")
    assert filled.complete and not filled.problems and not filled.unanswered
    for name in ANSWER_KEYS:
        passed, frac, measured, _ = score_answer(filled.values[name], ref[name], 1e-12, None, key=name)
        assert (passed, frac, measured) == (True, 1.0, 0.0), name


def test_template_comments_name_every_key_unit_and_state_order():
    text = template_text(4, 0.0)
    for name, key in ANSWER_KEYS.items():
        block = text[text.index(f"# {name}: "):text.index(f"\n{name} = ")]
        assert f"Unit: {key.unit}." in " ".join(line.lstrip("# ") for line in block.splitlines())
        assert "At θ_e = 0°" in block
        if key.is_matrix:
            assert ", ".join(key.states) in block
    assert "[[a], [b]] and [a, b]" in text


def test_template_refuses_other_labs_and_bad_pitches():
    with pytest.raises(ValueError, match="only Lab 4"):
        template_text(3, 0.0)
    for bad in (90.0, -95.0, math.nan):
        with pytest.raises(ValueError):
            template_text(4, bad)


def _read(text: str):
    return read_answers(text.encode(), "answers.toml")


def test_columns_flat_or_nested_ints_or_floats():
    a = _read("B_lon = [0, 1.15]\nB_lat = [[0], [0], [212], [0]]\nA_lon = [[0, 1], [0, 0]]\nF_e = 5\n")
    assert a.values["B_lon"].tolist() == [[0.0], [1.15]]
    assert a.values["B_lat"].shape == (4, 1) and a.values["B_lat"][2, 0] == 212.0
    assert a.values["A_lon"].dtype == float and a.values["F_e"] == 5.0
    flat_blank = _read('B_lon = ["", ""]\nA_lat = ""\n')
    assert {"B_lon", "A_lat"} <= set(flat_blank.unanswered) and not flat_blank.problems


@pytest.mark.parametrize("line, message", [
    ("A_lat = [[0,0,1],[0,0,0],[0,0,0],[6,0,0]]",
     "A_lat: expected a 4×4 matrix (rows φ, ψ, φ̇, ψ̇), got 4 rows of 3"),
    ("A_lon = [[0, 1], [0]]", "A_lon: expected a 2×2 matrix (rows θ, θ̇), got rows of 2, 1 entries"),
    ("A_lon = [0, 1, 0, 0]", "A_lon: expected a 2×2 matrix (rows θ, θ̇), got a flat list of 4 "
                             "(write one list per row)"),
    ("A_lon = [[0, 1], 0]", "A_lon: expected a 2×2 matrix (rows θ, θ̇), got row 2 as a number, not a list"),
    ("A_lon = []", "A_lon: expected a 2×2 matrix (rows θ, θ̇), got an empty list"),
    ("B_lon = [[0], [1], [2]]", "B_lon: expected a 2×1 column (rows θ, θ̇), got 3 rows of 1"),
    ("B_lon = 1.15", "B_lon: expected a 2×1 column (rows θ, θ̇), got a number"),
    ('A_lon = [["", 1], [0, 0]]', "A_lon: entry (1, 1) still empty; fill in every entry"),
    ("A_lon = [[0, true], [0, 0]]", "A_lon: entry (1, 2) is true; expected a finite number"),
    ("A_lon = [[nan, 1], [inf, 0]]", "A_lon: entry (1, 1) is nan; expected a finite number (and 1 more entry)"),
    ("A_lon = [[[0], 1], [0, 0]]", "A_lon: entry (1, 1) is a list of 1; expected a finite number"),
    ("F_e = true", "F_e: expected a finite number, got true"),
    ('F_e = "5.22"', "F_e: expected a finite number, got a string"),
    ("F_e = -inf", "F_e: expected a finite number, got -inf"),
    ("F_e = 1979-05-27", "F_e: expected a finite number, got a date or time"),
    ("F_e = 100000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
     "000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
     "000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000000"
     "0000000000000000000000000000000000000000000000000000000000000000000000000000000000000",
     "F_e: expected a finite number, got a number"),
    ("[F_e]\nvalue = 5", "F_e: expected a finite number, got a table"),
])
def test_each_wrong_form_is_one_line_saying_what_was_expected(line, message):
    a = _read(line + "\n")
    key = message.split(":")[0]
    assert a.status(key) == PROBLEM and a.problems[key].startswith(message), a.problems
    assert "\n" not in a.problems[key] and not a.complete


def test_missing_and_placeholder_keys_are_unanswered():
    a = _read('F_e = ""\nb_theta = 1.15\n')
    assert a.status("F_e") == UNANSWERED and a.status("A_lat") == UNANSWERED
    assert a.status("b_theta") == ANSWERED and a.values["b_theta"] == 1.15


def test_a_file_that_is_not_utf8_or_not_toml_is_one_problem_with_line_and_column():
    a = read_answers(b"F_e = 5.2\nb_phi = \xff\n", "hw/answers.toml")
    assert a.file_problem == ("hw/answers.toml: not UTF-8 text (byte 0xff at line 2, column 9); "
                              "save it as UTF-8")
    # columns count characters, as TOML's messages do: θ is two bytes but one column
    assert "at line 1, column 6)" in read_answers("# θ_e".encode() + b"\xff", "x").file_problem
    b = read_answers(b"F_e = 5.2\nb_phi = = 3\n", "hw/answers.toml")
    assert b.file_problem.startswith("hw/answers.toml: not valid TOML (") and "line 2, column" in b.file_problem
    for bad in (a, b):
        assert not bad.values and not bad.problems and not bad.complete
        assert all(bad.status(k) == PROBLEM for k in ANSWER_KEYS)
    deep = read_answers(b"F_e = " + b"[" * 50_000 + b"]" * 50_000, "x")
    assert deep.file_problem and "\n" not in deep.file_problem


def test_byte_order_mark_is_accepted():
    assert read_answers("\ufeffF_e = 5.2\n".encode(), "x").values["F_e"] == 5.2


def test_unknown_keys_are_a_note_with_a_likely_key():
    a = _read('f_e = 5.2\nb_Psi = 6\nmy_notes = "hi"\n"\\u001b[31mred" = 1\n')
    assert a.unknown[:3] == ("f_e", "b_Psi", "my_notes") and not a.problems
    assert "f_e (did you mean F_e?)" in a.note and "b_Psi (did you mean b_psi?)" in a.note
    assert "my_notes," in a.note and "\x1b" not in a.note and "\n" not in a.note


# Values a hostile or careless file may hold, written as TOML by hand (toml_value would turn a
# huge integer into a float first).
_SCALARS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**30, 10**30),
    st.integers(10**308, 10**400), st.booleans(), st.just(""), st.text(max_size=5),
)
_VALUES = st.recursive(_SCALARS, lambda inner: st.lists(inner, max_size=5), max_leaves=30)


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)  # nan, inf, -inf are TOML's own literals
    if isinstance(v, str):
        return toml_string(v)
    return "[" + ", ".join(_toml(x) for x in v) + "]"


def _expected_value(name, v):
    """The float array an answered key must come out as, or None if ``v`` is no answer of its shape
    (worked out here from the contract, not by the reader's code)."""
    shape = ANSWER_KEYS[name].shape
    finite = lambda x: (not isinstance(x, bool) and isinstance(x, (int, float))
                        and abs(x) < 1e308 and math.isfinite(float(x)))
    if not shape:
        return float(v) if finite(v) else None
    rows, cols = shape
    if cols == 1 and isinstance(v, list) and all(not isinstance(x, list) for x in v):
        v = [[x] for x in v]
    if (isinstance(v, list) and len(v) == rows
            and all(isinstance(r, list) and len(r) == cols and all(finite(x) for x in r) for r in v)):
        return np.array(v, dtype=float)
    return None


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(st.sampled_from(list(ANSWER_KEYS)), _VALUES))
def test_random_values_per_key_are_a_value_unanswered_or_a_problem(data):
    text = "".join(f"{k} = {_toml(v)}\n" for k, v in data.items())
    a = read_answers(text.encode(), "answers.toml")
    assert a.file_problem is None
    for name in ANSWER_KEYS:
        in_values, in_un, in_prob = name in a.values, name in a.unanswered, name in a.problems
        assert in_values + in_un + in_prob == 1, name
        want = _expected_value(name, data[name]) if name in data else None
        if want is not None:
            assert in_values and np.array_equal(a.values[name], want), name
        elif in_prob:
            msg = a.problems[name]
            assert msg.startswith(f"{name}: ") and "\n" not in msg and len(msg) < 200
        else:
            assert in_un  # missing, or every entry the template's ""
            assert name not in data or set(np.ravel(np.array(data[name], dtype=object))) == {""}


@settings(max_examples=300, deadline=None)
@given(st.one_of(st.binary(max_size=300), st.text(max_size=300).map(lambda s: s.encode("utf-8", "surrogatepass"))))
def test_random_bytes_never_raise(raw):
    a = read_answers(raw, "answers.toml")
    if a.file_problem is not None:
        assert "\n" not in a.file_problem and not a.values
    else:
        for name in ANSWER_KEYS:
            assert (name in a.values) + (name in a.unanswered) + (name in a.problems) == 1


# --- scoring -------------------------------------------------------------------------------------

_REF = reference_answers(Params(), math.radians(10.0))
_BOUNDS = st.sampled_from([0.001, 0.01, 0.02, 0.05, 0.1])


def _expected_strings(value) -> set[str]:
    """How an expected number could show up in a message: 4 significant digits or every digit, for
    each entry that is not an integer (0 and 1 are also cell indices)."""
    out = set()
    for x in np.ravel(value):
        if x != round(x):
            out |= {f"{x:.4g}", repr(float(x)), f"{abs(x):.4g}"}
    return out


@given(st.sampled_from(list(ANSWER_KEYS)), st.data(), _BOUNDS, st.floats(-3.0, 3.0),
       st.one_of(st.none(), st.floats(0.1, 2.0)))
def test_one_entry_perturbed_scores_by_its_relative_error(name, data, bound, delta, partial):
    """Moving one entry by δ times the largest |entry| measures |δ|; it passes below the bound,
    fails above it, and the partial credit falls linearly to 0 at ``partial`` bounds past it."""
    e = np.array(_REF[name], dtype=float)
    k = data.draw(st.integers(0, e.size - 1)) if e.ndim else None
    assume(abs(abs(delta) - bound) > 1e-9 * bound)
    scale = float(np.max(np.abs(e)))
    g = e.copy()
    if e.ndim:
        g.flat[k] += delta * scale
    else:
        g = e + delta * scale
    passed, frac, measured, message = score_answer(g if e.ndim else float(g), _REF[name], bound,
                                                   partial, key=name)
    assert measured == pytest.approx(abs(delta), rel=1e-9, abs=1e-12)
    assert passed == (abs(delta) < bound)
    if passed:
        assert frac == 1.0
    elif partial is None:
        assert frac == 0.0
    else:
        assert frac == pytest.approx(max(0.0, 1 - (abs(delta) - bound) / bound / partial), abs=1e-9)
    assert message.startswith(name) and "\n" not in message
    assert not any(s in message for s in _expected_strings(_REF[name])), message


@given(st.sampled_from(list(ANSWER_KEYS)), st.data(), _BOUNDS)
def test_messages_never_hold_the_expected_numbers(name, data, bound):
    """Whatever the answer (any finite numbers in the key's shape), the message does not give the
    expected value away."""
    shape = ANSWER_KEYS[name].shape
    g = np.array(data.draw(st.lists(st.floats(-1e6, 1e6), min_size=max(1, math.prod(shape)),
                                    max_size=max(1, math.prod(shape)))), dtype=float).reshape(shape)
    _, _, _, message = score_answer(g if shape else float(g), _REF[name], bound, 0.5, key=name)
    assert not any(s in message for s in _expected_strings(_REF[name])), message


def test_known_mistakes_are_named():
    b = 0.01
    assert score_answer(-_REF["F_e"], _REF["F_e"], b, None, key="F_e")[3] == "F_e has the wrong sign"
    for name in ("b_theta", "b_phi", "b_psi"):
        msg = score_answer(_REF[name] * 180 / math.pi, _REF[name], b, None, key=name)[3]
        assert msg == f"{name} is off by a factor of 57.3 (180/π): degrees for radians?"
        msg = score_answer(_REF[name] * math.pi / 180, _REF[name], b, None, key=name)[3]
        assert msg == f"{name} is off by a factor of 1/57.3 (π/180): degrees for radians?"
    a = _REF["A_lat"].copy()
    a[3, 0] *= 180 / math.pi
    assert score_answer(a, _REF["A_lat"], b, None, key="A_lat")[3] == (
        "A_lat: entry (4, 1) is off by a factor of 57.3 (180/π): degrees for radians?")
    a = _REF["A_lon"].copy()
    a[1, 0] *= -1  # the sin θ_e term with the wrong sign
    assert score_answer(a, _REF["A_lon"], b, None, key="A_lon")[3] == "A_lon: entry (2, 1) has the wrong sign"
    assert score_answer(-_REF["A_lon"], _REF["A_lon"], b, None, key="A_lon")[3] == "A_lon has the wrong sign"
    a = _REF["A_lat"].copy()
    a[3, 0] *= 1.034
    assert score_answer(a, _REF["A_lat"], b, 0.5, key="A_lat")[1:] == (
        0.0, pytest.approx(0.034), "A_lat: entry (4, 1) is off by 2 to 10 times the bound (bound 1 % "
                                   "of the matrix's largest entry)")


def test_unanswered_wrong_shape_and_nonfinite_score_zero():
    e = _REF["A_lat"]
    assert score_answer(None, e, 0.01, 0.5, key="A_lat") == (False, 0.0, None, "A_lat: not answered")
    assert score_answer(np.zeros((3, 4)), e, 0.01, 0.5, key="A_lat") == (
        False, 0.0, None, "A_lat: expected a 4×4 matrix, got 3×4")
    assert score_answer(5.2, e, 0.01, 0.5, key="A_lat")[:3] == (False, 0.0, None)
    assert score_answer(np.full((4, 4), np.nan), e, 0.01, 0.5, key="A_lat")[:3] == (False, 0.0, None)
    assert score_answer(np.tile([1.7e308, -1.7e308], (4, 2)), e, 0.01, 0.5, key="A_lat")[:2] == (False, 0.0)
    # an error too large for a float (1.7e308 against 0.001) is measured as none, not as inf
    assert score_answer(1.7e308, 1e-3, 0.01, 0.5, key="x") == (
        False, 0.0, None, "x is off by far more than the bound (bound 1 %)")


# --- the CLI -------------------------------------------------------------------------------------

def test_cli_template_writes_refuses_and_forces(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = run("answers", "template", "--lab", "4")
    assert r.exit_code == 0, r.stderr
    assert (tmp_path / "answers.toml").read_text() == template_text(4, 0.0)
    assert "wblab answers check answers.toml" in " ".join(r.stdout.split())
    (tmp_path / "answers.toml").write_text("F_e = 5.2\n")
    assert_one_line_error(run("answers", "template", "--lab", "4"), "answers.toml", "already exists", "--force")
    assert (tmp_path / "answers.toml").read_text() == "F_e = 5.2\n"
    assert run("answers", "template", "--lab", "4", "--theta-e", "10", "--force").exit_code == 0
    assert (tmp_path / "answers.toml").read_text() == template_text(4, 10.0)
    out = run("answers", "template", "--lab", "4", "-o", "-", "--theta-e", "-5")
    assert out.exit_code == 0 and out.stdout == template_text(4, -5.0)


@pytest.mark.parametrize("args, needle", [
    (("--lab", "3"), "only Lab 4 has an answers file"),
    (("--lab", "4", "--theta-e", "90"), "--theta-e"),
    (("--lab", "4", "-o", "."), "is a directory"),
])
def test_cli_template_bad_input(tmp_path, monkeypatch, args, needle):
    monkeypatch.chdir(tmp_path)
    assert_one_line_error(run("answers", "template", *args), needle)
    assert list(tmp_path.iterdir()) == []


def test_cli_check_says_what_is_missing_and_exits_by_completeness(tmp_path, monkeypatch):
    monkeypatch.setenv("COLUMNS", "250")  # each table row on one line
    blank = tmp_path / "blank.toml"
    blank.write_text(template_text(4, 0.0))
    r = run("answers", "check", blank)
    assert r.exit_code == 1
    flat = " ".join(r.stdout.split())
    assert "0 of 8 keys answered" in flat and all(k in r.stdout for k in ANSWER_KEYS)
    good = tmp_path / "good.toml"
    good.write_text(fill(template_text(4, 0.0), reference_answers(Params(), 0.0)))
    r = run("answers", "check", good)
    assert r.exit_code == 0 and "8 of 8 keys answered" in r.stdout
    # it checks the form only: wrong numbers of the right shape are fine here
    wrong = tmp_path / "wrong.toml"
    wrong.write_text(fill(template_text(4, 0.0), {k: np.ones(ANSWER_KEYS[k].shape) for k in ANSWER_KEYS}))
    assert run("answers", "check", wrong).exit_code == 0
    bad = tmp_path / "bad.toml"
    bad.write_text(good.read_text().replace("A_lat = [", "A_lat = [[1, 2, 3],", 1) + "b_Psi = 5\n")
    r = run("answers", "check", bad)
    assert r.exit_code == 1
    row = next(line for line in r.stdout.splitlines() if "A_lat" in line)
    assert "got rows of 3, 4, 4, 4, 4 entries" in row and "no" in row.split()
    assert "did you mean b_psi?" in r.stderr


def test_cli_check_unreadable_files_are_one_line(tmp_path):
    f = tmp_path / "a.toml"
    f.write_bytes(b"F_e = 5.2\nb_phi = = 1\n")
    assert_one_line_error(run("answers", "check", f), "a.toml: not valid TOML", "line 2, column")
    f.write_bytes(b"F_e = \xfe\n")
    assert_one_line_error(run("answers", "check", f), "not UTF-8", "line 1, column 7")
    f.write_bytes(b"# " + b"x" * MAX_BYTES + b"\n")
    assert_one_line_error(run("answers", "check", f), "larger than 64 KiB")
    assert_one_line_error(run("answers", "check", tmp_path / "none.toml"), "not found")
    assert_one_line_error(run("answers", "check", tmp_path), "is a directory")


def test_help_lists_answers():
    assert "answers" in run("--help").stdout
    sub = " ".join(run("answers", "--help").stdout.split())
    assert "template" in sub and "check" in sub


def test_a_message_never_gives_the_error_back_exactly():
    """"off by 4.3 %" of a wrong 5.0 would give 5.0/(1 − 0.043) at the next try: a band does not."""
    e = _REF["F_e"]
    msgs = {score_answer(e * (1 + d), e, 0.005, None, key="F_e")[3] for d in (0.03, 0.043, 0.047)}
    assert msgs == {"F_e is off by 2 to 10 times the bound (bound 0.5 %)"}
    assert score_answer(e * 1.007, e, 0.005, None, key="F_e")[3] == (
        "F_e is off by more than the bound but less than twice it (bound 0.5 %)")
    assert score_answer(e * 1.2, e, 0.005, None, key="F_e")[3] == (
        "F_e is off by more than 10 times the bound (bound 0.5 %)")
    assert score_answer(e * 1.001, e, 0.005, None, key="F_e")[3] == "F_e is within the bound (bound 0.5 %)"
