"""Wrapping over two one-sided cylinders in series (Garner & Pandy 2000; EPFL data set WRAPPING.md).

Cylinder 1 (U) lies on the P side, cylinder 2 (V) on the S side.  The path is P -> Q1 -> (helix on U) -> G ->
straight bridge -> H -> (helix on V) -> T2 -> S, with G = T1 and H = Q2.  G and H come from the source's
fixed-point iteration: wrap P -> H over U, take its exit point as G (P if U is inactive); wrap G -> S over V, take
its entry point as the new H (S if V is inactive); repeat until H moves less than ``FIXED_POINT_TOLERANCE``.  At
the fixed point the bridge is tangent to both helices, so the path is a geodesic.  The iteration converges
linearly at a steady ratio along one direction; after two such passes H is extrapolated to the limit (Aitken's
delta-squared on the step), which halves the number of passes and leaves the fixed point unchanged.  The
iteration starts from H = S (the source starts from an arbitrary point on V) and fails with ``NOT_CONVERGED``,
rather than silently, after ``FIXED_POINT_MAX_PASSES`` passes or as soon as H returns to where it was two passes
before: near a cylinder's 180 deg limit the active flags can alternate with no consistent path.  Which cylinders
are active is read from the last pass.  A pass computes only what the next one needs (whether each cylinder
wraps, U's exit point, V's entry point); lengths and tangents are completed once, from the last pass.
"""

import math

import numpy as np
from numba import njit

from glenosim.geometry import status as st
from glenosim.geometry._vector import (
    POINT_TOLERANCE,
    add,
    all_finite,
    combine,
    cross,
    distance,
    dot,
    norm,
    scale,
    store,
    sub,
    unit_or_zero,
    vec,
)
from glenosim.geometry.cylinder import (
    axial_input_fault,
    axial_split,
    cylinder_absolute,
    cylinder_arc,
    cylinder_entry,
    cylinder_exit,
    cylinder_wrap,
)

FIXED_POINT_TOLERANCE = 1e-10  # m (the source's 1e-7 mm)
# The continuous mode stops its iterations once H moves less than this, m.  Against FIXED_POINT_TOLERANCE, over
# the 2 deg workspace sweeps of default and full: the contact points move by up to 2.4e-8 m; the length, stationary
# at the fixed point, by 7e-16 m (3e-9 m where the safeguard has shrunk a cylinder to the bridge); no status.
CONTINUOUS_TOLERANCE = 1e-8
FIXED_POINT_MAX_PASSES = 200
# Continuous mode, sense-pair hints (double_cylinder_search): a pair longer than the kept one by more than this
# is named in a hint, m; and the empty hint.
HINT_MARGIN = 1e-3
NO_HINT = 0
# Continuous mode: a straight piece may come this far inside a cylinder (rounding at a tangent point), m.
CLEARANCE_TOLERANCE = 1e-9
DEPTH_HELIX_SAMPLES = 64  # intervals of a helix where double_cylinder_depth measures it against the other cylinder
DEPTH_REFINEMENTS = 30  # golden-section steps around the deepest of those points
# Aitken-type extrapolation of H after two plain passes with the same active flags whose steps are parallel
# (cos^2 of their angle at least this) and shrink by a steady ratio of at most this.
EXTRAPOLATION_ALIGNMENT = 0.98
EXTRAPOLATION_MAX_RATIO = 0.9


@njit(cache=True, error_model="numpy", forceinline=True)
def _is_reduced(status):
    return status == st.WRAPPED_RADIUS_REDUCED or status == st.NO_WRAP_RADIUS_REDUCED


@njit(cache=True, error_model="numpy", forceinline=True)
def _combine_status(reduced, wrapped):
    if wrapped:
        return st.WRAPPED_RADIUS_REDUCED if reduced else st.WRAPPED
    return st.NO_WRAP_RADIUS_REDUCED if reduced else st.NO_WRAP


