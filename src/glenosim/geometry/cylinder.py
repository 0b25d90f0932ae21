"""One-sided wrapping over an infinite cylinder (Garner & Pandy 2000; EPFL data set WRAPPING.md).

The tangent construction is done in the plane normal to the axis z; the path is then lifted to a helix by
unrolling the surface, so P -> Q -> (arc) -> T -> S is one straight line on the unrolled cylinder.  The sign of
the radius chooses the side: R > 0 wraps counter-clockwise about +z travelling from P to S, R < 0 clockwise.
The obstacle is active only when the arc from Q to T in that sense spans 0..180 deg; otherwise the path is
straight, whichever side the straight line passes.  Arc angles come from atan2.
"""

import math

from numba import njit

from . import status as st
from ._vector import (
    POINT_TOLERANCE,
    add,
    all_finite,
    combine,
    cross,
    dot,
    norm,
    scale,
    straight_result,
    sub,
    to_array,
    unit_or_zero,
    vec,
)


@njit(cache=True, error_model="numpy", forceinline=True)
def cylinder_core(p, s, z, R):
    """Wrap p -> s over the cylinder of signed radius ``R`` (m) about the unit axis ``z`` through the origin.

    ``p``, ``s``: end points relative to a point on the axis (tuples, m).  Returns
    ``(status, length, q, t, tq, tt)`` with ``q``/``t`` the entry/exit contact points relative to the same
    point (``q = p``, ``t = s`` when the path is straight or the wrap failed) and ``tq``/``tt`` the unit path
    tangents there, pointing from p toward s.  Applies the source's radius safeguard.
    """
    pz = dot(p, z)
    sz = dot(s, z)
    pp = combine(1.0, p, -pz, z)
    sp = combine(1.0, s, -sz, z)
    rho = norm(pp)
    sig = norm(sp)
    if rho <= POINT_TOLERANCE or sig <= POINT_TOLERANCE:
        return straight_result(st.END_POINT_ON_AXIS, p, s)
    r = abs(R)
    if r == 0.0:
        return straight_result(st.NO_WRAP, p, s)
    reduced = False
    if min(rho, sig) < r:
        r = min(rho, sig)
        reduced = True
    sgn = 1.0 if R >= 0.0 else -1.0
    a = math.sqrt(max(rho * rho - r * r, 0.0))  # in-plane tangent lengths
    c = math.sqrt(max(sig * sig - r * r, 0.0))
    # Arc Q -> T in the prescribed sense: phi = gamma - alpha_p - alpha_s, gamma the angle p -> s in that sense,
    # alpha = atan2(tangent length, r).  One atan2 of the product of the three unit complex numbers gives phi
    # modulo 2 pi in (-pi, pi]; phi in [0, pi] (a wrap) is exactly a non-negative result.
    d = dot(pp, sp)
    x = sgn * dot(z, cross(pp, sp))
    A = r * r - a * c
    B = r * (a + c)
    phi = math.atan2(x * A - d * B, d * A + x * B)
    if phi < 0.0:
        return straight_result(st.NO_WRAP_RADIUS_REDUCED if reduced else st.NO_WRAP, p, s)
    q_plane = combine(r * r / (rho * rho), pp, sgn * r * a / (rho * rho), cross(z, pp))
    t_plane = combine(r * r / (sig * sig), sp, -sgn * r * c / (sig * sig), cross(z, sp))
    unrolled = a + r * phi + c
    rise = sz - pz
    if unrolled > 0.0:
        qz = pz + rise * a / unrolled
        tz = pz + rise * (a + r * phi) / unrolled
    else:
        qz = pz
        tz = sz
    length = math.sqrt(unrolled * unrolled + rise * rise)
    q = add(q_plane, scale(qz, z))
    t = add(t_plane, scale(tz, z))
    # The unrolled path is one straight line: tangent = (unrolled length along the turning direction, rise).
    k = sgn * unrolled / r
    tq = unit_or_zero(combine(k, cross(z, q_plane), rise, z))
    tt = unit_or_zero(combine(k, cross(z, t_plane), rise, z))
    return (st.WRAPPED_RADIUS_REDUCED if reduced else st.WRAPPED), length, q, t, tq, tt


@njit(cache=True, error_model="numpy", forceinline=True)
def unit_axis(z):
    """``(ok, z / |z|)`` for an axis tuple; ``ok`` is False for a zero or non-finite axis."""
    n = norm(z)
    if not (n > 1e-12 and math.isfinite(n)):
        return False, z
    return True, scale(1.0 / n, z)


@njit(cache=True, error_model="numpy", forceinline=True)
def axial_input_fault(P, S, C, z, R):
    """``(fault, unit z)`` for an obstacle with an axis: a failure status for non-finite input or a zero axis,
    or 0 (every failure status is negative) when the input is usable."""
    if not (all_finite(P) and all_finite(S) and all_finite(C) and math.isfinite(R)):
        return st.NON_FINITE_INPUT, z
    ok, zu = unit_axis(z)
    if not ok:
        return (st.NON_FINITE_INPUT if not all_finite(z) else st.ZERO_AXIS), z
    return 0, zu


@njit(cache=True, error_model="numpy", forceinline=True)
def relative_to_absolute(status, length, q, t, tq, tt, P, S, C):
    """A core kernel's result (points relative to C) in the frame of P and S; exactly P and S when straight."""
    if not st.is_wrapped(status):
        return straight_result(status, P, S)  # exactly P and S, not P - C + C
    return status, length, add(q, C), add(t, C), tq, tt


@njit(cache=True, error_model="numpy", forceinline=True)
def cylinder_absolute(P, S, C, z, R):
    """:func:`cylinder_core` on absolute points (tuples, one frame); ``z`` need not be unit."""
    fault, zu = axial_input_fault(P, S, C, z, R)
    if fault:
        return straight_result(fault, P, S)
    status, length, q, t, tq, tt = cylinder_core(sub(P, C), sub(S, C), zu, R)
    return relative_to_absolute(status, length, q, t, tq, tt, P, S, C)


@njit(cache=True, error_model="numpy")
def wrap_cylinder(P, S, C, z, R):
    """Wrap the straight line P -> S over an infinite one-sided cylinder.

    P, S: end points; C: a point on the axis; z: axis direction (float64[3], one common frame, m);
    R: signed radius, m (R > 0 counter-clockwise about +z from P to S).
    Returns ``(status, length, Q, T)``: a :mod:`~glenosim.geometry.status` code, the whole P -> S length (m),
    and the entry and exit contact points (float64[3]; P and S when the path is straight or the wrap failed).
    """
    status, length, q, t, _, _ = cylinder_absolute(vec(P), vec(S), vec(C), vec(z), R)
    return status, length, to_array(q), to_array(t)
