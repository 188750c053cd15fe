"""The Lab 1–3 diagnoses (wblab.grade.models.diagnose): every mistake of the library, built here
the way a student would write it, comes back as exactly its diagnosis and equation; the reference
and wrong models outside the library get none; two mistakes at once give both.

Samples are drawn from a seed (hypothesis explores the seeds) with wide ranges: every angle and
rate bounded away from 0, large roll and pitch together, saturated PWM among the inputs.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from symbolic import derive, param_args

from wblab import dynamics as dyn
from wblab.grade.models import reference, terms
from wblab.grade.models.diagnose import diagnose_dynamics, diagnose_key_points, diagnose_rotation
from wblab.grade.models.diagnose_dynamics import MISTAKES, Dynamics, evaluate
from wblab.grade.models.diagnose_kinematics import rotation_mistakes
from wblab.params import Params

P = Params()
seeds = st.integers(0, 2**32 - 1)
prop = settings(max_examples=30, deadline=None)


# --- samplers -------------------------------------------------------------------------------

def _signed(rng, lo, hi, size):
    return rng.choice((-1.0, 1.0), size) * rng.uniform(lo, hi, size)


def _poses(seed, n=8):
    rng = np.random.default_rng(seed)
    return np.column_stack([_signed(rng, 0.2, 1.4, n), _signed(rng, 0.2, 1.4, n),
                            _signed(rng, 0.2, 3.0, n)])


def _points(seed, n=3):
    return _signed(np.random.default_rng(seed + 1), 0.2, 2.0, (3, n))


def _states(seed, n=12):
    rng = np.random.default_rng(seed)
    return np.column_stack([_signed(rng, 0.2, 1.3, (n, 3)), _signed(rng, 0.3, 3.0, (n, 3))])


def _inputs(model, seed, n=12):
    rng = np.random.default_rng(seed + 2)
    if model == "full":
        u = rng.uniform(-30.0, 130.0, (n, 2))
        u[0] = (-12.0, 117.0)  # at least one sample saturated at each end
        return u
    return np.column_stack([rng.uniform(0.5, 6.0, n), _signed(rng, 0.02, 0.5, n)])


# --- students, written as a student would -------------------------------------------------------

def _rx(a):
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def _ry(a):
    return np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])


def _rz(a):
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


_ROT = {"x": lambda a: _rx(a[0]), "y": lambda a: _ry(a[1]), "z": lambda a: _rz(a[2])}


def _student_R(pose, order="zyx", transpose=False, convert=None, flip=None):
    a = np.array(pose, dtype=float)
    if convert is not None:
        a = convert(a)
    if flip is not None:
        a[flip] = -a[flip]
    R = _ROT[order[0]](a) @ _ROT[order[1]](a) @ _ROT[order[2]](a)
    return R.T if transpose else R


ROTATION_STUDENTS = {  # library key -> how the student's R goes wrong
    **{f"order_{o}": {"order": o} for o in ("xyz", "xzy", "yxz", "yzx", "zxy")},
    "transposed": {"transpose": True},
    "degrees": {"convert": np.degrees},
    "radians_twice": {"convert": np.radians},
    "sign_phi": {"flip": 0}, "sign_theta": {"flip": 1}, "sign_psi": {"flip": 2},
}


def _student_key_points(pose, p, swap=False, ahead=False, arm_points=("counterweight",), **wrong_R):
    """Figure 1.7's points; ``arm_points`` are placed by the arm's rotation (the rod yaws and
    pitches but does not roll), the others by the head's R; rotors ride on the head."""
    R = _student_R(pose, **wrong_R)
    arm = _student_R((0.0, pose[1], pose[2]), **wrong_R)
    side = -1.0 if swap else 1.0
    on_rod = arm if "head" in arm_points else R
    head = on_rod @ [p.l1, 0, 0]
    if "head" in arm_points:
        left, right = head + R @ [0, -side * p.d, 0], head + R @ [0, side * p.d, 0]
    else:
        left, right = R @ [p.l1, -side * p.d, 0], R @ [p.l1, side * p.d, 0]
    weight = (arm if "counterweight" in arm_points else R) @ [p.l2 if ahead else -p.l2, 0, 0]
    return {"head": head, "left_rotor": left, "right_rotor": right, "counterweight": weight}


ARM_POINTS = [(), ("counterweight",), ("head", "counterweight")]


def _key_points_batch(poses, p, **kw):
    each = [_student_key_points(a, p, **kw) for a in poses]
    return {n: np.array([e[n] for e in each]) for n in reference.KEY_POINTS}


