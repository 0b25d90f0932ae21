"""Butcher tableaus of embedded explicit Runge-Kutta pairs, stored as exact rationals and checked.

A tableau ``(a, b, b_hat, c)`` advances ``x' = f(t, x)`` over a step ``h`` with stages
``k_i = f(t + c_i h, x + h sum_j a_ij k_j)``; the propagated solution is ``x + h sum_i b_i k_i`` (order
``order``) and the embedded one ``x + h sum_i b_hat_i k_i`` (order ``embedded_order``).  Their difference,
with weights ``b_err = b - b_hat``, is the local error estimate used for step-size control.

Order conditions are checked on rooted trees (Butcher 1963; Hairer, Norsett & Wanner, *Solving Ordinary
Differential Equations I*, Sec. II.2): for every tree ``t`` with ``|t| <= p`` nodes,
``sum_i b_i Phi_i(t) = 1 / gamma(t)``, with the elementary weights ``Phi_i(t) = prod_children (a Phi(child))_i``
(``Phi = 1`` for a single node) and the density ``gamma(t) = |t| prod_children gamma(child)``.

Shipped pairs (coefficients from the original papers):

- ``RKF45``: Fehlberg's 4(5) pair (E. Fehlberg 1969, NASA TR R-315, Table III, "RK4(5)").  The classic RKF
  method, which the seed paper names, *propagates the 4th-order solution* and uses the 5th-order one only for
  the error estimate.  ``fehlberg45(propagated_order=5)`` gives the locally extrapolated variant ``RKF54``.
- ``DOPRI54``: Dormand & Prince's 5(4) pair (J. R. Dormand, P. J. Prince 1980, J Comp Appl Math 6:19-26, the
  paper the seed cites as its reference [8]); propagates the 5th-order solution and is FSAL (the last stage of
  a step is the first stage of the next).
"""

from fractions import Fraction
from itertools import product
from typing import NamedTuple

import numpy as np

Number = Fraction | float


class TableauError(ValueError):
    """A Butcher tableau that fails a consistency or order check; ``failures`` lists every failed check."""

    def __init__(self, name: str, failures: list[str]):
        self.failures = failures
        super().__init__(f"tableau {name!r}: " + "; ".join(failures))


class Tableau(NamedTuple):
    """An embedded explicit Runge-Kutta pair (dimensionless coefficients).

    ``a`` is ``n_stages`` rows of ``n_stages`` entries (strictly lower triangular), ``b`` the propagated
    weights, ``b_hat`` the embedded weights, ``c`` the nodes (fractions of the step).
    """

    name: str
    a: tuple[tuple[Number, ...], ...]
    b: tuple[Number, ...]
    b_hat: tuple[Number, ...]
    c: tuple[Number, ...]
    order: int
    embedded_order: int

    @property
    def n_stages(self) -> int:
        return len(self.c)

    @property
    def b_err(self) -> tuple[Number, ...]:
        """Error-estimate weights ``b - b_hat``."""
        return tuple(bi - bh for bi, bh in zip(self.b, self.b_hat))

    @property
    def fsal(self) -> bool:
        """First same as last: the last stage is evaluated at ``(t + h, x_new)`` and can start the next step."""
        s = self.n_stages
        return self.c[-1] == 1 and self.b[-1] == 0 and all(self.a[-1][j] == self.b[j] for j in range(s - 1))

    @property
    def error_exponent(self) -> float:
        """Exponent ``-1 / (min(order, embedded_order) + 1)`` of the step-size update from the error norm."""
        return -1.0 / (min(self.order, self.embedded_order) + 1)

    def swapped(self) -> "Tableau":
        """The same pair propagating the embedded solution (and estimating the error of that one)."""
        return Tableau(
            name=f"{self.name}, embedded weights propagated",
            a=self.a,
            b=self.b_hat,
            b_hat=self.b,
            c=self.c,
            order=self.embedded_order,
            embedded_order=self.order,
        )

    @property
    def fixed_step_stages(self) -> int:
        """Leading stages a fixed step evaluates: up to the last one the propagated solution weights, since the
        stages after it feed only the error estimate (RKF45's sixth); all of them for FSAL, whose last stage
        starts the next step."""
        if self.fsal:
            return self.n_stages
        return 1 + max(i for i, bi in enumerate(self.b) if bi != 0)

    def fixed_step_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Float64 ``(a, b, c)`` of the :attr:`fixed_step_stages` for the fixed-step driver."""
        a, b, _, c = self.arrays()
        n = self.fixed_step_stages
        return np.ascontiguousarray(a[:n, :n]), b[:n].copy(), c[:n].copy()

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Float64 arrays ``(a, b, b_err, c)`` for the compiled steppers (``b_err`` rounded once from exact)."""
        a = np.array([[float(v) for v in row] for row in self.a], dtype=np.float64)
        b = np.array([float(v) for v in self.b], dtype=np.float64)
        b_err = np.array([float(v) for v in self.b_err], dtype=np.float64)
        c = np.array([float(v) for v in self.c], dtype=np.float64)
        return a, b, b_err, c


