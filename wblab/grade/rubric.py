"""Rubrics (``rubrics/*.toml``): the lab, its scenarios and its checks, validated so that a typo in a
rubric is a one-line error naming the file and key, never a silently different grade.

Schema (units at the edge: degrees, seconds, percent, newtons)::

    [rubric]
    name = "Lab 6: successive loop closure"   # required
    lab = 6                                   # required, 1–7
    points = 100                              # optional; if given, must equal the checks' sum
    kind = "any"                              # python | mathscript | any: what submissions it takes
    seed = 6                                  # noise seeds derive from this and the scenario (never the student)
    ts = 0.01                                 # default loop period (s)
    controller_params = "p.toml"              # optional: what controllers are told (default Appendix A)
    stops = { theta = [-49.9, 89.0] }         # optional stops (degrees) for every scenario; default
                                              # the machine's (params.MACHINE_STOPS_DEG); {} = none

    [limits]                                  # optional sandbox limits (see Limits): CPU seconds
    cpu_per_scenario = 3.0

    [[scenario]]
    name = "pitch step"                       # required, unique
    duration = 15.0                           # required (s)
    theta_ref = "step:30@1"                   # reference syntax of ``wblab simulate`` (degrees)
    psi_ref = "0"
    x0 = [0, 0, 0, 0, 0, 0]                   # degrees and degrees/s
    ts = 0.01                                 # optional, else [rubric].ts
    model = "full"                            # full | simplified
    plant_params = "moe.toml"                 # optional: the plant differs from the nominal one
    mismatch = { km = 0.9 }                   # optional: factors on the plant's parameters
    noise = { angle_deg = 0.05, rate_deg_s = 0.5 }   # optional sensor noise σ
    noise_realizations = 3                    # optional (needs noise): fly 3 seeded noise draws
    noise_score = "worst"                     # worst | mean: how each check combines them
    stops = { theta = [-49.9, 89.0] }         # optional, overrides [rubric].stops
    substeps = 1

    [[check]]
    name = "pitch rise time"                  # required, unique within its scenario
    scenario = "pitch step"                   # required
    metric = "rise_time"                      # see METRICS
    signal = "theta"                          # theta | psi | phi (angle metrics)
    edge = 0                                  # optional: which reference edge (default: every one, worst)
    max = 1.0                                 # the bound: max for "≤" metrics, min for "≥" ones
    points = 10
    partial = 0.5                             # optional: credit falls linearly to 0 at 50 % past the bound
    visibility = "visible"                    # visible | hidden | after_due_date | after_published
    window = [10, 15]                         # optional time window (s) for hold/RMS/force metrics
    at = 0.0                                  # equilibrium_force at one instant instead of a window
    requires = ["pitch rise time"]            # optional: scaled by these checks' credit (same scenario)
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wblab.errors import WblabError
from wblab.grade.models.schema import MODEL_KINDS, parse_model_rubric
from wblab.grade.results import VISIBILITIES
from wblab.grade.rubric_fields import (Where, named_scenarios, no_unknown, number, params_file, requires,
                                      string, table, unique_checks)
from wblab.params import APPENDIX_A, Params, read_toml
from wblab.signals import Signal, parse_signal

# metric → (bound key, unit, what it is measured on, phrase)
METRICS: dict[str, tuple[str | None, str, str, str]] = {
    "rise_time": ("max", "s", "step", "rise time"),
    "overshoot": ("max", "%", "step", "overshoot"),
    "damping": ("min", "", "step", "damping ratio from overshoot"),
    "settling_time": ("max", "s", "step", "settling time"),
    "steady_state_error": ("max", "°", "step", "steady-state error"),
    "tracking_rms": ("max", "°", "angle", "tracking RMS error"),
    "angle_bound": ("max", "°", "angle", "largest |angle|"),
    "equilibrium_force": ("max", "N", "force", "|F − F_e(θ)|"),
    "pwm_limits": (None, "PWM", "pwm", "PWM commands outside [0, 100]"),
    "saturation_fraction": ("max", "", "pwm", "fraction of time saturated"),
    "finite": (None, "", "pwm", "commands finite"),
}
SIGNALS = ("theta", "psi", "phi")
KINDS = ("python", "mathscript", "any")
_RUBRIC_KEYS = {"name", "lab", "points", "kind", "seed", "ts", "controller_params", "stops",
                "description"}
_SCENARIO_KEYS = {"name", "duration", "theta_ref", "psi_ref", "x0", "ts", "model", "plant_params",
                  "mismatch", "noise", "noise_realizations", "noise_score", "substeps", "stops",
                  "description"}
_CHECK_KEYS = {"name", "scenario", "metric", "signal", "edge", "max", "min", "points", "partial",
               "visibility", "window", "at", "requires", "description"}
NOISE_SCORES = ("worst", "mean")
MAX_REALIZATIONS = 20  # noise draws per scenario (each is a whole flight)
MAX_PERIODS = 1_000_000  # loop periods per scenario (a typo like duration = 1e7 is not a rubric)
_LIMIT_KEYS = {"cpu_start", "cpu_per_scenario", "cpu_per_call", "cpu_total", "idle_seconds",
               "wall_backstop", "memory_bytes", "file_size_bytes", "open_files", "processes", "output_bytes"}


@dataclass(frozen=True)
class Scenario:
    """One flight the rubric makes every submission fly (SI units inside)."""

    name: str
    duration: float
    theta_ref: Signal
    psi_ref: Signal
    x0: tuple[float, ...]
    ts: float
    model: str
    plant: Params
    noise_angle: float
    noise_rate: float
    substeps: int
    noise_realizations: int = 1  # seeded noise draws flown, each a whole flight of its own
    noise_score: str = "worst"  # how a check combines them: "worst" or "mean"

    def reference(self, signal: str) -> Signal | None:
        return {"theta": self.theta_ref, "psi": self.psi_ref}.get(signal)


@dataclass(frozen=True)
class Check:
    """One scored check of one scenario."""

    name: str
    scenario: str
    metric: str
    signal: str
    points: float
    bound: float | None
    edge: int | None = None
    partial: float | None = None
    visibility: str = "visible"
    window: tuple[float, float] | None = None
    at: float | None = None
    requires: tuple[str, ...] = ()  # checks of the same scenario whose credit scales this one

    @property
    def comparison(self) -> str:
        """"max" (measured ≤ bound), "min" (measured ≥ bound) or "none"."""
        return METRICS[self.metric][0] or "none"


@dataclass(frozen=True)
class Rubric:
    """A validated rubric."""

    name: str
    lab: int
    path: str
    hash: str
    kind: str
    seed: int
    controller_params: Params
    scenarios: tuple[Scenario, ...]
    checks: tuple[Check, ...]
    limits: dict = field(default_factory=dict)
    model: str | None = None  # dynamics rubrics: "full" (Lab 3) or "simplified" (Lab 2)

    @property
    def submission_kind(self) -> str:
        """What discovery looks for: the rubric's kind, and for dynamics which f (Lab 2's or 3's)."""
        return f"{self.kind}:{self.model}" if self.kind == "dynamics" else self.kind

    @property
    def grades_models(self) -> bool:
        """Whether it grades a lab 1–4 file (kinematics, dynamics, answers), not a controller."""
        return self.kind in MODEL_KINDS

    @property
    def max_score(self) -> float:
        return float(sum(c.points for c in self.checks))

    def scenario(self, name: str) -> Scenario:
        return next(s for s in self.scenarios if s.name == name)


