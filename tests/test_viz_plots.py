"""What ``simulate --plot`` draws: the roll command and its limit, the model in the title,
references only where the controller reads them, legends beside the data, and both PWM lines."""

import math

import numpy as np
import pytest
from cli_helpers import run

from wblab.controllers.registry import make_controller
from wblab.params import Params
from wblab.signals import parse_signal
from wblab.sim import simulate
from wblab.viz.plots import file_pyplot, trajectory_figure

P = Params()


def _fly(controller, duration=3.0, model="full", derivative="dirty", **refs):
    ctrl, name = make_controller(controller, P, 0.01, derivative=derivative)
    sigs = {k: parse_signal(v, k) for k, v in refs.items()}
    return simulate(ctrl, P, duration=duration, model=model, name=name, **sigs), ctrl


def _labels(ax):
    return [text.get_text() for text in ax.get_legend().get_texts()]


def _line(ax, label):
    (line,) = [ln for ln in ax.get_lines() if ln.get_label() == label]
    return line


@pytest.fixture
def close():
    figs = []
    yield figs.append
    plt = file_pyplot()
    for f in figs:
        plt.close(f)


def test_phi_panel_shows_the_roll_command_and_its_limit(close):
    # rates, so φ_c can be recomputed from the recorded state alone (the yaw loop of Lab 6:
    # φ_c = sat(k_P,ψ(ψ_c − ψ) − k_D,ψ ψ̇, ±φ_max)), not from the controller's own log
    traj, ctrl = _fly("slc", psi_ref="step:50@0.5", derivative="rates")
    g = ctrl.g
    want = np.clip(g.kp_psi * (traj.ref[:, 1] - traj.x[:, 2]) - g.kd_psi * traj.x[:, 5],
                   -g.phi_max, g.phi_max)
    np.testing.assert_allclose(traj.signals["phi_c"], want, atol=1e-12)
    fig = trajectory_figure(traj)
    close(fig)
    ax = fig.axes[0]
    np.testing.assert_allclose(_line(ax, "φ_c (roll command)").get_ydata(), np.degrees(want))
    limit = math.degrees(g.phi_max)
    assert np.degrees(want).max() == pytest.approx(limit)  # this step saturates the command
    levels = sorted(ln.get_ydata()[0] for ln in ax.get_lines() if ln.get_linestyle() == ":")
    assert levels == pytest.approx([-limit, limit])
    assert any("φ_c limit" in s for s in _labels(ax))


def test_title_names_the_model(close):
    for model, words in (("full", "full model"), ("simplified", "simplified model")):
        traj, _ = _fly("open-loop", duration=0.5, model=model)
        fig = trajectory_figure(traj)
        close(fig)
        assert words in fig._suptitle.get_text()


@pytest.mark.parametrize("controller, drawn", [
    ("open-loop", set()), ("none", set()), ("pd", {"θ_c (reference)"}),
    ("slc", {"θ_c (reference)", "ψ_c (reference)"}),
])
def test_references_only_where_the_controller_reads_them(close, controller, drawn):
    traj, _ = _fly(controller, duration=1.0, theta_ref="step:10@0.2", psi_ref="step:20@0.2")
    fig = trajectory_figure(traj)
    close(fig)
    labels = {lab for ax in fig.axes[1:3] for lab in _labels(ax)}
    assert {lab for lab in labels if "reference" in lab} == drawn
    assert ("φ_c (roll command)" in _labels(fig.axes[0])) == (controller == "slc")


def test_a_student_controller_gets_both_references(close, tmp_path):
    src = tmp_path / "controller.py"
    src.write_text("class Controller:\n    def __init__(self, params, ts): pass\n"
                   "    def update(self, t, state, ref): return 50.0, 50.0\n")
    traj, _ = _fly(str(src), duration=0.5)
    fig = trajectory_figure(traj)
    close(fig)
    assert "θ_c (reference)" in _labels(fig.axes[1]) and "ψ_c (reference)" in _labels(fig.axes[2])


