"""Muscle path assembly: from a pose to path lengths, lines of action and glenohumeral moment arms.

Path layout (EPFL data set, WRAPPING.md "Path layout"): origin -> via A -> obstacle -> via B -> insertion, the
via points optional.  The obstacle wraps the piece between P (via A, else the origin) and S (via B, else the
insertion); the other pieces are straight.  Every point and obstacle part moves with its body.  All vectors are in
the thorax frame, m.

Generalized muscle force.  Treating every contact point as fixed to its obstacle's body, the path length changes
only through its straight pieces (the envelope theorem: the contact points sit where the length is stationary,
and an arc on a rigid obstacle keeps its length), so -dL/dt = sum over straight pieces a -> b whose ends lie on
different bodies of u . (v_a - v_b), u the unit direction from a to b.  The rope thus pulls each such end toward
its neighbour across the piece, and the pulls on each body add up to its share of -dL/dq:

- humerus: the pull vectors summed (``humerus_pull``, per newton) and their moments about GH (``arm``, m), which
  contribute ``E^T arm + J^T humerus_pull`` through the humerus's partial velocities;
- clavicle and scapula: ``girdle_arm`` (m/rad) = sum of pull . (w_b x (x - o_b) + v_b), their velocities per unit
  rate of humerothoracic elevation (:func:`glenosim.kinematics.girdle.shoulder_pose`), which contributes
  ``girdle_arm dtheta/dq``.

So ``-dL/dq = E^T arm + J^T humerus_pull + girdle_arm dtheta/dq`` with the whole girdle following the rhythm, as
long as no wrap switches on or off and no radius is reduced.  For every muscle of the data set the humerus part
is the tail of the path, so ``arm = (x_f - GH) x n_f`` and ``humerus_pull = n_f`` with x_f the first
humerus-fixed point and n_f the unit vector from x_f toward the preceding path point.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from glenosim.geometry import status as st
from glenosim.geometry._vector import POINT_TOLERANCE, add, cross, distance, dot, norm, scale, straight_result, sub
from glenosim.geometry.cylinder import cylinder_absolute
from glenosim.geometry.double_cylinder import (
    NO_HINT,
    double_cylinder_absolute,
    double_cylinder_depth,
    double_cylinder_search,
    double_cylinder_source,
)
from glenosim.geometry.sphere import sphere_absolute
from glenosim.geometry.stub import stub_absolute
from glenosim.model.arrays import (
    HUMERUS,
    OBSTACLE_CYLINDER,
    OBSTACLE_DOUBLE_CYLINDER,
    OBSTACLE_NONE,
    OBSTACLE_SPHERE,
    OBSTACLE_STUB,
    OBSTACLE_TYPE_CODES,
    POINT_INSERTION,
    POINT_ORIGIN,
    POINT_VIA_A,
    POINT_VIA_B,
    THORAX,
    WRAPPING_CONTINUOUS,
    MuscleArrays,
)

ZERO = (0.0, 0.0, 0.0)
# Central-difference step of the double cylinder's generalized force where its path has a kink, m or rad.
DIFFERENCE_STEP = 1e-4


@njit(cache=True, error_model="numpy", forceinline=True)
def _body_vector(body_R, body, local, j, k):
    """``body_R[body] @ local[j, k]``: a body-frame vector of muscle j, part k, in the thorax frame."""
    x, y, z = local[j, k, 0], local[j, k, 1], local[j, k, 2]
    return (
        body_R[body, 0, 0] * x + body_R[body, 0, 1] * y + body_R[body, 0, 2] * z,
        body_R[body, 1, 0] * x + body_R[body, 1, 1] * y + body_R[body, 1, 2] * z,
        body_R[body, 2, 0] * x + body_R[body, 2, 1] * y + body_R[body, 2, 2] * z,
    )


@njit(cache=True, error_model="numpy", forceinline=True)
def _body_point(body_R, body_origin, body, local, j, k):
    """Thorax-frame position of the body-fixed point ``local[j, k]`` (m, in the frame of ``body``)."""
    x = _body_vector(body_R, body, local, j, k)
    return (x[0] + body_origin[body, 0], x[1] + body_origin[body, 1], x[2] + body_origin[body, 2])


@njit(cache=True, error_model="numpy", forceinline=True)
def _segment_direction(xa, contact_a, tangent_a, xb, contact_b, tangent_b):
    """Unit direction of travel along the straight piece from path point a to the next point b; where the two
    coincide (a contact point on an end point, as the radius safeguard makes it), the path tangent there."""
    d = sub(xb, xa)
    n = norm(d)
    if n > POINT_TOLERANCE:
        return scale(1.0 / n, d)
    if contact_b:
        return tangent_b
    if contact_a:
        return tangent_a
    return ZERO


@njit(cache=True, error_model="numpy", forceinline=True)
def _girdle_share(body_origin, girdle_rate, body, x, pull):
    """``pull . (w_b x (x - o_b) + v_b)``: the rope's pull (per newton, thorax frame) at the point x of girdle bone
    ``body`` times that point's velocity per unit elevation rate (m/rad); zero on the thorax and the humerus."""
    if body == THORAX or body == HUMERUS:
        return 0.0
    r = (x[0] - body_origin[body, 0], x[1] - body_origin[body, 1], x[2] - body_origin[body, 2])
    w = (girdle_rate[body, 0, 0], girdle_rate[body, 0, 1], girdle_rate[body, 0, 2])
    v = cross(w, r)
    return (pull[0] * (v[0] + girdle_rate[body, 1, 0]) + pull[1] * (v[1] + girdle_rate[body, 1, 1])
            + pull[2] * (v[2] + girdle_rate[body, 1, 2]))


