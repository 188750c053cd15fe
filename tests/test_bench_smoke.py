"""Smoke test of the plant benchmark (issue 2): ``bench/bench_plant.py --quick --json`` runs and
its JSON has the promised structure.

Timings are never asserted (they depend on the machine and its load); only that each is a finite
positive number. Accuracy is a correctness property of the plant, so wblab's error against the
tight DOP853 reference is asserted.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "bench" / "bench_plant.py"
METHODS = {
    "wblab", "wblab-2", "controlbook", "python-control", "solve_ivp-RK45", "solve_ivp-DOP853",
    "reference",
}


def _run_quick():
    # --quick flies 10 s; every leg, python-control included, fits well inside the time a smoke
    # test may take, so --skip-slow is not needed here.
    proc = subprocess.run(
        [sys.executable, str(BENCH), "--quick", "--json"],
        capture_output=True, text=True, timeout=120,  # a hang guard, not a timing assertion
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_quick_json_has_every_method_with_finite_numbers():
    out = _run_quick()
    methods = {m["key"]: m for m in out["methods"]}
    assert METHODS <= set(methods)
    periods = out["scenario"]["periods"]
    assert periods == 1000  # 10 s at 100 Hz
    for key, m in methods.items():
        for field in ("wall_s", "per_period_us", "ratio_vs_wblab"):
            assert math.isfinite(m[field]) and m[field] > 0, (key, field, m[field])
        assert math.isfinite(m["max_err"]) and m["max_err"] >= 0, (key, m["max_err"])
    assert methods["reference"]["max_err"] == 0.0
    assert methods["wblab"]["ratio_vs_wblab"] == 1.0

    # Accuracy of the plant: RK4 at Ts = 0.01 tracks the tight reference closely, and the
    # controlbook baseline, the same equations and the same RK4, agrees with it to rounding.
    assert methods["wblab"]["max_err"] < 1e-6
    assert methods["wblab-2"]["max_err"] < methods["wblab"]["max_err"]
    assert math.isclose(methods["controlbook"]["max_err"], methods["wblab"]["max_err"],
                        rel_tol=1e-6)

    goals = {g["vs"]: g for g in out["goals"]}
    assert set(goals) == {"controlbook", "python-control"}
    assert all(g["verdict"] in ("PASS", "FAIL") for g in goals.values())
    assert set(out["startup_s"]) and all(
        math.isfinite(v) and v > 0 for v in out["startup_s"].values()
    )


def test_grade_benchmark_baseline_scores_like_the_grader():
    """Issue 12: the benchmark's in-process baseline scores with the grader's own rules, so on a
    small class its scores equal the sandboxed grader's and it exits 0 (it exits 1 otherwise)."""
    proc = subprocess.run(
        [sys.executable, str(BENCH.parent / "bench_grade.py"), "--students", "3", "--jobs", "2",
         "--json"], capture_output=True, text=True, timeout=300)  # a hang guard only
    assert proc.returncode == 0, proc.stderr
    rows = json.loads(proc.stdout)["rows"]
    graded = [r for name, r in rows.items() if name.startswith("wblab grade")]
    assert graded and all(r["same_scores_as_naive"] is True for r in graded)
    loaded = [r for name, r in rows.items() if "busy loops" in name]
    assert loaded and all(r["differences_vs_idle"] == 0 for r in loaded)  # issue 10


def test_grade_benchmark_names_the_students_whose_scores_differ(capsys):
    sys.path.insert(0, str(BENCH.parent))
    import bench_grade

    assert bench_grade.differing(["a", "b"], [1.0, 2.0], [1.0, 2.0]) == []
    assert bench_grade.differing(["a", "b"], [1.0, float("nan")], [1.0, 2.0]) == ["b"]
    assert bench_grade.differing(["a", "b"], [1.0], [1.0, 2.0]) == ["a", "b"]
    import pytest

    with pytest.raises(SystemExit) as exc:
        bench_grade._fail_if_different({"process": ["b"]})
    assert exc.value.code == 1 and "same scores: False" in capsys.readouterr().err


def test_cli_benchmark_measures_every_command_and_each_goal():
    """Issue 15's benchmark runs, measures each command as a whole process and states each goal
    as a ratio (it measures; whether a goal passes is the bench's output, not a test)."""
    proc = subprocess.run([sys.executable, str(BENCH.parent / "bench_cli.py"), "--rounds", "1", "--json"],
                          capture_output=True, text=True, timeout=600)  # a hang guard only
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert {"bare", "wblab design pid", "wblab check", "controlbook 600 s"} <= set(out["wall_s"])
    assert all(math.isfinite(v) and v > 0 for v in out["wall_s"].values())
    assert len(out["goals"]) == 8 and all(isinstance(g["pass"], bool) for g in out["goals"])


def test_cli_benchmark_refuses_to_time_a_failing_command(monkeypatch):
    """A command that errors would be timed as an instant answer (an install pointing at a
    removed folder answers in 0.06 s): the benchmark stops and names it instead."""
    import importlib.util

    import pytest

    spec = importlib.util.spec_from_file_location("bench_cli", BENCH.parent / "bench_cli.py")
    bench_cli = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench_cli)
    monkeypatch.setattr(bench_cli, "commands", lambda: {
        "bare": [sys.executable, "-c", "pass"],
        "broken": [sys.executable, "-c", "import sys; sys.exit('no module named wblab')"]})
    with pytest.raises(bench_cli.CommandFailed, match="'broken' exited 1: no module named wblab"):
        bench_cli.measure(1)
