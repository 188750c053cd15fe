"""How long the commands a student types take, whole process, as ratios against a baseline
measured in the same run (issue 15's goals; never a timed assertion in a test).

    python bench/bench_cli.py [--rounds 3] [--json]

Each command is run ``--rounds`` times, the commands alternating round by round so a change in
the machine's load touches all of them alike, and its best wall time is kept. The baselines:

* ``bare``: ``python -c "import numpy, typer, rich"``, the least a numpy + typer + rich CLI pays;
* ``controlbook 600 s``: the controlbook-style numpy loop of ``bench/controlbook_baseline.py``
  flying 600 s at 100 Hz as a process of its own, against
  ``wblab simulate --controller pid --theta-ref square:15:0.02 --duration 600``.

The goals are issue 15's; the benchmark prints PASS or FAIL for each and exits 0 either way (it
measures, it does not gate). A command that exits non-zero is no measurement: its time would be
that of an error message (a console script pointing at a removed install answers in 0.06 s), so
the benchmark names it, with the end of its stderr, and exits 1 without judging any goal.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def _wblab() -> list[str]:
    # the console script beside this interpreter (a pyenv shim on PATH adds ~0.1 s of its own)
    exe = Path(sys.executable).with_name("wblab")
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("wblab")
    return [found] if found else [sys.executable, "-m", "wblab"]


CONTROLBOOK_600 = (
    "import sys; sys.path.insert(0, {here!r}); import controlbook_baseline as cb; "
    "cb.run(cb.WhirlybirdParam(Ts=0.01, t_end=600.0))"
)


def commands() -> dict[str, list[str]]:
    w = _wblab()
    return {
        "bare": [sys.executable, "-c", "import numpy, typer, rich"],
        "wblab --help": [*w, "--help"],
        "wblab params": [*w, "params"],
        "wblab linearize": [*w, "linearize"],
        "wblab design slc": [*w, "design", "slc"],
        "wblab design pid": [*w, "design", "pid"],
        "wblab design pid --json": [*w, "design", "pid", "--json"],
        "wblab check": [*w, "check"],
        "wblab simulate pid 600 s": [*w, "simulate", "--controller", "pid", "--theta-ref",
                                     "square:15:0.02", "--duration", "600"],
        "controlbook 600 s": [sys.executable, "-c", CONTROLBOOK_600.format(here=str(HERE))],
    }


# (command, baseline, the most the ratio may be) — or, for the flight, the least the speed-up may be
GOALS = (
    ("wblab design slc", "bare", 1.5), ("wblab params", "bare", 1.5), ("wblab linearize", "bare", 1.5),
    ("wblab design pid", "bare", 2.5), ("wblab design pid --json", "bare", 2.5),
    ("wblab --help", "bare", 1.2),
)


class CommandFailed(Exception):
    """A benchmarked command exited non-zero: its time measures nothing."""


def measure(rounds: int) -> dict[str, float]:
    cmds = commands()
    best = {name: math.inf for name in cmds}
    for _ in range(rounds):
        for name, argv in cmds.items():
            t0 = time.perf_counter()
            done = subprocess.run(argv, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                  env={**os.environ, "COLUMNS": "80"})
            elapsed = time.perf_counter() - t0
            if done.returncode != 0:
                tail = done.stderr.decode(errors="replace").strip().splitlines()[-1:] or [""]
                raise CommandFailed(f"{name!r} exited {done.returncode}: {tail[0]}")
            best[name] = min(best[name], elapsed)
    return best


def goals(best: dict[str, float]) -> list[dict]:
    out = [{"goal": f"{cmd} ≤ {limit:g}× {base}", "ratio": best[cmd] / best[base],
            "pass": best[cmd] / best[base] <= limit} for cmd, base, limit in GOALS]
    speedup = best["controlbook 600 s"] / best["wblab simulate pid 600 s"]
    out.append({"goal": "wblab simulate pid 600 s ≥ 5× faster than controlbook 600 s",
                "ratio": speedup, "pass": speedup >= 5.0})
    out.append({"goal": "wblab check ≤ 2 s", "ratio": best["wblab check"], "pass": best["wblab check"] <= 2.0})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    try:
        best = measure(max(1, args.rounds))
    except CommandFailed as exc:
        print(f"bench_cli: {exc}", file=sys.stderr)
        raise SystemExit(1) from None
    result = {"wall_s": best, "goals": goals(best)}
    if args.json:
        print(json.dumps(result, indent=2))
        return
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"whole-process wall time, best of {args.rounds} alternating rounds")
    t.add_column("command")
    t.add_column("wall (s)", justify="right")
    t.add_column("× bare", justify="right")
    for name, s in best.items():
        t.add_row(name, f"{s:.3f}", f"{s / best['bare']:.2f}")
    c = Console()
    c.print(t)
    for g in result["goals"]:
        c.print(f"goal: {g['goal']}: {'PASS' if g['pass'] else 'FAIL'} ({g['ratio']:.2f})")


if __name__ == "__main__":
    main()