@njit(cache=True, error_model="numpy", forceinline=True)
def _wrap_toward(pz1, pp1, rho1, H, C1, u1, R1, P):
    """U's half of a pass: the wrap from P (split ``pz1, pp1, rho1`` about U's axis ``u1`` through C1) toward H in
    the sense of R1.  Returns (status, arc, H's split, G: U's exit point, P where U does not wrap)."""
    split = axial_split(sub(H, C1), u1)
    status, arc = cylinder_arc(pz1, pp1, rho1, split[0], split[1], split[2], u1, R1)
    G = add(cylinder_exit(pz1, split[0], split[1], split[2], u1, arc)[0], C1) if st.is_wrapped(status) else P
    return status, arc, split, G


@njit(cache=True, error_model="numpy", forceinline=True)
def double_cylinder_source(P, S, C1, z1, R1, C2, z2, R2, first=None,  # noqa: C901 (the source's loop, in order)
                           tolerance=FIXED_POINT_TOLERANCE):
    """Double-cylinder wrap on tuples (one frame, m), the ``source`` wrapping mode.

    Returns ``(status, length, (q1, t1, q2, t2), (tq1, tt1, tq2, tt2), active1, active2)``: the contact points and
    the unit path tangents there (pointing from P toward S).  An inactive cylinder's contact points collapse onto
    the neighbouring end point (P for U, S for V); a failed wrap returns the straight line.

    Each pass runs the single-cylinder steps of :func:`~glenosim.geometry.cylinder.cylinder_core` that the
    iteration needs (U's exit point, V's entry point), with the fixed ends split once; the rest of the two wraps is
    completed from the last pass.  A failure is reported as the first of the per-cylinder checks to fail, in the
    order of the passes (U's input, U's wrap, V's input, V's wrap).  ``first``: U's half of the first pass
    (:func:`_wrap_toward` toward S), when the caller has it already; ``tolerance``: how little H must move for
    the iteration to stop, m.
    """
    straight = distance(P, S)
    line = unit_or_zero(sub(S, P))
    fail_points = (P, P, S, S)
    fail_tangents = (line, line, line, line)
    if not (all_finite(P) and all_finite(S) and math.isfinite(R1) and math.isfinite(R2)):
        return st.NON_FINITE_INPUT, straight, fail_points, fail_tangents, False, False
    fault1, u1 = axial_input_fault(P, S, C1, z1, R1)
    if fault1:
        return fault1, straight, fail_points, fail_tangents, False, False
    fault2, u2 = axial_input_fault(P, S, C2, z2, R2)  # G is finite where P is
    pz1, pp1, rho1 = axial_split(sub(P, C1), u1)  # U's fixed end
    sz2, sp2, sig2 = axial_split(sub(S, C2), u2)  # V's fixed end
    H = S
    converged = False
    s1 = s2 = st.NO_WRAP
    G = H_new = P
    split1 = (0.0, P, 0.0)  # the varying ends of the last pass: H for U, G for V
    split2 = (0.0, P, 0.0)
    arc1 = arc2 = (0.0, 0.0, 0.0, 0.0, 0.0)
    H_is_S = True  # H is S itself, so U's last wrap was P -> S
    H_before = P  # H two plain passes back, to detect a 2-cycle
    step_before = P  # the previous pass's step of H, for the extrapolation
    have_step = False
    flags_before = (False, False)
    for passes in range(FIXED_POINT_MAX_PASSES):
        if not all_finite(H):
            return st.NON_FINITE_INPUT, straight, fail_points, fail_tangents, False, False
        if passes == 0 and first is not None:
            s1, arc1, split1, G = first
        else:
            s1, arc1, split1, G = _wrap_toward(pz1, pp1, rho1, H, C1, u1, R1, P)
        if s1 < 0:
            return s1, straight, fail_points, fail_tangents, False, False
        if not all_finite(G):
            return st.NON_FINITE_INPUT, straight, fail_points, fail_tangents, False, False
        if fault2:
            return fault2, straight, fail_points, fail_tangents, False, False
        split2 = axial_split(sub(G, C2), u2)
        s2, arc2 = cylinder_arc(split2[0], split2[1], split2[2], sz2, sp2, sig2, u2, R2)
        if s2 < 0:
            return s2, straight, fail_points, fail_tangents, False, False
        H_new = add(cylinder_entry(split2[0], split2[1], split2[2], sz2, u2, arc2)[0], C2) if st.is_wrapped(s2) else S
        step = sub(H_new, H)
        if norm(step) < tolerance:
            converged = True
            break
        if distance(H_new, H_before) < tolerance:
            break  # the active flags alternate: no consistent path
        H_before = H
        flags = (st.is_wrapped(s1), st.is_wrapped(s2))
        H_next = H_new
        extrapolated = False
        if have_step and flags == flags_before:
            # Linear convergence at a steady ratio k along one direction: jump to the limit H_new + k/(1-k) step.
            k = dot(step, step_before) / dot(step_before, step_before)
            aligned = dot(step, step_before) ** 2 >= EXTRAPOLATION_ALIGNMENT * dot(step, step) * dot(
                step_before, step_before)
            if 0.0 < k <= EXTRAPOLATION_MAX_RATIO and aligned:
                H_next = combine(1.0, H_new, k / (1.0 - k), step)
                extrapolated = True
                H_before = P  # the next step starts from an extrapolated point: no 2-cycle test against it
        have_step = not extrapolated
        step_before = step
        flags_before = flags
        H = H_next
        H_is_S = not flags[1] and not extrapolated
    if not converged:
        return st.NOT_CONVERGED, straight, fail_points, fail_tangents, False, False
    active1 = st.is_wrapped(s1)
    active2 = st.is_wrapped(s2)
    reduced = _is_reduced(s1) or _is_reduced(s2)
    if active2:
        L2, _, t2, tq2, tt2 = cylinder_wrap(split2[0], split2[1], split2[2], sz2, sp2, sig2, u2, arc2)
        t2 = add(t2, C2)
        if not active1:
            return s2, L2, (P, P, H_new, t2), (line, line, tq2, tt2), False, True
        # U's path ran P -> G -> H (this pass's target), V's G -> H_new -> S: count the bridge once
        L1, q1, _, tq1, tt1 = cylinder_wrap(pz1, pp1, rho1, split1[0], split1[1], split1[2], u1, arc1)
        length = L1 - distance(G, H) + L2
        return _combine_status(reduced, True), length, (add(q1, C1), G, H_new, t2), (tq1, tt1, tq2, tt2), True, True
    if active1:
        if H_is_S:  # U's last wrap was already the one toward S
            L1, q1, _, tq1, tt1 = cylinder_wrap(pz1, pp1, rho1, split1[0], split1[1], split1[2], u1, arc1)
            return s1, L1, (add(q1, C1), G, S, S), (tq1, tt1, line, line), True, False
        s1, L1, q1, G, tq1, tt1 = cylinder_absolute(P, S, C1, z1, R1)
        if s1 < 0 or not st.is_wrapped(s1):
            return s1, straight, fail_points, fail_tangents, False, False
        return s1, L1, (q1, G, S, S), (tq1, tt1, line, line), True, False
    return _combine_status(reduced, False), straight, fail_points, fail_tangents, False, False


