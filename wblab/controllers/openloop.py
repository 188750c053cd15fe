"""The two controllers that need no design: zero PWM, and Lab 3's open-loop autopilot."""

from __future__ import annotations

from wblab.mixing import pwm_from_force_torque
from wblab.params import Params


class ZeroController:
    """Both motors off (``--controller none``): the head falls under gravity."""

    references = ()  # reads neither θ_c nor ψ_c: a plot of its run draws no reference

    def __init__(self, params: Params, ts: float) -> None:
        self.params = params

    def update(self, t: float, state, ref) -> tuple[float, float]:
        return 0.0, 0.0


class OpenLoopController:
    """Lab 3's autopilot (assignment item 5): zero torque and the force F_e(0) that holds the
    whirlybird still at level, mixed to PWM by eqs. 3.5–3.6. Ignores the state and references."""

    references = ()  # ignores the references (Lab 3's autopilot holds F_e whatever they say)

    def __init__(self, params: Params, ts: float) -> None:
        self.params = params
        self._u = pwm_from_force_torque(params, params.F_e(0.0), 0.0)

    def update(self, t: float, state, ref) -> tuple[float, float]:
        return self._u
