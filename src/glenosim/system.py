"""The closed-loop shoulder system as compiled arrays: model, hand load, load-sharing settings and motion.

``SystemArrays`` bundles everything the compiled plant and controller read; it is prepared once from a Model
and never changes during a run, except for its :class:`Workspace`: scratch arrays that the compiled plant and
controller overwrite on every call before reading them (so both stay pure functions of their arguments, and
the stage loop allocates nothing).  The scratch is eight arrays grouped by shape (:class:`WorkArrays`; few arrays
keep the per-call type check of the system cheap), viewed by name through :func:`workspace_views`.  One SystemArrays
serves one thread at a time.  State ``x = (q, qd)`` (rad, rad/s; coordinates flexion, abduction,
external_rotation).  Control ``u`` (see :data:`CONTROL_LAYOUT`) holds the muscle forces of the feedforward and
feedback parts (N), their reserve torques (N m, generalized) and bookkeeping flags.
"""

from typing import NamedTuple

import numpy as np

from .dynamics.kernels import lump_point_load
from .geometry.arrays import MuscleArrays
from .kinematics.girdle import KinematicsArrays, kinematics_arrays
from .model.spec import Model
from numba import njit

from .state import (
    MATRICES_PER_STATE,
    MUSCLE_POINTS_PER_STATE,
    MUSCLE_VECTORS_PER_STATE,
    VECTORS_PER_STATE,
    StateBuffers,
    state_views,
)

CONTROLLER_FF, CONTROLLER_FF_FB, CONTROLLER_FF_FB_SINGLE_QP = 0, 1, 2
CONTROLLER_CODES = {"ff": CONTROLLER_FF, "ff+fb": CONTROLLER_FF_FB, "ff+fb-single": CONTROLLER_FF_FB_SINGLE_QP}


class Workspace(NamedTuple):
    """Scratch arrays of the plant and controller (contents meaningless between calls)."""

    desired: StateBuffers  # state terms along the desired motion (feedforward)
    actual: StateBuffers  # state terms at the actual state (feedback, plant)
    q_d: np.ndarray  # (3,) desired coordinates, rad
    qd_d: np.ndarray  # (3,) rad/s
    qdd_d: np.ndarray  # (3,) rad/s^2
    q: np.ndarray  # (3,) actual coordinates, rad
    qd: np.ndarray  # (3,) rad/s
    v: np.ndarray  # (3,) commanded acceleration of the feedback, rad/s^2
    demand: np.ndarray  # (3,) generalized force asked of the QP, N m
    tau: np.ndarray  # (3,) net generalized force on the arm, N m
    force_ff: np.ndarray  # (n,) N
    reserve_ff: np.ndarray  # (3,) N m
    force_fb: np.ndarray  # (n,) N
    reserve_fb: np.ndarray  # (3,) N m
    force: np.ndarray  # (n,) total muscle force, N
    lo: np.ndarray  # (n,) QP force bounds, N
    hi: np.ndarray  # (n,) N
    lam: np.ndarray  # (3,) QP multipliers (reset to a cold start on every solve)


class WorkArrays(NamedTuple):
    """Storage of the :class:`Workspace` for n muscles, grouped by shape (see :func:`workspace_layout`)."""

    body_R: np.ndarray  # (2, 4, 3, 3)
    body_origin: np.ndarray  # (2, 4, 3)
    matrices: np.ndarray  # (4, 3, 3)
    vectors: np.ndarray  # (17, 3)
    muscle_vectors: np.ndarray  # (7, n)
    muscle_points: np.ndarray  # (6, n, 3)
    muscle_matrices: np.ndarray  # (2, 3, n)
    status: np.ndarray  # int64 (2, n): wrap status of the desired and the actual state


N_STATE_BUFFERS = 2  # desired, actual
N_VECTORS = 11  # 3-vectors beyond the state buffers: q_d, qd_d, qdd_d, q, qd, v, demand, tau, reserve_ff,
#                 reserve_fb, lam
N_MUSCLE_VECTORS = 5  # n-vectors beyond the state buffers: force_ff, force_fb, force, lo, hi


def work_arrays(n_muscles: int) -> WorkArrays:
    """Fresh :class:`WorkArrays` for ``n_muscles``."""
    n, k = n_muscles, N_STATE_BUFFERS
    return WorkArrays(
        np.zeros((k, 4, 3, 3)), np.zeros((k, 4, 3)), np.zeros((k * MATRICES_PER_STATE, 3, 3)),
        np.zeros((k * VECTORS_PER_STATE + N_VECTORS, 3)),
        np.zeros((k * MUSCLE_VECTORS_PER_STATE + N_MUSCLE_VECTORS, n)), np.zeros((k * MUSCLE_POINTS_PER_STATE, n, 3)),
        np.zeros((k, 3, n)), np.zeros((k, n), dtype=np.int64),
    )


@njit(cache=True)
def workspace_views(sys):
    """The :class:`Workspace` of ``sys`` as named views of ``sys.work`` (no allocation)."""
    return workspace_layout(sys.work)


@njit(cache=True)
def workspace_layout(work):
    """The :class:`Workspace` as named views of the :class:`WorkArrays` ``work`` (first-axis indexing)."""
    args = (work.body_R, work.body_origin, work.matrices, work.vectors, work.muscle_vectors, work.muscle_points,
            work.muscle_matrices, work.status)
    v = N_STATE_BUFFERS * VECTORS_PER_STATE
    f = N_STATE_BUFFERS * MUSCLE_VECTORS_PER_STATE
    vec, mvec = work.vectors, work.muscle_vectors
    return Workspace(state_views(*args, 0), state_views(*args, 1), vec[v], vec[v + 1], vec[v + 2], vec[v + 3],
                     vec[v + 4], vec[v + 5], vec[v + 6], vec[v + 7], mvec[f], vec[v + 8], mvec[f + 1], vec[v + 9],
                     mvec[f + 2], mvec[f + 3], mvec[f + 4], vec[v + 10])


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
    feedforward_in_plant: bool  # True: the feedforward is evaluated at every stage, only the feedback is held
    work: WorkArrays  # scratch, see the module docstring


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
                 reserve_weight: float = 1e16, feedforward_in_plant: bool = False) -> SystemArrays:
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
        feedforward_in_plant=bool(feedforward_in_plant),
        work=work_arrays(n),
    )
