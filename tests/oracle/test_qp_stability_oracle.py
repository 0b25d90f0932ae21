"""Load-sharing QP with the glenoid stability rows against clarabel (qpsolvers) and the KKT conditions.

Problems: 11, 15 or 20 muscles as in ``test_qp_oracle`` (moment arms in [-5, 5] cm, the data set's PCSA and
Fmax), random unit muscle pulls, a random elliptic cone (half-angles 20-45 deg) replaced by its inscribed
24-facet cone, and a muscle-free force ``f0``.  Four kinds: a load reachable with the joint force inside the
cone (two kinds, so the rows are often active), a random ``f0`` up to 3000 N (often no muscle forces can bring
the force into the cone), and loads 2-10 times a reachable one.  The oracle solves the same problem in
``x = (F, r, s)`` (reserves and slack only where our solver needed them) with the cost divided by a constant.
"""

import warnings

import numpy as np
import pytest
import qpsolvers
import scipy.sparse
from test_qp_oracle import CLARABEL_OPTIONS, _muscles

from glenosim.control.qp import (
    HARD_STALL_RTOL,
    QP_MAX_ITER,
    QP_OK,
    QP_RESERVES_USED,
    QP_UNSTABLE,
    RESERVE_STATUSES,
    load_sharing,
    load_sharing_stable,
)
from glenosim.control.stability import cone_frame, facet_normals

N_PROBLEMS = 300
FORCE_TOL = 1e-6  # N
ORACLE_RESERVE_WEIGHT = 1e12  # cost per (N m)^2: clarabel resolves these to 1e-6 N; the defaults are checked by KKT
ORACLE_STABILITY_WEIGHT = 1e14  # cost per N^2
KKT_RTOL = 1e-9


def _problem(rng, i):
    n = (11, 15, 20)[i % 3]
    B, weights, lo, hi = _muscles(rng, n)
    frame = cone_frame(rng.standard_normal(3), rng.standard_normal(3))
    half_angles = np.radians(rng.uniform(20.0, 45.0, 2))
    normals = facet_normals(frame, half_angles)
    U = frame[0][:, None] * rng.uniform(0.2, 1.0, n) + 0.8 * rng.standard_normal((3, n))
    U /= np.linalg.norm(U, axis=0)
    F0 = lo + (hi - lo) * np.clip(rng.uniform(-0.5, 1.8, n), 0.0, 1.0)
    D = B @ F0
    kind = i % 4
    if kind in (0, 1):
        phi = rng.uniform(0.0, 2.0 * np.pi)
        inside = frame[0] + rng.uniform(0.0, 0.9) * (np.tan(half_angles[0]) * np.cos(phi) * frame[1]
                                                     + np.tan(half_angles[1]) * np.sin(phi) * frame[2])
        f0 = rng.uniform(50.0, 800.0) * inside - U @ F0
    elif kind == 2:
        f0 = rng.standard_normal(3) * rng.uniform(20.0, 3000.0)
    else:
        f0 = rng.standard_normal(3) * rng.uniform(20.0, 300.0)
        D = D * rng.uniform(2.0, 10.0)
    return kind, B, D, weights, lo, hi, normals, U.T, f0, normals @ frame[0]


def _problems(seed, count=N_PROBLEMS):
    rng = np.random.default_rng(seed)
    for i in range(count):
        yield _problem(rng, i)


def _oracle(B, D, weights, lo, hi, C, d, e, reserve_weight=None, stability_weight=None):
    """clarabel on the hard QP or (with the weights) on the QP in (F, r, s); tries two or three cost scalings (the
    interior-point method stops short under some) and returns the forces or None."""
    n, p = B.shape[1], d.shape[0]
    if reserve_weight is None:
        P_diag, A, G = 2.0 * weights, B, -C
        lb, ub = lo, hi
        scales = (weights.max(), np.sqrt(weights.max() * weights.min()))
    else:
        P_diag = np.r_[2.0 * weights, np.full(3, 2.0 * reserve_weight), 2.0 * stability_weight]
        A = np.hstack([B, np.eye(3), np.zeros((3, 1))])
        G = -np.hstack([C, np.zeros((p, 3)), e[:, None]])
        lb, ub = np.r_[lo, np.full(3, -np.inf), 0.0], np.r_[hi, np.full(3, np.inf), np.inf]
        scales = (np.sqrt(stability_weight * weights.max()), np.sqrt(reserve_weight * weights.max()),
                  weights.max())
    for scale in scales:
        problem = qpsolvers.Problem(scipy.sparse.csc_matrix(np.diag(P_diag / scale)), np.zeros(P_diag.size),
                                    G=scipy.sparse.csc_matrix(G), h=-d, A=scipy.sparse.csc_matrix(A), b=D, lb=lb,
                                    ub=ub)
        with warnings.catch_warnings():  # clarabel warns when it stops short; that scaling is then not used
            warnings.simplefilter("ignore")
            solution = qpsolvers.solve_problem(problem, solver="clarabel", **CLARABEL_OPTIONS)
        if solution.found:
            return solution.x[:n]
    return None


