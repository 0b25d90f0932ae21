"""Muscle path assembly: straight lines, pulleys, via points, paths that leave and re-enter the humerus, the
radius-safeguard tangent fallback, failures, the generalized moment-arm matrix, and the plain-Python mode."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from glenosim.geometry import status as st
from glenosim.geometry.paths import evaluate, moment_arm_matrix, muscle_geometry
from glenosim.kinematics.rotations import partial_angular_velocities, rot_x, rot_y, rot_z
from glenosim.model.arrays import (
    BODY_INDEX,
    HUMERUS,
    OBSTACLE_CYLINDER,
    OBSTACLE_NONE,
    OBSTACLE_STUB,
    WRAPPING_SOURCE,
    MuscleArrays,
)

THORAX = BODY_INDEX["thorax"]
GH = np.array([0.16, -0.03, 0.05])
NONE = (-1, np.zeros(3))


def pose(R_humerus=None):
    """Thorax, clavicle and scapula at identity, humerus rotated about GH (identity when not given)."""
    R_humerus = np.eye(3) if R_humerus is None else R_humerus
    body_R = np.stack([np.eye(3)] * 3 + [R_humerus])
    body_origin = np.zeros((4, 3))
    body_origin[3] = GH
    return body_R, body_origin


def muscle(origin, insertion, via_a=NONE, via_b=NONE, kind=OBSTACLE_NONE, parts=()):
    """One muscle's rows of MuscleArrays: points as (body, local position), parts as (body, centre, axis, R)."""
    points = (origin, via_a, via_b, insertion)
    row = {
        "point_body": np.array([b for b, _ in points], np.int64),
        "point_local": np.array([x for _, x in points], float),
        "obstacle_type": kind,
        "obstacle_body": np.full(2, -1, np.int64),
        "obstacle_centre": np.zeros((2, 3)),
        "obstacle_axis": np.zeros((2, 3)),
        "obstacle_radius": np.zeros(2),
        "wrapping": WRAPPING_SOURCE,
    }
    for k, (b, c, z, r) in enumerate(parts):
        row["obstacle_body"][k] = b
        row["obstacle_centre"][k] = c
        row["obstacle_axis"][k] = z
        row["obstacle_radius"][k] = r
    return row


def arrays(*muscles):
    return MuscleArrays(*(np.array([m[f] for m in muscles]) for f in MuscleArrays._fields))


def humerus_local(x_thorax, R_humerus=None):
    R_humerus = np.eye(3) if R_humerus is None else R_humerus
    return R_humerus.T @ (np.asarray(x_thorax, float) - GH)


def length_gradient(arr, body_R, body_origin, h=1e-6):
    """-dL/dtheta for rotations of the humerus about the thorax x, y and z axes (girdle still), (n, 3)."""
    out = np.empty((len(arr.obstacle_type), 3))
    for axis, rot in enumerate((rot_x, rot_y, rot_z)):
        plus, minus = body_R.copy(), body_R.copy()
        plus[HUMERUS] = rot(h) @ body_R[HUMERUS]
        minus[HUMERUS] = rot(-h) @ body_R[HUMERUS]
        out[:, axis] = -(evaluate(plus, body_origin, arr).length - evaluate(minus, body_origin, arr).length) / (2 * h)
    return out


def test_straight_muscle_arm_is_r_cross_n():
    A = np.array([0.05, -0.08, 0.12])  # thorax
    B = np.array([0.19, 0.01, -0.09])  # humerus, thorax coordinates in this pose
    Rh = rot_z(0.4) @ rot_x(0.3)
    body_R, body_origin = pose(Rh)
    g = evaluate(body_R, body_origin, arrays(muscle((THORAX, A), (HUMERUS, humerus_local(B, Rh)))))
    n = (A - B) / np.linalg.norm(A - B)
    assert g.status[0] == st.NO_WRAP
    assert g.length[0] == pytest.approx(np.linalg.norm(A - B), rel=1e-14)
    np.testing.assert_allclose(g.point[0], B, atol=1e-15)
    np.testing.assert_allclose(g.direction[0], n, atol=1e-15)
    np.testing.assert_allclose(g.arm[0], np.cross(B - GH, n), atol=1e-15)
    # |r x n| is the distance from GH to the line of action
    distance = np.linalg.norm(np.cross(GH - A, B - A)) / np.linalg.norm(B - A)
    assert np.linalg.norm(g.arm[0]) == pytest.approx(distance, rel=1e-13)


