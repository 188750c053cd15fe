"""The 3D whirlybird drawn with matplotlib: one patch artist per part, moved in place (guide §1.4).

The guide's handle-graphics idea (Lab 1 hint 2): every part that moves independently has its own
handle, created once and then only given new vertices, which is what makes animation cheap.
Geometry comes from ``wblab.viz.whirlybird``; this module only draws it.
"""

from __future__ import annotations

import os
import sys
from typing import Sequence

import numpy as np

from wblab.errors import WblabError
from wblab.params import Params
from wblab.viz.whirlybird import (
    Part,
    face_normals,
    key_points,
    ned_to_plot,
    place,
    polygons,
    view_extent,
    whirlybird_parts,
)

# Light from above, over the viewer's left shoulder (drawing frame); faces are lit on both sides,
# since a propeller disc is seen from above and below.
_LIGHT = np.array([-0.35, -0.55, 0.76]) / np.linalg.norm([-0.35, -0.55, 0.76])
_AMBIENT = 0.45
# From above and behind, a little east of south: north runs into the screen and east to the right,
# as in the guide's drawing frame, turned just enough that pitch and yaw both show.
VIEW = {"elev": 22.0, "azim": -70.0}


def file_figure(figsize: tuple[float, float] = (8.0, 6.0), dpi: float = 100):
    """A figure drawn by Agg, outside pyplot: no window, no global state, its renderer reused."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


# What to do instead when no window can open, for the commands that draw to a file.
USE_OUT = "write a file instead with --out FILE (.png for a pose, .gif or .mp4 for a run)"


def window_figure(figsize: tuple[float, float] = (7.0, 6.5), instead: str = USE_OUT):
    """A pyplot figure in an interactive window, or a one-line error ending in ``instead`` when
    there is no display or matplotlib's backend cannot open windows."""
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise WblabError(f"no display to open a window on (DISPLAY and WAYLAND_DISPLAY are "
                         f"unset); {instead}")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=figsize)
    if fig.canvas.required_interactive_framework is None:
        backend = plt.get_backend()
        plt.close(fig)
        raise WblabError(f"matplotlib's backend {backend!r} cannot open a window (set MPLBACKEND "
                         f"to an interactive one such as TkAgg or QtAgg); {instead}")
    return fig


class WhirlybirdScene:
    """The whirlybird in a 3D axes of ``fig`` (guide Lab 1), posed with :meth:`update`.

    Parameters
    ----------
    params : Params
        Sizes ℓ1, ℓ2, d, h, r come from here.
    fig : matplotlib Figure, optional
        Drawn into; by default a new :func:`file_figure`.
    rect : (left, bottom, width, height), optional
        Where the 3D axes go in the figure (room for sliders in a window).
    """

    def __init__(self, params: Params, fig=None, rect: Sequence[float] = (0.0, 0.0, 1.0, 1.0)):
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        self.params = params
        self.fig = fig if fig is not None else file_figure()
        ax = self.ax = self.fig.add_axes(rect, projection="3d")
        reach, depth = view_extent(params)
        ax.set_xlim(-reach, reach)
        ax.set_ylim(-reach, reach)
        ax.set_zlim(-depth, reach)
        ax.set_box_aspect((2 * reach, 2 * reach, depth + reach), zoom=1.4)
        ax.view_init(**VIEW)
        ax.set_axis_off()  # the base and the compass carry the frame; ticks would cost every frame
        self._parts = whirlybird_parts(params)
        self._moving: list[tuple[Part, object]] = []
        for part in self._parts:
            polys = self._polys(part, 0.0, 0.0, 0.0)
            art = Poly3DCollection(polys, facecolors=self._shade(part, polys),
                                   edgecolors=(0.0, 0.0, 0.0, 0.35), linewidths=0.4)
            ax.add_collection3d(art)
            if part.frame != "ground":
                self._moving.append((part, art))
        self._draw_compass(reach, depth)
        (self._ghost,) = ax.plot([], [], [], "--o", color="0.35", alpha=0.7, lw=1.2, ms=7,
                                 mfc="none", markevery=[1])
        # A student's own key_points (animate --kinematics): counterweight, pivot, head, rotors.
        (self._yours,) = ax.plot([], [], [], "-o", color="magenta", lw=1.6, ms=5, alpha=0.9)
        self._label = self.fig.text(0.02, 0.97, "", va="top", family="monospace", fontsize=10)
        self.update(0.0, 0.0, 0.0)

    @property
    def artists(self) -> list:
        """What :meth:`update` changes: the moving parts, the reference ghost and the label."""
        return [art for _, art in self._moving] + [self._ghost, self._yours, self._label]

    def update(self, phi: float, theta: float, psi: float, *, t: float | None = None,
               ref: tuple[float, float] | None = None, yours: np.ndarray | None = None) -> list:
        """Pose the whirlybird at (φ, θ, ψ) rad; show time ``t`` (s) and the references
        ``ref`` = (θ_ref, ψ_ref) rad as text and as a dashed ghost arm to where the head would be
        (guide Lab 1 item 2; Lab 3's reference inputs). ``yours`` is a student's key points at
        this pose (4×3, NED, in ``reference.KEY_POINTS`` order), drawn in magenta over the
        drawing. Returns the changed artists."""
        for part, art in self._moving:
            polys = self._polys(part, phi, theta, psi)
            art.set_verts(polys)
            art.set_facecolor(self._shade(part, polys))
        deg = np.degrees
        lines = [f"φ {deg(phi):7.1f}°  θ {deg(theta):7.1f}°  ψ {deg(psi):7.1f}°"]
        if t is not None:
            lines.insert(0, f"t = {t:7.2f} s")
        if ref is not None:
            head = ned_to_plot(key_points(self.params, 0.0, ref[0], ref[1])["head"])
            self._ghost.set_data_3d([0.0, head[0]], [0.0, head[1]], [0.0, head[2]])
            lines.append(f"θ_ref {deg(ref[0]):5.1f}°  ψ_ref {deg(ref[1]):5.1f}°  "
                         "(dashed)")
        self._ghost.set_visible(ref is not None)
        if yours is not None:
            head, left, right, weight = np.asarray(yours, dtype=float)
            path = ned_to_plot(np.array([weight, np.zeros(3), head, left, right]))
            self._yours.set_data_3d(path[:, 0], path[:, 1], path[:, 2])
            lines.append("your key_points: magenta")
        self._yours.set_visible(yours is not None)
        self._label.set_text("\n".join(lines))
        return self.artists

    def _polys(self, part: Part, phi: float, theta: float, psi: float) -> np.ndarray:
        return polygons(ned_to_plot(place(part, phi, theta, psi, self.params.l1)), part.faces)

    @staticmethod
    def _shade(part: Part, polys: np.ndarray) -> np.ndarray:
        light = _AMBIENT + (1.0 - _AMBIENT) * np.abs(face_normals(polys) @ _LIGHT)
        rgba = np.empty((len(polys), 4))
        rgba[:, :3] = np.asarray(part.color)[None, :] * light[:, None]
        rgba[:, 3] = part.alpha
        return rgba

    def _draw_compass(self, reach: float, depth: float) -> None:
        # North and east arrows on the ground, so a student can check the yaw direction.
        ground = ned_to_plot(np.array([[0.0, 0.0, depth], [0.75 * reach, 0.0, depth],
                                       [0.0, 0.75 * reach, depth]]))
        for tip, name in ((ground[1], "N"), (ground[2], "E")):
            self.ax.plot(*zip(ground[0], tip), color="0.5", lw=1)
            self.ax.text(*tip, name, color="0.3", fontsize=9)
