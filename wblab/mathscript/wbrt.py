"""The WBRT loop emulated (guide Appendix B.4): a MathScript controller driven the way the
hardware drives the node — inputs filled from the plant each loop period (states, IMU, set points
in degrees, ``dt`` and ``ElapsedTime`` in milliseconds, Gain1…Gain9), ``Variable1``…``Variable4``
carried from one call to the next, and ``CommandL``/``CommandR`` applied as PWM."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Sequence

from wblab.errors import WblabError
from wblab.mathscript import interface

GAIN_NAMES = tuple(n for n in interface.INPUT_NAMES if n.startswith("Gain"))
OUTPUTS = ("CommandL", "CommandR", *interface.STATE_NAMES)


def node_inputs(t: float, state: Sequence[float], ref: Sequence[float], gyro: Sequence[float],
                accel: Sequence[float], ts: float, setpoints: str = "degrees") -> dict[str, float]:
    """The node's inputs at one loop period (SPEC.md, "A MathScript controller")."""
    conv = math.degrees if setpoints == "degrees" else float
    return {
        "Roll": state[0], "Pitch": state[1], "Yaw": state[2],
        "RollRate": state[3], "PitchRate": state[4], "YawRate": state[5],
        "GyroX": gyro[0], "GyroY": gyro[1], "GyroZ": gyro[2],
        "AccelX": accel[0], "AccelY": accel[1], "AccelZ": accel[2],
        "RollSetpoint": 0.0, "PitchSetpoint": conv(ref[0]), "YawSetpoint": conv(ref[1]),
        "TrajectoryData": 0.0, "dt": ts * 1000.0, "ElapsedTime": t * 1000.0,
    }


class MathScriptController:
    """A ``.m`` file under SPEC.md's controller contract, plus the IMU the node also reads.

    ``sim.simulate`` sees ``needs_imu`` and calls :meth:`observe_imu` before each ``update``.
    """

    needs_imu = True

    def __init__(self, text: str, ts: float, gains: Sequence[float] = (), *, filename: str = "<mathscript>",
                 setpoints: str = "degrees") -> None:
        from wblab.mathscript import compile_mathscript

        self.program = compile_mathscript(text, filename)
        self.fast = self.program.make_fast(interface.INPUT_NAMES, OUTPUTS)
        vals = [float(g) for g in gains][: len(GAIN_NAMES)]
        self.gains = dict(zip(GAIN_NAMES, vals + [0.0] * (len(GAIN_NAMES) - len(vals))))
        self.variables = {n: 0.0 for n in interface.STATE_NAMES}
        self.ts, self.setpoints = ts, setpoints
        self._imu = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))

    def observe_imu(self, gyro, accel) -> None:
        self._imu = (tuple(gyro), tuple(accel))

    def update(self, t: float, state, ref) -> tuple[float, float]:
        inputs = node_inputs(t, state, ref, *self._imu, self.ts, self.setpoints)
        inputs.update(self.gains)
        inputs.update(self.variables)
        out = self.fast(*(inputs[n] for n in interface.INPUT_NAMES))
        for name, v in zip(interface.STATE_NAMES, out[2:]):
            self.variables[name] = v
        return out[0], out[1]


def load_mathscript_controller(path: Path, ts: float, gains: Sequence[float] = (),
                               setpoints: str = "degrees") -> MathScriptController:
    """Read and compile a ``.m`` controller; file problems and MathScript errors are one line."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise WblabError(f"{path}: cannot read the MathScript controller ({exc})") from None
    return MathScriptController(text, ts, gains, filename=str(path), setpoints=setpoints)
