"""The picture of one graded scenario (``--report-dir``): every scored signal, each visible
check's bound drawn where it applies, and its measured value and result written at the point it
was measured, so a student sees *why* a check passed or failed.

Panels, top to bottom: each angle a check is scored on (θ, ψ, φ in degrees, with its
reference), then **PWM** (both motors' commands before clipping, as ``pwm_limits`` judges them,
with the limits 0 and 100) when a PWM check (``pwm_limits``, ``saturation_fraction``,
``finite``) is scored, then **force** (F = k_m(u_l + u_r) against F_e(θ, φ)) when an
``equilibrium_force`` check is.

What each metric draws (the numbers come from the grader's own code, :mod:`wblab.metrics` and
:mod:`wblab.grade.checks`, on the edge the check measured, so what is drawn is what was graded):

* ``rise_time``: the 10 % and 90 % crossings (``StepMetrics.rise_start``/``rise_end``) marked on
  the trace, the 90 % arrival line y0 + 0.9·Δ, and the span [10 % crossing, + bound] the 90 %
  crossing had to fall in; a step that never got there has its peak marked with how far it got.
* ``overshoot`` / ``damping``: the band from r to r + bound %·Δ (overshoot) and the peak, with
  its % and ζ.
* ``settling_time``: the ±2 % band around r, the deadline edge + bound, and the entry point.
* ``steady_state_error``: the hold it is averaged over and the final value.
* ``angle_bound``: the band ±bound and the largest |angle|; ``tracking_rms``: its window.
* ``equilibrium_force``: the band F_e ± bound over the samples judged, and the worst one.
* ``pwm_limits``: the band [0, 100] and the worst excursion.

Bands are shaded (alpha 0.3) with an edge. A check skipped by ``requires`` or by a stopped
scenario (its message starts with :data:`~wblab.grade.results.NOT_SCORED`) is drawn grey and
labelled "not scored", never "FAILED"; one that failed with points says how many and why
(:func:`~wblab.grade.reports.check_text.result_text`). A flight that stopped early (an exception, a timeout, …)
gets a vertical line at the time it stopped, with why; a scenario in which nothing flew (a
syntax error) gets a text card with the verdict and message instead of an empty axis. Every
font is at least 9 pt at the saved 100 dpi, and the legends sit to the right of the axes, off
the data.
"""

from __future__ import annotations

import io
import re
import textwrap

import numpy as np

from wblab.grade.reports.check_text import comparison_text, result_text, short_number, status_label
from wblab.grade.reports.sanitize import clean_text, finite_or_none
from wblab.grade.results import CheckResult
from wblab.metrics import RISE_LIMITS
from wblab.params import PWM_MAX
from wblab.trajectory import ANGLE_SYMBOLS, Trajectory

ANGLE_SIGNALS = ("theta", "psi", "phi")
PWM_METRICS = ("pwm_limits", "saturation_fraction", "finite")
PWM_LIMITS = (0.0, PWM_MAX)  # what pwm_limits judges (Appendix B)
FONT = 10  # pt; the smallest text is FONT - 1, still ≥ 9 at the saved dpi
BAND_ALPHA = 0.3
STATUS_COLOR = {"passed": "tab:green", "FAILED": "tab:red", "not scored": "0.45"}
# A student may return any finite float (1.7e308 PWM is finite): matplotlib cannot scale an axis
# to such numbers (its transforms overflow and it raises LinAlgError), so what is *drawn* is
# clipped to ±DISPLAY_LIMIT; every number *written* is the grader's, unclipped.
DISPLAY_LIMIT = 1e9
_STOP_WORDS = {"exception": "exception", "timeout": "timeout", "memory": "memory limit",
               "bad_output": "bad output", "killed": "killed", "diverged": "diverged"}


def _mpl(text: object, limit: int = 80) -> str:
    """Text for matplotlib: cleaned, ``$`` escaped (it would start mathtext, which a malformed
    formula turns into an exception), never starting with ``_`` (the legend drops such labels)."""
    s = clean_text(text, limit).replace("$", r"\$")
    return " " + s if s.startswith("_") else s


def _shown(values):
    """``values`` as they can be drawn: finite ones clipped to ±:data:`DISPLAY_LIMIT`, the rest
    NaN (not drawn)."""
    a = np.asarray(values, dtype=float)
    return np.where(np.isfinite(a), np.clip(a, -DISPLAY_LIMIT, DISPLAY_LIMIT), np.nan)


