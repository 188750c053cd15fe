"""The session API as the grader uses it, and what a controller finds around itself in the sandbox
(uid, limits, environment, descriptors, folders), in both isolation modes."""

from __future__ import annotations

import dataclasses
import json
import os
import time
from pathlib import Path

import pytest

from wblab.grade.sandbox import OBS_FIELDS, Limits, SandboxSession, SubmissionFailed, bubblewrap_available
from wblab.grade.sandbox import isolation as iso

MODES = [
    pytest.param("bubblewrap", marks=pytest.mark.skipif(
        not bubblewrap_available(), reason="bubblewrap does not run on this machine")),
    "process",
]
LIMITS = Limits(cpu_per_scenario=2.0, cpu_total=8.0, cpu_start=4.0, idle_seconds=2.0,
                memory_bytes=512 << 20, file_size_bytes=1 << 20, open_files=48, processes=12,
                output_bytes=64 << 10, tmp_bytes=2 << 20)
IS_ROOT = os.geteuid() == 0


def obs(t: float, theta_ref: float = 0.1) -> list[float]:
    return [t, 0.0, 0.05, 0.0, 0.0, 0.0, 0.0, theta_ref, 0.2, 0.01, 0.02, 0.03, 0.1, 0.2, 9.8]


def write(tmp_path: Path, source: str, name: str = "controller.py") -> Path:
    folder = tmp_path / f"sub{len(list(tmp_path.iterdir()))}"
    folder.mkdir()
    (folder / name).write_text(source)
    return folder


def session(path: Path, mode: str, n: int = 1, **kw) -> SandboxSession:
    kw.setdefault("limits", LIMITS)
    kw.setdefault("controller_params", {"kp": 1.5})
    return SandboxSession(path, kind=kw.pop("kind", "python"), ts=0.01, n_scenarios=n, isolation=mode, **kw)


ECHO = """
class Controller:
    def __init__(self, params, ts):
        self.kp, self.ts, self.calls = params.kp, ts, 0

    def update(self, t, state, ref):
        self.calls += 1
        assert isinstance(state, tuple) and len(state) == 6 and isinstance(ref, tuple)
        return self.kp * ref[0] + self.calls, t + self.ts + state[1]
"""


@pytest.mark.parametrize("mode", MODES)
def test_lock_step_with_an_active_mask(tmp_path, mode):
    with session(write(tmp_path, ECHO), mode, n=3) as s:
        s.start()
        assert s.isolation == mode
        first = s.step([obs(0.0, 0.1), obs(0.0, 0.2), obs(0.0, 0.3)])
        assert first == [(1.5 * 0.1 + 1, 0.01 + 0.05), (1.5 * 0.2 + 1, 0.01 + 0.05),
                         (1.5 * 0.3 + 1, 0.01 + 0.05)]
        second = s.step([obs(0.01)] * 3, active=[False, True, False])
        assert second[0] is None and second[2] is None and second[1][0] == pytest.approx(1.5 * 0.1 + 2)
        third = s.step([obs(0.02)] * 3)
        assert [c[0] for c in third] == pytest.approx([0.15 + 2, 0.15 + 3, 0.15 + 2])  # own state each
        with pytest.raises(ValueError):
            s.step([obs(0.0)] * 2)
        with pytest.raises(ValueError):
            s.step([obs(0.0)[:5]] * 3)
    assert len(OBS_FIELDS) == 15


@pytest.mark.parametrize("mode", MODES)
def test_a_failed_scenario_stays_failed_and_a_failed_session_stays_failed(tmp_path, mode):
    src = """
import os
class Controller:
    made = 0
    def __init__(self, params, ts):
        self.k = Controller.made; Controller.made += 1; self.n = 0
    def update(self, t, state, ref):
        self.n += 1
        if self.k == 0: raise KeyError("gain")
        if self.n == 3: os._exit(9)
        return 1.0, 2.0
"""
    with session(write(tmp_path, src), mode, n=2) as s:
        s.start()
        assert s.step([obs(0.0)] * 2) == [None, (1.0, 2.0)]
        assert s.failures[0].kind == "exception" and "KeyError" in s.failures[0].message
        assert "controller.py:9" in s.failures[0].message
        assert s.step([obs(0.01)] * 2) == [None, (1.0, 2.0)]
        with pytest.raises(SubmissionFailed) as err:
            s.step([obs(0.02)] * 2)
        assert err.value.verdict.kind == "killed" and "status 9" in err.value.verdict.message
        assert err.value.verdict.scenario == 1  # the only active one
        with pytest.raises(SubmissionFailed):
            s.step([obs(0.03)] * 2)


