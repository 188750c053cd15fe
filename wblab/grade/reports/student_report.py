"""``--report-dir``: a folder per student with a picture of each scenario flown and a markdown
summary of the checks, for the student or the TA who reads their grade.

``out_dir/<safe id>/`` holds

* ``<safe scenario>.png``: the scenario as flown, drawn by
  :mod:`wblab.grade.reports.report_plots` (its :func:`scenario_figure` builds the Figure,
  :func:`scenario_png` renders it): every scored signal (the angles against their references,
  a PWM panel with the limits 0 and 100, a force panel against F_e), each visible check's bound
  shaded where it applies and its measured value and result (passed, FAILED, not scored) written
  at the point it was measured, the time a flight stopped early, and a text card where nothing
  flew.
* ``summary.md``: score, verdict and message, a table of the checks (result, measured value and
  bound with their units, points), each check's message, and the pictures. A check skipped by
  ``requires`` or by a scenario that stopped reads "not scored", not failed. Checks whose
  visibility is ``hidden`` are listed as hidden, without their result, measured value or bound,
  and are not drawn; a scenario whose every check is hidden gets no picture (``show_hidden=True``
  for a staff copy).

Student ids (folder names) and scenario names become file names through
:func:`~wblab.grade.reports.sanitize.safe_filename`, so nothing is written outside ``out_dir``.
"""

from __future__ import annotations

from pathlib import Path

from wblab.grade.reports.atomic import atomic_write_bytes, atomic_write_text
from wblab.grade.reports.check_text import bound_cell, measured_cell, status_label
from wblab.grade.reports.report_plots import scenario_png
from wblab.grade.reports.sanitize import markdown_text as md  # the summary's many cells
from wblab.grade.reports.sanitize import points_text, safe_filename
from wblab.grade.results import CheckResult, StudentResult
from wblab.trajectory import Trajectory

__all__ = ["is_visible", "pictured", "png_names", "scenario_order", "student_dir", "summary_markdown",
           "write_student_report"]


def student_dir(out_dir: Path | str, student_id: str) -> Path:
    """The folder :func:`write_student_report` writes for ``student_id`` (inside ``out_dir``)."""
    return Path(out_dir) / safe_filename(student_id)


def is_visible(c: CheckResult, show_hidden: bool = False) -> bool:
    """Whether a check's result may be shown: always on a staff copy (``show_hidden``), else
    unless its visibility is ``hidden`` (summary.md, the pictures and index.html alike)."""
    return show_hidden or c.visibility != "hidden"


def scenario_order(student: StudentResult, trajectories: dict[str, Trajectory]) -> list[str]:
    """The scenarios that get a picture: those with a trajectory, in rubric order (first
    appearance in the checks), then any others by name."""
    order = list(dict.fromkeys(c.scenario for c in student.checks if c.scenario in trajectories))
    return order + sorted(set(trajectories) - set(order))


def pictured(student: StudentResult, scenarios: list[str], show_hidden: bool = False) -> list[str]:
    """The scenarios of ``scenarios`` (in order) whose picture the student may see: all of them
    for a staff copy; else those with a check that is not hidden, or with no check at all. A
    scenario whose every check is hidden is a hidden test: its flight would show the test itself
    (the step, its size and when), which a student could tune for."""
    if show_hidden:
        return list(scenarios)
    out = []
    for scen in scenarios:
        checks = [c for c in student.checks if c.scenario == scen]
        if not checks or any(is_visible(c, False) for c in checks):
            out.append(scen)
    return out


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


# Summary ----------------------------------------------------------------------------------------

def summary_markdown(student: StudentResult, pictures: dict[str, str], *,
                     show_hidden: bool = False) -> str:
    """The ``summary.md`` text: score, verdict, isolation and message, a table of the checks
    (result — passed, **failed** or not scored —, measured value and bound with their units,
    points), every visible check's message, and the pictures."""
    lines = [f"# wblab grade: {md(student.id, 200)}", "",
             f"- **Score:** {points_text(student.score)} / {points_text(student.max_score)}",
             f"- **Verdict:** {md(student.verdict, 40)}",
             f"- **Isolation:** {md(student.isolation or 'none (nothing ran)', 40)}",
             f"- **Message:** {md(student.message, 2000)}", ""]
    if student.infrastructure_error:
        lines += ["> The grader failed on this submission (not the student's fault).", ""]
    lines += ["| Scenario | Check | Result | Measured | Bound | Points |",
              "|---|---|---|---|---|---|"]
    for c in student.checks:
        if is_visible(c, show_hidden):
            status = status_label(c)
            result = "**failed**" if status == "FAILED" else status
            measured, bound = measured_cell(c), bound_cell(c)
            cells = [result, md(measured), md(bound),
                     f"{points_text(c.score)} / {points_text(c.max_score)}"]
        else:
            cells = ["hidden", "hidden", "hidden", f"hidden / {points_text(c.max_score)}"]
        lines.append(f"| {md(c.scenario)} | {md(c.name)} | " + " | ".join(cells) + " |")
    visible = [c for c in student.checks if is_visible(c, show_hidden)]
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
    scenarios = scenario_order(student, trajectories)
    names = png_names(scenarios)  # over every scenario, so a name never depends on show_hidden
    drawn = pictured(student, scenarios, show_hidden)
    pictures = {scen: names[scen] for scen in drawn}
    for scen in set(scenarios) - set(drawn):
        # A staff copy written here before (--show-hidden) drew it: it must not stay beside
        # the student's pages, where index.html would embed it.
        (folder / names[scen]).unlink(missing_ok=True)
    for scen in drawn:
        checks = [c for c in student.checks if c.scenario == scen and is_visible(c, show_hidden)]
        title = f"{student.id}: {scen}"
        png = scenario_png(trajectories[scen], checks, title, verdict=student.verdict,
                           message=student.message)
        atomic_write_bytes(folder / pictures[scen], png)
    atomic_write_text(folder / "summary.md", summary_markdown(student, pictures, show_hidden=show_hidden))
    return folder
