"""Wrapping over a stub: a cylinder of radius |R| along -z from the centre C, capped on the +z side by a
hemisphere of the same radius centred at C (Garner & Pandy 2000; EPFL data set WRAPPING.md).

The cases follow the source.  The end point with the larger height along z is taken as the upper one; when that
is P rather than S the two are swapped and the cylinder's turning sense (sign of R) is flipped, and contact points
are swapped back at the end.  Both ends above the junction plane z = 0: sphere wrap.  Both at or below: one-sided
cylinder wrap.  Straddling: the cylinder alone (tried only if the upper point lies radially outside the cylinder)
is accepted if it does not wrap or its contact points stay at z <= 0; else the sphere alone if it does not wrap
or its contact points stay at z > 0; else the path runs as a helix on the cylinder up to a point W on the
junction circle and on from W along a great circle of the sphere.

W is where the path has no kink: a root of dL/du (u: helix arc angle past the cylinder contact point), which is
the source's kink equation.  This kernel scans dL/du over the admissible range, solves every rise through zero by
Newton's method kept inside its sign-change bracket (so it cannot diverge) and keeps the shortest such path, where
the source runs one unguarded Newton solve.  When no path exists in the prescribed turning sense (the straight
line crosses the stub near the junction on the forbidden side), the source solves again in the opposite sense;
so does this kernel (a cylinder wrap with both contacts at z <= 0, else a junction path) and flags the result
``WRAPPED_OPPOSITE_SENSE``.  Radius safeguard as in the source: |R| is reduced to the smallest distance of an end
point from the axis, the 3-D distance from C for a point on the sphere side (``WRAPPED_RADIUS_REDUCED`` then takes
precedence over ``WRAPPED_OPPOSITE_SENSE``).
"""

import math

from numba import njit