def _scenario(w: Where, i: int, t: Any, nominal: Params, default_ts: float,
              default_stops: Any) -> Scenario:
    key = f"scenario[{i}]"
    t = table(w, key, t)
    no_unknown(w, key, t, _SCENARIO_KEYS)
    for req in ("name", "duration"):
        if req not in t:
            raise w.err(f"{key}.{req}", "required key missing")
    name = string(w, f"{key}.name", t["name"])
    duration = number(w, f"{key}.duration", t["duration"], positive=True)
    refs = {}
    for r in ("theta_ref", "psi_ref"):
        try:
            refs[r] = parse_signal(str(t.get(r, "0")), f"{w.path}: {key}.{r}")
        except WblabError as exc:
            raise WblabError(str(exc).split(". Reference syntax")[0]) from None
    x0 = t.get("x0", [0, 0, 0, 0, 0, 0])
    if not isinstance(x0, list) or len(x0) != 6:
        raise w.err(f"{key}.x0", "expected six numbers (φ, θ, ψ in °, φ̇, θ̇, ψ̇ in °/s)")
    x0r = tuple(math.radians(number(w, f"{key}.x0", v)) for v in x0)
    ts = number(w, f"{key}.ts", t.get("ts", default_ts), positive=True)
    if ts > duration:
        raise w.err(f"{key}.ts", f"loop period {ts:g} s is longer than the duration {duration:g} s")
    if duration / ts > MAX_PERIODS:
        raise w.err(f"{key}.duration", f"{duration:g} s at {ts:g} s is {duration / ts:.3g} loop "
                                       f"periods; at most {MAX_PERIODS:,} per scenario")
    model = string(w, f"{key}.model", t.get("model", "full"), ("full", "simplified"))
    plant = params_file(w, f"{key}.plant_params", t["plant_params"]) if "plant_params" in t else nominal
    if "mismatch" in t:
        mm = table(w, f"{key}.mismatch", t["mismatch"])
        factors = {}
        for k, v in mm.items():
            if k not in APPENDIX_A:
                raise w.err(f"{key}.mismatch.{k}", f"unknown parameter; expected one of {', '.join(APPENDIX_A)}")
            factors[k] = getattr(plant, k) * number(w, f"{key}.mismatch.{k}", v, positive=True)
        try:
            plant = plant.with_overrides(**factors)
        except WblabError as exc:
            raise w.err(f"{key}.mismatch", str(exc)) from None
    stops = t.get("stops", default_stops)
    if stops is None:  # the machine the course flies (and `wblab simulate` by default)
        from wblab.params import with_machine_stops

        plant = with_machine_stops(plant)
    else:
        from wblab.params import parse_stops

        try:
            plant = plant.with_overrides(**parse_stops(stops, f"{w.path}: {key}"))
        except WblabError as exc:
            raise w.err(f"{key}.stops", str(exc).split(": ", 1)[-1]) from None
    from wblab.params import unreachable_pitch

    problem = unreachable_pitch(plant, *(math.degrees(v) for v in refs["theta_ref"].extremes(duration)))
    if problem:
        raise w.err(f"{key}.theta_ref", problem)
    noise = table(w, f"{key}.noise", t.get("noise", {}))
    no_unknown(w, f"{key}.noise", noise, {"angle_deg", "rate_deg_s"})
    n_ang = math.radians(number(w, f"{key}.noise.angle_deg", noise.get("angle_deg", 0.0), min_value=0))
    n_rate = math.radians(number(w, f"{key}.noise.rate_deg_s", noise.get("rate_deg_s", 0.0), min_value=0))
    sub = t.get("substeps", 1)
    if isinstance(sub, bool) or not isinstance(sub, int) or sub < 1:
        raise w.err(f"{key}.substeps", f"expected a positive integer, got {sub!r}")
    reals = t.get("noise_realizations", 1)
    if isinstance(reals, bool) or not isinstance(reals, int) or not 1 <= reals <= MAX_REALIZATIONS:
        raise w.err(f"{key}.noise_realizations",
                    f"expected an integer 1–{MAX_REALIZATIONS}, got {reals!r}")
    if reals > 1 and n_ang == 0 and n_rate == 0:
        raise w.err(f"{key}.noise_realizations",
                    f"{reals} realizations of a scenario without noise are one flight; give noise")
    how = string(w, f"{key}.noise_score", t.get("noise_score", "worst"), NOISE_SCORES)
    return Scenario(name, duration, refs["theta_ref"], refs["psi_ref"], x0r, ts, model, plant,
                    n_ang, n_rate, sub, reals, how)


