"""Property tests: on any finite input, degenerate ones included, every kernel returns a known status and finite
geometry, never a path shorter than the straight line, and the straight line itself whenever it does not wrap.
The kernels compile with numba's numpy error model (a float division by zero gives inf or NaN, no exception), so an
unguarded division shows up here as non-finite geometry."""

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as hs

from glenosim.geometry import status as st
from glenosim.geometry.cylinder import wrap_cylinder
from glenosim.geometry.double_cylinder import wrap_double_cylinder
from glenosim.geometry.sphere import wrap_sphere
from glenosim.geometry.stub import wrap_stub

# components that make points coincide, sit on axes and centres, or lie exactly on surfaces
special = hs.sampled_from([0.0, 1e-13, -1e-13, 0.3, -0.3, 1.0])
component = hs.one_of(hs.floats(-2.0, 2.0), special)
vector = hs.tuples(component, component, component).map(lambda v: np.array(v, dtype=float))
radius = hs.one_of(hs.floats(-1.0, 1.0), hs.sampled_from([0.0, 1e-13, -1e-13, 0.3, -0.3]))
SETTINGS = settings(max_examples=400, deadline=None)


def check(status, length, P, S, points):
    assert status in st.STATUS_TEXT
    assert np.isfinite(length) and all(np.all(np.isfinite(x)) for x in points)
    straight = np.linalg.norm(S - P)
    assert length >= straight - 1e-12 * (1.0 + straight)
    if not st.is_wrapped(status):
        assert length == straight or abs(length - straight) <= 1e-15 * (1.0 + straight)


@SETTINGS
@given(vector, vector, vector, vector, radius)
def test_cylinder(P, S, C, z, R):
    status, length, Q, T = wrap_cylinder(P, S, C, z, R)
    check(status, length, P, S, (Q, T))
    if not st.is_wrapped(status):
        np.testing.assert_array_equal(Q, P)
        np.testing.assert_array_equal(T, S)


@SETTINGS
@given(vector, vector, vector, radius)
def test_sphere(P, S, C, R):
    status, length, Q, T = wrap_sphere(P, S, C, R)
    check(status, length, P, S, (Q, T))


@SETTINGS
@example(np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]), np.zeros(3), np.array([0.0, 1.0, 1.0]), 1.0)
@given(vector, vector, vector, vector, radius)
def test_stub(P, S, C, z, R):
    status, length, Q, T = wrap_stub(P, S, C, z, R)
    check(status, length, P, S, (Q, T))


@SETTINGS
@given(vector, vector, vector, vector, radius, vector, vector, radius)
def test_double_cylinder(P, S, C1, z1, R1, C2, z2, R2):
    status, length, Q1, T1, Q2, T2, a1, a2 = wrap_double_cylinder(P, S, C1, z1, R1, C2, z2, R2)
    check(status, length, P, S, (Q1, T1, Q2, T2))
    assert (a1 or a2) == st.is_wrapped(status)
