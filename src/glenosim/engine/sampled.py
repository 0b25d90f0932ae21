"""Sampled-data feedback designed for the sample period: time-varying discrete LQR along the desired motion.

A held PD correction (the paper's Eq. 7 evaluated once per sample) cannot stabilise the arm when the sample
period is long compared with the open loop's error growth (rates of 2-17/s along the paper's motion with the
default arm: a factor e^(sigma Ts) = 1.2-5.5 per 0.1 s sample).  This law accounts for it.  With the
feedforward evaluated at every stage (``hold="feedback"``) the error x - x_d obeys, to first order,

    e' = A(t) e + [0; M(t)^-1] dtau,    A = d(xdot)/dx along the desired motion, feedforward forces frozen,

and a generalized torque correction dtau held over each sample period Ts gives e_{k+1} = Phi_k e_k + Gam_k
dtau_k (exact discretization by the matrix exponential).  The gains K_k minimise
sum_k (e_k^T Q e_k + dtau_k^T R dtau_k) over the motion (backward Riccati recursion), and at each sample instant
the load-sharing QP turns dtau_k = -K_k e_k into feedback muscle forces with F_ff + F_fb inside the bounds.
Q weighs angle errors of :data:`ANGLE_SCALE` and rate errors of :data:`RATE_SCALE` like torques of
:data:`TORQUE_SCALE`.
"""

import numpy as np
from numba import njit
from scipy.linalg import expm

from glenosim.control.qp import solve_load_sharing
from glenosim.dynamics.forward import state_terms
from glenosim.engine.controller import feedforward
from glenosim.engine.plant import plant
from glenosim.engine.system import control_layout, control_size

ANGLE_SCALE = np.radians(0.1)  # rad
RATE_SCALE = np.radians(1.0)  # rad/s
TORQUE_SCALE = 1.0  # N m
JACOBIAN_STEP = 1e-6  # rad, rad/s: central differences of the plant


def linearization(system, work, reference, t: float, period: float):
    """(Phi, Gam): the error dynamics about the desired state at t (s), discretized over ``period`` (s)."""
    n = system.weights.shape[0]
    q, qd, _ = reference(t)
    x = np.concatenate([q, qd])
    u = np.zeros(control_size(n))
    A = np.empty((6, 6))
    for i in range(6):
        dx = np.zeros(6)
        dx[i] = JACOBIAN_STEP
        A[:, i] = (plant(t, x + dx, u, (system, work)) - plant(t, x - dx, u, (system, work))) / (2 * JACOBIAN_STEP)
    M = state_terms(system, q.copy(), qd.copy())[0].M  # not symmetric in the driven formulation: inverted as is
    augmented = np.zeros((9, 9))
    augmented[:6, :6] = A
    augmented[3:6, 6:] = np.linalg.inv(M)
    E = expm(augmented * period)
    return E[:6, :6], E[:6, 6:]


def design_gains(system, work, reference, period: float, duration: float) -> np.ndarray:
    """Feedback gains K_k (n_samples, 3, 6) for the sample instants k * period up to ``duration``."""
    n_samples = int(np.ceil(duration / period - 1e-9)) + 1
    Q = np.diag([1.0 / ANGLE_SCALE**2] * 3 + [1.0 / RATE_SCALE**2] * 3)
    R = np.eye(3) / TORQUE_SCALE**2
    P = Q.copy()
    gains = np.empty((n_samples, 3, 6))
    for k in range(n_samples - 1, -1, -1):
        Phi, Gam = linearization(system, work, reference, min(k * period, duration), period)
        K = np.linalg.solve(R + Gam.T @ P @ Gam, Gam.T @ P @ Phi)
        P = Q + Phi.T @ P @ (Phi - Gam @ K)
        P = 0.5 * (P + P.T)
        gains[k] = K
    return gains


def sample_control(system, work, reference, gains, k: int, t: float, x) -> np.ndarray:
    """The control vector held from sample instant t (s): feedback forces for dtau = -K_k (x - x_d)."""
    n = system.weights.shape[0]
    q_d, qd_d, _ = reference(t)
    error = x - np.concatenate([q_d, qd_d])
    dtau = -gains[k] @ error
    force_ff, reserve_ff = np.empty(n), np.empty(3)
    status_ff, fail_d = feedforward(t, system, work, force_ff, reserve_ff)
    B = state_terms(system, x[:3].copy(), x[3:].copy())[0].B
    force_fb, reserve_fb, lam = np.empty(n), np.empty(3), np.zeros(3)
    status_fb, _ = solve_load_sharing(B, dtau, system.weights, system.force_min - force_ff,
                                      system.force_max - force_ff, system.reserve_weight, lam, force_fb, reserve_fb)
    u = np.zeros(control_size(n))
    layout = control_layout(n)
    for name, value in (("force_ff", force_ff), ("force_fb", force_fb), ("reserve_ff", reserve_ff),
                        ("reserve_fb", reserve_fb), ("qp_status_ff", status_ff), ("qp_status_fb", status_fb),
                        ("wrap_failures", fail_d)):
        u[layout[name]] = value
    return u


@njit(cache=True)
def held_plant(t, x, u, params):
    """The plant with params ``((system, workspace), u_held)``."""
    return plant(t, x, u, params[0])


@njit(cache=True)
def held_controller(t, x, params):
    """The control held over a sample period: params ``((system, workspace), u_held)``."""
    return params[1].copy()
