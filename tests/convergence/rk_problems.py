"""Test problems with known solutions for the Runge-Kutta drivers, and a textbook reference stepper.

Two parameter layouts keep the number of compiled driver specialisations small: linear problems take
``(A, B, K)`` (state matrix, input matrix, feedback gain), nonlinear ones a 1-D array of constants.
"""

import numpy as np
from numba import njit
from scipy.linalg import expm


@njit(cache=True)
def linear_plant(t, x, u, p):
    """``x' = A x + B u``."""
    A, B, _ = p
    return A @ x + B @ u


@njit(cache=True)
def zero_input(t, x, p):
    """``u = 0`` with as many inputs as ``B`` has columns."""
    return np.zeros(p[1].shape[1])


@njit(cache=True)
def state_feedback(t, x, p):
    """``u = -K x``."""
    return -(p[2] @ x)


@njit(cache=True)
def sine_input(t, x, p):
    """``u = sin(t)`` on every input (a time-dependent controller)."""
    return np.full(p[1].shape[1], np.sin(t))


@njit(cache=True)
def no_input(t, x, p):
    """An empty input vector, for plants without control."""
    return np.zeros(0)


@njit(cache=True)
def quadratic_decay(t, x, u, p):
    """``x' = -x^2``: ``x(t) = x0 / (1 + x0 t)``."""
    return -(x * x)


@njit(cache=True)
def quadratic_growth(t, x, u, p):
    """``x' = x^2``: ``x(t) = x0 / (1 - x0 t)``, singular at ``t = 1 / x0``."""
    return x * x


@njit(cache=True)
def cosine_growth(t, x, u, p):
    """``x' = cos(t) x``: ``x(t) = x0 exp(sin t)`` (non-autonomous, exercises the stage nodes)."""
    return np.cos(t) * x


@njit(cache=True)
def pendulum(t, x, u, p):
    """Damped pendulum, ``x = (angle rad, rate rad/s)``, ``p = (g / L 1/s^2, damping 1/s)``."""
    return np.array([x[1], -p[0] * np.sin(x[0]) - p[1] * x[1]])


@njit(cache=True)
def van_der_pol(t, x, u, p):
    """Van der Pol oscillator with ``p[0] = mu``."""
    return np.array([x[1], p[0] * (1.0 - x[0] * x[0]) * x[1] - x[0]])


@njit(cache=True)
def stiff_relaxation(t, x, u, p):
    """``x' = -p[0] (x - cos t)``: stiff for large ``p[0]`` (explicit steps limited by stability)."""
    return -p[0] * (x - np.cos(t))


@njit(cache=True)
def domain_limited(t, x, u, p):
    """``x' = 1`` for ``x <= 1`` and nan beyond (a plant evaluated outside its domain)."""
    return 1.0 + 0.0 * np.sqrt(1.0 - x)


# A damped oscillator with one input: lightly damped, non-normal, with complex eigenvalues.
OSC_A = np.array([[0.0, 1.0], [-4.0, -0.4]])
OSC_B = np.array([[0.0], [1.0]])
OSC_K = np.array([[3.0, 1.5]])
OSC_X0 = np.array([1.0, -0.5])


def linear_exact(A, x0, t):
    """``expm(A t) x0``."""
    return expm(A * t) @ x0


def zoh_discrete_closed_loop(A, B, K, Ts, x0, n_samples):
    """States at ``t_k = k Ts`` of ``x' = A x + B u``, ``u = -K x(t_k)`` held: exact by the matrix exponential.

    ``expm([[A, B], [0, 0]] Ts) = [[Phi, Gamma], [0, I]]`` with ``Phi = e^{A Ts}`` and
    ``Gamma = int_0^Ts e^{A s} ds B`` (Van Loan 1978), so ``x_{k+1} = (Phi - Gamma K) x_k``.
    """
    n, m = B.shape
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = B
    E = expm(M * Ts)
    step = E[:n, :n] - E[:n, n:] @ K
    xs = [np.asarray(x0, dtype=float)]
    for _ in range(n_samples):
        xs.append(step @ xs[-1])
    return np.array(xs)


def textbook_rk(plant, controller, params, x0, t0, h, n_steps, tableau, steps_per_sample=0):
    """Plain explicit Runge-Kutta from the Butcher formulas, evaluating every stage afresh (no FSAL reuse).

    Continuous control (``steps_per_sample = 0``) evaluates the controller at every stage; otherwise it is
    evaluated at every ``steps_per_sample``-th step and held.  Returns the states at every step.
    """
    a, b, _, c = tableau.arrays()
    s = len(c)
    x = np.array(x0, dtype=float)
    xs = [x.copy()]
    u_held = None
    for i in range(n_steps):
        t = t0 + i * h
        if steps_per_sample and i % steps_per_sample == 0:
            u_held = controller(t, x, params)
        k = np.zeros((s, x.size))
        for stage in range(s):
            xs_stage = x + h * (a[stage, :stage] @ k[:stage])
            ts = t + c[stage] * h
            u = u_held if steps_per_sample else controller(ts, xs_stage, params)
            k[stage] = plant(ts, xs_stage, u, params)
        x = x + h * (b @ k)
        xs.append(x.copy())
    return np.array(xs)


def loglog_slope(h, err):
    """Least-squares slope of ``log(err)`` against ``log(h)``."""
    return np.polyfit(np.log(h), np.log(err), 1)[0]
