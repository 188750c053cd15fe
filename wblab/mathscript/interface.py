"""The MathScript node's terminals (guide §7.2, Appendix B.4.2): the one table of their names and units.

Everything else (the compiler's default inputs, the exporter, the hardware-loop emulation) reads it here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Direction = Literal["in", "out", "inout"]


@dataclass(frozen=True)
class Terminal:
    """One of the node's scalar terminals: its name, direction, unit and meaning."""

    name: str
    direction: Direction
    unit: str
    meaning: str


def _numbered(stem: str, count: int, direction: Direction, unit: str, meaning: str) -> list[Terminal]:
    return [Terminal(f"{stem}{k}", direction, unit, meaning) for k in range(1, count + 1)]


# The guide states no units for the IMU terminals; rad/s and m/s² are what an IMU's gyro and
# accelerometer report, and wblab's controllers must not depend on them (the states are there).
TERMINALS: tuple[Terminal, ...] = (
    Terminal("Roll", "in", "rad", "roll angle φ"),
    Terminal("Pitch", "in", "rad", "pitch angle θ"),
    Terminal("Yaw", "in", "rad", "yaw angle ψ"),
    Terminal("RollRate", "in", "rad/s", "roll rate φ̇"),
    Terminal("PitchRate", "in", "rad/s", "pitch rate θ̇"),
    Terminal("YawRate", "in", "rad/s", "yaw rate ψ̇"),
    Terminal("GyroX", "in", "rad/s", "IMU gyro, body x axis"),
    Terminal("GyroY", "in", "rad/s", "IMU gyro, body y axis"),
    Terminal("GyroZ", "in", "rad/s", "IMU gyro, body z axis"),
    Terminal("AccelX", "in", "m/s²", "IMU accelerometer, body x axis"),
    Terminal("AccelY", "in", "m/s²", "IMU accelerometer, body y axis"),
    Terminal("AccelZ", "in", "m/s²", "IMU accelerometer, body z axis"),
    Terminal("RollSetpoint", "in", "deg", "commanded roll, as typed in Main.vi (radians by option)"),
    Terminal("PitchSetpoint", "in", "deg", "commanded pitch, as typed in Main.vi (radians by option)"),
    Terminal("YawSetpoint", "in", "deg", "commanded yaw, as typed in Main.vi (radians by option)"),
    Terminal("TrajectoryData", "in", "-", "meant for a trajectory read from a file; unused, always 0"),
    Terminal("dt", "in", "ms", "loop period, set by Main.vi's loop rate"),
    Terminal("ElapsedTime", "in", "ms", "time since the controller started"),
    *_numbered("Gain", 9, "in", "any", "a gain typed in Main.vi; may change while flying"),
    *_numbered("Variable", 4, "inout", "any", "state kept from one call to the next; 0 at start"),
    Terminal("CommandL", "out", "PWM", "left motor command, meant to lie in [0, 100]"),
    Terminal("CommandR", "out", "PWM", "right motor command, meant to lie in [0, 100]"),
)

BY_NAME: dict[str, Terminal] = {t.name: t for t in TERMINALS}
INPUT_NAMES: tuple[str, ...] = tuple(t.name for t in TERMINALS if t.direction != "out")
OUTPUT_NAMES: tuple[str, ...] = tuple(t.name for t in TERMINALS if t.direction != "in")
STATE_NAMES: tuple[str, ...] = tuple(t.name for t in TERMINALS if t.direction == "inout")
STATE_NAMES_TEXT = f"{STATE_NAMES[0]}..{STATE_NAMES[-1]}"
