"""The closed loop of the guide's Figure 3.2: at each loop period the controller sees the (measured)
state and the references, its PWM is held over the period, and the plant moves on.
"""

from __future__ import annotations

import math
from typing import Callable, Protocol, Sequence

import numpy as np

from wblab.dynamics import State
from wblab.errors import WblabError
from wblab.params import Params
from wblab.plant import Plant, clip_pwm
from wblab.sensors import SensorSpec, Sensors
from wblab.signals import Signal, constant
from wblab.trajectory import Trajectory


class ControllerLike(Protocol):
    def update(self, t: float, state: Sequence[float], ref: tuple[float, float]): ...


MAX_PERIODS = 10_000_000  # about 1.6 GB of samples; a longer run is a typo, not a lab


class PlantDiverged(WblabError):
    """The plant's state stopped being finite: usually the pitch reached ±90°, where Euler angles
    are singular (the real head would have hit its stop long before)."""

    def __init__(self, message: str, t: float) -> None:
        super().__init__(message)
        self.t = t


class ControllerError(WblabError):
    """The controller raised or returned something that is not two finite PWM numbers."""

    def __init__(self, message: str, kind: str, t: float) -> None:
        super().__init__(message)
        self.kind = kind  # "exception" or "bad_output", the grader's verdict kinds
        self.t = t


def check_command(out, t: float, who: str = "controller") -> tuple[float, float]:
    """The controller's return value as two finite floats, or a :class:`ControllerError`."""
    try:
        u_l, u_r = out
        u_l, u_r = float(u_l), float(u_r)
    except Exception:
        raise ControllerError(
            f"{who}: update() must return two numbers (u_left, u_right), got {_short(out)} "
            f"at t = {t:.2f} s",
            "bad_output",
            t,
        ) from None
    if not (math.isfinite(u_l) and math.isfinite(u_r)):
        raise ControllerError(
            f"{who}: update() returned a non-finite PWM ({u_l}, {u_r}) at t = {t:.2f} s",
            "bad_output",
            t,
        )
    return u_l, u_r


def _short(v) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def simulate(
    controller: ControllerLike,
    params: Params,
    *,
    duration: float,
    ts: float = 0.01,
    x0: Sequence[float] | None = None,
    theta_ref: Signal | None = None,
    psi_ref: Signal | None = None,
    model: str = "full",
    substeps: int = 1,
    noise: SensorSpec | None = None,
    name: str = "controller",
    seed: int = 0,
    plant: Plant | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Trajectory:
    """Fly ``controller`` on the plant for ``duration`` seconds at loop period ``ts``.

    The controller is called at t_k = k·Ts for k = 0 … round(duration/Ts), each command held over
    one period (zero-order hold, as the hardware does) and clipped to [0, 100] by the plant.
    ``noise`` adds Gaussian encoder noise; a controller with ``needs_imu`` (a MathScript node)
    also gets the IMU through ``observe_imu`` before each ``update``. ``seed`` seeds both.
    ``plant`` flies another plant of ``params`` (a student's own model) instead of the reference.
    ``progress(done, total)`` is called every 1/200 of the loop periods (a long run's bar).
    """
    if not (duration > 0 and math.isfinite(duration)):
        raise WblabError(f"--duration: expected a positive number of seconds, got {duration!r}")
    if not (ts > 0 and math.isfinite(ts)):
        raise WblabError(f"--ts: expected a positive loop period in seconds, got {ts!r}")
    if ts > duration:
        raise WblabError(f"--ts: the loop period {ts:g} s is longer than --duration {duration:g} s")
    if duration / ts > MAX_PERIODS:
        raise WblabError(f"--duration/--ts: {duration:g} s at {ts:g} s is {duration / ts:.3g} loop "
                         f"periods; at most {MAX_PERIODS:,} in one run")
    plant = plant or Plant(params, model=model, substeps=substeps)
    theta_ref = theta_ref or constant(0.0)
    psi_ref = psi_ref or constant(0.0)
    x: State = tuple(float(v) for v in (x0 if x0 is not None else (0.0,) * 6))  # type: ignore
    if len(x) != 6:
        raise WblabError(f"--x0: expected six numbers (φ, θ, ψ, φ̇, θ̇, ψ̇), got {len(x)}")
    imu = bool(getattr(controller, "needs_imu", False))
    spec = noise or SensorSpec()
    sensors = Sensors(SensorSpec(spec.sigma_angle, spec.sigma_rate, imu), plant, seed)
    forces = (0.0, 0.0)
    n = int(round(duration / ts)) + 1
    t_arr = np.arange(n) * ts
    xs = np.empty((n, 6))
    us = np.empty((n, 2))
    cmds = np.empty((n, 2))
    refs = np.empty((n, 2))
    update = controller.update
    # The controller's own signals (the cascade's φ_c) are kept by the controller itself, so the
    # loop below pays nothing for them: one call before the run, one after. Only wblab's own
    # controllers are asked (a student's class may use these names for something else).
    own = type(controller).__module__.startswith("wblab.")
    begin_log = getattr(controller, "begin_log", None) if own else None
    if begin_log is not None:
        begin_log()
    # one comparison a period on the hot path; without a bar, a tick that never comes
    every = max(1, n // 200)
    tick = 0 if progress is not None else n
    for k in range(n):
        if k == tick:
            progress(k, n)
            tick += every
        t = float(t_arr[k])
        ref = (theta_ref(t), psi_ref(t))
        seen = sensors.encoders(x)
        if imu:
            controller.observe_imu(*sensors.imu(x, forces))
        try:
            out = update(t, seen, ref)
        except Exception as exc:  # any failure of the controller's own code
            raise ControllerError(
                f"{name}: at t = {t:.2f} s, update() raised {type(exc).__name__}: {exc}",
                "exception",
                t,
            ) from exc
        u_l, u_r = check_command(out, t, name)
        xs[k] = x
        cmds[k] = (u_l, u_r)
        us[k] = (clip_pwm(u_l), clip_pwm(u_r))
        refs[k] = ref
        if k + 1 < n:
            if imu:
                forces = plant.forces(u_l, u_r)
            x = plant.advance(x, u_l, u_r, ts)
            if not math.isfinite(sum(x)):
                raise PlantDiverged(
                    f"the simulated state became non-finite after t = {t:.2f} s (pitch reached "
                    "±90°, where the Euler-angle model is singular); add mechanical stops to the "
                    "parameter file ([stops] theta = [low, high]) or shorten --duration",
                    t,
                )
    meta = {"model": model, "ts": ts, "substeps": substeps, "params": params.name,
            "theta_ref": theta_ref.describe(), "psi_ref": psi_ref.describe(), "controller": name}
    for key in ("references", "phi_c_limit"):
        if own and getattr(controller, key, None) is not None:
            meta[key] = getattr(controller, key)
    signals = controller.end_log() if begin_log is not None else {}
    return Trajectory(t=t_arr, x=xs, u=us, ref=refs, u_cmd=cmds, meta=meta, signals=signals)
