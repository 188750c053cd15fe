"""Animations and pose pictures at 800×600 with readable text, and the PWM/F/τ inset."""

import numpy as np
import pytest
from cli_helpers import assert_one_line_error, run
from PIL import Image

from wblab.params import Params
from wblab.trajectory import Trajectory
from wblab.viz.animate import animate_trajectory, movie_scene, render_pose

P = Params()


def _run(duration=1.0, ts=0.01):
    t = np.arange(int(round(duration / ts)) + 1) * ts
    x = np.zeros((len(t), 6))
    x[:, 0] = 0.4 * np.sin(2 * t)
    x[:, 2] = 1.2 * t
    u = np.column_stack([50 + 40 * np.sin(3 * t), 50 - 40 * np.sin(3 * t)])
    u[:10, 0] = 100.0  # a stretch at the limit
    return Trajectory(t=t, x=x, u=u, ref=np.zeros((len(t), 2)))


def _texts(fig):
    out = list(fig.texts)
    for ax in fig.axes:
        out += [ax.title, ax._left_title, ax.xaxis.label, ax.yaxis.label, *ax.texts]
        out += ax.get_xticklabels() + ax.get_yticklabels()
        if ax.get_legend() is not None:
            out += ax.get_legend().get_texts()
    return [t for t in out if t.get_text().strip()]


@pytest.mark.parametrize("inset", [True, False])
def test_movie_frame_is_800_by_600_with_text_of_9_pt_or_more(inset):
    scene, panel = movie_scene(_run(), P, inset)
    fig = scene.fig
    scene.update(0.1, 0.0, 0.2, t=0.5, ref=(0.0, 0.3))
    fig.canvas.draw()
    assert fig.canvas.get_width_height() == (800, 600)
    texts = _texts(fig)
    assert texts and min(t.get_fontsize() for t in texts) >= 9
    assert (panel is not None) == inset
    assert len(fig.axes) == (4 if inset else 1)  # 3D scene; PWM, F and its τ twin
    if inset:  # frozen into one picture of the panels, drawn in their place
        assert len(fig.images) == 1 and not any(ax.get_visible() for ax in panel.panels)


def test_inset_plots_pwm_with_limits_and_force_torque_from_the_run():
    traj = _run()
    scene, panel = movie_scene(traj, P, True)
    lines = {ln.get_label(): ln for ln in panel.pwm.get_lines()}
    np.testing.assert_array_equal(lines["u_l"].get_ydata(), traj.u[:, 0])
    np.testing.assert_array_equal(lines["u_r"].get_ydata(), traj.u[:, 1])
    assert lines["u_l"].get_linestyle() != lines["u_r"].get_linestyle()
    limits = sorted(ln.get_ydata()[0] for ln in panel.pwm.get_lines() if ln.get_linestyle() == ":")
    assert limits == [0.0, 100.0]
    assert "[0, 100]" in panel.pwm.get_ylabel()
    lo, hi = panel.pwm.get_ylim()
    assert lo < 0 and hi > 100  # both limits inside the panel
    (F,) = [ln for ln in panel.force.get_lines() if ln.get_label() == "F (N)"]
    (tau,) = [ln for ln in panel.torque.get_lines() if ln.get_label() == "τ (N·m)"]
    # F = f_l + f_r and τ = d(f_l − f_r) with f = k_m u (SPEC's conventions)
    np.testing.assert_allclose(F.get_ydata(), P.km * traj.u.sum(axis=1))
    np.testing.assert_allclose(tau.get_ydata(), P.d * P.km * (traj.u[:, 0] - traj.u[:, 1]))


def test_cursor_and_readout_follow_the_frame_time():
    traj = _run()
    scene, panel = movie_scene(traj, P, True)
    panel.update(0.37)
    assert [panel.cursor_time(i) for i in (0, 1)] == pytest.approx([0.37, 0.37])
    k = 37
    assert f"{traj.u[k, 0]:5.1f}" in panel.readouts[0].get_text()
    assert f"{P.km * traj.u[k].sum():5.2f}" in panel.readouts[1].get_text()


