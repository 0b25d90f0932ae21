"""One explicit Runge-Kutta step, generic over a plant and a controller given as numba functions.

Plant ``f(t, x, u, params) -> xdot`` and controller ``k(t, x, params) -> u``: ``t`` in s, ``x`` the state
(float64, C-contiguous), ``u`` the control input (float64, C-contiguous), ``xdot`` in state units per s.
With continuous control the controller is evaluated at every stage; with a held (zero-order-hold) input the
stages all use the same ``u``.

The stage matrix ``K`` (``n_stages x n_state``) and the stage state buffer are owned by the caller and reused.
"""

import numpy as np
from numba import njit

FAULT_NONE = 0
FAULT_NON_FINITE = 1
FAULT_OUT_OF_BOUNDS = 2


@njit(cache=True)
def stage_state(x, h, a, K, stage, out):
    """``out = x + h sum_{j < stage} a[stage, j] K[j]``, the state at which stage ``stage`` is evaluated."""
    for i in range(x.shape[0]):
        acc = 0.0
        for j in range(stage):
            if a[stage, j] != 0.0:
                acc += a[stage, j] * K[j, i]
        out[i] = x[i] + h * acc


@njit(cache=True)
def weighted_increment(h, w, K, out):
    """``out = h sum_j w[j] K[j]`` (stages with zero weight skipped, as in :func:`stage_state`)."""
    for i in range(K.shape[1]):
        acc = 0.0
        for j in range(K.shape[0]):
            if w[j] != 0.0:
                acc += w[j] * K[j, i]
        out[i] = h * acc


@njit(cache=True)
def advance(x, h, b, K, out):
    """``out = x + h sum_j b[j] K[j]``, summed in the same order as :func:`stage_state` (FSAL reuse is exact)."""
    for i in range(x.shape[0]):
        acc = 0.0
        for j in range(K.shape[0]):
            if b[j] != 0.0:
                acc += b[j] * K[j, i]
        out[i] = x[i] + h * acc


@njit(cache=True)
def state_fault(x, limit):
    """``(fault, index)``: the first component of ``x`` that is non-finite or has ``|x_i| > limit_i``."""
    for i in range(x.shape[0]):
        if not np.isfinite(x[i]):
            return FAULT_NON_FINITE, i
        if abs(x[i]) > limit[i]:
            return FAULT_OUT_OF_BOUNDS, i
    return FAULT_NONE, -1


@njit(cache=True)
def stage_time(t, c, h, t_next):
    """Time (s) of the stage with node ``c`` of the step ``h`` from ``t`` to ``t_next``: ``t_next`` itself for
    ``c = 1`` (bitwise the time the next step starts from; ``t + h`` may round differently)."""
    return t_next if c == 1.0 else t + c * h


@njit(cache=True)
def store_row(values, out, row):
    """``out[row, :] = values`` for a 1-D ``values``."""
    for i in range(values.shape[0]):
        out[row, i] = values[i]


# The functions below take the plant and controller as arguments.  They are compiled (not cached) as part of
# the cached drivers, which receive plant and controller as first-class function types: caching a function
# specialised on a numba dispatcher argument would add a new cache entry in every process.


@njit
def first_stage(plant, controller, params, t, x, hold, u_now, u_valid, K):
    """Fill ``K[0] = f(t, x, u)``; in continuous mode refresh ``u_now = k(t, x)`` first unless ``u_valid``.

    Returns ``(rhs_calls, controller_calls)``.
    """
    n_ctrl = 0
    if not hold and not u_valid:
        u_now[:] = controller(t, x, params)
        n_ctrl = 1
    store_row(plant(t, x, u_now, params), K, 0)
    return 1, n_ctrl


@njit
def later_stages(plant, controller, params, a, c, t, x, h, t_next, hold, u_now, K, x_stage, u_last):
    """Fill ``K[1:]`` for a step ``h`` (s) from ``(t, x)`` to ``t_next`` given ``K[0]``.

    A stage with ``c = 1`` is evaluated at ``t_next`` (:func:`stage_time`), so that work a controller remembers
    from that time is found there again at the next step.

    ``u_now`` is the held input in hold mode; in continuous mode every stage calls the controller and the
    last stage's input is copied to ``u_last`` (for FSAL reuse).  Returns ``(rhs_calls, controller_calls)``.
    """
    n_stages = a.shape[0]
    n_ctrl = 0
    for s in range(1, n_stages):
        stage_state(x, h, a, K, s, x_stage)
        ts = stage_time(t, c[s], h, t_next)
        if hold:
            store_row(plant(ts, x_stage, u_now, params), K, s)
        else:
            u = controller(ts, x_stage, params)
            n_ctrl += 1
            store_row(plant(ts, x_stage, u, params), K, s)
            if s == n_stages - 1:
                u_last[:] = u
    return n_stages - 1, n_ctrl
