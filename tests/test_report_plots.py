"""The ``--report-dir`` pictures and summary.md explain the grade: the figures are inspected as
matplotlib objects (what is drawn, where, how large, labelled how), on the bundled class graded
for real, and the whole path runs once through the CLI."""

from __future__ import annotations

import re
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import grade_ok

from wblab.grade.reports.report_plots import STATUS_COLOR, scenario_figure, scenario_png
from wblab.grade.reports.student_report import summary_markdown, write_student_report
from wblab.grade.results import NOT_SCORED
from wblab.grade.rubric import load_rubric

ROOT = Path(__file__).resolve().parents[1]


def _grade(rubric_name: str, *students: str) -> dict:
    from wblab.grade.engine import grade_submission
    from wblab.grade.submissions import discover

    rubric = load_rubric(ROOT / "rubrics" / f"{rubric_name}.toml")
    subs = [s for s in discover([ROOT / "submissions"]) if s.id in students]
    assert {s.id for s in subs} == set(students)
    return {s.id: grade_submission(s, rubric) for s in subs} | {"rubric": rubric}


@pytest.fixture(scope="module")
def lab6():
    return _grade("lab6", "alice_good", "carol_saturates", "erin_raises", "frank_syntax")


@pytest.fixture(scope="module")
def lab5():
    return _grade("lab5", "dave_wrong_fe")


def _figure(graded: dict, student: str, scenario: str):
    result, trajs = graded[student]
    checks = [c for c in result.checks if c.scenario == scenario and c.visibility != "hidden"]
    fig = scenario_figure(trajs[scenario], checks, f"{student}: {scenario}",
                          verdict=result.verdict, message=result.message)
    fig.canvas.draw()  # ticks, legends and layout exist only once drawn
    return fig, checks, trajs[scenario]


def _close(fig):
    import matplotlib.pyplot as plt

    plt.close(fig)


def _axes_by_ylabel(fig, needle: str):
    found = [ax for ax in fig.axes if needle in ax.get_ylabel()]
    assert len(found) == 1, [ax.get_ylabel() for ax in fig.axes]
    return found[0]


def _texts(fig) -> list[str]:
    from matplotlib.text import Text

    return [t.get_text() for t in fig.findobj(Text) if t.get_text().strip()]


