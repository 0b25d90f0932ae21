"""The plant: the arm's state derivative under the controller's muscle forces.

``plant(t, x, u, params)`` with ``x = (q, qd)``, ``u`` the control vector
(:func:`glenosim.engine.system.control_layout`) and ``params = (system, workspace)``.  With ``system.hold_feedback``
(zero-order hold of the feedback only) the feedforward part of ``u`` is replaced by the feedforward at the stage time
``t`` (it depends on time only, a schedule known in advance), and the total force F_ff(t) + F_fb,held is clipped to
the muscles' bounds.  Intermediate values live in the workspace (overwritten on every call); only the returned
derivative is allocated.  The state terms at x are those the controller has just computed at the same stage when
it has (the workspace's memo record: the same state bitwise, so the same terms).
"""

import numpy as np
from numba import njit

from glenosim._native.borrow import borrowed
from glenosim.dynamics.forward import solve3_into
from glenosim.engine.controller import feedforward_into
from glenosim.engine.system import (
    U_RESERVE_FB,
    U_RESERVE_FF,
    actual_terms,
    compute_actual_terms,
    holds_actual_state,
    muscle_vectors_of,
    vectors_of,
)


@njit(cache=True, error_model="numpy", forceinline=True)
def derivative_into(t, x, u, system, work):
    """State derivative: qdd = M^-1 (B (F_ff + F_fb) + reserves - C - G)."""
    n = system.weights.shape[0]
    if system.hold_feedback:
        feedforward_into(t, system, work)
    q, qd = (x[0], x[1], x[2]), (x[3], x[4], x[5])  # values: views of x would cost reference counting
    if not holds_actual_state(work, q, qd):
        compute_actual_terms(system, work, q, qd, t)
    vec, mvec = vectors_of(work), muscle_vectors_of(work)
    force, reserve, demand = mvec.force, vec.reserve, vec.demand
    if system.hold_feedback:
        force_ff, reserve_ff = mvec.force_ff, vec.reserve_ff
        for j in range(n):
            force[j] = min(max(force_ff[j] + u[n + j], system.force_min[j]), system.force_max[j])
        for i in range(3):
            reserve[i] = reserve_ff[i] + u[2 * n + U_RESERVE_FB + i]
    else:
        for j in range(n):
            force[j] = u[j] + u[n + j]
        for i in range(3):
            reserve[i] = u[2 * n + U_RESERVE_FF + i] + u[2 * n + U_RESERVE_FB + i]
    terms = actual_terms(work)
    B, C, G = terms.B, terms.C, terms.G
    for i in range(3):
        torque = 0.0
        for j in range(n):
            torque += B[i, j] * force[j]
        demand[i] = torque + reserve[i] - C[i] - G[i]
    xdot = np.empty(6)
    for i in range(3):  # element loops, not slice assignment: no shape-check exception path in the kernel
        xdot[i] = x[3 + i]
    solve3_into(terms.M, demand, xdot[3:])
    return xdot


@njit(cache=True, error_model="numpy", nogil=True)
def plant(t, x, u, params):
    """:func:`derivative_into` with ``params = (system, workspace)``, the form the integrators call."""
    system, work = borrowed(params)  # the caller holds params until we return: no reference counting of its views
    return derivative_into(t, x, u, system, work)
