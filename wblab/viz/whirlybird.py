"""The whirlybird as vertices and faces (guide §1.4, Figure 1.7), and the rotations that pose it
(guide §1.3).

Pure numpy, no drawing: the scene (``wblab.viz.scene``) and the tests both use these functions, so
what the tests check is exactly what is drawn. Frame (SPEC.md): origin at the pivot, i along the
rod toward the head, j to the right, k down; R = Rz(ψ) Ry(θ) Rx(φ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wblab.params import Params

# Guide §1.3/§1.4: NED (north, east, down) to the drawing frame (x to the viewer's right, y into
# the screen, z up). The only place the two frames meet.
NED_TO_PLOT = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])

# How each part moves: "ground" never moves; "arm" (rod, counterweight) yaws and pitches but
# does not roll, since the roll bearing sits at the head end; "head" (body, motors, rotors) also
# rolls about the rod, around the head's centre of mass.
FRAMES = ("ground", "arm", "head")

# Sizes Figure 1.7 does not give (thicknesses, the base): chosen for looks, as fractions of ℓ1 so
# that a smaller machine in a parameter file still looks in proportion.
_ROD_HALF = 0.014
_POST_HALF = 0.03
_PIVOT_HALF = 0.045
_BASE_HALF = (0.30, 0.30, 0.04)
_WEIGHT_HALF = (0.05, 0.07, 0.07)
_POD_HALF = (0.08, 0.06, 0.05)
_BAR_HALF = (0.02, 1.0, 0.02)  # j half-length is d itself (scaled below)
_MOTOR_HALF = (0.028, 0.028, 0.04)
_ROTOR_LIFT = 0.11  # rotor discs sit above the head's CoM (−k), like the real propellers
_ROTOR_SEGMENTS = 32

_BOX_FACES = np.array(
    [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
)


def rot_x(phi: float) -> np.ndarray:
    """Roll: rotation about i by φ (guide §1.3, R_roll)."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(theta: float) -> np.ndarray:
    """Pitch: rotation about j by θ (guide §1.3, R_pitch)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(psi: float) -> np.ndarray:
    """Yaw: rotation about k by ψ (guide §1.3, R_yaw)."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """R = Rz(ψ) Ry(θ) Rx(φ): roll first, then pitch, then yaw (guide §1.3, Lab 1 item 2)."""
    return rot_z(psi) @ rot_y(theta) @ rot_x(phi)


def ned_to_plot(points: np.ndarray) -> np.ndarray:
    """Points (..., 3) in NED to the drawing frame x right, y into the screen, z up (guide §1.3)."""
    return np.asarray(points) @ NED_TO_PLOT.T


def frame_transform(frame: str, phi: float, theta: float, psi: float, l1: float):
    """(R, p) such that a part's point v (NED, in its own frame) is at R·v + p (guide §3.1).

    ``ground``: identity. ``arm``: Rz(ψ)Ry(θ), so the counterweight at (−ℓ2, 0, 0) lands at
    Rz(ψ)Ry(θ)(−ℓ2, 0, 0). ``head``: points are given about the head's centre of mass, which sits
    at Rz(ψ)Ry(θ)(ℓ1, 0, 0), and the head also rolls: R = Rz(ψ)Ry(θ)Rx(φ).
    """
    if frame == "ground":
        return np.eye(3), np.zeros(3)
    arm = rot_z(psi) @ rot_y(theta)
    if frame == "arm":
        return arm, np.zeros(3)
    if frame == "head":
        return arm @ rot_x(phi), arm @ np.array([l1, 0.0, 0.0])
    raise ValueError(f"unknown frame {frame!r}; expected one of {FRAMES}")


@dataclass(frozen=True)
class Part:
    """One rigid piece drawn as a patch (guide §1.4): vertices (n, 3) in NED in its own frame,
    faces (m, k) as rows of vertex indices (every face of a part has k vertices, as the guide's
    patch requires), an RGB colour, and the frame it moves with (one of ``FRAMES``)."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    color: tuple[float, float, float]
    frame: str
    alpha: float = 1.0


