"""``--report-dir``: a folder per student with a picture of each scenario flown and a markdown
summary of the checks, for the student or the TA who reads their grade.

``out_dir/<safe id>/`` holds

* ``<safe scenario>.png``: the response (θ, ψ and/or φ, in degrees) against its reference, with
  each visible check's spec drawn where it applies and its pass/fail in the legend:
  ``rise_time`` → vertical lines at the edge and at edge + bound; ``overshoot`` → a band from
  the commanded value r to r + bound %·(r − y0); ``settling_time`` → the settling band
  (±2 % of the step, :func:`wblab.metrics.step_metrics`' default) around r from edge + bound to
  the next edge; ``angle_bound`` → lines at ±bound (the rubric's degrees). Other metrics appear
  in the legend only. The step's y0 and r come from the same :func:`~wblab.metrics.step_metrics`
  the grader used, so the band drawn is the band graded.
* ``summary.md``: score, verdict and message, a table of the checks (measured, bound, points),
  and the pictures. Checks whose visibility is ``hidden`` are listed as hidden, without their
  result, measured value or bound, and are not drawn (``show_hidden=True`` for a staff copy).

Student ids (folder names) and scenario names become file names through
:func:`~wblab.grade.reports.sanitize.safe_filename`, so nothing is written outside ``out_dir``.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np

from wblab.grade.reports.atomic import atomic_write_bytes, atomic_write_text
from wblab.grade.reports.sanitize import clean_text, finite_or_none, fmt_number, safe_filename
from wblab.grade.results import CheckResult, StudentResult
from wblab.trajectory import Trajectory

ANGLE_SIGNALS = ("theta", "psi", "phi")
_REF_COLUMN = {"theta": 0, "psi": 1}  # Trajectory.ref holds (θ_c, ψ_c); φ has no reference
_SYMBOL = {"theta": "θ", "psi": "ψ", "phi": "φ"}
MAX_CELL = 300


def student_dir(out_dir: Path | str, student_id: str) -> Path:
    """The folder :func:`write_student_report` writes for ``student_id`` (inside ``out_dir``)."""
    return Path(out_dir) / safe_filename(student_id)


def _mpl(text: object, limit: int = 80) -> str:
    """Text for a matplotlib title or legend: cleaned, ``$`` escaped (it would start mathtext,
    which a malformed formula turns into an exception), never starting with ``_`` (which the
    legend would silently drop)."""
    s = clean_text(text, limit).replace("$", r"\$")
    return " " + s if s.startswith("_") else s


def _visible(c: CheckResult, show_hidden: bool) -> bool:
    return show_hidden or c.visibility != "hidden"


def _scenario_order(student: StudentResult, trajectories: dict[str, Trajectory]) -> list[str]:
    """Scenarios in rubric order (first appearance in the checks), then any others by name."""
    order = list(dict.fromkeys(c.scenario for c in student.checks if c.scenario in trajectories))
    return order + sorted(set(trajectories) - set(order))


def png_names(scenarios: list[str]) -> dict[str, str]:
    """Scenario → PNG file name: safe, and distinct even where two names sanitize alike."""
    out, used = {}, set()
    for s in scenarios:
        name, n = safe_filename(s), 0
        while name in used:  # "a b" then "a_b-<hash of a b>"? vanishingly rare, but never overwrite
            n += 1
            name = safe_filename(f"{s}\0{n}")
        used.add(name)
        out[s] = name + ".png"
    return out


# Pictures ---------------------------------------------------------------------------------------

def _edge_step(t: np.ndarray, y: np.ndarray, r_col: np.ndarray, edge: float):
    """(StepMetrics, window end) of the step at ``edge``: the window ends where the reference
    next jumps, as in :func:`wblab.metrics.edge_metrics`."""
    from wblab.errors import WblabError
    from wblab.metrics import step_metrics

    k = int(np.searchsorted(t, edge + 1e-9))
    if k >= len(t):
        return None, None
    r = float(r_col[k])
    later = np.nonzero(np.abs(r_col[k:] - r) > 1e-12)[0]
    end = float(t[k + later[0]]) if later.size else None
    try:
        m = step_metrics(t, y, r, t_step=edge, t_end=end)
    except WblabError:  # unusable samples (e.g. a non-finite reference): draw no band, never crash
        return None, None
    return m, (end if end is not None else float(t[-1]))


def _draw_check(ax, c: CheckResult, t: np.ndarray, y_rad: np.ndarray, r_col: np.ndarray | None) -> bool:
    """Draw ``c``'s spec on ``ax`` (degrees); False when there is nothing to draw for it."""
    color = "tab:green" if c.passed else "tab:red"
    verdict = "passed" if c.passed else "FAILED"
    bound, edge = finite_or_none(c.bound), finite_or_none(c.edge_time)
    label = _mpl(f"{c.name}: {verdict}")
    if c.metric == "angle_bound" and bound is not None:
        ax.axhline(bound, color=color, ls="--", lw=1, label=f"{label} (|{_SYMBOL[c.signal]}| ≤ {bound:g}°)")
        ax.axhline(-bound, color=color, ls="--", lw=1)
        return True
    if bound is None or edge is None or c.metric not in ("rise_time", "overshoot", "settling_time"):
        return False
    if c.metric == "rise_time":
        ax.axvline(edge, color=color, ls=":", lw=1)
        ax.axvline(edge + bound, color=color, ls="--", lw=1, label=f"{label} (rise ≤ {bound:g} s)")
        return True
    if r_col is None or len(t) < 2:
        return False
    m, end = _edge_step(t, y_rad, r_col, edge)
    if m is None or not np.isfinite(m.step) or m.step == 0:
        return False
    r, step = np.degrees(m.r), np.degrees(m.step)
    if c.metric == "overshoot":
        w = (t >= edge) & (t <= end)
        ax.fill_between(t[w], r, r + bound / 100.0 * step, color=color, alpha=0.2, lw=0,
                        label=f"{label} (overshoot ≤ {bound:g} %)")
        return True
    band = m.settle_band * abs(step)
    w = (t >= edge + bound) & (t <= end)
    if not w.any():
        return False
    ax.fill_between(t[w], r - band, r + band, color=color, alpha=0.2, lw=0,
                    label=f"{label} (settled by {bound:g} s, ±{100 * m.settle_band:g} %)")
    return True