@njit(cache=True, error_model="numpy", forceinline=True)
def _segment_offsets(a, b, C, z):
    """``(u, d)``: the offset of a from the unit axis ``z`` through C and the part of b - a normal to it (m)."""
    u = combine(1.0, sub(a, C), -dot(sub(a, C), z), z)
    d = sub(b, a)
    return u, combine(1.0, d, -dot(d, z), z)


@njit(cache=True, error_model="numpy", forceinline=True)
def _closest_to_axis(u, d):
    """The segment's smallest distance from the axis, from :func:`_segment_offsets` (m)."""
    dd = dot(d, d)
    t = min(max(-dot(u, d) / dd, 0.0), 1.0) if dd > 0.0 else 0.0
    return norm(combine(1.0, u, t, d))


@njit(cache=True, error_model="numpy", forceinline=True)
def _cylinder_penetration(a, b, C, z, r):
    """How deep the segment a -> b comes inside the infinite cylinder of radius ``r`` about the unit axis ``z``
    through C (tuples, m), negative when it stays outside.  As the radius safeguard does for a wrap, the radius
    is first reduced to the distance of a or b from the axis where that is smaller."""
    u, d = _segment_offsets(a, b, C, z)
    return min(r, norm(u), norm(combine(1.0, u, 1.0, d))) - _closest_to_axis(u, d)


