"""What the grader's sandbox costs per submission (issue 7): start-up, and each loop period's round trip.

For each isolation mode (bubblewrap when it runs here, and the confined process), with a small PD
controller that imports numpy (as most students' do):

  start-up     from ``SandboxSession(...)`` to the first loop period's reply: copying the
               submission, leasing a uid, starting the sandbox and Python, importing the
               controller and numpy, building the controllers, one period. Median of several.
  per period   one ``step()`` for all scenarios in lock-step (1 and 4 scenarios): the parent
               packs the observations, the child calls ``update`` for each and packs the
               commands, the parent checks them. Mean over many periods, best of a few runs.
  in-process   the same controller's ``update`` called in this process for the same scenarios,
               the cost the sandbox adds to; the ratio is sandbox / in-process.

Times are wall-clock on this machine under its present load; only the ratios travel.

    python bench/bench_sandbox.py [--quick] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace

from wblab.controllers.loader import load_controller_class
from wblab.grade.sandbox import Limits, SandboxSession, bubblewrap_available

CONTROLLER = '''
import math
import numpy as np


class Controller:
    def __init__(self, params, ts):
        self.kp, self.kd, self.fe = params.kp, params.kd, params.fe

    def update(self, t, state, ref):
        e = ref[0] - state[1]
        u = self.fe + self.kp * e - self.kd * state[4] + 0.01 * math.sin(t)
        tau = float(np.clip(-2.0 * state[0] - 0.1 * state[3], -5, 5))
        return u + tau, u - tau
'''
PARAMS = {"kp": 2.0, "kd": 0.5, "fe": 47.83}
TS = 0.01


def _obs(k: int, n: int) -> list[list[float]]:
    t = k * TS
    return [[t, 0.01 * i, 0.05 * math.sin(t), 0.0, 0.0, 0.1, 0.0, 0.2, 0.1, 0, 0, 0, 0, 0, 9.81]
            for i in range(n)]


def startup(folder: Path, mode: str, repeats: int) -> float:
    """Median seconds from constructing a session to the first period's reply."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        with SandboxSession(folder, kind="python", controller_params=PARAMS, ts=TS, n_scenarios=1,
                            limits=Limits(), isolation=mode) as s:
            s.start()
            s.step(_obs(0, 1))
            times.append(time.perf_counter() - t0)
    return statistics.median(times)


def per_period_sandbox(folder: Path, mode: str, n: int, periods: int, runs: int) -> float:
    """Best-of-``runs`` mean microseconds per ``step()`` for ``n`` scenarios."""
    rows = [_obs(k, n) for k in range(periods)]
    best = math.inf
    with SandboxSession(folder, kind="python", controller_params=PARAMS, ts=TS, n_scenarios=n,
                        limits=Limits(), isolation=mode) as s:
        s.start()
        for k in range(50):  # warm-up
            s.step(rows[k % periods])
        for _ in range(runs):
            t0 = time.perf_counter()
            for r in rows:
                s.step(r)
            best = min(best, (time.perf_counter() - t0) / periods * 1e6)
        assert not s.failures
    return best


def per_period_in_process(folder: Path, n: int, periods: int, runs: int) -> float:
    cls = load_controller_class(folder / "controller.py")
    ctrls = [cls(SimpleNamespace(**PARAMS), TS) for _ in range(n)]
    rows = [_obs(k, n) for k in range(periods)]
    best = math.inf
    for _ in range(runs):
        t0 = time.perf_counter()
        for r in rows:
            for c, o in zip(ctrls, r):
                u = c.update(o[0], tuple(o[1:7]), (o[7], o[8]))
                float(u[0]), float(u[1])
        best = min(best, (time.perf_counter() - t0) / periods * 1e6)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = ap.parse_args()
    repeats, periods, runs = (3, 300, 2) if args.quick else (10, 3000, 3)

    modes = (["bubblewrap"] if bubblewrap_available() else []) + ["process"]
    with tempfile.TemporaryDirectory(prefix="wblab-bench-sandbox-") as tmp:
        folder = Path(tmp)
        (folder / "controller.py").write_text(CONTROLLER)
        inproc = {n: per_period_in_process(folder, n, periods, runs) for n in (1, 4)}
        rows = []
        for mode in modes:
            row = {"mode": mode, "startup_ms": startup(folder, mode, repeats) * 1e3}
            for n in (1, 4):
                us = per_period_sandbox(folder, mode, n, periods, runs)
                row[f"period_us_{n}"] = us
                row[f"ratio_{n}"] = us / inproc[n]
            rows.append(row)

    result = {"machine": platform.platform(), "python": sys.version.split()[0], "periods": periods,
              "in_process_period_us": {str(n): v for n, v in inproc.items()}, "modes": rows}
    if args.json:
        print(json.dumps(result, indent=2))
        return
    print(f"sandbox cost per submission ({periods} periods per run, best of {runs}; start-up median of {repeats})")
    print(f"{'isolation':<12}{'start-up':>12}{'1 scenario':>14}{'ratio':>8}{'4 scenarios':>14}{'ratio':>8}")
    print(f"{'in-process':<12}{'-':>12}{inproc[1]:>11.2f} us{'1.0':>8}{inproc[4]:>11.2f} us{'1.0':>8}")
    for r in rows:
        print(f"{r['mode']:<12}{r['startup_ms']:>9.1f} ms{r['period_us_1']:>11.1f} us{r['ratio_1']:>8.1f}"
              f"{r['period_us_4']:>11.1f} us{r['ratio_4']:>8.1f}")
    print("per period = one step() round trip for all scenarios in lock-step; ratio = sandbox / in-process")


if __name__ == "__main__":
    main()
