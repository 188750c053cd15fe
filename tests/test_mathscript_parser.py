"""The MathScript subset's syntax (issue 5): what parses, what the node refuses, and that each
student slip gets its helpful message at the right line and column; random text gets nothing but
MathScriptError."""

from __future__ import annotations

import logging
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wblab.errors import WblabError
from wblab.mathscript import MathScriptError, compile_mathscript, interface, runtime
from wblab.mathscript.builtins import BUILTINS


def error_of(text: str, **kwargs) -> MathScriptError:
    with pytest.raises(MathScriptError) as info:
        compile_mathscript(text, "ctl.m", **kwargs)
    return info.value


def run(text: str, **inputs: float) -> dict[str, float]:
    return compile_mathscript(text, "t.m", inputs=tuple(inputs)).run(inputs)


# --- the grammar -------------------------------------------------------------------------------

def test_grammar_is_lalr_without_conflicts(caplog):
    # lark resolves a shift/reduce conflict silently unless asked; debug=True makes it report one.
    from importlib import resources

    from lark import Lark, logger

    grammar = resources.files("wblab.mathscript").joinpath("grammar.lark").read_text()
    level = logger.level
    logger.setLevel(logging.DEBUG)
    try:
        with caplog.at_level(logging.DEBUG, logger="lark"):
            Lark(grammar, parser="lalr", debug=True)
    finally:
        logger.setLevel(level)
    assert not [r for r in caplog.records if "conflict" in r.getMessage().lower()]


@pytest.mark.parametrize("literal, value", [
    ("1e-3", 1e-3), (".5", 0.5), ("3.", 3.0), ("1E3", 1000.0), ("2.5e+2", 250.0), ("007", 7.0),
    ("1e400", math.inf),
])
def test_number_literals(literal, value):
    assert run(f"y = {literal};")["y"] == value


def test_separators_comments_and_continuation():
    text = (
        "a = 1; b = 2, c = 3\n"
        "% a comment line\n"
        "d = a + ... the rest of this line is a comment\n"
        "    b;   % trailing comment\n"
        "%{\n"
        "e = this is not code [\n"
        "%}\n"
        "f = 3...\n"
        "    + 1;\n"
    )
    out = run(text)
    assert (out["a"], out["b"], out["c"], out["d"], out["f"]) == (1, 2, 3, 3, 4)
    assert "e" not in out


def test_block_comment_keeps_line_numbers():
    err = error_of("%{\nanything\n%}\ny = sat(1);\n")
    assert (err.line, err.column) == (4, 5)


def test_windows_line_endings_keep_positions():
    err = error_of("x = 1;\r\ny = x != 2;\r\n", inputs=())
    assert (err.line, err.column) == (2, 7)


def test_one_line_if_for_while_with_commas():
    out = run("s = 0; for k = 1:3, s = s + k; end, if s == 6, t = 1; else, t = 0; end\n"
              "while s > 0, s = s - 4; end")
    assert (out["t"], out["s"]) == (1, -2)


def test_transpose_of_a_scalar_is_the_scalar():
    assert run("y = x' + x.'';", x=2.0)["y"] == 4.0


# --- students' slips: message, line and column ---------------------------------------------------

PID_WITH_MISSING_END = """\
e = PitchSetpoint - Pitch;
u = Gain1*e;
if u > 100
    u = 100;
CommandL = u;
CommandR = u;
"""


def test_missing_end_names_the_if_and_its_line():
    err = error_of(PID_WITH_MISSING_END)
    assert err.message == "if opened at line 3 has no matching end"
    assert (err.line, err.column) == (3, 1)
    assert str(err) == "ctl.m:3:1: if opened at line 3 has no matching end"


def test_missing_end_of_an_inner_loop():
    err = error_of("s = 0;\nfor k = 1:3\n  while s < k\n    s = s + 1;\nend\n")
    assert err.message == "for opened at line 2 has no matching end"
    assert (err.line, err.column) == (2, 1)


def test_else_if_written_as_two_words_gets_a_hint():
    err = error_of("if Roll > 0\n  u = 1;\nelse if Roll < 0\n  u = 2;\nend\n")
    assert err.message == ("if opened at line 1 has no matching end; 'else if' at line 3 opens a "
                           "new if that needs its own end (did you mean elseif?)")
    assert (err.line, err.column) == (1, 1)


def test_assignment_used_as_comparison():
    err = error_of("if Pitch = 0\n  CommandL = 0;\nend\n")
    assert "use == to compare" in err.message
    assert (err.line, err.column) == (1, 10)
    err = error_of("u = 0;\nwhile u = 1\nend\n")
    assert "use == to compare" in err.message and (err.line, err.column) == (2, 9)


def test_c_style_not_equal():
    err = error_of("u = 0;\nif Pitch != 0\n  u = 1;\nend\n")
    assert err.message == "MATLAB writes not-equal as ~="
    assert (err.line, err.column) == (2, 10)
    err = error_of("u = !Pitch;")
    assert "MATLAB writes logical not as ~" in err.message and (err.line, err.column) == (1, 5)


