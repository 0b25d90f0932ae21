"""Sphere: great-circle lengths, wrap exactly when the segment cuts the sphere, tangency, and degenerate cases."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from glenosim.geometry import status as st
from glenosim.geometry.sphere import wrap_sphere

O = np.zeros(3)


def segment_distance(P, S, C):
    """Distance from C to the segment PS."""
    d = S - P
    u = np.clip(np.dot(C - P, d) / np.dot(d, d), 0.0, 1.0)
    return np.linalg.norm(P + u * d - C)


@pytest.mark.parametrize("gamma_deg", [140.0, 160.0, 179.0])
def test_great_circle_length(gamma_deg):
    r, dp, ds = 0.3, 1.0, 0.7
    g = math.radians(gamma_deg)
    rot = Rotation.from_rotvec([0.3, -0.8, 0.5])
    C = np.array([0.1, 0.2, -0.3])
    P = rot.apply([dp, 0.0, 0.0]) + C
    S = rot.apply([ds * math.cos(g), ds * math.sin(g), 0.0]) + C
    status, length, Q, T = wrap_sphere(P, S, C, r)
    expected = math.sqrt(dp**2 - r**2) + math.sqrt(ds**2 - r**2) + r * (g - math.acos(r / dp) - math.acos(r / ds))
    assert status == st.WRAPPED
    assert length == pytest.approx(expected, rel=1e-14)
    for X, E in ((Q, P), (T, S)):
        assert np.linalg.norm(X - C) == pytest.approx(r, rel=1e-14)
        assert abs(np.dot(E - X, X - C)) < 1e-14  # tangent
    # the arc Q -> T is a great circle in the plane of C, P, S
    normal = np.cross(P - C, S - C)
    assert abs(np.dot(Q - C, normal)) < 1e-14 and abs(np.dot(T - C, normal)) < 1e-14
    assert math.acos(np.dot(Q - C, T - C) / r**2) * r == pytest.approx(
        length - np.linalg.norm(Q - P) - np.linalg.norm(S - T), rel=1e-12)


def test_wraps_exactly_when_the_segment_cuts_the_sphere():
    rng = np.random.default_rng(11)
    C, r = np.array([0.05, -0.02, 0.1]), 0.25
    counts = {st.WRAPPED: 0, st.NO_WRAP: 0}
    for _ in range(2000):
        P, S = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        if min(np.linalg.norm(P - C), np.linalg.norm(S - C)) < r:
            continue
        status, length, _, _ = wrap_sphere(P, S, C, r)
        dist = segment_distance(P, S, C)
        if abs(dist - r) < 1e-9:
            continue
        assert status == (st.WRAPPED if dist < r else st.NO_WRAP)
        counts[status] += 1
        if status == st.NO_WRAP:
            assert length == pytest.approx(np.linalg.norm(S - P), rel=1e-15)
        else:
            assert length > np.linalg.norm(S - P)
    assert min(counts.values()) > 100


def test_length_gradient_is_the_end_tangents():
    P, S, C = np.array([0.9, -0.3, 0.2]), np.array([-0.8, 0.4, -0.1]), np.array([0.0, 0.05, 0.0])
    status, _, Q, T = wrap_sphere(P, S, C, 0.3)
    assert status == st.WRAPPED
    h = 1e-6
    for E, X, which in ((P, Q, 0), (S, T, 1)):
        grad = np.empty(3)
        for i in range(3):
            e = np.zeros(3)
            e[i] = h
            args_p = (P + e, S) if which == 0 else (P, S + e)
            args_m = (P - e, S) if which == 0 else (P, S - e)
            grad[i] = (wrap_sphere(*args_p, C, 0.3)[1] - wrap_sphere(*args_m, C, 0.3)[1]) / (2 * h)
        np.testing.assert_allclose(grad, (E - X) / np.linalg.norm(E - X), atol=1e-8)


def test_sign_of_radius_is_ignored_and_reversal_swaps_contacts():
    P, S, C = np.array([0.9, -0.3, 0.2]), np.array([-0.8, 0.4, -0.1]), np.zeros(3)
    a = wrap_sphere(P, S, C, 0.3)
    b = wrap_sphere(P, S, C, -0.3)
    c = wrap_sphere(S, P, C, 0.3)
    assert a[0] == b[0] == c[0] == st.WRAPPED
    assert b[1] == a[1] and c[1] == pytest.approx(a[1], rel=1e-14)
    np.testing.assert_allclose(c[2], a[3], atol=1e-14)
    np.testing.assert_allclose(c[3], a[2], atol=1e-14)


def test_radius_safeguard():
    P, S = np.array([0.2, 0.0, 0.0]), np.array([-1.0, 0.1, 0.0])
    status, length, Q, T = wrap_sphere(P, S, O, 0.3)
    assert status == st.WRAPPED_RADIUS_REDUCED
    np.testing.assert_allclose(Q, P, atol=1e-15)
    assert length == pytest.approx(wrap_sphere(P, S, O, 0.2 * (1 + 1e-15))[1], rel=1e-12)
    status, length, _, _ = wrap_sphere(P, np.array([1.0, 0.5, 0.0]), O, 0.3)
    assert status == st.NO_WRAP_RADIUS_REDUCED


def test_collinear_through_the_centre_is_flagged():
    status, length, Q, T = wrap_sphere(np.array([-1.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0]), O, 0.3)
    assert status == st.COLLINEAR and length == 3.0
    np.testing.assert_array_equal(Q, [-1.0, 0.0, 0.0])
    # collinear but the centre outside the segment: simply straight
    status, length, _, _ = wrap_sphere(np.array([1.0, 0.0, 0.0]), np.array([2.0, 0.0, 0.0]), O, 0.3)
    assert status == st.NO_WRAP and length == 1.0
    # nearly collinear: a well-defined plane, a finite result
    status, length, Q, T = wrap_sphere(np.array([-1.0, 1e-6, 0.0]), np.array([2.0, 0.0, 0.0]), O, 0.3)
    assert status == st.WRAPPED and np.all(np.isfinite([length, *Q, *T]))


@pytest.mark.parametrize(
    "P, expected",
    [([0.0, 0.0, 0.0], st.END_POINT_ON_AXIS), ([np.nan, 0.0, 0.0], st.NON_FINITE_INPUT)],
)
def test_degenerate(P, expected):
    P = np.asarray(P, float)
    status, length, Q, T = wrap_sphere(P, np.array([1.0, 1.0, 0.0]), O, 0.3)
    assert status == expected
    np.testing.assert_array_equal(Q, P)
    if expected == st.END_POINT_ON_AXIS:
        assert length == pytest.approx(math.sqrt(2.0))
