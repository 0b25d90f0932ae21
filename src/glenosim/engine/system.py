"""The closed-loop shoulder system as two compiled records: the constant system and the workspace of a run.

:class:`SystemArrays` is everything constant during a run: the model's kinematics and muscle arrays, the arm and
hand load, the load-sharing settings, the desired motion's spline, the feedback gain and the controller code.
:class:`Workspace` is what a run writes: the state terms at the desired and at the actual state, the controller's
intermediate quantities, memo records and counters.  The compiled kernels take the two as separate arguments, as
MuJoCo's ``mj_fwdPosition(m, d)`` does; the plant and the controller, which the integrators call generically with
one ``params`` argument, take ``params = (system, workspace)``.  One workspace serves one thread at a time; a second
thread gets its own (:func:`new_workspace`).

The workspace's arrays are overwritten on every call before they are read, so plant and controller stay pure
functions of their arguments, and a stage allocates only the control vector and the derivative it returns.  Its
memo records also make it a cache that never changes a result: the feedforward remembers the last two times it
was evaluated at, the actual-state terms the state (q, qd).  A call with bitwise the same argument reuses what the
workspace holds (everything it depends on besides that argument is constant), any other argument recomputes it.
So the plant reuses the state terms the controller just computed at the same stage, and the feedforward at the end
of one fixed step is reused at the start of the next (two records because a tableau's c = 1 stage need not be its
last: RKF45 ends at c = 1/2).

State ``x = (q, qd)`` (rad, rad/s; coordinates flexion, abduction, external_rotation).  Control ``u``
(:func:`control_layout`): the muscle forces of the feedforward and feedback parts (N) and their reserve torques
(N m, generalized), which the plant reads, followed by the step's diagnostics record (:data:`DIAGNOSTICS`), which it
does not.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from glenosim.control.qp import DEFAULT_STABILITY_WEIGHT, stable_work_shape
from glenosim.control.stability import N_FACETS, facet_normals, glenoid_frame
from glenosim.dynamics.forward import StateBuffers, state_terms_into
from glenosim.dynamics.kernels import GIRDLE_CODES, lump_point_load
from glenosim.kinematics.girdle import KinematicsArrays, kinematics_arrays
from glenosim.model.arrays import MuscleArrays
from glenosim.model.spec import Model

CONTROLLER_FF, CONTROLLER_FF_FB, CONTROLLER_FF_FB_SINGLE_QP = 0, 1, 2
CONTROLLER_CODES = {"ff": CONTROLLER_FF, "ff+fb": CONTROLLER_FF_FB, "ff+fb-single": CONTROLLER_FF_FB_SINGLE_QP}


class SystemArrays(NamedTuple):
    """Compiled description of one simulation set-up, constant during a run (SI units; frames as in the model)."""

    kin: KinematicsArrays
    muscles: MuscleArrays
    mass: float  # arm + hand load, kg
    com: np.ndarray  # humerus frame, m
    inertia_com: np.ndarray  # humerus axes, kg m^2
    gravity: np.ndarray  # thorax frame, m/s^2
    girdle: int  # GIRDLE_* code of the formulation (glenosim.dynamics.kernels)
    weights: np.ndarray  # load-sharing cost weights (n,), 1/m^4 for squared stresses
    force_min: np.ndarray  # N
    force_max: np.ndarray  # N
    reserve_weight: float  # cost weight of reserve torques, 1/(N m)^2
    motion_knots: np.ndarray
    motion_coeffs: np.ndarray
    gain: float  # feedback lambda, 1/s
    controller: int  # CONTROLLER_* code
    hold_feedback: bool  # True: only the feedback is held (hold="feedback"), the feedforward acts at every stage
    stability_normals: np.ndarray  # (p, 3) inward facet normals of the glenoid cone, scapula frame; p = 0: off
    stability_slack_coefficients: np.ndarray  # (p,) facet normals . centre line (the slack's coefficients)
    stability_weight: float  # cost weight of the stability slack, 1/N^2


class Vectors(NamedTuple):
    """The 3-vectors the controller and the plant work with (views of ``Workspace.vectors``)."""

    q_d: np.ndarray  # desired coordinates, rad
    qd_d: np.ndarray  # desired rates, rad/s
    qdd_d: np.ndarray  # desired accelerations, rad/s^2
    v: np.ndarray  # feedback-linearized acceleration, rad/s^2
    demand: np.ndarray  # generalized force a QP (or the plant) is to produce, N m
    reserve: np.ndarray  # the plant's net reserve torque, N m
    reserve_ff: np.ndarray  # feedforward reserve torques, N m
    reserve_fb: np.ndarray  # feedback reserve torques, N m
    multipliers: np.ndarray  # the QP's multipliers of its equality rows
    arm_force: np.ndarray  # muscle-free part of the joint force m (g - a_c), N, thorax frame


class MuscleVectors(NamedTuple):
    """The per-muscle vectors (n,) of the controller and the plant, N (views of ``Workspace.muscle_vectors``)."""

    force_ff: np.ndarray  # feedforward muscle forces
    force_fb: np.ndarray  # feedback muscle forces
    force: np.ndarray  # total muscle forces in the plant
    force_lower: np.ndarray  # the feedback QP's lower bounds
    force_upper: np.ndarray  # its upper bounds
    sense_hint_ff: np.ndarray  # the feedforward's sense-pair hints (StateBuffers.sense_hint of its desired state)


class Workspace(NamedTuple):
    """What the plant and controller of one run write, for n muscles (SI units, thorax frame unless named).

    Contents are meaningless between calls except the memo records and counters.  Code reads it by name through
    :func:`desired_terms`, :func:`actual_terms`, :func:`vectors_of` and :func:`muscle_vectors_of`, which return
    named views.  The storage behind them is stacked (the two states' terms along a first axis, the 3-vectors and
    the muscle vectors in one array each) because the integrators call the plant and the controller through
    function pointers, and such a call costs about 2.4 ns for every array inside its arguments (measured on this
    project's machine: 52 ns with 20 arrays, 225 ns with 90): with 56 separate arrays instead of these 27, FF+FB at
    0.01 s took 9 % longer than before the workspace was split from the system, with them 4 %.

    The feedforward's own quantities (q_d, qd_d, qdd_d, r_ff, F_ff and the memo record ``feedforward_memo``) are
    also stored as one flat record (:data:`FEEDFORWARD_FIELDS`, :func:`move_feedforward`) for the previous
    feedforward and for a schedule computed ahead.
    """

    terms: StateBuffers  # state terms, each field stacked (2, ...): [DESIRED] along the desired motion, [ACTUAL] at x
    vectors: np.ndarray  # (N_VECTORS, 3) storage of Vectors
    muscle_vectors: np.ndarray  # (N_MUSCLE_VECTORS, n) storage of MuscleVectors
    stability_rows: np.ndarray  # (N_FACETS, 3) the stability condition's facet normals, thorax frame
    stability_multipliers: np.ndarray  # (N_FACETS,) their multipliers
    stability_scratch: np.ndarray  # the stability QP's scratch, glenosim.control.qp.stable_work_shape
    feedforward_memo: np.ndarray  # (3,) time (s, NaN: empty), QP status and failed wraps of the current feedforward
    actual_memo: np.ndarray  # (7,) q (rad), qd (rad/s; q[0] NaN: empty) and failed wraps of the actual terms
    previous_feedforward: np.ndarray  # (feedforward_record_size(n),) the feedforward before the current one
    counts: np.ndarray  # (N_COUNTS,) int64: evaluations so far, see COUNT_*


DESIRED, ACTUAL = 0, 1
"""Index of the desired and the actual state in Workspace.terms."""
N_VECTORS = len(Vectors._fields)
N_MUSCLE_VECTORS = len(MuscleVectors._fields)
MEMO_TIME, MEMO_QP_STATUS, MEMO_WRAP_FAILURES = range(3)
"""Entries of Workspace.feedforward_memo."""
ACTUAL_MEMO_WRAP_FAILURES = 6
"""Entry of Workspace.actual_memo after q and qd."""
FEEDFORWARD_FIELDS = (("feedforward_memo", 3), ("q_d", 3), ("qd_d", 3), ("qdd_d", 3), ("reserve_ff", 3))
"""A flat feedforward record: these fields in order, then force_ff (n), then sense_hint_ff (n)."""
FEEDFORWARD_RECORD = sum(size for _, size in FEEDFORWARD_FIELDS)
HINT_RADIUS = 1e-6
"""rad: the actual state's terms take the feedforward's sense-pair hints (StateBuffers.sense_hint) where every
coordinate lies this close to the desired one at the same time (a path point 1 m from the joint then moves by
about a micrometre; geometry.double_cylinder.HINT_MARGIN is 1 mm)."""
COUNT_FEEDFORWARD, COUNT_ACTUAL = range(2)
"""Entries of Workspace.counts: feedforward records computed with this workspace, actual-state terms computed."""
N_COUNTS = COUNT_ACTUAL + 1


def feedforward_record_size(n_muscles: int) -> int:
    """Length of a flat feedforward record for ``n_muscles`` (:data:`FEEDFORWARD_FIELDS`)."""
    return FEEDFORWARD_RECORD + 2 * n_muscles


def new_workspace(system: SystemArrays) -> Workspace:
    """A fresh :class:`Workspace` for ``system``, its memo records empty (NaN)."""
    n = system.weights.shape[0]
    terms = StateBuffers(np.zeros((2, 4, 3, 3)), np.zeros((2, 4, 3)), np.zeros((2, 4, 2, 3)), np.zeros((2, 3, 3)),
                         np.zeros((2, 3)), np.zeros((2, 3)), np.zeros((2, n)), np.zeros((2, n, 3)),
                         np.zeros((2, n, 3)), np.zeros((2, n)), np.zeros((2, n, 3)), np.zeros((2, n, 3)),
                         np.zeros((2, n), dtype=np.int64), np.zeros((2, 3, n)), np.zeros((2, 3, 3)), np.zeros((2, 3)),
                         np.zeros((2, 3)), np.zeros((2, n)))
    return Workspace(terms, np.zeros((N_VECTORS, 3)), np.zeros((N_MUSCLE_VECTORS, n)), np.zeros((N_FACETS, 3)),
                     np.zeros(N_FACETS), np.zeros(stable_work_shape(n, N_FACETS)), np.full(3, np.nan),
                     np.full(7, np.nan), np.full(feedforward_record_size(n), np.nan),
                     np.zeros(N_COUNTS, dtype=np.int64))


@njit(cache=True, error_model="numpy", forceinline=True)
def _terms_at(work, k):
    s = work.terms
    return StateBuffers(s.body_R[k], s.body_origin[k], s.girdle_rate[k], s.J[k], s.bias[k], s.elevation_gradient[k],
                        s.length[k], s.arm[k], s.humerus_pull[k], s.girdle_arm[k], s.point[k], s.direction[k],
                        s.status[k], s.B[k], s.M[k], s.C[k], s.G[k], s.sense_hint[k])


@njit(cache=True, error_model="numpy", forceinline=True)
def desired_terms(work):
    """The state terms along the desired motion (:class:`~glenosim.dynamics.forward.StateBuffers` views)."""
    return _terms_at(work, DESIRED)


@njit(cache=True, error_model="numpy", forceinline=True)
def actual_terms(work):
    """The state terms at the actual state (:class:`~glenosim.dynamics.forward.StateBuffers` views)."""
    return _terms_at(work, ACTUAL)


@njit(cache=True, error_model="numpy", forceinline=True)
def vectors_of(work):
    """The workspace's 3-vectors by name (:class:`Vectors` views)."""
    r = work.vectors
    return Vectors(r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7], r[8], r[9])


