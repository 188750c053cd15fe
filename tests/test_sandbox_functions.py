"""The batch protocol: a student's Lab 1-3 functions in the sandbox, a whole batch of calls per round
trip (``FunctionSession``), in both isolation modes; the strict VALUES parser; the conversion of
what a function returns; and the hostile ``f`` implementations of ``tests/hostile/f_*``.

The student files here are written from the guide the way a student would (numpy matrices, a
linear solve, the Christoffel form of c(q, q̇)), not from ``wblab.dynamics``, so agreeing with
``wblab.grade.models.reference`` to 1e-12 is a check of both routes.
"""

from __future__ import annotations

import dataclasses
import math
import os
import resource
import struct
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wblab.grade.models import reference
from wblab.grade.rubric import load_rubric
from wblab.grade.sandbox import (
    CallResult,
    FunctionSession,
    Limits,
    SubmissionFailed,
    bubblewrap_available,
)
from wblab.grade.sandbox import protocol as P
from wblab.grade.sandbox.child_adapters import BadOutput
from wblab.grade.sandbox.child_functions import numbers
from wblab.grade.sandbox.limits import from_rubric
from wblab.grade.sandbox.uids import processes_of
from wblab.errors import WblabError
from wblab.params import Params

ROOT = Path(__file__).resolve().parent.parent
HOSTILE = Path(__file__).parent / "hostile"
MODES = [
    pytest.param("bubblewrap", marks=pytest.mark.skipif(
        not bubblewrap_available(), reason="bubblewrap does not run on this machine")),
    "process",
]
LIMITS = Limits(cpu_per_call=0.05, cpu_total=8.0, cpu_start=4.0, idle_seconds=1.0,
                memory_bytes=512 << 20, output_bytes=16 << 10, tmp_bytes=2 << 20)
PARAMS = Params()
RNG_SEED = 20240914

KINEMATICS = '''
import numpy as np
from numpy import cos, sin


def rotate(points, phi, theta, psi):
    rx = np.array([[1, 0, 0], [0, cos(phi), -sin(phi)], [0, sin(phi), cos(phi)]])
    ry = np.array([[cos(theta), 0, sin(theta)], [0, 1, 0], [-sin(theta), 0, cos(theta)]])
    rz = np.array([[cos(psi), -sin(psi), 0], [sin(psi), cos(psi), 0], [0, 0, 1]])
    return rz @ (ry @ (rx @ points))


def key_points(phi, theta, psi, params):
    body = np.array([[params.l1, params.l1, params.l1, -params.l2],
                     [0.0, -params.d, params.d, 0.0],
                     [0.0, 0.0, 0.0, 0.0]])
    world = rotate(body, phi, theta, psi)
    return {"head": world[:, 0], "left_rotor": world[:, 1], "right_rotor": world[:, 2],
            "counterweight": world[:, 3]}
'''

SIMPLIFIED = '''
import numpy as np


def f(state, force, torque, params):
    phi, theta, psi, dphi, dtheta, dpsi = state
    p = params
    s, c = np.sin(phi), np.cos(phi)
    ddphi = (dpsi**2 * s * c * (p.Jy - p.Jz) + torque) / p.Jx
    ddpsi = ((-2 * dpsi * dphi * s * c * (p.Jy - p.Jz) + p.l1 * force * s)
             / (p.m1 * p.l1**2 + p.m2 * p.l2**2 + p.Jy * s**2 + p.Jz * c**2))
    return np.array([dphi, dtheta, dpsi, ddphi, 0.0, ddpsi])
'''

