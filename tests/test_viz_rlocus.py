"""Lab 7's root-locus picture: units, equal aspect, arrows of increasing gain, the jω-crossing
gain (checked against Routh–Hurwitz and python-control), and the unstable-k_I flag."""

import subprocess
import sys

import control
import numpy as np
import pytest
from cli_helpers import run

from wblab.design.pid import design_pid, imaginary_axis_crossing
from wblab.design.presets import slc_design
from wblab.design.slc import design_slc
from wblab.params import Params
from wblab.viz.plots import file_pyplot
from wblab.viz.rlocus import root_locus_figure

P = Params()
DESIGNS = {
    "default": lambda: slc_design(P),
    "exact limits, ζ 0.9": lambda: design_slc(P, 0.5, 0.9, 0.5, 0.9, 0.9, 0.9, "exact", 5.0),
    "slow pitch": lambda: design_slc(P, 1.0, 0.5, 0.3, 0.7, 0.6, 0.8, "guide", 5.0),
}


@pytest.fixture
def figure():
    figs = []

    def make(pid):
        fig = root_locus_figure(pid)
        figs.append(fig)
        return fig

    yield make
    for f in figs:
        file_pyplot().close(f)


@pytest.mark.parametrize("which", DESIGNS)
def test_crossing_gain_is_routh_hurwitz_and_python_controls(which):
    slc = DESIGNS[which]()
    for pd in (slc.pitch, slc.yaw):
        k, w = imaginary_axis_crossing(pd)
        # Routh–Hurwitz on s³ + a2 s² + a1 s + b k: marginal when a2·a1 = b k, at ω² = a1
        a2, a1 = pd.b * pd.kd, pd.b * pd.kp
        assert k == pytest.approx(a2 * a1 / pd.b, rel=1e-9)
        assert w == pytest.approx(np.sqrt(a1), rel=1e-9)
        loop = control.tf([pd.b], [1.0, a2, a1, 0.0])
        poles = control.feedback(k * loop, 1).poles()
        assert np.min(np.abs(poles - 1j * w)) < 1e-6 * w  # a pole on the axis, at ±jω
        assert np.max(control.feedback(0.99 * k * loop, 1).poles().real) < 0
        assert np.max(control.feedback(1.01 * k * loop, 1).poles().real) > 0


def _gain_at(pd, s):
    # the locus condition: s is a closed-loop pole at k = −D(s)/N(s)
    return (-(s * (s * s + pd.b * pd.kd * s + pd.b * pd.kp)) / pd.b).real


def test_default_figure_units_aspect_arrows_and_crossing(figure):
    pid = design_pid(slc_design(P))
    fig = figure(pid)
    for ax, integ in zip(fig.axes, (pid.pitch, pid.yaw)):
        assert "rad/s" in ax.get_xlabel() and "rad/s" in ax.get_ylabel()
        assert ax.get_aspect() == 1.0  # equal: the ζ line at its true angle
        arrows = [a for a in ax.texts if getattr(a, "arrow_patch", None) is not None]
        assert len(arrows) >= 6  # at least two on each of the three branches
        for a in arrows:
            tail, head = complex(*a.xyann), complex(*a.xy)
            assert _gain_at(integ.pd, head) > _gain_at(integ.pd, tail) >= 0  # k_I increasing
        k, w = integ.crossing
        (marker,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("jω crossing")]
        assert sorted(marker.get_ydata()) == pytest.approx([-w, w])
        assert f"{k:.4g}" in marker.get_label()
        assert not any("UNSTABLE" in t.get_text() for t in ax.texts)
        assert not any(ln.get_marker() == "X" for ln in ax.get_lines())
        assert any("(stable)" in ln.get_label() for ln in ax.get_lines())
    fig.canvas.draw()
    assert fig.get_size_inches()[0] * fig.dpi >= 800


def test_an_unstable_ki_is_flagged_on_its_panel_only(figure):
    pid = design_pid(slc_design(P), ki_theta=60.0)
    assert not pid.pitch.stable and pid.yaw.stable
    fig = figure(pid)
    pitch, yaw = fig.axes[:2]
    (flag,) = [ln for ln in pitch.get_lines() if ln.get_marker() == "X"]
    assert "UNSTABLE" in flag.get_label() and flag.get_color() == "tab:red"
    assert np.max(flag.get_xdata()) > 0  # the flagged poles include the right half-plane pair
    note = [t.get_text() for t in pitch.texts if "UNSTABLE" in t.get_text()]
    assert note and f"{pid.pitch.crossing[0]:.4g}" in note[0]
    assert not any("UNSTABLE" in t.get_text() for t in yaw.texts)


