"""Load-sharing QP: analytic cases, closed-form least-norm solution, warm starts, bad input, robustness.

The general-solver cross-checks (qpsolvers) are in ``tests/oracle/test_qp_oracle.py``.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from glenosim.control import qp
from glenosim.control.qp import (
    DEFAULT_RESERVE_WEIGHT,
    MAX_NEWTON_ITERATIONS,
    QP_BAD_INPUT,
    QP_OK,
    QP_RESERVES_USED,
    QP_STATUS_PHRASES,
    RESERVE_STATUSES,
    load_sharing,
    solve_load_sharing,
    stress_squared_weights,
)
from glenosim.errors import InputError

ZERO_LOAD_ROWS = np.zeros(2)


def _one_dof(arms, torque):
    """B and D for muscles acting on the first coordinate only (the other two rows zero, with zero load)."""
    arms = np.asarray(arms, dtype=float)
    B = np.zeros((3, arms.size))
    B[0] = arms
    return B, np.array([torque, 0.0, 0.0])


def _random_problem(rng, n=11):
    """Moment arms up to 5 cm, PCSA in the data set's range, Fmax = 0.33 MPa * PCSA, a reachable load."""
    B = rng.uniform(-0.05, 0.05, (3, n))
    pcsa = rng.uniform(4.5e-4, 5.7e-3, n)
    hi = 0.33e6 * pcsa
    D = B @ (hi * np.clip(rng.uniform(-0.3, 1.3, n), 0.0, 1.0))
    return B, D, stress_squared_weights(pcsa), np.zeros(n), hi


def _least_norm(B, D, weights):
    """Closed form of min sum w F^2 s.t. B F = D: F = W^-1 B^T (B W^-1 B^T)^-1 D, lam = 2 (B W^-1 B^T)^-1 D."""
    BWinv = B / weights
    y = np.linalg.solve(BWinv @ B.T, D)
    return BWinv.T @ y, 2.0 * y


def test_one_muscle_one_dof_within_bounds():
    """One muscle, arm b, torque tau inside its reach: F = tau / b, no reserves, lam = 2 w F / b."""
    b, tau, w, fmax = 0.02, 5.0, 4.0e6, 1000.0
    B, D = _one_dof([b], tau)
    res = load_sharing(B, D, [w], [0.0], [fmax])
    assert res.status == QP_OK and not res.reserves_used
    assert res.forces[0] == pytest.approx(tau / b, rel=1e-13)
    assert np.all(res.reserves == 0.0)
    assert res.multipliers[0] == pytest.approx(2.0 * w * (tau / b) / b, rel=1e-13)


@pytest.mark.parametrize("reserve_weight", [DEFAULT_RESERVE_WEIGHT, 1.0e10])
def test_one_muscle_one_dof_beyond_fmax(reserve_weight):
    """tau / b > Fmax: infeasible.  Reserve QP min w F^2 + R r^2, b F + r = tau, F <= Fmax, solved by hand.

    Without the bound the minimiser is F* = R b tau / (w + R b^2); the bound clips it to Fmax when F* > Fmax.
    """
    b, tau, w, fmax = 0.02, 30.0, 4.0e6, 1000.0
    B, D = _one_dof([b], tau)
    res = load_sharing(B, D, [w], [0.0], [fmax], reserve_weight=reserve_weight)
    force = min(fmax, reserve_weight * b * tau / (w + reserve_weight * b * b))
    assert res.status == QP_RESERVES_USED and res.reserves_used
    assert res.forces[0] == pytest.approx(force, rel=1e-12)
    np.testing.assert_allclose(res.reserves, [tau - b * force, 0.0, 0.0], rtol=1e-12, atol=0.0)


def test_one_muscle_cannot_push():
    """A negative torque needs a pushing muscle: F = 0 and the reserve carries all of it."""
    B, D = _one_dof([0.02], -5.0)
    res = load_sharing(B, D, [4.0e6], [0.0], [1000.0])
    assert res.status == QP_RESERVES_USED
    assert res.forces[0] == 0.0
    np.testing.assert_array_equal(res.reserves, [-5.0, 0.0, 0.0])


