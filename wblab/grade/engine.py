"""Grading one submission: the rubric's scenarios flown on the reference plant in this (trusted)
process, in lock-step, while the student's controller answers from its sandboxed child process.

Nothing that comes back from the child is trusted beyond "two floats per scenario": the plant,
the noise, the metrics and the scores all live here.
"""

from __future__ import annotations

import hashlib
import math
import re
import time
from dataclasses import dataclass

import numpy as np

from wblab.dynamics import State
from wblab.grade.checks import score_rubric
from wblab.grade.results import StudentResult
from wblab.grade.rubric import Rubric, Scenario
from wblab.grade.submissions import Submission
from wblab.grade.verdicts import failure_verdict, record_usage, refusal, student_result
from wblab.plant import Plant, clip_pwm
from wblab.sensors import SensorSpec, Sensors
from wblab.trajectory import Trajectory


def scenario_seed(rubric_seed: int, scenario: str, realization: int = 0) -> int:
    """Noise seed of one realization of a scenario, from the rubric alone: never from the student
    (identical code gets identical measurements), the child, or the order of grading, so a
    regrade, another ``--jobs`` or Gradescope gives the same numbers."""
    h = hashlib.sha256(f"{rubric_seed}\0{scenario}\0{realization}".encode()).digest()
    return int.from_bytes(h[:8], "little")


def realization_seeds(rubric: Rubric, scen: Scenario) -> list[int]:
    """The seeds of the scenario's ``noise_realizations`` flights, in order."""
    return [scenario_seed(rubric.seed, scen.name, r) for r in range(scen.noise_realizations)]