@pytest.mark.parametrize("pulley_on", ["thorax", "humerus"])
def test_rope_over_a_pulley_has_the_radius_as_moment_arm(pulley_on):
    """Cylinder about the thorax x axis through GH, far ends; arm about x = -R, length = tangents + R * arc."""
    r, D = 0.02, 2.0
    x = np.array([1.0, 0.0, 0.0])
    origin = GH + D * np.array([0.0, 1.0, 0.0])  # thorax, at angle 0 about +x
    for theta in np.linspace(-0.9, 1.5, 9):  # arcs from 40 to 177 deg
        # insertion on the humerus, at angle 270 deg + theta counter-clockwise about +x
        Rh = rot_x(theta)
        insertion_local = humerus_local(GH + D * np.array([0.0, 0.0, -1.0]))
        body = THORAX if pulley_on == "thorax" else HUMERUS
        m = muscle((THORAX, origin), (HUMERUS, insertion_local), kind=OBSTACLE_CYLINDER,
                   parts=[(body, np.zeros(3) if body == HUMERUS else GH, x, r)])
        body_R, body_origin = pose(Rh)
        g = evaluate(body_R, body_origin, arrays(m))
        arc = 1.5 * math.pi + theta - 2 * math.acos(r / D)
        assert g.status[0] == st.WRAPPED and 0.0 < arc < math.pi
        assert g.length[0] == pytest.approx(2 * math.sqrt(D**2 - r**2) + r * arc, rel=1e-14)
        np.testing.assert_allclose(g.arm[0], [-r, 0.0, 0.0], atol=1e-15)


def test_via_points_and_first_humerus_point():
    O_, A_, B_, I_ = (np.array(v) for v in ([0.0, 0.0, 0.1], [0.1, 0.0, 0.12], [0.2, 0.02, 0.0], [0.21, 0.0, -0.1]))
    m = muscle((THORAX, O_), (HUMERUS, humerus_local(I_)), via_a=(THORAX, A_), via_b=(HUMERUS, humerus_local(B_)))
    g = evaluate(*pose(), arrays(m))
    lengths = np.linalg.norm(np.diff(np.stack([O_, A_, B_, I_]), axis=0), axis=1)
    assert g.length[0] == pytest.approx(lengths.sum(), rel=1e-14)
    np.testing.assert_allclose(g.point[0], B_, atol=1e-15)
    np.testing.assert_allclose(g.direction[0], (A_ - B_) / lengths[1], atol=1e-15)


def test_path_leaving_and_reentering_the_humerus():
    """Humerus -> over a thorax pulley -> humerus: the arm sums both ends and equals -dL/dtheta."""
    Rh = rot_y(0.2)
    body_R, body_origin = pose(Rh)
    m = muscle((HUMERUS, humerus_local(GH + [0.05, -0.1, 0.02], Rh)),
               (HUMERUS, humerus_local(GH + [0.05, 0.1, -0.03], Rh)),
               kind=OBSTACLE_CYLINDER, parts=[(THORAX, GH + [0.06, 0.0, 0.0], np.array([0.0, 0.2, 1.0]), 0.03)])
    arr = arrays(m)
    g = evaluate(body_R, body_origin, arr)
    assert g.status[0] == st.WRAPPED
    np.testing.assert_allclose(g.arm[0], length_gradient(arr, body_R, body_origin)[0], atol=1e-9)
    assert np.linalg.norm(g.arm[0]) > 1e-3


def test_contact_point_on_an_end_point_uses_the_path_tangent():
    """viaA inside a humerus-fixed cylinder: the radius safeguard puts Q on viaA; the pull direction is then the
    helix tangent, the limit of the case with viaA just outside.  The radius now follows viaA (on the thorax), so
    the moment arm also holds the rope's pull between viaA and the axis, and is -dL/dtheta, not the contact-point
    one of the fixed radius."""
    z = np.array([0.0, 0.0, 1.0])
    centre = np.array([0.0, 0.0, 0.0])  # humerus frame, through GH
    via_a = GH + np.array([0.015, 0.004, 0.03])  # 15.5 mm from the axis
    rho = math.hypot(0.015, 0.004)
    common = dict(origin=(THORAX, GH + np.array([0.02, 0.0, 0.15])), insertion=(HUMERUS, np.array([0.0, 0.06, -0.1])),
                  via_a=(THORAX, via_a), kind=OBSTACLE_CYLINDER)
    inside = muscle(**common, parts=[(HUMERUS, centre, z, 0.02)])
    outside = muscle(**common, parts=[(HUMERUS, centre, z, rho * (1 - 1e-14))])
    g = evaluate(*pose(), arrays(inside, outside))
    assert list(g.status) == [st.WRAPPED_RADIUS_REDUCED, st.WRAPPED]
    np.testing.assert_allclose(g.point[0], via_a, atol=1e-15)
    assert np.linalg.norm(g.direction[0]) == pytest.approx(1.0, rel=1e-14)
    np.testing.assert_allclose(g.direction[0], g.direction[1], atol=1e-6)
    gradient = length_gradient(arrays(inside), *pose())[0]
    np.testing.assert_allclose(g.arm[0], gradient, atol=1e-8)
    assert np.linalg.norm(g.arm[0] - g.arm[1]) > 1e-6  # the radius term (14 um here) is far above the 1e-8 check


