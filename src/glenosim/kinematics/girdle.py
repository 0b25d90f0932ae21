"""Pose of the whole shoulder from the humerus coordinates: humerus from q, girdle from the rhythm.

``shoulder_pose`` fills the bone poses (see :mod:`glenosim.kinematics.pose`) and the GH centre's motion: its
thorax-frame position x_O, Jacobian J = dx_O/dq (3 x 3) and bias acceleration Jdot(q, qd) qd, which the dynamics
needs when the GH centre moves with the scapula.  With the model option ``fixed_in_thorax`` (the paper's
simplification) the GH centre stays where the rest pose puts it, the scapula turns about it as the rhythm says,
and J = 0.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from ..model.spec import GH_FIXED_IN_THORAX, Model
from .pose import chain_pose, girdle_rotation
from .rhythm import fit_rhythm, girdle_angle, rhythm_segment
from .rotations import (
    humerus_rotation_tuple,
    mat_lin,
    mat_mul,
    mat_store,
    mat_vec,
    tuple_rot_x,
    tuple_rot_y,
    tuple_rot_z,
)


class KinematicsArrays(NamedTuple):
    """Everything the compiled kinematics needs, prepared once from a Model (SI, frames as named)."""

    breaks: np.ndarray  # rhythm spline (see RhythmSpline)
    coeffs: np.ndarray
    rest: np.ndarray
    sc_thorax: np.ndarray  # SC in the thorax frame, m
    ac_clavicle: np.ndarray  # AC in the clavicle frame, m
    ac_scapula: np.ndarray  # AC in the scapula frame, m
    gh_scapula: np.ndarray  # GH in the scapula frame, m
    gh_fixed: bool
    gh_rest_thorax: np.ndarray  # GH in the thorax frame at rest (girdle at its rest angles), m
    max_elevation: float  # rad


def kinematics_arrays(model: Model) -> KinematicsArrays:
    """Prepare the compiled kinematics of ``model``."""
    spline = fit_rhythm(model.rhythm)
    sc = model.landmark("thorax", "SC") - model.landmark("clavicle", "SC")
    ac_c = model.landmark("clavicle", "AC")
    ac_s = model.landmark("scapula", "AC")
    gh_s = model.landmark("scapula", "GH") - model.landmark("humerus", "GH")
    rest = spline.rest
    _, origin = chain_pose(girdle_rotation(*rest[:3]), girdle_rotation(*rest[3:]), np.eye(3), sc, ac_c, ac_s, gh_s)
    return KinematicsArrays(
        spline.breaks, spline.coeffs, rest, sc, ac_c, ac_s, gh_s,
        model.gh_centre == GH_FIXED_IN_THORAX, origin[3].copy(), spline.max_elevation,
    )


@njit(cache=True, error_model="numpy", forceinline=True)
def elevation_derivatives_tuple(q):
    """Humerothoracic elevation theta(q) (rad), its gradient (3-tuple) and Hessian (3 x 3 tuple matrix) in q; no
    allocation."""
    c0, s0 = np.cos(q[0]), np.sin(q[0])
    c1, s1 = np.cos(q[1]), np.sin(q[1])
    u = min(1.0, max(-1.0, c0 * c1))
    theta = np.arccos(u)
    sin_t = np.sqrt(max(0.0, 1.0 - u * u))
    if sin_t < 1e-12:
        return theta, (0.0, 0.0, 0.0), ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    du = (-s0 * c1, -c0 * s1, 0.0)
    ddu = ((-c0 * c1, s0 * s1, 0.0), (s0 * s1, -c0 * c1, 0.0), (0.0, 0.0, 0.0))
    f1 = -1.0 / sin_t
    f2 = -u / sin_t**3
    grad = (f1 * du[0], f1 * du[1], f1 * du[2])
    hess = (
        (f2 * du[0] * du[0] + f1 * ddu[0][0], f2 * du[0] * du[1] + f1 * ddu[0][1], f2 * du[0] * du[2] + f1 * ddu[0][2]),
        (f2 * du[1] * du[0] + f1 * ddu[1][0], f2 * du[1] * du[1] + f1 * ddu[1][1], f2 * du[1] * du[2] + f1 * ddu[1][2]),
        (f2 * du[2] * du[0] + f1 * ddu[2][0], f2 * du[2] * du[1] + f1 * ddu[2][1], f2 * du[2] * du[2] + f1 * ddu[2][2]),
    )
    return theta, grad, hess


_TX = ((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))  # skew generators as tuple matrices
_TY = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), (-1.0, 0.0, 0.0))
_TZ = ((0.0, -1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, 0.0))


@njit(cache=True, error_model="numpy", forceinline=True)
def _euler_zyx_derivatives(a, da, dda):
    """R = Rz(a2) Ry(a1) Rx(a0) and its first and second derivatives along a path with rates da, dda (tuple
    matrices, no allocation)."""
    A, B, C = tuple_rot_z(a[2]), tuple_rot_y(a[1]), tuple_rot_x(a[0])
    A1 = mat_lin(da[2], mat_mul(A, _TZ), 0.0, A)
    B1 = mat_lin(da[1], mat_mul(B, _TY), 0.0, B)
    C1 = mat_lin(da[0], mat_mul(C, _TX), 0.0, C)
    A2 = mat_mul(A, mat_lin(da[2] ** 2, mat_mul(_TZ, _TZ), dda[2], _TZ))
    B2 = mat_mul(B, mat_lin(da[1] ** 2, mat_mul(_TY, _TY), dda[1], _TY))
    C2 = mat_mul(C, mat_lin(da[0] ** 2, mat_mul(_TX, _TX), dda[0], _TX))
    AB, A1B, AB1 = mat_mul(A, B), mat_mul(A1, B), mat_mul(A, B1)
    R = mat_mul(AB, C)
    R1 = mat_lin(1.0, mat_lin(1.0, mat_mul(A1B, C), 1.0, mat_mul(AB1, C)), 1.0, mat_mul(AB, C1))
    first = mat_lin(1.0, mat_lin(1.0, mat_mul(mat_mul(A2, B), C), 1.0, mat_mul(mat_mul(A, B2), C)), 1.0,
                    mat_mul(AB, C2))
    mixed = mat_lin(1.0, mat_lin(1.0, mat_mul(mat_mul(A1, B1), C), 1.0, mat_mul(A1B, C1)), 1.0, mat_mul(AB1, C1))
    return R, R1, mat_lin(1.0, first, 2.0, mixed)


@njit(cache=True, error_model="numpy", forceinline=True)
def _girdle_bone(kin, segment, first):
    """Rotation of the girdle bone whose Z-Y-X angles are girdle angles ``first .. first + 2`` and its first and
    second derivatives along the elevation path (:func:`_euler_zyx_derivatives`; tuple matrices, no allocation)."""
    a0 = girdle_angle(kin.coeffs, kin.rest, segment, first)
    a1 = girdle_angle(kin.coeffs, kin.rest, segment, first + 1)
    a2 = girdle_angle(kin.coeffs, kin.rest, segment, first + 2)
    return _euler_zyx_derivatives((a0[0], a1[0], a2[0]), (a0[1], a1[1], a2[1]), (a0[2], a1[2], a2[2]))


@njit(cache=True, error_model="numpy", forceinline=True)
def shoulder_pose(kin, q, qd, body_R, body_origin, J, bias):
    """Fill the bone poses for coordinates ``q`` and the GH centre's Jacobian ``J`` and ``bias`` = Jdot qd.

    Returns the humerothoracic elevation (rad).
    """
    theta, grad, hess = elevation_derivatives_tuple(q)
    segment = rhythm_segment(kin.breaks, theta)
    Rc, Rc1, Rc2 = _girdle_bone(kin, segment, 0)  # clavicle: girdle angles 0-2
    Rs, Rs1, Rs2 = _girdle_bone(kin, segment, 3)  # scapula: 3-5
    body_R[0] = 0.0
    for i in range(3):
        body_R[0, i, i] = 1.0
    mat_store(body_R[1], Rc)
    mat_store(body_R[2], Rs)
    mat_store(body_R[3], humerus_rotation_tuple(q))
    body_origin[0] = 0.0
    body_origin[1] = kin.sc_thorax
    if kin.gh_fixed:
        body_origin[3] = kin.gh_rest_thorax
        gh_s = mat_vec(Rs, kin.gh_scapula)
        for i in range(3):
            body_origin[2, i] = kin.gh_rest_thorax[i] - gh_s[i]
        J[:, :] = 0.0
        bias[:] = 0.0
        return theta
    ac_c, ac_s, gh_s = kin.ac_clavicle, kin.ac_scapula, kin.gh_scapula
    arm = (gh_s[0] - ac_s[0], gh_s[1] - ac_s[1], gh_s[2] - ac_s[2])
    ac_rot, ac_s_rot, arm_rot = mat_vec(Rc, ac_c), mat_vec(Rs, ac_s), mat_vec(Rs, arm)
    dx_c, dx_s, ddx_c, ddx_s = mat_vec(Rc1, ac_c), mat_vec(Rs1, arm), mat_vec(Rc2, ac_c), mat_vec(Rs2, arm)
    hess_qd = mat_vec(hess, qd)
    rate = grad[0] * qd[0] + grad[1] * qd[1] + grad[2] * qd[2]
    curv = qd[0] * hess_qd[0] + qd[1] * hess_qd[1] + qd[2] * hess_qd[2]
    for i in range(3):
        ac = kin.sc_thorax[i] + ac_rot[i]
        body_origin[2, i] = ac - ac_s_rot[i]
        body_origin[3, i] = ac + arm_rot[i]
        dx = dx_c[i] + dx_s[i]
        ddx = ddx_c[i] + ddx_s[i]
        for j in range(3):
            J[i, j] = dx * grad[j]
        bias[i] = ddx * rate * rate + dx * curv
    return theta
