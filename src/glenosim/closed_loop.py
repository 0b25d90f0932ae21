"""The plant: the arm's state derivative under the controller's muscle forces.

``plant(t, x, u, sys)`` with ``x = (q, qd)`` and ``u`` the control vector (:func:`glenosim.system.control_layout`).
With ``sys.feedforward_in_plant`` (zero-order hold of the feedback only) the feedforward part of ``u`` is
replaced by the feedforward at the stage time ``t`` (it depends on time only, a schedule known in advance), and
the total force F_ff(t) + F_fb,held is clipped to the muscles' bounds.
"""

import numpy as np
from numba import njit

from .control.controllers import feedforward
from .state import solve3, state_terms


@njit(cache=True)
def plant(t, x, u, sys):
    """State derivative: qdd = M^-1 (B (F_ff + F_fb) + reserves - C - G)."""
    n = sys.muscles.point_body.shape[0]
    q = x[:3].copy()
    qd = x[3:].copy()
    B, M, C, G, _, _, _, _, _, _, _, _ = state_terms(sys, q, qd)
    if sys.feedforward_in_plant:
        force_ff = np.empty(n)
        reserve_ff = np.empty(3)
        feedforward(t, sys, force_ff, reserve_ff)
        force = np.minimum(np.maximum(force_ff + u[n:2 * n], sys.force_min), sys.force_max)
        tau = B @ force + reserve_ff + u[2 * n + 3:2 * n + 6]
    else:
        force = u[:n] + u[n:2 * n]
        tau = B @ force + u[2 * n:2 * n + 3] + u[2 * n + 3:2 * n + 6]
    xdot = np.empty(6)
    xdot[:3] = qd
    xdot[3:] = solve3(M, tau - C - G)
    return xdot