def test_failures_are_flagged_and_finite():
    # viaA on the axis of a humerus-fixed stub, below the cap
    m = muscle((THORAX, GH + [0.0, 0.0, 0.2]), (HUMERUS, np.array([0.03, 0.0, 0.1])),
               via_a=(THORAX, GH + [0, 0, -0.05]),
               kind=OBSTACLE_STUB, parts=[(HUMERUS, np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.02)])
    g = evaluate(*pose(), arrays(m))
    assert g.status[0] == st.END_POINT_ON_AXIS
    assert np.all(np.isfinite(np.concatenate([g.length, g.arm.ravel(), g.point.ravel(), g.direction.ravel()])))
    # the documented fallback: the straight line from viaA to the insertion
    expected = np.linalg.norm([0.0, 0.0, 0.25]) + np.linalg.norm(np.array([0.03, 0.0, 0.1]) - [0.0, 0.0, -0.05])
    assert g.length[0] == pytest.approx(expected, rel=1e-14)


def test_muscle_not_reaching_the_humerus_has_no_gh_arm():
    m = muscle((THORAX, np.array([0.0, 0.0, 0.1])), (BODY_INDEX["scapula"], np.array([0.1, 0.0, 0.0])))
    g = evaluate(*pose(), arrays(m))
    np.testing.assert_array_equal(g.arm[0], 0.0)
    np.testing.assert_allclose(g.point[0], [0.1, 0.0, 0.0])
    np.testing.assert_allclose(g.direction[0], [-1 / math.sqrt(2), 0.0, 1 / math.sqrt(2)], atol=1e-15)


def test_moment_arm_matrix_is_E_transpose_W():
    rng = np.random.default_rng(1)
    arm = rng.normal(size=(11, 3))
    q = np.array([0.4, -0.2, 0.7])
    E = partial_angular_velocities(q)
    B = moment_arm_matrix(E, arm)
    assert B.shape == (3, 11)
    np.testing.assert_allclose(B, E.T @ arm.T, atol=1e-15)
    np.testing.assert_allclose(moment_arm_matrix.py_func(E, arm), B, atol=1e-15)


PLAIN_PYTHON = """
import json, numpy as np
from glenosim.geometry.paths import evaluate
from glenosim.kinematics.pose import pose_from_source_angles
from glenosim.model.load import load_model
m = load_model("default")
sc = m.landmark("thorax", "SC") - m.landmark("clavicle", "SC")
R, o = pose_from_source_angles(np.array(ANGLES), sc, m.landmark("clavicle", "AC"), m.landmark("scapula", "AC"),
                               m.landmark("scapula", "GH"))
g = evaluate(R, o, m.arrays)
print(json.dumps([g.length.tolist(), g.arm.tolist(), g.status.tolist()]))
"""


@pytest.mark.slow
def test_plain_python_mode_matches_compiled():
    """With NUMBA_DISABLE_JIT=1 every kernel runs as plain Python; the results agree with the compiled ones (slow:
    about 45 s, two fresh interpreters, one interpreting every kernel)."""
    angles = [0.0, -0.5641, -0.2149, -0.156, -0.0862, 0.5114, -0.9, 0.6, 1.2]
    code = PLAIN_PYTHON.replace("ANGLES", repr(angles))
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    plain = json.loads(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                                      check=True).stdout)
    compiled = json.loads(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                         check=True).stdout)
    assert plain[2] == compiled[2] and any(s == st.WRAPPED for s in plain[2])
    np.testing.assert_allclose(plain[0], compiled[0], rtol=1e-13)
    np.testing.assert_allclose(plain[1], compiled[1], atol=1e-14)


def test_compiled_kernel_fills_preallocated_outputs():
    m = muscle((THORAX, np.array([0.05, -0.08, 0.12])), (HUMERUS, np.array([0.02, 0.01, -0.1])))
    arr = arrays(m, m)
    outs = (np.full(2, np.nan), np.full((2, 3), np.nan), np.full((2, 3), np.nan), np.full(2, np.nan),
            np.full((2, 3), np.nan), np.full((2, 3), np.nan), np.full(2, -99, np.int64))
    muscle_geometry(*pose(), np.zeros((4, 2, 3)), arr, *outs, np.zeros(2), False, np.empty(2))
    assert all(np.all(np.isfinite(o)) for o in outs[:6]) and list(outs[6]) == [0, 0]
