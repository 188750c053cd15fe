"""MATLAB's semantics in compiled MathScript (issue 5): precedence, logicals, short-circuit,
division by zero, mod/rem/round, NaN, complex results, loops and their step limit, run() and the
fast path; and random expressions against the independent reference in test_mathscript_programs."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st

from test_mathscript_programs import VALUES, RefError, condition, evaluate, random_expr, same, to_text
from wblab.mathscript import MathScriptError, compile_mathscript, interface

NAN_LOGICAL = "NaN's cannot be converted to logicals"


def run(text: str, step_limit: int = 100_000, **inputs: float) -> dict[str, float]:
    return compile_mathscript(text, "t.m", step_limit, inputs=tuple(inputs)).run(inputs)


def value(expr: str, **inputs: float) -> float:
    return run(f"y = {expr};", **inputs)["y"]


def error_of(text: str, step_limit: int = 100_000, **inputs: float) -> MathScriptError:
    with pytest.raises(MathScriptError) as info:
        run(text, step_limit, **inputs)
    return info.value


# --- precedence and associativity ----------------------------------------------------------------

@pytest.mark.parametrize("expr, expected", [
    ("-2^2", -4.0),             # unary minus binds looser than ^
    ("2^3^2", 64.0),            # ^ is left-associative in MATLAB
    ("2^-1", 0.5),              # the exponent may carry a sign
    ("-2^-2", -0.25),
    ("2^-3^2", 1 / 64),         # (2^-3)^2, as Octave reads it
    ("2 * 3^2", 18.0),
    ("-3 + 5", 2.0),
    ("2 * -3", -6.0),
    ("3 - -2", 5.0),
    ("--3", 3.0),
    ("1 - 1 - 1", -1.0),
    ("8 / 2 / 2", 2.0),
    ("5 .* 2 ./ 4", 2.5),
    ("2 .^ 3", 8.0),
    ("1 + 2 == 3", 1.0),
    ("~0 == 5", 0.0),           # (~0) == 5: unary ~ binds tighter than ==
    ("~(0 == 5)", 1.0),
    ("1 < 2 < 3", 1.0),         # comparisons chain left to right on 0/1 values
    ("3 > 2 > 1", 0.0),
    ("2 == 2 == 2", 0.0),
    ("1 | 0 & 0", 1.0),         # & binds tighter than |
    ("1 || 0 && 0", 1.0),       # && binds tighter than ||
    ("0 & 1 | 1", 1.0),
    ("1 < 2 & 3 < 4", 1.0),     # comparisons bind tighter than &
    ("(1 + 2) * 3", 9.0),
])
def test_precedence_table(expr, expected):
    assert value(expr) == expected


def test_colon_binds_looser_than_plus_in_a_for_range():
    assert run("s = 0;\nfor k = 1:1+2\n  s = s + k;\nend\n")["s"] == 6.0
    assert run("s = 0;\nfor k = 2*1:2:3*2\n  s = s + k;\nend\n")["s"] == 12.0


# --- logicals ----------------------------------------------------------------------------------

def test_logical_values_are_doubles_zero_and_one():
    out = run("a = (3 > 2) + (2 > 1);\nb = true + true;\nc = ~5;\nd = 4 & 2;\ne = -(1 < 2);")
    assert (out["a"], out["b"], out["c"], out["d"], out["e"]) == (2.0, 2.0, 0.0, 1.0, -1.0)
    assert all(type(v) is float for v in out.values())


def test_short_circuit_of_double_operators():
    complex_ = "((-1)^0.5 > 0)"
    assert value(f"0 && {complex_}") == 0.0
    assert value(f"1 || {complex_}") == 1.0
    assert value("0 && NaN") == 0.0
    err = error_of(f"y = 1 && {complex_};")
    assert "result is complex" in err.message


def test_element_wise_operators_evaluate_both_sides_except_in_a_condition():
    assert "result is complex" in error_of("y = 0 & ((-1)^0.5 > 0);").message
    assert NAN_LOGICAL in error_of("y = 1 | NaN;").message
    # In an if or while condition MATLAB short-circuits & and | too.
    assert run("if 0 & ((-1)^0.5 > 0)\n  y = 1;\nelse\n  y = 2;\nend\n")["y"] == 2.0
    assert run("y = 0;\nif 1 | NaN\n  y = 1;\nend\n")["y"] == 1.0
    assert run("y = 0;\nwhile 0 & NaN\nend\n")["y"] == 0.0
    # ... along the chain of & and | at the top of the condition only, as Octave reads MATLAB.
    assert NAN_LOGICAL in error_of("y = 0;\nif (1 | NaN) && 1\n  y = 1;\nend\n").message
    assert NAN_LOGICAL in error_of("y = 0;\nif ~(1 | NaN)\n  y = 1;\nend\n").message
    assert NAN_LOGICAL in error_of("y = (1 | NaN) || 1;").message


def test_nan_comparisons_and_nan_as_a_logical():
    assert value("NaN == NaN") == 0.0
    assert value("NaN ~= NaN") == 1.0
    assert value("NaN < 1") == 0.0 and value("NaN >= 1") == 0.0
    err = error_of("y = 0;\nif x\n  y = 1;\nend\n", x=math.nan)
    assert err.message == NAN_LOGICAL and (err.line, err.column) == (2, 4)
    err = error_of("y = 0;\nwhile NaN\nend\n")
    assert err.message == NAN_LOGICAL and (err.line, err.column) == (2, 7)
    err = error_of("y = ~x;", x=math.nan)
    assert err.message == NAN_LOGICAL and (err.line, err.column) == (1, 5)
    err = error_of("y = x && 1;", x=math.nan)
    assert err.message == NAN_LOGICAL and (err.line, err.column) == (1, 5)


# --- arithmetic special cases --------------------------------------------------------------------

@pytest.mark.parametrize("expr, expected", [
    ("1/0", math.inf), ("-1/0", -math.inf), ("1/-0", -math.inf), ("0/0", math.nan),
    ("x/0", math.inf), ("x./0", math.inf), ("0^-1", math.inf), ("(-0)^-1", -math.inf),
    ("10^400", math.inf), ("(-10)^401", -math.inf), ("exp(1000)", math.inf),
    ("sinh(-1000)", -math.inf), ("cosh(1000)", math.inf), ("log(0)", -math.inf),
    ("log10(0)", -math.inf), ("sin(Inf)", math.nan), ("Inf - Inf", math.nan), ("0 * Inf", math.nan),
    ("NaN^0", 1.0), ("1^NaN", 1.0), ("(-2)^3", -8.0), ("(-8)^(1/3) == 0", None),
])
def test_division_by_zero_and_overflow_follow_ieee(expr, expected):
    if expected is None:
        assert "result is complex" in error_of(f"y = {expr};").message
    else:
        assert same(value(expr, x=3.0), expected)


@pytest.mark.parametrize("expr, place", [
    ("y = (-8)^(1/3);", (1, 9)),
    ("y = 1 + sqrt(-1);", (1, 9)),
    ("y = log(-1);", (1, 5)),
    ("y = log10(-2);", (1, 5)),
    ("y = asin(2);", (1, 5)),
    ("y = acos(-1.5);", (1, 5)),
    ("y = (-Inf)^0.5;", (1, 11)),
    ("y = (-2)^Inf;", (1, 9)),
])
def test_complex_results_are_errors_with_their_place(expr, place):
    err = error_of(expr)
    assert err.message.startswith("result is complex:")
    assert (err.line, err.column) == place


@pytest.mark.parametrize("expr, expected", [
    # mod/rem: MATLAB's documentation examples
    ("mod(-4, 3)", 2.0), ("mod(-1, 3)", 2.0), ("mod(7, 3)", 1.0), ("mod(9, 3)", 0.0),
    ("mod(-4, -3)", -1.0), ("mod(7, -3)", -2.0), ("mod(5, 0)", 5.0), ("mod(-5, 0)", -5.0),
    ("rem(-4, 3)", -1.0), ("rem(7, 3)", 1.0), ("rem(-7, -3)", -1.0), ("rem(5, 0)", math.nan),
    ("mod(3.5, 2*pi)", 3.5), ("mod(9, 2*pi)", 9 - 2 * math.pi), ("mod(4*pi, 2*pi)", 0.0),
    ("rem(4*pi, 2*pi)", 0.0), ("mod(6*pi, 2*pi)", 0.0), ("mod(5.5, 0.1)", 0.0),
    ("mod(Inf, 3)", math.nan), ("mod(NaN, 3)", math.nan),
    # round halves away from zero; fix truncates
    ("round(2.5)", 3.0), ("round(-2.5)", -3.0), ("round(0.5)", 1.0), ("round(-0.5)", -1.0),
    ("round(1.5)", 2.0), ("round(0.49999999999999994)", 0.0), ("round(-Inf)", -math.inf),
    ("fix(-2.7)", -2.0), ("fix(2.7)", 2.0), ("floor(-2.5)", -3.0), ("ceil(-2.5)", -2.0),
    ("floor(NaN)", math.nan),
    # the rest of the whitelist
    ("sign(-3)", -1.0), ("sign(0)", 0.0), ("sign(NaN)", math.nan), ("abs(-2)", 2.0),
    ("min(NaN, 1)", 1.0), ("max(1, NaN)", 1.0), ("max(NaN, NaN)", math.nan), ("min(-1, 2)", -1.0),
    ("hypot(3, 4)", 5.0), ("atan2(1, -1)", 0.75 * math.pi), ("atan2(0, -1)", math.pi),
    ("sqrt(16)", 4.0), ("exp(0)", 1.0), ("log(exp(2))", 2.0), ("log10(1000)", 3.0),
    ("tanh(Inf)", 1.0), ("atan(Inf)", math.pi / 2), ("cos(0) + sin(0) + tan(0)", 1.0),
])
def test_builtins_follow_matlab(expr, expected):
    assert same(value(expr), expected, rel=1e-15)


def test_eps_and_constants():
    out = run("a = eps; b = pi; c = true; d = false; e = Inf; f = -inf; g = NaN; h = nan;")
    assert out["a"] == 2.0**-52 and out["b"] == math.pi and (out["c"], out["d"]) == (1.0, 0.0)
    assert out["e"] == math.inf and out["f"] == -math.inf
    assert math.isnan(out["g"]) and math.isnan(out["h"])
    assert value("pi()") == math.pi


# --- statements and loops ---------------------------------------------------------------------

def test_for_ranges():
    def visits(header: str) -> list[float]:
        out = run(f"n = 0; s = 0;\nfor {header}\n  n = n + 1; s = s + k*10^(n-1);\nend\n")
        return [out["n"], out["s"]]

    assert visits("k = 1:3") == [3, 321]
    assert visits("k = 1:2:6") == [3, 531]
    assert visits("k = 3:-1:1") == [3, 123]
    assert visits("k = 1:0") == [0, 0]
    assert visits("k = 5") == [1, 5]
    assert run("n = 0;\nfor k = 0:0.1:0.3\n  n = n + 1;\nend\n") == {"n": 4.0, "k": 0.3}
    assert run("n = 0;\nfor k = 1.8:0.05:1.9\n  n = n + 1;\nend\n")["n"] == 3.0


def test_loop_variable_after_the_loop_and_reassigned_inside():
    out = run("n = 0;\nfor k = 1:3\n  n = n + 1;\n  k = 10;\nend\n")
    assert (out["n"], out["k"]) == (3.0, 10.0)  # assigning k does not change the iterations


def test_break_and_continue():
    out = run("s = 0;\nfor k = 1:Inf\n  if k > 5\n    break\n  end\n  if mod(k, 2) == 0, continue, end\n"
              "  s = s + k;\nend\n")
    assert (out["s"], out["k"]) == (9.0, 6.0)


def test_while_is_bounded_by_the_step_limit():
    err = error_of("x = 0;\nwhile x >= 0\n  x = x + 1;\nend\n", step_limit=1000)
    assert "ran more than 1000 iterations in one call" in err.message
    assert (err.line, err.column) == (2, 1)
    assert run("x = 0;\nwhile x < 999\n  x = x + 1;\nend\n", step_limit=1000)["x"] == 999.0


def test_the_step_limit_counts_every_loop_of_the_call():
    nested = "s = 0;\nfor a = 1:100\n  for b = 1:100\n    s = s + 1;\n  end\nend\n"
    err = error_of(nested, step_limit=5000)
    assert (err.line, err.column) == (3, 3)
    assert run(nested)["s"] == 10_000.0
    assert "ran more than" in error_of("for k = 1:Inf\nend\n", step_limit=100).message


def test_an_expression_statement_sets_ans():
    assert run("3 + 4;\ny = ans;\n")["y"] == 7.0
    out = run("x;\n", x=2.0)
    assert out == {"x": 2.0}


def test_elseif_chain_takes_the_first_true_branch():
    text = "if x > 2\n  y = 3;\nelseif x > 1\n  y = 2;\nelseif x > 0\n  y = 1;\nelse\n  y = 0;\nend\n"
    assert [run(text, x=v)["y"] for v in (5.0, 1.5, 0.5, -1.0)] == [3.0, 2.0, 1.0, 0.0]


# --- undefined variables at run time, run() and make_fast ---------------------------------------

def test_a_variable_unassigned_on_the_path_taken_is_a_runtime_error():
    text = "if x > 0\n  z = 1;\nend\ny = 2 + z;\n"
    assert run(text, x=1.0)["y"] == 3.0
    err = error_of(text, x=-1.0)
    assert "z is used before it is assigned" in err.message
    assert (err.line, err.column) == (4, 9)


def test_a_missing_input_is_a_runtime_error_where_it_is_read():
    prog = compile_mathscript("y = 1;\nif y > 0\n  y = Roll;\nend\n", "t.m")
    with pytest.raises(MathScriptError) as info:
        prog.run({})
    assert "Roll has no value: it is an input, and this call did not give it" in info.value.message
    assert (info.value.line, info.value.column) == (3, 7)


def test_run_returns_the_workspace():
    prog = compile_mathscript("u = Gain1*Pitch;\nVariable1 = Variable1 + 1;\n", "t.m")
    out = prog.run({"Gain1": 2, "Pitch": 0.5, "Variable1": 0, "Variable2": 7})
    assert out == {"Gain1": 2.0, "Pitch": 0.5, "Variable1": 1.0, "Variable2": 7.0, "u": 1.0}
    assert all(type(v) is float for v in out.values())
    with pytest.raises(MathScriptError, match="the input Pitch must be a real number"):
        prog.run({"Gain1": 1.0, "Pitch": "0.5", "Variable1": 0.0})


def test_make_fast_takes_positions_and_returns_a_tuple():
    prog = compile_mathscript("CommandL = Gain1*(PitchSetpoint - Pitch);\nCommandR = -CommandL;\n"
                              "Variable1 = Variable1 + 1;\n", "t.m")
    fast = prog.make_fast(interface.INPUT_NAMES, interface.OUTPUT_NAMES)
    args = dict.fromkeys(interface.INPUT_NAMES, 0.0) | {"Gain1": 2.0, "PitchSetpoint": 3.0,
                                                        "Variable3": 5.0}
    out = fast(*(args[n] for n in interface.INPUT_NAMES))
    assert dict(zip(interface.OUTPUT_NAMES, out)) == {
        "Variable1": 1.0, "Variable2": 0.0, "Variable3": 5.0, "Variable4": 0.0,
        "CommandL": 6.0, "CommandR": -6.0}
    assert prog.make_fast(interface.INPUT_NAMES, interface.OUTPUT_NAMES) is fast
    # ints and bools become doubles: 2^2000 is Inf, not a 600-digit integer
    assert compile_mathscript("y = x^2000;", inputs=("x",)).make_fast(["x"], ["y"])(2) == (math.inf,)


def test_make_fast_refuses_what_it_cannot_deliver():
    prog = compile_mathscript("CommandL = Pitch;\n", "t.m")
    with pytest.raises(MathScriptError, match="the output CommandR is never assigned"):
        prog.make_fast(["Pitch"], ["CommandL", "CommandR"])
    with pytest.raises(MathScriptError, match="Pitch is undefined"):
        prog.make_fast(["Roll"], ["CommandL"])
    with pytest.raises(ValueError):
        prog.make_fast(["Pitch", "Pitch"], ["CommandL"])
    with pytest.raises(ValueError):
        prog.make_fast(["not a name"], ["CommandL"])
    cond = compile_mathscript("if Pitch > 0\n  CommandL = 1;\nend\n", "t.m").make_fast(["Pitch"], ["CommandL"])
    assert cond(1.0) == (1.0,)
    with pytest.raises(MathScriptError, match="the output CommandL was not assigned on this call's path"):
        cond(-1.0)


def test_fast_path_and_run_agree_on_random_programs():
    from random import Random

    from test_mathscript_programs import random_program

    rnd = Random(5)
    for _ in range(40):
        text, outputs = random_program(rnd)
        prog = compile_mathscript(text, "r.m", inputs=("x1", "x2", "x3"))
        fast = prog.make_fast(("x1", "x2", "x3"), outputs)
        args = [rnd.choice(VALUES) for _ in range(3)]
        try:
            expected = prog.run(dict(zip(("x1", "x2", "x3"), args)))
        except MathScriptError as err:
            with pytest.raises(MathScriptError) as info:
                fast(*args)
            assert str(info.value) == str(err)
            continue
        assert all(same(a, expected[o]) for a, o in zip(fast(*args), outputs))


# --- random expressions against the reference ----------------------------------------------------

NAMES = ("a", "b", "c")


def _check(text: str, env: dict[str, float], reference) -> None:
    note(text)
    note(repr(env))
    try:
        expected = reference()
    except RefError as err:
        kind = "result is complex" if err.kind == "complex" else NAN_LOGICAL
        with pytest.raises(MathScriptError) as info:
            compile_mathscript(text, "h.m", inputs=NAMES).run(env)
        assert kind in info.value.message
        return
    got = compile_mathscript(text, "h.m", inputs=NAMES).run(env)["y"]
    assert same(got, float(expected)), (got, expected)


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.randoms(use_true_random=False), st.tuples(*[st.sampled_from(VALUES)] * 3), st.integers(1, 6))
def test_random_expressions_match_the_reference(rnd, values, depth):
    tree = random_expr(rnd, NAMES, depth)
    env = dict(zip(NAMES, values))
    _check(f"y = {to_text(tree)};\n", env, lambda: evaluate(tree, env))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.randoms(use_true_random=False), st.tuples(*[st.sampled_from(VALUES)] * 3), st.integers(1, 6))
def test_random_conditions_match_the_reference(rnd, values, depth):
    tree = random_expr(rnd, NAMES, depth)
    env = dict(zip(NAMES, values))
    text = f"if {to_text(tree)}\n  y = 1;\nelse\n  y = 0;\nend\n"
    _check(text, env, lambda: 1.0 if condition(tree, env) else 0.0)


def test_the_example_controller_flies_its_gains():
    # examples.PID_CONTROLLER is the benchmark's workload and a student's model: its docstring
    # says its gains fly it. Through the WBRT loop emulation on the plant: 10° pitch, 20° yaw.
    from wblab.mathscript.examples import PID_CONTROLLER, PID_GAINS
    from wblab.mathscript.wbrt import MathScriptController
    from wblab.params import Params
    from wblab.signals import parse_signal
    from wblab.sim import simulate

    gains = [PID_GAINS[f"Gain{k}"] for k in range(1, 10)]
    flight = simulate(MathScriptController(PID_CONTROLLER, 0.01, gains), Params(), duration=30,
                      theta_ref=parse_signal("step:10@1"), psi_ref=parse_signal("step:20@5"))
    final = [math.degrees(v) for v in flight.x[-1]]
    assert abs(final[1] - 10) < 0.05 and abs(final[2] - 20) < 0.1 and abs(final[0]) < 0.05
