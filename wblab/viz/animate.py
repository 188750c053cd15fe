"""Lab 1's animation: a pose as a picture, a trajectory as a GIF or MP4, or either in a window.

Frames are made by moving the scene's artists in place (guide §1.4, Lab 1 hint 2) and grabbing the
canvas, so a frame costs one redraw, not a new figure. A trajectory is one written by
``wblab simulate --out`` (read with ``wblab.trajectory.read_csv``) or returned by ``wblab.sim``.
"""

from __future__ import annotations

import contextlib
import math
import subprocess
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from wblab.errors import WblabError
from wblab.params import Params
from wblab.trajectory import Trajectory
from wblab.viz.inset import ForceInset
from wblab.viz.scene import WhirlybirdScene, file_figure, window_figure

Progress = Callable[[int, int], None]
MOVIE_SUFFIXES = (".gif", ".mp4")
FPS_MAX = 100.0  # the loop rate: more frames than samples would only repeat samples
# 800 × 600 pixels, at 100 dpi so a point is 1.39 px: the 9–10 pt labels are 12–14 px high, as
# readable in a browser or on a projector as the lab pages' other pictures.
MOVIE_SIZE, MOVIE_DPI = (8.0, 6.0), 100
POSE_SIZE, POSE_DPI = MOVIE_SIZE, MOVIE_DPI
# With the inset, the 3D scene keeps the top 70 % and the two time panels share the rest.
SCENE_WITH_INSET = (0.0, 0.30, 1.0, 0.70)


def check_rate(fps: float, speed: float) -> None:
    """``fps`` in (0, 100] and ``speed`` > 0, finite, or a one-line error naming the flag."""
    if not (math.isfinite(fps) and 0 < fps <= FPS_MAX):
        raise WblabError(f"--fps: expected frames per second in (0, {FPS_MAX:g}], got {fps:g}")
    if not (math.isfinite(speed) and speed > 0):
        raise WblabError(f"--speed: expected a positive speed-up factor, got {speed:g}")


def frame_indices(t: np.ndarray, fps: float = 20.0, speed: float = 1.0,
                  where: str = "trajectory") -> np.ndarray:
    """The sample shown in each frame: frames every ``speed/fps`` seconds of the run's time from
    t[0] through t[-1] (both included), each showing the nearest recorded sample, so no frame
    shows a state the run did not have. A 1 s run at 20 fps and speed 1 has 21 frames."""
    t = np.asarray(t, float)
    if len(t) < 2 or not np.all(np.diff(t) > 0):
        raise WblabError(f"{where}: the times t must increase from row to row")
    step = speed / fps
    n = int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    times = t[0] + step * np.arange(n)
    after = np.clip(np.searchsorted(t, times), 1, len(t) - 1)
    before = after - 1
    return np.where(times - t[before] <= t[after] - times, before, after)


def _frames(traj: Trajectory, fps: float, speed: float) -> np.ndarray:
    return frame_indices(traj.t, fps, speed, where=traj.meta.get("source", "trajectory"))


def _pose_at(traj: Trajectory, i: int) -> tuple[tuple[float, float, float], dict]:
    """The pose at sample ``i`` and what the frame shows beside it: the time and the references
    (none when the run's controller reads none, as ``simulate --plot`` draws none: a ghost arm
    toward a reference the open-loop autopilot ignores would look like a failure to track)."""
    from wblab.viz.plots import uses_any_reference

    phi, theta, psi = (float(v) for v in traj.x[i, :3])
    ref = (float(traj.ref[i, 0]), float(traj.ref[i, 1])) if uses_any_reference(traj) else None
    return (phi, theta, psi), {"t": float(traj.t[i]), "ref": ref}


def _show_sample(scene: WhirlybirdScene, panel: ForceInset | None, traj: Trajectory, i: int,
                 yours: np.ndarray | None = None) -> None:
    """Put sample ``i`` of ``traj`` on ``scene`` (and ``panel``'s cursors at its time): what
    every frame of a movie, a still and the window's player shows."""
    angles, extra = _pose_at(traj, i)
    scene.update(*angles, **extra, yours=yours)
    if panel is not None:
        panel.update(extra["t"])


def render_pose(path: Path | str, params: Params, phi: float, theta: float, psi: float,
                yours: np.ndarray | None = None) -> None:
    """Write one pose (rad) as a picture, format from the suffix (guide Lab 1 item 2); ``yours``
    draws a student's key points over it (:meth:`WhirlybirdScene.update`)."""
    from matplotlib.backend_bases import FigureCanvasBase

    from wblab.viz.plots import save_figure

    supported = FigureCanvasBase.get_supported_filetypes()
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in supported:
        hint = " (a pose is a picture; give --trajectory to write an animation)" \
            if f".{suffix}" in MOVIE_SUFFIXES else ""
        raise WblabError(f"--out: {path}: expected a picture ending in "
                         f"{', '.join('.' + k for k in sorted(supported))}{hint}")
    scene = WhirlybirdScene(params, file_figure(POSE_SIZE, POSE_DPI))
    scene.update(phi, theta, psi, yours=yours)
    save_figure(scene.fig, path)