def _check(w: Where, i: int, t: Any, scenarios: dict[str, Scenario]) -> Check:
    key = f"check[{i}]"
    t = table(w, key, t)
    no_unknown(w, key, t, _CHECK_KEYS)
    for req in ("name", "scenario", "metric", "points"):
        if req not in t:
            raise w.err(f"{key}.{req}", "required key missing")
    name = string(w, f"{key}.name", t["name"])
    scen = string(w, f"{key}.scenario", t["scenario"])
    if scen not in scenarios:
        raise w.err(f"{key}.scenario", f"no scenario named {scen!r} (have: {', '.join(scenarios)})")
    metric = string(w, f"{key}.metric", t["metric"], tuple(METRICS))
    bound_key, _, on, _ = METRICS[metric]
    signal = t.get("signal", "theta" if on in ("step", "angle") else "pwm")
    if on in ("step", "angle"):
        signal = string(w, f"{key}.signal", signal, SIGNALS if on == "angle" else ("theta", "psi"))
    points = number(w, f"{key}.points", t["points"], min_value=0)
    other = {"max": "min", "min": "max"}.get(bound_key or "", None)
    if other and other in t:
        raise w.err(f"{key}.{other}", f"metric {metric} takes '{bound_key}', not '{other}'")
    bound = None
    if bound_key:
        if bound_key not in t:
            raise w.err(f"{key}.{bound_key}", f"metric {metric} needs its bound '{bound_key}'")
        bound = number(w, f"{key}.{bound_key}", t[bound_key], min_value=0)
    elif "max" in t or "min" in t:
        raise w.err(key, f"metric {metric} takes no bound")
    edge = t.get("edge")
    sc = scenarios[scen]
    if on == "step":
        edges = sc.reference(signal).edges(sc.duration)
        if not edges:
            raise w.err(f"{key}.metric", f"{metric} needs a step or square-wave {signal}_ref in "
                                         f"scenario {scen!r}")
        if edge is not None and (isinstance(edge, bool) or not isinstance(edge, int)
                                 or not 0 <= edge < len(edges)):
            raise w.err(f"{key}.edge", f"expected an edge index in 0..{len(edges) - 1}, got {edge!r}")
    elif edge is not None:
        raise w.err(f"{key}.edge", f"metric {metric} is not measured on a step")
    partial = t.get("partial")
    if partial is not None:
        partial = number(w, f"{key}.partial", partial, positive=True)
        if bound_key is None:
            raise w.err(f"{key}.partial", f"metric {metric} is pass/fail")
    vis = string(w, f"{key}.visibility", t.get("visibility", "visible"), VISIBILITIES)
    window = t.get("window")
    if window is not None:
        if not isinstance(window, list) or len(window) != 2:
            raise w.err(f"{key}.window", "expected [start, end] in seconds")
        a, b = (number(w, f"{key}.window", v, min_value=0) for v in window)
        if not a < b <= sc.duration:
            raise w.err(f"{key}.window", f"expected start < end ≤ {sc.duration:g} s, got [{a:g}, {b:g}]")
        window = (a, b)
    at = t.get("at")
    if at is not None:
        if metric != "equilibrium_force":
            raise w.err(f"{key}.at", "only equilibrium_force is measured at one instant")
        at = number(w, f"{key}.at", at, min_value=0)
        if at > sc.duration:
            raise w.err(f"{key}.at", f"expected a time within the {sc.duration:g} s scenario")
    needs = requires(w, f"{key}.requires", t.get("requires", []))
    return Check(name, scen, metric, signal, points, bound, edge, partial, vis, window, at,
                 needs)


