"""Feedforward (paper Eq. 3) and feedback-linearizing (Eqs. 5-7) muscle controllers, pure functions of (t, x).

Feedforward: along the desired motion, D = M(q_d) qdd_d + C(q_d, qd_d) + G(q_d), and the load-sharing QP
gives F_ff with B(q_d) F_ff + r_ff = D.
Feedback (the paper's scheme, the default): V = qdd_d - 2 lambda e_dot - lambda^2 e with e = q - q_d; the same QP
gives F_fb with B(q) F_fb + r_fb = M(q) V + C(q, qd) + G(q) - B(q) F_ff - r_ff and F_ff + F_fb inside the bounds,
so that the actual arm gets qdd = V and the error obeys e'' + 2 lambda e' + lambda^2 e = 0 (critically damped).
Single QP (``ff+fb-single``, what OpenSim CMC does): one QP on the total force, B(q) F + r = M V + C + G;
F_fb is reported as F - F_ff.

Every QP starts cold (zero multipliers), so the result never depends on an earlier call.  With the glenoid
stability condition (``SystemArrays.stability_normals`` not empty) each QP also keeps the joint force the arm
would have under its forces and the accelerations it is solved for (qdd_d, or V) inside the cone's facets
(:mod:`glenosim.control.stability`); the feedback QPs constrain the total force F_ff + F_fb.  Intermediate values
live in the run's workspace (:class:`glenosim.engine.system.Workspace`), overwritten on every call; only the
returned control vector is allocated.  The feedforward at a time it was last evaluated at, and the state terms at
the state they were last computed at, are reused from the workspace (its memo records: bitwise the same argument,
so the same result).
"""

import numpy as np
from numba import njit

from glenosim._native.borrow import borrowed
from glenosim.control.qp import solve_load_sharing, solve_load_sharing_stable
from glenosim.control.stability import arm_force_into, stability_rows_into
from glenosim.dynamics.forward import state_terms_into
from glenosim.engine.system import (
    CONTROLLER_FF,
    CONTROLLER_FF_FB_SINGLE_QP,
    COUNT_FEEDFORWARD,
    D_QP_STATUS_FB,
    D_QP_STATUS_FF,
    D_WRAP_FAILURES,
    MEMO_QP_STATUS,
    MEMO_TIME,
    MEMO_WRAP_FAILURES,
    U_RESERVE_FB,
    U_RESERVE_FF,
    actual_terms,
    actual_terms_into,
    control_size,
    desired_terms,
    holds_feedforward,
    move_feedforward,
    muscle_vectors_of,
    vectors_of,
)
from glenosim.model.arrays import BODY_INDEX
from glenosim.motion.reference import evaluate

SCAPULA = BODY_INDEX["scapula"]


@njit(cache=True, error_model="numpy", forceinline=True)
def _demand(M, qdd, C, G, out):
    """``out = M qdd + C + G`` (N m)."""
    for i in range(3):
        out[i] = M[i, 0] * qdd[0] + M[i, 1] * qdd[1] + M[i, 2] * qdd[2] + C[i] + G[i]


@njit(cache=True, error_model="numpy", forceinline=True)
def _share(system, work, terms, q, qd, qdd, demand, lo, hi, force_held, force_out, reserve_out):
    """The load-sharing QP at the state terms ``terms`` (desired or actual), with the glenoid
    stability condition when the system has one: the joint force of the arm at (q, qd) with accelerations qdd (rad,
    rad/s, rad/s^2), pulled by ``force_held`` (N, None: nothing) plus the solution, inside the cone's facets.
    Returns the QP status (:data:`glenosim.control.qp.QP_UNSTABLE` or-ed in when the condition could not be met).
    The multipliers are left in the workspace's ``multipliers`` (cold start)."""
    vec = vectors_of(work)
    lam = vec.multipliers
    lam[:] = 0.0
    if system.stability_normals.shape[0] == 0:
        status, _ = solve_load_sharing(terms.B, demand, system.weights, lo, hi, system.reserve_weight, lam, force_out,
                                       reserve_out)
        return status
    force0, pulls, normals = vec.arm_force, terms.humerus_pull, work.stability_rows
    arm_force_into(q, qd, qdd, system.mass, system.com, system.gravity, terms.J, terms.bias, force0)
    stability_rows_into(system.stability_normals, terms.body_R[SCAPULA], force0, pulls, force_held, normals, force0)
    status, _, _ = solve_load_sharing_stable(terms.B, demand, system.weights, lo, hi, system.reserve_weight, normals,
                                             pulls, force0, system.stability_slack_coefficients,
                                             system.stability_weight, lam, work.stability_multipliers, force_out,
                                             reserve_out, work.stability_scratch)
    return status


@njit(cache=True, error_model="numpy", forceinline=True)
def feedforward_into(t, system, work):
    """Feedforward at time t (s) into ``work``: the desired state terms, q_d, qd_d, qdd_d (rad, rad/s, rad/s^2),
    force_ff (N) and reserve_ff (N m), unless they are already those of time t: the current or the previous record
    (a miss of the current one swaps the two, so a computation overwrites the older).
    Returns ``(qp_status, wrap_failures)``.  No allocation."""
    if not holds_feedforward(work, t):
        move_feedforward(work, work.previous_feedforward, True, True)
        if not holds_feedforward(work, t):
            return compute_feedforward(t, system, work)
    memo = work.feedforward_memo
    return int(memo[MEMO_QP_STATUS]), int(memo[MEMO_WRAP_FAILURES])