def test_saturation_function_that_does_not_exist():
    err = error_of("u = Gain1*(PitchSetpoint - Pitch);\nCommandL = sat(u, 0, 100);\n")
    assert err.message.startswith("sat is not a MathScript built-in")
    assert "the node accepts only abs, acos," in err.message
    assert "write the saturation with if/else or min/max" in err.message
    assert (err.line, err.column) == (2, 12)


def test_persistent_variables():
    err = error_of("persistent integrator\nintegrator = 0;\n")
    assert err.message == ("the MathScript node has no persistent variables; keep state in "
                           "Variable1..Variable4")
    assert (err.line, err.column) == (1, 1)
    err = error_of("x = 1;\n  persistent\n")
    assert "no persistent variables" in err.message and (err.line, err.column) == (2, 3)


@pytest.mark.parametrize("text, needle, place", [
    ("function u = ctrl(x)\n  u = x;\nend\n", "function definitions are not allowed", (1, 1)),
    ("global K\n", "no global variables; keep state in Variable1..Variable4", (1, 1)),
    ("x = 1;\neval('x = 2');\n", "eval runs text as code", (2, 1)),
    ("y = feval('sin', 1);\n", "feval runs text as code", (1, 5)),
    ("evalin('base', 'x');\n", "evalin runs text as code", (1, 1)),
    ("f = fopen('log.txt');\n", "fopen reads or writes files", (1, 5)),
    ("fprintf('%f\\n', Pitch);\n", "fprintf prints; the node's controller", (1, 1)),
    ("disp(Pitch)\n", "disp prints", (1, 1)),
    ("disp Pitch\n", "disp prints", (1, 1)),
    ("load gains.mat\n", "load reads or writes files", (1, 1)),
    ("save('s.mat')\n", "save reads or writes files", (1, 1)),
    ("clear all\n", "clear is a MATLAB command", (1, 1)),
    ("clc\nu = 1;\n", "clc is a MATLAB command", (1, 1)),
    ("error('too big')\n", "error would stop the controller in flight", (1, 1)),
    ("return\n", "return is not part of wblab's MathScript subset", (1, 1)),
    ("switch Roll\n  case 0\n    u = 1;\nend\n", "switch is not part of", (1, 1)),
    ("try\n  u = 1;\ncatch\nend\n", "try is not part of", (1, 1)),
    ("u = [1 2];\n", "matrices are not supported by wblab's MathScript subset", (1, 5)),
    ("[a, b] = max(1, 2);\n", "matrices are not supported", (1, 1)),
    ("u = zeros(2);\n", "zeros makes arrays; matrices are not supported", (1, 5)),
    ("u = {1};\n", "cell arrays are not supported", (1, 5)),
    ("u = s.gain;\n", "structs (x.field) are not supported", (1, 6)),
    ("f = @(x) x;\n", "function handles (@) are not supported", (1, 5)),
    ("u = 2 \\ 4;\n", "left division", (1, 7)),
    ("# comment\n", "MATLAB comments start with %", (1, 1)),
    ("u = 1;\nu += 1;\n", "MATLAB has no +=", (2, 3)),
    ("u = 1;\nu++\n", "MATLAB has no ++", (2, 4)),
    ("u = 2**3;\n", "MATLAB writes power as ^, not **", (1, 6)),
    ("u = 3i;\n", "complex numbers are not supported", (1, 5)),
    ("u = i;\n", "i is the imaginary unit in MATLAB", (1, 5)),
    ("u = 'text';\n", "strings are not supported", (1, 5)),
    ("u = 'unterminated;\n", "a string must end on the line it starts on", (1, 5)),
    ("u = 1;\nu(2) = 3;\n", "only a plain variable can be assigned", (2, 6)),
    ("u = 1;\nv = u(1);\n", "u(...) indexes the variable u", (2, 5)),
    ("u = 1 +\n 2;\n", "end this one with ...", (1, 8)),
    ("u = 1 2;\n", "an operator or a separator (; or a new line) is missing", (1, 7)),
    ("if Roll > 0 u = 1; end\n", "put a comma or a new line after the if condition", (1, 13)),
    ("u = 1;\nend\n", "end without a matching if, for or while", (2, 1)),
    ("else\n  u = 1;\n", "else without a matching if", (1, 1)),
    ("if Roll\n a=1;\nelse\n a=2;\nelse\n a=3;\nend\n", "else after else", (5, 1)),
    ("break\n", "break outside a for or while loop", (1, 1)),
    ("u = sin;\n", "sin is a function: call it with its arguments, sin(x)", (1, 5)),
    ("u = atan2(1);\n", "atan2 takes 2 arguments here (atan2(y, x)), not 1", (1, 5)),
    ("u = max(1, 2, 3);\n", "max takes 2 arguments here (max(a, b)), not 3", (1, 5)),
    ("u = abs();\n", "abs takes 1 argument here (abs(x)), not 0", (1, 5)),
    ("u = pi(2);\n", "pi takes no arguments", (1, 5)),
    ("u = Sin(Roll);\n", "did you mean sin?", (1, 5)),
    ("u = Rol * 2;\n", "Rol is undefined: it is not one of the node's inputs and the program never "
                       "assigns it (did you mean Roll?)", (1, 5)),
    ("u = e;\ne = 1;\n", "e is used before it is assigned (its first assignment is at line 2)", (1, 5)),
])
def test_slips_and_refusals(text, needle, place):
    err = error_of(text)
    assert needle in err.message
    assert (err.line, err.column) == place
    assert str(err).startswith(f"ctl.m:{place[0]}:{place[1]}: ")
    assert isinstance(err, WblabError) and err.filename == "ctl.m"


