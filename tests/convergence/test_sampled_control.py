"""Zero-order-hold and continuous control against the matrix exponential, and the drivers against a textbook
Runge-Kutta written straight from the Butcher formulas.

Plant ``x' = A x + B u`` with ``u = -K x``.  Held over each sample period ``Ts`` the closed loop is exactly the
discrete system ``x_{k+1} = (Phi - Gamma K) x_k`` (``Phi = e^{A Ts}``, ``Gamma = int_0^Ts e^{A s} ds B``);
evaluated continuously it is ``x' = (A - B K) x``.
"""

import numpy as np
import pytest
from rk_problems import (
    OSC_A,
    OSC_B,
    OSC_K,
    OSC_X0,
    linear_exact,
    linear_plant,
    loglog_slope,
    sine_input,
    state_feedback,
    textbook_rk,
    zoh_discrete_closed_loop,
)

from glenosim.integrate import DOPRI54, RKF45, integrate_adaptive, integrate_fixed

PARAMS = (OSC_A, OSC_B, OSC_K)
TS = 0.1
N_SAMPLES = 30
T_END = TS * N_SAMPLES
SAMPLE_TIMES = TS * np.arange(N_SAMPLES + 1)
SLOPE_TOLERANCE = 0.3


@pytest.fixture(scope="module")
def discrete_exact():
    return zoh_discrete_closed_loop(OSC_A, OSC_B, OSC_K, TS, OSC_X0, N_SAMPLES)


@pytest.mark.parametrize("tableau", [RKF45, DOPRI54], ids=lambda t: t.name)
def test_fixed_step_hold_converges_to_exact_discretization(tableau, discrete_exact):
    steps_per_sample = np.array([1, 2, 4, 8])
    errors = []
    for m in steps_per_sample:
        result = integrate_fixed(
            linear_plant, state_feedback, PARAMS, OSC_X0, (0.0, T_END), TS / m, tableau=tableau,
            t_eval=SAMPLE_TIMES, sample_period=TS,
        )
        assert result.status == 0, result.message
        errors.append(np.max(np.abs(result.x - discrete_exact)))
        # The reported input is the held sample -K x(t_k), computed once per sample instant.
        np.testing.assert_allclose(result.u, -(result.x @ OSC_K.T), rtol=1e-13, atol=1e-15)
        assert result.counters.controller_calls == N_SAMPLES + 1
    errors = np.array(errors)
    print(f"{tableau.name}: hold errors {errors}")
    assert abs(loglog_slope(TS / steps_per_sample, errors) - tableau.order) <= SLOPE_TOLERANCE
    # The errors converge to zero, not to a plateau, and the limit is not the continuous closed loop: holding
    # the input matters at this sample period.
    continuous = np.array([linear_exact(OSC_A - OSC_B @ OSC_K, OSC_X0, t) for t in SAMPLE_TIMES])
    assert np.max(np.abs(continuous - discrete_exact)) > 1e3 * errors[-1]


@pytest.mark.parametrize("tableau", [RKF45, DOPRI54], ids=lambda t: t.name)
def test_input_is_held_between_samples(tableau):
    h = TS / 4
    times = h * np.arange(4 * N_SAMPLES + 1)
    result = integrate_fixed(
        linear_plant, state_feedback, PARAMS, OSC_X0, (0.0, T_END), h, tableau=tableau, t_eval=times,
        sample_period=TS,
    )
    held = result.u.reshape(-1)[:-1].reshape(N_SAMPLES, 4)
    assert np.all(held == held[:, :1])
    assert np.all(np.diff(held[:, 0]) != 0.0)


@pytest.mark.parametrize("tableau", [RKF45, DOPRI54], ids=lambda t: t.name)
@pytest.mark.parametrize("tol", [1e-6, 1e-8, 1e-10])
def test_adaptive_hold_matches_exact_discretization(tableau, tol, discrete_exact):
    t_end = T_END + TS / 2  # ends half-way through a sample period
    result = integrate_adaptive(
        linear_plant, state_feedback, PARAMS, OSC_X0, (0.0, t_end), tableau=tableau, rtol=tol, atol=tol,
        sample_period=TS,
    )
    assert result.status == 0, result.message
    np.testing.assert_allclose(result.t, np.append(SAMPLE_TIMES, t_end), rtol=0, atol=1e-15)
    last = zoh_discrete_closed_loop(OSC_A, OSC_B, OSC_K, TS / 2, discrete_exact[-1], 1)[-1]
    exact = np.vstack([discrete_exact, last])
    scaled = np.abs(result.x - exact) / (tol + tol * np.abs(exact))
    print(f"{tableau.name}, tol {tol}: max error / tol {scaled.max():.3g}, steps {result.counters.steps}")
    assert scaled.max() <= result.counters.steps
    if tableau.fsal:
        assert scaled.max() <= 10.0
    assert result.counters.controller_calls == N_SAMPLES + 1
    assert result.counters.steps >= N_SAMPLES + 1


@pytest.mark.parametrize("tol", [1e-6, 1e-10])
def test_adaptive_continuous_matches_closed_loop(tol):
    result = integrate_adaptive(
        linear_plant, state_feedback, PARAMS, OSC_X0, (0.0, T_END), rtol=tol, atol=tol, t_eval=SAMPLE_TIMES
    )
    exact = np.array([linear_exact(OSC_A - OSC_B @ OSC_K, OSC_X0, t) for t in SAMPLE_TIMES])
    assert np.max(np.abs(result.x - exact) / (tol + tol * np.abs(exact))) <= 10.0
    np.testing.assert_allclose(result.u, -(result.x @ OSC_K.T), rtol=1e-13, atol=1e-15)
    assert result.counters.controller_calls == result.counters.rhs_calls


@pytest.mark.parametrize("tableau", [RKF45, DOPRI54], ids=lambda t: t.name)
@pytest.mark.parametrize(
    "controller, steps_per_sample", [(state_feedback, 0), (state_feedback, 3), (sine_input, 0), (sine_input, 2)]
)
def test_fixed_step_driver_equals_textbook_runge_kutta(tableau, controller, steps_per_sample):
    h, n_steps = 0.05, 60
    expected = textbook_rk(linear_plant, controller, PARAMS, OSC_X0, 0.0, h, n_steps, tableau, steps_per_sample)
    result = integrate_fixed(
        linear_plant, controller, PARAMS, OSC_X0, (0.0, h * n_steps), h, tableau=tableau,
        sample_period=h * steps_per_sample if steps_per_sample else None,
    )
    np.testing.assert_allclose(result.x, expected, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("sample_period", [None, 0.15])
@pytest.mark.parametrize("adaptive", [False, True])
def test_plain_python_driver_equals_compiled(adaptive, sample_period):
    kwargs = dict(sample_period=sample_period, t_eval=[0.0, 0.45, 0.9])
    if adaptive:
        run = lambda use_numba: integrate_adaptive(  # noqa: E731
            linear_plant, sine_input, PARAMS, OSC_X0, (0.0, 0.9), rtol=1e-7, use_numba=use_numba, **kwargs
        )
    else:
        run = lambda use_numba: integrate_fixed(  # noqa: E731
            linear_plant, sine_input, PARAMS, OSC_X0, (0.0, 0.9), 0.05, use_numba=use_numba, **kwargs
        )
    compiled, plain = run(True), run(False)
    np.testing.assert_allclose(plain.x, compiled.x, rtol=1e-14, atol=0)
    np.testing.assert_allclose(plain.u, compiled.u, rtol=1e-14, atol=0)
    assert plain.counters == compiled.counters
