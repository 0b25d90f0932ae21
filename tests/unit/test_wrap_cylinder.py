"""One-sided infinite cylinder: analytic lengths, the shortest-path property, one-sidedness, the 180 deg rule, the
radius safeguard and the degenerate cases."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.spatial.transform import Rotation

from glenosim.geometry import status as st
from glenosim.geometry.cylinder import wrap_cylinder

Z = np.array([0.0, 0.0, 1.0])
O = np.zeros(3)


def planar_length(rho, sig, gamma, r):
    """Two tangents plus the arc, for end points at distances rho, sig and prescribed-sense angle gamma."""
    return math.sqrt(rho**2 - r**2) + math.sqrt(sig**2 - r**2) + r * (gamma - math.acos(r / rho) - math.acos(r / sig))


def length_gradient(P, S, C, z, R, h=1e-6):
    """Central-difference gradient of the wrapped length with respect to P and to S."""
    gP, gS = np.empty(3), np.empty(3)
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        gP[i] = (wrap_cylinder(P + e, S, C, z, R)[1] - wrap_cylinder(P - e, S, C, z, R)[1]) / (2 * h)
        gS[i] = (wrap_cylinder(P, S + e, C, z, R)[1] - wrap_cylinder(P, S - e, C, z, R)[1]) / (2 * h)
    return gP, gS


def test_half_turn_pulley_planar():
    d, r = 2.0, 0.5
    status, length, Q, T = wrap_cylinder(np.array([0.0, -d, 0.0]), np.array([0.0, d, 0.0]), O, Z, r)
    assert status == st.WRAPPED
    assert length == pytest.approx(planar_length(d, d, math.pi, r), rel=1e-14)
    a = math.asin(r / d)  # tangent points at +-(90 deg - acos(r/d)) from the +x axis
    np.testing.assert_allclose(Q, [r * math.cos(a), -r * math.sin(a), 0.0], atol=1e-15)
    np.testing.assert_allclose(T, [r * math.cos(a), r * math.sin(a), 0.0], atol=1e-15)


def test_helix_is_the_unrolled_straight_line():
    d, r, rise = 2.0, 0.5, 3.0
    P, S = np.array([0.0, -d, -rise / 2]), np.array([0.0, d, rise / 2])
    status, length, Q, T = wrap_cylinder(P, S, O, Z, r)
    planar = planar_length(d, d, math.pi, r)
    assert status == st.WRAPPED
    assert length == pytest.approx(math.hypot(planar, rise), rel=1e-14)
    # the helix between Q and T, sampled finely, closes the length
    phi_q, phi_t = math.atan2(Q[1], Q[0]), math.atan2(T[1], T[0])
    s = np.linspace(0.0, 1.0, 20001)
    helix = np.stack([r * np.cos(phi_q + s * (phi_t - phi_q)), r * np.sin(phi_q + s * (phi_t - phi_q)),
                      Q[2] + s * (T[2] - Q[2])], axis=1)
    sampled = np.linalg.norm(Q - P) + np.linalg.norm(np.diff(helix, axis=0), axis=1).sum() + np.linalg.norm(S - T)
    assert sampled == pytest.approx(length, rel=1e-8)


@pytest.mark.parametrize("seed", range(8))
def test_wrapped_path_is_the_shortest_on_its_side(seed):
    """Independent oracle: minimise P -> X1 -> helix -> X2 -> S over the two contact points by scipy, with the
    straight pieces kept out of the cylinder (each end point on the outer side of its contact point's tangent
    plane)."""
    rng = np.random.default_rng(seed)
    r = 0.3
    for _ in range(100):
        P = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-1, 1)])
        S = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-1, 1)])
        R = r * rng.choice([-1.0, 1.0])
        status, length, Q, T = wrap_cylinder(P, S, O, Z, R)
        if status == st.WRAPPED:
            break
    assert status == st.WRAPPED
    sgn = math.copysign(1.0, R)

    def path_length(x):
        t1, h1, t2, h2 = x
        X1 = np.array([r * math.cos(t1), r * math.sin(t1), h1])
        X2 = np.array([r * math.cos(t2), r * math.sin(t2), h2])
        arc = (sgn * (t2 - t1)) % (2 * math.pi)
        cut = max(0.0, r * r - np.dot(P[:2], X1[:2])) + max(0.0, r * r - np.dot(S[:2], X2[:2]))
        return np.linalg.norm(X1 - P) + math.hypot(r * arc, h2 - h1) + np.linalg.norm(S - X2) + 1e3 * cut

    tq, tt = math.atan2(Q[1], Q[0]), math.atan2(T[1], T[0])
    start = np.array([tq, Q[2], tt, T[2]]) + rng.normal(0.0, 0.05, 4)
    best = minimize(path_length, start, method="Nelder-Mead", options={"xatol": 1e-12, "fatol": 1e-14,
                                                                       "maxiter": 20000})
    assert length == pytest.approx(best.fun, abs=1e-9)
    assert path_length([tq, Q[2], tt, T[2]]) == pytest.approx(length, abs=1e-13)


def test_length_gradient_is_the_end_tangents():
    """First variation of a geodesic: dL/dP = unit(P - Q), dL/dS = unit(S - T)."""
    P, S, C = np.array([0.3, -2.0, -0.7]), np.array([-0.4, 1.5, 1.1]), np.array([0.1, 0.05, 0.2])
    z = np.array([0.1, -0.2, 1.0])
    z /= np.linalg.norm(z)
    status, _, Q, T = wrap_cylinder(P, S, C, z, 0.6)
    assert status == st.WRAPPED
    gP, gS = length_gradient(P, S, C, z, 0.6)
    np.testing.assert_allclose(gP, (P - Q) / np.linalg.norm(P - Q), atol=1e-8)
    np.testing.assert_allclose(gS, (S - T) / np.linalg.norm(S - T), atol=1e-8)


def test_contact_points_lie_on_the_surface_and_tangent():
    rng = np.random.default_rng(3)
    C = np.array([0.2, -0.1, 0.4])
    z = Rotation.random(random_state=4).apply(Z)
    n_wrapped = 0
    for _ in range(300):
        P, S = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        R = rng.choice([-1.0, 1.0]) * 0.4
        status, length, Q, T = wrap_cylinder(P, S, C, z, R)
        if status != st.WRAPPED:
            continue
        n_wrapped += 1
        for X in (Q, T):
            radial = (X - C) - np.dot(X - C, z) * z
            assert np.linalg.norm(radial) == pytest.approx(0.4, abs=1e-12)
        # the straight pieces are tangent to the surface: perpendicular to the radial direction
        for X, E in ((Q, P), (T, S)):
            radial = (X - C) - np.dot(X - C, z) * z
            assert abs(np.dot(E - X, radial)) < 1e-12
        # turning sense: counter-clockwise about +z for R > 0
        qr, tr = (Q - C) - np.dot(Q - C, z) * z, (T - C) - np.dot(T - C, z) * z
        assert math.copysign(1.0, R) * np.dot(np.cross(qr, tr), z) >= -1e-15
        assert length >= np.linalg.norm(S - P) - 1e-15
    assert n_wrapped > 50


def test_one_sided():
    r = 1.0
    crossing = (np.array([0.0, -2.0, 0.0]), np.array([0.0, 2.0, 0.0]))
    # R > 0: counter-clockwise from -y to +y passes the +x side; R < 0 the -x side
    for R, side in ((r, 1.0), (-r, -1.0)):
        status, _, Q, T = wrap_cylinder(*crossing, O, Z, R)
        assert status == st.WRAPPED
        assert np.sign(Q[0]) == side and np.sign(T[0]) == side
    # passing clear on the allowed side: straight
    P, S = np.array([2.0, -2.0, 0.0]), np.array([2.0, 2.0, 0.0])
    status, length, Q, T = wrap_cylinder(P, S, O, Z, r)
    assert status == st.NO_WRAP and length == pytest.approx(4.0, rel=1e-15)
    np.testing.assert_array_equal(Q, P)
    np.testing.assert_array_equal(T, S)
    # passing clear on the forbidden side: pulled round the allowed side
    P, S = np.array([-2.0, -2.0, 0.0]), np.array([-2.0, 2.0, 0.0])
    status, length, Q, T = wrap_cylinder(P, S, O, Z, r)
    rho = math.sqrt(8.0)
    assert status == st.WRAPPED and Q[0] > 0 and T[0] > 0
    assert length == pytest.approx(planar_length(rho, rho, 1.5 * math.pi, r), rel=1e-14)
    assert wrap_cylinder(P, S, O, Z, -r)[0] == st.NO_WRAP


def test_arcs_beyond_half_a_turn_do_not_wrap():
    """Sweep S round a circle: wrapped exactly while the prescribed-sense arc Q -> T is at most 180 deg."""
    r, d = 1.0, 2.0
    P = np.array([d, 0.0, 0.0])
    for angle in np.linspace(0.01, 2 * math.pi - 0.01, 397):
        S = np.array([d * math.cos(angle), d * math.sin(angle), 0.3])
        status, length, _, _ = wrap_cylinder(P, S, O, Z, r)
        arc = angle - 2 * math.acos(r / d)  # counter-clockwise from P's tangent point to S's
        if 0.0 <= arc <= math.pi:
            assert status == st.WRAPPED
            assert length == pytest.approx(math.hypot(planar_length(d, d, angle, r), 0.3), rel=1e-13)
        else:
            assert status == st.NO_WRAP
            assert length == pytest.approx(np.linalg.norm(S - P), rel=1e-15)


def test_reversal_and_frame_invariance():
    P, S, C = np.array([0.3, -2.0, -0.7]), np.array([-0.4, 1.5, 1.1]), np.array([0.1, 0.05, 0.2])
    z = np.array([0.1, -0.2, 1.0]) / np.linalg.norm([0.1, -0.2, 1.0])
    status, length, Q, T = wrap_cylinder(P, S, C, z, 0.6)
    # travelling S -> P reverses the sense
    s2, l2, Q2, T2 = wrap_cylinder(S, P, C, z, -0.6)
    assert s2 == status and l2 == pytest.approx(length, rel=1e-14)
    np.testing.assert_allclose(Q2, T, atol=1e-14)
    np.testing.assert_allclose(T2, Q, atol=1e-14)
    # flipping the axis and the sign describes the same obstacle
    s3, l3, Q3, T3 = wrap_cylinder(P, S, C + 0.37 * z, -z, -0.6)
    assert s3 == status and l3 == pytest.approx(length, rel=1e-14)
    np.testing.assert_allclose(Q3, Q, atol=1e-14)
    # a rigid motion of everything moves the contact points with it
    rot = Rotation.from_rotvec([0.4, -1.1, 0.7])
    shift = np.array([0.5, -0.2, 0.9])
    s4, l4, Q4, T4 = wrap_cylinder(rot.apply(P) + shift, rot.apply(S) + shift, rot.apply(C) + shift, rot.apply(z),
                                   0.6)
    assert s4 == status and l4 == pytest.approx(length, rel=1e-13)
    np.testing.assert_allclose(Q4, rot.apply(Q) + shift, atol=1e-13)
    # an axis that is not unit length is normalised
    assert wrap_cylinder(P, S, C, 3.0 * z, 0.6)[1] == pytest.approx(length, rel=1e-14)


def test_radius_safeguard_is_flagged_and_equals_the_reduced_obstacle():
    S = np.array([0.0, 2.0, 0.5])
    P = np.array([0.3, -0.2, -0.4])  # 0.36 m from the axis, inside |R| = 0.5
    rho = math.hypot(0.3, 0.2)
    status, length, Q, T = wrap_cylinder(P, S, O, Z, 0.5)
    assert status == st.WRAPPED_RADIUS_REDUCED
    s_ref, l_ref, Q_ref, T_ref = wrap_cylinder(P, S, O, Z, rho * (1 + 1e-15))
    assert s_ref == st.WRAPPED_RADIUS_REDUCED
    assert length == pytest.approx(l_ref, rel=1e-12)
    np.testing.assert_allclose(Q, P, atol=1e-12)  # the tangent point is P itself
    # straight after the reduction: flagged too
    status, length, _, _ = wrap_cylinder(P, np.array([2.0, 0.5, 0.0]), O, Z, 0.5)
    assert status == st.NO_WRAP_RADIUS_REDUCED
    assert length == pytest.approx(np.linalg.norm(np.array([2.0, 0.5, 0.0]) - P), rel=1e-15)


@pytest.mark.parametrize(
    "P, S, z, R, expected",
    [
        ([0.0, 0.0, -1.0], [0.0, 2.0, 0.0], Z, 0.5, st.END_POINT_ON_AXIS),
        ([0.0, -2.0, 0.0], [0.0, 0.0, 5.0], Z, 0.5, st.END_POINT_ON_AXIS),
        ([0.0, -2.0, 0.0], [0.0, 2.0, 0.0], np.zeros(3), 0.5, st.ZERO_AXIS),
        ([np.nan, -2.0, 0.0], [0.0, 2.0, 0.0], Z, 0.5, st.NON_FINITE_INPUT),
        ([0.0, -2.0, 0.0], [0.0, 2.0, 0.0], [0.0, np.inf, 1.0], 0.5, st.NON_FINITE_INPUT),
        ([0.0, -2.0, 0.0], [0.0, 2.0, 0.0], Z, np.nan, st.NON_FINITE_INPUT),
    ],
)
def test_degenerate_and_bad_input(P, S, z, R, expected):
    P, S = np.asarray(P, float), np.asarray(S, float)
    status, length, Q, T = wrap_cylinder(P, S, O, np.asarray(z, float), R)
    assert status == expected and status < 0
    if np.all(np.isfinite(P)):
        assert length == pytest.approx(np.linalg.norm(S - P)) and np.all(np.isfinite([*Q, *T]))
    np.testing.assert_array_equal(Q, P)
    np.testing.assert_array_equal(T, S)


def test_plain_python_matches_compiled():
    args = (np.array([0.3, -2.0, -0.7]), np.array([-0.4, 1.5, 1.1]), np.array([0.1, 0.05, 0.2]), Z, -0.6)
    compiled = wrap_cylinder(*args)
    plain = wrap_cylinder.py_func(*args)
    assert plain[0] == compiled[0] and plain[1] == pytest.approx(compiled[1], rel=1e-15)
    np.testing.assert_allclose(plain[2], compiled[2], atol=1e-15)
