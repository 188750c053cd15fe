"""One submission's runner in a sandboxed child process: what every kind of session shares.

This is the parent (trusted) side. :class:`SandboxedProcess` copies the submission, starts the
runner (inside bubblewrap, or as a confined process), checks its HELLO and its answer to INIT, and
then lets a subclass exchange its own frames through :meth:`SandboxedProcess._request`: the
controller session one STEP per loop period (``session``), the function session one CALL per batch
(``functions``). Whatever the child does (garbage, silence, floods, crashes), the parent answers
with a :class:`Verdict` within its deadlines, never a hang or a traceback; budgets, verdicts,
termination and cleanup live here once.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from wblab.grade.sandbox import cgroups
from wblab.grade.sandbox import protocol as P
from wblab.grade.sandbox.accounting import Meter
from wblab.grade.sandbox.channel import Channel, ChannelClosed, ChannelTimeout
from wblab.grade.sandbox.isolation import (
    BOX_SUBMISSION,
    bubblewrap_available,
    bwrap_argv,
    process_argv,
    sandbox_env,
    own_pid_namespace,
    unshare_net_prefix,
)
from wblab.grade.sandbox.limits import Limits
from wblab.grade.sandbox.private_copy import chown_tree, copy_submission
from wblab.grade.sandbox.uids import UidLease, kill_all, lease_uid_or_reason, remove_files_of
from wblab.grade.sandbox.verdict import SubmissionFailed, Verdict, clean

ISOLATIONS = ("auto", "bubblewrap", "process")
# What a child may claim in a FAIL: at start-up, and while it answers requests.
_START_FAILS = {"syntax_error", "import_error", "exception", "memory", "bad_output"}
_RUN_FAILS = {"memory"}

_CRASH_SIGNALS = {signal.SIGSEGV: "a segmentation fault", signal.SIGBUS: "a bus error",
                  signal.SIGILL: "an illegal instruction", signal.SIGFPE: "a floating-point trap",
                  signal.SIGABRT: "an abort"}


def fmt_bytes(n: int) -> str:
    """A size for a message: MiB from one MiB up."""
    return f"{n / (1 << 20):.0f} MiB" if n >= 1 << 20 else f"{n} bytes"


@dataclass(frozen=True)
class Wording:
    """How a kind of session names the student's code in its verdicts."""

    subject: str      # "<subject> ran out of memory": "the controller", "dynamics.py"
    process: str      # "<process> crashed": "the controller's process"
    crossing: str     # "only <crossing> may cross to the grader": "update()'s two numbers"
    exit_advice: str  # after "exited instead of answering; "
    loading: str      # "the <cpu_start> s it may use <loading>"