@njit(cache=True, error_model="numpy", forceinline=True)
def muscle_vectors_of(work):
    """The workspace's muscle vectors by name (:class:`MuscleVectors` views)."""
    r = work.muscle_vectors
    return MuscleVectors(r[0], r[1], r[2], r[3], r[4], r[5])


CONTROL_TAIL = (("reserve_ff", 3), ("reserve_fb", 3))
"""The control vector u: the feedforward and feedback muscle forces (n each, N), then these fields (reserve
torques, N m, generalized), then the :data:`DIAGNOSTICS` record."""
DIAGNOSTICS = (("qp_status_ff", 1), ("qp_status_fb", 1), ("wrap_failures", 1))
"""The diagnostics record at the end of u: the QP status codes of the step and its failed muscle wraps, which the
plant does not read."""


def _offsets(fields, start=0):
    offsets = []
    for _, size in fields:
        offsets.append(start)
        start += size
    return (*offsets, start)


U_RESERVE_FF, U_RESERVE_FB, U_DIAGNOSTICS = _offsets(CONTROL_TAIL)
"""Offsets of :data:`CONTROL_TAIL`'s fields and of the diagnostics record from 2 n (for the compiled code)."""
D_QP_STATUS_FF, D_QP_STATUS_FB, D_WRAP_FAILURES, CONTROL_TAIL_SIZE = _offsets(DIAGNOSTICS, U_DIAGNOSTICS)
"""Offsets of the :data:`DIAGNOSTICS` fields from 2 n, and the size of everything after the forces."""