@njit(cache=True, error_model="numpy", forceinline=True)
def compute_feedforward(t, system, work):
    """The miss path of :func:`feedforward_into`: compute the feedforward of time t (s) into the current record."""
    memo = work.feedforward_memo
    memo[MEMO_TIME] = np.nan  # empty until the feedforward is complete
    vec, terms = vectors_of(work), desired_terms(work)
    q_d, qd_d, qdd_d, demand = vec.q_d, vec.qd_d, vec.qdd_d, vec.demand
    evaluate(system.motion_knots, system.motion_coeffs, t, q_d, qd_d, qdd_d)
    fail_d = state_terms_into(system, q_d, qd_d, terms, terms.sense_hint, False)
    hints = muscle_vectors_of(work).sense_hint_ff
    for j in range(hints.shape[0]):
        hints[j] = terms.sense_hint[j]
    _demand(terms.M, qdd_d, terms.C, terms.G, demand)
    status = _share(system, work, terms, q_d, qd_d, qdd_d, demand, system.force_min, system.force_max, None,
                    muscle_vectors_of(work).force_ff, vec.reserve_ff)
    work.counts[COUNT_FEEDFORWARD] += 1
    memo[MEMO_TIME] = t
    memo[MEMO_QP_STATUS] = status
    memo[MEMO_WRAP_FAILURES] = fail_d
    return status, fail_d


@njit(cache=True, error_model="numpy", forceinline=True)
def feedforward(t, system, work, force_out, reserve_out):
    """Feedforward forces F_ff (N) and reserves r_ff (N m) at time t (s) along the desired motion (paper Eq. 3).

    Returns ``(qp_status, wrap_failures)``.  Depends on t only, so it can be scheduled in advance.
    """
    status, fail_d = feedforward_into(t, system, work)
    force_out[:] = muscle_vectors_of(work).force_ff
    reserve_out[:] = vectors_of(work).reserve_ff
    return status, fail_d


@njit(cache=True, error_model="numpy", forceinline=True)
def control_into(t, x, system, work):
    """Control vector u (layout :func:`glenosim.engine.system.control_layout`) at time t (s) and state x."""
    n = system.weights.shape[0]
    status_ff, fail_d = feedforward_into(t, system, work)
    u = np.zeros(control_size(n))
    vec, mvec = vectors_of(work), muscle_vectors_of(work)
    force_ff, reserve_ff = mvec.force_ff, vec.reserve_ff
    for j in range(n):  # element loops, not slice assignment: no shape-check exception path in the kernel
        u[j] = force_ff[j]
    for i in range(3):
        u[2 * n + U_RESERVE_FF + i] = reserve_ff[i]
    u[2 * n + D_QP_STATUS_FF] = status_ff
    u[2 * n + D_WRAP_FAILURES] = fail_d
    if system.controller == CONTROLLER_FF:
        return u
    q, qd = x[:3], x[3:]
    fail = actual_terms_into(system, work, q, qd, t)
    q_d, qd_d, qdd_d, v, demand, terms = vec.q_d, vec.qd_d, vec.qdd_d, vec.v, vec.demand, actual_terms(work)
    gain = system.gain
    for i in range(3):  # v = qdd_d - 2 lambda e_dot - lambda^2 e
        v[i] = qdd_d[i] - 2.0 * gain * (qd[i] - qd_d[i]) - gain**2 * (q[i] - q_d[i])
    B = terms.B
    _demand(terms.M, v, terms.C, terms.G, demand)
    force_fb, reserve_fb = mvec.force_fb, vec.reserve_fb
    if system.controller == CONTROLLER_FF_FB_SINGLE_QP:
        status_fb = _share(system, work, terms, q, qd, v, demand, system.force_min, system.force_max, None, force_fb,
                           reserve_fb)
        for j in range(n):
            u[n + j] = force_fb[j] - force_ff[j]
        for i in range(3):
            u[2 * n + U_RESERVE_FB + i] = reserve_fb[i] - reserve_ff[i]
    else:
        for i in range(3):
            torque_ff = 0.0
            for j in range(n):
                torque_ff += B[i, j] * force_ff[j]
            demand[i] -= torque_ff + reserve_ff[i]
        lo, hi = mvec.force_lower, mvec.force_upper
        for j in range(n):
            lo[j] = system.force_min[j] - force_ff[j]
            hi[j] = system.force_max[j] - force_ff[j]
        status_fb = _share(system, work, terms, q, qd, v, demand, lo, hi, force_ff, force_fb, reserve_fb)
        for j in range(n):
            u[n + j] = force_fb[j]
        for i in range(3):
            u[2 * n + U_RESERVE_FB + i] = reserve_fb[i]
    u[2 * n + D_QP_STATUS_FB] = status_fb
    u[2 * n + D_WRAP_FAILURES] = fail_d + fail
    return u


@njit(cache=True, error_model="numpy", nogil=True)
def controller(t, x, params):
    """:func:`control_into` with ``params = (system, workspace)``, the form the integrators call."""
    system, work = borrowed(params)  # the caller holds params until we return: no reference counting of its views
    return control_into(t, x, system, work)