# The full model as M(q) q'' = Q - c - dP/dq with c from the derivatives of M (c_i = sum_jk
# (dM_ij/dq_k - 1/2 dM_jk/dq_i) q'_j q'_k), solved by numpy.
FULL = '''
import numpy as np


def mass(p, phi, theta):
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    mc = p.m1 * p.l1**2 + p.m2 * p.l2**2
    m23 = (p.Jy - p.Jz) * sp * cp * ct
    return np.array([[p.Jx, 0.0, -p.Jx * st],
                     [0.0, mc + p.Jy * cp**2 + p.Jz * sp**2, m23],
                     [-p.Jx * st, m23, (mc + p.Jy * sp**2 + p.Jz * cp**2) * ct**2 + p.Jx * st**2]])


def mass_derivatives(p, phi, theta):
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    mc = p.m1 * p.l1**2 + p.m2 * p.l2**2
    a = p.Jy - p.Jz
    d_phi = np.array([[0.0, 0.0, 0.0],
                      [0.0, -2 * a * sp * cp, a * (cp**2 - sp**2) * ct],
                      [0.0, a * (cp**2 - sp**2) * ct, 2 * a * sp * cp * ct**2]])
    d_theta = np.array([[0.0, 0.0, -p.Jx * ct],
                        [0.0, 0.0, -a * sp * cp * st],
                        [-p.Jx * ct, -a * sp * cp * st,
                         -2 * (mc + p.Jy * sp**2 + p.Jz * cp**2) * ct * st + 2 * p.Jx * st * ct]])
    return [d_phi, d_theta, np.zeros((3, 3))]


def f(state, pwm, params):
    p = params
    phi, theta, psi = state[:3]
    dq = np.asarray(state[3:], dtype=float)
    u = np.clip(np.asarray(pwm, dtype=float), 0.0, 100.0)
    fl, fr = p.km * u
    force, tau = fl + fr, p.d * (fl - fr)
    dm = mass_derivatives(p, phi, theta)
    mdot = sum(dm[k] * dq[k] for k in range(3))
    c = mdot @ dq - 0.5 * np.array([dq @ dm[i] @ dq for i in range(3)])
    grav = np.array([0.0, (p.m1 * p.l1 - p.m2 * p.l2) * p.g * np.cos(theta), 0.0])
    q = np.array([tau, p.l1 * force * np.cos(phi),
                  p.l1 * force * np.cos(theta) * np.sin(phi) - tau * np.sin(theta)])
    ddq = np.linalg.solve(mass(p, phi, theta), q - c - grav)
    return np.concatenate([dq, ddq])
'''

# Every accepted shape, one per call in turn (the counter makes a batch walk through them).
VARIANTS = (KINEMATICS.replace("def rotate(", "def _rotate(").replace("def key_points(", "def _key_points(")
            .replace("world = rotate(", "world = _rotate(")) + '''
from collections.abc import Mapping

CALLS = {"rotate": 0, "key_points": 0, "f": 0}


def turn(name, n):
    k = CALLS[name] % n
    CALLS[name] += 1
    return k


def rotate(points, phi, theta, psi):
    out = _rotate(points, phi, theta, psi)
    return [out, out.tolist(), np.asmatrix(out), tuple(map(tuple, out)), np.asfortranarray(out),
            list(out)][turn("rotate", 6)]


class Points(Mapping):
    def __init__(self, d):
        self.d = d

    def __getitem__(self, key):
        return self.d[key]

    def __iter__(self):
        return iter(self.d)

    def __len__(self):
        return len(self.d)


def key_points(phi, theta, psi, params):
    d = _key_points(phi, theta, psi, params)
    k = turn("key_points", 6)
    if k == 0:
        return d
    if k == 1:
        return {name: v.reshape(3, 1) for name, v in d.items()}
    if k == 2:
        return {name: v.reshape(1, 3) for name, v in d.items()}
    if k == 3:
        return {name: list(v) for name, v in d.items()}
    if k == 4:
        return {**{name: tuple(v) for name, v in d.items()}, "pivot": "extra keys are ignored"}
    return Points(d)


def f(state, pwm, params):
    out = np.asarray(state, dtype=float) * 2.0 + pwm[0] - pwm[1]
    return [out, out.reshape(6, 1), out.reshape(1, 6), list(out), tuple(out), np.asmatrix(out),
            [float(v) for v in out], out.astype(int)][turn("f", 8)]
'''


def write(tmp_path: Path, name: str, source: str) -> Path:
    folder = tmp_path / f"sub{len(list(tmp_path.iterdir()))}"
    folder.mkdir()
    (folder / name).write_text(source)
    return folder


def session(path: Path, mode: str, conventions, **kw) -> FunctionSession:
    kw.setdefault("limits", LIMITS)
    return FunctionSession(path, conventions=conventions, params=PARAMS.values(), isolation=mode, **kw)