@njit(cache=True, error_model="numpy", forceinline=True)
def _link(state, x, body, contact, tangent, gh, body_origin, girdle_rate):
    """Generalized-force bookkeeping for the straight piece from the previous path point to the next one, ``x``
    (thorax frame) on ``body``.

    ``state``: the previous point (position, body, contact flag, path tangent); the humerus moment about GH, the
    humerus pull and the girdle share summed so far; whether the first humerus-fixed point was met, with that
    point and its pull direction; and the pull direction at the previous point.  ``contact`` marks a contact
    point on an obstacle, whose path ``tangent`` is known.  A piece whose two ends lie on one body adds nothing.
    """
    px, pbody, pcontact, ptangent, m, f, g, found, first_x, first_n, _ = state
    seg = _segment_direction(px, pcontact, ptangent, x, contact, tangent)
    pull = scale(-1.0, tangent if contact else seg)  # at x, toward the preceding path point
    pull_back = ptangent if pcontact else seg  # at the previous point, toward x
    if body != pbody:
        if body == HUMERUS:
            m = add(m, cross(sub(x, gh), pull))
            f = add(f, pull)
            if not found:
                found, first_x, first_n = True, x, pull
        if pbody == HUMERUS:
            m = add(m, cross(sub(px, gh), pull_back))
            f = add(f, pull_back)
        g += _girdle_share(body_origin, girdle_rate, body, x, pull)
        g += _girdle_share(body_origin, girdle_rate, pbody, px, pull_back)
    return x, body, contact, tangent, m, f, g, found, first_x, first_n, pull


@njit(cache=True, error_model="numpy", forceinline=True)
def _add_pull(m, f, g, body, x, pull, gh, body_origin, girdle_rate):
    """The humerus moment ``m``, humerus pull ``f`` and girdle share ``g`` with the rope's pull ``pull`` (per
    newton, thorax frame) at the point x of ``body`` added."""
    if body == HUMERUS:
        m = add(m, cross(sub(x, gh), pull))
        f = add(f, pull)
    return m, f, g + _girdle_share(body_origin, girdle_rate, body, x, pull)


@njit(cache=True, error_model="numpy", forceinline=True)
def _safeguard_distance(x, C, z, kind):
    """``(distance, foot)``: the distance of the point x from the obstacle's axis (sphere: from its centre C; stub:
    from C above the junction plane, from the axis at or below it), the measure of the radius safeguard, and the
    nearest point ``foot`` of the axis (or C).  Thorax frame, m; ``z`` a unit axis."""
    v = sub(x, C)
    h = dot(v, z)
    if kind == OBSTACLE_SPHERE or (kind == OBSTACLE_STUB and h > 0.0):
        return norm(v), C
    foot = add(C, scale(h, z))
    return distance(x, foot), foot