def _student_full(x, pwm, p, swap=False, convert=None, clip=True, km=True, printed_c2=False,
                  reads_lab2=False, writes_lab2=False, simplified=False, extra=None):
    """A Lab 3 f built from eq. 3.3's pieces, with the mistakes a student makes."""
    if reads_lab2:
        phi, dphi, theta, dtheta, psi, dpsi = x
    else:
        phi, theta, psi, dphi, dtheta, dpsi = x
    u_l, u_r = (pwm[1], pwm[0]) if swap else (pwm[0], pwm[1])
    if clip:
        u_l, u_r = min(max(u_l, 0.0), 100.0), min(max(u_r, 0.0), 100.0)
    k = p.km if km else 1.0
    f_l, f_r = k * u_l, k * u_r
    if convert is not None:
        phi, theta = convert(phi), convert(theta)
    if simplified:
        qdd = _simplified_accel(phi, dphi, dpsi, f_l + f_r, p.d * (f_l - f_r), p)
    else:
        M = np.array(dyn.mass_matrix(p, phi, theta))
        c = np.array(dyn.coriolis(p, phi, theta, dphi, dtheta, dpsi))
        if printed_c2:  # the guide's printed −2φ̇θ̇(J_z − J_y)s_φc_φ in place of +
            c[1] -= 4.0 * dphi * dtheta * (p.Jz - p.Jy) * math.sin(phi) * math.cos(phi)
        rhs = (np.array(dyn.generalized_forces(p, phi, theta, f_l, f_r)) - c
               - np.array(dyn.grad_potential(p, theta)))
        if extra is not None:
            rhs = rhs + extra(phi, theta, dphi, dtheta, dpsi, f_l, f_r)
        qdd = np.linalg.solve(M, rhs)
    if writes_lab2:
        return np.array([dphi, qdd[0], dtheta, qdd[1], dpsi, qdd[2]])
    return np.array([dphi, dtheta, dpsi, *qdd])


def _simplified_accel(phi, dphi, dpsi, F, tau, p, eq47=False):
    """Eqs. 2.7–2.8 as printed (or 2.7 with eq. 4.7's sign), θ̈ = 0."""
    s, c = math.sin(phi), math.cos(phi)
    sign = -1.0 if eq47 else 1.0
    ddphi = (sign * dpsi**2 * s * c * (p.Jy - p.Jz) + tau) / p.Jx
    den = p.m1 * p.l1**2 + p.m2 * p.l2**2 + p.Jy * s**2 + p.Jz * c**2
    ddpsi = (-2.0 * dpsi * dphi * s * c * (p.Jy - p.Jz) + p.l1 * F * s) / den
    return np.array([ddphi, 0.0, ddpsi])


def _student_simplified(x, force, torque, p, swap=False, convert=None, eq47=False,
                        reads_lab2=False, writes_lab2=False, full=False):
    """A Lab 2 f, with the mistakes a student makes."""
    if reads_lab2:
        phi, dphi, theta, dtheta, psi, dpsi = x
    else:
        phi, theta, psi, dphi, dtheta, dpsi = x
    f_l = force / 2 + (-torque if swap else torque) / (2 * p.d)
    f_r = force - f_l
    if convert is not None:
        phi, theta = convert(phi), convert(theta)
    if full:
        M = np.array(dyn.mass_matrix(p, phi, theta))
        rhs = (np.array(dyn.generalized_forces(p, phi, theta, f_l, f_r))
               - np.array(dyn.coriolis(p, phi, theta, dphi, dtheta, dpsi))
               - np.array(dyn.grad_potential(p, theta)))
        qdd = np.linalg.solve(M, rhs)
    else:
        qdd = _simplified_accel(phi, dphi, dpsi, f_l + f_r, p.d * (f_l - f_r), p, eq47)
    if writes_lab2:
        return np.array([dphi, qdd[0], dtheta, qdd[1], dpsi, qdd[2]])
    return np.array([dphi, dtheta, dpsi, *qdd])


def _run(model, states, inputs, **kw):
    if model == "full":
        return np.array([_student_full(x, u, P, **kw) for x, u in zip(states, inputs)])
    return np.array([_student_simplified(x, *u, P, **kw) for x, u in zip(states, inputs)])


def _reference(model, states, inputs):
    return _run(model, states, inputs)


DYNAMICS_STUDENTS = {  # (lab, library key) -> the student's mistake
    ("full", "swap_motors"): {"swap": True},
    ("full", "degrees"): {"convert": math.degrees},
    ("full", "radians_twice"): {"convert": math.radians},
    ("full", "no_clip"): {"clip": False},
    ("full", "no_km"): {"km": False},
    ("full", "printed_c2"): {"printed_c2": True},
    ("full", "reads_lab2"): {"reads_lab2": True},
    ("full", "writes_lab2"): {"writes_lab2": True},
    ("full", "other_model"): {"simplified": True},
    ("simplified", "swap_motors"): {"swap": True},
    ("simplified", "degrees"): {"convert": math.degrees},
    ("simplified", "radians_twice"): {"convert": math.radians},
    ("simplified", "eq47_sign"): {"eq47": True},
    ("simplified", "reads_lab2"): {"reads_lab2": True},
    ("simplified", "writes_lab2"): {"writes_lab2": True},
    ("simplified", "other_model"): {"full": True},
}


