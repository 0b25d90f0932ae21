"""Everything the dynamics needs at one state (q, qd): bone poses, muscle paths, B, M, C, G.

Compiled kernels over :class:`glenosim.engine.system.SystemArrays`.  :func:`state_terms_into` fills a
:class:`StateBuffers` (scratch arrays prepared once, overwritten on every call, never read before written), so
it allocates nothing; :func:`state_terms` returns fresh arrays, for reporting and tests.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from glenosim.dynamics.kernels import generalized_muscle_matrix_into, mass_matrix_and_bias_into
from glenosim.geometry.paths import muscle_geometry
from glenosim.kinematics.girdle import shoulder_pose
from glenosim.kinematics.rotations import partial_angular_velocities_tuple


class StateBuffers(NamedTuple):
    """Scratch outputs of :func:`state_terms_into` for n muscles (SI units, thorax frame unless named)."""

    body_R: np.ndarray  # (4, 3, 3) body-to-thorax rotations
    body_origin: np.ndarray  # (4, 3) body origins, m
    girdle_rate: np.ndarray  # (4, 2, 3) bone velocities per unit elevation rate (kinematics.girdle.shoulder_pose)
    J: np.ndarray  # (3, 3) GH centre Jacobian, m/rad
    bias: np.ndarray  # (3,) GH centre bias acceleration Jdot qd, m/s^2
    elevation_gradient: np.ndarray  # (3,) dtheta/dq of the humerothoracic elevation
    length: np.ndarray  # (n,) path lengths, m
    arm: np.ndarray  # (n, 3) moments about GH of the pulls on the humerus, per newton, m
    humerus_pull: np.ndarray  # (n, 3) net pulls on the humerus, per newton
    girdle_arm: np.ndarray  # (n,) the girdle's share of -dL/dtheta, m/rad
    point: np.ndarray  # (n, 3) first humerus-fixed path points, m
    direction: np.ndarray  # (n, 3) unit pull directions at those points
    status: np.ndarray  # (n,) int64 wrap status codes
    B: np.ndarray  # (3, n) generalized muscle matrix, m
    M: np.ndarray  # (3, 3) mass matrix, kg m^2
    C: np.ndarray  # (3,) velocity term, N m
    G: np.ndarray  # (3,) gravity term, N m
    sense_hint: np.ndarray  # (n,) sense-pair hints of the continuous double cylinders (geometry.paths.muscle_geometry)


@njit(cache=True, error_model="numpy", forceinline=True)
def state_buffers(n_muscles):
    """Fresh :class:`StateBuffers` for ``n_muscles``."""
    n = n_muscles
    return StateBuffers(np.empty((4, 3, 3)), np.empty((4, 3)), np.empty((4, 2, 3)), np.empty((3, 3)), np.empty(3),
                        np.empty(3), np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.empty((n, 3)),
                        np.empty((n, 3)), np.empty(n, dtype=np.int64), np.empty((3, n)), np.empty((3, 3)),
                        np.empty(3), np.empty(3), np.empty(n))


@njit(cache=True, error_model="numpy", forceinline=True)
def state_terms_into(sys, q, qd, out, hint, use_hint):
    """Fill ``out`` (:class:`StateBuffers`) at state (q rad, qd rad/s); returns the number of failed muscle
    wraps.  ``hint``, read if ``use_hint``: sense-pair hints from a nearby state (the ``sense_hint`` of its
    terms), which change no result.  No allocation."""
    q = (q[0], q[1], q[2])  # values, not array reads: the kernels below then share their sines and cosines
    qd = (qd[0], qd[1], qd[2])
    shoulder_pose(sys.kin, q, qd, out.body_R, out.body_origin, out.J, out.bias, out.girdle_rate,
                  out.elevation_gradient)
    muscle_geometry(out.body_R, out.body_origin, out.girdle_rate, sys.muscles, out.length, out.arm,
                    out.humerus_pull, out.girdle_arm, out.point, out.direction, out.status, hint, use_hint,
                    out.sense_hint)
    E = partial_angular_velocities_tuple(q)
    generalized_muscle_matrix_into(E, out.J, out.elevation_gradient, out.arm, out.humerus_pull, out.girdle_arm,
                                   sys.girdle, out.B)
    mass_matrix_and_bias_into(q, qd, sys.mass, sys.com, sys.inertia_com, sys.gravity, out.J, out.bias, sys.girdle,
                              out.M, out.C, out.G)
    failures = 0
    for j in range(out.status.shape[0]):
        if out.status[j] < 0:
            failures += 1
    return failures


@njit(cache=True, error_model="numpy", forceinline=True)
def state_terms(sys, q, qd):
    """All state terms at state (q, qd) in new arrays: a :class:`StateBuffers` and the number of failed muscle
    wraps."""
    out = state_buffers(sys.muscles.point_body.shape[0])
    failures = state_terms_into(sys, q, qd, out, out.sense_hint, False)
    return out, failures


MIN_RELATIVE_DET = 1e-12  # det(M) / max|M|^3 below this: M is singular (gimbal lock) for the solve


@njit(cache=True, error_model="numpy", forceinline=True)
def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):
    return a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20) + a02 * (a10 * a21 - a11 * a20)


@njit(cache=True, error_model="numpy", forceinline=True)
def solve3_into(M, b, out):
    """``out = M^-1 b`` for a 3 x 3 matrix by Cramer's rule (cofactor determinants); NaN (never an exception)
    when M is singular or not finite, so that the integrator reports the state as non-finite with its time and
    coordinate.  No allocation."""
    scale = 0.0
    finite = True
    for i in range(3):
        for j in range(3):
            finite = finite and np.isfinite(M[i, j])
            scale = max(scale, abs(M[i, j]))
    det = _det3(M[0, 0], M[0, 1], M[0, 2], M[1, 0], M[1, 1], M[1, 2], M[2, 0], M[2, 1], M[2, 2]) if finite \
        else np.nan
    if not (scale > 0 and abs(det) > MIN_RELATIVE_DET * scale**3):
        out[:] = np.nan
        return
    out[0] = _det3(b[0], M[0, 1], M[0, 2], b[1], M[1, 1], M[1, 2], b[2], M[2, 1], M[2, 2]) / det
    out[1] = _det3(M[0, 0], b[0], M[0, 2], M[1, 0], b[1], M[1, 2], M[2, 0], b[2], M[2, 2]) / det
    out[2] = _det3(M[0, 0], M[0, 1], b[0], M[1, 0], M[1, 1], b[1], M[2, 0], M[2, 1], b[2]) / det


@njit(cache=True, error_model="numpy", forceinline=True)
def solve3(M, b):
    """:func:`solve3_into` into a new array."""
    out = np.empty(3)
    solve3_into(M, b, out)
    return out