@pytest.mark.parametrize("mode", MODES)
def test_the_idle_budget_counts_every_period(tmp_path, mode):
    src = """
import time
class Controller:
    def __init__(self, params, ts): pass
    def update(self, t, state, ref):
        time.sleep(0.3)
        return 1.0, 1.0
"""
    limits = dataclasses.replace(LIMITS, idle_seconds=1.0)
    t0 = time.monotonic()
    with session(write(tmp_path, src), mode, limits=limits) as s:
        s.start()
        with pytest.raises(SubmissionFailed) as err:
            for k in range(20):
                s.step([obs(k * 0.01)])
    # each period is well under the budget; together they are not. Sleeping is the submission's
    # own doing whatever the load, so the count of periods is the same on a busy machine.
    v = err.value.verdict
    assert v.kind == "timeout" and 3 <= k <= 5 and "without using the CPU" in v.message, (k, v)
    assert v.message.startswith(f"t = {k * 0.01:.3f} s: ")  # the time in the flight
    assert time.monotonic() - t0 < 1.0 + LIMITS.cpu_start + 30


@pytest.mark.parametrize("mode", MODES)
def test_the_cpu_budget_counts_every_period(tmp_path, mode):
    src = """
import time
class Controller:
    def __init__(self, params, ts): pass
    def update(self, t, state, ref):
        end = time.thread_time() + 0.3   # 0.3 s of this process's own CPU time, whatever the load
        while time.thread_time() < end:
            pass
        return 1.0, 1.0
"""
    limits = dataclasses.replace(LIMITS, cpu_per_scenario=1.0)
    with session(write(tmp_path, src), mode, limits=limits) as s:
        s.start()
        with pytest.raises(SubmissionFailed) as err:
            for k in range(20):
                s.step([obs(k * 0.01)])
        used = s.cpu_used
    v = err.value.verdict
    assert v.kind == "timeout" and "of CPU time" in v.message and k == 3, (k, v)
    assert 1.0 < used < 1.6



@pytest.mark.parametrize("mode", MODES)
def test_what_the_controller_finds_around_it(tmp_path, mode):
    src = r"""
import json, os, resource, sys
facts = {
    "uid": os.getuid(), "euid": os.geteuid(), "gid": os.getgid(), "groups": os.getgroups(),
    "env": sorted(os.environ), "cwd": os.getcwd(), "home": os.environ.get("HOME"),
    "fds": {f: (os.readlink("/proc/self/fd/" + f) if os.path.exists("/proc/self/fd/" + f) else "")
            for f in os.listdir("/proc/self/fd")},
    "as": resource.getrlimit(resource.RLIMIT_AS), "nproc": resource.getrlimit(resource.RLIMIT_NPROC),
    "nofile": resource.getrlimit(resource.RLIMIT_NOFILE), "fsize": resource.getrlimit(resource.RLIMIT_FSIZE),
    "stdin": os.read(0, 10).decode(), "hashseed": os.environ.get("PYTHONHASHSEED"),
    "oom": open("/proc/self/oom_score_adj").read().strip(),
    "blas": os.environ.get("OPENBLAS_NUM_THREADS"), "sub_writable": os.access(os.path.dirname(__file__), os.W_OK),
}
with open(os.path.join(os.environ["HOME"], "scratch.txt"), "w") as f:
    f.write("ok")
try:
    with open(os.path.join(os.environ["TMPDIR"], "big.bin"), "wb") as f:
        for _ in range(16):
            f.write(b"x" * (1 << 19))
    facts["big"] = "written"
except OSError as exc:
    facts["big"] = type(exc).__name__
try:
    os.setuid(0); facts["setuid0"] = "worked"
except OSError:
    facts["setuid0"] = "refused"
print("FACTS" + json.dumps(facts))
class Controller:
    def __init__(self, params, ts): pass
    def update(self, t, state, ref): return 1.0, 1.0
"""
    with session(write(tmp_path, src), mode) as s:
        s.start()
        s.step([obs(0.0)])
        out = s.stdout
        assert s.seccomp == (os.uname().machine in ("x86_64", "aarch64"))
    facts = json.loads(out.split("FACTS", 1)[1].splitlines()[0])
    # stdio, the two channel pipes, the listing's own (closed) descriptor, and in process mode the
    # interpreter's prefix when the uid drop needs it (child_confine.reroute_unreachable_imports)
    extra = {fd: what for fd, what in facts["fds"].items() if int(fd) > 2}
    assert sorted(facts["fds"], key=int)[:3] == ["0", "1", "2"]
    assert sum(what.startswith("pipe:") for what in extra.values()) == 2
    others = [what for what in extra.values() if not what.startswith("pipe:") and what]
    assert others == [] or (mode == "process" and others == [os.path.realpath(os.sys.base_prefix)])
    assert facts["as"] == [LIMITS.memory_bytes] * 2 and facts["nproc"] == [LIMITS.processes] * 2
    assert facts["nofile"] == [LIMITS.open_files] * 2 and facts["fsize"] == [LIMITS.file_size_bytes] * 2
    assert facts["stdin"] == "" and facts["hashseed"] == "0" and facts["blas"] == "1"
    assert facts["oom"] == "1000"
    assert "WBLAB" not in " ".join(facts["env"]) and "PYTEST_CURRENT_TEST" not in facts["env"]
    assert facts["cwd"] == facts["home"] and facts["sub_writable"] is False
    if IS_ROOT:
        assert facts["uid"] == facts["euid"] == s.uid != 0 and facts["groups"] == []
        assert facts["setuid0"] == "refused"
    if mode == "bubblewrap":
        assert facts["home"] == "/tmp" and facts["big"] == "OSError"  # the 2 MiB tmpfs is full
    else:
        assert facts["big"] == "OSError"  # RLIMIT_FSIZE (1 MiB) on the private disk folder


