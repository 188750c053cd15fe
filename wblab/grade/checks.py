"""Scoring one rubric check on one flown scenario, with the same metrics code ``design`` and
``simulate`` use; every result says what was measured against what bound."""

from __future__ import annotations

import math

import numpy as np

from wblab.grade.results import NOT_SCORED, CheckResult
from wblab.grade.rubric import METRICS, Check, Scenario
from wblab.metrics import StepMetrics, edge_metrics, shape_of_arrived_step
from wblab.params import PWM_MAX
from wblab.trajectory import Trajectory

#: What ``pwm_limits`` judges (Appendix B), as every message, picture and page writes it.
PWM_RANGE = f"[0, {PWM_MAX:g}]"
_NEEDS_ARRIVAL = {"overshoot", "damping", "settling_time"}


#: How a measured value stood against its bound, by (comparison, passed): every message,
#: picture and page writes it from here.
COMPARISON_SIGNS = {("max", True): "≤", ("max", False): ">", ("min", True): "≥", ("min", False): "<"}

_STEP_FIELD = {"rise_time": "rise_time", "overshoot": "overshoot_pct", "damping": "zeta",
               "settling_time": "settling_time", "steady_state_error": "steady_state_error"}


def window_mask(traj: Trajectory, check: Check, default_last: float | None = None) -> np.ndarray:
    """Sample mask of the check's window (default: the whole run, or its last fraction); the
    report draws the same mask it was graded on."""
    t = traj.t
    if check.window is not None:
        return (t >= check.window[0] - 1e-9) & (t <= check.window[1] + 1e-9)
    if default_last is not None:
        return t >= t[-1] - default_last * (t[-1] - t[0]) - 1e-9
    return np.ones_like(t, dtype=bool)


def force_samples(traj: Trajectory, check: Check, plant) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mask, F, F_e(θ, φ)) of an ``equilibrium_force`` check: the samples judged (the instant
    ``at``, else the window, by default the last 10 % of the run), the total force the commands
    ask for (N, before clipping) and the equilibrium force at each sample's attitude."""
    if check.at is not None:
        mask = np.zeros_like(traj.t, dtype=bool)
        mask[int(np.argmin(np.abs(traj.t - check.at)))] = True
    else:
        mask = window_mask(traj, check, default_last=0.1)
    F = plant.km * np.sum(traj.commands[mask], axis=1)
    theta, phi = traj.angle("theta")[mask], traj.angle("phi")[mask]
    F_e = (plant.m1 * plant.l1 - plant.m2 * plant.l2) * plant.g * np.cos(theta) / (plant.l1 * np.cos(phi))
    return mask, F, F_e


def several_edges(scen: Scenario, signal: str) -> bool:
    """Whether ``signal``'s reference steps more than once (a square wave): then the worst edge
    decides a step check, and every message and picture names the edge it measured."""
    return len(scen.reference(signal).edges(scen.duration)) > 1


def check_edges(check: Check, scen: Scenario) -> list[tuple[float, float, float]]:
    """The reference edges a step check measures: every one, or the rubric's ``edge``."""
    edges = scen.reference(check.signal).edges(scen.duration)
    return [edges[check.edge]] if check.edge is not None else edges


def edge_steps(check: Check, scen: Scenario, traj: Trajectory) -> list[StepMetrics]:
    """The step metrics of each edge a step check measures, as the grader reads them (overshoot,
    ζ and settling cleared on a step that never arrived)."""
    ms = edge_metrics(traj.t, traj.angle(check.signal), edges=check_edges(check, scen))
    return [as_graded(check, m) for m in ms]


def as_graded(check, m: StepMetrics) -> StepMetrics:
    """An edge's step metrics as ``check`` (a rubric Check or its CheckResult: only the metric
    is read) reads them: overshoot, ζ and settling cleared on a step that never arrived."""
    # Overshoot, damping and settling describe a step that arrived: a response that never
    # reached 90 % of it (no motion, the wrong way, or stuck short) has none to measure, and
    # "0 % overshoot" would give a do-nothing controller the points.
    return shape_of_arrived_step(m) if check.metric in _NEEDS_ARRIVAL else m


def _step_value(traj: Trajectory, check: Check, scen: Scenario) -> tuple[float | None, str, float | None]:
    """The worst value of a step metric over the chosen edges, a note, and that edge's time."""
    key = _STEP_FIELD[check.metric]
    vals = []
    for m in edge_steps(check, scen, traj):
        v = getattr(m, key)
        if check.metric == "steady_state_error" and v is not None:
            v = abs(math.degrees(v))
        vals.append((v, m))
    missing = [m for v, m in vals if v is None]
    if missing:
        m = missing[0]
        return None, (m.notes[0] if m.notes else "not reached"), m.step_time
    pick = max if check.comparison == "max" else min
    v, m = pick(vals, key=lambda vm: vm[0])
    note = "ζ ≥ 1 (no overshoot)" if check.metric == "damping" and m.zeta_bound else ""
    return float(v), note, m.step_time