def _clipped_note(values) -> str:
    """" (drawn clipped at ±1e+09)" when some finite value of ``values`` is beyond the limit."""
    a = np.asarray(values, dtype=float)
    return (f" (drawn clipped at ±{DISPLAY_LIMIT:g})"
            if np.any(np.isfinite(a) & (np.abs(a) > DISPLAY_LIMIT)) else "")


def _wrap(text: str, width: int = 46) -> str:
    return "\n".join(textwrap.wrap(text, width)) or text


class _Context:
    """What the pictures need besides the samples: the scenario and checks as graded (from the
    engine's trajectory meta) and where the flight stopped."""

    def __init__(self, traj: Trajectory, verdict: str, message: str):
        meta = traj.meta or {}
        self.spec = meta.get("scenario_spec")
        self.defs = {c.name: c for c in meta.get("checks", ())}
        self.ended = meta.get("ended")
        self.kind = meta.get("ended_kind") or (verdict if verdict not in ("", "ok") else None)
        self.stopped_at = finite_or_none(meta.get("stopped_at"))
        if self.ended is None and verdict not in ("", "ok") and "scenario_spec" not in meta:
            self.ended = message  # a trajectory built without the engine's meta
        self.plant = getattr(self.spec, "plant", None)
        # edge_metrics of a check's edges by (signal, rubric edge): several step checks on one
        # signal (rise, overshoot, settling) measure the same edges, computed once per picture
        self.edge_metrics: dict = {}


# Step metrics of the edge a check measured ------------------------------------------------------

def _step_of(c: CheckResult, ctx: _Context, traj: Trajectory):
    """The StepMetrics of the edge ``c`` measured (None if there is none), as the grader's own
    :func:`wblab.grade.checks.edge_steps` reads it when the scenario is known (each signal's edges
    measured once per picture); else from the reference samples (the window ending where the
    reference next jumps, as edge_metrics ends it)."""
    from wblab.errors import WblabError

    edge = finite_or_none(c.edge_time)
    if edge is None:
        return None
    d = ctx.defs.get(c.name)
    if ctx.spec is not None and d is not None and ctx.spec.reference(c.signal) is not None:
        from wblab.grade.checks import as_graded, check_edges
        from wblab.metrics import edge_metrics

        key = (d.signal, d.edge)
        if key not in ctx.edge_metrics:
            try:  # what checks.edge_steps measures, before as_graded
                ctx.edge_metrics[key] = edge_metrics(traj.t, traj.angle(d.signal),
                                                     edges=check_edges(d, ctx.spec))
            except (WblabError, IndexError):
                ctx.edge_metrics[key] = []
        for m in ctx.edge_metrics[key]:
            if abs(m.step_time - edge) < 1e-9:
                return as_graded(d, m)
        return None
    from wblab.grade.checks import as_graded
    from wblab.metrics import step_metrics

    t, r_col = traj.t, traj.reference(c.signal)
    if r_col is None or len(t) < 2:
        return None
    k = int(np.searchsorted(t, edge + 1e-9))
    if k >= len(t) or not np.isfinite(r_col[k]):
        return None
    later = np.nonzero(np.abs(r_col[k:] - r_col[k]) > 1e-12)[0]
    end = float(t[k + later[0]]) if later.size else None
    try:
        m = step_metrics(t, traj.angle(c.signal), float(r_col[k]), t_step=edge, t_end=end)
    except WblabError:  # unusable samples: draw no marks, never crash
        return None
    return as_graded(c, m)


# Drawing one check -------------------------------------------------------------------------------

