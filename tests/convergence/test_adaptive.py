"""Adaptive runs: tolerances met against a tight DOP853 reference, agreement with scipy's RK45, rejections.

Error-per-step control bounds each step's local error estimate by the tolerance.  Dormand-Prince propagates
its 5th-order solution, whose error is far below the (4th-order) estimate, so its global error stays within a
small multiple of the tolerance and scales like ``tol**1`` (tolerance proportionality).  Fehlberg 4(5) in its
classic form propagates the 4th-order solution that the estimate measures, so local errors of about ``tol``
add up over the steps: the global error is bounded by ``n_steps * tol`` and scales like ``tol**(4/5)``
(steps ``~ tol**(-1/5)``).  Errors are scaled per component by ``atol + rtol |x_ref|``.
"""

import numpy as np
import pytest
from rk_problems import (
    OSC_A,
    OSC_B,
    OSC_K,
    OSC_X0,
    linear_plant,
    no_input,
    pendulum,
    sine_input,
    state_feedback,
    stiff_relaxation,
    van_der_pol,
)
from scipy.integrate import solve_ivp

from glenosim.integrate import DOPRI54, RKF45, integrate_adaptive

TOLERANCES = np.array([1e-6, 1e-7, 1e-8, 1e-9, 1e-10])
DOPRI_ERROR_MULTIPLE = 10.0
PROPORTIONALITY_TOLERANCE = 0.15

# name: (plant, controller, params, x0, end time s)
PROBLEMS = {
    "pendulum": (pendulum, no_input, np.array([4.0, 0.1]), np.array([1.5, 0.0]), 5.0),
    "van der Pol mu=1": (van_der_pol, no_input, np.array([1.0]), np.array([2.0, 0.0]), 10.0),
    "state feedback": (linear_plant, state_feedback, (OSC_A, OSC_B, OSC_K), OSC_X0, 5.0),
    "time-dependent input": (linear_plant, sine_input, (OSC_A, OSC_B, OSC_K), OSC_X0, 10.0),
}


def _reference(plant, controller, params, x0, times):
    sol = solve_ivp(
        lambda t, x: plant(t, x, controller(t, x, params), params),
        (times[0], times[-1]),
        x0,
        method="DOP853",
        rtol=1e-13,
        atol=1e-13,
        t_eval=times,
    )
    assert sol.success
    return sol.y.T


def _tolerance_sweep(problem, tableau):
    plant, controller, params, x0, t_end = PROBLEMS[problem]
    times = np.linspace(0.0, t_end, 21)
    reference = _reference(plant, controller, params, x0, times)
    scaled, absolute, steps = [], [], []
    for tol in TOLERANCES:
        result = integrate_adaptive(
            plant, controller, params, x0, (0.0, t_end), tableau=tableau, rtol=tol, atol=tol, t_eval=times
        )
        assert result.status == 0, result.message
        np.testing.assert_array_equal(result.t, times)
        error = np.abs(result.x - reference)
        scaled.append(np.max(error / (tol + tol * np.abs(reference))))
        absolute.append(np.max(error))
        steps.append(result.counters.steps)
    print(f"{problem}, {tableau.name}: error / tol {np.round(scaled, 2)}, steps {steps}")
    return np.array(scaled), np.array(absolute), np.array(steps)


@pytest.mark.parametrize("problem", PROBLEMS)
def test_dormand_prince_meets_tolerance(problem):
    scaled, absolute, _ = _tolerance_sweep(problem, DOPRI54)
    assert np.all(scaled <= DOPRI_ERROR_MULTIPLE)
    exponent = np.polyfit(np.log(TOLERANCES), np.log(absolute), 1)[0]
    assert abs(exponent - 1.0) <= PROPORTIONALITY_TOLERANCE


@pytest.mark.parametrize("problem", PROBLEMS)
def test_fehlberg_meets_error_per_step_bound(problem):
    scaled, absolute, steps = _tolerance_sweep(problem, RKF45)
    assert np.all(scaled <= steps)
    exponent = np.polyfit(np.log(TOLERANCES), np.log(absolute), 1)[0]
    assert abs(exponent - 0.8) <= PROPORTIONALITY_TOLERANCE


