"""Lab 1's pictures and animations (Agg), Lab 2's live flight, `wblab animate` and `wblab fly`."""

import math
import shutil
import subprocess

import numpy as np
import pytest
from cli_helpers import assert_one_line_error, run
from PIL import Image

from wblab.errors import WblabError
from wblab.params import Params
from wblab.trajectory import Trajectory
from wblab.viz.animate import (
    animate_trajectory,
    frame_indices,
    pose_viewer,
    render_pose,
    trajectory_player,
)
from wblab.viz.fly import LiveFlight, flight_controls, flight_stops
from wblab.viz.scene import WhirlybirdScene, file_figure

P = Params()
DEG = math.pi / 180


def _trajectory(duration=1.0, ts=0.01):
    t = np.arange(int(round(duration / ts)) + 1) * ts
    x = np.zeros((len(t), 6))
    x[:, 0] = 0.4 * np.sin(2 * t)
    x[:, 1] = 0.3 * np.sin(3 * t)
    x[:, 2] = 1.5 * t
    ref = np.column_stack([np.full_like(t, 0.2), np.where(t > 0.5, 0.8, 0.0)])
    return Trajectory(t=t, x=x, u=np.full((len(t), 2), 50.0), ref=ref)


def _pixels(path):
    return np.asarray(Image.open(path).convert("L"), dtype=float)


def _canvas(scene):
    scene.fig.canvas.draw()
    return np.asarray(scene.fig.canvas.buffer_rgba(), dtype=float).copy()


# --- pictures -------------------------------------------------------------------------------

def test_pose_png_is_drawn_and_depends_on_the_pose(tmp_path):
    a, b, c = tmp_path / "a.png", tmp_path / "b.png", tmp_path / "c.png"
    render_pose(a, P, 20 * DEG, 10 * DEG, 30 * DEG)
    render_pose(b, P, -20 * DEG, -30 * DEG, 120 * DEG)
    render_pose(c, P, 20 * DEG, 10 * DEG, 30 * DEG)
    pa, pb = _pixels(a), _pixels(b)
    assert pa.var() > 100 and pa.min() < 100  # not blank: dark parts on a light background
    assert np.abs(pa - pb).mean() > 1.0  # another pose, another picture
    assert np.array_equal(pa, _pixels(c))  # the same pose, the same picture


def test_pose_rejects_a_movie_suffix(tmp_path):
    with pytest.raises(WblabError, match="--trajectory"):
        render_pose(tmp_path / "pose.mp4", P, 0.0, 0.0, 0.0)


def test_scene_moves_its_artists_in_place():
    scene = WhirlybirdScene(P, file_figure((3, 2.5), 60))
    artists = scene.artists
    before = list(scene.ax.get_children())
    first = _canvas(scene)
    for k in range(5):
        scene.update(0.1 * k, -0.1 * k, 0.3 * k, t=0.05 * k, ref=(0.1, 0.2))
    assert scene.artists == artists  # the same handles, given new vertices (Lab 1 hint 2)
    assert list(scene.ax.get_children()) == before  # nothing added, nothing rebuilt
    assert np.abs(_canvas(scene) - first).mean() > 0.5


# --- animations -----------------------------------------------------------------------------

def test_frame_indices_pick_the_nearest_samples():
    t = np.arange(101) * 0.01
    assert frame_indices(t, 20, 1).tolist() == list(range(0, 101, 5))
    assert frame_indices(t, 20, 2).tolist() == list(range(0, 101, 10))
    assert len(frame_indices(t, 40, 1)) == 41 and frame_indices(t, 40, 1)[-1] == 100
    assert frame_indices(t, 100, 0.5).tolist()[:5] == [0, 0, 1, 1, 2]  # slow motion repeats
    with pytest.raises(WblabError, match="increase"):
        frame_indices(np.array([0.0, 0.2, 0.1]), 20, 1)