def test_gif_frames_show_the_cursor_moving(tmp_path):
    out = tmp_path / "run.gif"
    assert animate_trajectory(_run(), out, P, fps=10) == 11
    with Image.open(out) as im:
        assert im.size == (800, 600)
        im.seek(2)
        a = np.asarray(im.convert("L"), dtype=float)
        im.seek(8)
        b = np.asarray(im.convert("L"), dtype=float)
    bottom = slice(int(0.74 * 600), 600)  # the inset's strip
    assert np.abs(a[bottom] - b[bottom]).mean() > 0.05


def test_pose_png_is_800_by_600(tmp_path):
    out = tmp_path / "pose.png"
    render_pose(out, P, 0.3, 0.1, 0.5)
    with Image.open(out) as im:
        assert im.size == (800, 600)


def test_cli_inset_flags(tmp_path):
    csv = tmp_path / "run.csv"
    _run(0.5).write_csv(csv)
    for flag, axes in (("--inset", True), ("--no-inset", False)):
        gif = tmp_path / f"{flag}.gif"
        r = run("animate", "-t", csv, "-o", gif, "--fps", "10", flag)
        assert r.exit_code == 0, r.stderr
        with Image.open(gif) as im:
            pixels = np.asarray(im.convert("L"), dtype=float)
        # the inset's axes draw dark frame lines in the bottom strip; without it that strip is
        # only the base of the drawing or background
        strip = pixels[int(0.9 * 600):, :]
        assert (np.mean(strip < 80) > 0.005) == axes, flag
    assert_one_line_error(run("animate", "--phi", "10", "--inset", "-o", tmp_path / "p.png"),
                          "--inset", "--trajectory")
    helptext = " ".join(run("animate", "--help").stdout.split())
    assert "--inset" in helptext and "--no-inset" in helptext


def test_simulate_animate_takes_the_inset_flag(tmp_path):
    gif = tmp_path / "sim.gif"
    r = run("simulate", "--duration", "0.3", "--animate", gif, "--no-inset")
    assert r.exit_code == 0, r.stderr
    with Image.open(gif) as im:
        assert im.size == (800, 600) and im.n_frames == 7  # 0.3 s at 20 fps, both ends


def test_at_writes_one_frame_with_the_inset(tmp_path):
    csv, png = tmp_path / "run.csv", tmp_path / "frame.png"
    _run(1.0).write_csv(csv)
    r = run("animate", "-t", csv, "--at", "0.434", "-o", png)
    assert r.exit_code == 0, r.stderr
    assert "t = 0.43 s" in r.stdout  # the nearest recorded sample
    with Image.open(png) as im:
        assert im.size == (800, 600)
        still = np.asarray(im.convert("L"), dtype=float)
    r = run("animate", "-t", csv, "--at", "0.434", "-o", tmp_path / "bare.png", "--no-inset")
    with Image.open(tmp_path / "bare.png") as im:
        bare = np.asarray(im.convert("L"), dtype=float)
    bottom = slice(int(0.8 * 600), 600)
    assert np.abs(still[bottom] - bare[bottom]).mean() > 1.0  # the inset is what differs


@pytest.mark.parametrize("args, needle", [
    (["--at", "5"], "--at: expected a time in [0, 1]"),
    (["--at", "0.5", "--out", "{tmp}/x.gif"], "--at writes one frame"),
    (["--phi", "3", "--at", "0.5"], "--at: writes one frame"),
])
def test_at_bad_input_is_one_line(tmp_path, args, needle):
    csv = tmp_path / "run.csv"
    _run(1.0).write_csv(csv)
    args = [a.format(tmp=tmp_path) for a in args]
    if "--phi" not in args:
        args = ["-t", str(csv)] + args
    if "--out" not in args:
        args += ["--out", str(tmp_path / "x.png")]
    assert_one_line_error(run("animate", *args), needle)


def test_the_window_players_inset_follows_the_frames():
    from wblab.viz.animate import ForceInset, trajectory_player
    from wblab.viz.scene import WhirlybirdScene, file_figure

    traj = _run(1.0)
    fig = file_figure((8, 8), 60)
    scene = WhirlybirdScene(P, fig, rect=(0.0, 0.38, 1.0, 0.6))
    panel = ForceInset(fig, traj, P, bottom=0.13)
    w = trajectory_player(scene, traj, fps=20, panel=panel)
    for _ in range(4):
        w["tick"]()
    assert panel.cursor_time(1) == pytest.approx(0.2)  # frame 4 at 20 fps
    assert all(ax.get_visible() for ax in panel.panels)  # live panels in a window, not frozen