def test_two_muscles_one_dof_share_by_arm_over_weight():
    """Two muscles on one DOF, bounds inactive: F_j = (b_j / w_j) tau / sum_k b_k^2 / w_k."""
    arms, weights, tau = np.array([0.015, 0.04]), np.array([2.0e6, 5.0e5]), 12.0
    B, D = _one_dof(arms, tau)
    res = load_sharing(B, D, weights, np.zeros(2), np.full(2, 1.0e4))
    expected = (arms / weights) * tau / np.sum(arms**2 / weights)
    assert res.status == QP_OK
    np.testing.assert_allclose(res.forces, expected, rtol=1e-13)


@pytest.mark.parametrize("seed", range(5))
def test_unbounded_equals_least_norm(seed):
    """Infinite bounds: the QP is the weighted least-norm problem, solved in closed form."""
    rng = np.random.default_rng(seed)
    B, D, weights, _, _ = _random_problem(rng)
    n = weights.size
    res = load_sharing(B, D, weights, np.full(n, -np.inf), np.full(n, np.inf))
    forces, lam = _least_norm(B, D, weights)
    assert res.status == QP_OK
    np.testing.assert_allclose(res.forces, forces, rtol=0.0, atol=1e-9 * np.abs(forces).max())
    np.testing.assert_allclose(res.multipliers, lam, rtol=1e-9)


def test_shifted_bounds_allow_negative_corrections():
    """Feedback QP bounds lo - F_ff < 0 < hi - F_ff: a correction with negative entries, none active."""
    rng = np.random.default_rng(7)
    B, _, weights, _, hi = _random_problem(rng)
    F_ff = 0.5 * hi
    D = 0.05 * rng.standard_normal(3)
    forces, _ = _least_norm(B, D, weights)
    assert np.any(forces < 0.0) and np.all((-F_ff < forces) & (forces < hi - F_ff))
    res = load_sharing(B, D, weights, -F_ff, hi - F_ff)
    assert res.status == QP_OK
    np.testing.assert_allclose(res.forces, forces, rtol=0.0, atol=1e-9 * np.abs(forces).max())


def test_zero_load_zero_forces():
    rng = np.random.default_rng(3)
    B, _, weights, lo, hi = _random_problem(rng)
    res = load_sharing(B, np.zeros(3), weights, lo, hi)
    assert res.status == QP_OK and res.iterations == 0
    assert np.all(res.forces == 0.0) and np.all(res.reserves == 0.0)


def test_unactuated_direction_without_load_is_feasible():
    """A zero row of B with zero load in that row is feasible; that multiplier stays at its start."""
    rng = np.random.default_rng(4)
    B, D, weights, lo, hi = _random_problem(rng)
    B[2] = 0.0
    D = B @ (0.3 * hi)
    res = load_sharing(B, D, weights, lo, hi)
    assert res.status == QP_OK and res.multipliers[2] == 0.0
    np.testing.assert_allclose(B @ res.forces, D, rtol=0.0, atol=1e-11 * np.abs(D).max())


@pytest.mark.parametrize("seed", range(8))
def test_warm_start_gives_the_same_answer(seed):
    """Warm starts from the solution, from another problem's multipliers and from a wild guess agree."""
    rng = np.random.default_rng(seed)
    B, D, weights, lo, hi = _random_problem(rng)
    cold = load_sharing(B, D, weights, lo, hi)
    assert cold.status == QP_OK
    again = load_sharing(B, D, weights, lo, hi, lam0=cold.multipliers)
    assert again.iterations == 0  # lam is returned as one float vector: F(lam) agrees to round-off
    np.testing.assert_allclose(again.forces, cold.forces, rtol=1e-14, atol=0.0)
    other = load_sharing(*_random_problem(rng)).multipliers
    for lam0 in (other, 1.0e12 * rng.standard_normal(3), -cold.multipliers):
        warm = load_sharing(B, D, weights, lo, hi, lam0=lam0)
        assert warm.status == QP_OK
        np.testing.assert_allclose(warm.forces, cold.forces, rtol=0.0, atol=1e-9)


def test_warm_start_with_reserves_gives_the_same_answer():
    rng = np.random.default_rng(11)
    B, D, weights, lo, hi = _random_problem(rng)
    D = 10.0 * D
    cold = load_sharing(B, D, weights, lo, hi)
    assert cold.status == QP_RESERVES_USED
    warm = load_sharing(B, 1.001 * D, weights, lo, hi, lam0=cold.multipliers)
    rewarm = load_sharing(B, D, weights, lo, hi, lam0=warm.multipliers)
    np.testing.assert_allclose(rewarm.forces, cold.forces, rtol=0.0, atol=1e-6)
    np.testing.assert_allclose(rewarm.reserves, cold.reserves, rtol=0.0, atol=1e-9 * np.abs(D).max())