def test_gif_of_a_short_run_has_the_expected_frames(tmp_path):
    out = tmp_path / "run.gif"
    calls = []
    n = animate_trajectory(_trajectory(1.0), out, P, fps=20,
                           progress=lambda done, total: calls.append((done, total)))
    assert n == 21
    assert calls == [(k, 21) for k in range(1, 22)]
    with Image.open(out) as im:
        assert im.n_frames == 21
        assert im.info["duration"] == 50  # ms per frame at 20 fps
        im.seek(0)
        first = np.asarray(im.convert("L"), dtype=float)
        im.seek(20)
        last = np.asarray(im.convert("L"), dtype=float)
    assert first.var() > 100 and np.abs(first - last).mean() > 0.5
    n2 = animate_trajectory(_trajectory(1.0), tmp_path / "fast.gif", P, fps=20, speed=2)
    with Image.open(tmp_path / "fast.gif") as im:
        assert n2 == im.n_frames == 11


@pytest.mark.skipif(shutil.which("ffmpeg") is None, reason="ffmpeg is not installed here")
def test_mp4_has_the_expected_frames(tmp_path):
    out = tmp_path / "run.mp4"
    assert animate_trajectory(_trajectory(0.5), out, P, fps=10) == 6
    if shutil.which("ffprobe"):
        probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0",
                                "-show_entries", "stream=nb_read_frames", "-of", "csv=p=0", out],
                               capture_output=True, text=True, check=True)
        assert int(probe.stdout.strip()) == 6
    else:
        assert out.stat().st_size > 1000


def test_mp4_without_ffmpeg_is_one_clear_error(tmp_path, monkeypatch):
    from matplotlib.animation import FFMpegWriter

    monkeypatch.setattr(FFMpegWriter, "isAvailable", classmethod(lambda cls: False))
    with pytest.raises(WblabError, match=r"ffmpeg.*apt-get install ffmpeg.*\.gif"):
        animate_trajectory(_trajectory(0.2), tmp_path / "run.mp4", P)
    assert not (tmp_path / "run.mp4").exists()


@pytest.mark.parametrize("kw, flag", [({"fps": 0}, "--fps"), ({"fps": 500}, "--fps"),
                                      ({"fps": math.nan}, "--fps"), ({"speed": -1}, "--speed")])
def test_bad_rates_are_rejected(tmp_path, kw, flag):
    with pytest.raises(WblabError, match=flag):
        animate_trajectory(_trajectory(0.2), tmp_path / "x.gif", P, **kw)


# --- windows, driven without a display ---------------------------------------------------------

def test_pose_sliders_move_the_whirlybird():
    scene = WhirlybirdScene(P, file_figure((3, 3), 60), rect=(0, 0.16, 1, 0.78))
    sliders = pose_viewer(scene, 0.0, 0.0, 0.0)
    level = _canvas(scene)
    sliders["phi"].set_val(30)
    assert "30.0°" in scene._label.get_text()
    assert np.abs(_canvas(scene) - level).mean() > 0.2


def test_player_steps_and_pauses():
    scene = WhirlybirdScene(P, file_figure((3, 3), 60), rect=(0, 0.1, 1, 0.84))
    w = trajectory_player(scene, _trajectory(1.0), fps=20)
    w["tick"]()
    w["tick"]()
    assert w["slider"].val == 2 and "t =    0.10 s" in scene._label.get_text()
    w["toggle"]()
    assert w["button"].label.get_text() == "play"
    for _ in range(19):
        w["tick"]()
    assert w["slider"].val == 0  # loops back to the start


# --- Lab 2's live flight (the physics, headless) ---------------------------------------------

def test_flight_at_equilibrium_force_stays_level():
    f = LiveFlight(P)
    assert f.F == pytest.approx(P.F_e()) and f.tau == 0.0
    x = f.run_for(2.0)
    assert f.t == pytest.approx(2.0)
    assert max(abs(v) for v in x) < 1e-9


def test_positive_torque_rolls_positive_and_more_force_pitches_up():
    f = LiveFlight(P)
    f.set_inputs(P.F_e(), 0.05)
    x = f.run_for(0.2)
    assert x[0] > 0.05 and x[3] > 0  # τ = d(f_l − f_r) > 0 rolls right side down
    (ul, ur), _ = f.pwm
    assert ul > ur  # more left motor, as eqs. 3.5–3.6 mix it
    f.reset()
    f.set_inputs(P.F_e() + 0.5, 0.0)
    x = f.run_for(0.2)
    assert x[1] > 0.005 and abs(x[0]) < 1e-12


