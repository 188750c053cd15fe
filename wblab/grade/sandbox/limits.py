"""The resource limits of one sandboxed submission: CPU-second budgets counted by the kernel, a
budget for idling, the wall-clock backstop, and the rlimits the runner sets on itself before any
student code runs."""

from __future__ import annotations

import math
from dataclasses import dataclass

# Keys a rubric's [limits] once took, and the key that replaced each (wall-clock budgets made a
# grade depend on the machine's load; see docs/grading.md).
RENAMED = {
    "wall_per_scenario": "cpu_per_scenario",
    "wall_total": "cpu_total",
    "wall_start": "cpu_start",
    "cpu_seconds": "cpu_total",
}


@dataclass(frozen=True)
class Limits:
    """Budgets for one submission; the defaults suit a 2-core grading machine.

    **CPU budgets** count CPU seconds the submission itself consumed (every thread of it), as the
    kernel counts them (``accounting.Meter``: its cgroup, else ``/proc``), never how long the
    grader waited, so a loaded machine cannot turn a good controller into a timeout:

    * ``cpu_start``: the runner's start, importing the submission and building one
      ``Controller(params, ts)`` per scenario;
    * ``cpu_per_scenario``: the loop periods may use ``cpu_per_scenario * n_scenarios`` CPU seconds
      in all (scenarios fly in lock-step, so they share one budget);
    * ``cpu_per_call``: a batch of n calls of a student's function (Labs 1-3, ``FunctionSession``)
      may use ``cpu_per_call * n`` CPU seconds, counted from the batch's start;
    * ``cpu_total``: everything. It is also each process's RLIMIT_CPU (plus five seconds), the
      kernel's own stop should the grader's checks be late.

    ``idle_seconds`` bounds the time the submission spends waiting of its own accord while the
    grader waits for it: neither running nor runnable (``time.sleep``, ``input()``, a lock).

    ``wall_backstop`` (s) is the last resort for everything; None means ten times ``cpu_total``
    plus ``idle_seconds`` plus a minute. It firing while every budget above still holds means the
    machine, not the submission, was too slow: the grader's fault (``infrastructure``), regraded.

    The rest are rlimits and kernel limits. ``memory_bytes`` bounds the submission in total (its
    cgroup's memory limit where there is one; the runner is also RLIMIT_AS-bounded and cannot fork,
    so its address space is the total anyway). ``processes`` bounds threads (RLIMIT_NPROC per
    sandbox uid, and the cgroup's task limit). ``output_bytes`` caps what is kept of stdout and of
    stderr (the rest is read and discarded); ``tmp_bytes`` is the size of the private /tmp under
    bubblewrap (a tmpfs, i.e. RAM, so bounded).
    """

    cpu_start: float = 10.0
    cpu_per_scenario: float = 20.0
    cpu_per_call: float = 0.05
    cpu_total: float = 60.0
    idle_seconds: float = 10.0
    wall_backstop: float | None = None
    memory_bytes: int = 1 << 30
    file_size_bytes: int = 1 << 20
    open_files: int = 64
    processes: int = 32
    output_bytes: int = 64 * 1024
    tmp_bytes: int = 16 << 20

    def __post_init__(self) -> None:
        for name in ("cpu_start", "cpu_per_scenario", "cpu_per_call", "cpu_total", "idle_seconds"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"Limits.{name} must be a positive number of seconds")
        if self.wall_backstop is not None and not (math.isfinite(self.wall_backstop) and self.wall_backstop > 0):
            raise ValueError("Limits.wall_backstop must be a positive number of seconds")
        for name in ("memory_bytes", "file_size_bytes", "open_files", "processes",
                     "output_bytes", "tmp_bytes"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"Limits.{name} must be >= 1")
        if self.open_files < 16:
            # Python itself needs a handful of descriptors; fewer would fail in the runner, and
            # that would be blamed on the student.
            raise ValueError("Limits.open_files must be >= 16")
        if self.processes < 4:
            raise ValueError("Limits.processes must be >= 4 (the interpreter and its threads)")

    @property
    def backstop(self) -> float:
        """The wall-clock backstop in seconds (see the class docstring)."""
        if self.wall_backstop is not None:
            return float(self.wall_backstop)
        return 10.0 * self.cpu_total + self.idle_seconds + 60.0

    @property
    def rlimit_cpu(self) -> int:
        """Each process's RLIMIT_CPU (whole seconds): above the total budget by the runner's own
        start (before any student code, not counted in the budgets) and the grader's 0.1 s
        granularity, so the grader's check, with its better message, comes first."""
        return int(math.ceil(self.cpu_total)) + 5


INT_KEYS = ("memory_bytes", "file_size_bytes", "open_files", "processes", "output_bytes", "tmp_bytes")
FLOAT_KEYS = ("cpu_start", "cpu_per_scenario", "cpu_per_call", "cpu_total", "idle_seconds", "wall_backstop")


def from_rubric(values: dict) -> Limits:
    """Limits from a rubric's validated ``[limits]`` table (defaults for what it leaves out)."""
    kw = {}
    for k, v in values.items():
        kw[k] = int(v) if k in INT_KEYS else float(v)
    return Limits(**kw)