def _labels(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _horizontal_levels(ax) -> set[float]:
    """The y of every horizontal full-width line (axhline) on ``ax``."""
    out = set()
    for ln in ax.get_lines():
        y = np.asarray(ln.get_ydata(), dtype=float)
        if y.size == 2 and y[0] == y[1] and list(ln.get_xdata()) == [0, 1]:
            out.add(float(y[0]))
    return out


def _vertical_lines(ax) -> list:
    return [ln for ln in ax.get_lines() if np.asarray(ln.get_xdata()).size == 2
            and ln.get_xdata()[0] == ln.get_xdata()[1] and list(ln.get_ydata()) == [0, 1]]


# The figure --------------------------------------------------------------------------------------

def test_a_pwm_check_gets_a_pwm_panel_with_the_limits_and_the_worst_excursion(lab6):
    fig, checks, traj = _figure(lab6, "carol_saturates", "pitch step")
    pwm = next(c for c in checks if c.metric == "pwm_limits")
    ax = _axes_by_ylabel(fig, "PWM")
    assert {0.0, 100.0} <= _horizontal_levels(ax)
    # Both motors' commands before clipping, which is what pwm_limits judges.
    drawn = [np.asarray(ln.get_ydata()) for ln in ax.get_lines() if len(ln.get_ydata()) == len(traj.t)]
    assert any(np.array_equal(d, traj.commands[:, 0]) for d in drawn)
    assert any(np.array_equal(d, traj.commands[:, 1]) for d in drawn)
    assert any(pwm.name in s and "FAILED" in s for s in _labels(ax))
    assert any(f"{pwm.measured:.3g} PWM" in s for s in _texts(fig))  # the excursion, written
    _close(fig)


def test_the_saturation_note_is_the_share_of_periods_with_a_command_outside_the_range(lab6):
    """The "saturated N % of the time" note: the grader's clipped_fraction, and by hand the share
    of loop periods in which either command left [0, PWM_MAX] (the plant clips exactly those)."""
    from wblab.params import PWM_MAX

    result, trajs = lab6["carol_saturates"]
    traj = trajs["pitch step"]
    cmd = traj.commands
    by_hand = float(np.mean(np.any((cmd < 0.0) | (cmd > PWM_MAX), axis=1)))
    assert 0.0 < by_hand < 1.0
    assert traj.clipped_fraction() == pytest.approx(by_hand)
    pwm = next(c for c in result.checks if c.scenario == "pitch step" and c.metric == "pwm_limits")
    sat = replace(pwm, name="saturation", metric="saturation_fraction",
                  measured=traj.clipped_fraction(), bound=1.0, passed=True, score=pwm.max_score)
    fig = scenario_figure(traj, [sat], "t")
    fig.canvas.draw()
    assert any(f"saturated {100 * by_hand:.3g} % of the time" in s.replace("\n", " ")
               for s in _texts(fig)), _texts(fig)
    _close(fig)


def test_no_pwm_panel_without_a_pwm_check(lab6):
    result, trajs = lab6["alice_good"]
    angle_only = [c for c in result.checks if c.scenario == "pitch step" and c.metric == "rise_time"]
    fig = scenario_figure(trajs["pitch step"], angle_only, "t")
    assert [ax.get_ylabel() for ax in fig.axes] == ["θ (deg)"]
    _close(fig)


def test_the_rise_time_marks_are_step_metrics_own_points(lab6):
    """The 90 % line at y0 + 0.9·Δ and the 10 %/90 % crossings, from step_metrics called here on
    the rubric's own step (not from the picture's code), and the trace really crosses there."""
    from wblab.metrics import step_metrics

    fig, checks, traj = _figure(lab6, "alice_good", "pitch step")
    c = next(c for c in checks if c.metric == "rise_time")
    scen = lab6["rubric"].scenarios[0]
    ((te, _, r),) = scen.theta_ref.edges(scen.duration)
    m = step_metrics(traj.t, traj.angle("theta"), r, t_step=te)
    assert m.rise_time == pytest.approx(c.measured)
    y90 = np.degrees(m.y0 + 0.9 * m.step)
    ax = _axes_by_ylabel(fig, "θ")
    lines = [coll for coll in ax.collections if "90 % line" in str(coll.get_label())]
    assert len(lines) == 1
    (seg,) = lines[0].get_segments()
    assert seg[0][1] == pytest.approx(y90) and seg[1][1] == pytest.approx(y90)
    t10, t90 = te + m.rise_start, te + m.rise_end
    marks = [tuple(ln.get_xydata()[0]) for ln in ax.get_lines() if len(ln.get_xdata()) == 1]
    assert any(x == pytest.approx(t10) and y == pytest.approx(np.degrees(m.y0 + 0.1 * m.step))
               for x, y in marks)
    assert any(x == pytest.approx(t90) and y == pytest.approx(y90) for x, y in marks)
    first_above = traj.t[np.argmax(np.degrees(traj.angle("theta")) >= y90)]
    assert first_above - traj.ts <= t90 <= first_above  # the trace crosses 90 % right there
    _close(fig)


def test_a_signals_edges_are_measured_once_per_picture(lab6, monkeypatch):
    """Rise time, overshoot and settling on one signal read the same edges: the picture measures
    them once, not once per check (each check still gets its own marks)."""
    import wblab.metrics

    calls = []
    real = wblab.metrics.step_metrics  # edge_metrics calls it once per edge
    monkeypatch.setattr(wblab.metrics, "step_metrics",
                        lambda *a, **k: calls.append(1) or real(*a, **k))
    fig, checks, _ = _figure(lab6, "alice_good", "pitch step")
    steps = [c for c in checks if c.metric in ("rise_time", "overshoot", "damping", "settling_time",
                                               "steady_state_error")]
    assert len({c.signal for c in steps}) == 1 and len(steps) >= 2
    scen = lab6["rubric"].scenarios[0]
    assert scen.name == "pitch step"
    assert len(calls) == len(scen.theta_ref.edges(scen.duration))
    _close(fig)


def test_a_check_skipped_by_requires_is_grey_and_not_scored_not_failed(lab5):
    fig, checks, _ = _figure(lab5, "dave_wrong_fe", "square wave")
    pwm = next(c for c in checks if c.metric == "pwm_limits")
    assert pwm.message.startswith(NOT_SCORED) and pwm.measured == 0.0  # inside the limits
    ax = _axes_by_ylabel(fig, "PWM")
    mine = [s for s in _labels(ax) + _texts(fig) if pwm.name in s or "[0, 100]" in s]
    assert mine and all("not scored" in s and "FAILED" not in s for s in mine)
    from matplotlib.colors import to_rgba

    band = next(coll for coll in ax.collections if pwm.name in str(coll.get_label()))
    assert tuple(band.get_facecolor()[0][:3]) == pytest.approx(to_rgba(STATUS_COLOR["not scored"])[:3])
    assert band.get_alpha() >= 0.25 and band.get_linewidth()[0] > 0  # visible, with an edge
    _close(fig)


def test_a_force_check_is_drawn_against_the_rubrics_bound(lab5):
    fig, checks, traj = _figure(lab5, "dave_wrong_fe", "hold level")
    force = next(c for c in checks if c.metric == "equilibrium_force")
    ax = _axes_by_ylabel(fig, "F − F_e")
    (bar,) = [e for e in ax.containers if force.name in str(e.get_label())]
    (seg,) = bar.lines[2][0].get_segments()  # the instant t = 0, with the allowed ±bound
    assert seg[0][0] == pytest.approx(0.0)
    assert sorted([seg[0][1], seg[1][1]]) == pytest.approx([-force.bound, force.bound])
    assert any(f"{force.measured:.3g} N" in s for s in _texts(fig))
    # The number written, by hand: F = k_m(u_l + u_r) at t = 0 against the closed form
    # F_e = (m1 l1 − m2 l2) g cos θ / (l1 cos φ) of the scenario's plant.
    (scen,) = [s for s in lab5["rubric"].scenarios if s.name == "hold level"]
    p, k = scen.plant, int(np.argmin(np.abs(traj.t - 0.0)))
    phi, theta = traj.x[k, 0], traj.x[k, 1]
    F_e = (p.m1 * p.l1 - p.m2 * p.l2) * p.g * np.cos(theta) / (p.l1 * np.cos(phi))
    by_hand = abs(p.km * (traj.commands[k, 0] + traj.commands[k, 1]) - F_e)
    assert force.measured == pytest.approx(by_hand, rel=1e-12)
    assert any(f"|F − F_e| {by_hand:.3g} N" in s for s in _texts(fig))
    _close(fig)


def test_every_text_is_at_least_9_pt_and_every_legend_is_off_the_data(lab5, lab6):
    from matplotlib.text import Text

    cases = [(lab6, "carol_saturates", "pitch step"), (lab6, "erin_raises", "yaw step"),
             (lab6, "frank_syntax", "pitch step"), (lab5, "dave_wrong_fe", "square wave"),
             (lab5, "dave_wrong_fe", "hold level")]
    for graded, student, scenario in cases:
        fig, _, _ = _figure(graded, student, scenario)
        texts = [t for t in fig.findobj(Text) if t.get_text().strip() and t.get_visible()]
        assert texts
        small = [(t.get_text(), t.get_fontsize()) for t in texts if t.get_fontsize() < 9]
        assert not small, (student, scenario, small)
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            box, leg = ax.get_window_extent(renderer), ax.get_legend()
            assert leg is not None
            lb = leg.get_window_extent(renderer)
            assert lb.x0 >= box.x1 or lb.x1 <= box.x0 or lb.y0 >= box.y1 or lb.y1 <= box.y0, \
                (student, scenario, lb, box)
            assert lb.x1 <= fig.bbox.x1 + 1 and lb.y0 >= fig.bbox.y0 - 1  # and inside the picture
        _close(fig)


def test_the_exception_time_is_marked_where_the_flight_stopped(lab6):
    fig, checks, traj = _figure(lab6, "erin_raises", "yaw step")
    stopped = traj.t[-1] + traj.ts  # the first loop period that was not flown
    assert stopped == pytest.approx(float(re.search(r"t = ([0-9.]+) s", lab6["erin_raises"][0].message)[1]))
    for ax in fig.axes:
        (line,) = _vertical_lines(ax)
        assert line.get_xdata()[0] == pytest.approx(stopped)
    assert any(s.startswith("exception at t = ") for s in _labels(fig.axes[0]))
    assert checks and all(c.message.startswith(NOT_SCORED) for c in checks)
    assert all("FAILED" not in s for s in _texts(fig))
    _close(fig)


def test_a_syntax_error_gets_a_text_card_and_no_empty_axes(lab6):
    fig, _, traj = _figure(lab6, "frank_syntax", "pitch step")
    assert len(traj.t) == 0 and fig.axes == []
    text = " ".join(_texts(fig))
    assert "Nothing flew" in text and "syntax error" in text and "controller.py:2" in text
    _close(fig)


def test_a_check_failed_with_points_says_how_many_and_why(lab6):
    """``requires`` scales a check's credit: dave_wrong_fe's roll on Lab 6 stayed 23.9° ≤ 40°
    and earned 8.69 of 10 (× 87 %, the credit of 'yaw rise time'), recorded as not passed. The
    picture read "largest |φ| 23.9° ≤ 40°: FAILED", which a student can only dispute: it must
    say the points and that the check's own bound held. A rise time past its bound with
    ``partial`` earns points too, and says it is partial credit."""
    result, trajs = lab6["alice_good"]
    roll = next(c for c in result.checks if c.metric == "angle_bound")
    rise = next(c for c in result.checks if c.metric == "rise_time" and c.scenario == "yaw step")
    scaled = replace(roll, score=8.687389, passed=False,
                     message=f"{roll.message}; × 87 %, the credit of 'yaw rise time'")
    partial = replace(rise, score=13.03, passed=False, bound=0.9,
                      message="rise time 0.999 s > 0.9 s; partial credit 87 %")
    fig = scenario_figure(trajs["yaw step"], [scaled, partial], "t")
    fig.canvas.draw()
    texts = " ".join(_texts(fig)).replace("\n", " ")
    assert re.search(r"≤ 40°: FAILED, 8\.69 of 10 points \(its own bound held; scaled by the "
                     r"credit of a check it requires\)", texts), texts
    assert re.search(r"> 0\.9 s: FAILED, 13 of 15 points \(partial credit\)", texts), texts
    _close(fig)


def test_a_response_that_never_moved_got_to_0_percent_not_minus_0(lab6):
    """A downward step (the head held at 40° and commanded to 30°) that never moves got to
    0.0 / −10 = −0.0 of it, which the note printed as "got to -0 % of the step"."""
    result, trajs = lab6["alice_good"]
    traj = trajs["pitch step"]
    x = traj.x.copy()
    x[:, 1] = np.radians(40.0)  # θ, all along
    stuck = replace(traj, x=x)
    rise = next(c for c in result.checks if c.scenario == "pitch step" and c.metric == "rise_time")
    rise = replace(rise, score=0.0, passed=False, measured=None, message="rise time not measured")
    fig = scenario_figure(stuck, [rise], "t")
    texts = " ".join(_texts(fig)).replace("\n", " ")
    assert "got to 0 % of the step" in texts and "-0" not in texts, texts
    _close(fig)


@pytest.mark.parametrize("huge", [1.7e308, 1e300, float("inf")])
def test_absurd_commands_still_get_their_picture_with_the_excursion_written(lab5, lab6, huge):
    """A student may return any finite float (tests/hostile/huge_pwm returns 1.7e308): the
    grader scores it, and its picture must not be what ends that student's grade (matplotlib
    cannot scale an axis to 1e308; it raised LinAlgError and the student became
    'infrastructure')."""
    for graded, student, scenario in ((lab6, "carol_saturates", "pitch step"),
                                      (lab5, "dave_wrong_fe", "square wave")):
        result, trajs = graded[student]
        traj = trajs[scenario]
        cmd = traj.commands.copy()
        cmd[len(cmd) // 2:] = huge
        wild = replace(traj, u_cmd=cmd)
        checks = [c for c in result.checks if c.scenario == scenario and c.visibility != "hidden"]
        fig = scenario_figure(wild, checks, "huge", verdict=result.verdict, message=result.message)
        fig.canvas.draw()
        for ax in fig.axes:
            lo, hi = ax.get_ylim()
            assert np.isfinite([lo, hi]).all() and hi - lo < 1e15, (ax.get_ylabel(), lo, hi)
        if np.isfinite(huge):
            assert any(f"{huge - 100:.3g} PWM" in s for s in _texts(fig)), _texts(fig)
        _close(fig)
        assert scenario_png(wild, checks, "huge")[:8] == b"\x89PNG\r\n\x1a\n"


def test_png_bytes_are_deterministic(lab6):
    result, trajs = lab6["erin_raises"]
    checks = [c for c in result.checks if c.scenario == "yaw step"]
    a = scenario_png(trajs["yaw step"], checks, "erin: yaw step", verdict=result.verdict)
    b = scenario_png(trajs["yaw step"], checks, "erin: yaw step", verdict=result.verdict)
    assert a == b and a[:8] == b"\x89PNG\r\n\x1a\n"


# summary.md --------------------------------------------------------------------------------------

def _row(summary: str, scenario: str, check: str) -> list[str]:
    (line,) = [ln for ln in summary.splitlines() if ln.startswith(f"| {scenario} | {check} |")]
    return [cell.strip() for cell in line.strip("|").split("|")]


def test_summary_says_not_scored_beside_a_value_inside_the_bound(lab5):
    result, _ = lab5["dave_wrong_fe"]
    summary = summary_markdown(result, {})
    pwm = next(c for c in result.checks if c.metric == "pwm_limits")
    cells = _row(summary, "square wave", pwm.name)
    assert cells[2] == "not scored" and "failed" not in cells[2]
    assert cells[3] == "0 PWM"


def test_summary_gives_measured_and_bound_with_their_units(lab6):
    from wblab.grade.rubric import METRICS

    result, _ = lab6["carol_saturates"]
    summary = summary_markdown(result, {})
    defs = {c.name: c for c in lab6["rubric"].checks}
    seen = set()
    for c in result.checks:
        if c.visibility == "hidden" or c.measured is None or c.bound is None:
            continue
        unit = METRICS[c.metric][1]
        measured, bound = _row(summary, c.scenario, c.name)[3:5]
        assert measured.startswith(f"{c.measured:.4g}"), (c.name, measured)
        op = "≤" if defs[c.name].comparison == "max" else "≥"
        assert bound == f"{op} {defs[c.name].bound:g}" + ("°" if unit == "°" else f" {unit}" if unit else "")
        assert measured.endswith(unit), (c.name, measured)
        seen.add(unit)
    assert {"s", "%", "°", ""} <= seen  # rise/settling, overshoot, angles, and ζ (a pure number)
    pwm = next(c for c in result.checks if c.metric == "pwm_limits")
    assert _row(summary, "pitch step", pwm.name)[3].endswith(" PWM")


def test_square_wave_messages_name_the_edge_they_measured(lab5, lab6):
    result, _ = lab5["dave_wrong_fe"]
    scen = next(s for s in lab5["rubric"].scenarios if s.name == "square wave")
    edges = [e[0] for e in scen.theta_ref.edges(scen.duration)]
    assert len(edges) > 1
    step_checks = [c for c in result.checks if c.scenario == "square wave" and c.edge_time is not None]
    assert {c.metric for c in step_checks} >= {"rise_time", "settling_time", "steady_state_error"}
    for c in step_checks:
        assert c.edge_time in edges
        assert f"on the edge at {c.edge_time:.2f} s" in c.message
        assert f"on the edge at {c.edge_time:.2f} s" in summary_markdown(result, {})
    one_step, _ = lab6["alice_good"]  # a single step: nothing to tell apart, messages stay short
    assert all("on the edge" not in c.message for c in one_step.checks)


# End to end --------------------------------------------------------------------------------------

def test_report_dir_through_the_cli_on_the_bundled_class(tmp_path):
    import matplotlib.image as mpimg

    cls = tmp_path / "class"
    names = ["alice_good", "carol_saturates", "erin_raises", "frank_syntax"]
    for n in names:
        shutil.copytree(ROOT / "submissions" / n, cls / n)
    rep = tmp_path / "rep"
    grade_ok(cls, "--rubric", "lab6", "--report-dir", rep, "--results-dir", tmp_path / "res")
    heights = {}
    for n in names:
        pngs = sorted((rep / n).glob("*.png"))
        assert len(pngs) == 2, n
        heights[n] = [mpimg.imread(p).shape[0] for p in pngs]
    # frank's scenarios are text cards, lower than any plotted scenario of the others
    assert max(heights["frank_syntax"]) < min(min(h) for k, h in heights.items() if k != "frank_syntax")
    frank = (rep / "frank_syntax" / "summary.md").read_text(encoding="utf-8")
    assert "**failed**" not in frank and "| not scored |" in frank
    carol = (rep / "carol_saturates" / "summary.md").read_text(encoding="utf-8")
    assert re.search(r"\| PWM within limits \(pitch\) \| \*\*failed\*\* \| [0-9.]+ PWM \|", carol)
    erin = (rep / "erin_raises" / "summary.md").read_text(encoding="utf-8")
    assert re.search(r"\| yaw step \| yaw rise time \| not scored \| — \| ≤ 2 s \|", erin)
    assert "yaw steady-state error | hidden" in erin  # hidden stays hidden


def test_write_student_report_keeps_its_contract(lab6, tmp_path):
    from wblab.grade.reports.student_report import png_names, scenario_order, student_dir

    result, trajs = lab6["alice_good"]
    folder = write_student_report(tmp_path, result, trajs)
    assert folder == student_dir(tmp_path, result.id)
    order = scenario_order(result, trajs)
    assert order == list(dict.fromkeys(c.scenario for c in result.checks))
    assert sorted(p.name for p in folder.glob("*.png")) == sorted(png_names(order).values())
    staff = summary_markdown(replace(result), {}, show_hidden=True)
    student = summary_markdown(result, {})
    hidden = [c for c in result.checks if c.visibility == "hidden"]
    assert hidden and all(c.message not in student and c.message in staff for c in hidden)
