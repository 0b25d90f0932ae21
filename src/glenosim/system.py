"""The closed-loop shoulder system as compiled arrays: model, hand load, load-sharing settings and motion.

``SystemArrays`` bundles everything the compiled plant and controller read; it is prepared once from a Model
and never changes during a run, except for its :class:`Workspace` ``work``: scratch arrays that the compiled
plant and controller overwrite on every call before reading them (so both stay pure functions of their
arguments, and the stage loop allocates nothing).  The workspace is held as named arrays, so a kernel reaches
them at no cost (building views of a few storage arrays on every call cost about 1.2 us); unboxing a system in a
call from Python costs about 20 us, paid once per integration chunk.  One SystemArrays serves one thread at a
time, and its workspace belongs to it alone (never share ``work`` between systems).

Two memo records make the scratch also a cache that never changes a result: the feedforward remembers the time
it was last evaluated at, the actual-state terms the state (q, qd).  A call with bitwise the same argument reuses
what the scratch holds (everything it depends on besides that argument is fixed for the system), any other
argument recomputes it.  So the plant reuses the state terms the controller just computed at the same stage, and
the feedforward at the end of one fixed step is reused at the start of the next; plant and controller stay pure.

State ``x = (q, qd)`` (rad, rad/s; coordinates flexion, abduction, external_rotation).  Control ``u`` (see :data:`CONTROL_LAYOUT`) holds the muscle forces of the feedforward and
feedback parts (N), their reserve torques (N m, generalized) and bookkeeping flags.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from .dynamics.kernels import lump_point_load
from .geometry.arrays import MuscleArrays
from .kinematics.girdle import KinematicsArrays, kinematics_arrays
from .model.spec import Model
from .state import StateBuffers, state_buffers, state_terms_into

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
    desired_memo: np.ndarray  # (MEMO_SIZE,) the feedforward's time, s, and its statuses (see MEMO_*)
    actual_memo: np.ndarray  # (MEMO_SIZE,) the (q, qd) of ``actual`` and its wrap failures (see MEMO_*)


MEMO_SIZE = 8
"""Memo record layout: the key (desired: t; actual: q then qd) from entry 0, then the remembered outcome."""
MEMO_FF_QP_STATUS, MEMO_FF_WRAP_FAILURES = 1, 2  # desired record: after the time
MEMO_WRAP_FAILURES = 6  # actual record: after q and qd


MUSCLE_FIELDS = ("force_ff", "force_fb", "force", "lo", "hi")  # (n,) fields of the workspace; the others are (3,)


def workspace(n_muscles: int) -> Workspace:
    """A fresh :class:`Workspace` for ``n_muscles``, its memo records empty (NaN)."""
    fields = {}
    for name in Workspace._fields:
        if name in ("desired", "actual"):
            fields[name] = state_buffers(n_muscles)
        elif name.endswith("_memo"):
            fields[name] = np.full(MEMO_SIZE, np.nan)
        else:
            fields[name] = np.zeros(n_muscles if name in MUSCLE_FIELDS else 3)
    return Workspace(**fields)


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
    work: Workspace  # scratch, see the module docstring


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
        work=workspace(n),
    )


@njit(cache=True)
def actual_terms_into(sys, w):
    """Fill ``w.actual`` (:class:`~glenosim.state.StateBuffers`) at the state ``(w.q, w.qd)`` (rad, rad/s) unless it
    already holds that state (its memo record); returns the number of failed muscle wraps.  No allocation."""
    memo = w.actual_memo
    held = True
    for i in range(3):
        held = held and memo[i] == w.q[i] and memo[3 + i] == w.qd[i]
    if held:
        return int(memo[MEMO_WRAP_FAILURES])
    memo[0] = np.nan  # empty until the terms are complete
    failures = state_terms_into(sys, w.q, w.qd, w.actual)
    for i in range(3):
        memo[i] = w.q[i]
        memo[3 + i] = w.qd[i]
    memo[MEMO_WRAP_FAILURES] = failures
    return failures