@njit(cache=True, error_model="numpy", forceinline=True)
def _radius_pull(m, f, g, x, body, foot, obstacle_body, dL_dr, gh, body_origin, girdle_rate):
    """The radius safeguard's share of -dL/dq: the obstacle's radius r is the distance of the inside end point x
    (on ``body``) from ``foot`` (its nearest point of the axis or centre, fixed to ``obstacle_body``), so the length
    changes by ``dL_dr`` (dL/dr) times that distance's rate, and the rope pulls x toward ``foot`` and ``foot``
    toward x, each with ``dL_dr`` per newton.  Nothing when both move with one body."""
    if body == obstacle_body:
        return m, f, g
    d = sub(x, foot)
    e = scale(dL_dr / norm(d), d)
    m, f, g = _add_pull(m, f, g, body, x, scale(-1.0, e), gh, body_origin, girdle_rate)
    return _add_pull(m, f, g, obstacle_body, foot, e, gh, body_origin, girdle_rate)


@njit(cache=True, error_model="numpy", forceinline=True)
def _double_cylinder_safeguard(origin, body_O, P, body_P, S, body_S, insertion, body_I, C1, z1, R1, body1, C2, z2,
                               R2, body2, contacts, tangents, active1, active2, continuous, gh, body_origin,
                               girdle_rate):
    """A double-cylinder wrap with a reduced radius: ``(differenced, the muscle's generalized-force parts by
    differences, the radius pulls)``.  Where the bridge end lies inside the other cylinder the path has a kink
    and the parts come from :func:`_double_cylinder_pulls` (they replace the path walk's); else each cylinder's
    radius follows its own fixed end where that is inside (:func:`_double_cylinder_radius_pulls`)."""
    if active1 and active2 and _bridge_end_inside(contacts, C1, z1, R1, C2, z2, R2, P, S):
        return True, _double_cylinder_pulls(origin, body_O, P, body_P, S, body_S, insertion, body_I, C1, z1, R1,
                                            body1, C2, z2, R2, body2, continuous, gh, body_origin,
                                            girdle_rate), (ZERO, ZERO, 0.0)
    return False, (ZERO, ZERO, 0.0), _double_cylinder_radius_pulls(
        ZERO, ZERO, 0.0, P, body_P, S, body_S, C1, z1, R1, body1, C2, z2, R2, body2, contacts, tangents, active1,
        active2, gh, body_origin, girdle_rate)


@njit(cache=True, error_model="numpy", forceinline=True)
def _single_radius_pull(kind, wrap_length, P, body_P, S, body_S, C, z, obstacle_body, tq, tt, gh, body_origin,
                        girdle_rate):
    """The radius safeguard's pulls (:func:`_radius_pull`) of a sphere, cylinder or stub wrap P -> S of length
    ``wrap_length`` with the unit tangents tq, tt at its contact points, the radius following the nearer of P and
    S.  dL/dr from homogeneity: L(C + k (P - C), C + k (S - C); k r) = k L, and dL/dP = -tq, dL/dS = tt, so
    r dL/dr = L + (P - C) . tq - (S - C) . tt."""
    zu = scale(1.0 / norm(z), z)
    d_P, foot_P = _safeguard_distance(P, C, zu, kind)
    d_S, foot_S = _safeguard_distance(S, C, zu, kind)
    dL_dr = (wrap_length + dot(sub(P, C), tq) - dot(sub(S, C), tt)) / min(d_P, d_S)
    if d_P <= d_S:
        return _radius_pull(ZERO, ZERO, 0.0, P, body_P, foot_P, obstacle_body, dL_dr, gh, body_origin, girdle_rate)
    return _radius_pull(ZERO, ZERO, 0.0, S, body_S, foot_S, obstacle_body, dL_dr, gh, body_origin, girdle_rate)


@njit(cache=True, error_model="numpy", forceinline=True)
def _cylinder_radius_rate(q, t, tq, C, z):
    """dL/dr of a wrap over a cylinder (unit axis z through C) entering at q and leaving at t with the unit
    tangent tq at q: the arc angle phi times the in-plane part of the tangent (the helix keeps its pitch angle;
    with the unrolled length U = a + r phi + c, dU/dr = phi as da/dr + r d(-alpha_p)/dr = 0 and likewise for c).
    Thorax frame, m."""
    qv = sub(q, C)
    tv = sub(t, C)
    qp = sub(qv, scale(dot(qv, z), z))
    tp = sub(tv, scale(dot(tv, z), z))
    phi = math.atan2(norm(cross(qp, tp)), dot(qp, tp))
    w = dot(tq, z)
    return phi * math.sqrt(max(1.0 - w * w, 0.0))


