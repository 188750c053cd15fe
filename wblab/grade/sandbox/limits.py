"""The resource limits of one sandboxed submission: wall-clock budgets the parent enforces, and
the rlimits the runner sets on itself before any student code runs."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Limits:
    """Budgets for one submission; the defaults suit a 2-core grading machine.

    Wall-clock budgets count only time the parent spends waiting for the child (start-up, and each
    loop period's reply), never the grader's own simulation between periods:

    * ``wall_start``: spawning the sandbox, importing ``controller.py`` and building one
      ``Controller(params, ts)`` per scenario;
    * ``wall_per_scenario``: the child may spend ``wall_per_scenario * n_scenarios`` seconds in
      total answering loop periods (scenarios run in lock-step, so they share one budget);
    * ``wall_total``: everything, start-up included.

    The rest are rlimits (per process; ``processes`` is RLIMIT_NPROC, which the kernel counts per
    uid, which is why each sandbox gets a uid of its own when the grader runs as root).
    ``output_bytes`` caps what is kept of stdout and of stderr (the rest is read and discarded);
    ``tmp_bytes`` is the size of the private /tmp under bubblewrap (a tmpfs, i.e. RAM, so bounded).
    """

    wall_per_scenario: float = 60.0
    wall_total: float = 180.0
    wall_start: float = 20.0
    cpu_seconds: int = 120
    memory_bytes: int = 1 << 30
    file_size_bytes: int = 1 << 20
    open_files: int = 64
    processes: int = 64
    output_bytes: int = 64 * 1024
    tmp_bytes: int = 16 << 20

    def __post_init__(self) -> None:
        for name in ("wall_per_scenario", "wall_total", "wall_start"):
            if not getattr(self, name) > 0:
                raise ValueError(f"Limits.{name} must be > 0")
        for name in ("cpu_seconds", "memory_bytes", "file_size_bytes", "open_files", "processes",
                     "output_bytes", "tmp_bytes"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"Limits.{name} must be >= 1")
        if self.open_files < 16:
            # Python itself needs a handful of descriptors; fewer would fail in the runner, and
            # that would be blamed on the student.
            raise ValueError("Limits.open_files must be >= 16")