@njit(cache=True, inline="always")
def control_size(n_muscles):
    """Length of the control vector for ``n_muscles``."""
    return 2 * n_muscles + CONTROL_TAIL_SIZE


def control_layout(n_muscles: int) -> dict[str, slice]:
    """Named slices of the control vector (:data:`CONTROL_TAIL`, then :data:`DIAGNOSTICS`)."""
    n = n_muscles
    layout = {"force_ff": slice(0, n), "force_fb": slice(n, 2 * n)}
    start = 2 * n
    for name, size in CONTROL_TAIL + DIAGNOSTICS:
        layout[name] = slice(start, start + size)
        start += size
    return layout


def build_system(model: Model, motion_knots, motion_coeffs, *, controller: str = "ff+fb", gain: float = 10.0,
                 hand_load: float = 0.0, weights=None, force_min=None, force_max=None,
                 reserve_weight: float = 1e16, hold_feedback: bool = False,
                 girdle: str | None = None, stability: str | None = None,
                 stability_weight: float = DEFAULT_STABILITY_WEIGHT) -> SystemArrays:
    """Prepare the compiled system.  ``weights`` default to 1/PCSA^2 (sum of squared stresses), bounds to
    0 .. F_max; ``hand_load`` (kg) is a point mass at the model's arm load point; ``girdle`` names the
    formulation (``driven`` or ``constrained``, default the model's); ``stability`` ``"cone"`` or ``"off"``
    (None: the model's ``glenoid.stability``) puts the glenoid stability condition into every load-sharing QP."""
    arm = model.arm
    mass, com, inertia = arm.mass, arm.com.copy(), arm.inertia_com.copy()
    if hand_load > 0:
        mass, com, inertia = lump_point_load(mass, com, inertia, float(hand_load), arm.load_point.copy())
    n = model.n_muscles
    frame = glenoid_frame(model)
    stability = model.glenoid.stability if stability is None else stability
    normals = facet_normals(frame, model.glenoid.half_angles) if stability == "cone" else np.zeros((0, 3))
    return SystemArrays(
        kin=kinematics_arrays(model),
        muscles=model.arrays,
        mass=float(mass), com=np.ascontiguousarray(com), inertia_com=np.ascontiguousarray(inertia),
        gravity=model.gravity.copy(),
        girdle=GIRDLE_CODES[girdle or model.girdle],
        weights=np.asarray(1.0 / model.pcsa**2 if weights is None else weights, dtype=float),
        force_min=np.zeros(n) if force_min is None else np.asarray(force_min, dtype=float),
        force_max=model.max_force.copy() if force_max is None else np.asarray(force_max, dtype=float),
        reserve_weight=float(reserve_weight),
        motion_knots=np.ascontiguousarray(motion_knots, dtype=float),
        motion_coeffs=np.ascontiguousarray(motion_coeffs, dtype=float),
        gain=float(gain),
        controller=CONTROLLER_CODES[controller],
        hold_feedback=bool(hold_feedback),
        stability_normals=normals,
        stability_slack_coefficients=np.ascontiguousarray(normals @ frame[0]),
        stability_weight=float(stability_weight),
    )