@njit(cache=True, error_model="numpy", forceinline=True)
def _piece_depth(a, b, C, z, r, to_ends):
    """:func:`_cylinder_penetration` if ``to_ends``, else the same without reducing the radius to the distance of
    a or b from the axis (m, negative outside)."""
    if to_ends:
        return _cylinder_penetration(a, b, C, z, r)
    u, d = _segment_offsets(a, b, C, z)
    return r - _closest_to_axis(u, d)


@njit(cache=True, error_model="numpy", forceinline=True)
def _pieces_depth(P, S, points, active1, active2, C1, u1, r1, C2, u2, r2, to_ends):
    """How deep the straight pieces of a double-cylinder path come inside the cylinders next to them (radii r1, r2;
    m, negative outside; :func:`_piece_depth`): P -> Q1 into U, the bridge into either, T2 -> S into V; with U alone
    active, T1 -> S into V too, with V alone (or neither, the contact points on P and S), P -> Q2 into U.  The far
    pieces are not measured against the other cylinder: an infinite cylinder's extension far from its bone is no
    obstacle."""
    q1, t1, q2, t2 = points
    if active1 and active2:
        return max(_piece_depth(P, q1, C1, u1, r1, to_ends), _piece_depth(t1, q2, C1, u1, r1, to_ends),
                   _piece_depth(t1, q2, C2, u2, r2, to_ends), _piece_depth(t2, S, C2, u2, r2, to_ends))
    if active1:
        return max(_piece_depth(P, q1, C1, u1, r1, to_ends), _piece_depth(t1, S, C1, u1, r1, to_ends),
                   _piece_depth(t1, S, C2, u2, r2, to_ends))
    return max(_piece_depth(P, q2, C1, u1, r1, to_ends), _piece_depth(P, q2, C2, u2, r2, to_ends),
               _piece_depth(t2, S, C2, u2, r2, to_ends))


@njit(cache=True, error_model="numpy", forceinline=True)
def _pieces_clear(P, S, points, active1, active2, C1, u1, r1, C2, u2, r2):
    """Whether the straight pieces of a double-cylinder path stay outside the cylinders next to them
    (:func:`_pieces_depth`, the radius reduced as the source's safeguard does; within ``CLEARANCE_TOLERANCE``)."""
    return _pieces_depth(P, S, points, active1, active2, C1, u1, r1, C2, u2, r2, True) <= CLEARANCE_TOLERANCE


@njit(cache=True, error_model="numpy", forceinline=True)
def _first_half_and_bound(P, S, C1, u1, R1):
    """U's half of the first pass toward S in the sense of R1 (:func:`_wrap_toward`) and the length of U's wrap
    P -> S alone it completes (:func:`_wrap_alone_length`)."""
    pz1, pp1, rho1 = axial_split(sub(P, C1), u1)
    first = _wrap_toward(pz1, pp1, rho1, S, C1, u1, R1, P)
    status, arc, split = first[0], first[1], first[2]
    if not st.is_wrapped(status):
        return first, distance(P, S)
    return first, cylinder_wrap(pz1, pp1, rho1, split[0], split[1], split[2], u1, arc)[0]


@njit(cache=True, error_model="numpy", forceinline=True)
def _wrap_alone_length(P, S, C, z, R):
    """Length of the one-cylinder wrap P -> S in the sense of R (the source's rule and radius safeguard), or
    ``|PS|`` where it does not wrap (m)."""
    status, length = cylinder_absolute(P, S, C, z, R)[:2]
    return length if st.is_wrapped(status) else distance(P, S)


@njit(cache=True, error_model="numpy", forceinline=True)
def _with(values, k, value):
    """The 4-tuple ``values`` with entry k replaced by ``value``."""
    return (value if k == 0 else values[0], value if k == 1 else values[1], value if k == 2 else values[2],
            value if k == 3 else values[3])