class _Axes:
    """One panel and the notes to write on it: placed once everything is drawn (the limits are
    known then), inside the axes, away from the point they describe and from each other."""

    def __init__(self, ax, t_span: tuple[float, float]):
        self.ax, self.t_span, self.notes = ax, t_span, []
        self.t, self.y = np.zeros(0), np.zeros(0)
        self.focus: list[float] = []  # y values the panel's scale must show, if any

    def note(self, x: float, y: float, text: str, color: str) -> None:
        """Mark the point (x, y) and write ``text`` beside it, in ``color``."""
        y = float(_shown(y))  # an absurd value is marked at the edge of what is drawn
        self.ax.plot([x], [y], "o", ms=8, mfc="none", mec=color, mew=2, zorder=5)
        self.notes.append((x, y, text, color))

    def place_notes(self) -> None:
        """Write the notes inside the axes, each beside its point in x and in the row (of
        five) that covers the fewest curve samples, is not another note's, and is not on top of
        its own point."""
        ax = self.ax
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        sx, sy = max(x1 - x0, 1e-12), max(y1 - y0, 1e-12)
        curves = [np.asarray(ln.get_xydata(), dtype=float) for ln in ax.get_lines()
                  if len(ln.get_xdata()) > 2]
        pts = np.concatenate(curves) if curves else np.zeros((0, 2))
        pts = pts[np.isfinite(pts).all(axis=1)]
        px, py = (pts[:, 0] - x0) / sx, (pts[:, 1] - y0) / sy
        rows = (0.9, 0.7, 0.5, 0.3, 0.1)
        taken: list[tuple[float, float]] = []  # (row, x) of the notes written so far
        for x, y, text, color in self.notes:
            fx = (x - x0) / sx
            fy = (y - y0) / sy if np.isfinite(y) else 0.5
            right = fx < 0.6
            tx = min(max(fx + (0.04 if right else -0.04), 0.01), 0.99)
            lo, hi = (tx, tx + 0.35) if right else (tx - 0.35, tx)  # about a note's width

            def cost(r: float) -> float:
                covered = np.count_nonzero((px >= lo) & (px <= hi) & (np.abs(py - r) < 0.09))
                clash = any(r == rr and abs(tx - xx) < 0.4 for rr, xx in taken)
                return covered / max(len(px), 1) + 10.0 * clash + 5.0 * (abs(r - fy) < 0.2)

            ty = min(rows, key=cost)
            taken.append((ty, tx))
            ann = ax.annotate(_wrap(text, 40), (x, y), xytext=(tx, ty), textcoords="axes fraction",
                              ha="left" if right else "right", va="center", fontsize=FONT - 1,
                              color=color, zorder=6,
                              bbox=dict(boxstyle="round,pad=0.25", fc="white", ec=color, alpha=0.9),
                              arrowprops=dict(arrowstyle="-", color=color, lw=1))
            ann.set_in_layout(False)  # the layout makes room for legends, not for notes inside


def _band(ax, x, lo, hi, color, label):
    return ax.fill_between(x, lo, hi, color=color, alpha=BAND_ALPHA, ec=color, lw=1.2, label=label)