def test_flight_keeps_real_time_in_whole_loop_periods():
    f = LiveFlight(P)
    f.advance(0.025)
    assert f.t == pytest.approx(0.02)
    f.advance(0.005)
    assert f.t == pytest.approx(0.03)  # the carried 5 ms made up a period
    f.advance(10.0)  # a stalled window does not make the physics race to catch up
    assert f.t == pytest.approx(0.28)


def test_flight_clips_pwm_and_stops_the_pitch():
    f = LiveFlight(P)
    lo, hi = f.params.stop_theta
    assert lo == pytest.approx(-math.asin(P.h / P.l1)) and hi == pytest.approx(80 * DEG)
    f.set_inputs(20.0, 0.0)  # far beyond 200 k_m
    asked, applied = f.pwm
    assert asked[0] > 100 and applied == (100.0, 100.0)
    x = f.run_for(10.0)
    assert all(math.isfinite(v) for v in x) and x[1] <= hi + 1e-12
    f.reset()
    assert f.x == (0.0,) * 6 and f.t == 0.0 and f.F == pytest.approx(P.F_e())
    stopped = P.with_overrides(stop_theta=(-0.1, 0.1))
    assert flight_stops(stopped).stop_theta == (-0.1, 0.1)  # a parameter file's stops win


def test_flight_window_wiring_without_a_display():
    scene = WhirlybirdScene(P, file_figure((3, 3), 60), rect=(0, 0.16, 1, 0.78))
    flight = LiveFlight(P)
    w = flight_controls(scene, flight)
    w["tau"].set_val(0.1)
    assert flight.tau == pytest.approx(0.1)
    w["F"].set_val(P.F_e() + 1)
    assert flight.F == pytest.approx(P.F_e() + 1)
    flight.run_for(0.1)
    w["tick"]()  # steps by however much wall-clock time has passed, then redraws
    assert flight.x[0] > 0 and f"t = {flight.t:7.2f} s" in scene._label.get_text()
    w["on_reset"]()
    assert flight.F == pytest.approx(P.F_e()) and flight.tau == 0.0 and flight.x == (0.0,) * 6
    assert w["F"].val == pytest.approx(P.F_e()) and w["tau"].val == 0.0


# --- the command line -----------------------------------------------------------------------

@pytest.fixture
def run_csv(tmp_path):
    path = tmp_path / "run.csv"
    _trajectory(0.5).write_csv(path)
    return path


def test_cli_pose_png(tmp_path):
    out = tmp_path / "pose.png"
    r = run("animate", "--phi", "20", "--theta", "10", "--psi", "30", "--out", out)
    assert r.exit_code == 0, r.stdout + r.stderr
    assert f"wrote pose: {out}" in r.stdout
    assert _pixels(out).var() > 100


def test_cli_trajectory_gif(tmp_path, run_csv):
    out = tmp_path / "x.gif"
    r = run("animate", "--trajectory", run_csv, "--out", out, "--fps", "10")
    assert r.exit_code == 0, r.stdout + r.stderr
    assert "6 frames" in r.stdout and r.stderr == ""
    with Image.open(out) as im:
        assert im.n_frames == 6


def test_cli_simulate_then_animate(tmp_path):
    csv = tmp_path / "sim.csv"
    r = run("simulate", "--duration", "0.5", "--x0", "20,0,30,0,0,0", "--out", csv)
    assert r.exit_code == 0, r.stdout + r.stderr
    r = run("animate", "-t", csv, "-o", tmp_path / "sim.gif", "--speed", "5", "--fps", "20")
    assert r.exit_code == 0 and "3 frames" in r.stdout, r.stdout + r.stderr