@njit(cache=True, error_model="numpy", forceinline=True)
def _moved(x, body, k, eps, gh, body_origin, girdle_rate, axis):
    """The point x of ``body`` (``axis``: a direction, which only turns) after the small motion ``k`` of size
    ``eps``: k = 0..2 the humerus turned about the thorax axis k through GH (rad), 3..5 the humerus shifted along
    it (m), 6 the clavicle and scapula moved along their rates per unit elevation (rad); first order, thorax
    frame."""
    if k < 6:
        if body != HUMERUS:
            return x
        e = (1.0 if k % 3 == 0 else 0.0, 1.0 if k % 3 == 1 else 0.0, 1.0 if k % 3 == 2 else 0.0)
        if k >= 3:
            return x if axis else add(x, scale(eps, e))
        return add(x, scale(eps, cross(e, x if axis else sub(x, gh))))
    if body == THORAX or body == HUMERUS:
        return x
    w = (girdle_rate[body, 0, 0], girdle_rate[body, 0, 1], girdle_rate[body, 0, 2])
    if axis:
        return add(x, scale(eps, cross(w, x)))
    v = (girdle_rate[body, 1, 0], girdle_rate[body, 1, 1], girdle_rate[body, 1, 2])
    o = (body_origin[body, 0], body_origin[body, 1], body_origin[body, 2])
    return add(x, scale(eps, add(cross(w, sub(x, o)), v)))


@njit(cache=True, error_model="numpy")
def _double_cylinder_pulls(origin, body_O, P, body_P, S, body_S, insertion, body_I, C1, z1, R1, body1, C2, z2, R2,
                           body2, continuous, gh, body_origin, girdle_rate):
    """``(humerus moment, humerus pull, girdle share)`` of a double-cylinder muscle, per newton, by central
    differences of its whole path length over the motions of :func:`_moved`.

    For the wraps whose bridge end lies inside the other cylinder (the source's iteration then shrinks that
    cylinder to it, G = H, and the path has a kink at H): the path is no longer locally shortest, so no contact
    force balance gives -dL/dq.  A rare pose; 14 wraps of the obstacle."""
    m = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    for k in range(7):
        lengths = [0.0, 0.0]
        for side in range(2):
            eps = DIFFERENCE_STEP if side == 0 else -DIFFERENCE_STEP
            o = _moved(origin, body_O, k, eps, gh, body_origin, girdle_rate, False)
            p = _moved(P, body_P, k, eps, gh, body_origin, girdle_rate, False)
            s = _moved(S, body_S, k, eps, gh, body_origin, girdle_rate, False)
            i = _moved(insertion, body_I, k, eps, gh, body_origin, girdle_rate, False)
            c1 = _moved(C1, body1, k, eps, gh, body_origin, girdle_rate, False)
            a1 = _moved(z1, body1, k, eps, gh, body_origin, girdle_rate, True)
            c2 = _moved(C2, body2, k, eps, gh, body_origin, girdle_rate, False)
            a2 = _moved(z2, body2, k, eps, gh, body_origin, girdle_rate, True)
            wrap = double_cylinder_absolute(p, s, c1, a1, R1, c2, a2, R2, continuous)[1]
            lengths[side] = distance(o, p) + wrap + distance(s, i)
        m[k] = -(lengths[0] - lengths[1]) / (2.0 * DIFFERENCE_STEP)
    return (m[0], m[1], m[2]), (m[3], m[4], m[5]), m[6]


@njit(cache=True, error_model="numpy", forceinline=True)
def _bridge_end_inside(contacts, C1, z1, R1, C2, z2, R2, P, S):
    """Whether a double-cylinder wrap with both cylinders active has H inside U or G inside V (nearer the axis
    than the radius and than the cylinder's own fixed end): the source's radius safeguard then acts on the
    bridge."""
    u1 = scale(1.0 / norm(z1), z1)
    u2 = scale(1.0 / norm(z2), z2)
    d_H = _safeguard_distance(contacts[2], C1, u1, OBSTACLE_CYLINDER)[0]
    d_G = _safeguard_distance(contacts[1], C2, u2, OBSTACLE_CYLINDER)[0]
    return (d_H < min(abs(R1), _safeguard_distance(P, C1, u1, OBSTACLE_CYLINDER)[0])
            or d_G < min(abs(R2), _safeguard_distance(S, C2, u2, OBSTACLE_CYLINDER)[0]))


