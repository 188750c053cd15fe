"""An independent derivation of the whirlybird's equations of motion with sympy, straight from the
Lagrangian of guide §3 (positions, body rates, inertias) and virtual work for Q. Nothing here is
copied from the guide's printed M, c or Q, nor from wblab's code."""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

PARAM_NAMES = ("m1", "m2", "l1", "l2", "Jx", "Jy", "Jz", "g", "d")


def _rot(axis: str, a):
    c, s = sp.cos(a), sp.sin(a)
    if axis == "x":
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


@lru_cache(maxsize=1)
def derive():
    """Lambdified M(q), c(q, q̇), ∂P/∂q, Q(q, f_l, f_r), K and P, each taking the parameters too."""
    q = sp.symbols("phi theta psi")
    dq = sp.symbols("dphi dtheta dpsi")
    fl, fr = sp.symbols("f_l f_r")
    m1, m2, l1, l2, Jx, Jy, Jz, g, d = prm = sp.symbols(" ".join(PARAM_NAMES))
    phi, th, psi = q
    Ryaw_pitch = _rot("z", psi) * _rot("y", th)
    R = Ryaw_pitch * _rot("x", phi)
    p1 = Ryaw_pitch * sp.Matrix([l1, 0, 0])
    p2 = Ryaw_pitch * sp.Matrix([-l2, 0, 0])
    dqv = sp.Matrix(dq)
    v1 = p1.jacobian(q) * dqv
    v2 = p2.jacobian(q) * dqv
    # Body angular velocity from the skew matrix Rᵀ Ṙ.
    Rdot = sum((R.diff(qi) * dqi for qi, dqi in zip(q, dq)), sp.zeros(3))
    W = (R.T * Rdot).applyfunc(sp.simplify)
    w = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
    K = (m1 * (v1.T * v1)[0] + m2 * (v2.T * v2)[0] + (w.T * sp.diag(Jx, Jy, Jz) * w)[0]) / 2
    # k points down, so the height of a point is minus its k component.
    P = -m1 * g * p1[2] - m2 * g * p2[2]
    M = sp.hessian(K, dq)
    Mdot = sum((M.diff(qi) * dqi for qi, dqi in zip(q, dq)), sp.zeros(3))
    c = Mdot * dqv - sp.Matrix([K.diff(qi) for qi in q])
    dP = sp.Matrix([P.diff(qi) for qi in q])
    # Thrust along the body's −k at the rotors, at ∓d along the body's j (left is −j).
    head = p1
    pos_l = head + R * sp.Matrix([0, -d, 0])
    pos_r = head + R * sp.Matrix([0, d, 0])
    F_l = R * sp.Matrix([0, 0, -fl])
    F_r = R * sp.Matrix([0, 0, -fr])
    Q = sp.Matrix([(F_l.T * pos_l.diff(qi))[0] + (F_r.T * pos_r.diff(qi))[0] for qi in q])
    args = (*q, *dq, *prm)
    return {
        "M": sp.lambdify(args, M, "numpy"),
        "c": sp.lambdify(args, c, "numpy"),
        "dP": sp.lambdify(args, dP, "numpy"),
        "Q": sp.lambdify((*q, fl, fr, *prm), Q, "numpy"),
        "K": sp.lambdify(args, K, "numpy"),
        "P": sp.lambdify(args, P, "numpy"),
    }


def param_args(p) -> tuple[float, ...]:
    return tuple(getattr(p, n) for n in PARAM_NAMES)