def animate_trajectory(traj: Trajectory, path: Path | str, params: Params, fps: float = 20,
                       speed: float = 1.0, progress: Progress | None = None,
                       yours: np.ndarray | None = None, inset: bool = True) -> int:
    """Write ``traj`` as an animation of the whirlybird (guide Lab 1, played as in Lab 2 item 4).

    Parameters
    ----------
    traj : Trajectory
        States (φ, θ, ψ in columns 0–2 of ``traj.x``) and references (θ_ref, ψ_ref) at times t.
    path : path ending in .gif (Pillow) or .mp4 (ffmpeg)
    params : Params
        Sizes of the drawing.
    fps : frames per second of the file, in (0, 100].
    speed : speed-up factor: 2 plays the run twice as fast (half the frames).
    progress : called as ``progress(done, total)`` after each frame.
    yours : a student's key points at every sample of ``traj`` (n×4×3), drawn over the drawing.
    inset : draw :class:`ForceInset` (PWM, F and τ over time with a moving cursor) under the
        whirlybird; the frame stays 800 × 600.

    Returns
    -------
    int
        The number of frames written (see :func:`frame_indices`). A GIF viewer may show fewer if
        two consecutive frames are identical: the encoder merges them and adds their durations.
    """
    check_rate(fps, speed)
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MOVIE_SUFFIXES:
        raise WblabError(f"--out: {path}: an animation must end in .gif or .mp4 (--at T writes "
                         "the frame at time T as a picture)")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise WblabError(f"--out: {path}: cannot create its folder ({exc.strerror})") from None
    indices = _frames(traj, fps, speed)
    scene, panel = movie_scene(traj, params, inset)
    sink = _gif_frames if suffix == ".gif" else _mp4_frames
    total = len(indices)
    try:
        with sink(scene.fig, path, fps) as grab:
            for done, i in enumerate(indices, start=1):
                _show_sample(scene, panel, traj, int(i), None if yours is None else yours[int(i)])
                grab()
                if progress is not None:
                    progress(done, total)
    except (OSError, subprocess.CalledProcessError) as exc:
        raise WblabError(f"--out: {path}: cannot write the animation ({exc})") from None
    return total


def _picture_suffix(path: Path | str, flag: str = "--out") -> None:
    from matplotlib.backend_bases import FigureCanvasBase

    supported = FigureCanvasBase.get_supported_filetypes()
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in supported or f".{suffix}" in MOVIE_SUFFIXES:
        raise WblabError(f"{flag}: {path}: --at writes one frame as a picture, ending in "
                         f"{', '.join('.' + k for k in sorted(supported) if k != 'gif')} "
                         "(drop --at for an animation)")


def render_frame(traj: Trajectory, path: Path | str, params: Params, at: float,
                 inset: bool = True) -> float:
    """Write the animation's frame at time ``at`` (s; the nearest recorded sample) as a picture,
    800 × 600 with the inset as in the GIF (``animate --trajectory … --at T``): a still for a
    report or a lab page. Returns the time of the sample shown."""
    t = traj.t
    if not (math.isfinite(at) and t[0] - 1e-9 <= at <= t[-1] + 1e-9):
        raise WblabError(f"--at: expected a time in [{t[0]:g}, {t[-1]:g}] s (the run's), got {at:g}")
    _picture_suffix(path)
    i = int(np.argmin(np.abs(t - at)))
    scene, panel = movie_scene(traj, params, inset)
    _show_sample(scene, panel, traj, i)
    from wblab.viz.plots import save_figure

    save_figure(scene.fig, path)
    return float(t[i])


def movie_scene(traj: Trajectory, params: Params, inset: bool = True):
    """The 800 × 600 figure an animation's frames are grabbed from: (scene, inset or None)."""
    fig = file_figure(MOVIE_SIZE, MOVIE_DPI)
    if not inset:
        return WhirlybirdScene(params, fig), None
    scene = WhirlybirdScene(params, fig, rect=SCENE_WITH_INSET)
    panel = ForceInset(fig, traj, params)
    panel.freeze()
    return scene, panel


class GifFrames:
    """Frames of a GIF, each mapped onto the first frame's palette as it is grabbed: a quarter of
    the memory of keeping RGBA frames, no per-frame palette search, and no colour flicker."""

    def __init__(self, fps: float) -> None:
        self.fps = fps
        self.frames: list = []

    def grab(self, fig) -> None:
        """Draw ``fig`` (an Agg canvas) and keep the picture as the next frame."""
        from PIL import Image

        canvas = fig.canvas
        canvas.draw()
        rgb = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(),
                               "raw", "RGBA", 0, 1).convert("RGB")
        palette = self.frames[0] if self.frames else rgb.quantize(
            255, method=Image.Quantize.MEDIANCUT)
        self.frames.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))

    def save(self, path: Path | str) -> None:
        """Write the frames as a looping GIF at ``fps`` (a GIF's delays are whole hundredths of a
        second, so 20, 25 and 50 fps are exact and other rates are rounded)."""
        self.frames[0].save(path, save_all=True, append_images=self.frames[1:], loop=0,
                            duration=round(1000.0 / self.fps), optimize=False)