@pytest.mark.parametrize("first_step", [1e-3, None])
@pytest.mark.parametrize("tol", [1e-4, 1e-7, 1e-10])
def test_step_sequence_matches_scipy_rk45(tol, first_step):
    # scipy's RK45 is Dormand-Prince 5(4) with the same error norm, factor rule and starting-step heuristic:
    # with no output clipping (outputs only at the ends) the accepted steps and evaluations must coincide.
    params = np.array([5.0])
    x0 = np.array([2.0, 0.0])
    result = integrate_adaptive(
        van_der_pol, no_input, params, x0, (0.0, 10.0), rtol=tol, atol=tol * 1e-2, first_step=first_step
    )
    sol = solve_ivp(
        lambda t, x: van_der_pol(t, x, np.zeros(0), params),
        (0.0, 10.0),
        x0,
        method="RK45",
        rtol=tol,
        atol=tol * 1e-2,
        first_step=first_step,
    )
    assert result.counters.steps == sol.t.size - 1
    assert result.counters.rhs_calls == sol.nfev
    assert result.counters.rejected_steps > 0
    np.testing.assert_allclose(result.x[-1], sol.y[:, -1], rtol=1e-11, atol=1e-13)


@pytest.mark.parametrize("tableau", [DOPRI54, RKF45], ids=lambda t: t.name)
def test_rejections_are_counted_on_a_stiff_problem(tableau):
    # x' = -1000 (x - cos t): stability, not accuracy, limits explicit steps, so the controller keeps
    # probing longer steps that fail.  Each attempt costs n_stages - 1 evaluations beyond the first stage,
    # which FSAL reuses and a non-FSAL pair re-evaluates once per accepted state (not after the last one);
    # the start costs f(t0) plus one evaluation for the starting-step heuristic.  The controller runs at
    # every evaluation, and once more for the input reported at the end unless FSAL already has it.
    lam, rtol, atol, t_end = 1000.0, 1e-3, 1e-9, 2.0
    result = integrate_adaptive(
        stiff_relaxation, no_input, np.array([lam]), np.array([0.0]), (0.0, t_end), tableau=tableau,
        rtol=rtol, atol=atol,
    )
    assert result.status == 0, result.message
    c = result.counters
    assert c.rejected_steps > 10
    attempts = c.steps + c.rejected_steps
    per_step_first_stage = 0 if tableau.fsal else c.steps - 1
    assert c.rhs_calls == 2 + (tableau.n_stages - 1) * attempts + per_step_first_stage
    assert c.controller_calls == c.rhs_calls + (0 if tableau.fsal else 1)
    # Exact: x = (lam^2 cos t + lam sin t) / (lam^2 + 1) - lam^2 / (lam^2 + 1) e^{-lam t}.
    exact = (lam**2 * np.cos(t_end) + lam * np.sin(t_end) - lam**2 * np.exp(-lam * t_end)) / (lam**2 + 1.0)
    assert abs(result.x[-1, 0] - exact) <= DOPRI_ERROR_MULTIPLE * (atol + rtol * abs(exact))


def test_h_max_and_first_step_are_honoured():
    params = np.array([1.0])
    x0 = np.array([2.0, 0.0])
    free = integrate_adaptive(van_der_pol, no_input, params, x0, (0.0, 10.0), rtol=1e-6)
    capped = integrate_adaptive(van_der_pol, no_input, params, x0, (0.0, 10.0), rtol=1e-6, h_max=0.01)
    assert capped.counters.steps >= 1000 > free.counters.steps
    one_step = integrate_adaptive(
        van_der_pol, no_input, params, x0, (0.0, 1e-3), rtol=1e-3, first_step=1.0, atol=1e-3
    )
    assert one_step.counters.steps == 1 and one_step.counters.rejected_steps == 0
