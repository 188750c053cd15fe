"""The exported Lab 7 controller: the same PWM as the Python PID step by step, an independent engine
(GNU Octave) agreeing with wblab's interpreter, and the header the hardware's users read."""

import re
import shutil
import subprocess

import numpy as np
import pytest
from cli_helpers import assert_one_line_error, run

from wblab import __version__
from wblab.controllers.reference import reference_controller
from wblab.design.presets import default_gains
from wblab.mathscript import interface
from wblab.mathscript.exporter import GAIN_SLOTS, export_pid, gain_slots
from wblab.mathscript.wbrt import MathScriptController
from wblab.params import Params
from wblab.signals import parse_signal
from wblab.sim import simulate

P = Params()
G = default_gains("pid", P)
SCENARIOS = [("step:30@1", "0", 12.0), ("0", "step:50@1", 20.0), ("square:15:0.1", "step:-40@2", 15.0)]


def _fly(ctrl, th, ps, duration, plant=P):
    return simulate(ctrl, plant, duration=duration, theta_ref=parse_signal(th), psi_ref=parse_signal(ps))


@pytest.mark.parametrize("derivative", ["dirty", "rates"])
@pytest.mark.parametrize("inline", [False, True])
@pytest.mark.parametrize("th, ps, duration", SCENARIOS)
def test_exported_controller_matches_python_pid_step_by_step(derivative, inline, th, ps, duration):
    text = export_pid(P, G, derivative=derivative, inline_gains=inline)
    ms = MathScriptController(text, 0.01, gain_slots(G))
    py = reference_controller("pid", P, 0.01, G, derivative)
    a, b = _fly(py, th, ps, duration), _fly(ms, th, ps, duration)
    assert np.max(np.abs(a.u_cmd - b.u_cmd)) <= 1e-9
    assert np.max(np.abs(a.x - b.x)) <= 1e-9


def test_exported_controller_matches_with_a_mismatched_plant():
    plant = P.with_overrides(km=P.km * 0.9)
    ms = MathScriptController(export_pid(P, G), 0.01, gain_slots(G))
    py = reference_controller("pid", P, 0.01, G)
    a, b = _fly(py, "step:20@1", "step:30@1", 20, plant), _fly(ms, "step:20@1", "step:30@1", 20, plant)
    assert np.max(np.abs(a.u_cmd - b.u_cmd)) <= 1e-9


def test_header_lists_gains_and_variables():
    text = export_pid(P, G, source="gains.toml")
    lines = text.splitlines()
    assert lines[0].startswith("% whirlybird_ctrl.m") and f"wblab {__version__}" in lines[1]
    assert "gains.toml" in lines[1]
    gain_lines = [ln for ln in lines if re.match(r"% Gain\d = ", ln)]
    assert len(gain_lines) == 9
    for i, (ln, (name, meaning)) in enumerate(zip(gain_lines, GAIN_SLOTS), start=1):
        assert re.fullmatch(rf"% Gain{i} = (\S+)  {name}: .+", ln), ln
        assert float(ln.split()[3]) == getattr(G, name)
    assert sum(1 for ln in lines if re.match(r"% Variable[1-4] = ", ln)) == 4
    # Only the node's four state slots carry state; no function, no persistent.
    assert not re.search(r"\b(function|persistent|global)\b", text)
    assigned = set(re.findall(r"^\s*(\w+)\s*=", text, re.M))
    node_terms = {t.name for t in interface.TERMINALS}
    assert assigned & node_terms == {"Variable1", "Variable2", "Variable3", "Variable4", "CommandL", "CommandR"}


def _recorded_inputs(text, n=400):
    """Node inputs of a recorded WBRT run, and what wblab's interpreter answered at each call."""
    ms = MathScriptController(text, 0.01, gain_slots(G))
    rows, outs = [], []
    orig = ms.fast

    def spy(*args):
        out = orig(*args)
        rows.append(args)
        outs.append(out[:2])
        return out

    ms.fast = spy
    simulate(ms, P, duration=(n - 1) * 0.01, theta_ref=parse_signal("step:25@0.5"),
             psi_ref=parse_signal("step:30@1"))
    return rows, np.array(outs)


@pytest.mark.skipif(shutil.which("octave-cli") is None,
                    reason="GNU Octave (octave-cli) is not installed; CI installs it (.ci/run)")
@pytest.mark.parametrize("inline", [False, True])
def test_octave_runs_the_exported_file_like_the_interpreter(tmp_path, inline):
    text = export_pid(P, G, inline_gains=inline)
    rows, want = _recorded_inputs(text)
    names = interface.INPUT_NAMES
    data = tmp_path / "inputs.txt"
    np.savetxt(data, np.array(rows), fmt="%.17g")
    body = "\n".join("    " + ln for ln in text.splitlines())
    carried = [n for n in interface.STATE_NAMES]
    driver = [f"X = load('{data}');", "for k = 1:rows(X)"]
    for j, name in enumerate(names, start=1):
        if name in carried:
            driver.append(f"    if k == 1, {name} = X(k, {j}); end")
        else:
            driver.append(f"    {name} = X(k, {j});")
    driver += [body, "    printf('%.17g %.17g\\n', CommandL, CommandR);", "end"]
    script = tmp_path / "driver.m"
    script.write_text("\n".join(driver) + "\n")
    out = subprocess.run(["octave-cli", "--no-gui", "--quiet", "--norc", str(script)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    got = np.array([[float(v) for v in ln.split()] for ln in out.stdout.strip().splitlines()])
    assert got.shape == want.shape
    assert np.max(np.abs(got - want)) <= 1e-9


def test_cli_export_and_fly(tmp_path):
    g, m = tmp_path / "g.toml", tmp_path / "w.m"
    assert run("design", "pid", "--out", g).exit_code == 0
    r = run("export", "mathscript", "--gains", g, "-o", m)
    assert r.exit_code == 0 and "Gain1 = " in r.stdout and m.exists()
    r = run("simulate", "--controller", m, "--gains", g, "--theta-ref", "step:20@1", "--duration", "25", "--json")
    assert r.exit_code == 0, r.stderr
    import json

    assert json.loads(r.stdout)["final_deg"][1] == pytest.approx(20, abs=0.5)


def test_cli_bad_mathscript_file(tmp_path):
    m = tmp_path / "bad.m"
    m.write_text("persistent x\nCommandL = 0;\nCommandR = 0;\n")
    assert_one_line_error(run("simulate", "--controller", m, "--duration", "1"), "persistent")


def test_gain_overrides_reach_the_node(tmp_path):
    from wblab.controllers.registry import make_controller, parse_gain_overrides

    m = tmp_path / "w.m"
    m.write_text(export_pid(P, G))
    g = tmp_path / "g.toml"
    from wblab.design.gains import write_gains

    write_gains(g, G, {"method": "pid"})
    ms, _ = make_controller(str(m), P, 0.01, g, gain_overrides=parse_gain_overrides(["3=0", "8=0.0"]))
    py = reference_controller("pid", P, 0.01, G.replace(ki_theta=0.0, ki_psi=0.0))
    a, b = _fly(py, "step:20@1", "step:30@1", 10), _fly(ms, "step:20@1", "step:30@1", 10)
    assert np.max(np.abs(a.u_cmd - b.u_cmd)) <= 1e-9


@pytest.mark.parametrize("item", ["10=1", "x=1", "3", "3=abc", "3=inf"])
def test_bad_gain_overrides(tmp_path, item):
    m = tmp_path / "w.m"
    m.write_text(export_pid(P, G))
    assert_one_line_error(run("simulate", "--controller", m, "--gain", item), "--gain")
