"""Muscle path assembly: from a pose to path lengths, lines of action and glenohumeral moment arms.

Path layout (EPFL data set, WRAPPING.md "Path layout"): origin -> via A -> obstacle -> via B -> insertion, the
via points optional.  The obstacle wraps the piece between P (via A, else the origin) and S (via B, else the
insertion); the other pieces are straight.  Every point and obstacle part moves with its body.  All vectors are in
the thorax frame, m.

Moment arm.  The rope pulls every point where it meets the humerus (a humerus-fixed path point or the first or last
contact point on a humerus-fixed obstacle) along the path toward its non-humerus neighbour; along a geodesic the
contact forces in between are normal and add up to the same torque.  The GH moment-arm vector per newton is the
sum of ``(x - GH) x n`` over those points, n the unit path tangent pointing away from the humerus part.  For every
muscle of the data set the humerus part is the tail of the path, so this is ``(x_f - GH) x n_f`` with x_f the
first humerus-fixed point and n_f the unit vector from x_f toward the preceding path point.  It equals -dL/dtheta
for a rotation theta of the humerus about GH as long as no wrap switches on or off and no radius is reduced.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from . import status as st
from ._vector import POINT_TOLERANCE, cross, distance, mat_vec, scale, store, sub, unit_or_zero, vec
from .arrays import (
    HUMERUS,
    OBSTACLE_CYLINDER,
    OBSTACLE_DOUBLE_CYLINDER,
    OBSTACLE_NONE,
    OBSTACLE_SPHERE,
    OBSTACLE_STUB,
    POINT_INSERTION,
    POINT_ORIGIN,
    POINT_VIA_A,
    POINT_VIA_B,
    MuscleArrays,
)
from .cylinder import cylinder_absolute
from .double_cylinder import double_cylinder_absolute
from .sphere import sphere_absolute
from .stub import stub_absolute

# At most: origin, via A, two contact points on each of two obstacle parts, via B, insertion.
MAX_PATH_POINTS = 8


@njit(cache=True)
def _body_point(body_R, body_origin, body, local):
    """Thorax-frame position of the body-fixed point ``local`` (float64[3] in the body frame)."""
    x = mat_vec(body_R[body], vec(local))
    return (x[0] + body_origin[body, 0], x[1] + body_origin[body, 1], x[2] + body_origin[body, 2])


@njit(cache=True)
def _push(points, bodies, tangents, is_contact, k, x, body, tangent, contact):
    store(points[k], x)
    bodies[k] = body
    store(tangents[k], tangent)
    is_contact[k] = contact
    return k + 1


@njit(cache=True)
def _segment_direction(points, tangents, is_contact, i):
    """Unit direction of travel along the straight piece from path point i to i + 1 (zero if both coincide)."""
    d = sub(vec(points[i + 1]), vec(points[i]))
    n = math.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    if n > POINT_TOLERANCE:
        return scale(1.0 / n, d)
    if is_contact[i + 1]:
        return vec(tangents[i + 1])
    if is_contact[i]:
        return vec(tangents[i])
    return (0.0, 0.0, 0.0)


@njit(cache=True)
def _tangent_in(points, tangents, is_contact, i):
    """Unit direction of travel arriving at path point i (i >= 1)."""
    if is_contact[i]:
        return vec(tangents[i])
    return _segment_direction(points, tangents, is_contact, i - 1)


@njit(cache=True)
def _tangent_out(points, tangents, is_contact, i):
    """Unit direction of travel leaving path point i (i < last)."""
    if is_contact[i]:
        return vec(tangents[i])
    return _segment_direction(points, tangents, is_contact, i)


@njit(cache=True)
def muscle_geometry(body_R, body_origin, arrays, length, arm, point, direction, status):
    """Path length, line of action and GH moment arm of every muscle in one pose; fills the outputs in place.

    body_R (4, 3, 3) body-to-thorax rotations and body_origin (4, 3) body origins in the thorax frame (m), bodies
    ordered as :data:`~glenosim.geometry.arrays.BODY_NAMES`; arrays: :class:`~glenosim.geometry.arrays.MuscleArrays`
    for n muscles.  Outputs: ``length`` (n,) path length, m; ``point`` (n, 3) first humerus-fixed path point x_f
    (a contact point when the obstacle is humerus-fixed; the insertion if the path never reaches the humerus);
    ``direction`` (n, 3) unit vector n_f from x_f toward the preceding path point; ``arm`` (n, 3) GH moment-arm
    vector per newton of tension, m, about GH = ``body_origin[HUMERUS]``; ``status`` (n,) the obstacle's
    :mod:`~glenosim.geometry.status` code (``NO_WRAP`` without obstacle).  All vectors in the thorax frame.
    """
    n_muscles = arrays.obstacle_type.shape[0]
    points = np.empty((MAX_PATH_POINTS, 3))
    tangents = np.empty((MAX_PATH_POINTS, 3))
    bodies = np.empty(MAX_PATH_POINTS, np.int64)
    is_contact = np.empty(MAX_PATH_POINTS, np.bool_)
    gh = vec(body_origin[HUMERUS])
    zero = (0.0, 0.0, 0.0)
    for j in range(n_muscles):
        pb = arrays.point_body[j]
        origin = _body_point(body_R, body_origin, pb[POINT_ORIGIN], arrays.point_local[j, POINT_ORIGIN])
        insertion = _body_point(body_R, body_origin, pb[POINT_INSERTION], arrays.point_local[j, POINT_INSERTION])
        k = _push(points, bodies, tangents, is_contact, 0, origin, pb[POINT_ORIGIN], zero, False)
        total = 0.0
        P = origin
        if pb[POINT_VIA_A] >= 0:
            P = _body_point(body_R, body_origin, pb[POINT_VIA_A], arrays.point_local[j, POINT_VIA_A])
            total += distance(origin, P)
            k = _push(points, bodies, tangents, is_contact, k, P, pb[POINT_VIA_A], zero, False)
        S = insertion
        if pb[POINT_VIA_B] >= 0:
            S = _body_point(body_R, body_origin, pb[POINT_VIA_B], arrays.point_local[j, POINT_VIA_B])
            total += distance(S, insertion)
        kind = arrays.obstacle_type[j]
        b0 = arrays.obstacle_body[j, 0]
        code = st.NO_WRAP
        if kind == OBSTACLE_NONE:
            total += distance(P, S)
        elif kind == OBSTACLE_DOUBLE_CYLINDER:
            b1 = arrays.obstacle_body[j, 1]
            C1 = _body_point(body_R, body_origin, b0, arrays.obstacle_centre[j, 0])
            z1 = mat_vec(body_R[b0], vec(arrays.obstacle_axis[j, 0]))
            C2 = _body_point(body_R, body_origin, b1, arrays.obstacle_centre[j, 1])
            z2 = mat_vec(body_R[b1], vec(arrays.obstacle_axis[j, 1]))
            code, wrap_length, contacts, contact_tangents, active1, active2 = double_cylinder_absolute(
                P, S, C1, z1, arrays.obstacle_radius[j, 0], C2, z2, arrays.obstacle_radius[j, 1]
            )
            total += wrap_length
            if active1:
                k = _push(points, bodies, tangents, is_contact, k, contacts[0], b0, contact_tangents[0], True)
                k = _push(points, bodies, tangents, is_contact, k, contacts[1], b0, contact_tangents[1], True)
            if active2:
                k = _push(points, bodies, tangents, is_contact, k, contacts[2], b1, contact_tangents[2], True)
                k = _push(points, bodies, tangents, is_contact, k, contacts[3], b1, contact_tangents[3], True)
        else:
            C = _body_point(body_R, body_origin, b0, arrays.obstacle_centre[j, 0])
            z = mat_vec(body_R[b0], vec(arrays.obstacle_axis[j, 0]))
            R = arrays.obstacle_radius[j, 0]
            if kind == OBSTACLE_CYLINDER:
                code, wrap_length, q, t, tq, tt = cylinder_absolute(P, S, C, z, R)
            elif kind == OBSTACLE_STUB:
                code, wrap_length, q, t, tq, tt = stub_absolute(P, S, C, z, R)
            elif kind == OBSTACLE_SPHERE:
                code, wrap_length, q, t, tq, tt = sphere_absolute(P, S, C, R)
            else:
                raise ValueError("unknown obstacle type code")
            total += wrap_length
            if st.is_wrapped(code):
                k = _push(points, bodies, tangents, is_contact, k, q, b0, tq, True)
                k = _push(points, bodies, tangents, is_contact, k, t, b0, tt, True)
        if pb[POINT_VIA_B] >= 0:
            k = _push(points, bodies, tangents, is_contact, k, S, pb[POINT_VIA_B], zero, False)
        k = _push(points, bodies, tangents, is_contact, k, insertion, pb[POINT_INSERTION], zero, False)
        length[j] = total
        status[j] = code
        # Moment arm: sum over the ends of every humerus-fixed run of path points.
        m0 = m1 = m2 = 0.0
        first = -1
        for i in range(1, k):
            on_humerus = bodies[i] == HUMERUS
            if on_humerus and bodies[i - 1] != HUMERUS:
                n_pull = scale(-1.0, _tangent_in(points, tangents, is_contact, i))
                if first < 0:
                    first = i
                    store(point[j], vec(points[i]))
                    store(direction[j], n_pull)
                m = cross(sub(vec(points[i]), gh), n_pull)
                m0 += m[0]
                m1 += m[1]
                m2 += m[2]
            if not on_humerus and bodies[i - 1] == HUMERUS:
                n_pull = _tangent_out(points, tangents, is_contact, i - 1)
                m = cross(sub(vec(points[i - 1]), gh), n_pull)
                m0 += m[0]
                m1 += m[1]
                m2 += m[2]
        if first < 0:
            store(point[j], insertion)
            store(direction[j], scale(-1.0, _tangent_in(points, tangents, is_contact, k - 1)))
        arm[j, 0] = m0
        arm[j, 1] = m1
        arm[j, 2] = m2


class MuscleGeometry(NamedTuple):
    """Muscle path geometry of one pose (thorax frame): see :func:`muscle_geometry`."""

    length: np.ndarray
    arm: np.ndarray
    point: np.ndarray
    direction: np.ndarray
    status: np.ndarray


def evaluate(body_R, body_origin, arrays: MuscleArrays) -> MuscleGeometry:
    """Allocate the outputs and run :func:`muscle_geometry` for one pose (plain-Python convenience)."""
    n = len(arrays.obstacle_type)
    out = MuscleGeometry(np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty((n, 3)), np.empty(n, np.int64))
    muscle_geometry(
        np.ascontiguousarray(body_R, dtype=np.float64),
        np.ascontiguousarray(body_origin, dtype=np.float64),
        arrays,
        out.length,
        out.arm,
        out.point,
        out.direction,
        out.status,
    )
    return out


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