@njit(cache=True, error_model="numpy", forceinline=True)
def sense_hint(kept, lengths):
    """A continuous double cylinder's hint for nearby poses (:func:`double_cylinder_search`): the kept sense pair
    ``kept`` (0-3, bit 1 flipping U's sense and bit 2 V's; -1: none, then ``NO_HINT``) in bits 0-2 as kept + 1,
    and in bit 4 + k each pair k whose length (its converged length, or the bound it was skipped by; ``lengths``,
    m, infinite for a pair not iterated or failed) exceeds the kept pair's by more than ``HINT_MARGIN``."""
    if kept < 0:
        return NO_HINT
    hint = kept + 1
    for k in range(4):
        if math.isfinite(lengths[k]) and lengths[k] > lengths[kept] + HINT_MARGIN:
            hint |= 1 << (4 + k)
    return hint


@njit(cache=True, error_model="numpy", forceinline=True)
def double_cylinder_search(P, S, C1, z1, R1, C2, z2, R2, hint):
    """The ``continuous`` wrapping mode of :func:`double_cylinder_source`: ``(result, hint for a nearby pose)``, the
    result as :func:`double_cylinder_source` returns it.

    Straight when the straight line clears both cylinders.  Otherwise the source's iteration is run for the pairs
    of turning senses (the radii's magnitudes with either sign), and the shortest converged path whose straight
    pieces stay outside both cylinders is kept: each such path is locally shortest, so the shortest of them is
    the shortest path over the pair, whatever the signs of R1 and R2 prescribe.  The clearance radii are |R|
    reduced, as the source's radius safeguard does, to the distance of the cylinder's own fixed end (P for U, S
    for V) from its axis.  If no path is admissible, the shortest converged one is kept and its status says
    ``NOT_CONVERGED`` when none converged.

    Each pair's iteration stops at ``CONTINUOUS_TOLERANCE``.  Each pair has a bound, the longer of its two
    cylinders' wraps alone (:func:`_wrap_alone_length`), and a pair whose bound is no shorter than an admissible
    path already found is skipped.  The pairs are iterated in the order of the sum of those two wraps, which
    puts the shortest pair first more often than the bound's order does, so fewer pairs are iterated.  A path
    over both cylinders, each passed on the side of its sense, is no shorter than either wrap alone, so for those
    the bound holds (but where the iteration shrinks a cylinder to the bridge); a pair whose iteration would end
    on one cylinder is skipped by it as well, which over the workspace sweeps changes no choice
    (tests/unit/test_wrap_continuous.py).

    ``hint`` (:func:`sense_hint`, ``NO_HINT`` for none) comes from the same line at a pose where no pair's length
    differs from here by ``HINT_MARGIN / 2`` or more (every point of the path moved by far less).  The pairs it
    names as longer than its kept pair by more than ``HINT_MARGIN`` there are then longer than it here too, so
    they are iterated only if that pair is neither an admissible path here nor skipped by its bound: the kept path
    is the one kept without the hint.
    """
    fault1, u1 = axial_input_fault(P, S, C1, z1, R1)
    fault2, u2 = axial_input_fault(P, S, C2, z2, R2)
    if fault1 or fault2:
        return double_cylinder_source(P, S, C1, z1, R1, C2, z2, R2), NO_HINT
    r1 = min(abs(R1), axial_split(sub(P, C1), u1)[2])
    r2 = min(abs(R2), axial_split(sub(S, C2), u2)[2])
    line = unit_or_zero(sub(S, P))
    straight = (st.NO_WRAP, distance(P, S), (P, P, S, S), (line, line, line, line), False, False)
    if max(_cylinder_penetration(P, S, C1, u1, r1), _cylinder_penetration(P, S, C2, u2, r2)) <= 0.0:
        return straight, NO_HINT
    first_p, b1p = _first_half_and_bound(P, S, C1, u1, abs(R1))
    first_m, b1m = _first_half_and_bound(P, S, C1, u1, -abs(R1))
    b2p, b2m = _wrap_alone_length(P, S, C2, u2, abs(R2)), _wrap_alone_length(P, S, C2, u2, -abs(R2))
    bounds = (max(b1p, b2p), max(b1m, b2p), max(b1p, b2m), max(b1m, b2m))  # pair k: bit 1 flips U, bit 2 V
    guesses = (b1p + b2p, b1m + b2p, b1p + b2m, b1m + b2m)
    best = straight
    best_ok = False
    found = False
    best_pair = -1
    lengths = (math.inf, math.inf, math.inf, math.inf)  # each pair's converged length, or its bound where skipped
    kept = (hint & 7) - 1  # the hint's kept pair (-1: none)
    deferred = hint >> 4  # the pairs it names as longer than that one
    kept_settled = False  # the kept pair is an admissible path here, or skipped by its bound
    tried = 0
    for _ in range(5):
        k = -1
        for i in range(4):
            if not (tried >> i) & 1 and not (deferred >> i) & 1 and (k < 0 or guesses[i] < guesses[k]):
                k = i
        if k < 0:
            if deferred == 0 or (kept_settled and best_ok):
                break  # the hint's longer pairs are longer than an admissible path here
            deferred = 0
            continue
        tried |= 1 << k
        if best_ok and bounds[k] >= best[1]:
            lengths = _with(lengths, k, bounds[k])
            kept_settled = kept_settled or k == kept
            continue  # no shorter than an admissible path already found
        sense1 = -1.0 if k & 1 else 1.0
        sense2 = -1.0 if k & 2 else 1.0
        candidate = double_cylinder_source(P, S, C1, z1, sense1 * abs(R1), C2, z2, sense2 * abs(R2),
                                           first_m if k & 1 else first_p, CONTINUOUS_TOLERANCE)
        if candidate[0] < 0:
            if not found:
                best = candidate
            continue
        lengths = _with(lengths, k, candidate[1])
        ok = _pieces_clear(P, S, candidate[2], candidate[4], candidate[5], C1, u1, r1, C2, u2, r2)
        kept_settled = kept_settled or (k == kept and ok)
        if not found or (ok and not best_ok) or (ok == best_ok and candidate[1] < best[1]):
            best, best_ok, found, best_pair = candidate, ok, True, k
    return best, sense_hint(best_pair if best_ok else -1, lengths)