def poses(n: int, rng) -> np.ndarray:
    """Angles with large roll and pitch together, wrapped yaw, and the exact corners."""
    out = rng.uniform([-1.5, -1.5, -4.0], [1.5, 1.5, 4.0], size=(n, 3))
    out[:4] = [[0.0, 0.0, 0.0], [math.pi / 2, 0.0, 0.0], [0.0, math.pi / 2, 0.0], [1.4, -1.4, math.pi]]
    return out


def states(n: int, rng) -> np.ndarray:
    """States with every rate nonzero; and inputs that saturate the PWM on both sides."""
    x = rng.uniform([-1.2, -1.0, -3.0, -2.0, -2.0, -2.0], [1.2, 1.0, 3.0, 2.0, 2.0, 2.0], size=(n, 6))
    u = rng.uniform(-30.0, 130.0, size=(n, 2))
    return np.hstack([x, u])


def close(a, b) -> None:
    np.testing.assert_allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=1e-12, atol=1e-12)


# --- correct submissions agree with the reference -------------------------------------------------

@pytest.mark.parametrize("mode", MODES)
def test_kinematics_agrees_with_the_reference_one_round_trip_per_batch(tmp_path, mode):
    rng = np.random.default_rng(RNG_SEED)
    angles = poses(32, rng)
    points = rng.uniform(-1.0, 1.0, size=(3, 5))
    with session(write(tmp_path, "kinematics.py", KINEMATICS), mode, ["rotate", "key_points"]) as s:
        s.start()
        assert s.isolation == mode and s.round_trips == 1  # INIT
        rot = s.call("rotate", [(*a, *points.ravel()) for a in angles], what="32 poses of 'random poses'")
        assert s.round_trips == 2  # the whole batch in one exchange
        keys = s.call("key_points", angles.tolist())
        assert s.round_trips == 3
        if os.geteuid() == 0:
            assert s.uid is not None and s.uid != 0
    assert rot.failure is None and rot.failed_row is None and len(rot.values) == 32
    assert keys.failure is None and len(keys.values) == 32
    for a, got_rot, got_keys in zip(angles, rot.values, keys.values):
        close(np.reshape(got_rot, (3, 5)), reference.rotate(points, *a))
        want = reference.key_points(*a, PARAMS)
        close(got_keys, np.concatenate([want[name] for name in reference.KEY_POINTS]))


@pytest.mark.parametrize("mode", MODES)
def test_dynamics_agree_with_the_reference_one_round_trip_per_batch(tmp_path, mode):
    rng = np.random.default_rng(RNG_SEED + 1)
    rows = states(64, rng)
    forces = np.column_stack([rows[:, :6], rng.uniform(0, 2, 64), rng.uniform(-0.2, 0.2, 64)])
    with session(write(tmp_path, "dynamics.py", SIMPLIFIED), mode, ["f_simplified"]) as s:
        s.start()
        simple = s.call("f_simplified", forces, what="64 states of 'general states'")
        assert s.round_trips == 2
    with session(write(tmp_path, "dynamics.py", FULL), mode, ["f_full"]) as s:
        s.start()
        full = s.call("f_full", rows)
        assert s.round_trips == 2 and s.accounting
    assert simple.failure is None and full.failure is None
    for row, got in zip(forces, simple.values):
        close(got, reference.f_simplified(row[:6], row[6], row[7], PARAMS))
    for row, got in zip(rows, full.values):
        close(got, reference.f_full(row[:6], row[6:], PARAMS))


@pytest.mark.parametrize("mode", MODES)
def test_every_accepted_shape_of_every_convention(tmp_path, mode):
    rng = np.random.default_rng(RNG_SEED + 2)
    angles = poses(12, rng)
    points = rng.uniform(-1.0, 1.0, size=(3, 4))
    rows = states(16, rng)
    with session(write(tmp_path, "variants.py", VARIANTS), mode, ["rotate", "key_points", "f_full"],
                 entry="variants.py") as s:
        s.start()
        rot = s.call("rotate", [(*a, *points.ravel()) for a in angles])
        keys = s.call("key_points", angles)
        fx = s.call("f_full", rows)
    assert (rot.failure, keys.failure, fx.failure) == (None, None, None)
    for a, got_rot, got_keys in zip(angles, rot.values, keys.values):
        close(np.reshape(got_rot, (3, 4)), reference.rotate(points, *a))
        want = reference.key_points(*a, PARAMS)
        close(got_keys, np.concatenate([want[name] for name in reference.KEY_POINTS]))
    for k, (row, got) in enumerate(zip(rows, fx.values)):
        want = row[:6] * 2.0 + row[6] - row[7]
        close(got, np.trunc(want) if k % 8 == 7 else want)  # the eighth shape is an int array