def _draw_step_check(pa: _Axes, c: CheckResult, m, color: str, head: str) -> bool:
    """Draw a step metric's marks from ``m``, the StepMetrics (rad) of the edge it measured."""
    ax = pa.ax
    if m is None or not np.isfinite(m.step) or m.step == 0:
        return False
    k = np.degrees
    y0, r, step = k(m.y0), k(m.r), k(m.step)
    te = m.step_time
    end = m.window_end if m.window_end is not None else te
    bound, measured = finite_or_none(c.bound), finite_or_none(c.measured)
    lo, hi = RISE_LIMITS
    if c.metric == "rise_time":
        y90 = y0 + hi * step
        span = f", to be crossed within {short_number(bound)} s of 10 % (shaded)" if bound is not None else ""
        ax.hlines(y90, te, end, colors=color, linestyles="--", lw=1.2,
                  label=_wrap(f"{head}; the 90 % line {short_number(y90)}°{span}"))
        if m.rise_start is not None:
            t10 = te + m.rise_start
            ax.plot([t10], [y0 + lo * step], "^", color=color, ms=8, zorder=5)
            if bound is not None:
                ax.axvspan(t10, t10 + bound, color=color, alpha=BAND_ALPHA * 0.5, ec=color, lw=1)
        if m.rise_end is not None:
            txt = (f"rise time (10 %→90 %) {short_number(measured)} s{comparison_text(c)}" if measured is not None
                   else "reached 90 %")
            pa.note(te + m.rise_end, y90, f"{txt}: {result_text(c)}", color)
        elif m.peak is not None:
            got = 100 * (m.peak - m.y0) / m.step
            pa.note(te + m.peak_time, k(m.peak),
                    f"rise time: got to {short_number(got)} % of the step, needs 90 %: {result_text(c)}", color)
        return True
    if c.metric in ("overshoot", "damping"):
        if c.metric == "overshoot" and bound is not None:
            _band(ax, [te, end], r, r + bound / 100.0 * step, color,
                  _wrap(f"{head}; allowed: up to {short_number(bound)} % past r"))
        else:
            ax.plot([], [], "o", mfc="none", mec=color, label=_wrap(head))
        if m.peak is not None and m.overshoot_pct is not None:
            what = (f"overshoot {short_number(m.overshoot_pct)} %{comparison_text(c)}" if c.metric == "overshoot" else
                    f"ζ {'≥ 1' if m.zeta_bound else short_number(m.zeta) if m.zeta is not None else 'none'}"
                    f"{comparison_text(c)} (from the overshoot, {short_number(m.overshoot_pct)} %)")
            pa.note(te + m.peak_time, k(m.peak), f"{what}: {result_text(c)}", color)
        elif m.peak is not None:  # never arrived: nothing to measure, said where it stalled
            why = clean_text(m.notes[0], 60) if m.notes else "not reached"
            pa.note(te + m.peak_time, k(m.peak),
                    f"{'overshoot' if c.metric == 'overshoot' else 'ζ'} not measured: {why}: "
                    f"{result_text(c)}", color)
        return True
    if c.metric == "settling_time":
        band = m.settle_band * abs(step)
        _band(ax, [te, end], r - band, r + band, color,
              _wrap(f"{head}; ±{100 * m.settle_band:g} % band"
                    + (f", inside by t = {short_number(te + bound)} s" if bound is not None else "")))
        if bound is not None:
            ax.axvline(te + bound, color=color, ls="-.", lw=1.2)
        if m.settling_time is not None:
            x = te + m.settling_time
            y = float(np.interp(x, pa.t, k(pa.y))) if pa.t.size else r
            pa.note(x, y, f"in the band from t = {short_number(x)} s: settling time "
                          f"{short_number(m.settling_time)} s{comparison_text(c)}: {result_text(c)}", color)
        else:
            pa.note(end, float(np.interp(end, pa.t, k(pa.y))) if pa.y.size else r,
                    f"not settled by {short_number(end)} s: {result_text(c)}", color)
        return True
    if c.metric == "steady_state_error" and m.hold is not None and m.final_value is not None:
        ax.axvspan(end - m.hold, end, color=color, alpha=BAND_ALPHA, ec=color, lw=1.2,
                   label=_wrap(f"{head}; averaged over this hold"))
        err = f"{short_number(measured)}°" if measured is not None else "not measured"
        pa.note(end - m.hold / 2, k(m.final_value),
                f"steady-state error {err}{comparison_text(c)}: {result_text(c)}", color)
        return True
    return False


