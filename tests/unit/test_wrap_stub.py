"""Stub (sphere-capped cylinder): the single-surface cases equal the sphere and cylinder kernels, the combined
helix + great-circle path is a smooth shortest path, P/S swapping is consistent, and failures are flagged."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from glenosim.geometry import status as st
from glenosim.geometry.cylinder import wrap_cylinder
from glenosim.geometry.sphere import wrap_sphere
from glenosim.geometry.stub import stub_absolute, wrap_stub

Z = np.array([0.0, 0.0, 1.0])
O = np.zeros(3)
R0 = 0.5


def on_cylinder_part(X, r=R0):
    return abs(math.hypot(X[0], X[1]) - r) < 1e-12 and X[2] <= 1e-12


def on_sphere_part(X, r=R0):
    return abs(np.linalg.norm(X) - r) < 1e-12 and X[2] >= -1e-12


def gradient(P, S, R, h=1e-7):
    """Central-difference gradients of the stub length with respect to P and S."""
    gP, gS = np.empty(3), np.empty(3)
    for i in range(3):
        e = np.zeros(3)
        e[i] = h
        gP[i] = (wrap_stub(P + e, S, O, Z, R)[1] - wrap_stub(P - e, S, O, Z, R)[1]) / (2 * h)
        gS[i] = (wrap_stub(P, S + e, O, Z, R)[1] - wrap_stub(P, S - e, O, Z, R)[1]) / (2 * h)
    return gP, gS


def combined_cases(n, seed=5):
    """Random configurations (P below the junction, S above) whose path runs on both surfaces."""
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < n:
        P = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-2, 0)])
        S = np.array([*rng.uniform(-2, 2, 2), rng.uniform(0, 2)])
        R = rng.choice([-1.0, 1.0]) * R0
        status, length, Q, T = wrap_stub(P, S, O, Z, R)
        if status == st.WRAPPED and on_cylinder_part(Q) and on_sphere_part(T) and Q[2] < -1e-3 and T[2] > 1e-3:
            found.append((P, S, R, length, Q, T))
    return found


def test_both_ends_above_is_the_sphere():
    P, S = np.array([0.9, -0.6, 0.3]), np.array([-0.7, 0.5, 0.4])
    for R in (R0, -R0):
        a, b = wrap_stub(P, S, O, Z, R), wrap_sphere(P, S, O, R0)
        assert a[0] == b[0] == st.WRAPPED and a[1] == b[1]
        np.testing.assert_array_equal(a[2], b[2])
        assert a[2][2] > 0 and a[3][2] > 0


def test_both_ends_below_is_the_one_sided_cylinder():
    P, S = np.array([0.9, -0.6, -0.3]), np.array([-0.7, 0.5, -1.4])
    for R in (R0, -R0):
        a, b = wrap_stub(P, S, O, Z, R), wrap_cylinder(P, S, O, Z, R)
        assert a[0] == b[0] and a[1] == pytest.approx(b[1], rel=1e-15)
        np.testing.assert_allclose(a[2], b[2], atol=1e-15)


def test_cylinder_accepted_when_it_stays_below_the_junction():
    P, S = np.array([0.0, -2.0, -1.0]), np.array([0.0, 2.0, 0.05])
    status, length, Q, T = wrap_stub(P, S, O, Z, R0)
    c = wrap_cylinder(P, S, O, Z, R0)
    assert status == st.WRAPPED and Q[2] <= 0 and T[2] <= 0
    assert length == pytest.approx(c[1], rel=1e-15)


@pytest.mark.parametrize("case", range(6))
def test_combined_path_is_a_smooth_shortest_path(case):
    P, S, R, length, Q, T = combined_cases(6)[case]
    # first variation of a geodesic: dL/dP = unit(P - Q), dL/dS = unit(S - T)
    gP, gS = gradient(P, S, R)
    np.testing.assert_allclose(gP, (P - Q) / np.linalg.norm(P - Q), atol=1e-7)
    np.testing.assert_allclose(gS, (S - T) / np.linalg.norm(S - T), atol=1e-7)
    # independent oracle: the junction point W on the rim, by brute force over its azimuth u past Q.  The kernel
    # keeps the shortest smooth junction, i.e. the smallest interior local minimum of L(u); a minimum at u = 0
    # would put a kink at W (the one-sided winding constraint active), which is not a geodesic.
    sgn = math.copysign(1.0, R)
    a = math.sqrt(P[0] ** 2 + P[1] ** 2 - R0**2)
    tq = math.atan2(Q[1], Q[0])
    s_len = np.linalg.norm(S)

    def via_w(u):
        w = np.array([R0 * math.cos(tq + sgn * u), R0 * math.sin(tq + sgn * u), 0.0])
        psi = math.acos(np.clip(np.dot(w, S) / (R0 * s_len), -1, 1))
        arc = psi - math.acos(R0 / s_len)
        return math.hypot(a + R0 * u, P[2]) + R0 * arc + math.sqrt(s_len**2 - R0**2) + (np.inf if arc < 0 else 0)

    u = np.linspace(0.0, 2 * math.pi, 100001)
    L = np.array([via_w(x) for x in u])
    interior = np.flatnonzero((L[1:-1] < L[:-2]) & (L[1:-1] <= L[2:])) + 1
    assert interior.size > 0
    assert length == pytest.approx(L[interior].min(), abs=1e-8)
    assert length >= np.linalg.norm(S - P)


def test_combined_path_is_continuous_with_the_single_surface_cases():
    """Raise S through the case boundaries: the length changes continuously and its slope stays bounded."""
    P = np.array([0.3, -1.6, -0.8])
    heights = np.linspace(-0.3, 1.2, 1501)
    kinds = set()
    lengths = []
    for hz in heights:
        S = np.array([-0.2, 1.4, hz])
        status, length, Q, T = wrap_stub(P, S, O, Z, R0)
        assert status == st.WRAPPED
        kinds.add((bool(Q[2] > 1e-12), bool(T[2] > 1e-12)))
        lengths.append(length)
    slope = np.diff(lengths) / np.diff(heights)
    assert kinds == {(False, False), (False, True), (True, True)}  # cylinder, combined, sphere
    assert np.abs(slope).max() < 1.0  # |dL/dS_z| <= 1 for any path; a jump would show as a spike
    assert np.abs(np.diff(slope)).max() < 0.01


def test_swapping_the_ends_reverses_the_path():
    for P, S, R, length, Q, T in combined_cases(3, seed=9):
        s2, l2, Q2, T2 = wrap_stub(S, P, O, Z, -R)
        assert s2 == st.WRAPPED and l2 == pytest.approx(length, rel=1e-13)
        np.testing.assert_allclose(Q2, T, atol=1e-13)
        np.testing.assert_allclose(T2, Q, atol=1e-13)
        # the tangents reported to the path assembly point from P toward S in both orders
        _, _, _, _, tq, tt = stub_absolute(tuple(P), tuple(S), (0.0, 0.0, 0.0), tuple(Z), R)
        _, _, _, _, tq2, tt2 = stub_absolute(tuple(S), tuple(P), (0.0, 0.0, 0.0), tuple(Z), -R)
        np.testing.assert_allclose(tq, (Q - P) / np.linalg.norm(Q - P), atol=1e-12)
        np.testing.assert_allclose(tt2, -np.array(tq), atol=1e-12)
        np.testing.assert_allclose(tq2, -np.array(tt), atol=1e-12)


def test_rigid_motion_invariance():
    P, S, R, length, Q, T = combined_cases(1, seed=2)[0]
    rot = Rotation.from_rotvec([0.3, 1.2, -0.4])
    C = np.array([0.1, -0.3, 0.2])
    status, l2, Q2, T2 = wrap_stub(rot.apply(P) + C, rot.apply(S) + C, C, rot.apply(Z), R)
    assert status == st.WRAPPED and l2 == pytest.approx(length, rel=1e-12)
    np.testing.assert_allclose(Q2, rot.apply(Q) + C, atol=1e-12)


def test_opposite_sense_is_flagged_and_smooth():
    """Where no path exists in the prescribed sense, the path goes round the other way, flagged."""
    rng = np.random.default_rng(0)
    seen = 0
    for _ in range(20000):
        P = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-2, 0)])
        S = np.array([*rng.uniform(-2, 2, 2), rng.uniform(0, 2)])
        R = rng.choice([-1.0, 1.0]) * R0
        status, length, Q, T = wrap_stub(P, S, O, Z, R)
        if status != st.WRAPPED_OPPOSITE_SENSE:
            continue
        seen += 1
        gP, gS = gradient(P, S, R)
        np.testing.assert_allclose(gP, (P - Q) / np.linalg.norm(P - Q), atol=1e-7)
        np.testing.assert_allclose(gS, (S - T) / np.linalg.norm(S - T), atol=1e-7)
        if seen == 5:
            break
    assert seen == 5


def test_radius_safeguard_uses_the_3d_distance_on_the_sphere_side():
    S = np.array([0.0, 2.0, -0.5])
    P = np.array([0.3, 0.0, 0.2])  # above the junction, 0.36 from C: inside the cap
    status, length, Q, T = wrap_stub(P, S, O, Z, R0)
    assert status == st.WRAPPED_RADIUS_REDUCED
    reduced = np.linalg.norm(P) * (1 + 1e-15)
    assert length == pytest.approx(wrap_stub(P, S, O, Z, reduced)[1], rel=1e-12)
    # below the junction the in-plane distance counts: 0.3 from the axis
    P = np.array([0.3, 0.0, -0.2])
    status, length, _, _ = wrap_stub(P, S, O, Z, R0)
    assert status == st.WRAPPED_RADIUS_REDUCED
    assert length == pytest.approx(wrap_stub(P, S, O, Z, 0.3 * (1 + 1e-15))[1], rel=1e-12)


@pytest.mark.parametrize(
    "P, S, expected",
    [
        ([0.0, 0.0, -1.0], [0.0, 2.0, 0.5], st.END_POINT_ON_AXIS),  # on the axis, cylinder side
        ([0.0, 0.0, 0.0], [0.0, 2.0, 0.5], st.END_POINT_ON_AXIS),  # at the centre
        # inside the cylinder (radius reduced onto P) with the upper end on the axis: no smooth junction
        ([0.3, 0.0, -1.0], [0.0, 0.0, 1.0], st.NO_JUNCTION),
        ([np.nan, 0.0, 0.0], [0.0, 2.0, 0.5], st.NON_FINITE_INPUT),
    ],
)
def test_degenerate(P, S, expected):
    P, S = np.asarray(P, float), np.asarray(S, float)
    status, length, Q, T = wrap_stub(P, S, O, Z, R0)
    assert status == expected
    np.testing.assert_array_equal(Q, P)
    np.testing.assert_array_equal(T, S)
    if np.all(np.isfinite(P)):
        assert length == pytest.approx(np.linalg.norm(S - P))


def test_zero_axis():
    assert wrap_stub(np.ones(3), -np.ones(3), O, np.zeros(3), R0)[0] == st.ZERO_AXIS