# --- hostile functions ----------------------------------------------------------------------------

def hostile(tmp_path: Path, case: str) -> Path:
    folder = tmp_path / case
    folder.mkdir()
    for src in (HOSTILE / case).iterdir():
        (folder / src.name).write_text(src.read_text())
    return folder


def ended_cleanly(s: FunctionSession) -> None:
    assert s.uid is None or processes_of(s.uid) == [], "processes of the session's uid outlived it"


def f_rows(n: int, u_l: float = 10.0) -> list[list[float]]:
    return [[0.1 * k, 0.2, 0.3, 0.4, 0.5, 0.6, u_l, 20.0] for k in range(n)]


@pytest.mark.parametrize("mode", MODES)
def test_a_raising_row_stops_the_batch_there_and_the_next_batch_works(tmp_path, mode):
    with session(hostile(tmp_path, "f_raises"), mode, ["f_full"]) as s:
        s.start()
        first = s.call("f_full", f_rows(10), what="10 states of 'general states'")  # row 6 has phi = 0.6
        again = s.call("f_full", f_rows(3))
        assert s.round_trips == 3
    assert first.failed_row == 6 and len(first.values) == 6
    assert first.values == [tuple(2.0 * v for v in r[:6]) for r in f_rows(6)]
    v = first.failure
    assert v.kind == "exception"
    assert v.message == ("dynamics.py:6: f() raised ZeroDivisionError: division by zero "
                         "(call 7 of 10: 10 states of 'general states')")
    assert "runner" not in v.message and "sandbox" not in v.message
    assert again.failure is None and len(again.values) == 3
    ended_cleanly(s)


BAD_RETURNS = [  # (u_l, words the message must hold), as tests/hostile/f_bad_returns orders them
    (1, "got an array of shape (3,)"), (2, "got None"), (3, "got a str"), (4, "got a dict"),
    (5, "got an array of shape (6,) holding complex numbers"), (6, "holding complex numbers"),
    (7, "got a float"), (8, "got a generator"), (9, "got an array of shape (6, 6)"),
    (10, "got an array of shape (2, 3)"), (11, "holding more than 6 numbers"), (12, "holding text"),
    (13, "got a set"),
]


@pytest.mark.parametrize("mode", MODES)
def test_bad_returns_are_bad_output_saying_what_came_back(tmp_path, mode):
    with session(hostile(tmp_path, "f_bad_returns"), mode, ["f_full"]) as s:
        s.start()
        results = [s.call("f_full", [f_rows(1, 0.0)[0], f_rows(1, u_l)[0]]) for u_l, _ in BAD_RETURNS]
        good = s.call("f_full", f_rows(4, 0.0))
    for (u_l, words), r in zip(BAD_RETURNS, results):
        assert r.failed_row == 1 and r.values == [(0.0,) * 6]
        assert r.failure.kind == "bad_output"
        assert r.failure.message.startswith("f() must return the 6 numbers of ẋ, ")
        assert words in r.failure.message, (u_l, r.failure.message)
    assert good == CallResult([(0.0,) * 6] * 4)
    ended_cleanly(s)


@pytest.mark.parametrize("mode", MODES)
def test_wrong_kinematics_shapes_and_missing_keys(tmp_path, mode):
    rows = [(k, 0.0, 0.0, *np.arange(12.0)) for k in range(4)]
    with session(hostile(tmp_path, "kin_bad_shapes"), mode, ["rotate", "key_points"]) as s:
        s.start()
        rot = [s.call("rotate", [rows[0], row]) for row in rows[1:]]
        keys = [s.call("key_points", [(0, 0, 0), (k, 0, 0)]) for k in range(1, 5)]
    expected = "rotate() must return the 3×4 world-frame points"
    for r, shape in zip(rot, ["(4, 3)", "(12,)", "(3, 3)"]):
        assert r.failed_row == 1 and r.values == [tuple(np.arange(12.0))]
        assert r.failure.kind == "bad_output" and r.failure.message.startswith(expected)
        assert f"got an array of shape {shape}" in r.failure.message
    messages = [r.failure.message for r in keys]
    assert all(r.failure.kind == "bad_output" and r.failed_row == 1 for r in keys)
    assert messages[0].startswith("key_points() returned no 'counterweight'")
    assert "key_points()['head'] must be a 3-vector" in messages[1] and "shape (4,)" in messages[1]
    assert "must return a mapping with head, left_rotor, right_rotor, counterweight, got a list" in messages[2]
    assert "got an array of shape (4, 3)" in messages[3]


