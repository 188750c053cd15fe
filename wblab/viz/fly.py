"""Lab 2 item 5 made live: sliders for total force F and torque τ fly the full plant in real time.

:class:`LiveFlight` is the physics (no drawing, tested headless); :func:`fly` puts it behind two
sliders and a reset button and redraws the 3D scene from a matplotlib timer.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

from wblab.dynamics import State
from wblab.mixing import pwm_from_force_torque
from wblab.params import Params
from wblab.plant import Plant, clip_pwm

# The Euler-angle model is singular at θ = ±90° (guide §3), and a slider held at full force would
# reach it in a second or two; fly keeps the pitch short of it unless a parameter file sets stops.
PITCH_LIMIT = math.radians(80.0)
# After a stall of the window (dragging it, a slow redraw) the physics does not try to catch up
# more than this much simulated time in one tick.
MAX_CATCH_UP = 0.25
# The τ slider spans ±5 PWM of difference between the motors (±0.049 N·m with Appendix A), not
# the ±1 N·m the motors could give: roll is a double integrator on 1/J_x ≈ 213 (N·m·s²)⁻¹, so a
# full-range slider would spin the head round at the first touch.
TAU_SLIDER_PWM = 5.0
NO_WINDOW = ("flying needs a window; without one, simulate a run and animate it: wblab simulate "
             "--out run.csv, then wblab animate --trajectory run.csv --out run.gif")


def flight_stops(p: Params) -> Params:
    """``p`` with pitch stops when it has none: up to 80°, and down to where the head would touch
    the ground, asin(h/ℓ1), when the pivot height h is less than ℓ1 (Appendix A: ≈ −49.9°)."""
    if p.stop_theta is not None:
        return p
    low = math.asin(p.h / p.l1) if p.h < p.l1 else PITCH_LIMIT
    return replace(p, stop_theta=(-min(low, PITCH_LIMIT), PITCH_LIMIT))


class LiveFlight:
    """The whirlybird under constant (F, τ), stepped at the loop period ``ts`` in real time.

    F and τ are mixed to PWM by the guide's eqs. 3.5–3.6 (``wblab.mixing``) and the plant clips the
    PWM to [0, 100] as the motor driver does, so what a slider asks for and what the motors give
    may differ; :attr:`pwm` reports both. It starts level at rest with F = F_e, τ = 0.
    """

    def __init__(self, params: Params, ts: float = 0.01, model: str = "full") -> None:
        self.params = flight_stops(params)
        self.plant = Plant(self.params, model=model)
        self.ts = ts
        self.reset()

    def reset(self) -> None:
        """Back to level at rest, at t = 0, with F = F_e and τ = 0 (guide Lab 2 item 5)."""
        self.x: State = (0.0,) * 6  # type: ignore[assignment]
        self.t = 0.0
        self._lag = 0.0
        self.set_inputs(self.params.F_e(), 0.0)

    def set_inputs(self, F: float, tau: float) -> None:
        """Hold total force F (N) and torque τ (N·m) from now on."""
        self.F, self.tau = float(F), float(tau)
        self._u = pwm_from_force_torque(self.params, self.F, self.tau)

    @property
    def pwm(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """((u_l, u_r) asked for, (u_l, u_r) applied after clipping to [0, 100])."""
        return self._u, (clip_pwm(self._u[0]), clip_pwm(self._u[1]))

    def advance(self, dt: float) -> State:
        """Move on by ``dt`` seconds of wall-clock time in whole loop periods; the remainder is
        carried to the next call, so the simulated time tracks the real one, and at most
        ``MAX_CATCH_UP`` is made up after a stall."""
        self._lag = min(self._lag + max(dt, 0.0), MAX_CATCH_UP)
        steps = int(self._lag / self.ts + 1e-9)
        self._lag -= steps * self.ts
        return self.run_for(steps * self.ts)

    def run_for(self, duration: float) -> State:
        """Simulate ``duration`` seconds (rounded to whole loop periods) under the held F and τ."""
        steps = int(round(duration / self.ts))
        for _ in range(steps):
            self.x = self.plant.advance(self.x, *self._u, self.ts)
        self.t += steps * self.ts
        if not all(math.isfinite(v) for v in self.x):
            self.reset()  # cannot happen with the pitch stops; never show a broken pose
        return self.x


def fly(params: Params, model: str = "full", fps: float = 30.0) -> None:
    """Open the live window: F and τ sliders, reset, the 3D whirlybird (guide Lab 2 item 5)."""
    import matplotlib.pyplot as plt

    from wblab.viz.scene import WhirlybirdScene, window_figure

    flight = LiveFlight(params, model=model)  # a bad model is an error before a window opens
    fig = window_figure(instead=NO_WINDOW)
    scene = WhirlybirdScene(params, fig, rect=(0.0, 0.16, 1.0, 0.78))
    widgets = flight_controls(scene, flight, fps)  # noqa: F841  (kept alive while shown)
    plt.show()


def flight_controls(scene, flight: LiveFlight, fps: float = 30.0) -> dict:
    """The F and τ sliders, a reset button and the timer (started here) that steps ``flight``
    and redraws ``scene``. Returns them by name, with ``tick`` (the timer's callback) and
    ``on_reset`` (the button's)."""
    from matplotlib.widgets import Button, Slider

    p, fig = flight.params, scene.fig
    tau_max = p.d * p.km * TAU_SLIDER_PWM
    F = Slider(fig.add_axes((0.2, 0.09, 0.5, 0.03)), "F (N)", 0.0, p.F_max_total,
               valinit=flight.F, valfmt="%.3f")
    tau = Slider(fig.add_axes((0.2, 0.04, 0.5, 0.03)), "τ (N·m)", -tau_max, tau_max,
                 valinit=0.0, valfmt="%+.4f")
    reset = Button(fig.add_axes((0.84, 0.04, 0.12, 0.08)), "reset")
    readout = fig.text(0.02, 0.86, "", family="monospace", fontsize=9, va="top")
    timer = fig.canvas.new_timer(interval=max(1, round(1000.0 / fps)))
    clock = [time.perf_counter()]

    def inputs(_=None) -> None:
        flight.set_inputs(F.val, tau.val)

    def on_reset(_=None) -> None:
        F.reset()
        tau.reset()
        flight.reset()

    def tick() -> None:
        now = time.perf_counter()
        x = flight.advance(now - clock[0])
        clock[0] = now
        scene.update(x[0], x[1], x[2], t=flight.t)
        (ul, ur), (al, ar) = flight.pwm
        clipped = "  (clipped)" if (ul, ur) != (al, ar) else ""
        readout.set_text(f"F_e = {p.F_e():.3f} N\nPWM  left {al:5.1f}  right {ar:5.1f}{clipped}")
        fig.canvas.draw_idle()

    F.on_changed(inputs)
    tau.on_changed(inputs)
    reset.on_clicked(on_reset)
    timer.add_callback(tick)
    tick()
    timer.start()
    return {"F": F, "tau": tau, "reset": reset, "timer": timer, "tick": tick, "on_reset": on_reset}
