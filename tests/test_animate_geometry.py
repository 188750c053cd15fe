"""Lab 1's geometry: the rotations of guide §1.3 and where each part of Figure 1.7 goes."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wblab.params import Params
from wblab.viz.whirlybird import (
    NED_TO_PLOT,
    face_normals,
    frame_transform,
    key_points,
    ned_to_plot,
    place,
    polygons,
    rot_x,
    rot_y,
    rot_z,
    rotation,
    whirlybird_parts,
)

P = Params()
any_angle = st.floats(-2 * math.pi, 2 * math.pi, allow_nan=False)
pose = st.tuples(any_angle, any_angle, any_angle)
PARTS = {part.name: part for part in whirlybird_parts(P)}


def _is_rotation(R):
    return np.allclose(R @ R.T, np.eye(3), atol=1e-12) and np.isclose(np.linalg.det(R), 1.0)


@settings(max_examples=60, deadline=None)
@given(pose)
def test_every_rotation_is_orthonormal_with_det_one(angles):
    phi, theta, psi = angles
    for R in (rot_x(phi), rot_y(theta), rot_z(psi), rotation(phi, theta, psi)):
        assert _is_rotation(R)
    for frame in ("ground", "arm", "head"):
        assert _is_rotation(frame_transform(frame, phi, theta, psi, P.l1)[0])


@settings(max_examples=30, deadline=None)
@given(pose)
def test_rotation_order_is_roll_then_pitch_then_yaw(angles):
    phi, theta, psi = angles
    # Built independently: the guide's matrices of §1.3 written out, multiplied yaw·pitch·roll.
    c, s = math.cos, math.sin
    roll = np.array([[1, 0, 0], [0, c(phi), -s(phi)], [0, s(phi), c(phi)]])
    pitch = np.array([[c(theta), 0, s(theta)], [0, 1, 0], [-s(theta), 0, c(theta)]])
    yaw = np.array([[c(psi), -s(psi), 0], [s(psi), c(psi), 0], [0, 0, 1]])
    assert np.allclose(rotation(phi, theta, psi), yaw @ pitch @ roll, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(pose)
def test_pivot_and_base_never_move(angles):
    for name in ("base", "post", "pivot"):
        part = PARTS[name]
        assert part.frame == "ground"
        assert np.array_equal(place(part, *angles, P.l1), part.vertices)
    kp = key_points(P, *angles)
    assert np.array_equal(kp["pivot"], np.zeros(3))
    # The pivot is where the axes meet: the arm turns about it, so the origin stays put.
    R, offset = frame_transform("arm", *angles, P.l1)
    assert np.allclose(R @ np.zeros(3) + offset, 0.0)


@settings(max_examples=40, deadline=None)
@given(pose)
def test_head_and_counterweight_sit_where_section_3_1_puts_them(angles):
    phi, theta, psi = angles
    kp = key_points(P, phi, theta, psi)
    # p1 and p2 of guide §3.1, written out: roll does not move either centre of mass.
    ct, st_, cp, sp = math.cos(theta), math.sin(theta), math.cos(psi), math.sin(psi)
    assert np.allclose(kp["head"], [P.l1 * ct * cp, P.l1 * ct * sp, -P.l1 * st_], atol=1e-12)
    assert np.allclose(kp["counterweight"], [-P.l2 * ct * cp, -P.l2 * ct * sp, P.l2 * st_],
                       atol=1e-12)
    assert np.allclose(kp["head"], rot_z(psi) @ rot_y(theta) @ [P.l1, 0, 0], atol=1e-12)
    # The drawn counterweight is centred where the physics puts its point mass.
    cw = place(PARTS["counterweight"], phi, theta, psi, P.l1).mean(axis=0)
    assert np.allclose(cw, kp["counterweight"], atol=1e-12)
    head = place(PARTS["head"], phi, theta, psi, P.l1)
    pod = head[:8].mean(axis=0)  # the first box of the head is its body, centred on the CoM
    assert np.allclose(pod, kp["head"], atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(pose)
def test_rotors_are_d_either_side_of_the_head_along_body_j(angles):
    kp = key_points(P, *angles)
    j_body = rotation(*angles)[:, 1]
    assert np.allclose(kp["rotor_right"] - kp["head"], P.d * j_body, atol=1e-12)
    assert np.allclose(kp["rotor_left"] - kp["head"], -P.d * j_body, atol=1e-12)
    # The discs are drawn about the motor axes, radius r.
    for side, sign in (("rotor_left", -1), ("rotor_right", 1)):
        ring = place(PARTS[side], *angles, P.l1)
        centre = ring.mean(axis=0)
        assert np.allclose(np.linalg.norm(ring - centre, axis=1), P.r, atol=1e-12)
        axis = rotation(*angles)[:, 2]
        assert np.allclose(np.cross(centre - kp[side], axis), 0.0, atol=1e-12)


def test_yaw_of_90_degrees_points_the_head_east():
    kp = key_points(P, 0.0, 0.0, math.pi / 2)
    assert np.allclose(kp["head"], [0.0, P.l1, 0.0], atol=1e-12)  # +j, east / right in NED
    assert np.allclose(kp["counterweight"], [0.0, -P.l2, 0.0], atol=1e-12)


def test_positive_roll_lowers_the_right_rotor():
    level = key_points(P, 0.0, 0.0, 0.0)
    rolled = key_points(P, math.radians(20), 0.0, 0.0)
    assert rolled["rotor_right"][2] > level["rotor_right"][2] + 0.05  # NED z grows: lower
    assert rolled["rotor_left"][2] < level["rotor_left"][2] - 0.05
    assert rolled["rotor_right"][2] == pytest.approx(P.d * math.sin(math.radians(20)))
    assert np.allclose(level["rotor_left"], [P.l1, -P.d, 0.0])  # left is body −j


def test_positive_pitch_raises_the_head():
    theta = math.radians(15)
    kp = key_points(P, 0.0, theta, 0.0)
    assert kp["head"][2] == pytest.approx(-P.l1 * math.sin(theta))
    assert kp["head"][2] < 0 < kp["counterweight"][2]
    # and in the drawing frame "up" is +z
    assert ned_to_plot(kp["head"])[2] == pytest.approx(P.l1 * math.sin(theta))


def test_ned_to_plot_is_the_guides_matrix():
    assert np.array_equal(NED_TO_PLOT, [[0, 1, 0], [1, 0, 0], [0, 0, -1]])
    north, east, down = np.eye(3)
    assert np.array_equal(ned_to_plot(east), [1, 0, 0])  # x to the viewer's right
    assert np.array_equal(ned_to_plot(north), [0, 1, 0])  # y into the screen
    assert np.array_equal(ned_to_plot(down), [0, 0, -1])  # z up


def test_parts_follow_the_parameters():
    small = Params(l1=0.5, l2=0.2, d=0.1, h=0.4, r=0.05, m1=1.0, m2=1.0)
    parts = {p.name: p for p in whirlybird_parts(small)}
    base = parts["base"].vertices
    assert base[:, 2].max() == pytest.approx(small.h)  # the base sits on the ground, h below
    rod = parts["rod"].vertices
    assert rod[:, 0].min() == pytest.approx(-small.l2)
    assert rod[:, 0].max() == pytest.approx(small.l1)
    kp = key_points(small, 0.0, 0.0, 0.0)
    assert np.allclose(kp["rotor_right"], [0.5, 0.1, 0.0])
    ring = parts["rotor_right"].vertices
    assert np.allclose(np.linalg.norm(ring - ring.mean(axis=0), axis=1), 0.05)


def test_every_part_is_a_valid_patch():
    assert set(PARTS) == {"base", "post", "pivot", "rod", "counterweight", "head", "rotor_left",
                          "rotor_right"}
    for part in PARTS.values():
        assert part.faces.ndim == 2 and part.faces.shape[1] >= 3  # guide Lab 1 hint 3
        assert part.faces.min() >= 0 and part.faces.max() < len(part.vertices)
        polys = polygons(part.vertices, part.faces)
        n = face_normals(polys)
        assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
        # every face is planar: all its corners lie in the plane its normal defines
        assert np.allclose(np.einsum("fkc,fc->fk", polys - polys[:, :1], n), 0.0, atol=1e-12)