def test_cli_warns_with_the_crossing_gain():
    bad = run("design", "pid", "--ki-theta", "60")
    assert bad.exit_code == 0
    k, _ = imaginary_axis_crossing(slc_design(P).pitch)
    warn = " ".join(bad.stdout.split())
    assert "warning: the pitch loop is unstable at k_I = 60 on its design model (eq. 7.1)" in warn
    assert f"crosses the jω axis at k_I = {k:.5g}" in warn
    good = run("design", "pid")
    assert good.exit_code == 0 and "unstable" not in good.stdout


def test_design_pid_without_plot_imports_no_heavy_library():
    code = ("import sys\nfrom wblab.cli.app import app\nsys.argv = ['wblab', 'design', 'pid', "
            "'--ki-theta', '60']\ntry:\n    app()\nexcept SystemExit:\n    pass\n"
            "print('HEAVY', [m for m in ('scipy', 'control', 'matplotlib') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "HEAVY []" in out.stdout, out.stdout + out.stderr


def test_no_integrator_is_not_called_unstable(figure):
    # k_I = 0 leaves the PD loop: the pole at the origin is cancelled by eq. 7.1's zero
    pid = design_pid(slc_design(P), ki_theta=0.0)
    assert pid.pitch.stable
    fig = figure(pid)
    assert not any("UNSTABLE" in t.get_text() for t in fig.axes[0].texts)
    r = run("design", "pid", "--ki-theta", "0")
    assert r.exit_code == 0 and "unstable" not in r.stdout


def test_the_verdict_is_the_design_models_and_the_flown_loop_differs():
    """The crossing is eq. 7.1's/7.2's (b/s², measured rates, the roll loop at its DC gain), and
    the warning and the plot say so: the controller wblab flies has a dirty derivative and, for
    yaw, the roll loop's own lag, so its limit is elsewhere (lab7.md: pitch stable at k_I = 60,
    yaw's limit about 1.65). Routh–Hurwitz, numerically, on the flown linear loops: pitch
    s³(σs + 1) + b((k_P s + k_I)(σs + 1) + k_D s²); yaw the same with the roll loop
    b_φk_Pφ/(s² + b_φk_Dφ s + b_φk_Pφ) in front of b_ψ/s²."""
    slc = slc_design(P)
    th, ps, ro, sigma = slc.pitch, slc.yaw, slc.roll, 0.05
    a1, a0 = ro.b * ro.kd, ro.b * ro.kp

    def pitch_flown(ki):
        return np.polyadd(np.polymul([1, 0, 0, 0], [sigma, 1]),
                          th.b * np.polyadd(np.polymul([th.kp, ki], [sigma, 1]), [th.kd, 0, 0]))

    def yaw_flown(ki):
        return np.polyadd(np.polymul(np.polymul([1, 0, 0, 0], [sigma, 1]), [1, a1, a0]),
                          ps.b * a0 * np.polyadd(np.polymul([ps.kp, ki], [sigma, 1]), [ps.kd, 0, 0]))

    def limit(poly, hi):
        lo = 0.0
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if np.max(np.roots(poly(mid)).real) < 0 else (lo, mid)
        return lo

    assert imaginary_axis_crossing(th)[0] < 60 < limit(pitch_flown, 200.0)
    assert imaginary_axis_crossing(ps)[0] < limit(yaw_flown, 10.0) == pytest.approx(1.65, abs=0.005)
    warn = " ".join(run("design", "pid", "--ki-psi", "1.7").stdout.split())
    assert "the yaw loop is unstable at k_I = 1.7 on its design model (eq. 7.2)" in warn
    assert "dirty derivative and roll loop move this limit" in warn
    fig = root_locus_figure(design_pid(slc, ki_psi=1.7))
    try:
        (note,) = [t.get_text() for t in fig.axes[1].texts if "UNSTABLE" in t.get_text()]
        assert "eq. 7.2's closed loop" in note
    finally:
        file_pyplot().close(fig)


def test_a_large_ki_real_pole_is_not_called_the_slowest():
    # k_I,ψ = 1.55 sends the integrator's real pole to −2.6 s⁻¹, past the PD pair (−0.017 s⁻¹)
    out = " ".join(run("design", "pid", "--ki-psi", "1.55").stdout.split())
    yaw = out[out.index("yaw: k_I = 1.55"):]
    assert "eq. 7.2's step" in yaw and "real pole -2.648" in yaw and "slowest" not in yaw
    assert "the complex pair decays slower" in yaw
    pitch = out[out.index("pitch: k_I"):out.index("yaw: k_I")]
    assert "eq. 7.1's step" in pitch and "slowest pole" in pitch and "integrator's tail" in pitch
