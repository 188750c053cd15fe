"""A student's plain functions (Lab 1's ``rotate`` and ``key_points``, Labs 2-3's ``f``) in a
sandboxed child process, evaluated a whole batch of inputs per round trip.

This is the parent (trusted) side of the CALL/VALUES frames (``protocol``); the child side is
``child_functions``. Spawning, budgets, verdicts and cleanup are
:class:`~wblab.grade.sandbox.sandboxed.SandboxedProcess`'s, exactly as for a controller.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from wblab.grade.sandbox import protocol as P
from wblab.grade.sandbox.limits import Limits
from wblab.grade.sandbox.sandboxed import SandboxedProcess, Wording
from wblab.grade.sandbox.verdict import SubmissionFailed, Verdict, clean

# The file each convention's function lives in, by the contracts (docs/grading.md, "Labs 1-4").
ENTRY_OF = {"rotate": "kinematics.py", "key_points": "kinematics.py",
            "f_simplified": "dynamics.py", "f_full": "dynamics.py"}


@dataclass(frozen=True)
class CallResult:
    """What one batch gave: ``values`` holds one tuple per row answered, in order (all of them,
    or those before ``failed_row``); ``failure`` says why row ``failed_row`` failed (``exception``
    or ``bad_output``, in the student's terms), None when every row was answered."""

    values: list[tuple[float, ...]]
    failure: Verdict | None = None
    failed_row: int | None = None


def batch_result(status: int, values: list, message: str | None, n: int, what: str) -> CallResult:
    """A batch of ``n`` calls as the engine reads it: the rows answered and, unless every row was
    (status OK), the failing row's verdict, placed in the batch ("call 4 of 6: 6 flights of …")."""
    if status == P.S_OK:
        return CallResult(values)
    row = len(values)
    where = f"call {row + 1} of {n}" + (f": {what}" if what else "")
    return CallResult(values, Verdict(P.STATUS_NAMES[status], clean(f"{message} ({where})")), row)


def _calls(n: int) -> str:
    return f"{n} call" if n == 1 else f"{n} calls"


class FunctionSession(SandboxedProcess):
    """One submission's ``kinematics.py`` or ``dynamics.py`` in a child process of its own, whose
    functions the grader calls a batch of rows at a time::

        with FunctionSession(path, conventions=["f_full"], params=Params().values()) as s:
            s.start()
            result = s.call("f_full", rows, what="64 states of 'general states'")

    Parameters
    ----------
    submission : a folder holding the file (``kinematics.py`` for ``rotate`` and ``key_points``,
        ``dynamics.py`` for ``f_simplified`` and ``f_full``, or ``entry``), or the file itself.
    conventions : the calling conventions to load (``protocol.CONVENTIONS``); each names the
        function it calls, which the file must define (else ``import_error`` at start).
    params : Appendix A's parameters: each convention's function that takes ``params`` gets them
        as a ``types.SimpleNamespace`` (one per convention, built once per session).
    limits : :class:`Limits`; ``cpu_per_call`` bounds each batch (``cpu_per_call`` times its rows).
    isolation : as :class:`~wblab.grade.sandbox.session.SandboxSession`'s.
    entry : the file's name in a submission folder, when it is not the contract's.

    Attributes are :class:`~wblab.grade.sandbox.sandboxed.SandboxedProcess`'s (isolation, stdout,
    stderr, cpu_used, machine_busy, accounting, seccomp, uid, round_trips, ...).
    """

    def __init__(self, submission: Path, *, conventions: Sequence[str], params: dict[str, float],
                 limits: Limits = Limits(), isolation: str = "auto", entry: str | None = None) -> None:
        conventions = tuple(conventions)
        unknown = [c for c in conventions if c not in P.CONVENTIONS]
        if not conventions or unknown or len(set(conventions)) != len(conventions):
            raise ValueError(f"conventions must be distinct names from {P.CONVENTIONS}, not {conventions!r}")
        if entry is None and Path(submission).is_dir():
            files = sorted({ENTRY_OF[c] for c in conventions})
            if len(files) != 1:
                raise ValueError(f"the conventions {conventions} live in different files ({', '.join(files)}): "
                                 "name the one file with entry=")
            entry = files[0]
        shown = entry or Path(submission).name
        names = sorted({P.function_label(c) for c in conventions})
        functions = " and ".join(names)
        wording = Wording(
            subject=shown, process=f"the process running {shown}",
            crossing=f"the numbers {functions} {'returns' if len(names) == 1 else 'return'}",
            exit_advice=f"{functions} must return, never call os._exit() or end the process",
            loading=f"to run {shown}")
        super().__init__(submission, copy_kind="python", runner_kind="functions", entry=entry,
                         limits=limits, isolation=isolation, wording=wording)
        self.conventions = conventions
        self.params = {str(k): float(v) for k, v in params.items()}
        self._batch: tuple[str, int, str] = ("", 0, "")  # the function, rows and what of the batch running
        self._cpu_batch0 = 0.0

    # -- what the base asks ----------------------------------------------------------------------
    def _init_message(self) -> dict:
        return {"params": self.params, "conventions": list(self.conventions)}

    def _batch_text(self) -> str:
        _, n, what = self._batch
        return f"a batch of {_calls(n)}" + (f" ({what})" if what else "")

    def _run_overrun(self, cpu: float) -> str | None:
        doing, n, _ = self._batch
        used, per = cpu - self._cpu_batch0, self.limits.cpu_per_call
        if used > per * n:
            # The budget, not the amount used: how far past it the watchdog looked is the machine's
            # timing, and a regrade must print the same words.
            return (f"{doing} used more CPU time on {self._batch_text()} than the "
                    f"{per:g} s per call the rubric allows ({per * n:g} s) "
                    "(an endless loop, or far too much work per call?)")
        return None

    def _idle_place(self) -> str:
        return f"in {self._batch[0]} on {self._batch_text()}"

    # -- calls -----------------------------------------------------------------------------------
    def call(self, convention: str, rows: Sequence[Sequence[float]], what: str = "") -> CallResult:
        """Call the function of ``convention`` once per row, all rows in one round trip.

        A row is the convention's inputs as numbers (``protocol.CONVENTIONS``: rotate's
        φ, θ, ψ then the 3×P points row-major; key_points' φ, θ, ψ; f_simplified's 6 states, force
        and torque; f_full's 6 states, u_l and u_r). ``what`` names the batch in messages
        ("64 poses of 'random poses'").

        Returns the rows answered and, when a row raised or returned something of the wrong
        shape, the verdict and that row's index (the batch stops there; later calls still work).
        A failure of the whole child (CPU or idle budget, memory, crash, exit, tampering with the
        channel, a machine too busy) raises SubmissionFailed, and so does every later call.
        ValueError for rows that do not fit the convention or a batch too large for one frame
        (``protocol.MAX_BATCH``: keep batches small).
        """
        self._check_open("call")
        if convention not in self.conventions:
            raise ValueError(f"convention {convention!r} was not loaded (loaded: {', '.join(self.conventions)})")
        flat = [tuple(float(v) for v in row) for row in rows]
        if not flat:
            raise ValueError("call() needs at least one row")
        width = len(flat[0])
        width_out = P.out_width(convention, width)
        if width_out is None or any(len(r) != width for r in flat):
            raise ValueError(f"the rows of one batch of {convention} must each hold the same valid number "
                             f"of inputs (got {width} in the first)")
        payload = P.encode_call(self.conventions.index(convention), flat, width, width_out)
        doing, n = P.function_label(convention), len(flat)
        try:
            self._begin()
            self._batch = (doing, n, what)
            self._cpu_batch0 = self.cpu_used
            answer = self._request(P.CALL, payload, P.VALUES, P.max_values_length(n, width_out))
            try:
                status, values, message = P.decode_values(answer, n, width_out)
            except P.ProtocolError:
                raise self._bad_output("sent a malformed answer") from None
            self._check_budgets()  # every batch, however short: its budget is its own
        except SubmissionFailed as exc:
            self._die(exc)
            raise
        return batch_result(status, values, message, n, what)
