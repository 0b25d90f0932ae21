"""Everything the dynamics needs at one state (q, qd): bone poses, muscle paths, B, M, C, G.

Compiled kernels over :class:`glenosim.system.SystemArrays`.
"""

import numpy as np
from numba import njit

from .dynamics.kernels import generalized_muscle_matrix, mass_matrix_and_bias
from .geometry.paths import muscle_geometry
from .kinematics.girdle import shoulder_pose
from .kinematics.rotations import partial_angular_velocities


@njit(cache=True)
def state_terms(sys, q, qd):
    """Moment-arm matrix B (3 x n), M, C, G and the number of failed muscle wraps at state (q, qd).

    Also returns the muscle lengths (n,), the first humerus-fixed path points and pull directions (n, 3,
    thorax frame) and the bone poses, for reporting.
    """
    n = sys.muscles.point_body.shape[0]
    body_R = np.empty((4, 3, 3))
    body_origin = np.empty((4, 3))
    J = np.empty((3, 3))
    bias = np.empty(3)
    shoulder_pose(sys.kin, q, qd, body_R, body_origin, J, bias)
    length = np.empty(n)
    arm = np.empty((n, 3))
    point = np.empty((n, 3))
    direction = np.empty((n, 3))
    status = np.empty(n, dtype=np.int64)
    muscle_geometry(body_R, body_origin, sys.muscles, length, arm, point, direction, status)
    E = partial_angular_velocities(q)
    B = generalized_muscle_matrix(E, J, body_origin[3], point, direction)
    M, C, G = mass_matrix_and_bias(q, qd, sys.mass, sys.com, sys.inertia_com, sys.gravity, J, bias)
    failures = 0
    for j in range(n):
        if status[j] < 0:
            failures += 1
    return B, M, C, G, failures, length, point, direction, body_R, body_origin, J, bias


MIN_RELATIVE_DET = 1e-12  # det(M) / max|M|^3 below this: M is singular (gimbal lock) for the solve


@njit(cache=True)
def solve3(M, b):
    """``M^-1 b`` for a 3 x 3 matrix by Cramer's rule; NaN (never an exception) when M is singular or not finite,
    so that the integrator reports the state as non-finite with its time and coordinate."""
    out = np.empty(3)
    scale = np.abs(M).max()
    det = np.linalg.det(M) if np.all(np.isfinite(M)) else np.nan
    if not (scale > 0 and abs(det) > MIN_RELATIVE_DET * scale**3):
        out[:] = np.nan
        return out
    for k in range(3):
        Mk = M.copy()
        Mk[:, k] = b
        out[k] = np.linalg.det(Mk) / det
    return out