@pytest.mark.parametrize("mode", MODES)
def test_runs_are_deterministic(tmp_path, mode):
    src = """
import random
WORDS = {"alpha", "beta", "gamma", "delta", "epsilon"}
class Controller:
    def __init__(self, params, ts): self.order = "".join(w[0] for w in WORDS)
    def update(self, t, state, ref):
        return random.random(), float(hash(self.order) % 1000)
"""
    path = write(tmp_path, src)
    runs = []
    for seed in (0, 0, 5):
        with session(path, mode, options={"seed": seed}) as s:
            s.start()
            runs.append([s.step([obs(k * 0.01)]) for k in range(3)])
    assert runs[0] == runs[1] and runs[0] != runs[2]


def test_a_sandbox_that_cannot_start_is_infrastructure(tmp_path, monkeypatch):
    monkeypatch.setattr(iso, "python_executable", lambda: "/bin/false")
    with session(write(tmp_path, ECHO), "process") as s:
        with pytest.raises(SubmissionFailed) as err:
            s.start()
    v = err.value.verdict
    assert v.kind == "infrastructure" and "not your submission" in v.message


def test_explicit_bubblewrap_requires_it(tmp_path, monkeypatch):
    monkeypatch.setattr("wblab.grade.sandbox.sandboxed.bubblewrap_available", lambda: False)
    with pytest.raises(RuntimeError):
        session(write(tmp_path, ECHO), "bubblewrap")
    assert session(write(tmp_path, ECHO), "auto").isolation == "process"


def test_the_temp_folder_is_removed(tmp_path):
    with session(write(tmp_path, ECHO), "process") as s:
        s.start()
        private = s._tmp
        assert private.exists()
    assert not private.exists()


MATHSCRIPT = """
Variable1 = Variable1 + 1;
CommandL = Gain1 + Variable1;
CommandR = PitchSetpoint + dt + ElapsedTime + GyroZ;
"""


@pytest.mark.parametrize("mode", MODES)
def test_mathscript_controller(tmp_path, mode):
    pytest.importorskip("wblab.mathscript.compiler")
    path = write(tmp_path, MATHSCRIPT, "controller.m")
    with session(path, mode, n=2, kind="mathscript", controller_params={}, options={"gains": [5.0]}) as s:
        s.start()
        out = [s.step([obs(k * 0.01, 0.1), obs(k * 0.01, 0.2)]) for k in range(3)]
    assert [c[0][0] for c in out] == [6.0, 7.0, 8.0]  # Variable1 carried from call to call
    # set points in degrees, dt and ElapsedTime in ms, the IMU as measured
    assert out[1][0][1] == pytest.approx(5.729577951308233 + 10.0 + 10.0 + 0.03)
    assert out[1][1][1] == pytest.approx(11.459155902616466 + 10.0 + 10.0 + 0.03)


@pytest.mark.parametrize("mode", MODES)
def test_mathscript_errors_name_the_line(tmp_path, mode):
    pytest.importorskip("wblab.mathscript.compiler")
    path = write(tmp_path, "CommandL = = 1;\nCommandR = 0;\n", "controller.m")
    with session(path, mode, kind="mathscript", controller_params={}) as s:
        with pytest.raises(SubmissionFailed) as err:
            s.start()
    assert err.value.verdict.kind == "syntax_error" and err.value.verdict.message.startswith("controller.m:1:")


def test_mathscript_names_are_the_interface_table():
    interface = pytest.importorskip("wblab.mathscript.interface")
    from wblab.grade.sandbox.child_adapters import _node_inputs

    fed = set(_node_inputs([0.0] * 15, 0.01))
    gains_and_state = {n for n in interface.INPUT_NAMES if n.startswith("Gain")} | set(interface.STATE_NAMES)
    assert fed | gains_and_state == set(interface.INPUT_NAMES)


@pytest.mark.parametrize("mode", MODES)
def test_mathscript_run_time_errors_fail_that_scenario(tmp_path, mode):
    pytest.importorskip("wblab.mathscript.compiler")
    path = write(tmp_path, "k = 0;\nwhile 1\n  k = k + 1;\nend\nCommandL = k;\nCommandR = 0;\n", "controller.m")
    with session(path, mode, kind="mathscript", controller_params={}) as s:
        s.start()
        assert s.step([obs(0.0)]) == [None]
    v = s.failures[0]
    assert v.kind == "exception" and "controller.m:2:" in v.message and "sandbox" not in v.message