def _mistake(model, key):
    return next(m for m in MISTAKES[model] if m.key == key)


def _regular_degrees(states):
    """Degrees put θ anywhere: keep M(q) away from its singularity at cos θ = 0, where no two
    ways of computing q̈ agree to the diagnosis's tolerance (nor should they be asked to)."""
    return np.all(np.abs(np.cos(np.degrees(states[:, 1]))) > 0.05)


# --- the libraries against independent routes -------------------------------------------------

def test_the_term_library_sums_to_the_lagrangian():
    """Every row's terms add up to Q − c − ∂P/∂q of the sympy derivation, and each bracketed
    term's parts to the bracket: the shapes the fits claim are the equations' own."""
    sym, args = derive(), param_args(P)
    x = _states(7, n=20)
    u = _inputs("full", 7, n=20)
    f_l, f_r = np.clip(u, 0, 100).T * P.km
    v = terms.Vars.of(x, f_l, f_r, P)
    want = np.array([np.reshape(sym["Q"](xi[0], xi[1], xi[2], a, b, *args), 3)
                     - np.reshape(sym["c"](*xi, *args), 3) - np.reshape(sym["dP"](*xi, *args), 3)
                     for xi, a, b in zip(x, f_l, f_r)])
    for i, row in enumerate(terms.ROWS):
        np.testing.assert_allclose(terms.row_total("full", row, v, P), want[:, i], rtol=1e-10, atol=1e-12)
        for whole in (t for t in terms.TERMS["full"][row] if t.part_of is None):
            parts = [t for t in terms.TERMS["full"][row] if t.part_of == whole.key]
            if parts:
                np.testing.assert_allclose(
                    sum(t.coefficient(P) * t.shape(v, P) for t in parts),
                    whole.coefficient(P) * whole.shape(v, P), rtol=1e-12, atol=1e-14)


def test_the_simplified_term_library_is_eqs_2_7_and_2_8():
    x, ft = _states(8), _inputs("simplified", 8)
    f_l, f_r = reference.split_force_torque(ft[:, 0], ft[:, 1], P)
    v = terms.Vars.of(x, f_l, f_r, P)
    qdd = np.array([_simplified_accel(xi[0], xi[3], xi[5], *u, P) for xi, u in zip(x, ft)])
    np.testing.assert_allclose(terms.row_total("simplified", "roll", v, P), P.Jx * qdd[:, 0], rtol=1e-12)
    np.testing.assert_allclose(terms.row_total("simplified", "yaw", v, P),
                               terms.yaw_inertia(v, P) * qdd[:, 2], rtol=1e-12)


@pytest.mark.parametrize("model", ["full", "simplified"])
def test_the_candidates_reference_is_the_reference(model):
    x, u = _states(9), _inputs(model, 9)
    np.testing.assert_array_equal(evaluate(Dynamics(model), model, P, x, u),
                                  [reference.f_full(a, b, P) if model == "full"
                                   else reference.f_simplified(a, *b, P) for a, b in zip(x, u)])
    np.testing.assert_allclose(_reference(model, x, u), evaluate(Dynamics(model), model, P, x, u),
                               rtol=1e-12, atol=1e-12)


# --- the reference gets nothing -----------------------------------------------------------------

@prop
@given(seeds)
def test_the_reference_gets_no_diagnosis(seed):
    poses, pts = _poses(seed), _points(seed)
    assert diagnose_rotation(poses, pts, np.array([reference.rotate(pts, *a) for a in poses])) == []
    # Round-off of another correct implementation (the student's own matrices) is no mistake.
    assert diagnose_rotation(poses, pts, np.array([_student_R(a) @ pts for a in poses])) == []
    assert diagnose_key_points(poses, _key_points_batch(poses, P), P) == []
    for model in ("full", "simplified"):
        x, u = _states(seed), _inputs(model, seed)
        assert diagnose_dynamics(model, P, x, u, _reference(model, x, u)) == []


@pytest.mark.parametrize("arm_points", ARM_POINTS)
@prop
@given(seed=seeds)
def test_rolling_the_rods_points_with_the_head_or_not_is_no_mistake(arm_points, seed):
    """Rx(φ) leaves the rod's axis in place: the counterweight (and the head) placed by R or by
    the arm's rotation are the same points."""
    poses = _poses(seed)
    got = _key_points_batch(poses, P, arm_points=arm_points)
    for name in reference.KEY_POINTS:
        np.testing.assert_allclose(got[name], [reference.key_points(*a, P)[name] for a in poses],
                                   atol=1e-14)
    assert diagnose_key_points(poses, got, P) == []


