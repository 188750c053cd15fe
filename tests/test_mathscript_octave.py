"""wblab's MathScript against an independent engine, GNU Octave (issue 5): the same programs with
the same inputs give the same outputs to 1e-12 relative, and fail (NaN as a logical) together.

All programs run in one Octave process (each start costs a few tenths of a second).
"""

from __future__ import annotations

import math
import random
import shutil
import subprocess
from dataclasses import dataclass, field

import pytest

from test_mathscript_programs import VALUES, random_program, same
from wblab.mathscript import MathScriptError, compile_mathscript, interface
from wblab.mathscript.examples import PID_CONTROLLER, PID_GAINS

OCTAVE = shutil.which("octave-cli")
pytestmark = pytest.mark.skipif(OCTAVE is None, reason="GNU Octave (octave-cli) is absent; CI installs it")


@dataclass
class Case:
    """One program run with one or more workspaces of inputs, one after another (state carries)."""

    label: str
    text: str
    calls: list[dict[str, float]]
    outputs: tuple[str, ...]
    ours: list = field(default_factory=list)  # per call: a tuple of outputs, or the error


def _literal(v: float) -> str:
    if math.isnan(v):
        return "NaN"
    if math.isinf(v):
        return "Inf" if v > 0 else "-Inf"
    return repr(v)


BUILTINS_PROGRAM = """\
r1 = sin(x) + cos(x) + tan(x/7) + atan(x) + atan2(x, -3) + sinh(x/3) + cosh(x/4) + tanh(x);
r2 = asin(x/10) + acos(-x/10) + abs(x) + sqrt(abs(x)) + exp(x/5) + log(abs(x) + 1) + log10(abs(x) + 2);
r3 = min(x, 1) + max(x, -1) + sign(x) + floor(x) + ceil(x) + round(x) + fix(x) + hypot(x, 4);
r4 = mod(x, 3) + mod(x, -2.5) + rem(x, 3) + rem(x, -2.5) + mod(x, 2*pi) + rem(x, 0.1) + mod(x, 0);
r5 = round(x + 0.5) + round(-x - 0.5) + 1/(x - x) + (x - x)/0 + mod(6*pi, 2*pi) + x^-2 + (-x)^3;
"""

RANGES_PROGRAM = """\
s = 0; n = 0;
for k = 0:0.1:1
  s = s + k; n = n + 1;
end
for k = 1.8:0.05:1.9
  s = s + k; n = n + 1;
end
for k = 10:-3:-2
  if mod(k, 2) == 0, continue, end
  s = s + k; n = n + 1;
end
t = 0;
while t < 100
  t = t*2 + 1;
  if t > x, break, end
end
for a = 1:3
  for b = a:3
    t = t + a*b;
  end
end
"""

PRECEDENCE_PROGRAM = """\
p1 = -2^2; p2 = 2^3^2; p3 = 2^-1; p4 = -2^-2; p5 = 2^-3^2; p6 = ~0 == 5; p7 = 1 < 2 < 3;
p8 = 3 > 2 > 1; p9 = 1 | 0 & 0; p10 = 1 || 0 && 0; p11 = 2 * -x^2; p12 = - -x; p13 = x' + x.';
p14 = 1e-3 + .5 + 3. + 1E2; p15 = (x > 0) + (x >= 0) + (x == 1) + (x ~= 1) + true - false;
"""

NAN_CONDITIONS = [
    "y = 0;\nif x\n  y = 1;\nend\n",
    "y = ~x;\n",
    "y = x && 1;\n",
    "y = 0 | x;\n",
    "y = 0;\nif (1 | x) && 1\n  y = 1;\nend\n",   # & and | beneath && are element-wise
    "y = 0;\nwhile x\n  y = 1;\nend\n",
]


def _pid_calls(count: int, seed: int) -> list[dict[str, float]]:
    rnd = random.Random(seed)
    calls = []
    for k in range(count):
        inputs = dict.fromkeys(interface.INPUT_NAMES, 0.0) | PID_GAINS
        inputs |= {name: rnd.uniform(-0.6, 0.6) for name in ("Roll", "Pitch", "Yaw")}
        inputs |= {name: rnd.uniform(-0.1, 0.1) for name in ("RollRate", "PitchRate", "YawRate")}
        inputs |= {"PitchSetpoint": 15.0, "YawSetpoint": -20.0, "dt": 10.0, "ElapsedTime": 10.0 * k}
        calls.append(inputs)
    return calls


