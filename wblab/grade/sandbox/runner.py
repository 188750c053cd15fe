"""The sandboxed runner: the only code that runs next to a student's controller.

Started by :class:`wblab.grade.sandbox.session.SandboxSession` as
``python -s -B runner.py '<setup JSON>'`` (inside bubblewrap, or as a plain confined process).
It confines itself (``child_confine``), says HELLO, loads the submission (``child_adapters``, or
``child_functions`` for a Lab 1-3 file of functions) and then answers one STEP per loop period, or
one CALL per batch of function calls, until the parent closes the channel.

Nothing here is trusted by the parent: student code shares this process and can change anything in
it. The runner's job is to make honest submissions work and to give good messages; the parent's
strict checks of every frame are what keep a hostile one in its place. Standard library only (numpy
through ``child_functions``), and siblings imported as top-level modules from this folder (never the
``wblab`` package, which need not be visible in the sandbox).
"""

import json
import os
import sys


def _setup(setup: dict) -> bool:
    """Everything that must happen before the student's code is even read. True when the
    seccomp filter is in place."""
    import child_confine

    child_confine.close_other_fds({setup["request_fd"], setup["reply_fd"]})
    child_confine.pin_threads()
    # All of the runner's own code is imported now, while the process can still read it.
    import child_adapters
    import child_seccomp  # noqa: F401
    import protocol  # noqa: F401

    if setup["kind"] == "mathscript":
        # Trusted code too; a failure here is the grader's ("infrastructure"), not the student's.
        child_adapters.warm_up_mathscript()
    if setup["kind"] == "functions":
        import child_functions  # noqa: F401  (and numpy with it, which students use)
    import random

    random.seed(setup["seed"])  # determinism: the student's randomness starts from the parent's seed
    if setup.get("uid") is not None:
        child_confine.reroute_unreachable_imports()
    child_confine.first_to_go_when_memory_runs_out()
    child_confine.set_limits(setup["limits"])
    if setup.get("uid") is not None:
        child_confine.drop_privileges(setup["uid"], setup["gid"])
    child_confine.clear_capabilities()
    child_confine.assert_unprivileged()  # never student code as root or with a capability
    if setup.get("parent_pid") is not None:
        child_confine.die_with_parent(setup["parent_pid"])
    return child_seccomp.install()  # last: nothing after it needs a denied call


class Link:
    """The runner's end of the grader's channel: whole frames in and out. Any failure of the
    channel itself ends the runner (the parent reads the exit status): the student tampered."""

    def __init__(self, request_fd: int, reply_fd: int, protocol) -> None:
        # Bound now, before any student code: the student may patch os (the parent's checks hold
        # anyway; this keeps honest submissions that shadow names from breaking the runner).
        self._read, self._write, self.exit, self._getpid = os.read, os.write, os._exit, os.getpid
        self._pid = self._getpid()
        self._req, self._rep, self._P = request_fd, reply_fd, protocol
        self.memory_blocks: dict[str, bytes] = {}

    def exit_if_forked(self) -> None:
        """A copy of the runner the student forked (where forking works at all) must not answer
        for it: it leaves quietly."""
        if self._getpid() != self._pid:
            self.exit(0)

    def _recv_exact(self, count: int) -> bytes:
        buf = b""
        while len(buf) < count:
            try:
                chunk = self._read(self._req, count - len(buf))
            except OSError:
                self.exit(self._P.EXIT_CHANNEL_LOST)
            if not chunk:  # the parent closed the channel: the session is over
                self.exit(0)
            buf += chunk
        return buf

    def recv(self, want: int) -> tuple[int, bytes]:
        """The next frame, which must be of kind ``want``: (seq, payload)."""
        P = self._P
        try:
            kind, seq, length = P.parse_header(self._recv_exact(P.HEADER.size))
        except P.ProtocolError:  # the student wrote into our request pipe
            self.exit(P.EXIT_CHANNEL_LOST)
        payload = self._recv_exact(length)
        if kind != want:
            self.exit(P.EXIT_CHANNEL_LOST)
        return seq, payload

    def send(self, kind: int, seq: int, payload: bytes = b"") -> None:
        data = self._P.frame(kind, seq, payload)
        try:
            while data:
                data = data[self._write(self._rep, data):]
        except OSError:
            self.exit(self._P.EXIT_CHANNEL_LOST)

    def fail(self, seq: int, kind: str, message: str) -> None:
        self.send(self._P.FAIL, seq, self._P.encode_block(self._P.FAIL_CODE_OF[kind], message))
        self.exit(0)

    def prepare_memory_messages(self, messages: list[str]) -> None:
        """Build the FAILs for running out of memory now, while memory is plentiful: after a
        MemoryError even a small bytes object may fail."""
        P = self._P
        self.memory_blocks.update({m: P.encode_block(P.FAIL_CODE_OF["memory"], m) for m in messages})

    def out_of_memory(self, seq: int, message: str) -> None:
        """Report MemoryError with as little allocation as possible, or say it by exit status."""
        try:
            self.send(self._P.FAIL, seq, self.memory_blocks[message])
        finally:
            self.exit(self._P.EXIT_OUT_OF_MEMORY)


def attempt(call, adapters, P, root: str, doing: str, who: str):
    """(status, value, message) of one call of student code: OK with what it returned (already
    converted by ``call``), BAD_OUTPUT or EXCEPTION with a message in the student's terms.
    MemoryError propagates: it ends the whole submission."""
    try:
        return P.S_OK, call(), None
    except MemoryError:
        raise
    except adapters.BadOutput as exc:
        return P.S_BAD_OUTPUT, None, str(exc)
    except adapters.StepFailure as exc:
        return P.S_EXCEPTION, None, exc.message
    except BaseException as exc:
        try:
            message = adapters.describe(exc, root, doing, who)
        except BaseException:
            message = f"{doing} raised {type(exc).__name__}"
        return P.S_EXCEPTION, None, message