# --- every mistake of the library, alone --------------------------------------------------------

@pytest.mark.parametrize("key", sorted(ROTATION_STUDENTS))
@prop
@given(seed=seeds)
def test_each_wrong_rotation_gets_exactly_its_diagnosis(key, seed):
    poses, pts = _poses(seed), _points(seed)
    student = np.array([_student_R(a, **ROTATION_STUDENTS[key]) @ pts for a in poses])
    want = next(m for m in rotation_mistakes("your rotate", "rotation") if m.key == key)
    got = diagnose_rotation(poses, pts, student)
    assert [(d.equation, d.message) for d in got] == [("rotation", want.message)]
    assert got[0].evidence < 1e-9


def test_the_yaw_first_message_names_both_orders():
    poses, pts = _poses(3), _points(3)
    got = diagnose_rotation(poses, pts, np.array([_rx(a[0]) @ _ry(a[1]) @ _rz(a[2]) @ pts for a in poses]))
    assert got[0].message == ("your rotate applied yaw, then pitch, then roll (R = Rx(φ)Ry(θ)Rz(ψ)); "
                              "the guide's order is roll, then pitch, then yaw: R = Rz(ψ)Ry(θ)Rx(φ)")


KEY_POINT_STUDENTS = {**ROTATION_STUDENTS, "rotors_swapped": {"swap": True},
                      "counterweight_ahead": {"ahead": True}}


@pytest.mark.parametrize("arm_points", ARM_POINTS)
@pytest.mark.parametrize("key", sorted(KEY_POINT_STUDENTS))
@prop
@given(seed=seeds)
def test_each_wrong_key_point_model_gets_exactly_its_diagnosis(key, arm_points, seed):
    poses = _poses(seed)
    student = _key_points_batch(poses, P, arm_points=arm_points, **KEY_POINT_STUDENTS[key])
    got = diagnose_key_points(poses, student, P)
    assert len(got) == 1 and got[0].equation == "key_points"
    if key in ROTATION_STUDENTS:
        want = next(m for m in rotation_mistakes("your key points' rotation", "key_points") if m.key == key)
        assert got[0].message == want.message
    else:
        assert got[0].message.startswith({"rotors_swapped": "your left and right rotors are swapped",
                                          "counterweight_ahead": "your counterweight is on the head's side"}[key])


@pytest.mark.parametrize("model,key", sorted(DYNAMICS_STUDENTS))
@prop
@given(seed=seeds)
def test_each_wrong_dynamics_model_gets_exactly_its_diagnosis(model, key, seed):
    x, u = _states(seed), _inputs(model, seed)
    if key == "degrees" and model == "full":
        assume(_regular_degrees(x))
    got = diagnose_dynamics(model, P, x, u, _run(model, x, u, **DYNAMICS_STUDENTS[(model, key)]))
    want = _mistake(model, key)
    assert {d.message for d in got} == {want.message}
    assert [d.equation for d in got] == list(want.equations)
    assert all(d.evidence < 1e-6 for d in got)


def test_the_dynamics_messages_say_what_and_where():
    assert _mistake("full", "printed_c2").equations == ("pitch",)
    assert "−2φ̇θ̇(J_z − J_y)s_φc_φ" in _mistake("full", "printed_c2").message
    assert _mistake("full", "writes_lab2").message == (
        "your ẋ is in the order (φ, φ̇, θ, θ̇, ψ, ψ̇) (the guide's Lab 2 order); the contract's order "
        "is (φ, θ, ψ, φ̇, θ̇, ψ̇)")
    assert "eq. 4.7" in _mistake("simplified", "eq47_sign").message
    assert _mistake("full", "swap_motors").equations == ("roll", "yaw")  # τ is in both rows of Q
    assert _mistake("simplified", "swap_motors").equations == ("roll",)


def test_unclipped_pwm_is_said_only_when_a_sample_is_saturated():
    x = _states(11)
    inside = np.random.default_rng(0).uniform(5.0, 95.0, (len(x), 2))
    assert diagnose_dynamics("full", P, x, inside, _run("full", x, inside, clip=False)) == []
    # With the printed c₂ too, only the c₂ sign is said: the clipping is invisible on these samples.
    got = diagnose_dynamics("full", P, x, inside, _run("full", x, inside, clip=False, printed_c2=True))
    assert [d.message for d in got] == [_mistake("full", "printed_c2").message]
    saturated = inside.copy()
    saturated[3] = (104.0, 50.0)
    got = diagnose_dynamics("full", P, x, saturated, _run("full", x, saturated, clip=False))
    assert {d.message for d in got} == {_mistake("full", "no_clip").message}


