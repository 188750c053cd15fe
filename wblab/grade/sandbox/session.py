"""A student's controller in a sandboxed child process, driven one loop period at a time.

This is the parent (trusted) side. :class:`SandboxSession` starts the runner (spawning, budgets,
verdicts and cleanup are :class:`~wblab.grade.sandbox.sandboxed.SandboxedProcess`'s) and then
exchanges one STEP/REPLY per loop period for all scenarios in lock-step. Whatever the child does
(garbage, silence, floods, crashes), the parent answers with a :class:`Verdict` within its
deadlines, never a hang or a traceback.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Sequence

from wblab.grade.sandbox import protocol as P
from wblab.grade.sandbox.limits import Limits
from wblab.grade.sandbox.sandboxed import SandboxedProcess, Wording
from wblab.grade.sandbox.verdict import SubmissionFailed, Verdict, clean

OBS_FIELDS = ("t", "phi", "theta", "psi", "phi_dot", "theta_dot", "psi_dot", "theta_ref", "psi_ref",
              "gyro_x", "gyro_y", "gyro_z", "accel_x", "accel_y", "accel_z")
assert len(OBS_FIELDS) == P.N_OBS

KINDS = ("python", "mathscript")

_WORDING = Wording(
    subject="the controller", process="the controller's process", crossing="update()'s two numbers",
    exit_advice="a controller must return from update(), never call os._exit() or end the process",
    loading="to import and build Controller(params, ts)")


class SandboxSession(SandboxedProcess):
    """One submission's controller, one instance per scenario, in a child process of its own.

    Use as a context manager; ``__exit__`` (and :meth:`close`) always kill the child's whole
    process tree and remove the private temporary folder::

        with SandboxSession(path, kind="python", controller_params=p, ts=0.01, n_scenarios=2) as s:
            s.start()
            commands = s.step([obs0, obs1])     # [(u_l, u_r) or None, ...]

    Parameters
    ----------
    submission : a folder holding ``controller.py`` (or one ``.m`` file for ``kind="mathscript"``),
        or the file itself.
    kind : ``"python"`` or ``"mathscript"``.
    controller_params : given to ``Controller(params, ts)`` with attribute access.
    ts : the loop period (s).
    n_scenarios : how many controllers to build (one per scenario, stepped in lock-step).
    limits : :class:`Limits`.
    isolation : ``"auto"`` (bubblewrap when :func:`bubblewrap_available`, else process),
        ``"bubblewrap"`` (RuntimeError here if it is not available) or ``"process"``.
    options : JSON-safe extras for the child: ``"seed"`` (int, seeds ``random``; default 0) and,
        for MathScript, ``"gains"`` (up to nine numbers for Gain1..Gain9).

    Attributes
    ----------
    failures : scenario index -> Verdict, for scenarios whose controller raised or returned
        something that is not two numbers; those scenarios are not stepped again.
    and those of :class:`~wblab.grade.sandbox.sandboxed.SandboxedProcess` (isolation,
    network_isolated, uid, seccomp, accounting, cpu_used, machine_busy, round_trips, stdout, stderr).
    """

    def __init__(self, submission: Path, *, kind: str, controller_params: dict[str, float], ts: float,
                 n_scenarios: int, limits: Limits = Limits(), isolation: str = "auto",
                 options: dict | None = None, entry: str | None = None) -> None:
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, not {kind!r}")
        if int(n_scenarios) < 1:
            raise ValueError("n_scenarios must be >= 1")
        if not (float(ts) > 0 and math.isfinite(float(ts))):
            raise ValueError("ts must be a positive number of seconds")
        options = dict(options or {})
        json.dumps(options)  # must be JSON-safe: it crosses to the child as JSON
        super().__init__(submission, copy_kind=kind, runner_kind=kind, entry=entry, limits=limits,
                         isolation=isolation, wording=_WORDING, seed=int(options.get("seed", 0)))
        self.kind = kind
        self.controller_params = {str(k): float(v) for k, v in controller_params.items()}
        self.ts = float(ts)
        self.n = int(n_scenarios)
        self.options = options
        self.failures: dict[int, Verdict] = {}
        self._active_now: list[bool] = []
        self._step_budget = self.limits.cpu_per_scenario * self.n
        self._reply_bound = P.max_reply_length(self.n)
        self._t_flight: float | None = None  # the flight time of the period being answered

    # -- what the base asks ----------------------------------------------------------------------
    def _init_message(self) -> dict:
        return {"params": self.controller_params, "ts": self.ts, "n": self.n, "options": self.options}

    def _run_overrun(self, cpu: float) -> str | None:
        lim = self.limits
        if cpu - self._cpu_ready > self._step_budget:
            # The budget, not the amount used (how far past it the watchdog looked is timing):
            # the same submission gets the same words on any machine.
            return (f"update() used more than the {self._step_budget:g} s of CPU time all loop periods "
                    f"may use ({lim.cpu_per_scenario:g} s per scenario, {self.n} flown together) "
                    "(an endless loop, or far too much work per period?)")
        return None

    def _idle_place(self) -> str:
        return "in update()"

    def _where(self) -> str:
        if self._phase == "start" or self._t_flight is None:
            return ""
        return f"t = {self._t_flight:.3f} s: "

    def _scenario(self) -> int | None:
        idx = [i for i, a in enumerate(self._active_now) if a]
        return idx[0] if len(idx) == 1 else None

    # -- step ------------------------------------------------------------------------------------
    def step(self, obs: Sequence[Sequence[float]], active: Sequence[bool] | None = None
             ) -> list[tuple[float, float] | None]:
        """One loop period for every scenario: ``obs[i]`` holds the OBS_FIELDS of scenario i.

        Returns (u_left, u_right) per active scenario, None for inactive or failed ones. A scenario
        whose controller raises or returns something that is not two numbers is recorded in
        :attr:`failures` (and inactive from then on); the others go on. A failure of the whole
        child (timeout, memory, crash, exit, tampering with the channel) raises SubmissionFailed,
        and so does every later call.
        """
        self._check_open("step")
        if len(obs) != self.n:
            raise ValueError(f"step() needs {self.n} observations, got {len(obs)}")
        rows = []
        for row in obs:
            row = tuple(float(v) for v in row)
            if len(row) != P.N_OBS:
                raise ValueError(f"an observation has {P.N_OBS} fields ({', '.join(OBS_FIELDS)})")
            rows.append(row)
        wanted = [True] * self.n if active is None else [bool(a) for a in active]
        if len(wanted) != self.n:
            raise ValueError(f"active needs {self.n} flags")
        act = [a and i not in self.failures for i, a in enumerate(wanted)]
        if not any(act):
            return [None] * self.n
        try:
            return self._step(rows, act)
        except SubmissionFailed as exc:
            self._die(exc)
            raise

    def _step(self, rows: list[tuple[float, ...]], act: list[bool]) -> list[tuple[float, float] | None]:
        self._begin()
        self._active_now = act
        self._t_flight = next(r[0] for r, a in zip(rows, act) if a)
        payload = self._request(P.STEP, P.encode_step(act, rows), P.REPLY, self._reply_bound)
        try:
            results = P.decode_reply(payload, act)
        except P.ProtocolError:
            raise self._bad_output("sent a malformed answer") from None
        out: list[tuple[float, float] | None] = []
        for i, (status, command, message) in enumerate(results):
            if status == P.S_OK:
                out.append(command)
                continue
            if status in P.STATUS_NAMES:
                t = rows[i][0]
                self.failures[i] = Verdict(P.STATUS_NAMES[status],
                                           clean(f"scenario {i}, t = {t:.3f} s: {message}"), i)
            out.append(None)
        return out
