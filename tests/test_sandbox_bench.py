"""Smoke test of ``bench/bench_sandbox.py --quick --json``: it runs and reports finite positive
figures for every isolation mode that runs here. Timings are never asserted."""

import json
import math
import subprocess
import sys
from pathlib import Path

from wblab.grade.sandbox import bubblewrap_available

BENCH = Path(__file__).resolve().parents[1] / "bench" / "bench_sandbox.py"


def test_quick_json_has_finite_figures_for_each_mode():
    proc = subprocess.run([sys.executable, str(BENCH), "--quick", "--json"], capture_output=True,
                          text=True, timeout=180)  # a hang guard, not a timing assertion
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    modes = [m["mode"] for m in out["modes"]]
    assert modes == (["bubblewrap"] if bubblewrap_available() else []) + ["process"]
    for m in out["modes"]:
        for key in ("startup_ms", "period_us_1", "period_us_4", "ratio_1", "ratio_4"):
            assert math.isfinite(m[key]) and m[key] > 0
