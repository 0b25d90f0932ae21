"""Divergence returns a status and the partial result (never an exception); bad input raises InputError."""

import numpy as np
import pytest
from numba import njit
from rk_problems import (
    OSC_A,
    OSC_B,
    OSC_K,
    OSC_X0,
    domain_limited,
    linear_plant,
    no_input,
    quadratic_growth,
    state_feedback,
    van_der_pol,
)

from glenosim.errors import InputError
from glenosim.integrate import DOPRI54, RKF45, Status, integrate_adaptive, integrate_fixed

PARAMS = (OSC_A, OSC_B, OSC_K)
NO_PARAMS = np.zeros(1)


@pytest.mark.parametrize("tableau", [RKF45, DOPRI54], ids=lambda t: t.name)
def test_fixed_step_blow_up_stops_at_the_bound(tableau):
    # x' = x^2, x(0) = 1: x = 1 / (1 - t) leaves |x| <= 1e3 at t = 0.999 (the numerical solution within a step
    # or two of that).
    h = 1e-4
    result = integrate_fixed(
        quadratic_growth, no_input, NO_PARAMS, [1.0], (0.0, 2.0), h, tableau=tableau, state_limit=1e3,
        state_names=["growth"],
    )
    assert result.status == Status.OUT_OF_BOUNDS
    assert result.fault_index == 0 and "growth" in result.message
    assert 0.999 - 2 * h < result.t_reached < 0.999 + 1e-12
    assert result.t.size == round(result.t_reached / h) + 1
    np.testing.assert_allclose(result.t[-1], result.t_reached)
    np.testing.assert_array_equal(result.x[-1], result.x_reached)
    assert abs(result.x_reached[0]) <= 1e3
    early = result.t <= 0.9
    np.testing.assert_allclose(result.x[early, 0], 1.0 / (1.0 - result.t[early]), rtol=1e-8)
    assert result.counters.steps == result.t.size  # the failed step was taken


def test_fixed_step_overflow_is_non_finite():
    result = integrate_fixed(quadratic_growth, no_input, NO_PARAMS, [1.0], (0.0, 2.0), 0.01)
    assert result.status == Status.NON_FINITE
    assert np.all(np.isfinite(result.x)) and 0.9 < result.t_reached < 1.1


def test_plant_outside_its_domain_stops_a_fixed_step_run():
    # x' = 1 while x <= 1, nan beyond: from x = 0 with h = 0.3 the step from x = 0.9 evaluates x > 1.
    result = integrate_fixed(domain_limited, no_input, NO_PARAMS, [0.0], (0.0, 3.0), 0.3)
    assert result.status == Status.NON_FINITE
    np.testing.assert_allclose(result.t, [0.0, 0.3, 0.6, 0.9])
    np.testing.assert_allclose(result.x_reached, [0.9])


def test_adaptive_blow_up_without_bounds_ends_with_step_too_small():
    result = integrate_adaptive(quadratic_growth, no_input, NO_PARAMS, [1.0], (0.0, 2.0), rtol=1e-6)
    assert result.status == Status.STEP_TOO_SMALL
    # The numerical solution's singularity is within the tolerance's reach of t = 1.
    assert abs(result.t_reached - 1.0) < 1e-5 and result.x_reached[0] > 1e10
    assert result.t.size == 1  # only t0 of the default outputs (t0, t_end) was reached


def test_adaptive_blow_up_with_bounds_stops_at_the_bound():
    times = np.linspace(0.0, 2.0, 21)
    result = integrate_adaptive(
        quadratic_growth, no_input, NO_PARAMS, [1.0], (0.0, 2.0), rtol=1e-8, t_eval=times, state_limit=1e4
    )
    assert result.status == Status.OUT_OF_BOUNDS
    assert 0.999 < result.t_reached < 0.9999
    np.testing.assert_array_equal(result.t, times[times < 1.0])
    np.testing.assert_allclose(result.x[:, 0], 1.0 / (1.0 - result.t), rtol=1e-6)


def test_adaptive_plant_outside_its_domain():
    at_start = integrate_adaptive(domain_limited, no_input, NO_PARAMS, [2.0], (0.0, 1.0))
    assert at_start.status == Status.NON_FINITE_DERIVATIVE
    assert at_start.t_reached == 0.0 and at_start.t.size == 1
    approach = integrate_adaptive(domain_limited, no_input, NO_PARAMS, [0.0], (0.0, 3.0))
    assert approach.status == Status.STEP_TOO_SMALL
    assert approach.counters.rejected_steps > 0
    assert abs(approach.t_reached - 1.0) < 1e-6 and 1.0 - 1e-6 < approach.x_reached[0] <= 1.0


def test_adaptive_max_steps():
    result = integrate_adaptive(van_der_pol, no_input, np.array([1.0]), [2.0, 0.0], (0.0, 10.0), max_steps=5)
    assert result.status == Status.MAX_STEPS
    assert result.counters.steps == 5 and 0.0 < result.t_reached < 10.0


def _python_plant(t, x, u, p):
    return x


@njit(cache=True)
def _wrong_size_plant(t, x, u, p):
    return np.zeros(x.size + 1)


@njit(cache=True)
def _strided_controller(t, x, p):
    return np.zeros(4)[::2]


FIXED = dict(plant=linear_plant, controller=state_feedback, params=PARAMS, x0=OSC_X0, t_span=(0.0, 1.0), h=0.1)


@pytest.mark.parametrize(
    "changes, where",
    [
        (dict(plant=_python_plant), "plant"),
        (dict(controller=lambda t, x, p: x), "controller"),
        (dict(plant=_wrong_size_plant), r"plant\(t0, x0, u0, params\)"),
        (dict(controller=_strided_controller), r"controller\(t0, x0, params\)"),
        (dict(x0=[1.0, np.nan]), "x0"),
        (dict(t_span=(1.0, 0.0)), "t_span"),
        (dict(h=0.0), "h"),
        (dict(h=0.3), r"t_span\[1\]"),
        (dict(t_eval=[0.0, 0.15]), r"t_eval\[1\]"),
        (dict(t_eval=[0.5, 0.2]), "t_eval"),
        (dict(t_eval=[0.0, 1.5]), "t_eval"),
        (dict(sample_period=0.25), "sample_period"),
        (dict(state_limit=[1.0, 2.0, 3.0]), "state_limit"),
        (dict(state_limit=0.0), "state_limit"),
        (dict(state_names=["only one"]), "state_names"),
    ],
)
def test_fixed_step_bad_input(changes, where):
    kwargs = {**FIXED, **changes}
    with pytest.raises(InputError, match=f"^{where}: expected"):
        integrate_fixed(**kwargs)


ADAPTIVE = dict(plant=linear_plant, controller=state_feedback, params=PARAMS, x0=OSC_X0, t_span=(0.0, 1.0))


@pytest.mark.parametrize(
    "changes, where",
    [
        (dict(rtol=0.0), "rtol"),
        (dict(rtol=1e-16), "rtol"),
        (dict(atol=-1.0), "atol"),
        (dict(atol=[1e-6, np.inf]), "atol"),
        (dict(first_step=-0.1), "first_step"),
        (dict(h_min=-1.0), "h_min"),
        (dict(h_max=0.0), "h_max"),
        (dict(max_steps=0), "max_steps"),
        (dict(sample_period=np.nan), "sample_period"),
    ],
)
def test_adaptive_bad_input(changes, where):
    kwargs = {**ADAPTIVE, **changes}
    with pytest.raises(InputError, match=f"^{where}: expected"):
        integrate_adaptive(**kwargs)