def scenario_png(traj: Trajectory, checks: list[CheckResult], title: str) -> bytes:
    """The PNG of one scenario: each plotted angle against its reference, with the specs."""
    from wblab.viz.plots import _figure_module, save_figure

    plt = _figure_module()
    signals = [s for s in ANGLE_SIGNALS if any(c.signal == s for c in checks)] or ["theta", "psi"]
    fig, axes = plt.subplots(len(signals), 1, figsize=(8, 1.0 + 2.6 * len(signals)),
                             sharex=True, squeeze=False)
    t = np.asarray(traj.t, dtype=float)
    others = [c for c in checks if c.signal not in signals]  # PWM/force checks: legend only
    for i, (ax, sig) in enumerate(zip(axes[:, 0], signals)):
        y = traj.angle(sig) if len(t) else np.zeros(0)
        ax.plot(t, np.degrees(y), color="tab:blue", lw=1.5, label=f"{_SYMBOL[sig]} ({sig})")
        col = _REF_COLUMN.get(sig)
        r_col = traj.ref[:, col] if col is not None and len(t) else None
        if r_col is not None:
            ax.plot(t, np.degrees(r_col), "--", color="black", lw=1, label=f"{_SYMBOL[sig]} reference")
        for c in [c for c in checks if c.signal == sig] + (others if i == 0 else []):
            if not _draw_check(ax, c, t, y, r_col):
                # Still in the legend: an invisible handle that carries the check's result.
                ax.plot([], [], " ", label=_mpl(f"{c.name}: {'passed' if c.passed else 'FAILED'}"))
        if len(t) < 2:
            ax.text(0.5, 0.5, "no samples: the scenario did not run", ha="center", va="center",
                    transform=ax.transAxes)
        ax.set_ylabel(f"{_SYMBOL[sig]} (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="x-small")
    axes[-1, 0].set_xlabel("t (s)")
    fig.suptitle(_mpl(title, 120))
    fig.tight_layout()
    buf = io.BytesIO()
    save_figure(fig, buf)  # Agg PNG: no timestamp in it, so the bytes are reproducible
    return buf.getvalue()


# Summary ----------------------------------------------------------------------------------------

_MD_SPECIAL = re.compile(r"([\\`*_\[\]<>|~&#!$])")


def md(text: object, limit: int = MAX_CELL) -> str:
    """Text safe inside a markdown table cell or heading: one line, markdown and HTML
    metacharacters backslash-escaped (CommonMark allows it for any ASCII punctuation)."""
    return _MD_SPECIAL.sub(r"\\\1", clean_text(text, limit))


def summary_markdown(student: StudentResult, pictures: dict[str, str], *,
                     show_hidden: bool = False) -> str:
    """The ``summary.md`` text."""
    lines = [f"# wblab grade: {md(student.id, 200)}", "",
             f"- **Score:** {fmt_number(student.score)} / {fmt_number(student.max_score)}",
             f"- **Verdict:** {md(student.verdict, 40)}",
             f"- **Isolation:** {md(student.isolation or 'none (nothing ran)', 40)}",
             f"- **Message:** {md(student.message, 2000)}", ""]
    if student.infrastructure_error:
        lines += ["> The grader failed on this submission (not the student's fault).", ""]
    lines += ["| Scenario | Check | Result | Measured | Bound | Points |",
              "|---|---|---|---|---|---|"]
    for c in student.checks:
        if _visible(c, show_hidden):
            result = "passed" if c.passed else "**failed**"
            cells = [result, md(fmt_number(c.measured) or "—"), md(fmt_number(c.bound) or "—"),
                     f"{fmt_number(c.score)} / {fmt_number(c.max_score)}"]
        else:
            cells = ["hidden", "hidden", "hidden", f"hidden / {fmt_number(c.max_score)}"]
        lines.append(f"| {md(c.scenario)} | {md(c.name)} | " + " | ".join(cells) + " |")
    visible = [c for c in student.checks if _visible(c, show_hidden)]
    if visible:
        lines += ["", "## Messages", ""]
        lines += [f"- {md(c.scenario)} / {md(c.name)}: {md(c.message, 1000)}" for c in visible]
    if pictures:
        lines += ["", "## Responses", ""]
        lines += [f"![{md(s)}]({name})" for s, name in pictures.items()]
    return "\n".join(lines) + "\n"


def write_student_report(out_dir: Path | str, student: StudentResult,
                         trajectories: dict[str, Trajectory], *, show_hidden: bool = False) -> Path:
    """Write ``out_dir/<safe id>/`` with a PNG per scenario and ``summary.md``.

    Parameters
    ----------
    out_dir : Path or str
        The report root (created if missing).
    student : StudentResult
        The graded submission.
    trajectories : dict of str to Trajectory
        Scenario name → what was flown (as :func:`wblab.grade.engine.grade_submission` returns);
        a scenario without a trajectory gets no picture.
    show_hidden : bool
        Also show hidden checks (a staff copy); by default they are listed without results.

    Returns
    -------
    Path
        The student's folder.
    """
    folder = student_dir(out_dir, student.id)
    scenarios = _scenario_order(student, trajectories)
    pictures = png_names(scenarios)
    for scen in scenarios:
        checks = [c for c in student.checks if c.scenario == scen and _visible(c, show_hidden)]
        title = f"{student.id}: {scen}"
        atomic_write_bytes(folder / pictures[scen], scenario_png(trajectories[scen], checks, title))
    atomic_write_text(folder / "summary.md", summary_markdown(student, pictures, show_hidden=show_hidden))
    return folder
