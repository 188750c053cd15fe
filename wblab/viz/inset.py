"""The PWM/F/τ inset under a run's whirlybird (animations, their stills and the player window):
the motors' commands against their limits and the force and torque they make, with a cursor
at the frame's time.
"""

from __future__ import annotations

import numpy as np

from wblab.params import PWM_MAX, Params
from wblab.trajectory import Trajectory


class ForceInset:
    """Two time panels under the whirlybird of an animation: the PWM commands u_l, u_r with the
    motors' [0, 100] limits (Appendix B), and the force F and torque τ they make (guide eqs.
    3.5–3.6 read backwards: F = k_m(u_l + u_r), τ = d·k_m(u_l − u_r)), each over the whole run
    with a cursor and a read-out of the values at the frame's time.

    The traces never change, so :meth:`freeze` draws the panels once into a picture; a frame then
    only moves the cursors and rewrites the read-outs (ticks and labels are most of a panel's
    drawing time, and would otherwise triple a frame's).
    """

    def __init__(self, fig, traj: Trajectory, params: Params, bottom: float = 0.07) -> None:
        from matplotlib.lines import Line2D

        t, u = traj.t, traj.u
        F = params.km * (u[:, 0] + u[:, 1])
        tau = params.d * params.km * (u[:, 0] - u[:, 1])
        self.fig = fig
        self.pwm = fig.add_axes((0.08, bottom, 0.37, 0.19))
        self.force = fig.add_axes((0.56, bottom, 0.33, 0.19))
        ax = self.pwm
        for lim in (0.0, PWM_MAX):
            ax.axhline(lim, color="0.4", ls=":", lw=1.0)
        ax.plot(t, u[:, 0], "-", color="tab:red", lw=2.2, alpha=0.8, label="u_l")
        ax.plot(t, u[:, 1], "--", color="tab:green", lw=1.3, label="u_r")
        ax.set_ylim(-0.08 * PWM_MAX, 1.08 * PWM_MAX)
        ax.set_ylabel(f"PWM [0, {PWM_MAX:g}]", fontsize=9)
        # above the panel, right of the read-out: inside, the cursor would cut through it
        ax.legend(fontsize=9, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2,
                  borderaxespad=0.1, frameon=False, handlelength=1.6)
        ax = self.force
        ax.plot(t, F, "-", color="tab:blue", lw=1.6, label="F (N)")
        ax.set_ylabel("F (N)", fontsize=9, color="tab:blue")
        self.torque = ax.twinx()
        self.torque.plot(t, tau, "-", color="tab:purple", lw=1.3, label="τ (N·m)")
        self.torque.set_ylabel("τ (N·m)", fontsize=9, color="tab:purple")
        self._pad(ax, F)
        self._pad(self.torque, tau)
        for ax in (self.pwm, self.force, self.torque):
            ax.tick_params(labelsize=9)
            ax.set_xlim(t[0], t[-1])
        for ax in (self.pwm, self.force):
            ax.set_xlabel("t (s)", fontsize=9)
            ax.grid(True, alpha=0.3)
        # Cursors and read-outs belong to the figure, not the panels, so they still draw when
        # the panels are frozen into a picture.
        self.cursors, self.readouts = [], []
        for ax in (self.pwm, self.force):
            box = ax.get_position()
            line = Line2D([box.x0, box.x0], [box.y0, box.y1], transform=fig.transFigure,
                          color="k", lw=1.2, zorder=3)
            fig.add_artist(line)
            self.cursors.append(line)
            self.readouts.append(fig.text(box.x0, box.y1 + 0.008, "", fontsize=9,
                                          family="monospace", va="bottom"))
        self._u, self._F, self._tau, self._t = u, F, tau, t
        self.update(float(t[0]))

    @staticmethod
    def _pad(ax, y: np.ndarray) -> None:
        lo, hi = float(np.min(y)), float(np.max(y))
        pad = max(0.1 * (hi - lo), 0.05 * max(abs(lo), abs(hi)), 1e-3)
        ax.set_ylim(lo - pad, hi + pad)

    @property
    def panels(self) -> tuple:
        """The three axes (PWM, force, torque's twin) that :meth:`freeze` turns into a picture."""
        return self.pwm, self.force, self.torque

    def cursor_time(self, i: int = 0) -> float:
        """The time (s) cursor ``i`` marks, read back through its panel's axes."""
        ax = (self.pwm, self.force)[i]
        x_fig = self.cursors[i].get_xdata()[0]
        x_px = self.fig.transFigure.transform((x_fig, 0.0))
        return float(ax.transData.inverted().transform(x_px)[0])

    def freeze(self) -> None:
        """Draw the panels once, alone, and show that picture in their place from now on."""
        import math

        from matplotlib.transforms import Bbox

        fig = self.fig
        others = [a for a in fig.get_children()[1:] if a not in self.panels]
        shown = [a for a in others if a.get_visible()]
        for a in shown:
            a.set_visible(False)
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        box = Bbox.union([ax.get_tightbbox(renderer) for ax in self.panels])
        w, h = fig.canvas.get_width_height()
        x0, y0 = max(0, math.floor(box.x0)), max(0, math.floor(box.y0))
        x1, y1 = min(w, math.ceil(box.x1)), min(h, math.ceil(box.y1))
        picture = np.asarray(fig.canvas.buffer_rgba())[h - y1:h - y0, x0:x1].copy()
        for a in shown:
            a.set_visible(True)
        for ax in self.panels:
            ax.set_visible(False)
        fig.figimage(picture, xo=x0, yo=y0, origin="upper", zorder=0)

    def update(self, t: float) -> list:
        """Move both cursors to ``t`` (s) and show the values there; returns what changed."""
        t0, t1 = float(self._t[0]), float(self._t[-1])
        frac = 0.0 if t1 <= t0 else min(max((t - t0) / (t1 - t0), 0.0), 1.0)
        for ax, c in zip((self.pwm, self.force), self.cursors):
            box = ax.get_position()
            x = box.x0 + frac * box.width
            c.set_xdata([x, x])
        k = min(int(np.searchsorted(self._t, t - 1e-9)), len(self._t) - 1)
        self.readouts[0].set_text(f"u_l {self._u[k, 0]:5.1f}  u_r {self._u[k, 1]:5.1f}")
        self.readouts[1].set_text(f"F {self._F[k]:5.2f} N   τ {self._tau[k]:+.3f} N·m")
        return self.cursors + self.readouts
