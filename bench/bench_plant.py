"""Plant speed benchmark (issue 2): one closed-loop flight on the full plant, timed side by side.

Scenario, the same for every method: x0 = 0, pitch reference a step to 20° at 1 s, yaw reference a
step to 30° at 5 s, 60 s (``--quick``: 10 s) at Ts = 0.01 s. One controller law, sampled at t_k =
k·Ts with its PWM held over the period and clipped to [0, 100] by the plant:

    F   = (m1ℓ1 − m2ℓ2) g cos θ / ℓ1 + kp_θ(θ_c − θ) − kd_θ θ̇      (pitch PD, feedback-linearized)
    φ_c = kp_ψ(ψ_c − ψ) − kd_ψ ψ̇                                    (yaw, outer loop)
    τ   = kp_φ(φ_c − φ) − kd_φ φ̇                                    (roll, inner loop)
    u_l, u_r = (F ± τ/d)/(2 k_m)                                      (wblab.mixing)

Methods:
  wblab          ``wblab.sim.simulate`` with ``wblab.plant.Plant`` (RK4, substeps 1 and 2)
  controlbook    ``controlbook_baseline.py``: the BYU controlbook's numpy-class style, RK4
  python-control ``control.input_output_response`` of a ``control.nlsys``, once per loop period
  solve_ivp      ``scipy.integrate.solve_ivp`` once per loop period: RK45 with its default
                 tolerances, and DOP853 with rtol=1e-9
  reference      solve_ivp DOP853 rtol = atol = 1e-12 per loop period: what errors are measured to

Each method's error is the largest |x_k − x_ref,k| over the flight and over all six states (rad,
rad/s). Times are wall-clock; a fast method is flown several times and its best time kept. Goals
are judged on ratios measured in this run, never on absolute times.

    python bench/bench_plant.py [--quick] [--json] [--skip-slow]
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

import control as ct
import numpy as np
import scipy
from scipy.integrate import solve_ivp

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))  # controlbook_baseline.py sits beside this file

import controlbook_baseline as cb  # noqa: E402
from wblab.dynamics import state_derivative  # noqa: E402
from wblab.mixing import pwm_from_force_torque  # noqa: E402
from wblab.params import Params  # noqa: E402
from wblab.plant import clip_pwm  # noqa: E402
from wblab.signals import parse_signal  # noqa: E402
from wblab.sim import simulate  # noqa: E402

TS = 0.01
THETA_REF = "step:20@1"
PSI_REF = "step:30@5"
GAINS = {
    "kp_theta": 10.9, "kd_theta": 4.35,
    "kp_phi": 1.94, "kd_phi": 0.135,
    "kp_psi": 0.6, "kd_psi": 0.447,
}
# "Equal accuracy" allows this relative slack: wblab and the controlbook run the same RK4, so
# their errors differ only by rounding (np.linalg.solve vs the adjugate, summation order), which
# measured ~2e-11 relative; anything beyond 1e-6 is a real difference.
EQUAL_ACCURACY_RTOL = 1e-6
MAX_SUBSTEPS = 64
FAST_LEGS = ("wblab", "wblab-2", "controlbook")
MIN_ROUNDS, MAX_ROUNDS, FAST_BUDGET_S = 5, 20, 5.0
WARMUP_S = 0.2
GOALS = (("controlbook", 3.0), ("python-control", 100.0))


class BenchController:
    """The benchmark's one controller law (module docstring), in plain Python floats, with the
    student-controller contract ``update(t, state, ref)`` that ``wblab.sim.simulate`` calls."""

    def __init__(self, params: Params, ts: float) -> None:
        self.p = params
        self.fe_coef = (params.m1 * params.l1 - params.m2 * params.l2) * params.g / params.l1
        g = GAINS
        self.kp_th, self.kd_th = g["kp_theta"], g["kd_theta"]
        self.kp_phi, self.kd_phi = g["kp_phi"], g["kd_phi"]
        self.kp_psi, self.kd_psi = g["kp_psi"], g["kd_psi"]

    def update(self, t, state, ref):
        phi, theta, psi, dphi, dtheta, dpsi = state
        theta_c, psi_c = ref
        F = self.fe_coef * math.cos(theta) + self.kp_th * (theta_c - theta) - self.kd_th * dtheta
        phi_c = self.kp_psi * (psi_c - psi) - self.kd_psi * dpsi
        tau = self.kp_phi * (phi_c - phi) - self.kd_phi * dphi
        return pwm_from_force_torque(self.p, F, tau)


# --- the methods: each flies the scenario and returns the states at t_k, an (N + 1)×6 array -----

def fly_wblab(P: Params, duration: float, substeps: int) -> np.ndarray:
    traj = simulate(
        BenchController(P, TS), P, duration=duration, ts=TS,
        theta_ref=parse_signal(THETA_REF), psi_ref=parse_signal(PSI_REF),
        model="full", substeps=substeps,
    )
    return traj.x


def fly_controlbook(P: Params, duration: float) -> np.ndarray:
    cp = cb.WhirlybirdParam(P, Ts=TS, t_end=duration)
    for k, v in GAINS.items():
        setattr(cp, k, v)
    return cb.run(cp, theta_step=(math.radians(20.0), 1.0), psi_step=(math.radians(30.0), 5.0))


def _fly_per_period(P: Params, duration: float, advance) -> np.ndarray:
    """The sampled loop of ``wblab.sim.simulate`` (same t_k, same references, same controller)
    around an ``advance(t, x, u_l, u_r)`` that integrates one period with another tool."""
    ctrl = BenchController(P, TS)
    theta_ref, psi_ref = parse_signal(THETA_REF), parse_signal(PSI_REF)
    n = int(round(duration / TS)) + 1
    t_arr = np.arange(n) * TS  # as simulate() computes t_k, so the steps land on the same sample
    xs = np.empty((n, 6))
    x = [0.0] * 6
    for k in range(n):
        t = float(t_arr[k])
        u_l, u_r = ctrl.update(t, x, (theta_ref(t), psi_ref(t)))
        xs[k] = x
        if k + 1 < n:
            x = advance(t, x, u_l, u_r)
    return xs


def _rhs(P: Params):
    # .tolist(): the scalar dynamics are ~2× faster on Python floats than on numpy scalars; the
    # competitors get their fastest reasonable right-hand side, the same equations as wblab's.
    def rhs(t, y, f_l, f_r):
        return state_derivative(P, tuple(y.tolist()), f_l, f_r)
    return rhs


def fly_solve_ivp(P: Params, duration: float, method: str, **tol) -> np.ndarray:
    rhs = _rhs(P)
    km = P.km

    def advance(t, x, u_l, u_r):
        args = (km * clip_pwm(u_l), km * clip_pwm(u_r))
        sol = solve_ivp(rhs, (t, t + TS), x, method=method, args=args, **tol)
        return sol.y[:, -1].tolist()

    return _fly_per_period(P, duration, advance)


def fly_python_control(P: Params, duration: float) -> np.ndarray:
    km = P.km

    def updfcn(t, x, u, params):
        # The plant clips the held PWM, as wblab.plant does.
        return state_derivative(P, tuple(x.tolist()), km * clip_pwm(u[0]), km * clip_pwm(u[1]))

    sys_ = ct.nlsys(updfcn, None, inputs=2, outputs=6, states=6, name="whirlybird")

    def advance(t, x, u_l, u_r):
        # Zero-order hold: the same PWM at both ends of the period (the input is interpolated).
        resp = ct.input_output_response(sys_, [t, t + TS], [[u_l, u_l], [u_r, u_r]], x)
        return resp.states[:, -1].tolist()

    return _fly_per_period(P, duration, advance)


def _time_once(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    xs = fn()
    return xs, time.perf_counter() - t0, time.process_time() - c0


def _startup(cmd: list[str], n: int = 5) -> float:
    best = math.inf
    for _ in range(n):
        t0 = time.perf_counter()
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        best = min(best, time.perf_counter() - t0)
    return best


def measure_startup() -> dict:
    # The console script installed beside this interpreter, not whatever `wblab` PATH finds
    # first: under pyenv that is a bash shim that re-executes pyenv and adds ~0.1 s of its own.
    exe = Path(sys.executable).with_name("wblab")
    if not exe.exists():
        exe = Path(shutil.which("wblab") or "")
    help_cmd = [str(exe), "--help"] if exe.is_file() else [sys.executable, "-m", "wblab", "--help"]
    return {
        "wblab --help": _startup(help_cmd),
        "python -c 'import wblab.cli.app'": _startup(
            [sys.executable, "-c", "import wblab.cli.app"]),
        # The interpreter alone, so the two above can be read net of Python's own start-up.
        "python -c 'pass'": _startup([sys.executable, "-c", "pass"]),
    }


DESCRIPTIONS = {
    "wblab": "wblab.sim.simulate with wblab.plant.Plant, RK4, substeps=1",
    "wblab-2": "wblab.sim.simulate with wblab.plant.Plant, RK4, substeps=2",
    "controlbook": "bench/controlbook_baseline.py: controlbook-style numpy classes, RK4 at Ts",
    "python-control": "control.input_output_response of a control.nlsys once per loop period "
                      "(its default solve_ivp RK45)",
    "solve_ivp-RK45": "scipy solve_ivp once per loop period, RK45, default rtol=1e-3 atol=1e-6",
    "solve_ivp-DOP853": "scipy solve_ivp once per loop period, DOP853, rtol=1e-9 atol=1e-6",
    "reference": "scipy solve_ivp once per loop period, DOP853, rtol=atol=1e-12",
}


def run(quick: bool, skip_slow: bool, startup: bool = True, slow_runs: int | None = None) -> dict:
    P = Params()
    duration = 10.0 if quick else 60.0
    # The slow legs are timed over a whole flight each; best of 3 in the real run (as the fast
    # legs get best of several), once in the smoke test, which only checks the structure.
    slow_runs = slow_runs or (1 if quick else 3)
    periods = int(round(duration / TS))
    legs = [
        ("wblab", "wblab substeps=1", lambda d: fly_wblab(P, d, 1)),
        ("wblab-2", "wblab substeps=2", lambda d: fly_wblab(P, d, 2)),
        ("controlbook", "(a) controlbook RK4", lambda d: fly_controlbook(P, d)),
        ("python-control", "(b) python-control",
         lambda d: fly_python_control(P, d)),
        ("solve_ivp-RK45", "(c) solve_ivp RK45",
         lambda d: fly_solve_ivp(P, d, "RK45")),
        ("solve_ivp-DOP853", "(c) DOP853 rtol=1e-9",
         lambda d: fly_solve_ivp(P, d, "DOP853", rtol=1e-9)),
        ("reference", "ref. DOP853 1e-12",
         lambda d: fly_solve_ivp(P, d, "DOP853", rtol=1e-12, atol=1e-12)),
    ]
    if skip_slow:
        legs = [leg for leg in legs if leg[0] != "python-control"]

    # One short untimed flight per leg first: first calls pay for lazy imports and caches
    # (python-control's first input_output_response costs ~1 s more than its later ones).
    for _key, _label, fn in legs:
        fn(WARMUP_S)

    results: dict[str, dict] = {}

    def record(key: str, label: str, xs: np.ndarray, wall: float, cpu: float) -> None:
        # Keep the best time: the flights are deterministic, so the slower ones only measured
        # someone else's load on the machine. CPU time (this process's) is kept beside the wall
        # time because it is far less sensitive to that load, which a long leg cannot dodge.
        r = results.setdefault(
            key, {"label": label, "xs": xs, "wall_s": math.inf, "cpu_s": math.inf, "runs": 0})
        r["wall_s"] = min(r["wall_s"], wall)
        r["cpu_s"] = min(r["cpu_s"], cpu)
        r["runs"] += 1

    # The fast legs fly in interleaved rounds, so that a burst of load from elsewhere on the
    # machine hits each of them alike and the ratios between them hold.
    fast = [leg for leg in legs if leg[0] in FAST_LEGS]
    t_start, rounds = time.perf_counter(), 0
    while rounds < MIN_ROUNDS or (
        rounds < MAX_ROUNDS and time.perf_counter() - t_start < FAST_BUDGET_S
    ):
        for key, label, fn in fast:
            record(key, label, *_time_once(lambda: fn(duration)))
        rounds += 1
    for key, label, fn in legs:
        if key not in FAST_LEGS:
            for _ in range(slow_runs):
                record(key, label, *_time_once(lambda: fn(duration)))

    ref = results["reference"]["xs"]

    def max_err(key: str) -> float:
        return float(np.abs(results[key]["xs"] - ref).max())

    # "At equal or better accuracy": where substeps 1 and 2 are both less accurate than a
    # competitor, find the fewest substeps that match it, predicted from RK4's fourth order and
    # checked by flying it, and time that too (it is the honest speed ratio at equal accuracy).
    wblab_keys = ["wblab", "wblab-2"]
    for other, _ in GOALS:
        if other not in results:
            continue
        target = max_err(other) * (1 + EQUAL_ACCURACY_RTOL)
        if any(max_err(k) <= target for k in wblab_keys):
            continue
        n = max(3, math.ceil((max_err("wblab") / target) ** 0.25))
        while n <= MAX_SUBSTEPS:
            key = f"wblab-{n}"
            if key not in results:
                for _ in range(MIN_ROUNDS):
                    record(key, f"wblab substeps={n}", *_time_once(
                        lambda n=n: fly_wblab(P, duration, n)))
                wblab_keys.append(key)
            if max_err(key) <= target:
                break
            n += 1

    t_wblab, c_wblab = results["wblab"]["wall_s"], results["wblab"]["cpu_s"]
    methods = []
    for key, r in results.items():
        err = np.abs(r["xs"] - ref)
        methods.append({
            "key": key,
            "label": r["label"],
            "what": DESCRIPTIONS.get(key, f"wblab.sim.simulate, RK4, substeps={key[6:]}"),
            "wall_s": r["wall_s"],
            "per_period_us": r["wall_s"] / periods * 1e6,
            "ratio_vs_wblab": r["wall_s"] / t_wblab,
            "cpu_s": r["cpu_s"],
            "cpu_ratio_vs_wblab": r["cpu_s"] / c_wblab,
            "max_err": float(err.max()),
            "max_err_angles": float(err[:, :3].max()),
            "runs": r["runs"],
            "flight_s": duration,
        })
    by_key = {m["key"]: m for m in methods}

    goals = []
    for other, need in GOALS:
        if other not in by_key:
            goals.append({"vs": other, "need_x": need, "verdict": "SKIPPED"})
            continue
        o = by_key[other]
        base = by_key["wblab"]
        g = {"vs": other, "need_x": need, "ratio_default": o["wall_s"] / base["wall_s"],
             "other_err": o["max_err"], "default_err": base["max_err"]}
        fit = [by_key[k] for k in wblab_keys
               if by_key[k]["max_err"] <= o["max_err"] * (1 + EQUAL_ACCURACY_RTOL)]
        if not fit:
            g.update(verdict="FAIL",
                     why=f"no wblab variant up to substeps={MAX_SUBSTEPS} as accurate")
        else:
            # The fastest wblab variant at equal or better accuracy than the competitor.
            w = min(fit, key=lambda m: m["wall_s"])
            ratio = o["wall_s"] / w["wall_s"]
            g.update({"with": w["key"], "ratio": ratio, "cpu_ratio": o["cpu_s"] / w["cpu_s"],
                      "wblab_err": w["max_err"],
                      "verdict": "PASS" if ratio >= need else "FAIL"})
        goals.append(g)

    return {
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "machine": {
            "python": platform.python_version(), "platform": platform.platform(),
            "cpus": os.cpu_count(), "numpy": np.__version__, "scipy": scipy.__version__,
            "control": ct.__version__,
        },
        "scenario": {"duration_s": duration, "ts_s": TS, "periods": periods,
                     "theta_ref": THETA_REF, "psi_ref": PSI_REF, "gains": GAINS,
                     "error": "max |x - x_ref| over the flight and all six states (rad, rad/s)"},
        "methods": methods,
        "goals": goals,
        "startup_s": measure_startup() if startup else {},
    }


def print_table(out: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    sc = out["scenario"]
    con = Console()
    tab = Table(title=f"Plant benchmark: {sc['duration_s']:g} s closed-loop flight at "
                      f"{1 / sc['ts_s']:g} Hz on the full plant ({sc['periods']} loop periods)")
    tab.add_column("method", no_wrap=True)
    tab.add_column("wall (s)", justify="right", no_wrap=True)
    tab.add_column("cpu (s)", justify="right", no_wrap=True)
    tab.add_column("µs/period", justify="right")
    tab.add_column("× wblab", justify="right")
    tab.add_column("max |Δx|", justify="right")
    for m in out["methods"]:
        err = "(itself)" if m["key"] == "reference" else f"{m['max_err']:.2e}"
        tab.add_row(m["label"], f"{m['wall_s']:.3f}", f"{m['cpu_s']:.3f}",
                    f"{m['per_period_us']:.1f}", f"{m['ratio_vs_wblab']:.2f}", err)
    con.print(tab)
    con.print("[dim]max |Δx|: max |x − x_ref| over the flight and all six states (rad, rad/s); "
              "x_ref from solve_ivp DOP853 rtol = atol = 1e-12 around the same sampled controller. "
              "wall, cpu: best of n flights (n in --json), cpu = this process's CPU time. "
              "× wblab: wall time over wblab's (substeps=1). (b): control.input_output_response "
              "of a control.nlsys per period; "
              "(c): solve_ivp per period (atol default 1e-6).[/dim]")
    labels = {m["key"]: m["label"] for m in out["methods"]}
    for g in out["goals"]:
        head = (f"goal: wblab ≥ {g['need_x']:g}× faster than {g['vs']} at equal or better "
                "accuracy: ")
        if g["verdict"] == "SKIPPED":
            con.print(head + "SKIPPED (--skip-slow)")
            continue
        colour = "green" if g["verdict"] == "PASS" else "red"
        if "ratio" in g:
            cpu_verdict = "PASS" if g["cpu_ratio"] >= g["need_x"] else "FAIL"
            detail = (f"{g['ratio']:.1f}× wall, {g['cpu_ratio']:.1f}× cpu ({cpu_verdict}) with "
                      f"{labels[g['with']]} (error {g['wblab_err']:.2e} vs {g['other_err']:.2e})")
            if cpu_verdict != g["verdict"]:
                detail += "; wall and cpu disagree: the machine was busy, run it again"
        else:
            detail = g["why"]
        con.print(head + f"[{colour}]{g['verdict']}[/{colour}], {detail}; at the default "
                  f"substeps=1: {g['ratio_default']:.1f}× wall (error {g['default_err']:.2e})")
    if out["startup_s"]:
        st = Table(title="Start-up (best of 5, wall time)")
        st.add_column("command")
        st.add_column("wall time (s)", justify="right")
        for cmd, s in out["startup_s"].items():
            st.add_row(cmd, f"{s:.3f}")
        con.print(st)
    m = out["machine"]
    con.print(f"[dim]{out['date']} · Python {m['python']} · {m['cpus']} CPUs · numpy "
              f"{m['numpy']} · scipy {m['scipy']} · control {m['control']}[/dim]")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fly 10 s instead of 60 s (smoke test)")
    ap.add_argument("--json", action="store_true", help="print the numbers as JSON, no table")
    ap.add_argument("--skip-slow", action="store_true",
                    help="leave out the python-control leg (its goal is then SKIPPED)")
    ap.add_argument("--slow-runs", type=int, default=None, metavar="N",
                    help="flights per slow leg, best time kept (default 3; 1 with --quick)")
    ap.add_argument("--no-startup", action="store_true",
                    help="leave out the start-up timings of `wblab --help` and the import")
    a = ap.parse_args(argv)
    out = run(quick=a.quick, skip_slow=a.skip_slow, startup=not a.no_startup,
              slow_runs=a.slow_runs)
    if a.json:
        print(json.dumps(out, indent=2))
    else:
        print_table(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