@pytest.mark.parametrize("overload", [1.3, 2.0, 5.0, 20.0])
def test_reserve_phase_solves_the_augmented_kkt_conditions(overload):
    """Loads beyond reach, solved cold: the answer meets the KKT conditions of the reserve-augmented QP.

    Phase 2 starts from the best of phase 1's last multipliers, the separating ray scaled to its maximum and
    phase 1's residual taken as reserves; at these overloads each of the last two is chosen on some
    problems.  KKT: ``F_j = clip(b_j . lam / 2 w_j, lo_j, hi_j)`` (to the round-off of ``b_j . lam``),
    ``lam = 2 R r``, ``B F + r = D``.
    """
    rng = np.random.default_rng(int(10 * overload))
    R = DEFAULT_RESERVE_WEIGHT
    for _ in range(20):
        B, D, weights, lo, hi = _random_problem(rng)
        res = load_sharing(B, overload * D, weights, lo, hi)
        if res.status == QP_OK:
            continue
        assert res.status == QP_RESERVES_USED
        lam = res.multipliers
        np.testing.assert_allclose(lam, 2.0 * R * res.reserves, rtol=1e-6, atol=0.0)
        # b_j . lam in double precision: |lam| ~ 2 R |r| is large, so allow its round-off, 8 eps |b_j| . |lam|
        roundoff = 8.0 * np.finfo(float).eps * (np.abs(B).T @ np.abs(lam)) / (2.0 * weights)
        gap = np.abs(res.forces - np.clip(B.T @ lam / (2.0 * weights), lo, hi))
        assert np.all(gap <= roundoff)
        np.testing.assert_allclose(B @ res.forces + res.reserves, overload * D, rtol=0.0,
                                   atol=1e-12 * np.abs(overload * D).max())


def test_kernel_runs_as_plain_python():
    rng = np.random.default_rng(5)
    B, D, weights, lo, hi = _random_problem(rng)
    outputs = []
    for kernel in (solve_load_sharing, solve_load_sharing.py_func):
        lam, forces, reserves = np.zeros(3), np.empty(weights.size), np.empty(3)
        status, iterations = kernel(B, D, weights, lo, hi, DEFAULT_RESERVE_WEIGHT, lam, forces, reserves)
        outputs.append((status, iterations, forces, reserves, lam))
    assert outputs[0][:2] == outputs[1][:2] == (QP_OK, outputs[0][1])
    for compiled, python in zip(outputs[0][2:], outputs[1][2:]):
        np.testing.assert_allclose(compiled, python, rtol=1e-12, atol=0.0)


def test_status_phrases_cover_every_code():
    codes = [getattr(qp, name) for name in dir(qp) if name.startswith("QP_") and name != "QP_STATUS_PHRASES"]
    assert sorted(codes) == sorted(QP_STATUS_PHRASES) and len(set(codes)) == len(codes)
    assert set(RESERVE_STATUSES) < set(codes)


def test_stress_squared_weights():
    np.testing.assert_array_equal(stress_squared_weights([2.0e-3, 4.0e-3]), [2.5e5, 6.25e4])
    with pytest.raises(InputError, match="PCSA"):
        stress_squared_weights([1e-3, 0.0])


def _bad_inputs():
    rng = np.random.default_rng(0)
    good = dict(zip(("B", "D", "weights", "lo", "hi"), _random_problem(rng)))
    n = good["weights"].size
    cases = {
        "B": [good["B"][:2], np.where(np.eye(3, n) > 0, np.nan, good["B"])],
        "D": [np.ones(2), np.array([1.0, np.nan, 0.0])],
        "weights": [np.ones(n - 1), np.r_[good["weights"][:-1], -1.0], np.r_[good["weights"][:-1], np.inf]],
        "lo": [np.r_[good["hi"][:-1], good["hi"][-1] + 1.0], np.full(n, np.nan), np.full(n, np.inf)],
        "hi": [np.full(n, -np.inf)],
    }
    for name, values in cases.items():
        for value in values:
            yield name, {**good, name: value}, DEFAULT_RESERVE_WEIGHT
    for reserve_weight in (0.0, -1.0, np.nan, np.inf):
        yield "reserve_weight", good, reserve_weight