@contextlib.contextmanager
def _gif_frames(fig, path: Path, fps: float) -> Iterator[Callable[[], None]]:
    gif = GifFrames(fps)
    yield lambda: gif.grab(fig)
    gif.save(path)


@contextlib.contextmanager
def _mp4_frames(fig, path: Path, fps: float) -> Iterator[Callable[[], None]]:
    from matplotlib.animation import FFMpegWriter

    if not FFMpegWriter.isAvailable():
        raise WblabError("--out: writing .mp4 needs ffmpeg, which was not found on PATH; "
                         "install it (e.g. apt-get install ffmpeg, brew install ffmpeg) "
                         "or write a .gif instead")
    writer = FFMpegWriter(fps=fps)
    with writer.saving(fig, str(path), dpi=fig.dpi):
        yield writer.grab_frame


# --- windows -------------------------------------------------------------------------------

def pose_viewer(scene: WhirlybirdScene, phi: float = 0.0, theta: float = 0.0,
                psi: float = 0.0) -> dict:
    """Sliders for φ, θ, ψ (degrees) under the scene (guide Lab 1 item 2's slider check).
    Returns the widgets by name; keep a reference, or matplotlib forgets their callbacks."""
    from matplotlib.widgets import Slider

    fig = scene.fig
    sliders = {}
    for row, (name, label, lo, hi, v) in enumerate((
        ("phi", "roll φ (°)", -90, 90, phi), ("theta", "pitch θ (°)", -90, 90, theta),
        ("psi", "yaw ψ (°)", -180, 180, psi),
    )):
        v = math.degrees(v)
        ax = fig.add_axes((0.2, 0.12 - 0.045 * row, 0.6, 0.03))
        sliders[name] = Slider(ax, label, min(lo, v), max(hi, v), valinit=v)

    def redraw(_=None) -> None:
        scene.update(*(math.radians(sliders[k].val) for k in ("phi", "theta", "psi")))
        fig.canvas.draw_idle()

    for s in sliders.values():
        s.on_changed(redraw)
    redraw()
    return sliders


def trajectory_player(scene: WhirlybirdScene, traj: Trajectory, fps: float = 20,
                      speed: float = 1.0, panel: ForceInset | None = None) -> dict:
    """A play/pause button and a frame slider under the scene; a timer, started here, steps the
    frames of :func:`frame_indices` and loops; ``panel``'s cursors follow the frames. Returns the
    widgets, the timer and its callbacks by name."""
    from matplotlib.widgets import Button, Slider

    check_rate(fps, speed)
    fig = scene.fig
    indices = _frames(traj, fps, speed)
    slider = Slider(fig.add_axes((0.2, 0.05, 0.5, 0.03)), "frame", 0, len(indices) - 1,
                    valinit=0, valstep=1)
    button = Button(fig.add_axes((0.84, 0.04, 0.12, 0.05)), "pause")
    timer = fig.canvas.new_timer(interval=max(1, round(1000.0 / fps)))
    playing = [True]

    def show(k) -> None:
        _show_sample(scene, panel, traj, int(indices[int(k)]))
        fig.canvas.draw_idle()

    def tick() -> None:
        slider.set_val((int(slider.val) + 1) % len(indices))

    def toggle(_=None) -> None:
        playing[0] = not playing[0]
        (timer.start if playing[0] else timer.stop)()
        button.label.set_text("pause" if playing[0] else "play")
        fig.canvas.draw_idle()

    slider.on_changed(show)
    button.on_clicked(toggle)
    timer.add_callback(tick)
    show(0)
    timer.start()
    return {"slider": slider, "button": button, "timer": timer, "tick": tick, "toggle": toggle}


def show_pose(params: Params, phi: float = 0.0, theta: float = 0.0, psi: float = 0.0) -> None:
    """A window with the whirlybird at (φ, θ, ψ) rad and sliders to move it (guide Lab 1)."""
    import matplotlib.pyplot as plt

    scene = WhirlybirdScene(params, window_figure(), rect=(0.0, 0.16, 1.0, 0.78))
    widgets = pose_viewer(scene, phi, theta, psi)  # noqa: F841  (kept alive while shown)
    plt.show()


def play_trajectory(traj: Trajectory, params: Params, fps: float = 20, speed: float = 1.0,
                    inset: bool = True) -> None:
    """A window that plays ``traj`` in a loop, with play/pause and a frame slider, and the
    PWM/F/τ inset of the animations (:class:`ForceInset`, live: the window may be resized)."""
    import matplotlib.pyplot as plt

    fig = window_figure(figsize=(8.0, 8.0) if inset else (7.0, 6.5))
    scene = WhirlybirdScene(params, fig, rect=(0.0, 0.38, 1.0, 0.6) if inset else (0.0, 0.1, 1.0, 0.84))
    panel = ForceInset(fig, traj, params, bottom=0.13) if inset else None
    widgets = trajectory_player(scene, traj, fps, speed, panel)  # noqa: F841  (kept alive while shown)
    plt.show()
