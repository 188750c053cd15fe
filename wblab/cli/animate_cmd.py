"""``wblab animate`` (Lab 1: draw the whirlybird at a pose, or play a run) and ``wblab fly``
(Lab 2 item 5: fly the plant live with F and τ sliders)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from wblab.cli.common import friendly
from wblab.cli.params_cmd import PARAMS_HELP

_ANIMATE_HELP = (
    "Draw the 3D whirlybird (guide Lab 1): one pose from --phi/--theta/--psi (degrees), or a run "
    "written by `wblab simulate --out` (--trajectory). With --out the picture (.png, .svg, .pdf) "
    "or animation (.gif, .mp4; .mp4 needs ffmpeg) goes to a file; without it a window opens, with "
    "sliders for a pose or play/pause for a run. Pictures and animations are 800×600; a run "
    "has, by default, an inset under the whirlybird with the PWM u_l, u_r against their "
    "[0, 100] limits and the force F and torque τ over the run, a cursor at the frame's time "
    "(--no-inset leaves only the whirlybird); --at T writes the frame at time T as a picture. "
    "Frame: i along the rod to the head, j right, "
    "k down; R = Rz(ψ)Ry(θ)Rx(φ). The left rotor is red, the right one green.\n\n"
    "Examples: wblab animate --phi 20 --theta 10 --psi 30 --out pose.png;  "
    "wblab animate --trajectory run.csv --out run.gif --speed 2"
)
_FLY_HELP = (
    "Fly the whirlybird live (guide Lab 2 item 5): sliders for total force F and torque τ, "
    "mixed to PWM by eqs. 3.5–3.6 and clipped to [0, 100], drive the full plant in real time. "
    "Starts level at F = F_e (≈ 5.22 N with Appendix A; the guide's 1.73 N is a typo). The τ "
    "slider spans ±5 PWM of motor difference (≈ ±0.049 N·m): roll is a double integrator, so "
    "small torques already roll fast. Without "
    "\\[stops] in the parameter file, pitch is stopped at +80° and where the head meets the ground."
)


def register(app: typer.Typer) -> None:
    app.command("animate", help=_ANIMATE_HELP,
                short_help="Lab 1: draw the 3D whirlybird in a pose, or animate a run (PNG/GIF/MP4).")(animate)
    app.command("fly", help=_FLY_HELP,
                short_help="Lab 2: fly it live with F and τ sliders in a window.")(fly)


@friendly
def animate(
    phi: Optional[float] = typer.Option(None, "--phi", help="Roll φ (degrees) of the pose."),
    theta: Optional[float] = typer.Option(None, "--theta", help="Pitch θ (degrees) of the pose."),
    psi: Optional[float] = typer.Option(None, "--psi", help="Yaw ψ (degrees) of the pose."),
    trajectory: Optional[Path] = typer.Option(
        None, "--trajectory", "-t", help="A run's CSV from `wblab simulate --out` to play."),
    out: Optional[Path] = typer.Option(
        None, "--out", "-o", help="Write a file: .png/.svg/.pdf for a pose, .gif/.mp4 for a run."),
    fps: float = typer.Option(20.0, "--fps", help="Frames per second of a run, in (0, 100]."),
    speed: float = typer.Option(1.0, "--speed", help="Speed-up factor (2 = twice as fast)."),
    params_file: Optional[Path] = typer.Option(None, "--params", help=PARAMS_HELP),
    interactive: bool = typer.Option(
        False, "--interactive", "-i", help="Fly it live with F and τ sliders (= `wblab fly`)."),
    at: Optional[float] = typer.Option(
        None, "--at",
        help="With --trajectory and a picture --out (.png, .svg, .pdf): write only the frame at "
             "this time (s), with the inset, instead of an animation."),
    inset: Optional[bool] = typer.Option(
        None, "--inset/--no-inset",
        help="A run's animation, frame (--at) or window: the PWM (u_l, u_r, limits [0, 100]) "
             "and F, τ over time with a "
             "moving cursor, under the whirlybird (default: on)."),
    kinematics: Optional[Path] = typer.Option(
        None, "--kinematics",
        help="Your own kinematics.py (Lab 1): its key_points(phi, theta, psi, params), run in the "
             "grader's sandbox, drawn in magenta over the drawing at every frame, and the largest "
             "distance from the reference's printed. Needs --out."),
) -> None:
    from wblab.errors import WblabError
    from wblab.params import load_params
    from wblab.viz.animate import check_rate

    check_rate(fps, speed)
    angles = {"--phi": phi, "--theta": theta, "--psi": psi}
    for flag, v in angles.items():
        if v is not None and not math.isfinite(v):
            raise WblabError(f"{flag}: expected a finite angle in degrees, got {v:g}")
    posed = [flag for flag, v in angles.items() if v is not None]
    if interactive and (trajectory or out or posed):
        raise WblabError("--interactive flies the whirlybird live in a window; it takes no "
                         "--trajectory, --out or pose angles")
    if trajectory and posed:
        raise WblabError(f"{posed[0]}: a pose cannot be combined with --trajectory (the run sets "
                         "the angles)")
    if inset is not None and not trajectory:
        flag = "--inset" if inset else "--no-inset"
        raise WblabError(f"{flag}: the inset plots a run's PWM, F and τ over time; give "
                         "--trajectory (a pose has no run)")
    if at is not None and not (trajectory and out is not None):
        raise WblabError("--at: writes one frame of a run as a picture; give --trajectory and "
                         "--out FILE.png")
    if kinematics is not None and out is None:
        raise WblabError("--kinematics draws your key points into a file: give --out (a .png for "
                         "a pose, a .gif or .mp4 for a run)")
    p = load_params(params_file)
    if interactive:
        from wblab.viz.fly import fly as fly_window

        fly_window(p)
        return
    if trajectory:
        if at is not None:
            if kinematics is not None:
                raise WblabError("--at: one frame draws no key points; drop --kinematics")
            from wblab.trajectory import read_csv
            from wblab.viz.animate import render_frame

            shown = render_frame(read_csv(trajectory), out, p, at, inset is not False)
            typer.echo(f"wrote frame: {out} (t = {shown:.2f} s)")
            return
        _run(p, trajectory, out, fps, speed, kinematics, inset is not False)
        return
    rad = [math.radians(v or 0.0) for v in (phi, theta, psi)]
    if out is None:
        from wblab.viz.animate import show_pose

        show_pose(p, *rad)
        return
    from wblab.viz.animate import render_pose

    yours = _your_key_points(kinematics, p, [rad]) if kinematics is not None else None
    render_pose(out, p, *rad, yours=None if yours is None else yours[0])
    typer.echo(f"wrote pose: {out}")


def _your_key_points(path: Path, p, poses):
    """The student's key_points at every pose (one sandbox round trip), n×4×3, and a line on how
    far they are from the reference's."""
    import numpy as np

    from wblab.grade.models import reference as ref
    from wblab.grade.models.calls import CallFailed, StudentCodeError, open_student_file, values

    poses = np.asarray(poses, dtype=float)
    with open_student_file(path, "kinematics", ("key_points",), p, "--kinematics") as session:
        try:
            what = "the pose" if len(poses) == 1 else f"{len(poses)} poses"
            got = values(session, "key_points", poses, what).reshape(len(poses), 4, 3)
        except CallFailed as exc:
            raise StudentCodeError(f"--kinematics {path}: {exc.kind}: {exc.message}") from None
    want = np.array([np.stack(list(ref.key_points(*pose, p).values())) for pose in poses])
    d = np.linalg.norm(got - want, axis=2)
    k, j = np.unravel_index(int(np.argmax(d)), d.shape)
    typer.echo(f"your key_points ({path.name}): largest distance from the reference's "
               f"{d[k, j] * 1000:.3g} mm ({ref.KEY_POINTS[j]}"
               + (f", at φ, θ, ψ = {', '.join(f'{math.degrees(a):.1f}°' for a in poses[k])})" if len(poses) > 1 else ")"))
    return got


