"""Closed-loop tracking of the paper's motion on the default model (issue: simulator, "What it must show").

The thresholds are the issue's acceptance criteria.  The zero-order-hold criteria are not met yet: holding the
muscle forces over a sample period gives axial-rotation torque errors that the arm's small inertia about its
shaft (0.006 kg m^2) turns into degrees of error (7.9 deg with Ts = 0.01 s, lambda = 10/s); those tests are
strict expected failures that document the gap and will flag when it is closed.
"""

import numpy as np
import pytest

from glenosim.simulate import Settings, simulate


def max_error_deg(result):
    return np.degrees(np.abs(result.tracking_error).max(axis=0))


@pytest.mark.parametrize("step", [0.01, 0.1])
def test_ff_fb_continuous_tracks_within_a_tenth_of_a_degree(step):
    result = simulate("default", None, Settings(controller="ff+fb", step=step))
    assert result.status in ("ok", "reserves_used"), result.message
    assert result.time[-1] == pytest.approx(7.2)
    assert np.all(max_error_deg(result) < 0.1), max_error_deg(result)


@pytest.mark.xfail(strict=True, reason="held muscle forces: axial-rotation error 7.9 deg at Ts = 0.01 s (gap)")
def test_ff_fb_zero_order_hold_at_10_ms():
    result = simulate("default", None, Settings(controller="ff+fb", step=0.01, mode="zoh", sample_period=0.01))
    assert result.status in ("ok", "reserves_used"), result.message
    assert np.all(max_error_deg(result) < 0.5), max_error_deg(result)


@pytest.mark.xfail(strict=True, reason="held muscle forces: 81-225 deg errors at Ts = 0.1 s for lambda 1-4/s (gap)")
def test_ff_fb_zero_order_hold_at_100_ms_stays_stable():
    result = simulate("default", None, Settings(controller="ff+fb", step=0.01, mode="zoh", sample_period=0.1,
                                                gain=2.0))
    assert result.status in ("ok", "reserves_used"), result.message
    assert np.all(max_error_deg(result) < 5.0), max_error_deg(result)


def test_feedforward_alone_drifts_far_more_than_with_feedback():
    """Open loop, integration errors grow exponentially (the raised arm is unstable under constant forces)."""
    ff = simulate("default", None, Settings(controller="ff", step=0.01, duration=2.5))
    fb = simulate("default", None, Settings(controller="ff+fb", step=0.01, duration=2.5))
    assert max_error_deg(ff).max() > 100 * max_error_deg(fb).max()