def measure(check: Check, scen: Scenario, traj: Trajectory) -> tuple[float | None, str, float | None]:
    """(measured value in the rubric's units, a note, edge time) for one check."""
    kind = METRICS[check.metric][2]
    if kind == "step":
        return _step_value(traj, check, scen)
    if check.metric in ("tracking_rms", "angle_bound"):
        mask = window_mask(traj, check)
        y = traj.angle(check.signal)[mask]
        if check.metric == "angle_bound":
            return float(np.degrees(np.max(np.abs(y)))), "", None
        ref = traj.reference(check.signal)
        r = ref[mask] if ref is not None else np.zeros_like(y)
        return float(np.degrees(np.sqrt(np.mean((r - y) ** 2)))), "", None
    if check.metric == "equilibrium_force":
        _, F, F_e = force_samples(traj, check, scen.plant)
        return float(np.max(np.abs(F - F_e))), "", None
    cmd = traj.commands
    if check.metric == "pwm_limits":
        return float(max(0.0, np.max(cmd) - PWM_MAX, -np.min(cmd))), "", None
    if check.metric == "saturation_fraction":
        return traj.clipped_fraction(), "", None
    raise AssertionError(check.metric)  # "finite" is decided by how the scenario ended


def credit(check: Check, measured: float) -> tuple[bool, float]:
    """Pass/fail and the fraction of the points earned, with linear partial credit if asked."""
    if check.metric == "pwm_limits":
        return measured <= 1e-9, 1.0 if measured <= 1e-9 else 0.0
    return linear_credit(check.comparison, check.bound, check.partial, measured)


def linear_credit(comparison: str, bound: float, partial: float | None,
                  measured: float) -> tuple[bool, float]:
    """Pass/fail of ``measured`` against ``bound`` (``comparison`` "max": at most, "min": at
    least) and the fraction of the points earned: 1 within the bound, then, if ``partial`` is
    given, falling linearly to 0 at ``partial`` times |bound| past it (a rubric's ``partial``);
    without ``partial``, 0. Every graded number (a controller's metric, a Lab 4 answer) earns its
    credit by this one rule."""
    b = bound
    ok = measured <= b + 1e-12 if comparison == "max" else measured >= b - 1e-12
    if ok:
        return True, 1.0
    if partial is None:
        return False, 0.0
    scale = abs(b) if b else 1.0
    miss = (measured - b) / scale if comparison == "max" else (b - measured) / scale
    return False, max(0.0, 1.0 - miss / partial)


def _fmt(v: float, unit: str) -> str:
    return f"{v:.3g}{(' ' + unit) if unit and unit not in ('%', '°') else unit}"


def result_fields(check) -> dict:
    """What a :class:`CheckResult` copies from the check it scores, whatever the rubric's kind."""
    return dict(name=check.name, scenario=check.scenario, max_score=check.points, bound=check.bound,
                visibility=check.visibility, metric=check.metric, signal=check.signal)


def unscored(check, why: str) -> CheckResult:
    """A check of any rubric kind that could not be scored, and why (0 points)."""
    return CheckResult(score=0.0, passed=False, measured=None, message=f"{NOT_SCORED}: {why}",
                       **result_fields(check))


def score_check(check: Check, scen: Scenario, traj: Trajectory | None,
                ended: str | None = None, nonfinite: bool = False) -> CheckResult:
    """Score ``check`` on the scenario's trajectory.

    ``ended`` is why the scenario stopped early (None if it ran to the end); then every check but
    ``finite`` scores 0, since its window was never flown. ``nonfinite`` says the controller
    returned NaN/Inf (what ended it).
    """
    _, unit, _, phrase = METRICS[check.metric]
    base = result_fields(check)
    if check.metric == "finite":
        if nonfinite:
            return CheckResult(score=0.0, passed=False, measured=None,
                               message=f"commands not finite: {ended}", **base)
        if ended:
            return CheckResult(score=0.0, passed=False, measured=None,
                               message=f"{NOT_SCORED}: {ended}", **base)
        return CheckResult(score=check.points, passed=True, measured=None,
                           message="commands finite at every loop period", **base)
    if ended or traj is None:
        return unscored(check, ended or "the scenario did not run")
    value, note, edge_time = measure(check, scen, traj)
    # On a square wave the worst of several edges decides: say which, or the student cannot
    # find the step that cost the points.
    where = (f" on the edge at {edge_time:.2f} s" if edge_time is not None
             and several_edges(scen, check.signal) else "")
    if value is not None and not math.isfinite(value):
        # e.g. PWM of 1.7e308 makes the force infinite: a failed check, never a crash later on
        return CheckResult(score=0.0, passed=False, measured=None, edge_time=edge_time,
                           message=f"{phrase} not measured{where}: it came out {value} (the "
                                   "commands are too large to measure)", **base)
    if value is None:
        return CheckResult(score=0.0, passed=False, measured=None, edge_time=edge_time,
                           message=f"{phrase} not measured{where}: {note}", **base)
    passed, frac = credit(check, value)
    if check.metric == "pwm_limits":
        msg = (f"PWM commands stayed in {PWM_RANGE}" if passed else
               f"PWM commands left {PWM_RANGE} by up to {value:.3g} PWM before clipping")
    else:
        msg = (f"{phrase} {_fmt(value, unit)} {COMPARISON_SIGNS[(check.comparison, passed)]} "
               f"{_fmt(check.bound, unit)}{where}")
        if note:
            msg += f" ({note})"
        if not passed and frac > 0:
            msg += f"; partial credit {100 * frac:.0f} %"
    return CheckResult(score=round(check.points * frac, 6), passed=passed, measured=value,
                       edge_time=edge_time, message=msg, **base)