# --- term shapes ------------------------------------------------------------------------------

def _mass(model, x):
    if model == "full":
        return np.array([dyn.mass_matrix(P, a[0], a[1]) for a in x])
    s, c = np.sin(x[:, 0]), np.cos(x[:, 0])
    out = np.zeros((len(x), 3, 3))
    out[:, 0, 0], out[:, 1, 1] = P.Jx, 1.0
    out[:, 2, 2] = P.m1 * P.l1**2 + P.m2 * P.l2**2 + P.Jy * s**2 + P.Jz * c**2
    return out


def _with_row_errors(model, x, u, errors):
    """The reference's ẋ with each row's right-hand side changed by errors[row] (N,)."""
    rhs = np.zeros((len(x), 3))
    for row, e in errors.items():
        rhs[:, terms.ROWS.index(row)] += e
    out = _reference(model, x, u)
    out[:, 3:] += np.linalg.solve(_mass(model, x), rhs[..., None])[..., 0]
    return out


def _vars(model, x, u):
    if model == "full":
        f_l, f_r = np.clip(u, 0, 100).T * P.km
    else:
        f_l, f_r = reference.split_force_torque(u[:, 0], u[:, 1], P)
    return terms.Vars.of(x, f_l, f_r, P)


ALL_TERMS = [(model, row, t.key) for model in ("full", "simplified")
             for row, ts in terms.TERMS[model].items() for t in ts]
# The wrong sign, a missing term, or another factor well away from those (and from 1, no mistake).
FACTORS = st.sampled_from([-1.0, 0.0]) | st.floats(-3.0, 3.0).filter(
    lambda f: min(abs(f - 1), abs(f), abs(f + 1)) > 0.05)


def _expected_words(model, row, t, factor):
    if factor == -1.0:
        return f"your {row} equation's {t.printed} term has the wrong sign (−1 × the right one)"
    if factor == 0.0:
        return f"your {row} equation is missing its {t.printed} term"
    return f"your {row} equation's {t.printed} term has the wrong factor ("


# The whole-model mistakes that are a single term's sign: their own message comes first.
_NAMED_FLIPS = {("full", "pitch.dphi_dth"): "printed_c2", ("simplified", "roll.dpsi2_sc"): "eq47_sign",
                ("simplified", "roll.torque"): "swap_motors"}


@pytest.mark.parametrize("model,row,key", ALL_TERMS)
@prop
@given(seed=seeds, factor=FACTORS)
def test_one_wrong_term_is_named_with_its_factor(model, row, key, seed, factor):
    x, u = _states(seed), _inputs(model, seed)
    t = terms.term(model, key)
    v = _vars(model, x, u)
    student = _with_row_errors(model, x, u, {row: (factor - 1.0) * t.coefficient(P) * t.shape(v, P)})
    got = diagnose_dynamics(model, P, x, u, student)
    assert len(got) == 1 and got[0].equation == row
    if factor == -1.0 and (model, key) in _NAMED_FLIPS:
        assert got[0].message == _mistake(model, _NAMED_FLIPS[(model, key)]).message
        return
    assert got[0].message.startswith(_expected_words(model, row, t, factor))
    if factor not in (-1.0, 0.0):
        assert float(got[0].message.split("(")[-1].split(" ×")[0].replace("−", "-")) == pytest.approx(factor, rel=1e-3)
    assert got[0].evidence < 1e-6


@pytest.mark.parametrize("model", ["full", "simplified"])
@prop
@given(seed=seeds, k=st.floats(0.1, 3.0), pick=st.integers(0, 10**6))
def test_a_term_from_another_row_is_named_extra(model, seed, k, pick):
    x, u = _states(seed), _inputs(model, seed)
    rows = list(terms.TERMS[model])
    row = rows[pick % len(rows)]
    own = {t.label for t in terms.TERMS[model][row]}
    others = [t for r in rows if r != row for t in terms.TERMS[model][r] if t.label not in own]
    t = others[pick % len(others)]
    v = _vars(model, x, u)
    scale = terms.row_scale(model, row, v, P) / np.linalg.norm(t.shape(v, P))
    got = diagnose_dynamics(model, P, x, u, _with_row_errors(model, x, u, {row: k * scale * t.shape(v, P)}))
    assert [d.equation for d in got] == [row]
    assert got[0].message.startswith(f"your {row} equation has an extra {t.label} term (")