def _run(p, trajectory: Path, out: Optional[Path], fps: float, speed: float,
         kinematics: Optional[Path] = None, inset: bool = True) -> None:
    from wblab.trajectory import read_csv

    traj = read_csv(trajectory)
    if out is None:
        from wblab.viz.animate import play_trajectory

        play_trajectory(traj, p, fps, speed, inset)
        return
    yours = _your_key_points(kinematics, p, traj.x[:, :3]) if kinematics is not None else None
    n = write_animation(traj, out, p, fps, speed, yours, inset)
    typer.echo(f"wrote animation: {out} ({n} frames at {fps:g} fps, {speed:g}× speed)")


def write_animation(traj, out: Path, p, fps: float = 20.0, speed: float = 1.0, yours=None,
                    inset: bool = True) -> int:
    """Write ``traj`` as a GIF/MP4 with a progress bar on stderr (also used by ``simulate
    --animate``); returns the number of frames. Prints nothing on stdout (``--json`` stays JSON)."""
    from wblab.cli.common import progress_bar
    from wblab.viz.animate import animate_trajectory

    # On stderr, like any progress meter, and only on a terminal: a log or a pipe gets just the
    # one "wrote" line.
    with progress_bar("writing frames") as progress:
        n = animate_trajectory(traj, out, p, fps=fps, speed=speed, progress=progress, yours=yours,
                               inset=inset)
    return n


@friendly
def fly(
    params_file: Optional[Path] = typer.Option(None, "--params", help=PARAMS_HELP),
    model: str = typer.Option("full", "--model",
                              help="full (eq. 3.3) | simplified (Lab 2, θ̈ = 0)."),
) -> None:
    from wblab.params import load_params
    from wblab.viz.fly import fly as fly_window

    fly_window(load_params(params_file), model=model)