@pytest.mark.parametrize(("field", "args", "reserve_weight"), list(_bad_inputs()))
def test_bad_input(field, args, reserve_weight):
    """The wrapper names the bad argument; the kernel returns QP_BAD_INPUT with NaN outputs, no exception."""
    with pytest.raises(InputError, match=field):
        load_sharing(**args, reserve_weight=reserve_weight)
    arrays = {k: np.ascontiguousarray(v, dtype=float) for k, v in args.items()}
    n = arrays["weights"].size
    forces, reserves = np.zeros(n), np.zeros(3)
    status, iterations = solve_load_sharing(
        arrays["B"], arrays["D"], arrays["weights"], arrays["lo"], arrays["hi"], reserve_weight, np.zeros(3),
        forces, reserves,
    )
    assert (status, iterations) == (QP_BAD_INPUT, 0)
    assert np.all(np.isnan(forces)) and np.all(np.isnan(reserves))


def test_nan_warm_start_is_a_cold_start():
    rng = np.random.default_rng(2)
    B, D, weights, lo, hi = _random_problem(rng)
    lam = np.array([np.nan, 1.0, 2.0])
    forces, reserves = np.empty(weights.size), np.empty(3)
    status, _ = solve_load_sharing(B, D, weights, lo, hi, DEFAULT_RESERVE_WEIGHT, lam, forces, reserves)
    assert status == QP_OK
    np.testing.assert_allclose(forces, load_sharing(B, D, weights, lo, hi).forces, rtol=0.0, atol=1e-9)


@st.composite
def _problems(draw):
    """Anything finite: loads from zero to far beyond reach, zero rows, shifted or infinite bounds, warm starts."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(1, 20))
    B, D, weights, lo, hi = _random_problem(rng, n)
    D = D * draw(st.sampled_from([0.0, 0.01, 1.0, 3.0, 100.0])) + draw(st.sampled_from([0.0, 1.0, 50.0])) * (
        rng.standard_normal(3)
    )
    if draw(st.booleans()):
        B[rng.integers(3)] = 0.0
    bounds = draw(st.sampled_from(["muscle", "shifted", "infinite", "pinned"]))
    if bounds == "shifted":
        F_ff = rng.uniform(0.0, 1.0, n) * hi
        lo, hi = lo - F_ff, hi - F_ff
    elif bounds == "infinite":
        lo = np.where(rng.random(n) < 0.5, -np.inf, lo)
        hi = np.where(rng.random(n) < 0.5, np.inf, hi)
    elif bounds == "pinned":
        lo = hi.copy()
    reserve_weight = draw(st.sampled_from([DEFAULT_RESERVE_WEIGHT, 1.0e8, 1.0e20]))
    lam0 = draw(st.sampled_from([0.0, 1.0, 1.0e20])) * rng.standard_normal(3)
    return B, D, weights, lo, hi, reserve_weight, lam0


@settings(max_examples=300, deadline=None)
@given(_problems())
def test_any_finite_problem_gives_a_flagged_finite_answer(problem):
    """Never an exception, never NaN: forces in the box, B F + r = D, reserves zero exactly when QP_OK."""
    B, D, weights, lo, hi, reserve_weight, lam0 = problem
    res = load_sharing(B, D, weights, lo, hi, reserve_weight=reserve_weight, lam0=lam0)
    assert res.status in QP_STATUS_PHRASES and res.status != QP_BAD_INPUT
    assert res.iterations <= 2 * MAX_NEWTON_ITERATIONS
    assert np.all(np.isfinite(res.forces)) and np.all(np.isfinite(res.reserves))
    assert np.all(np.isfinite(res.multipliers))
    assert np.all((lo <= res.forces) & (res.forces <= hi))
    torque_scale = np.abs(D).max() + np.abs(B * res.forces).sum(axis=1).max()
    tolerance = (qp.RESIDUAL_RTOL + 1e-14) * torque_scale  # the kernel's stopping test plus round-off
    np.testing.assert_allclose(B @ res.forces + res.reserves, D, rtol=0.0, atol=tolerance)
    if res.status == QP_OK:
        assert np.all(res.reserves == 0.0)