def rooted_trees(n_nodes: int) -> list[tuple]:
    """All rooted trees with ``n_nodes`` nodes, each a canonical nested tuple of its (sorted) child subtrees."""
    if n_nodes < 1:
        raise ValueError(f"n_nodes: expected >= 1, found {n_nodes}")
    trees = {()}
    for _ in range(n_nodes - 1):
        trees = {grown for tree in trees for grown in _graft_leaf(tree)}
    return sorted(trees, key=repr)


def _graft_leaf(tree: tuple) -> set[tuple]:
    """Every canonical tree obtained by attaching one new leaf to one node of ``tree``."""
    grown = {tuple(sorted(tree + ((),), key=repr))}
    for i, child in enumerate(tree):
        for new_child in _graft_leaf(child):
            grown.add(tuple(sorted(tree[:i] + (new_child,) + tree[i + 1 :], key=repr)))
    return grown


def tree_order(tree: tuple) -> int:
    """Number of nodes of ``tree``."""
    return 1 + sum(tree_order(child) for child in tree)


def tree_density(tree: tuple) -> int:
    """Butcher's density ``gamma(tree)``."""
    density = tree_order(tree)
    for child in tree:
        density *= tree_density(child)
    return density


def elementary_weights(a, tree: tuple) -> list:
    """Stage vector ``Phi(tree)`` for the coefficient matrix ``a`` (exact if ``a`` holds Fractions)."""
    s = len(a)
    phi = [1] * s
    for child in tree:
        child_phi = elementary_weights(a, child)
        a_child = [sum(a[i][j] * child_phi[j] for j in range(s)) for i in range(s)]
        phi = [phi[i] * a_child[i] for i in range(s)]
    return phi


def order_condition_residuals(a, weights, order: int) -> list[tuple[tuple, Number]]:
    """``(tree, sum_i w_i Phi_i(tree) - 1/gamma(tree))`` for every rooted tree with up to ``order`` nodes."""
    residuals = []
    for n_nodes in range(1, order + 1):
        for tree in rooted_trees(n_nodes):
            phi = elementary_weights(a, tree)
            value = sum(w * p for w, p in zip(weights, phi))
            residuals.append((tree, value - Fraction(1, tree_density(tree))))
    return residuals


def satisfied_order(a, weights, max_order: int, tol: float = 0.0) -> int:
    """Largest ``p <= max_order`` such that all order conditions up to ``p`` hold within ``tol``."""
    for p in range(1, max_order + 1):
        if any(abs(r) > tol for tree, r in order_condition_residuals(a, weights, p) if tree_order(tree) == p):
            return p - 1
    return max_order


def tableau_failures(tableau: Tableau, tol: float = 0.0) -> list[str]:
    """Every failed check of ``tableau`` (empty if it passes); ``tol`` is 0 for exact rational data.

    Checks: shapes; explicit (``a`` strictly lower triangular); row sums of ``a`` equal ``c``; ``b`` and
    ``b_hat`` sum to 1 and ``b_err`` to 0; ``b`` satisfies the order conditions exactly up to ``order`` and
    not ``order + 1``; the same for ``b_hat`` and ``embedded_order``.
    """
    s = tableau.n_stages
    failures = []
    if len(tableau.a) != s or any(len(row) != s for row in tableau.a):
        failures.append(f"a: expected {s} x {s}, found rows of lengths {[len(row) for row in tableau.a]}")
    if len(tableau.b) != s or len(tableau.b_hat) != s:
        failures.append(f"b, b_hat: expected {s} entries, found {len(tableau.b)} and {len(tableau.b_hat)}")
    if failures:
        return failures
    for i, j in product(range(s), range(s)):
        if j >= i and tableau.a[i][j] != 0:
            failures.append(f"a[{i}][{j}] = {tableau.a[i][j]}: expected 0 for an explicit method")
    for i in range(s):
        row_sum = sum(tableau.a[i])
        if abs(row_sum - tableau.c[i]) > tol:
            failures.append(f"row {i} of a sums to {row_sum}, expected c[{i}] = {tableau.c[i]}")
    for label, weights, target in (("b", tableau.b, 1), ("b_hat", tableau.b_hat, 1), ("b_err", tableau.b_err, 0)):
        total = sum(weights)
        if abs(total - target) > tol:
            failures.append(f"{label} sums to {total}, expected {target}")
    for label, weights, claimed in (
        ("b", tableau.b, tableau.order),
        ("b_hat", tableau.b_hat, tableau.embedded_order),
    ):
        for tree, residual in order_condition_residuals(tableau.a, weights, claimed):
            if abs(residual) > tol:
                failures.append(f"{label}: order condition for tree {tree} off by {residual}")
        if satisfied_order(tableau.a, weights, claimed + 1, tol) > claimed:
            failures.append(f"{label}: claimed order {claimed} but it also satisfies order {claimed + 1}")
    return failures