@njit(cache=True, error_model="numpy", forceinline=True)
def _cylinder_part_pull(m, f, g, own, body_own, other, body_other, alone, C, z, R, body_cylinder, q, t, tq, gh,
                        body_origin, girdle_rate):
    """One cylinder of a double-cylinder wrap, entered at q and left at t (tangent tq at q): its radius follows
    its own fixed end ``own`` where that lies inside, or, when it is the only one touched (``alone``), the nearer of
    ``own`` and ``other``; the pulls of :func:`_radius_pull` added to m, f, g."""
    u = scale(1.0 / norm(z), z)
    d, foot = _safeguard_distance(own, C, u, OBSTACLE_CYLINDER)
    x, body = own, body_own
    if alone:
        d_other, foot_other = _safeguard_distance(other, C, u, OBSTACLE_CYLINDER)
        if d_other < d:
            d, foot, x, body = d_other, foot_other, other, body_other
    if d >= abs(R):
        return m, f, g
    return _radius_pull(m, f, g, x, body, foot, body_cylinder, _cylinder_radius_rate(q, t, tq, C, u), gh,
                        body_origin, girdle_rate)


@njit(cache=True, error_model="numpy", forceinline=True)
def _double_cylinder_radius_pulls(m, f, g, P, body_P, S, body_S, C1, z1, R1, body1, C2, z2, R2, body2, contacts,
                                  tangents, active1, active2, gh, body_origin, girdle_rate):
    """The radius safeguard's pulls of a double-cylinder wrap (see :func:`_radius_pull`): for each active
    cylinder whose fixed end (P for U, S for V; the far end of the path for a cylinder active alone) lies inside
    it, dL/dr from :func:`_cylinder_radius_rate` (by the envelope theorem, the other cylinder's part and the
    bridge do not change to first order)."""
    if active1:
        m, f, g = _cylinder_part_pull(m, f, g, P, body_P, S, body_S, not active2, C1, z1, R1, body1, contacts[0],
                                      contacts[1], tangents[0], gh, body_origin, girdle_rate)
    if active2:
        m, f, g = _cylinder_part_pull(m, f, g, S, body_S, P, body_P, not active1, C2, z2, R2, body2, contacts[2],
                                      contacts[3], tangents[2], gh, body_origin, girdle_rate)
    return m, f, g


@njit(cache=True, error_model="numpy", forceinline=True)
def _double_cylinder_wrap(P, S, C1, z1, R1, C2, z2, R2, continuous, hint, hint_out, j):
    """Line j's double-cylinder wrap in its mode; in ``continuous`` mode with the sense-pair ``hint`` from a nearby
    pose and its own written to ``hint_out[j]`` (:func:`~glenosim.geometry.double_cylinder.double_cylinder_search`)."""
    if not continuous:
        return double_cylinder_source(P, S, C1, z1, R1, C2, z2, R2)
    wrap, found = double_cylinder_search(P, S, C1, z1, R1, C2, z2, R2, hint)
    hint_out[j] = found
    return wrap


