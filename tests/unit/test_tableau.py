"""Butcher tableaus: the order-condition machinery on textbook methods, the shipped pairs, and corrupted data."""

from fractions import Fraction

import numpy as np
import pytest
from scipy.integrate import RK45

from glenosim.integrate import DOPRI54, RKF45, RKF54, Tableau, TableauError, check_tableau, fehlberg45
from glenosim.integrate.tableau import (
    order_condition_residuals,
    rooted_trees,
    satisfied_order,
    tableau_failures,
    tree_density,
    tree_order,
)

SHIPPED = [RKF45, RKF54, DOPRI54]


def test_rooted_tree_counts_match_oeis_a000081():
    # Number of unlabelled rooted trees with n nodes: 1, 1, 2, 4, 9, 20, 48 (OEIS A000081).
    assert [len(rooted_trees(n)) for n in range(1, 8)] == [1, 1, 2, 4, 9, 20, 48]
    assert all(tree_order(t) == n for n in range(1, 7) for t in rooted_trees(n))


@pytest.mark.parametrize("n", range(1, 7))
def test_densities_of_bushy_and_tall_trees(n):
    bushy = ((),) * (n - 1)
    tall = ()
    for _ in range(n - 1):
        tall = (tall,)
    assert tree_density(bushy) == n
    assert tree_density(tall) == np.prod(np.arange(1, n + 1))


def _textbook(a, b, c):
    a = tuple(tuple(Fraction(v) for v in row) for row in a)
    return a, tuple(Fraction(v) for v in b), tuple(Fraction(v) for v in c)


@pytest.mark.parametrize(
    "method, order",
    [
        (([[0]], [1], [0]), 1),  # forward Euler
        (([[0, 0], [1, 0]], ["1/2", "1/2"], [0, 1]), 2),  # Heun
        (([[0, 0, 0], ["1/2", 0, 0], [-1, 2, 0]], ["1/6", "2/3", "1/6"], [0, "1/2", 1]), 3),  # Kutta 3
        (
            (
                [[0, 0, 0, 0], ["1/2", 0, 0, 0], [0, "1/2", 0, 0], [0, 0, 1, 0]],
                ["1/6", "1/3", "1/3", "1/6"],
                [0, "1/2", "1/2", 1],
            ),
            4,
        ),  # classic RK4
    ],
)
def test_order_conditions_on_textbook_methods(method, order):
    a, b, _ = _textbook(*method)
    assert satisfied_order(a, b, 6) == order


@pytest.mark.parametrize("tableau", SHIPPED, ids=lambda t: t.name)
def test_shipped_tableaus_pass_all_checks(tableau):
    assert tableau_failures(tableau) == []
    a, b, b_err, c = tableau.arrays()
    s = tableau.n_stages
    assert a.shape == (s, s) and b.shape == b_err.shape == c.shape == (s,)
    assert np.all(np.triu(a) == 0.0)
    np.testing.assert_allclose(a.sum(axis=1), c, rtol=0, atol=4e-15)
    assert abs(b.sum() - 1.0) < 4e-15
    assert abs(b_err.sum()) < 4e-15


def test_declared_orders_and_fsal():
    assert (RKF45.order, RKF45.embedded_order, RKF45.fsal) == (4, 5, False)
    assert (RKF54.order, RKF54.embedded_order, RKF54.fsal) == (5, 4, False)
    assert (DOPRI54.order, DOPRI54.embedded_order, DOPRI54.fsal) == (5, 4, True)
    assert RKF54.b == RKF45.b_hat and RKF54.b_hat == RKF45.b
    assert fehlberg45(5) == RKF54
    assert not DOPRI54.swapped().fsal
    with pytest.raises(ValueError, match="propagated_order"):
        fehlberg45(6)


