"""MathScript benchmark (issue 5): one call of a representative 60-line Lab 7 controller
(``wblab.mathscript.examples.PID_CONTROLLER``), timed through the compiled fast path, through
``Program.run``, and as the same controller hand-written in Python, all in the same run.

The inputs cycle through recorded-looking states (a seeded sequence) so branches vary. Before
timing, every route is checked to give the same outputs bit for bit. Times are the best of several
repeats; the ratios against the hand-written function are what to compare across machines.

    python bench/bench_mathscript.py [--calls N] [--repeats R] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import random
import sys
import time
import timeit

from wblab.mathscript import compile_mathscript, interface
from wblab.mathscript.examples import PID_CONTROLLER, PID_GAINS


def hand_written(Roll, Pitch, Yaw, RollRate, PitchRate, YawRate, PitchSetpoint, YawSetpoint, dt,
                 Gain1, Gain2, Gain3, Gain4, Gain5, Gain6, Gain7, Gain8, Gain9,
                 Variable1, Variable2, Variable3, Variable4):
    """PID_CONTROLLER, line for line, as a Python programmer would write it."""
    kp_theta, ki_theta, kd_theta = Gain1, Gain2, Gain3
    kp_phi, kd_phi = Gain4, Gain5
    kp_psi, ki_psi, kd_psi = Gain6, Gain7, Gain8
    Fe = Gain9
    km, d = 0.0546, 0.178
    Ts = dt / 1000
    theta_c = PitchSetpoint * math.pi / 180
    psi_c = YawSetpoint * math.pi / 180
    e_theta = theta_c - Pitch
    int_theta = Variable1
    if abs(PitchRate) < 0.05:
        int_theta = int_theta + Ts / 2 * (e_theta + Variable2)
    F_tilde = kp_theta * e_theta + ki_theta * int_theta - kd_theta * PitchRate
    F = Fe * math.cos(Pitch) + F_tilde
    F_max = 2 * 100 * km
    if F > F_max:
        F = F_max
        int_theta = Variable1
    elif F < 0:
        F = 0.0
        int_theta = Variable1
    Variable1 = int_theta
    Variable2 = e_theta
    e_psi = psi_c - Yaw
    int_psi = Variable3
    if abs(YawRate) < 0.05:
        int_psi = int_psi + Ts / 2 * (e_psi + Variable4)
    phi_c = kp_psi * e_psi + ki_psi * int_psi - kd_psi * YawRate
    phi_max = 30 * math.pi / 180
    phi_c = max(min(phi_c, phi_max), -phi_max)
    tau = kp_phi * (phi_c - Roll) - kd_phi * RollRate
    tau_max = d * (2 * 100 * km - F)
    if tau > tau_max:
        tau = tau_max
    elif tau < -tau_max:
        tau = -tau_max
    Variable3 = int_psi
    Variable4 = e_psi
    fl = (F + tau / d) / 2
    fr = (F - tau / d) / 2
    CommandL = fl / km
    CommandR = fr / km
    CommandL = 100.0 if CommandL > 100 else 0.0 if CommandL < 0 else CommandL
    CommandR = 100.0 if CommandR > 100 else 0.0 if CommandR < 0 else CommandR
    return Variable1, Variable2, Variable3, Variable4, CommandL, CommandR


HAND_INPUTS = ("Roll", "Pitch", "Yaw", "RollRate", "PitchRate", "YawRate", "PitchSetpoint",
               "YawSetpoint", "dt", *(f"Gain{k}" for k in range(1, 10)), *interface.STATE_NAMES)


def workloads(count: int, seed: int = 5) -> list[dict[str, float]]:
    """``count`` full input dicts of the node, states drawn around level flight."""
    rnd = random.Random(seed)
    out = []
    for k in range(count):
        inputs = dict.fromkeys(interface.INPUT_NAMES, 0.0) | PID_GAINS
        inputs |= {n: rnd.uniform(-0.5, 0.5) for n in ("Roll", "Pitch", "Yaw")}
        inputs |= {n: rnd.uniform(-0.2, 0.2) for n in ("RollRate", "PitchRate", "YawRate")}
        inputs |= {n: rnd.uniform(-1e-3, 1e-3) for n in interface.STATE_NAMES}
        inputs |= {"PitchSetpoint": 15.0, "YawSetpoint": -20.0, "dt": 10.0, "ElapsedTime": 10.0 * k}
        out.append(inputs)
    return out


def best_per_call(function, arg_lists, repeats: int) -> float:
    """Best time of one call, in seconds, over ``repeats`` passes through ``arg_lists``."""
    def one_pass():
        for args in arg_lists:
            function(*args)

    return min(timeit.repeat(one_pass, number=1, repeat=repeats)) / len(arg_lists)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--calls", type=int, default=2000, help="distinct inputs per pass (default 2000)")
    parser.add_argument("--repeats", type=int, default=15, help="passes; the best is kept (default 15)")
    parser.add_argument("--json", action="store_true", help="print the numbers as JSON")
    args = parser.parse_args(argv)

    started = time.perf_counter()
    program = compile_mathscript(PID_CONTROLLER, "pid.m")
    compile_s = time.perf_counter() - started
    outputs = interface.OUTPUT_NAMES
    fast = program.make_fast(interface.INPUT_NAMES, outputs)
    loads = workloads(args.calls)
    fast_args = [tuple(w[n] for n in interface.INPUT_NAMES) for w in loads]
    hand_args = [tuple(w[n] for n in HAND_INPUTS) for w in loads]
    run_args = [(w,) for w in loads]

    for w, fa, ha in zip(loads, fast_args, hand_args):  # one controller, three routes
        expected = hand_written(*ha)
        ran = program.run(w)
        if fast(*fa) != expected or tuple(ran[n] for n in outputs) != expected:
            print(f"the routes disagree on inputs {w}", file=sys.stderr)
            return 1

    hand = best_per_call(hand_written, hand_args, args.repeats)
    rows = [
        ("hand-written Python", hand),
        ("MathScript fast path", best_per_call(fast, fast_args, args.repeats)),
        ("MathScript Program.run", best_per_call(program.run, run_args, args.repeats)),
    ]
    result = {
        "program_lines": len(PID_CONTROLLER.splitlines()),
        "compile_ms": compile_s * 1e3,
        "calls_per_pass": args.calls,
        "repeats": args.repeats,
        "python": platform.python_version(),
        "rows": [{"route": name, "us_per_call": t * 1e6, "ratio_vs_hand_written": t / hand}
                 for name, t in rows],
    }
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    print(f"PID_CONTROLLER ({result['program_lines']} lines), compiled in {result['compile_ms']:.1f} ms "
          f"(first compile includes building the parser); {args.calls} inputs x {args.repeats} passes, "
          f"best pass; Python {result['python']}")
    print(f"{'route':<26}{'µs/call':>10}{'× hand-written':>16}")
    for row in result["rows"]:
        print(f"{row['route']:<26}{row['us_per_call']:>10.2f}{row['ratio_vs_hand_written']:>16.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