@njit(cache=True, error_model="numpy")
def muscle_geometry(body_R, body_origin, girdle_rate, arrays, length, arm, humerus_pull, girdle_arm, point,
                    direction, status, hint_in, use_hints, hint_out):
    """Path length, lines of action and generalized-force parts of every muscle in one pose; fills the outputs in
    place.

    body_R (4, 3, 3) body-to-thorax rotations and body_origin (4, 3) body origins in the thorax frame (m), bodies
    ordered as :data:`~glenosim.model.arrays.BODY_NAMES`; girdle_rate (4, 2, 3) the bones' velocities per unit
    elevation rate (:func:`glenosim.kinematics.girdle.shoulder_pose`; zeros for a girdle held still); arrays:
    :class:`~glenosim.model.arrays.MuscleArrays` for n muscles.  Outputs: ``length`` (n,) path length, m;
    ``arm`` (n, 3) moment about GH = ``body_origin[HUMERUS]`` of the rope's pulls on the humerus, per newton of
    tension, m; ``humerus_pull`` (n, 3) the sum of those pulls, per newton; ``girdle_arm`` (n,) the girdle's share
    of -dL/dtheta, m/rad (see the module docstring); ``point`` (n, 3) first humerus-fixed path point x_f (a contact
    point when the obstacle is humerus-fixed; the insertion if the path never reaches the humerus); ``direction``
    (n, 3) unit vector n_f from x_f toward the preceding path point; ``status`` (n,) the obstacle's
    :mod:`~glenosim.geometry.status` code (``NO_WRAP`` without obstacle).  All vectors in the thorax frame.
    ``hint_in`` (n,), read if ``use_hints``: the continuous double cylinders' sense-pair hints from a nearby pose
    (:func:`~glenosim.geometry.double_cylinder.double_cylinder_search`; they change no path, only what is
    iterated); ``hint_out`` (n,): this pose's hints (``NO_HINT`` for the other lines).  Hint codes are small
    integers, stored exactly as float64.  No allocation.
    """
    gh = (body_origin[HUMERUS, 0], body_origin[HUMERUS, 1], body_origin[HUMERUS, 2])
    pb = arrays.point_body
    local = arrays.point_local
    hint_out[:] = NO_HINT
    for j in range(arrays.obstacle_type.shape[0]):
        origin = _body_point(body_R, body_origin, pb[j, POINT_ORIGIN], local, j, POINT_ORIGIN)
        insertion = _body_point(body_R, body_origin, pb[j, POINT_INSERTION], local, j, POINT_INSERTION)
        state = (origin, pb[j, POINT_ORIGIN], False, ZERO, ZERO, ZERO, 0.0, False, origin, ZERO, ZERO)
        total = 0.0
        P, body_P = origin, pb[j, POINT_ORIGIN]
        if pb[j, POINT_VIA_A] >= 0:
            P, body_P = _body_point(body_R, body_origin, pb[j, POINT_VIA_A], local, j, POINT_VIA_A), pb[j, POINT_VIA_A]
            total += distance(origin, P)
            state = _link(state, P, body_P, False, ZERO, gh, body_origin, girdle_rate)
        S, body_S = insertion, pb[j, POINT_INSERTION]
        if pb[j, POINT_VIA_B] >= 0:
            S, body_S = _body_point(body_R, body_origin, pb[j, POINT_VIA_B], local, j, POINT_VIA_B), pb[j, POINT_VIA_B]
            total += distance(S, insertion)
        kind = arrays.obstacle_type[j]
        continuous = arrays.wrapping[j] == WRAPPING_CONTINUOUS
        b0 = arrays.obstacle_body[j, 0]
        code = st.NO_WRAP
        pm, pf, pg = ZERO, ZERO, 0.0  # the radius safeguard's pulls
        differenced = False  # the generalized-force parts by differences instead (dm, df, dg)
        dm, df, dg = ZERO, ZERO, 0.0
        if kind == OBSTACLE_NONE:
            total += distance(P, S)
        elif kind == OBSTACLE_DOUBLE_CYLINDER:
            b1 = arrays.obstacle_body[j, 1]
            C1 = _body_point(body_R, body_origin, b0, arrays.obstacle_centre, j, 0)
            z1 = _body_vector(body_R, b0, arrays.obstacle_axis, j, 0)
            C2 = _body_point(body_R, body_origin, b1, arrays.obstacle_centre, j, 1)
            z2 = _body_vector(body_R, b1, arrays.obstacle_axis, j, 1)
            code, wrap_length, contacts, tangents, active1, active2 = _double_cylinder_wrap(
                P, S, C1, z1, arrays.obstacle_radius[j, 0], C2, z2, arrays.obstacle_radius[j, 1], continuous,
                int(hint_in[j]) if use_hints else NO_HINT, hint_out, j)
            total += wrap_length
            if active1:
                state = _link(state, contacts[0], b0, True, tangents[0], gh, body_origin, girdle_rate)
                state = _link(state, contacts[1], b0, True, tangents[1], gh, body_origin, girdle_rate)
            if active2:
                state = _link(state, contacts[2], b1, True, tangents[2], gh, body_origin, girdle_rate)
                state = _link(state, contacts[3], b1, True, tangents[3], gh, body_origin, girdle_rate)
            if code == st.WRAPPED_RADIUS_REDUCED:
                differenced, (dm, df, dg), (pm, pf, pg) = _double_cylinder_safeguard(
                    origin, pb[j, POINT_ORIGIN], P, body_P, S, body_S, insertion, pb[j, POINT_INSERTION], C1, z1,
                    arrays.obstacle_radius[j, 0], b0, C2, z2, arrays.obstacle_radius[j, 1], b1, contacts, tangents,
                    active1, active2, continuous, gh, body_origin, girdle_rate)
        else:
            C = _body_point(body_R, body_origin, b0, arrays.obstacle_centre, j, 0)
            z = _body_vector(body_R, b0, arrays.obstacle_axis, j, 0)
            R = arrays.obstacle_radius[j, 0]
            if kind == OBSTACLE_CYLINDER:
                code, wrap_length, q, t, tq, tt = cylinder_absolute(P, S, C, z, R, continuous)
            elif kind == OBSTACLE_STUB:
                code, wrap_length, q, t, tq, tt = stub_absolute(P, S, C, z, R, continuous)
            elif kind == OBSTACLE_SPHERE:
                code, wrap_length, q, t, tq, tt = sphere_absolute(P, S, C, R)
            else:  # a status, not an exception: a raise here would cost every call its reference counting
                code, wrap_length, q, t, tq, tt = straight_result(st.UNKNOWN_OBSTACLE, P, S)
            total += wrap_length
            if st.is_wrapped(code):
                state = _link(state, q, b0, True, tq, gh, body_origin, girdle_rate)
                state = _link(state, t, b0, True, tt, gh, body_origin, girdle_rate)
            reduced = code == st.WRAPPED_RADIUS_REDUCED
            pm, pf, pg = _single_radius_pull(kind, wrap_length, P, body_P, S, body_S, C, z, b0, tq, tt, gh,
                                             body_origin, girdle_rate) if reduced else (ZERO, ZERO, 0.0)
        if pb[j, POINT_VIA_B] >= 0:
            state = _link(state, S, body_S, False, ZERO, gh, body_origin, girdle_rate)
        state = _link(state, insertion, pb[j, POINT_INSERTION], False, ZERO, gh, body_origin, girdle_rate)
        length[j] = total
        status[j] = code
        _, _, _, _, m, f, g, found, first_x, first_n, last_pull = state
        x_f = first_x if found else insertion
        n_f = first_n if found else last_pull
        m, f, g = (dm, df, dg) if differenced else (m, f, g)
        girdle_arm[j] = g + pg
        for i in range(3):
            arm[j, i] = m[i] + pm[i]
            humerus_pull[j, i] = f[i] + pf[i]
            point[j, i] = x_f[i]
            direction[j, i] = n_f[i]