@pytest.mark.parametrize("args, needle", [
    (["--trajectory", "{tmp}/missing.csv", "--out", "{tmp}/x.gif"], "not found"),
    (["--trajectory", "{bad}", "--out", "{tmp}/x.gif"], "line 1"),
    (["--trajectory", "{back}", "--out", "{tmp}/x.gif"], "back.csv: the times t must increase"),
    (["--trajectory", "{csv}", "--out", "{tmp}/x.gif", "--fps", "0"], "--fps"),
    (["--trajectory", "{csv}", "--out", "{tmp}/x.gif", "--fps", "-3"], "--fps"),
    (["--trajectory", "{csv}", "--out", "{tmp}/x.gif", "--speed", "0"], "--speed"),
    (["--trajectory", "{csv}", "--out", "{tmp}/x.png"], ".gif or .mp4"),
    (["--trajectory", "{csv}", "--phi", "10", "--out", "{tmp}/x.gif"], "--phi"),
    (["--phi", "nan", "--out", "{tmp}/p.png"], "--phi"),
    (["--phi", "10", "--out", "{tmp}/p.xyz"], "--out"),
    (["--interactive", "--out", "{tmp}/p.png"], "--interactive"),
])
def test_cli_bad_input_is_one_line(tmp_path, run_csv, args, needle):
    bad = tmp_path / "bad.csv"
    bad.write_text("time,roll\n0,1\n")
    back = tmp_path / "back.csv"  # well formed, but time runs backwards
    lines = run_csv.read_text().splitlines()
    back.write_text("\n".join([lines[0], lines[2], lines[1]] + lines[3:]) + "\n")
    args = [a.format(tmp=tmp_path, csv=run_csv, bad=bad, back=back) for a in args]
    assert_one_line_error(run("animate", *args), needle)


def test_cli_malformed_row_names_the_line(tmp_path, run_csv):
    lines = run_csv.read_text().splitlines()
    lines[3] = lines[3].replace(",", ",x", 1)
    run_csv.write_text("\n".join(lines) + "\n")
    assert_one_line_error(run("animate", "-t", run_csv, "-o", tmp_path / "x.gif"), "line 4")


def test_cli_mp4_without_ffmpeg(tmp_path, run_csv, monkeypatch):
    from matplotlib.animation import FFMpegWriter

    monkeypatch.setattr(FFMpegWriter, "isAvailable", classmethod(lambda cls: False))
    assert_one_line_error(run("animate", "-t", run_csv, "-o", tmp_path / "x.mp4"), "ffmpeg")


@pytest.mark.parametrize("display", [None, ":0"])
@pytest.mark.parametrize("args, needle", [
    (["animate"], "--out FILE"), (["animate", "--phi", "5"], "--out FILE"),
    (["animate", "-t", "{csv}"], "--out FILE"),
    (["fly"], "wblab animate --trajectory"),
    (["animate", "--interactive"], "flying needs a window"),
])
def test_cli_without_a_window_says_what_to_do(monkeypatch, run_csv, display, args, needle):
    # No display at all, or a display but matplotlib's non-interactive Agg backend (conftest).
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if display is None:
        monkeypatch.delenv("DISPLAY", raising=False)
    else:
        monkeypatch.setenv("DISPLAY", display)
    r = run(*[a.format(csv=run_csv) for a in args])
    assert_one_line_error(r, needle, "window" if display else "DISPLAY")


def test_cli_fly_rejects_a_bad_model_before_any_window():
    assert_one_line_error(run("fly", "--model", "bogus"), "--model")


def test_a_frame_draws_references_only_when_the_controller_reads_them():
    """As ``simulate --plot`` does: the open-loop autopilot reads no reference, so its frames
    have no dashed ghost arm and no θ_ref/ψ_ref line; the cascade's run, and a run from a CSV
    (whose controller is not known), keep them."""
    from wblab.controllers.registry import make_controller
    from wblab.signals import constant
    from wblab.sim import simulate
    from wblab.viz.animate import _pose_at

    for name, reads in (("open-loop", False), ("slc", True)):
        ctrl, _ = make_controller(name, P, 0.01, None, "dirty", {})
        traj = simulate(ctrl, P, duration=0.2, ts=0.01, psi_ref=constant(0.7))
        _, extra = _pose_at(traj, 5)
        assert (extra["ref"] is not None) == reads, name
        scene = WhirlybirdScene(P, file_figure((4, 3), 100))
        scene.update(*traj.x[5, :3], **extra)
        assert scene._ghost.get_visible() == reads, name
        assert ("ψ_ref" in scene._label.get_text()) == reads, name
        scene.fig.clf()
    assert _pose_at(_trajectory(), 5)[1]["ref"] is not None