@prop
@given(seed=seeds)
def test_gravity_without_cos_theta_and_with_sin_theta(seed):
    x, u = _states(seed), _inputs("full", seed)
    grav = (P.m1 * P.l1 - P.m2 * P.l2) * P.g

    def no_cos(phi, theta, *_):
        return np.array([0.0, grav * math.cos(theta) - grav, 0.0])

    def sin_theta(phi, theta, *_):
        return np.array([0.0, grav * math.cos(theta) - grav * math.sin(theta), 0.0])

    got = diagnose_dynamics("full", P, x, u, _run("full", x, u, extra=no_cos))
    assert [(d.equation, d.message) for d in got] == [
        ("pitch", "your pitch equation's gravity term is missing its cos θ: it is "
                  "(m1ℓ1 − m2ℓ2)g·cos θ (∂P/∂θ, guide §3.1)")]
    got = diagnose_dynamics("full", P, x, u, _run("full", x, u, extra=sin_theta))
    assert [d.equation for d in got] == ["pitch"] and "sin θ, the potential P itself" in got[0].message


def test_a_wrong_gravity_coefficient_is_a_factor_of_the_cos_theta_term():
    x, u = _states(5), _inputs("full", 5)
    grav = (P.m1 * P.l1 - P.m2 * P.l2) * P.g
    heavier = (P.m1 * P.l1 + P.m2 * P.l2) * P.g  # m2ℓ2 added, not subtracted
    got = diagnose_dynamics("full", P, x, u, _run(
        "full", x, u, extra=lambda phi, theta, *_: np.array([0.0, (grav - heavier) * math.cos(theta), 0.0])))
    assert [d.equation for d in got] == ["pitch"]
    assert got[0].message == (f"your pitch equation's gravity (m1ℓ1 − m2ℓ2)g·cosθ term has the wrong "
                              f"factor ({heavier / grav:.4g} × the right one)")


# --- rates and order ----------------------------------------------------------------------------

@pytest.mark.parametrize("model", ["full", "simplified"])
@prop
@given(seed=seeds)
def test_another_order_of_xdot_is_named(model, seed):
    x, u = _states(seed), _inputs(model, seed)
    ref = _reference(model, x, u)
    order = (1, 0, 2, 3, 5, 4)
    got = diagnose_dynamics(model, P, x, u, ref[:, order])
    assert [(d.equation, d.message) for d in got] == [
        ("rates", "your ẋ is in the order (θ, φ, ψ, φ̇, ψ̇, θ̇); the contract's order is (φ, θ, ψ, φ̇, θ̇, ψ̇)")]


@pytest.mark.parametrize("model", ["full", "simplified"])
@prop
@given(seed=seeds)
def test_rates_that_are_the_angles_are_named(model, seed):
    x, u = _states(seed), _inputs(model, seed)
    student = _reference(model, x, u)
    student[:, 0] = x[:, 0]
    student[:, 2] = x[:, 4]
    got = diagnose_dynamics(model, P, x, u, student)
    assert [(d.equation, d.message) for d in got] == [
        ("rates", "your ẋ[0] is φ and ẋ[2] is θ̇; ẋ[0:3] must be the state's rates (φ̇, θ̇, ψ̇) = state[3:6]")]


@prop
@given(seed=seeds)
def test_a_simplified_theta_ddot_that_is_not_zero_is_named(seed):
    x, u = _states(seed), _inputs("simplified", seed)
    student = _reference("simplified", x, u)
    student[:, 4] = -(P.m1 * P.l1 - P.m2 * P.l2) * P.g * np.cos(x[:, 1]) / (P.m1 * P.l1**2 + P.m2 * P.l2**2 + P.Jy)
    got = diagnose_dynamics("simplified", P, x, u, student)
    assert [d.equation for d in got] == ["pitch"] and "θ̈ = 0" in got[0].message


# --- two mistakes at once -----------------------------------------------------------------------

@prop
@given(seed=seeds)
def test_two_kinematics_mistakes_at_once_give_both(seed):
    poses, pts = _poses(seed), _points(seed)
    lib = {m.key: m.message for m in rotation_mistakes("your rotate", "rotation")}
    student = np.array([_student_R(a, order="xyz", convert=np.degrees) @ pts for a in poses])
    got = diagnose_rotation(poses, pts, student)
    assert {d.message for d in got} == {lib["order_xyz"], lib["degrees"]}
    got = diagnose_key_points(poses, _key_points_batch(poses, P, swap=True, transpose=True), P)
    assert len(got) == 2 and {d.equation for d in got} == {"key_points"}
    assert any("rotors are swapped" in d.message for d in got) and any("Rᵀ" in d.message for d in got)


@prop
@given(seed=seeds)
def test_two_whole_model_mistakes_at_once_give_both(seed):
    x, u = _states(seed), _inputs("full", seed)
    got = diagnose_dynamics("full", P, x, u, _run("full", x, u, swap=True, printed_c2=True))
    assert sorted((d.equation, d.message) for d in got) == sorted(
        [(eq, _mistake("full", "swap_motors").message) for eq in ("roll", "yaw")]
        + [("pitch", _mistake("full", "printed_c2").message)])
    xs, fs = _states(seed), _inputs("simplified", seed)
    got = diagnose_dynamics("simplified", P, xs, fs, _run("simplified", xs, fs, eq47=True, writes_lab2=True))
    assert {d.message for d in got} == {_mistake("simplified", "eq47_sign").message,
                                        _mistake("simplified", "writes_lab2").message}