def _assert_kkt(B, D, weights, lo, hi, C, d, e, res, reserve_weight, stability_weight):
    """Primal feasibility, stationarity with bound multipliers of the right sign, row complementarity, and with
    reserves and slack ``lam = 2 R r``, ``s = (e . nu) / (2 S)``."""
    F, lam, nu, s = res.forces, res.multipliers, res.row_multipliers, res.slack
    assert np.all((lo <= F) & (hi >= F)) and np.all(nu >= 0.0) and s >= 0.0
    rows = C @ F + s * e - d
    row_scale = np.abs(d) + np.abs(C * F).sum(axis=1) + s * e
    torque_scale = np.abs(D).max() + np.abs(B * F).sum(axis=1).max() + np.abs(res.reserves).max()
    np.testing.assert_array_less(-1e-8 * row_scale, rows)
    assert np.abs(B @ F + res.reserves - D).max() <= HARD_STALL_RTOL * torque_scale
    g = 2.0 * weights * F - B.T @ lam - C.T @ nu
    g_scale = 2.0 * weights * np.abs(F) + np.abs(B).T @ np.abs(lam) + np.abs(C).T @ nu
    mu_lo, mu_hi = np.maximum(g, 0.0), np.maximum(-g, 0.0)
    span = hi - lo
    assert np.all(mu_lo * (F - lo) <= 1e-8 * g_scale * span), "stationarity at lower bounds"
    assert np.all(mu_hi * (hi - F) <= 1e-8 * g_scale * span), "stationarity at upper bounds"
    assert np.all(nu * np.maximum(rows, 0.0) <= 1e-8 * (nu * row_scale).max() + 1e-300), "row complementarity"
    if res.status == QP_OK:
        assert np.all(res.reserves == 0.0) and s == 0.0
    else:
        np.testing.assert_allclose(2.0 * reserve_weight * res.reserves, lam, rtol=0.0,
                                   atol=1e-7 * 2.0 * reserve_weight * torque_scale)
        assert s == pytest.approx((e @ nu) / (2.0 * stability_weight), rel=1e-12, abs=0.0)


def test_stable_qp_matches_clarabel_and_kkt():
    """300 problems: forces within 1e-6 N of clarabel's (on the hard QP when ours met it, else on the QP with
    reserves and slack), KKT; every kind of outcome occurs, among them answers with one binding facet (the
    one-facet path) and with several (the stacked solver)."""
    outcomes = {"inactive": 0, "one facet": 0, "several facets": 0, "reserves": 0, "unstable": 0}
    for kind, B, D, weights, lo, hi, normals, pulls, f0, e in _problems(seed=11):
        C, d = normals @ pulls.T, -normals @ f0
        res = load_sharing_stable(B, D, weights, lo, hi, normals, pulls, f0, e,
                                  reserve_weight=ORACLE_RESERVE_WEIGHT, stability_weight=ORACLE_STABILITY_WEIGHT)
        assert res.status & ~QP_UNSTABLE != QP_MAX_ITER, "not converged"
        _assert_kkt(B, D, weights, lo, hi, C, d, e, res, ORACLE_RESERVE_WEIGHT, ORACLE_STABILITY_WEIGHT)
        if res.status == QP_OK:
            oracle = _oracle(B, D, weights, lo, hi, C, d, e)
            binding = int(np.sum(res.row_multipliers > 0.0))
            outcomes[("inactive", "one facet")[binding] if binding < 2 else "several facets"] += 1
        else:
            oracle = _oracle(B, D, weights, lo, hi, C, d, e, ORACLE_RESERVE_WEIGHT, ORACLE_STABILITY_WEIGHT)
            outcomes["unstable" if res.unstable else "reserves"] += 1
        assert oracle is not None, (kind, res.status)
        np.testing.assert_allclose(res.forces, oracle, rtol=0.0, atol=FORCE_TOL)
        if kind in (0, 1):
            assert res.status == QP_OK, "a load reachable inside the cone needs neither reserves nor slack"
    assert min(outcomes.values()) >= 0.05 * N_PROBLEMS, outcomes