class MuscleGeometry(NamedTuple):
    """Muscle path geometry of one pose (thorax frame): see :func:`muscle_geometry`."""

    length: np.ndarray
    arm: np.ndarray
    humerus_pull: np.ndarray
    girdle_arm: np.ndarray
    point: np.ndarray
    direction: np.ndarray
    status: np.ndarray


def evaluate(body_R, body_origin, arrays: MuscleArrays, girdle_rate=None) -> MuscleGeometry:
    """Allocate the outputs and run :func:`muscle_geometry` for one pose (plain-Python convenience);
    ``girdle_rate`` None: the girdle held still (``girdle_arm`` zero).

    Raises ValueError for an obstacle type code that is none of the ``OBSTACLE_*`` codes (the compiled kernel
    reports it as ``UNKNOWN_OBSTACLE``).
    """
    n = len(arrays.obstacle_type)
    out = MuscleGeometry(np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.empty((n, 3)),
                         np.empty((n, 3)), np.empty(n, np.int64))
    rate = np.zeros((4, 2, 3)) if girdle_rate is None else np.ascontiguousarray(girdle_rate, dtype=np.float64)
    muscle_geometry(np.ascontiguousarray(body_R, dtype=np.float64), np.ascontiguousarray(body_origin, dtype=np.float64),
                    rate, arrays, *out, np.zeros(n), False, np.empty(n))
    if st.UNKNOWN_OBSTACLE in out.status.tolist():
        bad = sorted(set(arrays.obstacle_type[out.status == st.UNKNOWN_OBSTACLE].tolist()))
        raise ValueError(f"MuscleArrays.obstacle_type: expected one of {sorted(OBSTACLE_TYPE_CODES.values())}, "
                         f"found {bad}")
    return out


def _double_cylinder_inputs(body_R, body_origin, arrays: MuscleArrays, j):
    """``(P, S, C1, z1, R1, C2, z2, R2)`` of muscle j's double-cylinder wrap in one pose (tuples, thorax frame, m)."""
    pb = arrays.point_body

    def at(k):
        return tuple(body_R[pb[j, k]] @ arrays.point_local[j, k] + body_origin[pb[j, k]])

    P = at(POINT_VIA_A) if pb[j, POINT_VIA_A] >= 0 else at(POINT_ORIGIN)
    S = at(POINT_VIA_B) if pb[j, POINT_VIA_B] >= 0 else at(POINT_INSERTION)
    b0, b1 = arrays.obstacle_body[j]
    C1 = tuple(body_R[b0] @ arrays.obstacle_centre[j, 0] + body_origin[b0])
    z1 = tuple(body_R[b0] @ arrays.obstacle_axis[j, 0])
    C2 = tuple(body_R[b1] @ arrays.obstacle_centre[j, 1] + body_origin[b1])
    z2 = tuple(body_R[b1] @ arrays.obstacle_axis[j, 1])
    R1, R2 = arrays.obstacle_radius[j]
    return P, S, C1, z1, float(R1), C2, z2, float(R2)


