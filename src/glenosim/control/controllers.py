"""Feedforward (paper Eq. 3) and feedback-linearizing (Eqs. 5-7) muscle controllers, pure functions of (t, x).

Feedforward: along the desired motion, D = M(q_d) qdd_d + C(q_d, qd_d) + G(q_d), and the load-sharing QP
gives F_ff with B(q_d) F_ff + r_ff = D.
Feedback (the paper's scheme, the default): V = qdd_d - 2 lambda e_dot - lambda^2 e with e = q - q_d; the same QP
gives F_fb with B(q) F_fb + r_fb = M(q) V + C(q, qd) + G(q) - B(q) F_ff - r_ff and F_ff + F_fb inside the bounds,
so that the actual arm gets qdd = V and the error obeys e'' + 2 lambda e' + lambda^2 e = 0 (critically damped).
Single QP (``ff+fb-single``, what OpenSim CMC does): one QP on the total force, B(q) F + r = M V + C + G;
F_fb is reported as F - F_ff.
"""

import numpy as np
from numba import njit

from ..state import state_terms
from ..system import CONTROLLER_FF, CONTROLLER_FF_FB_SINGLE_QP
from .qp import solve_load_sharing
from .reference import evaluate


@njit(cache=True)
def feedforward(t, sys, force_out, reserve_out):
    """Feedforward forces F_ff (N) and reserves r_ff (N m) at time t (s) along the desired motion (paper Eq. 3).

    Returns ``(qp_status, wrap_failures)``.  Depends on t only, so it can be scheduled in advance.
    """
    q_d, qd_d, qdd_d = np.empty(3), np.empty(3), np.empty(3)
    evaluate(sys.motion_knots, sys.motion_coeffs, t, q_d, qd_d, qdd_d)
    B_d, M_d, C_d, G_d, fail_d, _, _, _, _, _, _, _ = state_terms(sys, q_d, qd_d)
    demand = M_d @ qdd_d + C_d + G_d
    lam = np.zeros(3)
    status, _ = solve_load_sharing(B_d, demand, sys.weights, sys.force_min, sys.force_max, sys.reserve_weight,
                                   lam, force_out, reserve_out)
    return status, fail_d


@njit(cache=True)
def controller(t, x, sys):
    """Control vector u (layout :func:`glenosim.system.control_layout`) at time t (s) and state x."""
    n = sys.muscles.point_body.shape[0]
    u = np.zeros(2 * n + 9)
    q_d, qd_d, qdd_d = np.empty(3), np.empty(3), np.empty(3)
    evaluate(sys.motion_knots, sys.motion_coeffs, t, q_d, qd_d, qdd_d)
    force_ff = np.empty(n)
    reserve_ff = np.empty(3)
    status_ff, fail_d = feedforward(t, sys, force_ff, reserve_ff)
    u[:n] = force_ff
    u[2 * n:2 * n + 3] = reserve_ff
    u[2 * n + 6] = status_ff
    u[2 * n + 8] = fail_d
    if sys.controller == CONTROLLER_FF:
        return u
    q = x[:3].copy()
    qd = x[3:].copy()
    B, M, C, G, fail, _, _, _, _, _, _, _ = state_terms(sys, q, qd)
    e = q - q_d
    e_dot = qd - qd_d
    v = qdd_d - 2.0 * sys.gain * e_dot - sys.gain**2 * e
    demand_fb = M @ v + C + G
    force_fb = np.empty(n)
    reserve_fb = np.empty(3)
    lam = np.zeros(3)
    if sys.controller == CONTROLLER_FF_FB_SINGLE_QP:
        status_fb, _ = solve_load_sharing(B, demand_fb, sys.weights, sys.force_min, sys.force_max,
                                          sys.reserve_weight, lam, force_fb, reserve_fb)
        u[n:2 * n] = force_fb - force_ff
        u[2 * n + 3:2 * n + 6] = reserve_fb - reserve_ff
    else:
        demand_fb -= B @ force_ff + reserve_ff
        status_fb, _ = solve_load_sharing(B, demand_fb, sys.weights, sys.force_min - force_ff,
                                          sys.force_max - force_ff, sys.reserve_weight, lam, force_fb, reserve_fb)
        u[n:2 * n] = force_fb
        u[2 * n + 3:2 * n + 6] = reserve_fb
    u[2 * n + 7] = status_fb
    u[2 * n + 8] = fail_d + fail
    return u