def test_legends_sit_outside_the_data_area(close):
    traj, _ = _fly("slc", duration=2.0, psi_ref="step:30@0.5")
    fig = trajectory_figure(traj)
    close(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        box, legend = ax.get_window_extent(renderer), ax.get_legend().get_window_extent(renderer)
        assert legend.x0 >= box.x1  # to the right of the panel, covering no trace
        assert legend.x1 <= fig.bbox.x1 + 1  # and inside the picture


def test_pwm_band_has_a_legend_entry_and_equal_commands_both_show(close):
    traj, _ = _fly("open-loop", duration=0.5)
    assert np.array_equal(traj.u[:, 0], traj.u[:, 1])
    fig = trajectory_figure(traj)
    close(fig)
    ax = fig.axes[3]
    labels = _labels(ax)
    assert "PWM range [0, 100]" in labels
    band = [p for p in ax.patches if p.get_label() == "PWM range [0, 100]"]
    assert len(band) == 1
    assert (band[0].get_y(), band[0].get_y() + band[0].get_height()) == (0, 100)
    left, right = _line(ax, "u_l applied"), _line(ax, "u_r applied (= u_l throughout)")
    assert left.get_linestyle() != right.get_linestyle()
    assert left.get_linewidth() > right.get_linewidth()  # the wide one under, the thin one on top


def test_different_commands_are_not_called_equal(close):
    traj, _ = _fly("slc", duration=2.0, psi_ref="step:30@0.5")
    fig = trajectory_figure(traj)
    close(fig)
    assert "u_r applied" in _labels(fig.axes[3])


def test_simulate_plot_cli_writes_the_picture(tmp_path):
    png = tmp_path / "run.png"
    r = run("simulate", "--controller", "slc", "--psi-ref", "step:30@0.5", "--duration", "2",
            "--plot", png)
    assert r.exit_code == 0, r.stderr
    from PIL import Image

    with Image.open(png) as im:
        assert im.size[0] >= 800 and im.size[1] >= 800


def test_a_students_own_attributes_of_those_names_are_not_taken_for_wblabs(tmp_path):
    # a student may name things references or begin_log; simulate neither calls nor trusts them
    src = tmp_path / "controller.py"
    src.write_text("class Controller:\n    references = ()\n    phi_c_limit = 0.1\n"
                   "    def __init__(self, params, ts): pass\n"
                   "    def begin_log(self): raise RuntimeError('not for wblab')\n"
                   "    def update(self, t, state, ref): return 50.0, 50.0\n")
    traj, _ = _fly(str(src), duration=0.2)
    assert "references" not in traj.meta and "phi_c_limit" not in traj.meta
    assert traj.signals == {}


def test_the_model_comparison_draws_both_runs_and_their_difference(close, monkeypatch, tmp_path):
    """simulate --dynamics's picture: each angle of both runs, and Δ = yours − reference computed
    here with numpy on the state columns; every legend beside its panel."""
    import wblab.viz.plots as plots

    ref, _ = _fly("slc", duration=2.0, psi_ref="step:30@0.5")
    yours, _ = _fly("slc", duration=2.0, model="simplified", psi_ref="step:30@0.5")
    kept = []
    monkeypatch.setattr(plots, "save_figure", lambda fig, path: kept.append(fig))
    plots.plot_comparison(ref, yours, tmp_path / "c.png", "compare")
    (fig,) = kept
    close(fig)
    for ax, col, sym in zip(fig.axes[:3], (0, 1, 2), ("φ", "θ", "ψ")):
        np.testing.assert_allclose(_line(ax, f"{sym}: reference plant").get_ydata(),
                                   np.degrees(ref.x[:, col]))
        np.testing.assert_allclose(_line(ax, f"{sym}: your model").get_ydata(),
                                   np.degrees(yours.x[:, col]))
        np.testing.assert_allclose(_line(fig.axes[3], f"Δ{sym}").get_ydata(),
                                   np.degrees(yours.x[:, col]) - np.degrees(ref.x[:, col]), atol=1e-9)
    assert any("ψ_c" in s for s in _labels(fig.axes[2]))
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        assert ax.get_legend().get_window_extent(renderer).x0 >= ax.get_window_extent(renderer).x1