def test_a_variable_may_shadow_a_refused_function_name():
    # Students call a running total "sum" and a setpoint "input"; only calling them is refused.
    out = run("sum = 0;\nfor k = 1:3\n  sum = sum + k;\nend\ninput = sum;\n")
    assert out["input"] == 6.0
    assert run("for i = 1:2\n  j = i;\nend\n")["j"] == 2.0


def test_a_constant_name_assigned_by_the_program_is_a_variable():
    assert run("pi = 3;\ny = 2*pi;")["y"] == 6.0
    assert run("y = 2*pi;")["y"] == 2 * math.pi


def test_deep_nesting_is_refused_not_a_crash():
    for text in ("y = " + "-" * 400 + "1;", "y = " + " + ".join(["1"] * 400) + ";",
                 "y = 1;\n" + "if y\n" * 60 + "end\n" * 60,
                 "y = 1;\n" + "".join(f"for k{d} = 1:1\n" for d in range(20)) + "end\n" * 20):
        err = error_of(text)
        assert "nest" in err.message
    assert run("y = " + "(" * 300 + "1" + ")" * 300 + ";")["y"] == 1.0


# --- the node's interface table --------------------------------------------------------------------

def test_interface_table_holds_the_guides_terminals():
    names = [t.name for t in interface.TERMINALS]
    assert names == [
        "Roll", "Pitch", "Yaw", "RollRate", "PitchRate", "YawRate",
        "GyroX", "GyroY", "GyroZ", "AccelX", "AccelY", "AccelZ",
        "RollSetpoint", "PitchSetpoint", "YawSetpoint", "TrajectoryData", "dt", "ElapsedTime",
        *(f"Gain{k}" for k in range(1, 10)), *(f"Variable{k}" for k in range(1, 5)),
        "CommandL", "CommandR",
    ]
    by = interface.BY_NAME
    assert by["Roll"].unit == "rad" and by["YawRate"].unit == "rad/s"
    assert by["dt"].unit == "ms" and by["ElapsedTime"].unit == "ms"
    assert by["PitchSetpoint"].unit == "deg"
    assert set(interface.STATE_NAMES) == {"Variable1", "Variable2", "Variable3", "Variable4"}
    assert set(interface.STATE_NAMES) <= set(interface.INPUT_NAMES) & set(interface.OUTPUT_NAMES)
    assert set(interface.OUTPUT_NAMES) == {*interface.STATE_NAMES, "CommandL", "CommandR"}
    assert "CommandL" not in interface.INPUT_NAMES
    assert all(t.meaning and t.unit for t in interface.TERMINALS)


def test_default_inputs_are_the_nodes():
    prog = compile_mathscript("CommandL = Gain1*(PitchSetpoint - Pitch) + Variable1;")
    assert prog.used == ("Gain1", "PitchSetpoint", "Pitch", "Variable1")
    assert prog.assigned == ("CommandL",)


def test_the_builtin_whitelist():
    assert sorted(BUILTINS) == sorted(
        "sin cos tan asin acos atan atan2 sinh cosh tanh abs sqrt exp log log10 min max sign "
        "floor ceil round fix mod rem hypot".split())
    assert set(runtime.FUNCTIONS) == set(BUILTINS)  # each has its implementation


# --- random text ---------------------------------------------------------------------------------

_TOKENS = ["x", "y", "Roll", "u", "sin", "max", "mod", "sat", "pi", "NaN", "Inf", "1", "0", "2.5",
           ".5", "1e-3", "+", "-", "*", "/", "^", ".^", "./", "==", "~=", "<", ">=", "~", "&", "|",
           "&&", "||", "=", "(", ")", ",", ";", "\n", "if", "elseif", "else", "end", "for", "while",
           "break", "continue", ":", "'", "%", "...", "[", "]", "!", "persistent", "function",
           "'s'", " ", "%{\n", "\n%}\n", "i", "disp"]


def _run_everything(text: str) -> None:
    try:
        prog = compile_mathscript(text, "fuzz.m", step_limit=2_000, inputs=("x", "y", "Roll"))
    except MathScriptError:
        return
    for values in ({"x": 1.0, "y": -2.0, "Roll": 0.0}, {"x": math.nan, "y": 0.0, "Roll": math.inf}):
        try:
            prog.run(values)
        except MathScriptError:
            pass


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(max_size=80))
def test_random_text_raises_only_mathscript_errors(text):
    _run_everything(text)


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.sampled_from(_TOKENS), max_size=30).map(" ".join))
def test_random_token_soup_raises_only_mathscript_errors(text):
    _run_everything(text)