def _shown_with(needed: str, shown: str) -> bool:
    """Whether a check of visibility ``needed`` is shown whenever one of visibility ``shown`` is
    (a hidden check shows nothing; a visible check is shown whenever any is)."""
    return shown == "hidden" or needed == "visible" or needed == shown


def _controller_rubric(w: Where, data: dict, head: dict, nominal: Params) -> tuple[tuple, tuple]:
    """The scenarios (flights) and checks of a controller rubric."""
    no_unknown(w, "rubric", head, _RUBRIC_KEYS)
    ts = number(w, "rubric.ts", head.get("ts", 0.01), positive=True)
    if "controller_params" in head:
        nominal = params_file(w, "rubric.controller_params", head["controller_params"])
    scenarios = named_scenarios(w, data.get("scenario", []),
                                lambda i, t: _scenario(w, i, t, nominal, ts, head.get("stops")))
    checks = unique_checks(w, data.get("check", []), lambda i, t: _check(w, i, t, scenarios))
    return nominal, tuple(scenarios.values()), checks


def _check_requirements(w: Where, checks) -> None:
    """Every ``requires`` names another check of the same scenario that is shown whenever the
    check itself is (its message names it)."""
    by_key = {(c.scenario, c.name): c for c in checks}
    for i, c in enumerate(checks):
        for r in c.requires:
            if r == c.name or (c.scenario, r) not in by_key:
                raise w.err(f"check[{i}].requires", f"no other check {r!r} in scenario {c.scenario!r}")
            needed = by_key[(c.scenario, r)].visibility
            if not _shown_with(needed, c.visibility):
                # "not scored: needs 'X' to pass first" would show X's name to the student
                raise w.err(f"check[{i}].requires",
                            f"{c.visibility} check {c.name!r} requires {r!r}, which is {needed}: "
                            f"its message would name that check; make {r!r} {c.visibility} "
                            f"or this one {needed}")


