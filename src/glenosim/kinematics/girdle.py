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
from .rhythm import fit_rhythm, girdle_angles
from .rotations import humerus_rotation, rot_x, rot_y, rot_z

_KX = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
_KY = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
_KZ = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])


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


@njit(cache=True)
def elevation_derivatives(q):
    """Humerothoracic elevation theta(q) (rad), its gradient (3,) and Hessian (3, 3) in q."""
    c0, s0 = np.cos(q[0]), np.sin(q[0])
    c1, s1 = np.cos(q[1]), np.sin(q[1])
    u = min(1.0, max(-1.0, c0 * c1))
    theta = np.arccos(u)
    grad = np.zeros(3)
    hess = np.zeros((3, 3))
    sin_t = np.sqrt(max(0.0, 1.0 - u * u))
    if sin_t < 1e-12:
        return theta, grad, hess
    du = np.array([-s0 * c1, -c0 * s1, 0.0])
    ddu = np.array([[-c0 * c1, s0 * s1, 0.0], [s0 * s1, -c0 * c1, 0.0], [0.0, 0.0, 0.0]])
    f1 = -1.0 / sin_t
    f2 = -u / sin_t**3
    for i in range(3):
        grad[i] = f1 * du[i]
        for j in range(3):
            hess[i, j] = f2 * du[i] * du[j] + f1 * ddu[i, j]
    return theta, grad, hess


@njit(cache=True)
def _euler_zyx_derivatives(a, da, dda):
    """R = Rz(a2) Ry(a1) Rx(a0) and its first and second derivatives along a path with rates da, dda."""
    A, B, C = rot_z(a[2]), rot_y(a[1]), rot_x(a[0])
    A1 = A @ _KZ * da[2]
    B1 = B @ _KY * da[1]
    C1 = C @ _KX * da[0]
    A2 = A @ (_KZ @ _KZ * da[2] ** 2 + _KZ * dda[2])
    B2 = B @ (_KY @ _KY * da[1] ** 2 + _KY * dda[1])
    C2 = C @ (_KX @ _KX * da[0] ** 2 + _KX * dda[0])
    R = A @ B @ C
    R1 = A1 @ B @ C + A @ B1 @ C + A @ B @ C1
    R2 = A2 @ B @ C + A @ B2 @ C + A @ B @ C2 + 2.0 * (A1 @ B1 @ C + A1 @ B @ C1 + A @ B1 @ C1)
    return R, R1, R2


@njit(cache=True)
def shoulder_pose(kin, q, qd, body_R, body_origin, J, bias):
    """Fill the bone poses for coordinates ``q`` and the GH centre's Jacobian ``J`` and ``bias`` = Jdot qd.

    Returns the humerothoracic elevation (rad).
    """
    theta, grad, hess = elevation_derivatives(q)
    ang = np.empty(6)
    d_ang = np.empty(6)
    dd_ang = np.empty(6)
    girdle_angles(kin.breaks, kin.coeffs, kin.rest, theta, ang, d_ang, dd_ang)
    Rc, Rc1, Rc2 = _euler_zyx_derivatives(ang[:3], d_ang[:3], dd_ang[:3])
    Rs, Rs1, Rs2 = _euler_zyx_derivatives(ang[3:], d_ang[3:], dd_ang[3:])
    Rh = humerus_rotation(q)
    body_R[0] = np.eye(3)
    body_R[1] = Rc
    body_R[2] = Rs
    body_R[3] = Rh
    body_origin[0] = 0.0
    body_origin[1] = kin.sc_thorax
    if kin.gh_fixed:
        body_origin[3] = kin.gh_rest_thorax
        body_origin[2] = kin.gh_rest_thorax - Rs @ kin.gh_scapula
        J[:, :] = 0.0
        bias[:] = 0.0
        return theta
    ac = kin.sc_thorax + Rc @ kin.ac_clavicle
    body_origin[2] = ac - Rs @ kin.ac_scapula
    arm = kin.gh_scapula - kin.ac_scapula
    body_origin[3] = ac + Rs @ arm
    dx = Rc1 @ kin.ac_clavicle + Rs1 @ arm
    ddx = Rc2 @ kin.ac_clavicle + Rs2 @ arm
    rate = grad @ qd
    curv = qd @ hess @ qd
    for i in range(3):
        for j in range(3):
            J[i, j] = dx[i] * grad[j]
        bias[i] = ddx[i] * rate * rate + dx[i] * curv
    return theta