@dataclass
class _Flight:
    """One scenario being flown."""

    scen: Scenario
    plant: Plant
    sensors: Sensors
    n: int
    x: State
    t: np.ndarray
    xs: np.ndarray
    cmds: np.ndarray
    refs: np.ndarray
    k: int = 0
    forces: tuple[float, float] = (0.0, 0.0)
    ended: str | None = None
    kind: str | None = None  # verdict kind of what ended it
    nonfinite: bool = False
    realization: int = 0  # which of the scenario's noise realizations

    @property
    def label(self) -> str:
        """The scenario's name, with the realization when it flies several."""
        if self.scen.noise_realizations == 1:
            return self.scen.name
        return f"{self.scen.name} (noise realization {self.realization + 1})"

    @property
    def active(self) -> bool:
        return self.ended is None and self.k < self.n

    def observation(self) -> list[float]:
        s = self.scen
        t = float(self.t[self.k])
        seen = self.sensors.encoders(self.x)
        # Only a MathScript node reads the IMU; a Python controller's fields stay zero.
        gyro, accel = (self.sensors.imu(self.x, self.forces) if self.sensors.spec.imu
                       else ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
        return [t, *seen, s.theta_ref(t), s.psi_ref(t), *gyro, *accel]

    def apply(self, out, ts: float) -> None:
        k = self.k
        u_l, u_r = out
        t = float(self.t[k])
        if not (math.isfinite(u_l) and math.isfinite(u_r)):
            self.ended = f"update() returned a non-finite PWM ({u_l}, {u_r}) at t = {t:.2f} s"
            self.kind, self.nonfinite = "bad_output", True
            return
        self.xs[k] = self.x
        self.cmds[k] = (u_l, u_r)
        self.refs[k] = (self.scen.theta_ref(t), self.scen.psi_ref(t))
        self.k = k + 1
        if self.k < self.n:
            self.forces = self.plant.forces(u_l, u_r)
            x = self.plant.advance_forces(self.x, *self.forces, ts)
            if not math.isfinite(sum(x)):
                self.ended = f"the whirlybird's state diverged after t = {t:.2f} s"
                self.kind = "diverged"
            self.x = x

    def trajectory(self) -> Trajectory:
        k = self.k
        u = np.vectorize(clip_pwm)(self.cmds[:k]) if k else self.cmds[:0]
        # The report draws from the trajectory alone: it needs the scenario as graded (edges,
        # plant for the force) and where and why the flight stopped.
        stopped = float(self.t[min(k, self.n - 1)]) if self.ended else None
        return Trajectory(t=self.t[:k], x=self.xs[:k], u=u, ref=self.refs[:k], u_cmd=self.cmds[:k],
                          meta={"scenario": self.scen.name, "model": self.scen.model,
                                "scenario_spec": self.scen, "ended": self.ended,
                                "ended_kind": self.kind, "stopped_at": stopped})


def _flight(scen: Scenario, seed: int, imu: bool, realization: int = 0) -> _Flight:
    n = int(round(scen.duration / scen.ts)) + 1
    plant = Plant(scen.plant, scen.model, scen.substeps)
    sensors = Sensors(SensorSpec(scen.noise_angle, scen.noise_rate, imu), plant, seed)
    return _Flight(scen, plant, sensors, n, tuple(scen.x0), np.arange(n) * scen.ts,
                   np.zeros((n, 6)), np.zeros((n, 2)), np.zeros((n, 2)), realization=realization)


def _flights(rubric: Rubric, imu: bool) -> list[_Flight]:
    """Every flight of the rubric: each scenario once per noise realization, in rubric order."""
    return [_flight(s, seed, imu, r) for s in rubric.scenarios
            for r, seed in enumerate(realization_seeds(rubric, s))]


def _fly_group(sub: Submission, rubric: Rubric, flights: list[_Flight], ts: float, isolation: str,
               limits, options: dict, info: dict, open_session=None) -> None:
    """Fly scenarios sharing one loop period in lock-step over one sandboxed child (or the
    session ``open_session`` makes: trusted code only, see :mod:`wblab.grade.inprocess`)."""
    from wblab.grade.sandbox.preflight import isolation_label
    from wblab.grade.sandbox.session import SandboxSession, SubmissionFailed

    params = rubric.controller_params.values()
    try:
        with (open_session or SandboxSession)(
                sub.path, kind=sub.kind, controller_params=params, ts=ts, n_scenarios=len(flights),
                limits=limits, isolation=isolation, options=options, entry=sub.entry) as session:
            info["isolation"] = isolation_label(session.isolation)
            try:
                session.start()
                while any(f.active for f in flights):
                    active = [f.active for f in flights]
                    obs = [f.observation() if a else [0.0] * 15 for f, a in zip(flights, active)]
                    outs = session.step(obs, active)
                    for i, (f, a) in enumerate(zip(flights, active)):
                        if not a:
                            continue
                        if outs[i] is None:
                            v = session.failures.get(i)
                            # The sandbox numbers scenarios; the report names them already.
                            f.ended = (re.sub(r"^scenario \d+, ", "", v.message) if v
                                       else "the controller gave no command")
                            f.kind = v.kind if v else "bad_output"
                        else:
                            f.apply(outs[i], ts)
            except SubmissionFailed as exc:
                for f in flights:
                    if f.active:
                        f.ended, f.kind = exc.verdict.message, exc.verdict.kind
                info.setdefault("failure", exc.verdict)
            finally:
                record_usage(info, session)
    except SubmissionFailed as exc:  # refused before it ran (unreadable or oversized submission)
        for f in flights:
            if f.active:
                f.ended, f.kind = exc.verdict.message, exc.verdict.kind
        info.setdefault("failure", exc.verdict)


def grade_submission(sub: Submission, rubric: Rubric, *, isolation: str = "auto",
                     limits=None, open_session=None) -> tuple[StudentResult, dict[str, Trajectory]]:
    """Fly every scenario for one submission and score every check.

    Returns the student's result and the trajectories flown (for ``--report-dir`` pictures).
    ``open_session`` replaces the sandbox for *trusted* code only (a course's reference solution:
    :func:`wblab.grade.inprocess.grade_trusted`); a student's submission always takes the default.
    """
    from wblab.grade.sandbox.limits import from_rubric

    if rubric.grades_models:  # labs 1–4: functions called at samples, or answers read
        from wblab.grade.models.engine import grade_model_submission

        return grade_model_submission(sub, rubric, isolation=isolation, limits=limits,
                                      open_session=open_session)
    t0 = time.monotonic()
    refused = refusal(sub, rubric)
    if refused is not None:
        return refused, {}
    if limits is None:
        limits = from_rubric(rubric.limits)
    imu = sub.kind == "mathscript"
    flights = {(f.scen.name, f.realization): f for f in _flights(rubric, imu)}
    info: dict = {}
    options = {"gains": list(sub.gains)} if sub.gains is not None else {}
    for ts in sorted({s.ts for s in rubric.scenarios}):
        group = [f for f in flights.values() if f.scen.ts == ts]
        _fly_group(sub, rubric, group, ts, isolation, limits, options, info, open_session)
    flown: dict[str, list] = {s.name: [] for s in rubric.scenarios}
    for f in flights.values():
        flown[f.scen.name].append((f.trajectory(), f.ended, f.nonfinite))
    trajs = {name: runs[0][0] for name, runs in flown.items()}  # pictures: the first realization
    for name, traj in trajs.items():
        traj.meta["checks"] = tuple(c for c in rubric.checks if c.scenario == name)
    checks = score_rubric(rubric, flown)
    verdict, message = failure_verdict([(f.label, f.ended, f.kind) for f in flights.values() if f.ended],
                                       "ran to the end of every scenario")
    if sub.note:
        message += f" (note: {sub.note})"
    result = student_result(sub, rubric, checks, verdict, message, info, t0)
    return result, trajs