def box(center, half) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and quadrilateral faces of an axis-aligned box (the guide's spacecraft body)."""
    c, h = np.asarray(center, float), np.asarray(half, float)
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    return c + signs * h, _BOX_FACES.copy()


def boxes(*pairs) -> tuple[np.ndarray, np.ndarray]:
    """Several boxes as one vertex/face set (one patch, one artist)."""
    verts, faces = [], []
    for center, half in pairs:
        v, f = box(center, half)
        faces.append(f + 8 * len(verts))
        verts.append(v)
    return np.vstack(verts), np.vstack(faces)


def disc(center, radius: float, n: int = _ROTOR_SEGMENTS) -> tuple[np.ndarray, np.ndarray]:
    """A propeller disc: an n-gon of ``radius`` in the i–j plane (its axis along k), one face."""
    a = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    ring = np.column_stack([radius * np.cos(a), radius * np.sin(a), np.zeros(n)])
    return np.asarray(center, float) + ring, np.arange(n)[None, :]


def whirlybird_parts(p: Params) -> tuple[Part, ...]:
    """The parts of Figure 1.7 sized from ``p`` (ℓ1, ℓ2, d, h, r): base and post on the ground,
    pivot at the origin, rod and counterweight on the arm, head body with motors, and two rotor
    discs at ∓d along body j (left rotor at −d, right rotor at +d)."""
    s = p.l1  # the look-only sizes scale with the machine

    def sc(half):
        return tuple(s * v for v in half)

    # The base is a slab on the ground, h below the pivot; thin enough to leave a post on a short
    # machine.
    base_h = (s * _BASE_HALF[0], s * _BASE_HALF[1], min(s * _BASE_HALF[2], 0.25 * p.h))
    parts = [
        Part("base", *box((0.0, 0.0, p.h - base_h[2]), base_h), (0.55, 0.55, 0.58), "ground"),
        Part("post", *box((0.0, 0.0, 0.5 * (p.h - 2 * base_h[2])),
                          (s * _POST_HALF, s * _POST_HALF, 0.5 * (p.h - 2 * base_h[2]))),
             (0.35, 0.35, 0.38), "ground"),
        Part("pivot", *box((0.0, 0.0, 0.0), (s * _PIVOT_HALF,) * 3), (0.1, 0.1, 0.1), "ground"),
        Part("rod", *box((0.5 * (p.l1 - p.l2), 0.0, 0.0),
                         (0.5 * (p.l1 + p.l2), s * _ROD_HALF, s * _ROD_HALF)),
             (0.75, 0.75, 0.78), "arm"),
        Part("counterweight", *box((-p.l2, 0.0, 0.0), sc(_WEIGHT_HALF)), (0.2, 0.25, 0.45), "arm"),
    ]
    motor_half = sc(_MOTOR_HALF)
    bar_half = (s * _BAR_HALF[0], p.d, s * _BAR_HALF[2])
    lift = -s * _ROTOR_LIFT
    parts.append(Part("head", *boxes(
        ((0.0, 0.0, 0.0), sc(_POD_HALF)),
        ((0.0, 0.0, 0.0), bar_half),
        ((0.0, -p.d, 0.5 * lift), motor_half),
        ((0.0, p.d, 0.5 * lift), motor_half),
    ), (0.95, 0.6, 0.15), "head"))
    # Navigation-light colours, so left and right can be told apart at a glance: red on the left
    # (port), green on the right (starboard).
    for name, side, color in (("rotor_left", -p.d, (0.85, 0.15, 0.15)),
                              ("rotor_right", p.d, (0.15, 0.7, 0.2))):
        parts.append(Part(name, *disc((0.0, side, lift), p.r), color, "head", 0.75))
    return tuple(parts)


def place(part: Part, phi: float, theta: float, psi: float, l1: float) -> np.ndarray:
    """The part's vertices in NED at pose (φ, θ, ψ) (guide §1.4, ``rotate`` then ``translate``)."""
    R, offset = frame_transform(part.frame, phi, theta, psi, l1)
    return part.vertices @ R.T + offset


def key_points(p: Params, phi: float, theta: float, psi: float) -> dict[str, np.ndarray]:
    """Where the named points of Figure 1.7 are in NED at pose (φ, θ, ψ): ``pivot``, ``head``
    (the head's CoM), ``counterweight``, ``rotor_left`` and ``rotor_right`` (the motor axes at
    ∓d along body j, level with the CoM), all by the same transforms the drawing uses."""
    R_arm, _ = frame_transform("arm", phi, theta, psi, p.l1)
    R_head, head = frame_transform("head", phi, theta, psi, p.l1)
    return {
        "pivot": np.zeros(3),
        "head": head,
        "counterweight": R_arm @ np.array([-p.l2, 0.0, 0.0]),
        "rotor_left": head + R_head @ np.array([0.0, -p.d, 0.0]),
        "rotor_right": head + R_head @ np.array([0.0, p.d, 0.0]),
    }


def polygons(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The faces as an (m, k, 3) array of corner points, the form a 3D patch collection takes."""
    return vertices[faces]


def face_normals(polys: np.ndarray) -> np.ndarray:
    """Unit normals (m, 3) of planar convex polygons (m, k, 3), from corners 0, 1 and k/2."""
    a = polys[:, 1] - polys[:, 0]
    b = polys[:, polys.shape[1] // 2] - polys[:, 0]  # far corner: n-gon edges are near parallel
    n = np.cross(a, b)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def view_extent(p: Params) -> tuple[float, float]:
    """(reach, depth): every pose fits within ``reach`` of the pivot, and the ground is ``depth``
    = h below it. The reach is the farthest of the rotor tips, the counterweight's corner and the
    base's corner."""
    head = np.hypot(p.l1 * (1.0 + _POD_HALF[0]), p.d + p.r)
    weight = p.l2 + p.l1 * np.linalg.norm(_WEIGHT_HALF)
    base = p.l1 * np.hypot(_BASE_HALF[0], _BASE_HALF[1])
    return 1.05 * max(head, weight, base), p.h