def kinked_double_cylinder(body_R, body_origin, arrays: MuscleArrays) -> np.ndarray:
    """(n,) bool: the muscles whose double-cylinder wrap has its bridge end inside the other cylinder in this pose
    (thorax frame as :func:`muscle_geometry`), where the path has a kink at H and :func:`muscle_geometry` takes the
    generalized force from differences of the length (see :func:`_double_cylinder_pulls`)."""
    body_R = np.asarray(body_R, dtype=float)
    body_origin = np.asarray(body_origin, dtype=float)
    out = np.zeros(len(arrays.obstacle_type), dtype=bool)
    for j in np.flatnonzero(arrays.obstacle_type == OBSTACLE_DOUBLE_CYLINDER):
        P, S, C1, z1, R1, C2, z2, R2 = _double_cylinder_inputs(body_R, body_origin, arrays, j)
        code, _, contacts, _, active1, active2 = double_cylinder_absolute(
            P, S, C1, z1, R1, C2, z2, R2, arrays.wrapping[j] == WRAPPING_CONTINUOUS)
        out[j] = bool(code == st.WRAPPED_RADIUS_REDUCED and active1 and active2
                      and _bridge_end_inside(contacts, C1, z1, R1, C2, z2, R2, P, S))
    return out


def double_cylinder_depths(body_R, body_origin, arrays: MuscleArrays) -> np.ndarray:
    """(n,) m: how deep each muscle's double-cylinder path passes inside one of its cylinders in this pose
    (:func:`glenosim.geometry.double_cylinder.double_cylinder_depth`, the line's own wrapping mode); 0 for the other
    lines."""
    out = np.empty(len(arrays.obstacle_type))
    _double_cylinder_depths_into(np.ascontiguousarray(body_R, dtype=np.float64),
                                 np.ascontiguousarray(body_origin, dtype=np.float64), arrays, out)
    return out


@njit(cache=True, error_model="numpy")
def _double_cylinder_depths_into(body_R, body_origin, arrays, out):
    pb = arrays.point_body
    local = arrays.point_local
    for j in range(out.shape[0]):
        out[j] = 0.0
        if arrays.obstacle_type[j] != OBSTACLE_DOUBLE_CYLINDER:
            continue
        k_P = POINT_VIA_A if pb[j, POINT_VIA_A] >= 0 else POINT_ORIGIN
        k_S = POINT_VIA_B if pb[j, POINT_VIA_B] >= 0 else POINT_INSERTION
        b0, b1 = arrays.obstacle_body[j, 0], arrays.obstacle_body[j, 1]
        out[j] = double_cylinder_depth(
            _body_point(body_R, body_origin, pb[j, k_P], local, j, k_P),
            _body_point(body_R, body_origin, pb[j, k_S], local, j, k_S),
            _body_point(body_R, body_origin, b0, arrays.obstacle_centre, j, 0),
            _body_vector(body_R, b0, arrays.obstacle_axis, j, 0), arrays.obstacle_radius[j, 0],
            _body_point(body_R, body_origin, b1, arrays.obstacle_centre, j, 1),
            _body_vector(body_R, b1, arrays.obstacle_axis, j, 1), arrays.obstacle_radius[j, 1],
            arrays.wrapping[j] == WRAPPING_CONTINUOUS)


@njit(cache=True)
def moment_arm_matrix(E, arm):
    """Generalized moment-arm matrix B (3 x n) = E^T W, W's columns the GH moment-arm vectors ``arm`` (n, 3).

    E: partial angular velocities (3 x 3, thorax frame; :func:`glenosim.kinematics.rotations.
    partial_angular_velocities`).  B[:, j] is the generalized force per newton of muscle j's tension, m (per rad);
    with the girdle held still, B = -dL/dq.
    """
    n = arm.shape[0]
    B = np.empty((3, n))
    for j in range(n):
        for r in range(3):
            B[r, j] = E[0, r] * arm[j, 0] + E[1, r] * arm[j, 1] + E[2, r] * arm[j, 2]
    return B
