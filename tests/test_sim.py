"""The closed loop itself: zero-order hold, clipping records, and how a controller's failures surface."""

import math

import numpy as np
import pytest

from wblab.params import Params
from wblab.plant import Plant
from wblab.sim import ControllerError, PlantDiverged, simulate

P = Params()


class Const:
    def __init__(self, u):
        self.u = u

    def update(self, t, state, ref):
        return self.u


def test_commands_are_held_over_each_period_and_clipping_is_recorded():
    traj = simulate(Const((120.0, -5.0)), P, duration=0.5)
    assert traj.clipped_fraction() == 1.0
    assert traj.clipped_amount() == pytest.approx(25.0)
    assert np.all(traj.u == [100.0, 0.0]) and np.all(traj.u_cmd == [120.0, -5.0])
    # The same flight by hand: the plant stepped once per period with the clipped command.
    plant, x = Plant(P), (0.0,) * 6
    for _ in range(50):
        x = plant.advance(x, 100.0, 0.0, 0.01)
    np.testing.assert_allclose(traj.x[-1], x, rtol=0, atol=0)


def test_samples_are_at_the_loop_times():
    traj = simulate(Const((P.pwm_e(), P.pwm_e())), P, duration=1.0, ts=0.02)
    np.testing.assert_allclose(traj.t, np.arange(51) * 0.02)
    assert traj.ts == pytest.approx(0.02)


@pytest.mark.parametrize("out, kind", [((float("inf"), 1.0), "bad_output"), (("a", "b"), "bad_output"),
                                       (None, "bad_output")])
def test_bad_returns_are_controller_errors(out, kind):
    with pytest.raises(ControllerError) as e:
        simulate(Const(out), P, duration=0.1)
    assert e.value.kind == kind and e.value.t == 0.0


def test_a_raising_controller_names_the_time():
    class Late:
        def update(self, t, state, ref):
            if t > 0.05:
                raise RuntimeError("late")
            return 50.0, 50.0

    with pytest.raises(ControllerError, match="at t = 0.06 s, update\\(\\) raised RuntimeError: late") as e:
        simulate(Late(), P, duration=0.2)
    assert e.value.kind == "exception"


def test_a_diverging_state_stops_with_a_clear_message():
    class Spin:  # full thrust on one side only, pitched far over: the Euler angles blow up
        def update(self, t, state, ref):
            return 100.0, 0.0

    with pytest.raises(PlantDiverged, match="non-finite") as e:
        simulate(Spin(), P, duration=20.0, x0=(0.0, math.radians(80), 0.0, 0.0, 0.0, 0.0))
    assert 0 < e.value.t < 20