class SandboxedProcess:
    """The runner of one submission in a child process of its own; subclasses say what it runs.

    Use a subclass as a context manager; ``__exit__`` (and :meth:`close`) always kill the child's
    whole process tree and remove the private temporary folder.

    Attributes (every kind of session)
    ----------------------------------
    isolation : the mode that runs: ``"bubblewrap"`` or ``"process"``.
    network_isolated : whether the child has no network (always under bubblewrap; in process mode
        only when ``unshare -n`` works).
    uid : the unprivileged uid the student's code runs as (None when the grader is not root).
    seccomp : whether the runner's seccomp filter (``child_seccomp``) is in place (known after
        ``start()``; False on machines without a syscall table for it).
    accounting : where CPU time is counted: ``"cgroup v1"``, ``"cgroup v2"`` or ``"/proc"``.
    cpu_used : CPU seconds the submission consumed so far (all its threads, kernel-counted).
    machine_busy : the wall-clock backstop ended it with every budget unspent: the grader's fault.
    round_trips : request/answer exchanges with the child so far (INIT included).
    stdout, stderr : what the child printed (capped at ``limits.output_bytes`` each).
    """

    def __init__(self, submission: Path, *, copy_kind: str, runner_kind: str, entry: str | None,
                 limits: Limits, isolation: str, wording: Wording, seed: int = 0) -> None:
        if isolation not in ISOLATIONS:
            raise ValueError(f"isolation must be one of {ISOLATIONS}, not {isolation!r}")
        self.submission = Path(submission)
        self.entry = entry  # the file's name in a submission folder (None: the usual one)
        self.limits = limits
        self.seed = int(seed)
        self._copy_kind, self._runner_kind, self._wording = copy_kind, runner_kind, wording
        if isolation == "bubblewrap" and not bubblewrap_available():
            raise RuntimeError("isolation='bubblewrap' was asked for, but bubblewrap does not run here")
        self.isolation = "bubblewrap" if isolation != "process" and bubblewrap_available() else "process"
        self.network_isolated = self.isolation == "bubblewrap" or bool(unshare_net_prefix())
        self.uid: int | None = None
        self.seccomp = False
        self.machine_busy = False
        self.round_trips = 0

        self._tmp: Path | None = None
        self._lease: UidLease | None = None
        self._proc: subprocess.Popen | None = None
        self._channel: Channel | None = None
        self._seq = 0
        self._started = False
        self._closed = False
        self._dead: SubmissionFailed | None = None
        self._cgroup: cgroups.Cgroup | None = None
        self._meter: Meter | None = None
        self.accounting = ""
        self._phase = "start"
        self._cpu_ready = 0.0  # CPU seconds used when the submission had loaded
        self._wall0 = 0.0
        self._waited = 0.0  # waiting since the last sample (s)
        self._wait_from = 0.0
        self._cpu_hello = 0.0  # CPU seconds the runner used before any student code (not counted)
        self._next_sample = 0.0
        self._reply_bound = 0  # bytes of the largest answer to a request (also allowed for INIT's)

    # -- what a subclass says ----------------------------------------------------------------------
    def _init_message(self) -> dict:
        """INIT's JSON besides root and entry."""
        raise NotImplementedError

    def _run_overrun(self, cpu: float) -> str | None:
        """After start: the timeout message when ``cpu`` (CPU seconds in all) is more than the
        requests so far may use, else None."""
        raise NotImplementedError

    def _idle_place(self) -> str:
        """Where idling after start is reported: ``"in update()"``."""
        raise NotImplementedError

    def _where(self) -> str:
        """A prefix locating a verdict in the run (e.g. the flight time), or ""."""
        return ""

    def _scenario(self) -> int | None:
        """The scenario a whole-child verdict concerns, when that is one scenario."""
        return None

    # -- context manager -------------------------------------------------------------------------
    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- captured output -------------------------------------------------------------------------
    @property
    def stdout(self) -> str:
        """The child's stdout (first ``limits.output_bytes``; a note says how much was discarded)."""
        return self._channel.stdout.text() if self._channel else ""

    @property
    def stderr(self) -> str:
        """The child's stderr, capped like :attr:`stdout`."""
        return self._channel.stderr.text() if self._channel else ""

    # -- start -----------------------------------------------------------------------------------
    def start(self) -> None:
        """Spawn the sandbox and load the submission (what loading builds is the subclass's INIT).

        Raises SubmissionFailed (syntax_error, import_error, exception, timeout, memory, killed,
        bad_output, or infrastructure when the sandbox itself could not come up).
        """
        if self._started:
            raise RuntimeError("start() was already called")
        self._started = True
        self._wall0 = time.monotonic()
        try:
            self._spawn()
            # Before HELLO only trusted code runs: a sandbox that cannot say it is up in a minute is
            # broken (the grader's fault), whatever the student wrote.
            self._hello(self._wall0 + min(60.0, self.limits.backstop))
            self._meter.attach(self._proc.pid)
            self._cpu_hello = self._meter.cpu_seconds()
            self._channel.tick = self._tick
            self._init(self._wall0 + self.limits.backstop)
            self._cpu_ready = self._meter.cpu_seconds() - self._cpu_hello
            self._phase = "step"
        except SubmissionFailed as exc:
            self._die(exc)
            raise

    @property
    def cpu_used(self) -> float:
        return self._meter.cpu_seconds() - self._cpu_hello if self._meter is not None else 0.0

    # -- budgets ---------------------------------------------------------------------------------
    def _tick(self) -> None:
        """During a long wait: attribute it and check the budgets (raises SubmissionFailed)."""
        now = time.monotonic()
        self._waited += now - self._wait_from
        self._wait_from = now
        self._check_budgets()

    def _check_budgets(self) -> None:
        """Raise the timeout the submission earned, if it spent a budget. Called at least every
        0.1 s while it runs."""
        meter, lim = self._meter, self.limits
        meter.sample(self._waited)
        self._waited = 0.0
        self._next_sample = time.monotonic() + 0.1
        cpu = meter.cpu_seconds() - self._cpu_hello
        if cpu > lim.cpu_total:
            # Budgets, not amounts: the amount past a budget is the watchdog's timing, and a
            # regrade on another machine must print the same words.
            raise self._timeout(f"used more than the {lim.cpu_total:g} s of CPU time it may use in all")
        if self._phase == "start" and cpu > lim.cpu_start:
            raise self._timeout(f"used more than the {lim.cpu_start:g} s of CPU time it may use "
                                f"{self._wording.loading} (an endless loop at import?)")
        if self._phase == "step":
            overrun = self._run_overrun(cpu)
            if overrun:
                raise self._timeout(overrun)
        if meter.idle > lim.idle_seconds:
            what = "while loading" if self._phase == "start" else self._idle_place()
            # The budget, not the time waited: how far past it the watchdog looked is timing,
            # as for the CPU budgets above.
            raise self._timeout(
                f"waited more than the {lim.idle_seconds:g} s allowed {what} without using the CPU "
                "(time.sleep, input(), a lock that is never released?)")

    def _spawn(self) -> None:
        self._tmp = Path(tempfile.mkdtemp(prefix="wblab-sandbox-"))
        entry = copy_submission(self.submission, self._tmp / "submission", self._copy_kind, self.entry)
        self._entry = entry
        self._lease, why = lease_uid_or_reason()
        if self._lease is None and os.geteuid() == 0:  # never a student's code as root (issue 11)
            raise SubmissionFailed(Verdict("infrastructure", "the grader could not give this submission "
                                           "a sandbox uid (not your submission's fault)"), detail=why)
        uid = gid = None
        work = self._tmp / "work"
        os.mkdir(work, 0o700)
        if self._lease is not None:
            uid, gid = self._lease.uid, self._lease.gid
            self.uid = uid
            # The sandbox's uid owns its copy and work folder, with no bits for anyone else; the
            # folder above is traversable only (0711), so no other uid can even list it.
            chown_tree(self._tmp / "submission", uid, gid)
            os.chown(work, uid, gid)
            os.chmod(self._tmp, 0o711)
        req_r, req_w = os.pipe()
        rep_r, rep_w = os.pipe()
        out_r, out_w = os.pipe()
        err_r, err_w = os.pipe()
        lim = self.limits
        setup = {
            "request_fd": req_r, "reply_fd": rep_w, "kind": self._runner_kind, "uid": uid, "gid": gid,
            "seed": self.seed,
            "limits": {"cpu_seconds": lim.rlimit_cpu, "memory_bytes": lim.memory_bytes,
                       "file_size_bytes": lim.file_size_bytes, "open_files": lim.open_files,
                       "processes": lim.processes},
        }
        if self.isolation == "bubblewrap":
            self._root = BOX_SUBMISSION
            argv = bwrap_argv(self._tmp, setup, tmp_bytes=lim.tmp_bytes,
                              need_wblab=self._runner_kind == "mathscript", as_root=os.geteuid() == 0)
            env, cwd = sandbox_env("/tmp"), str(self._tmp)
        else:
            self._root = str(self._tmp / "submission")
            # unshare -n execs the runner, so its parent is this process; in a pid namespace of its
            # own its parent (unshare) is outside it, where getppid() reads 0.
            setup["parent_pid"] = 0 if own_pid_namespace(unshare_net_prefix()) else os.getpid()
            argv = process_argv(setup, no_network=True)
            env, cwd = sandbox_env(str(work)), str(work)
        # A group of its own (where the machine has cgroups): the kernel counts its CPU time, gives it
        # the same share as every other submission, and bounds its memory in total. bubblewrap's
        # own two processes sit in it too (idle), hence the few extra tasks.
        self._cgroup = cgroups.create(lim.memory_bytes, lim.processes + 4)
        self._meter = Meter(self._cgroup)
        self.accounting = self._meter.source
        if self._cgroup is not None:
            argv = self._cgroup.join_prefix() + argv
        try:
            self._proc = subprocess.Popen(
                argv, stdin=subprocess.DEVNULL, stdout=out_w, stderr=err_w, pass_fds=(req_r, rep_w),
                env=env, cwd=cwd, close_fds=True,
                start_new_session=True,  # its own session and process group: killed as one
            )
        except OSError as exc:
            for fd in (req_r, req_w, rep_r, rep_w, out_r, out_w, err_r, err_w):
                os.close(fd)
            raise SubmissionFailed(Verdict("infrastructure", "the sandbox could not be started"),
                                   detail=f"{argv[0]}: {exc}") from None
        for fd in (req_r, rep_w, out_w, err_w):  # the child's ends
            os.close(fd)
        self._channel = Channel(req_w, rep_r, out_r, err_r, lim.output_bytes)

    def _hello(self, deadline: float) -> None:
        """HELLO comes before any student code runs, so a failure here is the sandbox's own."""
        try:
            kind, seq, payload = self._channel.receive(deadline, 1)
            if (kind, seq, len(payload)) != (P.HELLO, 0, 1):
                raise P.ProtocolError("expected HELLO")
            # Trustworthy: sent before the submission was even read.
            self.seccomp = bool(payload[0] & P.HELLO_SECCOMP)
        except (ChannelTimeout, ChannelClosed, P.ProtocolError) as exc:
            self._terminate()
            message = "the grading sandbox failed to start (not your submission's fault)"
            detail = (f"{type(exc).__name__} before HELLO; exit status {self._returncode()}; "
                      f"stderr: {self.stderr[-2000:]}")
            raise SubmissionFailed(Verdict("infrastructure", message), detail=detail) from None

    def _init(self, deadline: float) -> None:
        init = {"root": self._root, "entry": self._entry, **self._init_message()}
        self._seq = 1
        kind, payload = self._exchange(P.frame(P.INIT, 1, json.dumps(init).encode()), deadline,
                                       max(self._reply_bound, P.max_fail_length()))
        if kind == P.READY and not payload:
            return
        if kind == P.FAIL:
            try:
                what, message = P.decode_fail(payload)
            except P.ProtocolError:
                what, message = None, ""
            if what in _START_FAILS:
                raise SubmissionFailed(Verdict(what, clean(message) or what.replace("_", " ")))
        raise self._bad_output("sent a malformed answer while loading")

    # -- requests after start ----------------------------------------------------------------------
    def _check_open(self, name: str) -> None:
        """A dead session raises its verdict again; one not started or closed is the caller's bug."""
        if self._dead is not None:
            raise self._dead
        if not self._started or self._closed:
            raise RuntimeError(f"{name}() needs a started, open session")

    def _begin(self) -> None:
        """Open the next request: the channel must be quiet (an answer nobody asked for is the
        child's tampering, reported about the request before), and the request gets a new seq."""
        if self._channel.pending():
            raise self._bad_output("wrote to the grader's channel out of turn")
        self._seq += 1

    def _request(self, kind: int, payload: bytes, answer: int, max_len: int) -> bytes:
        """Send the request :meth:`_begin` opened (``kind``, ``payload``) and return the payload
        of its answer, which must be of kind ``answer`` and at most ``max_len`` bytes (a FAIL
        saying the child ran out of memory ends the session as ``memory``)."""
        got, payload = self._exchange(P.frame(kind, self._seq, payload), self._wall0 + self.limits.backstop,
                                      max(max_len, P.max_fail_length()))
        if got == P.FAIL:
            try:
                what, message = P.decode_fail(payload)
            except P.ProtocolError:
                what = None
            if what in _RUN_FAILS:
                raise SubmissionFailed(Verdict(what, clean(message) or "out of memory", self._scenario()))
            raise self._bad_output("sent a malformed answer")
        if got != answer:
            raise self._bad_output("sent a malformed answer")
        return payload

    def _exchange(self, request: bytes, deadline: float, max_len: int) -> tuple[int, bytes]:
        """Send ``request``, read the answer with the same seq; every failure becomes a verdict."""
        self.round_trips += 1
        self._wait_from = time.monotonic()
        try:
            self._channel.send(request, deadline)
            kind, seq, payload = self._channel.receive(deadline, max_len)
        except ChannelTimeout:
            self._tick()  # a budget spent by now is the student's; else the machine was too slow
            raise self._machine_too_busy() from None
        except ChannelClosed:
            raise self._ended() from None
        except P.ProtocolError:
            raise self._bad_output("sent a malformed answer") from None
        now = time.monotonic()
        self._waited += now - self._wait_from
        if now >= self._next_sample:
            self._check_budgets()
        if seq != self._seq:
            raise self._bad_output("sent an answer out of sequence")
        return kind, payload

    # -- verdicts --------------------------------------------------------------------------------
    def _output_note(self) -> str:
        total = self._channel.stdout.total + self._channel.stderr.total if self._channel else 0
        if total > self.limits.output_bytes:
            return (f" (it also printed {fmt_bytes(total)}; output past "
                    f"{fmt_bytes(self.limits.output_bytes)} is discarded)")
        return ""

    def _timeout(self, what: str) -> SubmissionFailed:
        """A budget the submission spent: its own doing, the same on any machine."""
        one = self._scenario() if self._phase == "step" else None
        return SubmissionFailed(Verdict("timeout", self._where() + what + self._output_note(), one))

    def _machine_too_busy(self) -> SubmissionFailed:
        """The wall-clock backstop fired with every budget unspent: the machine was too slow."""
        meter = self._meter
        cpu = self.cpu_used
        self.machine_busy = True
        message = ("the grading machine was too busy to finish this submission within "
                   f"{self.limits.backstop:g} s of wall-clock time although it had used only "
                   f"{cpu:.1f} s of CPU time (not your submission's fault; it is graded again)")
        detail = (f"{self._where()}phase {self._phase}; cpu {cpu:.2f} s; idle {meter.idle if meter else 0:.2f} s; "
                  f"waiting for a CPU {meter.starved if meter else 0:.2f} s; accounting {self.accounting}")
        return SubmissionFailed(Verdict("infrastructure", message), detail=detail)

    def _bad_output(self, what: str) -> SubmissionFailed:
        return SubmissionFailed(Verdict(
            "bad_output",
            f"{self._wording.process} {what}: only {self._wording.crossing} may cross to the grader "
            "(do not write to, close or reuse file descriptors you did not open)",
            self._scenario()))

    def _returncode(self) -> int | None:
        if self._proc is None:
            return None
        try:
            return self._proc.wait(timeout=0)
        except subprocess.TimeoutExpired:
            return None

    def _ended(self) -> SubmissionFailed:
        """The channel closed: read how the child ended (waiting a moment for it to finish dying)."""
        try:
            rc = self._proc.wait(timeout=1.0)
        except subprocess.TimeoutExpired:
            return self._bad_output("closed the grader's channel")
        signo = -rc if rc < 0 else (rc - 128 if self.isolation == "bubblewrap" and rc > 128 else None)
        where, words = self._scenario(), self._wording
        if rc == P.EXIT_CHANNEL_LOST:
            return self._bad_output("closed or corrupted the grader's channel")
        if rc == P.EXIT_OUT_OF_MEMORY:
            return SubmissionFailed(Verdict(
                "memory", f"{words.subject} ran out of memory (limit {fmt_bytes(self.limits.memory_bytes)})", where))
        if signo == signal.SIGXCPU:
            return SubmissionFailed(Verdict(
                "timeout", f"{self._where()}{words.subject} used more than {self.limits.rlimit_cpu} s of "
                "CPU time (the kernel stopped it)", where))
        if signo == signal.SIGKILL and self._cgroup is not None and self._cgroup.out_of_memory():
            return SubmissionFailed(Verdict(
                "memory", f"{self._where()}{words.subject} ran out of memory (limit "
                f"{fmt_bytes(self.limits.memory_bytes)} for the whole submission)", where))
        if signo == signal.SIGSYS:
            return SubmissionFailed(Verdict(
                "killed", f"{words.process} made a system call the sandbox forbids (SIGSYS)", where))
        if signo in _CRASH_SIGNALS:
            return SubmissionFailed(Verdict(
                "killed", f"{words.process} crashed ({_CRASH_SIGNALS[signo]}, "
                f"{signal.Signals(signo).name}): ctypes, a C extension, or running out of memory in one?", where))
        if signo == signal.SIGKILL:
            return SubmissionFailed(Verdict(
                "killed", f"{words.process} was killed (SIGKILL: out of memory, or its CPU limit)", where))
        if signo is not None:
            try:
                name = signal.Signals(signo).name
            except ValueError:
                name = f"signal {signo}"
            return SubmissionFailed(Verdict("killed", f"{words.process} was ended by {name}", where))
        return SubmissionFailed(Verdict(
            "killed", f"{words.process} exited (status {rc}) instead of answering; {words.exit_advice}", where))

    # -- ending ----------------------------------------------------------------------------------
    def _die(self, exc: SubmissionFailed) -> None:
        self._dead = exc
        self._terminate()

    def _terminate(self) -> None:
        """Kill the child's whole tree now and reap it; capture what output is left."""
        proc = self._proc
        if proc is not None and proc.returncode is None:
            try:
                # the whole process group: the runner (or bwrap, whose death takes the sandbox's
                # pid namespace with it) and whatever the student forked without setsid()
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        if self._cgroup is not None:
            self._cgroup.kill()
        if self._lease is not None:
            kill_all(self._lease.uid)  # and those that left the group: everything of the session's uid
        if proc is not None:
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                try:
                    proc.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    pass
        if self._channel is not None:
            self._channel.drain(timeout=0.2)

    def close(self) -> None:
        """Kill the child's whole process tree, remove the private folder, free the uid. Idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            self._terminate()
        finally:
            if self._channel is not None:
                self._channel.close()
            if self._cgroup is not None:
                self._cgroup.remove()
            if self._tmp is not None:
                _remove_tree(self._tmp)
            if self._lease is not None:
                if self.isolation == "process":
                    remove_files_of(self._lease.uid)  # what it left in /tmp, /dev/shm, ...
                self._lease.release()
                self._lease = None


def _remove_tree(path: Path) -> None:
    """rmtree that also works when not root (the copy's folders are 0500). It never follows the
    symlinks a student may have planted in the work folder."""
    def make_writable(func, p, _exc):
        try:
            os.chmod(os.path.dirname(p), 0o700)
            func(p)
        except OSError:
            pass

    shutil.rmtree(path, onerror=make_writable)