@pytest.mark.parametrize("model", ["full", "simplified"])
@prop
@given(seed=seeds, f1=FACTORS, f2=FACTORS, pick=st.integers(0, 10**6))
def test_two_wrong_terms_in_different_rows_give_both(model, seed, f1, f2, pick):
    x, u = _states(seed), _inputs(model, seed)
    rows = list(terms.TERMS[model])
    r1, r2 = rows[pick % len(rows)], rows[(pick // 7 + 1 + pick % len(rows)) % len(rows)]
    assume(r1 != r2)
    t1 = terms.TERMS[model][r1][pick % len(terms.TERMS[model][r1])]
    t2 = terms.TERMS[model][r2][(pick // 11) % len(terms.TERMS[model][r2])]
    # A named whole-model flip would take both rows' place in one sentence; keep to plain terms.
    assume(not (f1 == -1.0 and (model, t1.key) in _NAMED_FLIPS))
    assume(not (f2 == -1.0 and (model, t2.key) in _NAMED_FLIPS))
    v = _vars(model, x, u)
    got = diagnose_dynamics(model, P, x, u, _with_row_errors(model, x, u, {
        r1: (f1 - 1.0) * t1.coefficient(P) * t1.shape(v, P),
        r2: (f2 - 1.0) * t2.coefficient(P) * t2.shape(v, P)}))
    assert sorted(d.equation for d in got) == sorted([r1, r2])
    by_row = {d.equation: d.message for d in got}
    assert by_row[r1].startswith(_expected_words(model, r1, t1, f1))
    assert by_row[r2].startswith(_expected_words(model, r2, t2, f2))


# --- never a false claim ------------------------------------------------------------------------

@prop
@given(seed=seeds, k=st.floats(0.05, 2.0), which=st.integers(0, 5))
def test_wrong_kinematics_outside_the_library_get_nothing(seed, k, which):
    poses, pts = _poses(seed), _points(seed)
    ref = np.array([reference.rotate(pts, *a) for a in poses])
    rng = np.random.default_rng(seed)
    scaled = ref.copy()
    scaled[:, which % 3, :] *= 1.0 + k
    extra_turn = np.array([reference.rotate(_rx(k) @ pts, *a) for a in poses])  # a body tilt
    noisy = ref * (1.0 + 1e-3 * rng.standard_normal(ref.shape))
    for student in (scaled, extra_turn, noisy):
        assert diagnose_rotation(poses, pts, student) == []
    kp = _key_points_batch(poses, P)
    kp["head"] = kp["head"] * (1.0 + k)
    assert diagnose_key_points(poses, kp, P) == []


_OUTSIDE = (  # extra terms no shape of the library has
    lambda phi, theta, dphi, dtheta, dpsi, fl, fr: dphi**3,
    lambda phi, theta, dphi, dtheta, dpsi, fl, fr: math.sin(3 * phi) * dtheta,
    lambda phi, theta, dphi, dtheta, dpsi, fl, fr: (fl - fr) * math.cos(theta) ** 3,
    lambda phi, theta, dphi, dtheta, dpsi, fl, fr: 1.0,
)


@pytest.mark.parametrize("model", ["full", "simplified"])
@prop
@given(seed=seeds, k=st.floats(0.05, 2.0), which=st.integers(0, 10**6))
def test_wrong_dynamics_outside_the_library_get_nothing(model, seed, k, which):
    x, u = _states(seed), _inputs(model, seed)
    ref = _reference(model, x, u)
    rng = np.random.default_rng(seed)
    rows = list(terms.TERMS[model])
    row = rows[which % len(rows)]
    shape = _OUTSIDE[which % len(_OUTSIDE)]
    f_l, f_r = (np.clip(u, 0, 100).T * P.km if model == "full"
                else reference.split_force_torque(u[:, 0], u[:, 1], P))
    extra = np.array([shape(a[0], a[1], a[3], a[4], a[5], b, c) for a, b, c in zip(x, f_l, f_r)])
    v = _vars(model, x, u)
    extra *= k * terms.row_scale(model, row, v, P) / np.linalg.norm(extra)
    scaled = ref.copy()
    scaled[:, 3 + which % 3] *= 1.0 + k
    rate_scaled = ref.copy()
    rate_scaled[:, which % 3] *= 1.0 + k
    noisy = ref * (1.0 + 1e-3 * rng.standard_normal(ref.shape))
    for student in (_with_row_errors(model, x, u, {row: extra}), scaled, rate_scaled, noisy):
        assert diagnose_dynamics(model, P, x, u, student) == []


def _flip_roll_dth2(x, u):
    t = terms.term("full", "roll.dth2_sc")
    return _with_row_errors("full", x, u, {"roll": -2.0 * t.coefficient(P) * t.shape(_vars("full", x, u), P)})


@pytest.mark.parametrize("pitch", [0.0, 0.01])
def test_shapes_collinear_over_the_samples_are_not_claimed(pitch):
    """With θ̇ = ψ̇ on every sample and θ = 0 (or within 0.01 of it), the roll row's
    θ̇²·sinφ·cosφ and ψ̇²·sinφ·cosφ·cos²θ are the same numbers (or within ~3e-5 of the angle
    between them): an error of that shape cannot be pinned on either."""
    x, u = _states(4), _inputs("full", 4)
    x[:, 1] = pitch * np.random.default_rng(1).uniform(-1.0, 1.0, len(x))
    x[:, 4] = x[:, 5]
    assert diagnose_dynamics("full", P, x, u, _flip_roll_dth2(x, u)) == []
    x = _states(4)  # the same error, on samples that tell the two apart
    assert [d.equation for d in diagnose_dynamics("full", P, x, u, _flip_roll_dth2(x, u))] == ["roll"]


def test_a_shape_seen_on_two_samples_is_not_claimed():
    x = _states(6)
    x[2:, 4] = 0.0  # θ̇ ≠ 0 on two samples only
    u = _inputs("full", 6)
    t = terms.term("full", "roll.dth2_sc")
    student = _with_row_errors("full", x, u, {"roll": -2.0 * t.coefficient(P) * t.shape(_vars("full", x, u), P)})
    assert diagnose_dynamics("full", P, x, u, student) == []


def test_rotations_the_samples_cannot_tell_apart_are_not_claimed():
    """With φ = 0 on every pose, Rx(φ)Ry(θ)Rz(ψ) and Ry(θ)Rx(φ)Rz(ψ) are the same matrices."""
    poses, pts = _poses(2), _points(2)
    poses[:, 0] = 0.0
    student = np.array([_student_R(a, order="xyz") @ pts for a in poses])
    assert diagnose_rotation(poses, pts, student) == []


def test_a_negligible_error_is_not_claimed():
    """A gravity coefficient off by 1e-7 of itself (ẋ off by more than round-off, but the row by
    less than NEGLIGIBLE of its terms) is below what a diagnosis is worth; off by 1e-3, it is named."""
    x, u = _states(1), _inputs("full", 1)
    t = terms.term("full", "pitch.gravity")
    v = _vars("full", x, u)
    for eps, want in ((1e-7, []), (1e-3, ["your pitch equation's gravity (m1ℓ1 − m2ℓ2)g·cosθ term has "
                                          "the wrong factor (1.001 × the right one)"])):
        student = _with_row_errors("full", x, u, {"pitch": eps * t.coefficient(P) * t.shape(v, P)})
        assert [d.message for d in diagnose_dynamics("full", P, x, u, student)] == want


# --- what the functions take --------------------------------------------------------------------

def test_non_numbers_get_no_diagnosis_and_wrong_shapes_are_refused():
    x, u = _states(1), _inputs("full", 1)
    bad = _reference("full", x, u)
    bad[3, 4] = np.nan
    assert diagnose_dynamics("full", P, x, u, bad) == []
    with pytest.raises(ValueError, match=r"student is \(12, 5\); expected \(12, 6\)"):
        diagnose_dynamics("full", P, x, u, bad[:, :5])
    with pytest.raises(ValueError, match="model is 'fast'"):
        diagnose_dynamics("fast", P, x, u, bad)
    poses, pts = _poses(1), _points(1)
    with pytest.raises(ValueError, match="expected"):
        diagnose_rotation(poses, pts, np.zeros((len(poses), 3)))
    with pytest.raises(ValueError, match="counterweight"):
        diagnose_key_points(poses, {"head": np.zeros((len(poses), 3))}, P)


@pytest.mark.parametrize("model", ["full", "simplified"])
@prop
@given(seed=seeds)
def test_a_rate_returned_as_zero_is_said_to_be_zero(model, seed):
    """Lab 2's θ̈ is 0 everywhere: an ẋ[1] of 0 is "0", never "θ̈" (the numbers cannot tell)."""
    x, u = _states(seed), _inputs(model, seed)
    student = _reference(model, x, u)
    student[:, 1] = 0.0
    got = diagnose_dynamics(model, P, x, u, student)
    assert [(d.equation, d.message) for d in got] == [
        ("rates", "your ẋ[1] is 0; ẋ[0:3] must be the state's rates (φ̇, θ̇, ψ̇) = state[3:6]")]
