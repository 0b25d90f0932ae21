"""Feedforward (paper Eq. 3) and feedback-linearizing (Eqs. 5-7) muscle controllers, pure functions of (t, x).

Feedforward: along the desired motion, D = M(q_d) qdd_d + C(q_d, qd_d) + G(q_d), and the load-sharing QP
gives F_ff with B(q_d) F_ff + r_ff = D.
Feedback (the paper's scheme, the default): V = qdd_d - 2 lambda e_dot - lambda^2 e with e = q - q_d; the same QP
gives F_fb with B(q) F_fb + r_fb = M(q) V + C(q, qd) + G(q) - B(q) F_ff - r_ff and F_ff + F_fb inside the bounds,
so that the actual arm gets qdd = V and the error obeys e'' + 2 lambda e' + lambda^2 e = 0 (critically damped).
Single QP (``ff+fb-single``, what OpenSim CMC does): one QP on the total force, B(q) F + r = M V + C + G;
F_fb is reported as F - F_ff.

Every QP starts cold (zero multipliers), so the result never depends on an earlier call.  Intermediate values
live in the system's scratch (:class:`glenosim.system.Workspace`), overwritten on every call; only the returned control
vector is allocated.  The feedforward at a time it was last evaluated at, and the state terms at the state they
were last computed at, are reused from the scratch (its memo records: bitwise the same argument, so the same
result).
"""

import numpy as np
from numba import njit

from ..state import state_terms_into
from ..system import (
    CONTROLLER_FF,
    CONTROLLER_FF_FB_SINGLE_QP,
    MEMO_FF_QP_STATUS,
    MEMO_FF_WRAP_FAILURES,
    actual_terms_into,
)
from .qp import solve_load_sharing
from .reference import evaluate


@njit(cache=True)
def _demand(M, qdd, C, G, out):
    """``out = M qdd + C + G`` (N m)."""
    for i in range(3):
        out[i] = M[i, 0] * qdd[0] + M[i, 1] * qdd[1] + M[i, 2] * qdd[2] + C[i] + G[i]


@njit(cache=True)
def feedforward_into(t, sys, w):
    """Feedforward at time t (s) into ``w``, the :class:`~glenosim.system.Workspace` of ``sys``: q_d, qd_d, qdd_d
    (rad, rad/s, rad/s^2), force_ff (N) and reserve_ff (N m), unless they are already those of time t (the
    memo record).  Returns ``(qp_status, wrap_failures)``.  No allocation."""
    memo = w.desired_memo
    if memo[0] == t:
        return int(memo[MEMO_FF_QP_STATUS]), int(memo[MEMO_FF_WRAP_FAILURES])
    memo[0] = np.nan  # empty until the feedforward is complete
    evaluate(sys.motion_knots, sys.motion_coeffs, t, w.q_d, w.qd_d, w.qdd_d)
    fail_d = state_terms_into(sys, w.q_d, w.qd_d, w.desired)
    d = w.desired
    _demand(d.M, w.qdd_d, d.C, d.G, w.demand)
    w.lam[:] = 0.0
    status, _ = solve_load_sharing(d.B, w.demand, sys.weights, sys.force_min, sys.force_max, sys.reserve_weight,
                                   w.lam, w.force_ff, w.reserve_ff)
    memo[0] = t
    memo[MEMO_FF_QP_STATUS] = status
    memo[MEMO_FF_WRAP_FAILURES] = fail_d
    return status, fail_d


@njit(cache=True)
def feedforward(t, sys, force_out, reserve_out):
    """Feedforward forces F_ff (N) and reserves r_ff (N m) at time t (s) along the desired motion (paper Eq. 3).

    Returns ``(qp_status, wrap_failures)``.  Depends on t only, so it can be scheduled in advance.
    """
    w = sys.work
    status, fail_d = feedforward_into(t, sys, w)
    force_out[:] = w.force_ff
    reserve_out[:] = w.reserve_ff
    return status, fail_d


@njit(cache=True)
def controller(t, x, sys):
    """Control vector u (layout :func:`glenosim.system.control_layout`) at time t (s) and state x."""
    n = sys.muscles.point_body.shape[0]
    w = sys.work
    u = np.zeros(2 * n + 9)
    status_ff, fail_d = feedforward_into(t, sys, w)
    u[:n] = w.force_ff
    u[2 * n:2 * n + 3] = w.reserve_ff
    u[2 * n + 6] = status_ff
    u[2 * n + 8] = fail_d
    if sys.controller == CONTROLLER_FF:
        return u
    for i in range(3):
        w.q[i] = x[i]
        w.qd[i] = x[3 + i]
    a = w.actual
    fail = actual_terms_into(sys, w)
    gain = sys.gain
    for i in range(3):  # v = qdd_d - 2 lambda e_dot - lambda^2 e
        w.v[i] = w.qdd_d[i] - 2.0 * gain * (w.qd[i] - w.qd_d[i]) - gain**2 * (w.q[i] - w.q_d[i])
    _demand(a.M, w.v, a.C, a.G, w.demand)
    w.lam[:] = 0.0
    if sys.controller == CONTROLLER_FF_FB_SINGLE_QP:
        status_fb, _ = solve_load_sharing(a.B, w.demand, sys.weights, sys.force_min, sys.force_max,
                                          sys.reserve_weight, w.lam, w.force_fb, w.reserve_fb)
        for j in range(n):
            u[n + j] = w.force_fb[j] - w.force_ff[j]
        for i in range(3):
            u[2 * n + 3 + i] = w.reserve_fb[i] - w.reserve_ff[i]
    else:
        for i in range(3):
            torque_ff = 0.0
            for j in range(n):
                torque_ff += a.B[i, j] * w.force_ff[j]
            w.demand[i] -= torque_ff + w.reserve_ff[i]
        for j in range(n):
            w.lo[j] = sys.force_min[j] - w.force_ff[j]
            w.hi[j] = sys.force_max[j] - w.force_ff[j]
        status_fb, _ = solve_load_sharing(a.B, w.demand, sys.weights, w.lo, w.hi, sys.reserve_weight, w.lam,
                                          w.force_fb, w.reserve_fb)
        u[n:2 * n] = w.force_fb
        u[2 * n + 3:2 * n + 6] = w.reserve_fb
    u[2 * n + 7] = status_fb
    u[2 * n + 8] = fail_d + fail
    return u