@njit(cache=True, error_model="numpy", forceinline=True)
def holds_actual_state(work, q, qd):
    """True when the actual state terms of ``work`` are those of the state (q rad, qd rad/s)."""
    memo = work.actual_memo
    held = True
    for i in range(3):
        held = held and memo[i] == q[i] and memo[3 + i] == qd[i]
    return held


@njit(cache=True, error_model="numpy", forceinline=True)
def holds_feedforward(work, t):
    """True when the feedforward in ``work`` is that of time t (s)."""
    return work.feedforward_memo[MEMO_TIME] == t


@njit(cache=True, error_model="numpy", forceinline=True)
def _move(values, record, k, take, give):
    """Move ``values`` and ``record[k:]`` as :func:`move_feedforward` does; returns the record index after them."""
    for i in range(values.shape[0]):
        values[i], record[k + i] = (record[k + i] if take else values[i]), (values[i] if give else record[k + i])
    return k + values.shape[0]


@njit(cache=True, error_model="numpy", forceinline=True)
def move_feedforward(work, record, take, give):
    """Move the current feedforward of ``work`` (the fields :data:`FEEDFORWARD_FIELDS`, then ``force_ff`` and
    ``sense_hint_ff``) and ``record`` (the same flat layout): ``take`` copies ``record`` into the current one,
    ``give`` the current one into ``record``, both exchange them."""
    vec = vectors_of(work)
    k = _move(work.feedforward_memo, record, 0, take, give)
    mvec = muscle_vectors_of(work)
    for values in (vec.q_d, vec.qd_d, vec.qdd_d, vec.reserve_ff, mvec.force_ff, mvec.sense_hint_ff):
        k = _move(values, record, k, take, give)