def load_rubric(path: Path | str, params: Params | None = None) -> Rubric:
    """Read and validate a rubric; every problem is one line naming the file and the key.

    ``params`` (``--params``: a lab group's own machine) replaces Appendix A as the nominal
    parameters: what scenarios fly and what the student's code is told, unless the rubric names
    files of its own for those (``controller_params``, ``plant_params``, ``params``), which are
    deliberate and win."""
    path = Path(path)
    data = read_toml(path, "rubric")
    w = Where(path)
    no_unknown(w, "", data, {"rubric", "scenario", "check", "limits"})
    head = table(w, "rubric", data.get("rubric", None) if "rubric" in data else None) if "rubric" in data else None
    if head is None:
        raise w.err("rubric", "missing [rubric] table (name, lab)")
    for req in ("name", "lab"):
        if req not in head:
            raise w.err(f"rubric.{req}", "required key missing")
    name = string(w, "rubric.name", head["name"])
    lab = head["lab"]
    if isinstance(lab, bool) or not isinstance(lab, int) or not 1 <= lab <= 7:
        raise w.err("rubric.lab", f"expected a lab number 1–7, got {lab!r}")
    kind = string(w, "rubric.kind", head.get("kind", "any"), KINDS + MODEL_KINDS)
    seed = head.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise w.err("rubric.seed", f"expected an integer, got {seed!r}")
    nominal = params if params is not None else Params()
    model = None
    if kind in MODEL_KINDS:
        if "params" in head:
            nominal = params_file(w, "rubric.params", head["params"])
        nominal, model, scenarios, checks = parse_model_rubric(w, data, head, kind, seed, nominal)
    else:
        nominal, scenarios, checks = _controller_rubric(w, data, head, nominal)
    _check_requirements(w, checks)
    total = sum(c.points for c in checks)
    if "points" in head and abs(number(w, "rubric.points", head["points"]) - total) > 1e-9:
        raise w.err("rubric.points", f"is {head['points']} but the checks' points add up to {total:g}")
    limits = table(w, "limits", data.get("limits", {}))
    from wblab.grade.sandbox.limits import RENAMED, from_rubric

    for k in limits:
        if k in RENAMED:
            raise w.err(f"limits.{k}", f"budgets count CPU seconds now, not the grader's waiting: "
                                       f"use {RENAMED[k]} (see docs/grading.md, Limits)")
    no_unknown(w, "limits", limits, _LIMIT_KEYS)
    for k, v in limits.items():
        number(w, f"limits.{k}", v, positive=True)
    try:
        from_rubric(limits)
    except ValueError as exc:
        raise w.err("limits", str(exc).replace("Limits.", "")) from None
    digest = hashlib.sha256(path.read_bytes())
    if params is not None:  # another machine is another rubric: --resume must not reuse its grades
        digest.update(repr(sorted(params.values().items())).encode())
    return Rubric(name, lab, str(path), digest.hexdigest(), kind, seed, nominal, scenarios,
                  checks, dict(limits), model)