@njit(cache=True, error_model="numpy", forceinline=True)
def double_cylinder_continuous(P, S, C1, z1, R1, C2, z2, R2):
    """The ``continuous`` wrapping mode of :func:`double_cylinder_source` (same arguments and result), without a
    hint (:func:`double_cylinder_search`)."""
    return double_cylinder_search(P, S, C1, z1, R1, C2, z2, R2, NO_HINT)[0]


@njit(cache=True, error_model="numpy", forceinline=True)
def double_cylinder_absolute(P, S, C1, z1, R1, C2, z2, R2, continuous=False):
    """:func:`double_cylinder_continuous` if ``continuous``, else :func:`double_cylinder_source`."""
    if continuous:
        return double_cylinder_continuous(P, S, C1, z1, R1, C2, z2, R2)
    return double_cylinder_source(P, S, C1, z1, R1, C2, z2, R2)


@njit(cache=True, error_model="numpy")
def wrap_double_cylinder(P, S, C1, z1, R1, C2, z2, R2, continuous=False):
    """Wrap the straight line P -> S over cylinder 1 (U, P side) then cylinder 2 (V, S side).

    P, S: end points; C1, C2: points on the axes; z1, z2: axis directions (float64[3], one common frame, m);
    R1, R2: signed radii, m (sign: turning sense, as in :func:`~glenosim.geometry.cylinder.wrap_cylinder`);
    continuous: the wrapping mode (False: ``source``).
    Returns ``(status, length, Q1, T1, Q2, T2, active1, active2)``: a :mod:`~glenosim.geometry.status` code,
    the whole P -> S length (m), entry/exit contact points on U and on V (float64[3]; T1 is G and Q2 is H of
    WRAPPING.md; an inactive cylinder's points collapse onto P for U, S for V), and which cylinders are touched.
    """
    status, length, contacts, _, a1, a2 = double_cylinder_absolute(
        vec(P), vec(S), vec(C1), vec(z1), R1, vec(C2), vec(z2), R2, continuous
    )
    points = np.empty((4, 3))
    for i in range(4):
        store(points[i], contacts[i])
    return status, length, points[0], points[1], points[2], points[3], a1, a2