@njit(cache=True, error_model="numpy", forceinline=True)
def actual_terms_into(system, work, q, qd, t):
    """Fill the actual state terms of ``work`` at the state (q rad, qd rad/s) of time t (s) unless they already are
    those of that state (its memo record); returns the number of failed muscle wraps.  No allocation."""
    if holds_actual_state(work, q, qd):
        return int(work.actual_memo[ACTUAL_MEMO_WRAP_FAILURES])
    return compute_actual_terms(system, work, q, qd, t)


@njit(cache=True, error_model="numpy", forceinline=True)
def compute_actual_terms(system, work, q, qd, t):
    """Fill the actual state terms of ``work`` and its memo record at (q rad, qd rad/s) of time t (s), without
    checking the record first (:func:`actual_terms_into` does); returns the number of failed muscle wraps.  Where
    the current feedforward is that of time t and its desired state lies within :data:`HINT_RADIUS` of q, its
    sense-pair hints spare the muscle paths iterations (the terms are the same without them)."""
    memo = work.actual_memo
    memo[0] = np.nan  # empty until the terms are complete
    near = holds_feedforward(work, t)
    q_d = vectors_of(work).q_d
    for i in range(3):
        near = near and abs(q[i] - q_d[i]) <= HINT_RADIUS
    failures = state_terms_into(system, q, qd, actual_terms(work), muscle_vectors_of(work).sense_hint_ff, near)
    work.counts[COUNT_ACTUAL] += 1
    for i in range(3):
        memo[i] = q[i]
        memo[3 + i] = qd[i]
    memo[ACTUAL_MEMO_WRAP_FAILURES] = failures
    return failures