def check_tableau(tableau: Tableau, tol: float = 0.0) -> Tableau:
    """Return ``tableau`` if it passes every check of :func:`tableau_failures`, else raise :class:`TableauError`."""
    failures = tableau_failures(tableau, tol)
    if failures:
        raise TableauError(tableau.name, failures)
    return tableau


def _rationals(*entries: str | int) -> tuple[Fraction, ...]:
    return tuple(Fraction(e) for e in entries)


def _lower(*rows: tuple[Fraction, ...]) -> tuple[tuple[Fraction, ...], ...]:
    """Square strictly lower-triangular matrix from its rows below the diagonal (row 0 is all zeros)."""
    s = len(rows) + 1
    full = [(Fraction(0),) * s]
    for row in rows:
        full.append(row + (Fraction(0),) * (s - len(row)))
    return tuple(full)


_FEHLBERG_A = _lower(
    _rationals("1/4"),
    _rationals("3/32", "9/32"),
    _rationals("1932/2197", "-7200/2197", "7296/2197"),
    _rationals("439/216", -8, "3680/513", "-845/4104"),
    _rationals("-8/27", 2, "-3544/2565", "1859/4104", "-11/40"),
)
_FEHLBERG_B4 = _rationals("25/216", 0, "1408/2565", "2197/4104", "-1/5", 0)
_FEHLBERG_B5 = _rationals("16/135", 0, "6656/12825", "28561/56430", "-9/50", "2/55")
_FEHLBERG_C = _rationals(0, "1/4", "3/8", "12/13", 1, "1/2")


def fehlberg45(propagated_order: int = 4) -> Tableau:
    """Fehlberg's RK4(5) pair propagating its 4th-order (classic RKF45) or 5th-order solution."""
    if propagated_order not in (4, 5):
        raise ValueError(f"propagated_order: expected 4 or 5, found {propagated_order!r}")
    classic = Tableau(
        name="Fehlberg 4(5)",
        a=_FEHLBERG_A,
        b=_FEHLBERG_B4,
        b_hat=_FEHLBERG_B5,
        c=_FEHLBERG_C,
        order=4,
        embedded_order=5,
    )
    if propagated_order == 4:
        return check_tableau(classic)
    return check_tableau(classic.swapped()._replace(name="Fehlberg 5(4), local extrapolation"))


def dormand_prince54() -> Tableau:
    """Dormand & Prince's RK5(4)7M pair, propagating the 5th-order solution (FSAL)."""
    b5 = _rationals("35/384", 0, "500/1113", "125/192", "-2187/6784", "11/84", 0)
    return check_tableau(
        Tableau(
            name="Dormand-Prince 5(4)",
            a=_lower(
                _rationals("1/5"),
                _rationals("3/40", "9/40"),
                _rationals("44/45", "-56/15", "32/9"),
                _rationals("19372/6561", "-25360/2187", "64448/6561", "-212/729"),
                _rationals("9017/3168", "-355/33", "46732/5247", "49/176", "-5103/18656"),
                b5[:6],
            ),
            b=b5,
            b_hat=_rationals("5179/57600", 0, "7571/16695", "393/640", "-92097/339200", "187/2100", "1/40"),
            c=_rationals(0, "1/5", "3/10", "4/5", "8/9", 1, 1),
            order=5,
            embedded_order=4,
        )
    )


RKF45 = fehlberg45(4)
RKF54 = fehlberg45(5)
DOPRI54 = dormand_prince54()