@njit(cache=True, error_model="numpy", forceinline=True)
def _helix_point_depth(fraction, ha, hb, ra, e, f, angle, C, z, C_other, z_other, r_other):
    """How deep the point ``fraction`` of the way along a helix (:func:`_helix_depth`) lies inside the other
    cylinder (m, negative outside)."""
    turn = fraction * angle
    X = add(combine(ra * math.cos(turn), e, ra * math.sin(turn), f), scale(ha + fraction * (hb - ha), z))
    return r_other - axial_split(sub(add(C, X), C_other), z_other)[2]


@njit(cache=True, error_model="numpy", forceinline=True)
def _helix_depth(A, B, C, z, C_other, z_other, r_other):
    """How deep the helix from A to B on the cylinder about the unit axis ``z`` through C, the short way round (a
    wrap's arc, at most 180 deg), comes inside the other cylinder (radius ``r_other``; m, negative outside): the
    deepest of ``DEPTH_HELIX_SAMPLES + 1`` points, refined by a golden-section search over the intervals beside it."""
    ha, pa, ra = axial_split(sub(A, C), z)
    hb, pb, _ = axial_split(sub(B, C), z)
    if ra <= POINT_TOLERANCE:
        return -math.inf
    e = scale(1.0 / ra, pa)
    f = cross(z, e)
    angle = math.atan2(dot(pb, f), dot(pb, e))
    best, at = -math.inf, 0
    for k in range(DEPTH_HELIX_SAMPLES + 1):
        depth = _helix_point_depth(k / DEPTH_HELIX_SAMPLES, ha, hb, ra, e, f, angle, C, z, C_other, z_other, r_other)
        if depth > best:
            best, at = depth, k
    lo = max(at - 1, 0) / DEPTH_HELIX_SAMPLES
    hi = min(at + 1, DEPTH_HELIX_SAMPLES) / DEPTH_HELIX_SAMPLES
    golden = 0.5 * (math.sqrt(5.0) - 1.0)
    for _ in range(DEPTH_REFINEMENTS):
        a = hi - golden * (hi - lo)
        b = lo + golden * (hi - lo)
        if (_helix_point_depth(a, ha, hb, ra, e, f, angle, C, z, C_other, z_other, r_other)
                >= _helix_point_depth(b, ha, hb, ra, e, f, angle, C, z, C_other, z_other, r_other)):
            hi = b
        else:
            lo = a
    refined = _helix_point_depth(0.5 * (lo + hi), ha, hb, ra, e, f, angle, C, z, C_other, z_other, r_other)
    return max(best, refined)


@njit(cache=True, error_model="numpy")
def double_cylinder_depth(P, S, C1, z1, R1, C2, z2, R2, continuous):
    """How deep the double-cylinder path P -> S (tuples, one frame, m; the mode's path) comes inside one of its
    cylinders, m; 0 where it stays outside or the wrap fails.  Its straight pieces are measured against the
    cylinders next to them as the continuous mode's admissibility test does (:func:`_pieces_clear`), but with the
    radii reduced only to the distance of each cylinder's own fixed end (P for U, S for V), not to that of a
    contact point inside it; each helix is searched against the other cylinder (:func:`_helix_depth`).  Where the
    two cylinders overlap (docs/wrapping.md) this is how far the path passes through one of them."""
    fault1, u1 = axial_input_fault(P, S, C1, z1, R1)
    fault2, u2 = axial_input_fault(P, S, C2, z2, R2)
    if fault1 or fault2:
        return 0.0
    status, _, points, _, active1, active2 = double_cylinder_absolute(P, S, C1, z1, R1, C2, z2, R2, continuous)
    if status < 0:
        return 0.0
    q1, t1, q2, t2 = points
    r1 = min(abs(R1), axial_split(sub(P, C1), u1)[2])
    r2 = min(abs(R2), axial_split(sub(S, C2), u2)[2])
    depth = _pieces_depth(P, S, points, active1, active2, C1, u1, r1, C2, u2, r2, False)
    if active1:
        depth = max(depth, _helix_depth(q1, t1, C1, u1, C2, u2, r2))
    if active2:
        depth = max(depth, _helix_depth(q2, t2, C2, u2, C1, u1, r1))
    return max(depth, 0.0)
