"""What a controller reads each loop period: the encoders (optionally with Gaussian noise) and,
for a MathScript node, the IMU (rate gyros with Appendix A's σ_gyro, accelerometers reading the
specific force at the head). One model for ``simulate`` and the grader, seeded once per flight."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wblab.imu import body_rates, specific_force
from wblab.params import Params
from wblab.plant import Plant


@dataclass(frozen=True)
class SensorSpec:
    """Encoder noise σ (angles in rad, rates in rad/s) and whether the IMU is read."""

    sigma_angle: float = 0.0
    sigma_rate: float = 0.0
    imu: bool = False


class Sensors:
    """The sensors of one flight; every random draw comes from one generator seeded here."""

    def __init__(self, spec: SensorSpec, plant: Plant, seed: int) -> None:
        self.spec, self.plant = spec, plant
        self.params: Params = plant.params
        self.rng = np.random.default_rng(seed)
        self._noisy = spec.sigma_angle > 0 or spec.sigma_rate > 0

    def encoders(self, x) -> tuple[float, ...]:
        """The state as measured (the true state when noiseless)."""
        if not self._noisy:
            return tuple(x)
        s = self.spec
        e = self.rng.standard_normal(6)
        return tuple(x[i] + (s.sigma_angle if i < 3 else s.sigma_rate) * e[i] for i in range(6))

    def imu(self, x, forces: tuple[float, float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """(gyro, accel) at state x while the motor forces ``forces`` act (the held command)."""
        qdd = self.plant.derivative(x, *forces)[3:]
        gyro = body_rates(x)
        sg = self.params.sigma_gyro
        if sg:
            gyro = tuple(g + sg * v for g, v in zip(gyro, self.rng.standard_normal(3)))
        return tuple(gyro), specific_force(self.params, x, qdd)
