"""The rubric schema of labs 1–4 (``kind = "kinematics" | "dynamics" | "answers"``): the same
``[rubric]``, ``[[scenario]]``, ``[[check]]`` and ``[limits]`` tables as a controller rubric, where
a scenario is a set of sampled inputs instead of a flight. Every mistake is one line naming the
file and the key, as in :mod:`wblab.grade.rubric`.

Schema (units at the edge: degrees, degrees per second, newtons, PWM)::

    [rubric]
    name = "Lab 3: the full equations of motion"   # required
    lab = 3                                       # required, 1–7
    kind = "dynamics"                             # kinematics | dynamics | answers
    model = "full"                                # dynamics: full (f(state, pwm, params)) | simplified
    seed = 3                                      # the draws derive from this and the scenario's name
    params = "my-machine.toml"                    # optional: what the function is given, and the reference uses
    theta_e = 0.0                                 # answers: the equilibrium pitch (°) the answers are at

    [[scenario]]                                  # kinematics and dynamics only
    name = "general states"                       # required, unique
    samples = 48                                  # uniform draws (default 32)
    corners = true                                # also every corner of the ranges (default true)
    phi = [-60, 60]                               # a range [low, high] or one fixed value
    theta_dot = 0                                 # rates in °/s; force (N), torque (N·m), pwm (both motors)
    points = [[1, 0], [0, 1], [0, 0]]             # kinematics: the 3×P body points rotate() is given
    duration = 2.0                                # dynamics: energy flights from each drawn state (s)
    ts = 0.01                                     # their RK4 step (s)

    [[check]]
    name = "roll equation"                        # required, unique within its scenario
    scenario = "general states"                   # required (not for answers)
    metric = "roll"                               # see MODEL_METRICS
    point = "left_rotor"                          # key_points: one point (default: all four)
    key = "A_lat"                                 # answers: which answer
    max = 1e-6                                    # the bound on the relative error
    points = 20
    partial = 1.0                                 # optional, as for controller checks
    visibility = "visible"
    requires = ["rates"]                          # optional, as for controller checks
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wblab.grade.models.reference import KEY_POINTS
from wblab.grade.models.sampling import MAX_CORNER_AXES, draw, sample_seed
from wblab.grade.results import VISIBILITIES
from wblab.grade.rubric_fields import (Where, named_scenarios, no_unknown, number, requires, string, table,
                                      unique_checks)
from wblab.params import Params

MODEL_KINDS = ("kinematics", "dynamics", "answers")
DYNAMICS_MODELS = ("simplified", "full")

# metric → (the rubric kind it belongs to, what it compares, the convention it calls)
MODEL_METRICS: dict[str, tuple[str, str, str | None]] = {
    "rotation": ("kinematics", "rotate(points, φ, θ, ψ)", "rotate"),
    "key_points": ("kinematics", "key_points(φ, θ, ψ, params)", "key_points"),
    "rates": ("dynamics", "ẋ[0:3] = (φ̇, θ̇, ψ̇)", "f"),
    "roll": ("dynamics", "roll acceleration φ̈", "f"),
    "pitch": ("dynamics", "pitch acceleration θ̈", "f"),
    "yaw": ("dynamics", "yaw acceleration ψ̈", "f"),
    "accelerations": ("dynamics", "accelerations (φ̈, θ̈, ψ̈)", "f"),
    "clipping": ("dynamics", "PWM limited to [0, 100] by f itself", "f"),
    "energy": ("dynamics", "energy drift with zero input", "f"),
    "answer": ("answers", "answer", None),
}

# The inputs each kind samples: (column, unit at the edge, factor to SI, default range at the edge).
_ANGLE = math.pi / 180.0
_KINEMATICS_INPUTS = (("phi", "°", _ANGLE, (-90.0, 90.0)), ("theta", "°", _ANGLE, (-80.0, 80.0)),
                      ("psi", "°", _ANGLE, (-180.0, 180.0)))
_STATE_INPUTS = (("phi", "°", _ANGLE, (-60.0, 60.0)), ("theta", "°", _ANGLE, (-60.0, 60.0)),
                 ("psi", "°", _ANGLE, (-180.0, 180.0)), ("phi_dot", "°/s", _ANGLE, (-120.0, 120.0)),
                 ("theta_dot", "°/s", _ANGLE, (-120.0, 120.0)), ("psi_dot", "°/s", _ANGLE, (-120.0, 120.0)))
INPUTS = {
    "kinematics": _KINEMATICS_INPUTS,
    "simplified": _STATE_INPUTS + (("force", "N", 1.0, (0.0, 12.0)), ("torque", "N·m", 1.0, (-0.4, 0.4))),
    # One range for both motors (`pwm`), drawn and cornered apart: one saturated and one not is
    # a typical state too.
    "full": _STATE_INPUTS + (("u_l", "PWM", 1.0, (0.0, 100.0)), ("u_r", "PWM", 1.0, (0.0, 100.0))),
}
# rotate() gets five points: the body axes and two general points (never three, so a 3×3 answer
# cannot hide a transposed 3×P one).
DEFAULT_POINTS = ((1.0, 0.0, 0.0, 0.3, -0.45), (0.0, 1.0, 0.0, -0.5, 0.2), (0.0, 0.0, 1.0, 0.7, 0.6))
MAX_SAMPLES = 2000
MAX_FLIGHT_STEPS = 20_000

_RUBRIC_KEYS = {"name", "lab", "points", "kind", "seed", "params", "model", "theta_e", "description"}
_SCENARIO_KEYS = {"name", "samples", "corners", "points", "duration", "ts", "pwm", "description"}
_CHECK_KEYS = {"name", "scenario", "metric", "point", "key", "max", "points", "partial", "visibility",
               "requires", "description"}


@dataclass(frozen=True, eq=False)
class SampleSet:
    """One scenario of a kinematics or dynamics rubric: the inputs the student's function is
    called at, in SI units, one row per call."""

    name: str
    columns: tuple[str, ...]
    rows: np.ndarray                  # (N, len(columns))
    n_drawn: int                      # the first n_drawn rows are draws, the rest corners
    points: np.ndarray | None = None  # kinematics: the 3×P body points given to rotate()
    duration: float | None = None     # dynamics: the energy flights' length (s)
    ts: float | None = None           # and their RK4 step (s)

    def column(self, name: str) -> np.ndarray:
        return self.rows[:, self.columns.index(name)]


@dataclass(frozen=True)
class AnswerSet:
    """The one scenario of an answers rubric: the equilibrium the answers are at."""

    name: str
    theta_e: float  # rad


@dataclass(frozen=True)
class ModelCheck:
    """One scored check of a labs 1–4 rubric (the fields reports and ``requires`` read are those
    of :class:`wblab.grade.rubric.Check`)."""

    name: str
    scenario: str
    metric: str
    signal: str       # what is compared: the equation, the point or the answer's key
    points: float
    bound: float
    partial: float | None = None
    visibility: str = "visible"
    requires: tuple[str, ...] = ()
    point: str | None = None  # key_points: one of KEY_POINTS, or None for all four
    key: str | None = None    # answers: one of answers.ANSWER_KEYS
    comparison: str = "max"   # every labs 1–4 metric is an error: measured ≤ bound passes


def answers_scenario_name(theta_e_deg: float) -> str:
    return f"answers at θ_e = {theta_e_deg:g}°"


def _range(w: Where, key: str, v, unit: str) -> tuple[float, float]:
    if isinstance(v, list):
        if len(v) != 2:
            raise w.err(key, f"expected [low, high] in {unit} or one number, got {len(v)} values")
        lo, hi = (number(w, key, x) for x in v)
        if lo > hi:
            raise w.err(key, f"expected low ≤ high, got [{lo:g}, {hi:g}]")
        return lo, hi
    x = number(w, key, v)
    return x, x


def _points(w: Where, key: str, v) -> np.ndarray:
    if (not isinstance(v, list) or len(v) != 3 or not all(isinstance(r, list) for r in v)
            or len({len(r) for r in v}) != 1 or not v[0]):
        raise w.err(key, "expected three rows (x, y, z) of the same length: a 3×P list of points (m)")
    pts = np.array([[number(w, key, x) for x in r] for r in v])
    if pts.shape[1] == 3:
        raise w.err(key, "give 1, 2 or at least 4 points: with exactly 3, a transposed answer "
                         "would look right")
    return pts


def _sample_set(w: Where, i: int, t, kind: str, model: str | None, seed: int) -> SampleSet:
    key = f"scenario[{i}]"
    t = table(w, key, t)
    inputs = INPUTS[model if kind == "dynamics" else kind]
    names = {c for c, *_ in inputs}
    allowed = _SCENARIO_KEYS | names
    if kind == "kinematics":
        allowed -= {"duration", "ts", "pwm"}
    else:
        allowed -= {"points"}
        if model == "full":
            allowed -= {"u_l", "u_r"}  # one `pwm` range for both motors
        else:
            allowed -= {"pwm"}
    no_unknown(w, key, t, allowed)
    if "name" not in t:
        raise w.err(f"{key}.name", "required key missing")
    name = string(w, f"{key}.name", t["name"])
    n = t.get("samples", 32)
    if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= MAX_SAMPLES:
        raise w.err(f"{key}.samples", f"expected an integer 0–{MAX_SAMPLES}, got {n!r}")
    corners = t.get("corners", True)
    if not isinstance(corners, bool):
        raise w.err(f"{key}.corners", f"expected true or false, got {corners!r}")
    ranges = []
    for col, unit, factor, default in inputs:
        src = "pwm" if col in ("u_l", "u_r") else col
        lo, hi = _range(w, f"{key}.{src}", t[src], unit) if src in t else default
        ranges.append((lo * factor, hi * factor))
    if n == 0 and not corners:
        raise w.err(f"{key}.samples", "no samples and no corners: the scenario would call nothing")
    try:
        rows = draw(sample_seed(seed, name), ranges, n, corners)
    except ValueError as exc:
        raise w.err(f"{key}.corners", f"{exc} (fix some with one number)") from None
    points = None
    if kind == "kinematics":
        points = _points(w, f"{key}.points", t["points"]) if "points" in t else np.array(DEFAULT_POINTS)
    duration = ts = None
    if "duration" in t or "ts" in t:
        if "duration" not in t or "ts" not in t:
            raise w.err(f"{key}.{'ts' if 'duration' in t else 'duration'}",
                        "an energy flight needs both duration and ts")
        duration = number(w, f"{key}.duration", t["duration"], positive=True)
        ts = number(w, f"{key}.ts", t["ts"], positive=True)
        if duration / ts > MAX_FLIGHT_STEPS:
            raise w.err(f"{key}.duration", f"{duration:g} s at {ts:g} s is {duration / ts:.3g} RK4 "
                                           f"steps; at most {MAX_FLIGHT_STEPS:,}")
        if ts > duration:
            raise w.err(f"{key}.ts", f"step {ts:g} s is longer than the duration {duration:g} s")
    return SampleSet(name, tuple(c for c, *_ in inputs), rows, n, points, duration, ts)


def _model_check(w: Where, i: int, t, kind: str, scenarios: dict, answers_name: str | None,
                 model: str | None = None) -> ModelCheck:
    key = f"check[{i}]"
    t = table(w, key, t)
    no_unknown(w, key, t, _CHECK_KEYS - ({"scenario", "point"} if kind == "answers" else {"key"}))
    required = ("name", "metric", "points", "max") + (("key",) if kind == "answers" else ("scenario",))
    for req in required:
        if req not in t:
            raise w.err(f"{key}.{req}", "required key missing")
    name = string(w, f"{key}.name", t["name"])
    mine = tuple(m for m, (k, _, _) in MODEL_METRICS.items() if k == kind)
    metric = string(w, f"{key}.metric", t["metric"], mine)
    if kind == "answers":
        from wblab.grade.models.answers import ANSWER_KEYS

        scen = answers_name
        answer = string(w, f"{key}.key", t["key"], tuple(ANSWER_KEYS))
        signal = answer
    else:
        answer = None
        scen = string(w, f"{key}.scenario", t["scenario"])
        if scen not in scenarios:
            raise w.err(f"{key}.scenario", f"no scenario named {scen!r} (have: {', '.join(scenarios)})")
        signal = metric
    point = None
    if "point" in t:
        if metric != "key_points":
            raise w.err(f"{key}.point", "only key_points checks name a point")
        point = string(w, f"{key}.point", t["point"], KEY_POINTS)
        signal = point
    if metric == "clipping" and model != "full":
        raise w.err(f"{key}.metric", "clipping is Lab 3's: it needs model = \"full\" (f(state, pwm, params))")
    if metric == "energy" and scenarios[scen].duration is None:
        raise w.err(f"{key}.metric", f"energy needs scenario {scen!r} to give duration and ts "
                                     "(the length and step of its flights)")
    points = number(w, f"{key}.points", t["points"], min_value=0)
    bound = number(w, f"{key}.max", t["max"], min_value=0)
    partial = t.get("partial")
    if partial is not None:
        partial = number(w, f"{key}.partial", partial, positive=True)
    vis = string(w, f"{key}.visibility", t.get("visibility", "visible"), VISIBILITIES)
    needs = requires(w, f"{key}.requires", t.get("requires", []))
    return ModelCheck(name, scen, metric, signal, points, bound, partial, vis, needs,
                      point, answer)


def parse_model_rubric(w: Where, data: dict, head: dict, kind: str, seed: int,
                       nominal: Params) -> tuple[Params, str | None, tuple, tuple[ModelCheck, ...]]:
    """(the parameters, the dynamics model, the scenarios, the checks) of a labs 1–4 rubric whose
    ``[rubric]`` table ``head`` is already known to be a table with a valid name, lab and kind."""
    no_unknown(w, "rubric", head, _RUBRIC_KEYS)
    model = None
    if kind == "dynamics":
        if "model" not in head:
            raise w.err("rubric.model", "required for kind = \"dynamics\": full (Lab 3, "
                                        "f(state, pwm, params)) or simplified (Lab 2, f(state, force, torque, params))")
        model = string(w, "rubric.model", head["model"], DYNAMICS_MODELS)
    elif "model" in head:
        raise w.err("rubric.model", f"only dynamics rubrics name a model, not {kind}")
    if "theta_e" in head and kind != "answers":
        raise w.err("rubric.theta_e", f"only answers rubrics have an equilibrium, not {kind}")
    scen_list = data.get("scenario", [])
    scenarios: dict = {}
    answers_name = None
    if kind == "answers":
        if scen_list:
            raise w.err("scenario", "an answers rubric has no [[scenario]]: its answers are at "
                                    "[rubric].theta_e")
        theta = number(w, "rubric.theta_e", head.get("theta_e", 0.0))
        if abs(theta) >= 90:
            raise w.err("rubric.theta_e", f"expected a pitch in (−90, 90) degrees, got {theta:g}")
        answers_name = answers_scenario_name(theta)
        scenarios[answers_name] = AnswerSet(answers_name, math.radians(theta))
    else:
        scenarios = named_scenarios(w, scen_list, lambda i, t: _sample_set(w, i, t, kind, model, seed),
                                    " (a set of sampled inputs)")
    # `requires` is checked with the controller rubrics' rule by load_rubric
    checks = unique_checks(w, data.get("check", []),
                           lambda i, t: _model_check(w, i, t, kind, scenarios, answers_name, model))
    return nominal, model, tuple(scenarios.values()), checks


__all__ = ["AnswerSet", "DEFAULT_POINTS", "DYNAMICS_MODELS", "INPUTS", "MAX_CORNER_AXES",
           "MODEL_KINDS", "MODEL_METRICS", "ModelCheck", "SampleSet", "answers_scenario_name",
           "parse_model_rubric"]