def main() -> None:
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        setup = json.loads(sys.argv[1])
        filtered = _setup(setup)
        import child_adapters as adapters
        import protocol as P
    except BaseException as exc:  # before HELLO: the sandbox's failure, the parent says "infrastructure"
        try:
            sys.stderr.write(f"wblab runner: setup failed: {type(exc).__name__}: {exc}\n")
        finally:
            os._exit(87)
    # The runner's folder stays off the student's import path (its modules are already loaded).
    sys.path[:] = [p for p in sys.path if os.path.abspath(p or ".") != here]

    link = Link(setup["request_fd"], setup["reply_fd"], P)
    kind = setup["kind"]
    link.prepare_memory_messages(["loading the submission ran out of memory", "update() ran out of memory"])
    if kind == "functions":
        import child_functions

        link.prepare_memory_messages([f"{P.function_label(c)} ran out of memory" for c in P.CONVENTIONS])

    link.send(P.HELLO, 0, bytes([P.HELLO_SECCOMP if filtered else 0]))
    seq, payload = link.recv(P.INIT)
    try:
        init = json.loads(payload.decode("utf-8"))
        root, entry = init["root"], init["entry"]
        if kind == "functions":
            conventions = [str(c) for c in init["conventions"]]
            if not conventions or any(c not in P.CONVENTIONS for c in conventions):
                raise ValueError("unknown convention")
        else:
            n = int(init["n"])
    except (ValueError, KeyError, TypeError):
        link.exit(P.EXIT_CHANNEL_LOST)

    failure = None
    try:
        if kind == "functions":
            loaded = child_functions.load_functions(root, entry, init["params"], conventions)
        elif kind == "mathscript":
            loaded = adapters.load_mathscript(root, entry, init["ts"], n, init.get("options") or {})
        else:
            loaded = adapters.load_python(root, entry, init["params"], init["ts"], n)
    except MemoryError:
        failure = ("memory", "loading the submission ran out of memory")
    except adapters.StartFailure as exc:
        failure = (exc.kind, exc.message)
    finally:
        link.exit_if_forked()  # a fork the student made at import
    if failure is not None:
        if failure[0] == "memory":
            # let the student's objects go before reporting
            module = child_functions.module_name(entry) if kind == "functions" else adapters.CONTROLLER_MODULE
            sys.modules.pop(module, None)
            link.out_of_memory(seq, failure[1])
        link.fail(seq, *failure)
    link.send(P.READY, seq)
    if kind == "functions":
        serve_calls(link, adapters, P, root, conventions, loaded)
    else:
        serve_steps(link, adapters, P, root, n, loaded)


def serve_steps(link: Link, adapters, P, root: str, n: int, steppers: list) -> None:
    """Answer one STEP per loop period until the parent closes the channel: every active
    scenario's controller is called, and one failing does not stop the others."""
    while True:
        seq, payload = link.recv(P.STEP)
        try:
            active, obs = P.decode_step(payload, n)
        except P.ProtocolError:
            link.exit(P.EXIT_CHANNEL_LOST)
        results = []
        oom = False
        for i in range(n):
            if not active[i]:
                results.append((P.S_INACTIVE, None, None))
                continue
            try:
                results.append(attempt(lambda: adapters.to_pwm(steppers[i](obs[i])), adapters, P, root,
                                       "update()", "a controller"))
            except MemoryError:
                oom = True
            finally:
                link.exit_if_forked()  # a forked copy returning from update()
            if oom:
                break
        if oom:
            results = steppers = None  # drop the controllers (and what they hoard) before reporting
            link.out_of_memory(seq, "update() ran out of memory")
        link.send(P.REPLY, seq, P.encode_reply(results))


def serve_calls(link: Link, adapters, P, root: str, conventions: list[str], calls: list) -> None:
    """Answer one CALL per batch until the parent closes the channel: the named function is called
    once per row, in order, and the batch stops at the first row that raises or returns something
    of the wrong shape (the rows before it are answered)."""
    while True:
        seq, payload = link.recv(P.CALL)
        try:
            index, count, width, flat = P.decode_call(payload)
        except P.ProtocolError:
            link.exit(P.EXIT_CHANNEL_LOST)
        if index >= len(conventions) or P.out_width(conventions[index], width) is None:
            link.exit(P.EXIT_CHANNEL_LOST)
        call, doing = calls[index], P.function_label(conventions[index])
        values: list[float] = []
        status, message, answered = P.S_OK, None, 0
        oom = False
        for r in range(count):
            row = flat[r * width:(r + 1) * width]
            try:
                status, out, message = attempt(lambda: call(row), adapters, P, root, doing, doing)
            except MemoryError:
                oom = True
            finally:
                link.exit_if_forked()  # a forked copy returning from the function
            if oom or status != P.S_OK:
                break
            values += out
            answered += 1
        if oom:
            values = calls = None  # drop what the student's functions hoard before reporting
            link.out_of_memory(seq, f"{doing} ran out of memory")
        link.send(P.VALUES, seq, P.encode_values(status, answered, values, message))


if __name__ == "__main__":
    try:
        main()
    except MemoryError:  # in the runner's own code, with the student's hoard still alive
        os._exit(88)  # protocol.EXIT_OUT_OF_MEMORY