def test_one_facet_kernel_solves_the_problems_with_one_binding_facet():
    """Where the answer (matched to clarabel above) has exactly one binding facet k, the four-row kernel with row k
    held as an equality, started from the multipliers of the QP without rows, converges to the same forces and to
    that facet's multiplier; the stacked solver's own answer is the reference."""
    from glenosim.control.qp import _newton_facet

    checked = 0
    for _, B, D, weights, lo, hi, normals, pulls, f0, e in _problems(seed=11):
        res = load_sharing_stable(B, D, weights, lo, hi, normals, pulls, f0, e)
        binding = np.flatnonzero(res.row_multipliers > 0.0)
        if res.status != QP_OK or binding.size != 1:
            continue
        k = binding[0]
        plain = load_sharing(B, D, weights, lo, hi)
        scratch = np.zeros((5, weights.size))
        scratch[0] = 0.5 / weights
        F = np.empty(weights.size)
        converged, _, y = _newton_facet(B, normals[k] @ pulls.T, D, -normals[k] @ f0, weights, lo, hi,
                                        plain.multipliers, F, scratch, 0.0)
        assert converged
        np.testing.assert_allclose(F, res.forces, rtol=0.0, atol=FORCE_TOL)
        assert y[3] == pytest.approx(res.row_multipliers[k], rel=1e-6)
        checked += 1
    assert checked >= 0.05 * N_PROBLEMS, checked


def test_infeasible_is_proven_and_flagged():
    """Where ours needed reserves or slack, clarabel finds no hard solution; a proof (QP_RESERVES_USED) is
    given on most; the slack is flagged exactly when the forces miss the rows."""
    proven = needed = 0
    for _, B, D, weights, lo, hi, normals, pulls, f0, e in _problems(seed=12):
        C, d = normals @ pulls.T, -normals @ f0
        res = load_sharing_stable(B, D, weights, lo, hi, normals, pulls, f0, e)
        if res.status == QP_OK:
            continue
        needed += 1
        assert _oracle(B, D, weights, lo, hi, C, d, e) is None
        assert (res.status & ~QP_UNSTABLE) in RESERVE_STATUSES
        proven += (res.status & ~QP_UNSTABLE) == QP_RESERVES_USED
        f = f0 + pulls.T @ res.forces  # a row is met to the round-off bound of forming normals_k . f
        bound = np.abs(normals) @ (np.abs(f0) + np.abs(pulls.T * res.forces).sum(axis=1))
        misses = np.any(normals @ f < -1e-12 * bound)
        assert res.unstable == misses
        assert np.all(np.isfinite(res.forces)) and np.isfinite(res.slack)
    assert needed >= 0.2 * N_PROBLEMS and proven >= 0.8 * needed, (needed, proven)


def test_default_weights_kkt():
    """At the default reserve and stability weights (the run's) the solution meets the KKT conditions."""
    from glenosim.control.qp import DEFAULT_RESERVE_WEIGHT, DEFAULT_STABILITY_WEIGHT

    for _, B, D, weights, lo, hi, normals, pulls, f0, e in _problems(seed=13):
        C, d = normals @ pulls.T, -normals @ f0
        res = load_sharing_stable(B, D, weights, lo, hi, normals, pulls, f0, e)
        assert res.status & ~QP_UNSTABLE != 3, "not converged"
        _assert_kkt(B, D, weights, lo, hi, C, d, e, res, DEFAULT_RESERVE_WEIGHT, DEFAULT_STABILITY_WEIGHT)


def test_rows_met_without_them_give_the_plain_solution():
    """When the plain QP's forces meet the rows, the result is bitwise the plain QP's."""
    seen = 0
    for _, B, D, weights, lo, hi, normals, pulls, f0, e in _problems(seed=14, count=100):
        C, d = normals @ pulls.T, -normals @ f0
        plain = load_sharing(B, D, weights, lo, hi)
        res = load_sharing_stable(B, D, weights, lo, hi, normals, pulls, f0, e)
        if plain.status == QP_OK and np.all(C @ plain.forces >= d):
            seen += 1
            assert np.array_equal(res.forces, plain.forces) and not np.any(res.row_multipliers)
    assert seen >= 5


def test_reserves_only_status_without_slack():
    """A load beyond reach with f0 inside the cone and muscles that push along the centre line: reserves, no slack."""
    rng = np.random.default_rng(15)
    frame = cone_frame([1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    normals = facet_normals(frame, np.radians([30.0, 35.0]))
    B, weights, lo, hi = _muscles(rng, 11)
    U = np.tile(frame[0][:, None], (1, 11))
    res = load_sharing_stable(B, 50.0 * B @ hi, weights, lo, hi, normals, U.T, np.zeros(3), normals @ frame[0])
    assert res.status == QP_RESERVES_USED and res.slack == 0.0