from . import status as st
from ._vector import (
    POINT_TOLERANCE,
    add,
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
from .cylinder import axial_input_fault, cylinder_core, relative_to_absolute
from .sphere import sphere_core

# Junction solve: stop when the bracket on the helix arc angle is narrower than this, rad.
JUNCTION_TOLERANCE = 1e-13
JUNCTION_MAX_ITERATIONS = 200
# Samples of dL/du over the helix arc range searched for rises through zero.
JUNCTION_SCAN = 32


@njit(cache=True, error_model="numpy", forceinline=True)
def _junction_slope(u, a, r, lz, hz, sig, u_h):
    """dL/du / r and its derivative for the helix-then-great-circle path (see :func:`junction_core`).

    The helix term is the cosine of the helix's slope, the sphere term minus that of the great circle at W.
    Where a term is 0/0 (the helix starting at l on the junction plane; W at h's azimuth with h on the junction
    plane) it takes its limit from the admissible side: 1 and 0.
    """
    A = a + r * u
    sw = math.hypot(A, lz)
    d = u - u_h
    sd = math.sin(d)
    sv = math.hypot(hz, sig * sd)
    helix, d_helix = (A / sw, r * (lz / sw) ** 2 / sw) if sw > 0.0 else (1.0, 0.0)
    sphere, d_sphere = (sig * sd / sv, sig * math.cos(d) * (hz / sv) ** 2 / sv) if sv > 0.0 else (0.0, 0.0)
    return helix + sphere, d_helix + d_sphere


@njit(cache=True, error_model="numpy", forceinline=True)
def _bracketed_root(lo, hi, a, r, lz, hz, sig, u_h):
    """Root of the slope in [lo, hi] where it goes from negative to non-negative: (converged, u)."""
    u = 0.5 * (lo + hi)
    for _ in range(JUNCTION_MAX_ITERATIONS):
        g, dg = _junction_slope(u, a, r, lz, hz, sig, u_h)
        if g < 0.0:
            lo = u
        else:
            hi = u
        if hi - lo <= JUNCTION_TOLERANCE:
            return True, 0.5 * (lo + hi)
        u_new = u - g / dg if dg > 0.0 else 0.5 * (lo + hi)
        if not (lo < u_new < hi):
            u_new = 0.5 * (lo + hi)
        if abs(u_new - u) <= JUNCTION_TOLERANCE:
            return True, u_new
        u = u_new
    return False, u


@njit(cache=True, error_model="numpy", forceinline=True)
def _sphere_arc(theta_w, e1, e2, r, h):
    """Junction point W at azimuth ``theta_w`` and the great-circle angle from W to the tangent point seen from h."""
    w = combine(r * math.cos(theta_w), e1, r * math.sin(theta_w), e2)
    h_len = norm(h)
    alpha_h = math.atan2(math.sqrt(max(h_len * h_len - r * r, 0.0)), r)
    return w, math.atan2(norm(cross(w, h)), dot(w, h)) - alpha_h


@njit(cache=True, error_model="numpy", forceinline=True)
def junction_core(l, h, z, r, sgn):
    """Helix on the cylinder from the lower point ``l`` (z <= 0) to the junction circle, then great circle to
    the upper point ``h`` (z > 0); travel l -> h turns in the sense ``sgn`` (+1: counter-clockwise about +z).

    Points relative to C (tuples, m); ``r`` > 0 the radius, no end point inside.  With ``u`` the helix arc
    angle and A = a + r u its unrolled in-plane length (a: in-plane tangent length from l), the length is
    L(u) = sqrt(A^2 + l_z^2) + r (psi(u) - alpha_h) + sqrt(|h|^2 - r^2), psi the angle W-C-h.  dL/du = 0 is the
    no-kink condition.  The slope is sampled at ``JUNCTION_SCAN`` points on [0, u_h] (u_h: azimuth of h), each
    rise through zero is solved, and the shortest valid (non-negative sphere arc) junction is kept.
    Returns ``(status, length, q, t, tq, tt)``: cylinder contact point q, sphere contact point t and the unit path
    tangents there (pointing from l toward h); ``NO_JUNCTION`` if there is none.
    """
    lz = dot(l, z)
    hz = dot(h, z)
    lp = combine(1.0, l, -lz, z)
    hp = combine(1.0, h, -hz, z)
    rho = norm(lp)
    sig = norm(hp)
    if sig <= POINT_TOLERANCE:
        return straight_result(st.NO_JUNCTION, l, h)
    e1 = scale(1.0 / rho, lp)
    e2 = cross(z, e1)
    a = math.sqrt(max(rho * rho - r * r, 0.0))
    alpha_l = math.atan2(a, r)
    theta_h = math.atan2(dot(hp, e2), dot(hp, e1))
    # azimuth of h ahead of the cylinder contact point, in the travel sense, in [0, 2 pi)
    u_h = sgn * theta_h - alpha_l  # in (-3 pi / 2, pi]
    if u_h < 0.0:
        u_h += 2.0 * math.pi
    c = math.sqrt(max(dot(h, h) - r * r, 0.0))
    best_u = -1.0
    best_length = math.inf
    lo = 0.0
    g_lo, _ = _junction_slope(lo, a, r, lz, hz, sig, u_h)
    for i in range(1, JUNCTION_SCAN + 1):
        hi = u_h * i / JUNCTION_SCAN
        g_hi, _ = _junction_slope(hi, a, r, lz, hz, sig, u_h)
        if g_lo < 0.0 <= g_hi:
            converged, u = _bracketed_root(lo, hi, a, r, lz, hz, sig, u_h)
            if not converged:
                return straight_result(st.NOT_CONVERGED, l, h)
            A = a + r * u
            _, phi_sphere = _sphere_arc(sgn * (alpha_l + u), e1, e2, r, h)
            length = math.sqrt(A * A + lz * lz) + r * phi_sphere + c
            if phi_sphere >= 0.0 and length < best_length:
                best_u = u
                best_length = length
        lo = hi
        g_lo = g_hi
    if best_u < 0.0:
        return straight_result(st.NO_JUNCTION, l, h)
    u = best_u
    A = a + r * u
    theta_q = sgn * alpha_l
    w, _ = _sphere_arc(sgn * (alpha_l + u), e1, e2, r, h)
    q_height = lz * r * u / A if A > 0.0 else lz
    q_plane = combine(r * math.cos(theta_q), e1, r * math.sin(theta_q), e2)
    q = add(q_plane, scale(q_height, z))
    alpha_h = math.atan2(c, r)
    hh = scale(1.0 / norm(h), h)
    m = combine(1.0, w, -dot(w, hh), hh)  # in the great circle's plane, normal to h (zero if W is on C-h)
    m_len = norm(m)
    t = combine(r * math.cos(alpha_h), hh, r * math.sin(alpha_h) / m_len if m_len > 0.0 else 0.0, m)
    tq = unit_or_zero(combine(sgn * A / r, cross(z, q_plane), -lz, z))
    tt = unit_or_zero(cross(unit_or_zero(cross(w, h)), t))
    return st.WRAPPED, best_length, q, t, tq, tt


@njit(cache=True, error_model="numpy", forceinline=True)
def _straddle(l, h, z, r, sgn, sig):
    """The cases for l below and h above the junction plane, in the turning sense ``sgn``; ``(accepted, result)``."""
    if sig > r:
        result = cylinder_core(l, h, z, sgn * r)
        if result[0] < 0 or not st.is_wrapped(result[0]) or dot(result[3], z) <= 0.0:
            return True, result
    result = sphere_core(l, h, r)
    if result[0] < 0 or not st.is_wrapped(result[0]) or dot(result[2], z) > 0.0:
        return True, result
    result = junction_core(l, h, z, r, sgn)
    return result[0] != st.NO_JUNCTION, result


@njit(cache=True, error_model="numpy", forceinline=True)
def _straddle_opposite(l, h, z, r, sgn, sig):
    """Retry in the opposite turning sense: a cylinder wrap with both contacts at z <= 0, else a junction path."""
    if sig > r:
        result = cylinder_core(l, h, z, -sgn * r)
        if st.is_wrapped(result[0]) and dot(result[3], z) <= 0.0:
            return result
    return junction_core(l, h, z, r, -sgn)


@njit(cache=True, error_model="numpy", forceinline=True)
def stub_core(p, s, z, R):
    """Wrap p -> s over the stub of signed radius ``R`` (m), centre at the origin, unit axis ``z``.

    Points relative to the centre (tuples, m).  Returns ``(status, length, q, t, tq, tt)``, q/t the entry/exit
    contact points seen from p (``q = p``, ``t = s`` when straight or failed) and the unit path tangents there,
    pointing from p toward s.
    """
    swapped = dot(p, z) > dot(s, z)
    if swapped:
        l, h, sgn = s, p, (-1.0 if R >= 0.0 else 1.0)
    else:
        l, h, sgn = p, s, (1.0 if R >= 0.0 else -1.0)
    lz = dot(l, z)
    hz = dot(h, z)
    sig = norm(combine(1.0, h, -hz, z))
    d_l = norm(l) if lz > 0.0 else norm(combine(1.0, l, -lz, z))
    d_h = norm(h) if hz > 0.0 else sig
    if d_l <= POINT_TOLERANCE or d_h <= POINT_TOLERANCE:
        return straight_result(st.END_POINT_ON_AXIS, p, s)
    r = abs(R)
    reduced = False
    if min(d_l, d_h) < r:
        r = min(d_l, d_h)
        reduced = True
    opposite = False
    if lz > 0.0:
        status, length, q, t, tq, tt = sphere_core(l, h, r)
    elif hz <= 0.0:
        status, length, q, t, tq, tt = cylinder_core(l, h, z, sgn * r)
    else:
        accepted, (status, length, q, t, tq, tt) = _straddle(l, h, z, r, sgn, sig)
        if not accepted:
            status, length, q, t, tq, tt = _straddle_opposite(l, h, z, r, sgn, sig)
            if st.is_wrapped(status):
                opposite = True
    if status < 0:
        return straight_result(status, p, s)
    if not st.is_wrapped(status):
        return straight_result(st.NO_WRAP_RADIUS_REDUCED if reduced else st.NO_WRAP, p, s)
    if reduced:
        status = st.WRAPPED_RADIUS_REDUCED
    elif opposite:
        status = st.WRAPPED_OPPOSITE_SENSE
    else:
        status = st.WRAPPED
    if swapped:
        return status, length, t, q, scale(-1.0, tt), scale(-1.0, tq)
    return status, length, q, t, tq, tt


@njit(cache=True, error_model="numpy", forceinline=True)
def stub_absolute(P, S, C, z, R):
    """:func:`stub_core` on absolute points (tuples, one frame); ``z`` need not be unit."""
    fault, zu = axial_input_fault(P, S, C, z, R)
    if fault:
        return straight_result(fault, P, S)
    status, length, q, t, tq, tt = stub_core(sub(P, C), sub(S, C), zu, R)
    return relative_to_absolute(status, length, q, t, tq, tt, P, S, C)


@njit(cache=True, error_model="numpy")
def wrap_stub(P, S, C, z, R):
    """Wrap the straight line P -> S over a sphere-capped cylinder (stub).

    P, S: end points; C: centre of the cap sphere; z: axis, pointing from the cylinder into the cap
    (float64[3], one common frame, m); R: signed radius, m (sign: turning sense of the cylinder part, as in
    :func:`~glenosim.geometry.cylinder.wrap_cylinder`).
    Returns ``(status, length, Q, T)``: a :mod:`~glenosim.geometry.status` code, the whole P -> S length (m),
    and the entry and exit contact points (float64[3]; P and S when the path is straight or the wrap failed).
    """
    status, length, q, t, _, _ = stub_absolute(vec(P), vec(S), vec(C), vec(z), R)
    return status, length, to_array(q), to_array(t)