def _credit_fraction(r: CheckResult) -> float:
    """The fraction of its points a check earned on its own (pass/fail for a 0-point check)."""
    if r.max_score > 0:
        return min(1.0, max(0.0, r.score / r.max_score))
    return 1.0 if r.passed else 0.0


def apply_requirements(checks, results: list[CheckResult]) -> list[CheckResult]:
    """A check that ``requires`` others earns its own credit times the smallest credit fraction
    its prerequisites earned on their own: hygiene points (PWM in range, roll bounded, finite
    commands) go to a controller in the measure that it does the job, so one that does nothing
    earns none of them, and a rise time 4 % too slow costs 4 % of them, not all (no cliff).
    Prerequisites count with their own credit, before their own ``requires``."""
    from dataclasses import replace

    own = {(r.scenario, r.name): _credit_fraction(r) for r in results}
    out = []
    for c, r in zip(checks, results):
        fracs = [(own.get((c.scenario, n), 0.0), n) for n in c.requires]
        if fracs:
            factor, weakest = min(fracs)
            if factor <= 0.0 and (r.passed or r.score > 0):
                r = replace(r, score=0.0, passed=False,
                            message=f"{NOT_SCORED}: {weakest!r} earned no credit ({r.message})")
            elif factor < 1.0 and r.score > 0:
                r = replace(r, score=round(r.score * factor, 6), passed=False,
                            message=f"{r.message}; × {100 * factor:.0f} %, the credit of "
                                    f"{weakest!r}")
        out.append(r)
    return out


Flown = tuple  # (trajectory or None, why it ended early or None, commands non-finite)


def _combine(scen: Scenario, runs: list[CheckResult]) -> CheckResult:
    """One check over a scenario's noise realizations, as its ``noise_score`` says."""
    from dataclasses import replace

    if len(runs) == 1:
        return runs[0]
    n = len(runs)

    def badness(r: CheckResult) -> tuple[float, float]:
        """Lower score first; among equal scores, the measured value nearest its bound's wrong side
        (an unmeasured one worst of all), so the message quotes the worst draw, not the first."""
        if r.measured is None:
            return (r.score, -math.inf)
        return (r.score, -r.measured if METRICS[r.metric][0] != "min" else r.measured)

    i = min(range(n), key=lambda k: badness(runs[k]))  # the first of the worst
    worst = runs[i]
    if scen.noise_score == "mean":
        score = round(sum(r.score for r in runs) / n, 6)
        return replace(worst, score=score, passed=all(r.passed for r in runs),
                       message=f"mean of {n} noise realizations {score:.4g}/{worst.max_score:g}; "
                               f"worst (#{i + 1}): {worst.message}")
    return replace(worst, message=f"worst of {n} noise realizations (#{i + 1}): {worst.message}")


def score_rubric(rubric, flown: dict[str, list[Flown]]) -> list[CheckResult]:
    """Every check of ``rubric``, in its order, on the scenarios flown: ``flown[name]`` holds one
    ``(trajectory, ended, nonfinite)`` per noise realization. Each realization is scored as a
    run of its own, ``requires`` included; then each check combines its realizations.

    The grader and every in-process comparison (the benchmark's baseline, the tests' fast path)
    call this one function, so they score by the same rules."""
    by_check: dict[tuple[str, str], CheckResult] = {}
    for scen in rubric.scenarios:
        checks = [c for c in rubric.checks if c.scenario == scen.name]
        per_run = [apply_requirements(checks, [score_check(c, scen, traj, ended, nonfinite)
                                               for c in checks])
                   for traj, ended, nonfinite in flown[scen.name]]
        for j, c in enumerate(checks):
            by_check[(c.scenario, c.name)] = _combine(scen, [run[j] for run in per_run])
    return [by_check[(c.scenario, c.name)] for c in rubric.checks]
