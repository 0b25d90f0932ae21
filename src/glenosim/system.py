"""The closed-loop shoulder system as compiled arrays: model, hand load, load-sharing settings and motion.

``SystemArrays`` bundles everything the compiled plant and controller read; it is prepared once from a Model
and never changes during a run.  State ``x = (q, qd)`` (rad, rad/s; coordinates flexion, abduction,
external_rotation).  Control ``u`` (see :data:`CONTROL_LAYOUT`) holds the muscle forces of the feedforward and
feedback parts (N), their reserve torques (N m, generalized) and bookkeeping flags.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .dynamics.kernels import generalized_muscle_matrix, lump_point_load, mass_matrix_and_bias
from .geometry.arrays import MuscleArrays
from .geometry.paths import muscle_geometry
from .kinematics.girdle import KinematicsArrays, kinematics_arrays, shoulder_pose
from .kinematics.rotations import partial_angular_velocities
from .model.spec import Model

CONTROLLER_FF, CONTROLLER_FF_FB, CONTROLLER_FF_FB_SINGLE_QP = 0, 1, 2
CONTROLLER_CODES = {"ff": CONTROLLER_FF, "ff+fb": CONTROLLER_FF_FB, "ff+fb-single": CONTROLLER_FF_FB_SINGLE_QP}


class SystemArrays(NamedTuple):
    """Compiled description of one simulation set-up (SI units; frames as in the model)."""

    kin: KinematicsArrays
    muscles: MuscleArrays
    mass: float  # arm + hand load, kg
    com: np.ndarray  # humerus frame, m
    inertia_com: np.ndarray  # humerus axes, kg m^2
    gravity: np.ndarray  # thorax frame, m/s^2
    weights: np.ndarray  # load-sharing cost weights (n,), 1/m^4 for squared stresses
    force_min: np.ndarray  # N
    force_max: np.ndarray  # N
    reserve_weight: float  # cost weight of reserve torques, 1/(N m)^2
    motion_knots: np.ndarray
    motion_coeffs: np.ndarray
    gain: float  # feedback lambda, 1/s
    controller: int  # CONTROLLER_* code


def control_size(n_muscles: int) -> int:
    """Length of the control vector for ``n_muscles``."""
    return 2 * n_muscles + 9


def control_layout(n_muscles: int) -> dict[str, slice]:
    """Named slices of the control vector."""
    n = n_muscles
    return {
        "force_ff": slice(0, n), "force_fb": slice(n, 2 * n),
        "reserve_ff": slice(2 * n, 2 * n + 3), "reserve_fb": slice(2 * n + 3, 2 * n + 6),
        "qp_status_ff": slice(2 * n + 6, 2 * n + 7), "qp_status_fb": slice(2 * n + 7, 2 * n + 8),
        "wrap_failures": slice(2 * n + 8, 2 * n + 9),
    }


def build_system(model: Model, motion_knots, motion_coeffs, *, controller: str = "ff+fb", gain: float = 10.0,
                 hand_load: float = 0.0, weights=None, force_min=None, force_max=None,
                 reserve_weight: float = 1e16) -> SystemArrays:
    """Prepare the compiled system.  ``weights`` default to 1/PCSA^2 (sum of squared stresses), bounds to
    0 .. F_max; ``hand_load`` (kg) is a point mass at the model's arm load point."""
    arm = model.arm
    mass, com, inertia = arm.mass, arm.com.copy(), arm.inertia_com.copy()
    if hand_load > 0:
        mass, com, inertia = lump_point_load(mass, com, inertia, float(hand_load), arm.load_point.copy())
    n = model.n_muscles
    return SystemArrays(
        kin=kinematics_arrays(model),
        muscles=model.arrays,
        mass=float(mass), com=np.ascontiguousarray(com), inertia_com=np.ascontiguousarray(inertia),
        gravity=model.gravity.copy(),
        weights=np.asarray(1.0 / model.pcsa**2 if weights is None else weights, dtype=float),
        force_min=np.zeros(n) if force_min is None else np.asarray(force_min, dtype=float),
        force_max=model.max_force.copy() if force_max is None else np.asarray(force_max, dtype=float),
        reserve_weight=float(reserve_weight),
        motion_knots=np.ascontiguousarray(motion_knots, dtype=float),
        motion_coeffs=np.ascontiguousarray(motion_coeffs, dtype=float),
        gain=float(gain),
        controller=CONTROLLER_CODES[controller],
    )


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


@njit(cache=True)
def plant(t, x, u, sys):
    """State derivative: qdd = M^-1 (B (F_ff + F_fb) + reserves - C - G)."""
    n = sys.muscles.point_body.shape[0]
    q = x[:3].copy()
    qd = x[3:].copy()
    B, M, C, G, _, _, _, _, _, _, _, _ = state_terms(sys, q, qd)
    force = u[:n] + u[n:2 * n]
    tau = B @ force + u[2 * n:2 * n + 3] + u[2 * n + 3:2 * n + 6]
    xdot = np.empty(6)
    xdot[:3] = qd
    xdot[3:] = solve3(M, tau - C - G)
    return xdot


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
