"""Fixed-step convergence order of the propagated and the embedded solutions of both pairs.

The error is the largest deviation from the exact (or tightly computed) solution at 11 common output times.
Step counts are chosen per problem in the asymptotic range and well above the accuracy floor of the
reference; the log-log slope must be within 0.3 of the documented order.  Swapping a pair's weights
propagates its embedded solution, so ``RKF54`` (Fehlberg's 5th-order weights) and ``DOPRI54.swapped()``
(Dormand-Prince's 4th-order weights) test the orders of the embedded estimates.
"""

import numpy as np
import pytest
from numba import njit
from rk_problems import (
    OSC_A,
    OSC_B,
    OSC_K,
    OSC_X0,
    cosine_growth,
    linear_exact,
    linear_plant,
    loglog_slope,
    no_input,
    pendulum,
    sine_input,
    state_feedback,
    zero_input,
)
from scipy.integrate import solve_ivp

from glenosim.integrate import DOPRI54, RKF45, RKF54, integrate_fixed

TABLEAUS = [RKF45, RKF54, DOPRI54, DOPRI54.swapped()]
SLOPE_TOLERANCE = 0.3
N_OUTPUTS = 11


@njit(cache=True)
def logistic(t, x, u, p):
    """``x' = x (1 - x)``: ``x(t) = 1 / (1 + (1/x0 - 1) e^{-t})``."""
    return x * (1.0 - x)


def _pendulum_reference(times):
    params = np.array([4.0, 0.1])
    sol = solve_ivp(
        lambda t, x: pendulum(t, x, np.zeros(0), params),
        (times[0], times[-1]),
        np.array([1.5, 0.0]),
        method="DOP853",
        rtol=1e-13,
        atol=1e-13,
        t_eval=times,
    )
    return sol.y.T


def _sine_exact(times, x0=0.3):
    # x' = -x + sin t  =>  x = (x0 + 1/2) e^{-t} + (sin t - cos t) / 2
    return ((x0 + 0.5) * np.exp(-times) + 0.5 * (np.sin(times) - np.cos(times)))[:, None]


# name: (plant, controller, params, x0, end time s, reference(times), step counts, smallest credible error)
PROBLEMS = {
    "linear oscillator": (
        linear_plant,
        zero_input,
        (OSC_A, OSC_B, OSC_K),
        OSC_X0,
        4.0,
        lambda ts: np.array([linear_exact(OSC_A, OSC_X0, t) for t in ts]),
        [40, 80, 160, 320, 640],
        1e-13,
    ),
    "continuous state feedback": (
        linear_plant,
        state_feedback,
        (OSC_A, OSC_B, OSC_K),
        OSC_X0,
        4.0,
        lambda ts: np.array([linear_exact(OSC_A - OSC_B @ OSC_K, OSC_X0, t) for t in ts]),
        [40, 80, 160, 320, 640],
        1e-13,
    ),
    "time-dependent controller": (
        linear_plant,
        sine_input,
        (np.array([[-1.0]]), np.array([[1.0]]), np.zeros((1, 1))),
        np.array([0.3]),
        6.0,
        _sine_exact,
        [20, 40, 80, 160, 320],
        1e-14,
    ),
    "non-autonomous plant": (
        cosine_growth,
        no_input,
        np.zeros(1),
        np.array([0.5]),
        6.0,
        lambda ts: 0.5 * np.exp(np.sin(ts))[:, None],
        [40, 80, 160, 320],
        1e-14,
    ),
    "logistic": (
        logistic,
        no_input,
        np.zeros(1),
        np.array([0.1]),
        10.0,
        lambda ts: (1.0 / (1.0 + 9.0 * np.exp(-ts)))[:, None],
        [20, 40, 80, 160, 320],
        1e-13,
    ),
    "pendulum vs DOP853": (
        pendulum,
        no_input,
        np.array([4.0, 0.1]),
        np.array([1.5, 0.0]),
        4.0,
        _pendulum_reference,
        [40, 80, 160, 320],
        1e-11,
    ),
}


@pytest.mark.parametrize("tableau", TABLEAUS, ids=lambda t: t.name)
@pytest.mark.parametrize("problem", PROBLEMS)
def test_fixed_step_order(problem, tableau):
    plant, controller, params, x0, t_end, reference, step_counts, error_floor = PROBLEMS[problem]
    times = np.linspace(0.0, t_end, N_OUTPUTS)
    exact = reference(times)
    steps = np.array(step_counts)
    h = t_end / steps
    errors = []
    for hi in h:
        result = integrate_fixed(plant, controller, params, x0, (0.0, t_end), hi, tableau=tableau, t_eval=times)
        assert result.status == 0, result.message
        np.testing.assert_allclose(result.t, times, rtol=0, atol=1e-12)
        errors.append(np.max(np.abs(result.x - exact)))
    errors = np.array(errors)
    slope = loglog_slope(h, errors)
    print(f"{problem}, {tableau.name}: errors {errors}, slope {slope:.3f}")
    assert errors.min() > error_floor, "finest step reaches the reference's accuracy floor"
    assert abs(slope - tableau.order) <= SLOPE_TOLERANCE


@pytest.mark.parametrize("tableau", [RKF45, DOPRI54], ids=lambda t: t.name)
def test_counters_of_a_fixed_step_run(tableau):
    # Per step: RKF45 its first five stages (its sixth feeds only the error estimate, which a fixed step does not
    # use); DOPRI54, FSAL, its seven less the one the previous step ended with.
    n_steps = 50
    result = integrate_fixed(
        linear_plant, zero_input, (OSC_A, OSC_B, OSC_K), OSC_X0, (0.0, 1.0), 1.0 / n_steps, tableau=tableau
    )
    expected_rhs = 1 + 6 * n_steps if tableau is DOPRI54 else 5 * n_steps
    assert result.counters.steps == n_steps
    assert result.counters.rejected_steps == 0
    assert result.counters.rhs_calls == expected_rhs
    assert result.t.shape == (n_steps + 1,) and result.x.shape == (n_steps + 1, 2)
    assert result.u.shape == (n_steps + 1, 1)


def test_rkf45_fixed_step_equals_the_six_stage_method():
    """Skipping RKF45's sixth stage changes no number: a plain six-stage loop over the whole tableau (here, in
    numpy) gives the same states to rounding."""
    n_steps = 40
    h = 1.0 / n_steps
    a, b, _, c = RKF45.arrays()
    x = OSC_X0.copy()
    expected = [x]
    for _ in range(n_steps):
        K = np.zeros((6, 2))
        for s in range(6):
            K[s] = OSC_A @ (x + h * a[s, :s] @ K[:s])
        x = x + h * b @ K
        expected.append(x)
    result = integrate_fixed(linear_plant, zero_input, (OSC_A, OSC_B, OSC_K), OSC_X0, (0.0, 1.0), h, tableau=RKF45)
    np.testing.assert_allclose(result.x, np.array(expected), rtol=1e-14, atol=1e-15)