def _draw_angle_check(pa: _Axes, c: CheckResult, ctx: _Context, traj: Trajectory, color: str,
                      head: str) -> bool:
    """``angle_bound`` and ``tracking_rms`` over the check's own window."""
    ax, t = pa.ax, traj.t
    bound, measured = finite_or_none(c.bound), finite_or_none(c.measured)
    d = ctx.defs.get(c.name)
    if d is not None and len(t):
        from wblab.grade.checks import window_mask

        mask = window_mask(traj, d)
    else:
        mask = np.ones(len(t), dtype=bool)
    if c.metric == "angle_bound" and bound is not None:
        tw = t[mask] if mask.any() else np.array(pa.t_span)
        _band(ax, [tw[0], tw[-1]], -bound, bound, color, _wrap(f"{head}; allowed |{ANGLE_SYMBOLS[c.signal]}| ≤ {short_number(bound)}°"))
        y = np.degrees(traj.angle(c.signal))[mask] if len(t) else np.zeros(0)
        ok = np.isfinite(y)
        if ok.any():
            j = int(np.argmax(np.where(ok, np.abs(y), -np.inf)))
            val = f"{short_number(measured)}°" if measured is not None else f"{short_number(abs(y[j]))}°"
            pa.note(float(t[mask][j]), float(y[j]), f"largest |{ANGLE_SYMBOLS[c.signal]}| {val}{comparison_text(c)}: "
                                                   f"{result_text(c)}", color)
        return True
    if c.metric == "tracking_rms" and mask.any():
        ax.axvspan(t[mask][0], t[mask][-1], color=color, alpha=BAND_ALPHA * 0.5, ec=color, lw=1.2,
                   label=_wrap(f"{head}; RMS over this window"))
        val = f"{short_number(measured)}°" if measured is not None else "not measured"
        y = np.degrees(traj.angle(c.signal))[mask]
        pa.note(float(t[mask][len(y) // 2]), float(y[len(y) // 2]),
                f"tracking RMS {val}{comparison_text(c)}: {result_text(c)}", color)
        return True
    return False


def _draw_pwm_check(pa: _Axes, c: CheckResult, traj: Trajectory, color: str, head: str) -> bool:
    """``pwm_limits`` (the band [0, 100] and the worst excursion), ``saturation_fraction`` and
    ``finite`` on the PWM panel."""
    from wblab.grade.checks import PWM_RANGE

    ax, t = pa.ax, traj.t
    cmd = traj.commands
    if c.metric == "pwm_limits":
        _band(ax, pa.t_span, *PWM_LIMITS, color, _wrap(f"{head}; allowed {PWM_RANGE} PWM"))
        if len(t) and np.isfinite(cmd).any():
            over = np.maximum(cmd - PWM_LIMITS[1], PWM_LIMITS[0] - cmd)
            over = np.where(np.isfinite(over), over, -np.inf)
            j, side = np.unravel_index(int(np.argmax(over)), over.shape)
            worst = max(0.0, float(over[j, side]))
            txt = (f"left {PWM_RANGE} by {short_number(worst)} PWM" if worst > 0 else f"within {PWM_RANGE}")
            pa.note(float(t[j]), float(cmd[j, side]), f"{txt}: {result_text(c)}", color)
        return True
    if c.metric in ("saturation_fraction", "finite"):
        ax.plot([], [], "s", color=color, label=_wrap(head))
        if c.metric == "saturation_fraction" and len(t):
            val = finite_or_none(c.measured)
            frac = (f"saturated {short_number(100 * val)} % of the time{comparison_text(c)}" if val is not None
                    else "not measured")
            pa.note(float(t[len(t) // 2]), float(np.clip(cmd[len(t) // 2, 0], -10, 110)),
                    f"{frac}: {result_text(c)}", color)
        return True
    return False


def _force_error(traj: Trajectory, check, plant) -> tuple[np.ndarray, np.ndarray]:
    """(mask, F − F_e) of a force check, by the grader's :func:`~wblab.grade.checks.force_samples`."""
    from wblab.grade.checks import force_samples

    mask, F, F_e = force_samples(traj, check, plant)
    return mask, F - F_e


def _draw_force_check(pa: _Axes, c: CheckResult, ctx: _Context, traj: Trajectory, color: str,
                      head: str) -> bool:
    """``equilibrium_force``: the band ±bound over the samples judged, and the worst one."""
    d = ctx.defs.get(c.name)
    bound = finite_or_none(c.bound)
    if d is None or ctx.plant is None or not len(traj.t) or bound is None:
        return False
    mask, err = _force_error(traj, d, ctx.plant)
    tw = traj.t[mask]
    if tw.size == 1:
        pa.ax.errorbar(tw, [0.0], yerr=bound, fmt="none", ecolor=color, elinewidth=4, capsize=10,
                       label=_wrap(f"{head}; allowed ±{short_number(bound)} N at t = {short_number(tw[0])} s"))
    else:
        _band(pa.ax, tw, -bound, bound, color, _wrap(f"{head}; allowed ±{short_number(bound)} N"))
    ok = np.isfinite(err)
    if ok.any():
        j = int(np.argmax(np.where(ok, np.abs(err), -np.inf)))
        pa.note(float(tw[j]), float(err[j]),
                f"|F − F_e| {short_number(abs(err[j]))} N{comparison_text(c)}: {result_text(c)}", color)
        # The scale of the judged samples: a bound of 0.05 N drowns under the steps' spikes.
        shown = _shown(err[ok])
        pa.focus += [float(np.min(shown)), float(np.max(shown)), -2 * bound, 2 * bound]
    return True


def _edge_of(c: CheckResult, ctx: _Context) -> str:
    """" (edge at 50 s)" when the reference has several edges (a square wave), else ""."""
    from wblab.grade.checks import several_edges

    edge = finite_or_none(c.edge_time)
    if (edge is None or ctx.spec is None or ctx.spec.reference(c.signal) is None
            or not several_edges(ctx.spec, c.signal)):
        return ""
    return f" (edge at {edge:g} s)"


# The figure --------------------------------------------------------------------------------------

def _panels(checks: list[CheckResult]) -> list[str]:
    angles = [s for s in ANGLE_SIGNALS if any(c.signal == s for c in checks)] or ["theta", "psi"]
    extra = (["pwm"] if any(c.metric in PWM_METRICS for c in checks) else []) + \
            (["force"] if any(c.metric == "equilibrium_force" for c in checks) else [])
    return angles + extra


def _panel_of(c: CheckResult, panels: list[str]) -> str:
    if c.metric in PWM_METRICS:
        return "pwm"
    if c.metric == "equilibrium_force":
        return "force"
    return c.signal if c.signal in panels else panels[0]


def _card(plt, traj: Trajectory, checks: list[CheckResult], title: str, ctx: _Context):
    """The figure of a scenario in which nothing flew: what happened, in words."""
    what = (ctx.kind or "the scenario did not run").replace("_", " ")
    why = ctx.ended or "no samples were recorded"
    lines = [f"Nothing flew in this scenario: {what}", ""]
    lines += textwrap.wrap(clean_text(why, 600), 95)[:6]
    if checks:
        names = ", ".join(clean_text(c.name, 40) for c in checks)
        lines += [""] + textwrap.wrap(f"Not scored ({len(checks)} check(s)): {names}", 95)[:4]
    height = 1.3 + 0.24 * len(lines)  # inches: the card's text and the title, no blank canvas
    fig = plt.figure(figsize=(11, height))
    fig.text(0.03, 1 - 0.3 / height, _mpl(title, 120), fontsize=FONT + 3, weight="bold", va="top")
    fig.text(0.03, 1 - 0.85 / height, "\n".join(_mpl(s, 200) for s in lines), fontsize=FONT + 1, va="top",
             family="monospace", bbox=dict(boxstyle="round,pad=0.6", fc="0.96", ec="0.6"))
    return fig


def scenario_figure(traj: Trajectory, checks: list[CheckResult], title: str, *,
                    verdict: str = "", message: str = ""):
    """The matplotlib Figure of one scenario (see the module docstring for what it draws).

    Parameters
    ----------
    traj : Trajectory
        What was flown; the engine's meta (``scenario_spec``, ``checks``, ``ended``,
        ``ended_kind``, ``stopped_at``) lets the picture use the grader's own windows, edges and
        plant. Without it (a trajectory built by hand) edges come from the reference samples,
        and the force panel draws no band.
    checks : list of CheckResult
        The checks to draw (hidden ones already left out by the caller).
    title : str
        The figure's title (cleaned here).
    verdict, message : str
        The student's verdict and message: why the flight stopped when the meta does not say.

    Returns
    -------
    matplotlib.figure.Figure
        Close it (``plt.close``) or render it with :func:`scenario_png`.
    """
    from wblab.viz.plots import file_pyplot

    plt = file_pyplot()
    ctx = _Context(traj, verdict, message)
    t = np.asarray(traj.t, dtype=float)
    if len(t) == 0:
        return _card(plt, traj, checks, title, ctx)
    panels = _panels(checks)
    fig, axes = plt.subplots(len(panels), 1, figsize=(12, 1.4 + 2.9 * len(panels)), sharex=True,
                             squeeze=False, layout="constrained")
    duration = getattr(ctx.spec, "duration", None)
    t_span = (float(t[0]), float(max(t[-1], duration or t[-1])))
    pas = {}
    for ax, name in zip(axes[:, 0], panels):
        pa = pas[name] = _Axes(ax, t_span)
        pa.t = t
        if name in ANGLE_SIGNALS:
            pa.y = traj.angle(name)
            deg = np.degrees(pa.y)
            ax.plot(t, _shown(deg), color="tab:blue", lw=1.8,
                    label=f"{ANGLE_SYMBOLS[name]} ({name}){_clipped_note(deg)}")
            ref = traj.reference(name)
            if ref is not None:
                ax.plot(t, np.degrees(ref), "--", color="black", lw=1,
                        label=f"{ANGLE_SYMBOLS[name]} reference")
            ax.set_ylabel(f"{ANGLE_SYMBOLS[name]} (deg)", fontsize=FONT)
        elif name == "pwm":
            cmd = traj.commands
            ax.plot(t, _shown(cmd[:, 0]), color="tab:blue", lw=1.4,
                    label=f"u_l (commanded){_clipped_note(cmd[:, 0])}")
            ax.plot(t, _shown(cmd[:, 1]), color="tab:orange", lw=1.4,
                    label=f"u_r (commanded){_clipped_note(cmd[:, 1])}")
            for lim in PWM_LIMITS:
                ax.axhline(lim, color="black", lw=1, ls=":")
            ax.set_ylabel("PWM", fontsize=FONT)
        else:
            ax.set_ylabel("F − F_e (N)", fontsize=FONT)
            force = next((d for d in ctx.defs.values() if d.metric == "equilibrium_force"), None)
            if ctx.plant is not None and force is not None:
                from dataclasses import replace

                whole = replace(force, at=None, window=(float(t[0]), float(t[-1])))
                err = _force_error(traj, whole, ctx.plant)[1]
                ax.plot(t, _shown(err), color="tab:blue", lw=1.4,
                        label=f"F − F_e(θ, φ), F = k_m(u_l + u_r){_clipped_note(err)}")
                ax.axhline(0.0, color="black", lw=1, ls="--")
        ax.grid(True, alpha=0.3)
        ax.tick_params(labelsize=FONT)
        # A little room on the left: marks at t = 0 (an `at = 0` force check) stay whole.
        ax.set_xlim(t_span[0] - 0.015 * (t_span[1] - t_span[0]), t_span[1])
    for c in checks:
        status = status_label(c)
        color = STATUS_COLOR[status]
        head = _mpl(f"{c.name}{_edge_of(c, ctx)}: {status}", 90)
        pa = pas[_panel_of(c, panels)]
        if c.metric in ("rise_time", "overshoot", "damping", "settling_time", "steady_state_error"):
            drawn = pa.y.size > 0 and _draw_step_check(pa, c, _step_of(c, ctx, traj), color, head)
        elif c.metric in ("angle_bound", "tracking_rms"):
            drawn = _draw_angle_check(pa, c, ctx, traj, color, head)
        elif c.metric in PWM_METRICS:
            drawn = _draw_pwm_check(pa, c, traj, color, head)
        else:
            drawn = _draw_force_check(pa, c, ctx, traj, color, head)
        if not drawn:  # still in the legend, with its result
            pa.ax.plot([], [], "s", color=color, label=_wrap(head))
    if ctx.ended:
        x = ctx.stopped_at if ctx.stopped_at is not None else float(t[-1])
        what = _STOP_WORDS.get(ctx.kind or "", "stopped")
        for i, pa in enumerate(pas.values()):
            pa.ax.axvline(x, color="purple", lw=2, label=f"{what} at t = {x:.2f} s: flight stopped"
                          if i == 0 else None)
        top = axes[0, 0]
        # The engine's reason often starts with the time already written here.
        why = re.sub(r"^t = [0-9.]+ s: ", "", clean_text(ctx.ended, 200)).replace("$", r"\$")
        late = x > t_span[0] + 0.6 * (t_span[1] - t_span[0])  # then write it to the left
        label = top.annotate(_wrap(f"{what} at t = {x:.2f} s: {why}", 50), (x, 0.55),
                             xycoords=top.get_xaxis_transform(), xytext=(-8 if late else 8, 0),
                             textcoords="offset points", ha="right" if late else "left",
                             va="top", fontsize=FONT, color="purple",
                             bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="purple"))
        label.set_in_layout(False)
    for pa in pas.values():
        if pa.focus:
            lo, hi = min(pa.focus), max(pa.focus)
            pad = 0.15 * (hi - lo) if hi > lo else 1.0
            pa.ax.set_ylim(lo - pad, hi + pad)
        pa.place_notes()
        pa.ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
                     fontsize=FONT - 1, frameon=True)
    axes[-1, 0].set_xlabel("t (s)", fontsize=FONT)
    draws = getattr(ctx.spec, "noise_realizations", 1)
    if draws > 1:  # the notes' points are this flight's; the grade combined every draw
        title = f"{title} (the first of {draws} noise draws; graded: {ctx.spec.noise_score})"
    fig.suptitle(_mpl(title, 160), fontsize=FONT + 2)
    return fig


def scenario_png(traj: Trajectory, checks: list[CheckResult], title: str, *,
                 verdict: str = "", message: str = "") -> bytes:
    """:func:`scenario_figure` rendered as PNG bytes (Agg: no timestamp, so the same inputs give
    the same bytes)."""
    from wblab.viz.plots import save_figure

    fig = scenario_figure(traj, checks, title, verdict=verdict, message=message)
    buf = io.BytesIO()
    save_figure(fig, buf)
    return buf.getvalue()