def test_fixed_step_stages_are_those_the_propagated_solution_needs():
    """RKF45's sixth stage has weight 0 in the 4th-order solution and no stage after it: a fixed step, which has
    no use for the error estimate, skips it, and the five stages left are still a 4th-order method (checked on
    the rooted trees, exact rationals).  RKF54 weights all six; DOPRI54 is FSAL and keeps its seventh."""
    assert (RKF45.fixed_step_stages, RKF54.fixed_step_stages, DOPRI54.fixed_step_stages) == (5, 6, 7)
    a5 = tuple(row[:5] for row in RKF45.a[:5])
    assert satisfied_order(a5, RKF45.b[:5], 6) == 4
    a, b, c = RKF45.fixed_step_arrays()
    assert a.shape == (5, 5) and b.shape == c.shape == (5,)
    np.testing.assert_array_equal(b, RKF45.arrays()[1][:5])
    assert a.flags.c_contiguous


def test_dormand_prince_matches_scipy_rk45_coefficients():
    # scipy stores the six stages before the FSAL one, the 5th-order weights and E = b_hat - b (7 stages).
    a, b, b_err, c = DOPRI54.arrays()
    np.testing.assert_array_equal(a[:6, :5], RK45.A)
    np.testing.assert_array_equal(b[:6], RK45.B)
    np.testing.assert_array_equal(c[:6], RK45.C)
    np.testing.assert_allclose(b_err, -RK45.E, rtol=0, atol=1e-17)
    assert (DOPRI54.order, DOPRI54.embedded_order) == (RK45.order, RK45.error_estimator_order)


def test_order_residuals_are_exact_zeros_for_fehlberg():
    for weights, order in ((RKF45.b, 4), (RKF45.b_hat, 5)):
        assert all(r == 0 for _, r in order_condition_residuals(RKF45.a, weights, order))
    # The 4th-order weights miss some 5th-order condition, so the order is exactly 4.
    assert any(r != 0 for _, r in order_condition_residuals(RKF45.a, RKF45.b, 5))


def _perturbed_a(tableau, i, j, delta):
    rows = [list(row) for row in tableau.a]
    rows[i][j] += delta
    return tableau._replace(a=tuple(tuple(row) for row in rows))


@pytest.mark.parametrize(
    "corrupt, expected",
    [
        (lambda t: _perturbed_a(t, 3, 1, Fraction(1, 1000)), "row 3 of a sums"),
        (lambda t: _perturbed_a(t, 2, 2, Fraction(1, 1000)), "explicit"),
        (lambda t: t._replace(b=t.b[:-1] + (t.b[-1] + Fraction(1, 1000),)), "b sums to"),
        (lambda t: t._replace(b_hat=t.b_hat[:2] + (t.b_hat[2] + Fraction(1, 10**6),) + t.b_hat[3:]), "b_hat"),
        (lambda t: t._replace(order=6), "b: order condition"),
        (lambda t: t._replace(embedded_order=3), "also satisfies order 4"),
        (lambda t: t._replace(c=t.c[:3] + (t.c[3] + Fraction(1, 100),) + t.c[4:]), r"expected c\[3\]"),
        (lambda t: t._replace(b=t.b[:-1]), "expected 7 entries"),
    ],
)
def test_corrupted_tableau_is_rejected(corrupt, expected):
    bad = corrupt(DOPRI54)
    with pytest.raises(TableauError, match=expected):
        check_tableau(bad)


def test_float_tableau_checks_with_a_tolerance():
    a, b, b_err, c = DOPRI54.arrays()
    b_hat = b - b_err
    rounded = Tableau(
        name="Dormand-Prince 5(4), float64",
        a=tuple(tuple(float(v) for v in row) for row in a),
        b=tuple(float(v) for v in b),
        b_hat=tuple(float(v) for v in b_hat),
        c=tuple(float(v) for v in c),
        order=5,
        embedded_order=4,
    )
    assert tableau_failures(rounded, tol=1e-14) == []
    assert tableau_failures(rounded._replace(b=tuple(v + 1e-9 for v in rounded.b)), tol=1e-14) != []