def _cases() -> list[Case]:
    pid_outputs = interface.OUTPUT_NAMES + ("F", "tau", "phi_c")
    cases = [
        Case("pid", PID_CONTROLLER, _pid_calls(40, seed=11), pid_outputs),
        Case("builtins", BUILTINS_PROGRAM, [{"x": v} for v in (-7.25, -2.5, -0.5, 0.0, 0.3, 2.5, 9.0)],
             ("r1", "r2", "r3", "r4", "r5")),
        Case("ranges", RANGES_PROGRAM, [{"x": 5.0}, {"x": 50.0}], ("s", "n", "t")),
        Case("precedence", PRECEDENCE_PROGRAM, [{"x": 1.5}, {"x": -1.0}],
             tuple(f"p{k}" for k in range(1, 16))),
    ]
    cases += [Case(f"nan-{k}", text, [{"x": math.nan}], ("y",)) for k, text in enumerate(NAN_CONDITIONS)]
    rnd = random.Random(2024)
    for k in range(50):
        text, outputs = random_program(rnd)
        inputs = {name: rnd.choice(VALUES) for name in ("x1", "x2", "x3")}
        cases.append(Case(f"random-{k}", text, [inputs], outputs))
    return cases


def _run_ours(case: Case) -> None:
    names = tuple(case.calls[0])
    program = compile_mathscript(case.text, f"{case.label}.m", inputs=names)
    state: dict[str, float] = {}
    for inputs in case.calls:
        try:
            out = program.run(inputs | state)
        except MathScriptError as err:
            case.ours.append(err)
            continue
        state = {name: out[name] for name in interface.STATE_NAMES if name in out}
        case.ours.append(tuple(out[name] for name in case.outputs))


def _octave_script(cases: list[Case]) -> str:
    lines = ["1;", "function zz_show(v)",
             "  if ~isreal(v), printf('complex\\n'); else, printf('%.17g\\n', v); end", "end"]
    # Octave's atan2, mod, rem and hypot refuse logical arguments, which MATLAB (and the node)
    # take as 0 and 1: shims that convert, so that the comparison is of values only.
    lines += [f"function r = {f}(x, y), r = builtin('{f}', double(x), double(y)); end"
              for f in ("atan2", "mod", "rem", "hypot")]
    for index, case in enumerate(cases):
        lines.append("clear;")
        for call, inputs in enumerate(case.calls):
            # A call's Variable1..4 come from the previous call, as on the node.
            carried = set(interface.STATE_NAMES) if call else set()
            lines += [f"{name} = {_literal(v)};" for name, v in inputs.items() if name not in carried]
            lines += ["try", case.text, f"printf('@@ {index} {call} ok\\n');"]
            lines += [f"zz_show({name});" for name in case.outputs]
            lines += ["catch zz_err", f"printf('@@ {index} {call} error %s\\n', zz_err.message);", "end"]
    return "\n".join(lines) + "\n"


def _parse_octave(stdout: str) -> dict[tuple[int, int], list[str] | str]:
    results: dict[tuple[int, int], list[str] | str] = {}
    current = None
    for line in stdout.splitlines():
        if line.startswith("@@ "):
            _, index, call, status, *rest = line.split(" ")
            current = (int(index), int(call))
            results[current] = [] if status == "ok" else "error " + " ".join(rest)
        elif current is not None and isinstance(results[current], list):
            results[current].append(line.strip())
    return results


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    cases = _cases()
    for case in cases:
        _run_ours(case)
    script = tmp_path_factory.mktemp("octave") / "cases.m"
    script.write_text(_octave_script(cases))
    proc = subprocess.run([OCTAVE, "--no-gui", "--quiet", "--no-window-system", str(script)],
                          capture_output=True, text=True, timeout=120)
    return cases, _parse_octave(proc.stdout), proc.stderr


def test_octave_ran_every_call(compared):
    cases, octave, stderr = compared
    expected = {(i, k) for i, case in enumerate(cases) for k in range(len(case.calls))}
    assert set(octave) == expected, stderr[-2000:]


def test_outputs_match_octave(compared):
    cases, octave, _ = compared
    checked = 0
    for index, case in enumerate(cases):
        for call, ours in enumerate(case.ours):
            theirs = octave[(index, call)]
            if isinstance(ours, MathScriptError):
                if "result is complex" in ours.message:
                    continue  # Octave computes on with complex numbers; wblab refuses them
                assert isinstance(theirs, str) and "NaN" in theirs and "logical" in theirs, (
                    case.label, call, ours, theirs)
                continue
            assert isinstance(theirs, list), (case.label, call, theirs, case.text)
            assert len(theirs) == len(ours), (case.label, call, theirs)
            for name, mine, text in zip(case.outputs, ours, theirs):
                assert text != "complex" and same(mine, float(text), rel=1e-12), (
                    case.label, call, name, mine, text, case.text)
                checked += 1
    assert checked > 400  # most programs run to the end in both engines


def test_nan_conditions_fail_in_both(compared):
    cases, octave, _ = compared
    for index, case in enumerate(cases):
        if case.label.startswith("nan-"):
            assert isinstance(case.ours[0], MathScriptError), case.text
            assert "NaN's cannot be converted to logicals" in case.ours[0].message
            assert isinstance(octave[(index, 0)], str), (case.text, octave[(index, 0)])