@pytest.mark.parametrize("mode", MODES)
def test_nan_and_inf_pass_through_as_numbers(tmp_path, mode):
    with session(hostile(tmp_path, "f_nan"), mode, ["f_full"]) as s:
        s.start()
        r = s.call("f_full", f_rows(3))
    assert r.failure is None and len(r.values) == 3
    for k, row in enumerate(r.values):
        assert math.isnan(row[0]) and row[1] == math.inf and row[2] == -math.inf and math.isnan(row[5])
        assert row[3:5] == (0.0, 0.1 * k)


@pytest.mark.parametrize("mode", MODES)
def test_a_giant_answer_is_a_quick_bad_output(tmp_path, mode):
    # Converting any of them would take far more than 0.05 s of CPU and 512 MiB: a timeout or a
    # memory verdict. bad_output on every one is the proof that the size was checked first.
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with session(hostile(tmp_path, "f_giant"), mode, ["f_full"]) as s:
        s.start()
        results = [s.call("f_full", f_rows(1, u_l)) for u_l in range(5)]
    assert [r.failure.kind for r in results] == ["bad_output"] * 5
    assert "got an array of shape (100000000,)" in results[0].failure.message
    assert "got a list of 10000000 values" in results[2].failure.message
    assert "holding more than 6 numbers" in results[3].failure.message
    assert (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024 < 64  # MiB
    ended_cleanly(s)


@pytest.mark.parametrize("mode", MODES)
def test_changing_its_input_arrays_does_not_reach_later_rows(tmp_path, mode):
    rows = f_rows(8)
    with session(hostile(tmp_path, "f_mutates"), mode, ["f_full"]) as s:
        s.start()
        r = s.call("f_full", rows)
    assert r.failure is None
    assert r.values == [tuple(v + row[6] + 10.0 * row[7] for v in row[:6]) for row in rows]


@pytest.mark.parametrize("mode", MODES)
def test_sleeping_spends_the_idle_budget(tmp_path, mode):
    with session(hostile(tmp_path, "f_sleep"), mode, ["f_full"]) as s:
        s.start()
        with pytest.raises(SubmissionFailed) as err:
            s.call("f_full", f_rows(8), what="8 states of 'hover'")
        with pytest.raises(SubmissionFailed) as again:
            s.call("f_full", f_rows(1))
    v = err.value.verdict
    assert v.kind == "timeout" and again.value.verdict == v
    assert v.message.startswith("waited more than the ") and "in f() on a batch of 8 calls (8 states of 'hover')" in v.message
    assert "without using the CPU" in v.message
    ended_cleanly(s)


@pytest.mark.parametrize("mode", MODES)
def test_an_endless_loop_spends_the_batchs_cpu_budget(tmp_path, mode):
    with session(hostile(tmp_path, "f_loop"), mode, ["f_full"]) as s:
        s.start()
        with pytest.raises(SubmissionFailed) as err:
            s.call("f_full", f_rows(8), what="8 states of 'general states'")
        assert not s.machine_busy
    v = err.value.verdict
    assert v.kind == "timeout"
    assert v.message == (
        "f() used more CPU time on a batch of 8 calls (8 states of 'general states') than the 0.05 s "
        "per call the rubric allows (0.4 s) (an endless loop, or far too much work per call?)")
    assert s.cpu_used >= 0.4
    ended_cleanly(s)


@pytest.mark.parametrize("mode", MODES)
def test_os_exit_is_killed_and_stays_killed(tmp_path, mode):
    with session(hostile(tmp_path, "f_os_exit"), mode, ["f_full"]) as s:
        s.start()
        with pytest.raises(SubmissionFailed) as err:
            s.call("f_full", f_rows(4))
        with pytest.raises(SubmissionFailed) as again:
            s.call("f_full", f_rows(4))
    v = err.value.verdict
    assert v.kind == "killed" and again.value.verdict == v
    assert v.message == ("the process running dynamics.py exited (status 3) instead of answering; "
                         "f() must return, never call os._exit() or end the process")
    ended_cleanly(s)


@pytest.mark.parametrize("mode", MODES)
def test_a_print_flood_is_capped_and_times_out(tmp_path, mode):
    with session(hostile(tmp_path, "f_print_flood"), mode, ["f_full"]) as s:
        s.start()
        with pytest.raises(SubmissionFailed) as err:
            s.call("f_full", f_rows(2))
        out, errs = s.stdout, s.stderr
    assert err.value.verdict.kind == "timeout" and "printed" in err.value.verdict.message
    assert len(out) < LIMITS.output_bytes + 200 and len(errs) < LIMITS.output_bytes + 200
    assert "discarded" in out
    ended_cleanly(s)


@pytest.mark.parametrize("mode", MODES)
def test_hoarding_memory_is_a_memory_verdict(tmp_path, mode):
    with session(hostile(tmp_path, "f_memory"), mode, ["f_full"],
                 limits=dataclasses.replace(LIMITS, cpu_per_call=2.0)) as s:
        s.start()
        with pytest.raises(SubmissionFailed) as err:
            s.call("f_full", f_rows(2))
    assert err.value.verdict.kind == "memory"
    ended_cleanly(s)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("case, conventions, kind, words", [
    ("kin_missing", ["rotate", "key_points"], "import_error",
     "kinematics.py defines no function key_points(phi, theta, psi, params)"),
    ("f_syntax_error", ["f_full"], "syntax_error", "dynamics.py:3: syntax error"),
    ("f_forks", ["f_full"], "exception", "dynamics.py:5: running dynamics.py raised PermissionError"),
])
def test_files_that_cannot_load(tmp_path, mode, case, conventions, kind, words):
    with session(hostile(tmp_path, case), mode, conventions) as s:
        with pytest.raises(SubmissionFailed) as err:
            s.start()
        with pytest.raises(SubmissionFailed):
            s.call(conventions[0], [(0.0,) * 3])
    assert err.value.verdict.kind == kind
    assert err.value.verdict.message.startswith(words), err.value.verdict.message
    ended_cleanly(s)


def test_a_missing_file_is_an_import_error_naming_it(tmp_path):
    folder = write(tmp_path, "dynamics.py", SIMPLIFIED)
    with session(folder, "process", ["rotate"]) as s:
        with pytest.raises(SubmissionFailed) as err:
            s.start()
    assert err.value.verdict.kind == "import_error"
    assert err.value.verdict.message == "the submission has no kinematics.py"


def test_the_callers_mistakes_are_value_errors(tmp_path):
    with pytest.raises(ValueError):
        FunctionSession(tmp_path, conventions=["rotate", "f_full"], params={})  # two files: name one
    with pytest.raises(ValueError):
        FunctionSession(tmp_path, conventions=["f"], params={})
    with pytest.raises(ValueError):
        FunctionSession(tmp_path, conventions=[], params={})
    with session(write(tmp_path, "dynamics.py", SIMPLIFIED), "process", ["f_simplified"]) as s:
        with pytest.raises(RuntimeError):
            s.call("f_simplified", [(0.0,) * 8])  # not started
        s.start()
        for convention, rows in [("f_full", [(0.0,) * 8]), ("f_simplified", []),
                                 ("f_simplified", [(0.0,) * 7]), ("f_simplified", [(0.0,) * 8, (0.0,) * 9]),
                                 ("f_simplified", [(0.0,) * 8] * (P.MAX_BATCH // 48 + 1))]:
            with pytest.raises(ValueError):
                s.call(convention, rows)
        assert s.call("f_simplified", [(0.0,) * 8]).failure is None  # the session is intact


# --- the budget per call in a rubric ------------------------------------------------------------

def test_cpu_per_call_in_a_rubrics_limits(tmp_path):
    def rubric(line: str) -> Path:
        text = (ROOT / "rubrics" / "lab6.toml").read_text()
        head, _, rest = text.partition("[limits]")
        path = tmp_path / "lab6.toml"
        path.write_text(f"{head}[limits]\n{line}\n{rest[rest.index(chr(10) + '[[scenario]]'):]}")
        return path

    assert Limits().cpu_per_call == 0.05
    assert from_rubric(load_rubric(rubric("cpu_per_call = 0.2")).limits).cpu_per_call == 0.2
    with pytest.raises(WblabError, match="limits.cpu_per_call"):
        load_rubric(rubric("cpu_per_call = -1"))
    with pytest.raises(ValueError, match="cpu_per_call"):
        Limits(cpu_per_call=math.nan)


# --- the frames -------------------------------------------------------------------------------------

def test_the_key_points_cross_in_the_references_order():
    assert P.KEY_POINTS == reference.KEY_POINTS


def test_out_widths():
    assert [P.out_width(c, w) for c, w in [("rotate", 6), ("rotate", 3 + 3 * 7), ("key_points", 3),
                                           ("f_simplified", 8), ("f_full", 8)]] == [3, 21, 12, 6, 6]
    assert [P.out_width(c, w) for c, w in [("rotate", 3), ("rotate", 7), ("key_points", 4),
                                           ("f_full", 6), ("f", 8)]] == [None] * 5


def test_call_round_trip_and_the_size_bound():
    rows = [(1.0, -2.5, math.inf, 4.0, 5.0, 6.0, 7.0, 8.0), (0.0,) * 8]
    index, count, width, flat = P.decode_call(P.encode_call(3, rows, 8, 6))
    assert (index, count, width) == (3, 2, 8) and flat == rows[0] + rows[1]
    with pytest.raises(ValueError):
        P.encode_call(0, [(0.0,) * 8] * (P.MAX_BATCH // 64 + 1), 8, 6)  # the request is too large
    with pytest.raises(ValueError):
        P.encode_call(0, [(0.0,) * 3] * (P.MAX_BATCH // 96 + 1), 3, 12)  # its answer could be
    with pytest.raises(ValueError):
        P.encode_call(0, [(0.0,) * 8, (0.0,) * 7], 8, 6)
    with pytest.raises(ValueError):
        P.decode_values(b"", P.MAX_BATCH // 48 + 1, 6)


value_rows = st.lists(st.tuples(*[st.floats(allow_nan=True)] * 3), max_size=6)


@given(rows=value_rows, failed=st.booleans(), status=st.sampled_from([P.S_EXCEPTION, P.S_BAD_OUTPUT]),
       message=st.text(max_size=600), extra=st.integers(0, 3))
def test_values_round_trip(rows, failed, status, message, extra):
    flat = [v for r in rows for v in r]
    if failed:
        got = P.decode_values(P.encode_values(status, len(rows), flat, message), len(rows) + 1 + extra, 3)
        assert got[0] == status and got[2] == message.encode("utf-8", "replace")[:P.MAX_MESSAGE].decode(
            "utf-8", "ignore")
    else:
        got = P.decode_values(P.encode_values(P.S_OK, len(rows), flat), len(rows), 3)
        assert got[0] == P.S_OK and got[2] is None
    assert struct.pack(f"<{len(flat)}d", *[v for r in got[1] for v in r]) == struct.pack(f"<{len(flat)}d", *flat)


def _valid(payload: bytes, requested: int) -> bool:
    try:
        P.decode_values(payload, requested, 3)
        return True
    except P.ProtocolError:
        return False


@pytest.mark.parametrize("payload, requested", [
    (b"", 1),                                                                      # too short
    (struct.pack("<BI", P.S_OK, 1) + struct.pack("<3d", 1, 2, 3)[:-1], 1),          # a double cut short
    (struct.pack("<BI", P.S_OK, 0), 1),                                             # OK with fewer rows
    (struct.pack("<BI", P.S_OK, 2) + struct.pack("<6d", *range(6)), 1),             # answered > requested
    (struct.pack("<BI", P.S_OK, 1) + struct.pack("<3d", 1, 2, 3) + b"x", 1),        # trailing bytes
    (struct.pack("<BI", P.S_INACTIVE, 0) + P.encode_block(0, ""), 1),               # bad status
    (struct.pack("<BI", 9, 0) + P.encode_block(9, "x"), 1),                         # bad status
    (struct.pack("<BI", P.S_EXCEPTION, 1) + struct.pack("<3d", 1, 2, 3) + P.encode_block(2, "x"), 1),  # failure answering all
    (struct.pack("<BI", P.S_EXCEPTION, 0), 1),                                      # failure without its message
    (struct.pack("<BI", P.S_EXCEPTION, 0) + P.encode_block(P.S_BAD_OUTPUT, "x"), 1),  # a message of another code
    (struct.pack("<BI", P.S_BAD_OUTPUT, 0) + P.encode_block(3, "x") * 2, 1),         # two messages
    (struct.pack("<BI", P.S_OK, 1) + struct.pack("<3d", 1, 2, 3) + P.encode_block(2, "x"), 1),  # OK with a message
    (struct.pack("<BIH", P.S_EXCEPTION, 0, P.MAX_MESSAGE + 1) + b"x" * (P.MAX_MESSAGE + 1), 1),  # message too long
])
def test_malformed_values_are_protocol_errors(payload, requested):
    assert not _valid(payload, requested)


@settings(max_examples=300)
@given(payload=st.binary(max_size=200), requested=st.integers(0, 4))
def test_any_bytes_are_a_well_formed_answer_or_a_protocol_error(payload, requested):
    try:
        status, rows, message = P.decode_values(payload, requested, 3)
    except P.ProtocolError:
        return
    # What passes is consistent with what was asked and with its own bytes.
    assert all(len(r) == 3 for r in rows)
    if status == P.S_OK:
        assert len(rows) == requested and message is None
    else:
        assert status in (P.S_EXCEPTION, P.S_BAD_OUTPUT) and len(rows) < requested and message is not None
    assert P.encode_values(status, len(rows), [v for r in rows for v in r], message)[:5 + 24 * len(rows)] == \
        payload[:5 + 24 * len(rows)]


@given(good=st.tuples(value_rows, st.booleans()), cut=st.integers(1, 40), junk=st.binary(min_size=1, max_size=8),
       bump=st.integers(1, 3))
def test_a_damaged_good_answer_is_a_protocol_error(good, cut, junk, bump):
    rows, failed = good
    flat = [v for r in rows for v in r]
    status = P.S_EXCEPTION if failed else P.S_OK
    requested = len(rows) + (1 if failed else 0)
    payload = P.encode_values(status, len(rows), flat, "boom" if failed else None)
    assert _valid(payload, requested)
    assert not _valid(payload[:max(0, len(payload) - cut)], requested)  # truncated
    assert not _valid(payload + junk, requested)  # trailing bytes
    lying = bytearray(payload)
    struct.pack_into("<I", lying, 1, len(rows) + bump)  # claims more rows than it holds
    assert not _valid(bytes(lying), requested)


# --- the conversion of what came back, in this process ------------------------------------------

F_SHAPES = [(6,), (6, 1), (1, 6)]


@given(st.sampled_from(F_SHAPES), st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=6, max_size=6))
def test_numbers_accepts_each_shape_row_major(shape, values):
    got = numbers(np.array(values).reshape(shape), F_SHAPES, "f()")
    assert struct.pack("<6d", *got) == struct.pack("<6d", *values)


@given(st.integers(1, 9))
def test_numbers_reads_three_by_p_row_major(p):
    points = np.arange(3.0 * p).reshape(3, p)
    assert numbers(points, [(3, p)], "rotate()") == list(np.arange(3.0 * p))
    assert numbers(np.asfortranarray(points), [(3, p)], "rotate()") == list(np.arange(3.0 * p))
    if p != 3:
        with pytest.raises(BadOutput, match=rf"got an array of shape \({p}, 3\)"):
            numbers(points.T, [(3, p)], "rotate()")


class Evil:
    def __float__(self):
        raise RuntimeError("no")


@pytest.mark.parametrize("value, words", [
    ([Evil()] * 6, "that are not all numbers"),
    (np.array([1, 2, 3, 4, 5, "6"], dtype=object), "some of them text or complex numbers"),
    (np.zeros(6, dtype="datetime64[s]"), "holding dates"),
    (SimpleNamespace(), "got a SimpleNamespace"),
    ([[1.0, 2.0], [3.0]], "that is not an array of numbers"),
    ([[]] * 7, "got a list of 7 values"),
])
def test_numbers_refuses_what_is_not_six_real_numbers(value, words):
    with pytest.raises(BadOutput, match=words):
        numbers(value, F_SHAPES, "f()")
