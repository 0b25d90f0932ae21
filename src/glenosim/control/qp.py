"""Load-sharing quadratic programme: muscle forces that produce a required generalized force.

The problem (seed paper Eq. 3; DESIGN.md section 4)::

    minimise   sum_j w_j F_j**2
    subject to B @ F = D,   lo <= F <= hi

``B`` (3 x n, m) is the quasi-moment-arm matrix ``E(q)^T W(q)``: row ``k`` belongs to the generalized
coordinate ``COORDINATE_NAMES[k]`` (flexion, abduction, external_rotation; see ``kinematics.rotations``), column
``j`` to muscle ``j``.  ``D`` (3, N m) is the generalized force along the same coordinates, ``F`` (n, N) the
muscle tensions, ``w`` (n) positive weights; the default cost is the sum of squared stresses, ``w = 1/PCSA**2``
(m^-4, see :func:`stress_squared_weights`).  These are generalized (coordinate) components, not vectors in a
Cartesian frame.  For the feedback QP pass shifted bounds ``lo - F_ff``, ``hi - F_ff``; ``lo`` may then be
negative.  Infinite bounds are allowed.

Method.  With diagonal weights and box bounds the Lagrangian dual has one unknown per coordinate (3)::

    g(lam) = lam . D + sum_j min_{lo_j <= F_j <= hi_j} (w_j F_j**2 - (b_j . lam) F_j),
    F(lam) = clip(B^T lam / (2 w), lo, hi),       grad g = D - B F(lam),

concave and piecewise quadratic.  A semismooth Newton method solves ``B F(lam) = D``: its generalized Jacobian
is ``H = sum_{free j} b_j b_j^T / (2 w_j)`` (a muscle is free when ``lo <= b_j . lam / (2 w_j) <= hi``)
(Qi & Sun 1993, Math Program 58:353).  Each step goes to the exact maximum of ``g`` along the Newton direction,
found by walking the breakpoints of the piecewise-linear directional derivative, so ``g`` increases
monotonically and the method converges from any start.  At the correct active set one Newton step is exact,
so a handful of iterations suffices.  Warm starts pass the previous ``lam`` (one with a lower dual value
than ``lam = 0`` is dropped); a zero ``lam`` is a cold start whose first step treats every muscle as free
(the weighted least-norm solution).

Infeasibility and reserves.  When no ``F`` in the box gives ``B F = D`` (too much load, or a direction no
muscle can actuate) reserve torques ``r`` (3, N m, same coordinates as ``D``) with cost
``reserve_weight * |r|**2`` enter the constraint, ``B F + r = D`` (as OpenSim CMC does).  That
reserve-augmented QP is always feasible and its dual (``H + I/(2 reserve_weight)``) strongly concave.  The
kernel works in two phases:

1. the hard QP, its Jacobian regularized by a tiny multiple of the identity (:data:`HARD_SHIFT_RTOL`).  If
   it converges the answer is the hard QP's own solution and the reserves are exactly zero (``QP_OK``).
   Infeasibility is *proven* when the current ``u = lam/|lam|`` separates ``D`` from the set of reachable
   generalized forces, ``u . D > max_box u . B F`` (Farkas); the iterates find such a ``u`` on an infeasible
   problem because ``g`` grows without bound along it.
2. otherwise the reserve-augmented QP is solved and returned (``QP_RESERVES_USED`` when proven infeasible,
   ``QP_RESERVES_FALLBACK`` when phase 1 ran out of iterations without a proof: ``D`` at the edge of the
   reachable set, or infinite bounds, whose reachable set has no finite support to separate from).  The
   reserves returned are ``D - B F``, so ``B F + r = D`` holds to round-off.  Phase 2 starts from whichever
   of these has the highest reserve-augmented dual value (and beats the phase-1 start): phase 1's last
   ``lam``; after a proof also ``lam = gap / (rho |lam|^2) lam``, the maximum along the separating ray when
   every muscle not orthogonal to it is at a bound (``gap`` the Farkas gap, ``rho = 1/(2 reserve_weight)``),
   and ``lam = e / rho``, the multipliers of reserves ``e = D - B F`` carrying phase 1's last residual.

So a feasible problem never has its muscle forces perturbed by the reserve weight, and an infeasible one gets
the exact solution of the reserve-augmented QP.  The weight only sets how the excess is shared in the
infeasible case.  The default :data:`DEFAULT_RESERVE_WEIGHT` is for stress-squared muscle weights, where a
muscle producing 1 N m through a 1-5 cm arm costs at most about 5e10 per (N m)**2, so reserves cost 2e5 times
more than the dearest muscle and muscles carry all they can.  With other muscle weights scale it accordingly.
The reserve phase is tested up to ``1/(2 reserve_weight)`` about 1e-13 of ``trace(B W^-1 B^T)/2``; at such
conditioning it may stop at its round-off floor (:data:`STALL_RTOL`).

Multipliers ``lam`` (3, cost units per N m) satisfy ``2 w_j F_j - b_j . lam = mu_j`` with ``mu_j >= 0`` only
where ``F_j = lo_j`` and ``mu_j <= 0`` only where ``F_j = hi_j``; with reserves also ``lam = 2 reserve_weight r``.

The kernel :func:`solve_load_sharing` is ``numba.njit(cache=True)``, allocates only its scratch (one
``(5, n)`` array per call, about 25 ns; :func:`solve_load_sharing_stable` passes its own) and never raises: bad
input (shapes, NaN, non-positive weights, ``lo > hi``) gives ``QP_BAD_INPUT`` and NaN outputs.  The first call
compiles it (a few seconds; cached on disk afterwards).  :func:`load_sharing` validates and wraps it.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from glenosim.errors import InputError

N_DOF = 3

QP_OK = 0
QP_RESERVES_USED = 1
QP_RESERVES_FALLBACK = 2
QP_MAX_ITER = 3
QP_BAD_INPUT = 4
QP_UNSTABLE = 8
"""Or-ed into the status of :func:`solve_load_sharing_stable` when its rows (the stability condition) could not
be met even with reserves: the slack carries the rest."""

QP_STATUS_PHRASES = {
    QP_OK: "solved by muscles alone; reserves are zero",
    QP_RESERVES_USED: "infeasible for muscles alone (proven); reserve torques carry the rest",
    QP_RESERVES_FALLBACK: (
        "muscles alone not solved within the iteration limit (at or near the edge of what they can produce); "
        "reserve torques carry the rest"
    ),
    QP_MAX_ITER: "reserve-augmented QP not converged within the iteration limit; last iterate returned",
    QP_BAD_INPUT: "bad input (shape, NaN, weight <= 0, lo > hi or reserve_weight <= 0); outputs are NaN",
    QP_UNSTABLE: "(or-ed into another status) the stability rows could not be met; the stability slack carries the "
                 "rest",
}
RESERVE_STATUSES = (QP_RESERVES_USED, QP_RESERVES_FALLBACK, QP_MAX_ITER)

DEFAULT_RESERVE_WEIGHT = 1.0e16
"""Reserve cost per (N m)**2, in the units of ``w F**2`` (Pa**2 for stress-squared weights)."""

MAX_NEWTON_ITERATIONS = 50
"""Newton iterations allowed in each phase."""
RESIDUAL_RTOL = 1.0e-12
"""Converged when ``|D - B F - r|_inf <= RESIDUAL_RTOL * max_k (|D_k| + sum_j |B_kj F_j| + |r_k|)``."""
STALL_RTOL = 1.0e-8
"""Reserve phase only: a residual below this (relative, as above) that stops decreasing counts as converged."""
FARKAS_RTOL = 1.0e-9
"""A separating direction must beat round-off by this relative margin to count as a proof."""
PIVOT_FLOOR_RTOL = 1.0e-15
HARD_SHIFT_RTOL = 1.0e-12
"""Phase 1 adds ``min(1/(2 reserve_weight), HARD_SHIFT_RTOL * trace(B W^-1 B^T)/2)`` to the Jacobian's diagonal."""
REBASE_RATIO = 1.0e-6
"""``lam`` is held as ``base + mu``; a step's ``mu`` is folded into ``base`` unless ``|mu| <= REBASE_RATIO |base|``."""

_CONVERGED = 0
_PROVEN_INFEASIBLE = 1
_NOT_CONVERGED = 2

_INV_2W = 0
"""Rows of the per-solve scratch (``_N_SCRATCH`` x n): ``1/(2 w_j)``; ``c_j = b_j . lam`` at the last
evaluation; a line search's entry and exit ``t`` of the muscle's free interval and its curvature
``(b_j . d)**2 / (2 w_j)`` (NaN entry and exit when ``b_j . d = 0``: no breakpoint)."""
_C = 1
_T_ENTER = 2
_T_EXIT = 3
_CURVATURE = 4
_N_SCRATCH = 5


@njit(cache=True, error_model="numpy", forceinline=True)
def _solve_spd3(a00, a01, a02, a11, a12, a22, b0, b1, b2):
    """Solve the symmetric positive definite 3 x 3 system ``A x = b`` by LDL^T, pivots floored at round-off."""
    floor = PIVOT_FLOOR_RTOL * (a00 + a11 + a22)
    d0 = max(a00, floor)
    l10 = a01 / d0
    l20 = a02 / d0
    d1 = max(a11 - l10 * a01, floor)
    l21 = (a12 - l20 * a01) / d1
    d2 = max(a22 - l20 * a02 - l21 * l21 * d1, floor)
    y1 = b1 - l10 * b0
    y2 = b2 - l20 * b0 - l21 * y1
    x2 = y2 / d2
    x1 = y1 / d1 - l21 * x2
    x0 = b0 / d0 - l10 * x1 - l20 * x2
    return x0, x1, x2


@njit(cache=True, error_model="numpy", forceinline=True)
def _dot_split(b0, b1, b2, base, mu):
    """``b . (base + mu)`` as ``b . base + b . mu``, so that a small ``mu`` is not lost against a large ``base``."""
    return (b0 * base[0] + b1 * base[1] + b2 * base[2]) + (b0 * mu[0] + b1 * mu[1] + b2 * mu[2])


@njit(cache=True, error_model="numpy", forceinline=True)
def _evaluate(B, D, lo, hi, base, mu, rho, all_free, F, scratch):
    """Write ``F = clip(B^T lam / 2w, lo, hi)`` (and ``c = B^T lam`` to ``scratch``) and return the Newton data
    at ``lam = base + mu``.

    Returns the free-set Jacobian ``H`` (h00, h01, h02, h11, h12, h22; every muscle counted when ``all_free``),
    the residual ``e = D - B F - rho lam`` (rho = 1/(2 reserve_weight) with reserves, 0 without), the
    residual scale ``max_k (|D_k| + sum_j |B_kj F_j| + |rho lam_k|)``, and the Farkas gap
    ``lam . D - sum_j max(lo_j c_j, hi_j c_j)`` (``c = B^T lam``) with its round-off scale.
    """
    l0, l1, l2 = base[0] + mu[0], base[1] + mu[1], base[2] + mu[2]
    h00 = h01 = h02 = h11 = h12 = h22 = 0.0
    bf0 = bf1 = bf2 = 0.0
    s0 = s1 = s2 = 0.0
    gap = l0 * D[0] + l1 * D[1] + l2 * D[2]
    gap_scale = abs(l0 * D[0]) + abs(l1 * D[1]) + abs(l2 * D[2])
    for j in range(F.shape[0]):
        b0, b1, b2 = B[0, j], B[1, j], B[2, j]
        c = _dot_split(b0, b1, b2, base, mu)
        scratch[_C, j] = c
        inv2w = scratch[_INV_2W, j]
        s = c * inv2w
        if s < lo[j]:
            f = lo[j]
        elif s > hi[j]:
            f = hi[j]
        else:
            f = s
        F[j] = f
        if all_free or lo[j] <= s <= hi[j]:
            h00 += b0 * b0 * inv2w
            h01 += b0 * b1 * inv2w
            h02 += b0 * b2 * inv2w
            h11 += b1 * b1 * inv2w
            h12 += b1 * b2 * inv2w
            h22 += b2 * b2 * inv2w
        bf0 += b0 * f
        bf1 += b1 * f
        bf2 += b2 * f
        s0 += abs(b0 * f)
        s1 += abs(b1 * f)
        s2 += abs(b2 * f)
        if c != 0.0:
            support = max(lo[j] * c, hi[j] * c)
            gap -= support
            gap_scale += abs(support)
    e0 = D[0] - bf0 - rho * base[0] - rho * mu[0]
    e1 = D[1] - bf1 - rho * base[1] - rho * mu[1]
    e2 = D[2] - bf2 - rho * base[2] - rho * mu[2]
    scale = max(
        abs(D[0]) + s0 + abs(rho * l0),
        max(abs(D[1]) + s1 + abs(rho * l1), abs(D[2]) + s2 + abs(rho * l2)),
    )
    return h00, h01, h02, h11, h12, h22, e0, e1, e2, scale, gap, gap_scale


@njit(cache=True, error_model="numpy", forceinline=True)
def _clip_integral(c, delta, two_w, lo, hi):
    """``integral_0^delta clip((c + y) / two_w, lo, hi) dy`` (N m), exact, without forming ``c + delta``."""
    if delta == 0.0:
        return 0.0
    if delta > 0.0:
        y0, y1, sign = 0.0, delta, 1.0
    else:
        y0, y1, sign = delta, 0.0, -1.0
    o_lo = two_w * lo - c
    o_hi = two_w * hi - c
    total = 0.0
    if y0 < o_lo:
        total += lo * (min(y1, o_lo) - y0)
    if y1 > o_hi:
        total += hi * (y1 - max(y0, o_hi))
    p0 = max(y0, o_lo)
    p1 = min(y1, o_hi)
    if p1 > p0:
        total += (p1 - p0) * (c + 0.5 * (p0 + p1)) / two_w
    return sign * total


@njit(cache=True, error_model="numpy", forceinline=True)
def _dual_increment(B, D, weights, lo, hi, base, mu, d0, d1, d2, t, rho):
    """``g(lam + t d) - g(lam)``, ``lam = base + mu``, for the dual with reserve term ``-rho |lam|^2 / 2``."""
    l0, l1, l2 = base[0] + mu[0], base[1] + mu[1], base[2] + mu[2]
    lin = t * (d0 * D[0] + d1 * D[1] + d2 * D[2])
    res = rho * t * (l0 * d0 + l1 * d1 + l2 * d2 + 0.5 * t * (d0 * d0 + d1 * d1 + d2 * d2))
    inc = lin - res
    for j in range(weights.shape[0]):
        b0, b1, b2 = B[0, j], B[1, j], B[2, j]
        c = _dot_split(b0, b1, b2, base, mu)
        delta = t * (b0 * d0 + b1 * d1 + b2 * d2)
        inc -= _clip_integral(c, delta, 2.0 * weights[j], lo[j], hi[j])
    return inc


@njit(cache=True, error_model="numpy", forceinline=True)
def _smooth_increment(D, lam, d, rho):
    """The muscle-free part of :func:`_dual_increment` for ``t = 1``: ``d . D - rho (lam . d + |d|^2 / 2)``."""
    lin = d[0] * D[0] + d[1] * D[1] + d[2] * D[2]
    return lin - rho * (lam[0] * d[0] + lam[1] * d[1] + lam[2] * d[2] + 0.5 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]))


@njit(cache=True, error_model="numpy", forceinline=True)
def _dual_increments3(B, D, weights, lo, hi, lam, step_a, step_b, step_c, rho):
    """:func:`_dual_increment` (``t = 1``, ``mu = 0``) for three steps from the same ``lam``, in one pass."""
    inc_a = _smooth_increment(D, lam, step_a, rho)
    inc_b = _smooth_increment(D, lam, step_b, rho)
    inc_c = _smooth_increment(D, lam, step_c, rho)
    zero = (0.0, 0.0, 0.0)
    for j in range(weights.shape[0]):
        b0, b1, b2 = B[0, j], B[1, j], B[2, j]
        c = _dot_split(b0, b1, b2, lam, zero)
        two_w = 2.0 * weights[j]
        inc_a -= _clip_integral(c, b0 * step_a[0] + b1 * step_a[1] + b2 * step_a[2], two_w, lo[j], hi[j])
        inc_b -= _clip_integral(c, b0 * step_b[0] + b1 * step_b[1] + b2 * step_b[2], two_w, lo[j], hi[j])
        inc_c -= _clip_integral(c, b0 * step_c[0] + b1 * step_c[1] + b2 * step_c[2], two_w, lo[j], hi[j])
    return inc_a, inc_b, inc_c


@njit(cache=True, error_model="numpy", forceinline=True)
def _walk_breakpoints(t_enter, t_exit, kappa, smooth, curvature, t_next, slope):
    """The maximiser ``t > 0`` of a concave piecewise-quadratic function along a line, from its slope > 0 at
    ``t = 0``: muscle j adds curvature ``kappa[j]`` while ``t_enter[j] <= t < t_exit[j]`` (NaN: never), the rest
    is ``smooth``; ``curvature`` and ``t_next`` (the first breakpoint after 0) as at ``t = 0``.  Walks the
    breakpoints until the slope changes sign; ``max(t_last, 1)`` if it never does (unbounded)."""
    n = t_enter.shape[0]
    t = 0.0
    for _ in range(2 * n + 1):
        if curvature > 0.0 and t + slope / curvature <= t_next:
            return t + slope / curvature
        if t_next == np.inf:
            return max(t, 1.0)
        slope -= curvature * (t_next - t)
        t = t_next
        if slope <= 0.0:
            return t
        curvature = smooth
        t_next = np.inf
        for j in range(n):
            if t_enter[j] <= t < t_exit[j]:
                curvature += kappa[j]
            if t < t_enter[j] < t_next:
                t_next = t_enter[j]
            if t < t_exit[j] < t_next:
                t_next = t_exit[j]
    return t


@njit(cache=True, error_model="numpy", forceinline=True)
def _breakpoint_into(j, delta, c, two_w, lo, hi, t_enter, t_exit, kappa, curvature, t_next):
    """Muscle j's breakpoints along a line search (:func:`_line_maximum`): with ``c = b_j . lam`` and the
    direction's ``delta = b_j . d``, the t at which it enters and leaves its free interval (NaN when ``delta = 0``)
    into ``t_enter``, ``t_exit`` and its curvature ``delta**2 / two_w`` into ``kappa``.  Returns the curvature at
    t = 0 and the first breakpoint after 0, updated from ``curvature`` and ``t_next``."""
    if delta == 0.0:
        t_enter[j] = np.nan
        t_exit[j] = np.nan
        kappa[j] = 0.0
    else:
        t_lo = (two_w * lo - c) / delta
        t_hi = (two_w * hi - c) / delta
        a, b = (t_lo, t_hi) if delta > 0.0 else (t_hi, t_lo)
        k = delta * delta / two_w
        t_enter[j] = a
        t_exit[j] = b
        kappa[j] = k
        if a <= 0.0 < b:
            curvature += k
        if 0.0 < a < t_next:
            t_next = a
        if 0.0 < b < t_next:
            t_next = b
    return curvature, t_next


@njit(cache=True, error_model="numpy", forceinline=True)
def _line_maximum(B, weights, lo, hi, scratch, d0, d1, d2, slope, rho):
    """Exact maximiser ``t > 0`` of the dual along ``lam + t d``, given its slope ``slope > 0`` at ``t = 0``.

    The slope ``d . (D - B F(lam + t d)) - rho d . (lam + t d)`` is piecewise linear and decreasing in ``t``;
    walk its breakpoints (a muscle entering or leaving its bounds) until it changes sign.  Each muscle's
    breakpoints and curvature are computed once, from ``c = B^T lam`` in ``scratch`` (left by
    :func:`_evaluate`), in the first pass.  If the dual grows without bound along ``d`` (possible only
    without reserves, ``rho = 0``), return ``max(t_last, 1)``.
    """
    n = weights.shape[0]
    dd = d0 * d0 + d1 * d1 + d2 * d2
    curvature = rho * dd
    t_next = np.inf
    t_enter, t_exit, kappa = scratch[_T_ENTER], scratch[_T_EXIT], scratch[_CURVATURE]
    for j in range(n):
        delta = B[0, j] * d0 + B[1, j] * d1 + B[2, j] * d2
        curvature, t_next = _breakpoint_into(j, delta, scratch[_C, j], 2.0 * weights[j], lo[j], hi[j], t_enter,
                                             t_exit, kappa, curvature, t_next)
    return _walk_breakpoints(t_enter, t_exit, kappa, rho * dd, curvature, t_next, slope)


@njit(cache=True, error_model="numpy", forceinline=True)
def _newton(B, D, weights, lo, hi, lam, F, scratch, shift, rho, prove_infeasible, accept_stall):
    """Semismooth Newton ascent on the dual from ``lam`` (updated in place); ``F`` is left at ``F(lam)``.

    ``shift`` is added to the Jacobian's diagonal, ``rho`` is the reserve term of the dual (0 for the hard
    QP).  Each step is the exact maximum of the dual along the Newton direction.  ``lam`` is carried as
    ``base + mu`` so that the last small steps are resolved even when ``|lam|`` is large and nearly
    orthogonal to a free muscle's ``b_j`` (reserves with a large weight).  With ``accept_stall`` a residual
    below ``STALL_RTOL`` that no longer decreases counts as converged (round-off floor of an ill-conditioned
    Jacobian).  Returns (outcome, iterations, e0, e1, e2, gap): the last residual ``e`` and Farkas gap (N m,
    cost units) at the returned ``lam``.
    """
    base = (lam[0], lam[1], lam[2])
    mu = (0.0, 0.0, 0.0)
    cold = base[0] == 0.0 and base[1] == 0.0 and base[2] == 0.0
    outcome = _NOT_CONVERGED
    it = 0
    previous = np.inf
    while True:
        h00, h01, h02, h11, h12, h22, e0, e1, e2, scale, gap, gap_scale = _evaluate(
            B, D, lo, hi, base, mu, rho, cold and it == 0, F, scratch
        )
        residual = max(abs(e0), max(abs(e1), abs(e2)))
        if residual <= RESIDUAL_RTOL * scale or (
            accept_stall and residual >= previous and residual <= STALL_RTOL * scale
        ):
            outcome = _CONVERGED
            break
        previous = residual
        if prove_infeasible and gap > FARKAS_RTOL * gap_scale:
            outcome = _PROVEN_INFEASIBLE
            break
        if it == MAX_NEWTON_ITERATIONS:
            break
        it += 1
        d0, d1, d2 = _solve_spd3(h00 + shift, h01, h02, h11 + shift, h12, h22 + shift, e0, e1, e2)
        slope = e0 * d0 + e1 * d1 + e2 * d2
        if not slope > 0.0:
            break
        t = _line_maximum(B, weights, lo, hi, scratch, d0, d1, d2, slope, rho)
        mu = (mu[0] + t * d0, mu[1] + t * d1, mu[2] + t * d2)
        mu_size = max(abs(mu[0]), max(abs(mu[1]), abs(mu[2])))
        if mu_size > REBASE_RATIO * max(abs(base[0]), max(abs(base[1]), abs(base[2]))):
            base = (base[0] + mu[0], base[1] + mu[1], base[2] + mu[2])
            mu = (0.0, 0.0, 0.0)
    lam[0], lam[1], lam[2] = base[0] + mu[0], base[1] + mu[1], base[2] + mu[2]
    return outcome, it, e0, e1, e2, gap


@njit(cache=True, error_model="numpy", forceinline=True)
def _valid_input(B, D, weights, lo, hi, reserve_weight, F_out, reserve_out, lam):
    n = weights.shape[0]
    if B.shape[0] != N_DOF or B.shape[1] != n or D.shape[0] != N_DOF or lam.shape[0] != N_DOF:
        return False
    if lo.shape[0] != n or hi.shape[0] != n or F_out.shape[0] != n or reserve_out.shape[0] != N_DOF:
        return False
    if not (np.isfinite(reserve_weight) and reserve_weight > 0.0):
        return False
    for k in range(N_DOF):
        if not np.isfinite(D[k]):
            return False
    for j in range(n):
        if not (np.isfinite(weights[j]) and weights[j] > 0.0):
            return False
        if np.isnan(lo[j]) or np.isnan(hi[j]) or lo[j] > hi[j] or lo[j] == np.inf or hi[j] == -np.inf:
            return False
        for k in range(N_DOF):
            if not np.isfinite(B[k, j]):
                return False
    return True


@njit(cache=True, error_model="numpy", forceinline=True)
def solve_load_sharing(B, D, weights, lo, hi, reserve_weight, lam, F_out, reserve_out):
    """Solve the load-sharing QP, with reserve torques if muscles alone cannot produce ``D``.

    B (3, n) quasi-moment arms, m; D (3,) generalized force, N m; weights (n,) > 0, cost per N**2;
    lo, hi (n,) force bounds, N; reserve_weight > 0, cost per (N m)**2.  Rows of B and entries of D are the
    generalized coordinates (module docstring).  lam (3,) in/out: warm-start multipliers (zeros for a cold
    start, NaN reset to zeros), the solution's on return.  F_out (n,) receives the forces (N), reserve_out
    (3,) the reserve torques (N m, zero unless reserves were needed).

    Returns (status, iterations): a ``QP_*`` code and the Newton iterations used over both phases.
    """
    return _solve_load_sharing(B, D, weights, lo, hi, reserve_weight, lam, F_out, reserve_out,
                               np.empty((_N_SCRATCH, weights.shape[0])))


@njit(cache=True, error_model="numpy", forceinline=True)
def _solve_load_sharing(B, D, weights, lo, hi, reserve_weight, lam, F_out, reserve_out, scratch):
    """:func:`solve_load_sharing` in ``scratch`` (_N_SCRATCH, n), whose contents are overwritten."""
    if not _valid_input(B, D, weights, lo, hi, reserve_weight, F_out, reserve_out, lam):
        F_out[:] = np.nan
        reserve_out[:] = np.nan
        return QP_BAD_INPUT, 0
    if not (np.isfinite(lam[0]) and np.isfinite(lam[1]) and np.isfinite(lam[2])):
        lam[:] = 0.0
    rho = 0.5 / reserve_weight
    trace = 0.0
    for j in range(weights.shape[0]):
        inv2w = 0.5 / weights[j]
        scratch[_INV_2W, j] = inv2w
        trace += (B[0, j] * B[0, j] + B[1, j] * B[1, j] + B[2, j] * B[2, j]) * inv2w
    shift = min(rho, HARD_SHIFT_RTOL * trace) if trace > 0.0 else rho
    zero = (0.0, 0.0, 0.0)
    start = (lam[0], lam[1], lam[2])
    if start != zero and _dual_increment(B, D, weights, lo, hi, start, zero, -start[0], -start[1], -start[2], 1.0,
                                         0.0) > 0.0:
        lam[:] = 0.0
    warm = (lam[0], lam[1], lam[2])
    outcome, iters_hard, e0, e1, e2, gap = _newton(B, D, weights, lo, hi, lam, F_out, scratch, shift, 0.0, True, False)
    if outcome == _CONVERGED:
        reserve_out[:] = 0.0
        return QP_OK, iters_hard
    step = (lam[0] - warm[0], lam[1] - warm[1], lam[2] - warm[2])
    if outcome == _PROVEN_INFEASIBLE:
        step_r = (e0 / rho - warm[0], e1 / rho - warm[1], e2 / rho - warm[2])
        sigma = gap / (rho * (lam[0] * lam[0] + lam[1] * lam[1] + lam[2] * lam[2]))
        lam_s = (sigma * lam[0], sigma * lam[1], sigma * lam[2])
        step_s = (lam_s[0] - warm[0], lam_s[1] - warm[1], lam_s[2] - warm[2])
        gain_hard, gain_r, gain_s = _dual_increments3(B, D, weights, lo, hi, warm, step, step_r, step_s, rho)
    else:
        lam_s = zero
        gain_r = gain_s = -np.inf
        gain_hard = _dual_increment(B, D, weights, lo, hi, warm, zero, step[0], step[1], step[2], 1.0, rho)
    if gain_s > 0.0 and not gain_s < gain_hard and not gain_s < gain_r:
        lam[0], lam[1], lam[2] = lam_s
    elif gain_r > 0.0 and not gain_r < gain_hard:
        lam[0], lam[1], lam[2] = e0 / rho, e1 / rho, e2 / rho
    elif not gain_hard > 0.0:
        lam[0], lam[1], lam[2] = warm
    outcome_reserve, iters_reserve, _, _, _, _ = _newton(B, D, weights, lo, hi, lam, F_out, scratch, rho, rho, False,
                                                         True)
    for k in range(N_DOF):
        torque = 0.0
        for j in range(F_out.shape[0]):
            torque += B[k, j] * F_out[j]
        reserve_out[k] = D[k] - torque
    if outcome_reserve != _CONVERGED:
        status = QP_MAX_ITER
    elif outcome == _PROVEN_INFEASIBLE:
        status = QP_RESERVES_USED
    else:
        status = QP_RESERVES_FALLBACK
    return status, iters_hard + iters_reserve


class LoadSharingResult(NamedTuple):
    """Solution of the load-sharing QP.

    forces (n,) muscle tensions, N; reserves (3,) reserve generalized torques, N m (zero when ``status`` is
    ``QP_OK``); status a ``QP_*`` code; iterations Newton iterations; multipliers (3,) the equality
    multipliers ``lam``, cost per N m (pass them back as ``lam0`` to warm-start the next solve).
    """

    forces: np.ndarray
    reserves: np.ndarray
    status: int
    iterations: int
    multipliers: np.ndarray

    @property
    def reserves_used(self) -> bool:
        """True when muscles alone did not produce ``D`` and reserves carry part of it."""
        return self.status in RESERVE_STATUSES

    @property
    def message(self) -> str:
        return QP_STATUS_PHRASES[self.status]


def stress_squared_weights(pcsa):
    """Weights ``1/PCSA**2`` (m^-4) that make ``sum w F**2`` the sum of squared muscle stresses (Pa**2)."""
    pcsa = np.asarray(pcsa, dtype=np.float64)
    if pcsa.ndim != 1 or not np.all(np.isfinite(pcsa)) or np.any(pcsa <= 0.0):
        raise InputError("stress_squared_weights(pcsa)", "a 1-D array of finite PCSA > 0 (m^2)", repr(pcsa))
    return 1.0 / pcsa**2


def _as_array(name, value, ndim):
    array = np.ascontiguousarray(value, dtype=np.float64)
    if array.ndim != ndim:
        raise InputError(f"load_sharing({name})", f"a {ndim}-D array", f"shape {array.shape}")
    return array


def _first_bad(name, bad, values, expected):
    if np.any(bad):
        j = int(np.flatnonzero(bad)[0])
        raise InputError(f"load_sharing({name}[{j}])", expected, repr(float(values[j])))


def _raise_bad_input(B, D, weights, lo, hi, reserve_weight, lam):
    """Raise the :class:`InputError` that names what the kernel rejected (called only after QP_BAD_INPUT)."""
    n = B.shape[1]
    if B.shape[0] != N_DOF:
        raise InputError("load_sharing(B)", f"shape ({N_DOF}, n_muscles)", f"shape {B.shape}")
    for name, array, size in (("D", D, N_DOF), ("weights", weights, n), ("lo", lo, n), ("hi", hi, n),
                              ("lam0", lam, N_DOF)):
        if array.shape != (size,):
            raise InputError(f"load_sharing({name})", f"shape ({size},)", f"shape {array.shape}")
    if not np.all(np.isfinite(B)):
        raise InputError("load_sharing(B)", "finite moment arms", "NaN or inf")
    _first_bad("D", ~np.isfinite(D), D, "a finite number")
    _first_bad("weights", ~(np.isfinite(weights) & (weights > 0.0)), weights, "a finite weight > 0")
    _first_bad("lo", np.isnan(lo) | (lo == np.inf), lo, "a number < inf")
    _first_bad("hi", np.isnan(hi) | (hi == -np.inf), hi, "a number > -inf")
    _first_bad("lo", lo > hi, lo, "lo <= hi")
    if not (np.isfinite(reserve_weight) and reserve_weight > 0.0):
        raise InputError("load_sharing(reserve_weight)", "a finite weight > 0", repr(reserve_weight))
    raise InputError("load_sharing", "input the kernel accepts", "input it rejected")


def load_sharing(B, D, weights, lo, hi, reserve_weight=DEFAULT_RESERVE_WEIGHT, lam0=None) -> LoadSharingResult:
    """Solve the load-sharing QP (module docstring; kernel :func:`solve_load_sharing`), raising on bad input.

    B (3, n) quasi-moment arms, m; D (3,) generalized force, N m; weights (n,) > 0; lo, hi (n,) force
    bounds, N (may be infinite, ``lo <= hi``); reserve_weight > 0, cost per (N m)**2; lam0 (3,) warm start
    (``multipliers`` of a previous result) or None (or NaN) for a cold start.  The kernel checks the input;
    when it reports ``QP_BAD_INPUT`` an :class:`InputError` names the argument and entry at fault.
    """
    B = _as_array("B", B, 2)
    D = _as_array("D", D, 1)
    weights = _as_array("weights", weights, 1)
    lo = _as_array("lo", lo, 1)
    hi = _as_array("hi", hi, 1)
    lam = np.zeros(N_DOF) if lam0 is None else _as_array("lam0", lam0, 1).copy()
    reserve_weight = float(reserve_weight)
    forces = np.empty(B.shape[1])
    reserves = np.empty(N_DOF)
    status, iterations = solve_load_sharing(B, D, weights, lo, hi, reserve_weight, lam, forces, reserves)
    if status == QP_BAD_INPUT:
        _raise_bad_input(B, D, weights, lo, hi, reserve_weight, lam)
    return LoadSharingResult(forces, reserves, int(status), int(iterations), lam)


# ----- load sharing with linear inequalities (the glenoid stability condition) ------------------------------------

STABILITY_FEASIBILITY_RTOL = 1.0e-12
"""A row ``n_k . f >= 0`` (the force ``f = force0 + sum_j F_j u_j``, :func:`solve_load_sharing_stable`) counts as met
when ``n_k . f >= -STABILITY_FEASIBILITY_RTOL * sum_i |n_ki| (|force0_i| + sum_j |F_j u_ji|)``, the round-off bound of
forming ``n_k . f``."""
DEFAULT_STABILITY_WEIGHT = 1.0e18
"""Cost per N**2 of the stability slack, in the units of ``w F**2``: a slack of 0.1 N costs as much as a reserve
torque of 1 N m (:data:`DEFAULT_RESERVE_WEIGHT`), so reserves carry torque before the force leaves the cone."""


@njit(cache=True, error_model="numpy", forceinline=True)
def _violated_row(normals, pulls, force0, F):
    """The most violated row k of ``normals_k . f >= 0`` for the force ``f = force0 + sum_j F_j pulls_j`` (the
    smallest ``normals_k . f``), -1 when every row is met to round-off (:data:`STABILITY_FEASIBILITY_RTOL`)."""
    p0 = p1 = p2 = 0.0
    a0, a1, a2 = abs(force0[0]), abs(force0[1]), abs(force0[2])
    for j in range(F.shape[0]):
        p0 += F[j] * pulls[j, 0]
        p1 += F[j] * pulls[j, 1]
        p2 += F[j] * pulls[j, 2]
        a0 += abs(F[j] * pulls[j, 0])
        a1 += abs(F[j] * pulls[j, 1])
        a2 += abs(F[j] * pulls[j, 2])
    worst = -1
    lowest = 0.0
    for k in range(normals.shape[0]):
        n0, n1, n2 = normals[k, 0], normals[k, 1], normals[k, 2]
        value = n0 * (p0 + force0[0]) + n1 * (p1 + force0[1]) + n2 * (p2 + force0[2])
        if value < lowest and value < -STABILITY_FEASIBILITY_RTOL * (abs(n0) * a0 + abs(n1) * a1 + abs(n2) * a2):
            worst = k
            lowest = value
    return worst


@njit(cache=True, error_model="numpy", forceinline=True)
def _stacked_row(B, normals, pulls, i, j):
    """Entry (i, j) of the stacked ``[B; C]``, ``C = normals pulls^T`` formed where it is read: the solver reads
    only the rows of the support and the violated ones."""
    if i < N_DOF:
        return B[i, j]
    k = i - N_DOF
    return normals[k, 0] * pulls[j, 0] + normals[k, 1] * pulls[j, 1] + normals[k, 2] * pulls[j, 2]


# Columns of the stacked solver's scratch (rows: max(n, m, _N_SCRATCH), m = 3 + rows): per dual entry the
# gradient, its row scale, the Newton right-hand side (then step), the free entries' indices, a projected step,
# ``base`` and ``mu``; per muscle ``c = Bt^T y``, a line search's entry and exit t and curvature, and one row's
# coefficients for :func:`_newton_facet`; per row its right-hand side ``d``; then the blocks: the Jacobian
# (m x m), the free entries' rows of ``Bt`` gathered (m x n) and the scratch of the QP without rows (_N_SCRATCH x n).
_GRAD, _ROW_SCALE, _RHS, _IDX, _PROJECTED, _BASE, _MU, _CJ, _ENTER, _EXIT, _KAPPA, _D, _FACET = range(13)
_N_STACKED_COLUMNS = 13


def stable_work_shape(n_muscles: int, n_rows: int) -> tuple[int, int]:
    """Shape of the scratch :func:`solve_load_sharing_stable` needs for n muscles and that many rows."""
    m = N_DOF + n_rows
    return max(n_muscles, m, _N_SCRATCH), _N_STACKED_COLUMNS + m + 2 * n_muscles


@njit(cache=True, error_model="numpy")
def _newton_stacked(B, e, D, d, pulls, normals, weights, lo, hi, F, rho_r, rho_s, shift, prove_infeasible,
                    stall_rtol, work):
    """Projected semismooth Newton ascent on the dual of the load-sharing QP with rows ``C F >= d``.

    The dual unknown is ``y = base + mu`` (columns of ``work``, updated in place): the equality multipliers
    ``lam`` (first 3) and the row multipliers ``nu >= 0`` (the rest).  ``F = clip(Bt^T y / 2w, lo, hi)`` with the
    stacked ``Bt = [B; C]``, gradient ``(D, d) - Bt F - (rho_r lam, rho_s (e . nu) e)`` (the reserve and slack
    terms, zero for the hard QP; ``e`` (p,) the slack's coefficient in each row).  A row multiplier at zero is
    held there, except that of the most violated row (largest gradient > 0), which enters.  The Newton step
    (Jacobian ``sum_{free j} bt_j bt_j^T / 2w`` plus the reserve and slack curvature and ``shift``, on the
    entries not held, whose rows of ``Bt`` are gathered first) goes to the exact maximum of the dual along it
    (:func:`_line_maximum_stacked`), stopped where a multiplier reaches zero, or projected onto ``nu >= 0`` if
    that gains more.  Converged when every free entry of the gradient is within :data:`RESIDUAL_RTOL` of its
    row's scale ``|(D, d)_i| + sum_j |Bt_ij F_j|`` plus its reserve or slack term (floored at
    :data:`ROW_SCALE_FLOOR` of the largest; a met row at zero multiplier is not measured), or below
    ``stall_rtol`` and no longer decreasing.  Returns (outcome, iterations, gap) as :func:`_newton`, the Farkas
    gap ``y . (D, d) - sum_j max(lo_j c_j, hi_j c_j)`` last.  ``C = normals pulls^T``
    (:func:`solve_load_sharing_stable`) is not stored: ``C F`` is formed as the normals times ``pulls^T F``, a row
    of C where the solver reads it (:func:`_stacked_row`).  ``work``: scratch of :func:`stable_work_shape`.
    """
    m = N_DOF + normals.shape[0]
    outcome = _NOT_CONVERGED
    it = 0
    previous = np.inf
    gap = 0.0
    while True:
        n_free, ev, gap, gap_scale = _stacked_gradient(B, e, D, d, pulls, normals, weights, lo, hi, F, rho_r,
                                                       rho_s, work)
        residual, entering = _stacked_residual(work, m)
        if residual <= RESIDUAL_RTOL or (residual >= previous and residual <= stall_rtol):
            outcome = _CONVERGED
            break
        previous = residual
        if prove_infeasible and gap > FARKAS_RTOL * gap_scale:
            outcome = _PROVEN_INFEASIBLE
            break
        if it == MAX_STACKED_ITERATIONS:
            break
        it += 1
        n_free, slope = _stacked_direction(B, normals, pulls, e, weights, lo, hi, n_free, entering, rho_r, rho_s,
                                           shift, work)
        if not slope > 0.0:
            break
        _stacked_step(e, D, d, weights, lo, hi, n_free, slope, ev, rho_r, rho_s, work)
    return outcome, it, gap


@njit(cache=True, error_model="numpy", forceinline=True)
def _stacked_gradient(B, e, D, d, pulls, normals, weights, lo, hi, F, rho_r, rho_s, work):
    """The stacked dual at ``y = base + mu`` (:func:`_newton_stacked`): the support (``lam`` and the positive
    ``nu``) gathered into ``idx`` and its rows of ``Bt`` into ``G``, ``F(y)``, ``c = Bt^T y``, the gradient and
    the scale of each row the residual measures (:func:`_measured`).  Returns (entries in the support, ``e . nu``,
    the Farkas gap and its round-off scale)."""
    n = weights.shape[0]
    p = normals.shape[0]
    m = N_DOF + p
    grad, row_scale, idx = work[:m, _GRAD], work[:m, _ROW_SCALE], work[:m, _IDX]
    base, mu = work[:m, _BASE], work[:m, _MU]
    cj = work[:n, _CJ]
    G = work[:m, _N_STACKED_COLUMNS + m:_N_STACKED_COLUMNS + m + n]
    n_free = 0
    for i in range(m):
        if i < N_DOF or base[i] + mu[i] > 0.0:
            idx[n_free] = i
            for j in range(n):
                G[n_free, j] = _stacked_row(B, normals, pulls, i, j)
            n_free += 1
    gap = 0.0
    gap_scale = 0.0
    ev = 0.0
    ev_mu = 0.0
    for k in range(p):
        ev += e[k] * base[N_DOF + k]
        ev_mu += e[k] * mu[N_DOF + k]
    ev += ev_mu
    for i in range(m):
        target = D[i] if i < N_DOF else d[i - N_DOF]
        smooth = rho_r * base[i] + rho_r * mu[i] if i < N_DOF else rho_s * e[i - N_DOF] * ev
        grad[i] = target - smooth
        row_scale[i] = abs(target) + abs(smooth)
        y_i = base[i] + mu[i]
        gap += y_i * target
        gap_scale += abs(y_i * target)
    pull0 = pull1 = pull2 = 0.0
    for j in range(n):
        c0 = 0.0
        c1 = 0.0
        for a in range(n_free):
            i = int(idx[a])
            c0 += G[a, j] * base[i]
            c1 += G[a, j] * mu[i]
        c = c0 + c1
        cj[j] = c
        s = c * 0.5 / weights[j]
        f = lo[j] if s < lo[j] else min(s, hi[j])
        F[j] = f
        if c != 0.0:
            support = max(lo[j] * c, hi[j] * c)
            gap -= support
            gap_scale += abs(support)
        for i in range(N_DOF):
            a_ij = B[i, j] * f
            grad[i] -= a_ij
            row_scale[i] += abs(a_ij)
        pull0 += f * pulls[j, 0]
        pull1 += f * pulls[j, 1]
        pull2 += f * pulls[j, 2]
    for k in range(p):
        i = N_DOF + k
        grad[i] -= normals[k, 0] * pull0 + normals[k, 1] * pull1 + normals[k, 2] * pull2
        if _measured(i, grad[i], base[i] + mu[i]):
            size = row_scale[i]
            for j in range(n):
                size += abs(_stacked_row(B, normals, pulls, i, j) * F[j])
            row_scale[i] = size
    return n_free, ev, gap, gap_scale


@njit(cache=True, error_model="numpy", forceinline=True)
def _measured(i, grad_i, y_i):
    """Whether the residual measures entry i of the stacked gradient: a torque row, a row in the support
    (``nu_i > 0``) or a violated row (gradient > 0); a met row whose multiplier is zero is not."""
    return i < N_DOF or y_i > 0.0 or grad_i > 0.0


@njit(cache=True, error_model="numpy", forceinline=True)
def _stacked_residual(work, m):
    """The largest measured entry of the gradient (:func:`_measured`) relative to its row's scale (floored at
    :data:`ROW_SCALE_FLOOR` of the largest measured row's), and the most violated row held at zero (-1: none),
    from :func:`_stacked_gradient`'s work."""
    grad, row_scale, base, mu = work[:m, _GRAD], work[:m, _ROW_SCALE], work[:m, _BASE], work[:m, _MU]
    scale = 0.0
    for i in range(m):
        if _measured(i, grad[i], base[i] + mu[i]):
            scale = max(scale, row_scale[i])
    residual = 0.0
    entering = -1
    for i in range(m):
        at_zero = i >= N_DOF and base[i] + mu[i] <= 0.0
        if _measured(i, grad[i], base[i] + mu[i]):
            residual = max(residual, abs(grad[i]) / max(row_scale[i], ROW_SCALE_FLOOR * scale))
        if at_zero and grad[i] > 0.0 and (entering < 0 or grad[i] > grad[entering]):
            entering = i  # of the violated rows at zero multiplier only the most violated enters the step
    return residual, entering


@njit(cache=True, error_model="numpy", forceinline=True)
def _stacked_direction(B, normals, pulls, e, weights, lo, hi, n_free, entering, rho_r, rho_s, shift, work):
    """The Newton direction on the support plus the ``entering`` row (held instead if its step would go
    negative) into the RHS column.  Returns (entries in the step, the dual's slope along it; <= 0: no ascent)."""
    n = weights.shape[0]
    m = N_DOF + normals.shape[0]
    grad, rhs, idx, cj = work[:m, _GRAD], work[:m, _RHS], work[:m, _IDX], work[:n, _CJ]
    H = work[:m, _N_STACKED_COLUMNS:_N_STACKED_COLUMNS + m]
    G = work[:m, _N_STACKED_COLUMNS + m:_N_STACKED_COLUMNS + m + n]
    if entering >= 0:
        idx[n_free] = entering
        for j in range(n):
            G[n_free, j] = _stacked_row(B, normals, pulls, entering, j)
        n_free += 1
    for _ in range(2):
        _stacked_jacobian(G, e, weights, lo, hi, idx, n_free, cj, rho_r, rho_s, shift, H)
        for a in range(n_free):
            rhs[a] = grad[int(idx[a])]
        _cholesky_solve(H, rhs, n_free)
        if entering < 0 or rhs[n_free - 1] >= 0.0:
            break
        n_free -= 1
        entering = -1
    slope = 0.0
    for a in range(n_free):
        slope += rhs[a] * grad[int(idx[a])]
    if not slope > 0.0:  # round-off in a singular Jacobian: the free gradient itself is an ascent direction
        slope = 0.0
        for a in range(n_free):
            rhs[a] = grad[int(idx[a])]
            slope += rhs[a] ** 2
    return n_free, slope


@njit(cache=True, error_model="numpy", forceinline=True)
def _stacked_step(e, D, d, weights, lo, hi, n_free, slope, ev, rho_r, rho_s, work):
    """Move ``y`` along the direction in the RHS column to the dual's maximum on the line
    (:func:`_line_maximum_stacked`), stopped where a multiplier reaches zero, or projected onto ``nu >= 0`` if
    that gains more; ``mu`` is folded into ``base`` unless it is below :data:`REBASE_RATIO` of it."""
    n = weights.shape[0]
    m = N_DOF + e.shape[0]
    rhs, idx, projected = work[:m, _RHS], work[:m, _IDX], work[:m, _PROJECTED]
    base, mu = work[:m, _BASE], work[:m, _MU]
    G = work[:m, _N_STACKED_COLUMNS + m:_N_STACKED_COLUMNS + m + n]
    t = _line_maximum_stacked(G, e, weights, lo, hi, idx, n_free, rhs, slope, rho_r, rho_s, work)
    t_line = t
    blocking = -1
    for a in range(n_free):
        i = int(idx[a])
        if i >= N_DOF and rhs[a] < 0.0:
            t_zero = -(base[i] + mu[i]) / rhs[a]
            if t_zero < t:
                t = t_zero
                blocking = a
    if blocking >= 0:  # the step to the line's maximum projected onto nu >= 0, if it gains more
        for a in range(n_free):
            i = int(idx[a])
            projected[a] = t_line * rhs[a]
            if i >= N_DOF and base[i] + mu[i] + projected[a] < 0.0:
                projected[a] = -(base[i] + mu[i])
        gain_projected = _stacked_increment(G, e, D, d, weights, lo, hi, idx, n_free, projected, base, mu, ev, rho_r,
                                            rho_s, 1.0, work)
        gain_blocked = _stacked_increment(G, e, D, d, weights, lo, hi, idx, n_free, rhs, base, mu, ev, rho_r, rho_s,
                                          t, work)
        if gain_projected > gain_blocked:
            t = t_line
            blocking = -1
            for a in range(n_free):
                rhs[a] = projected[a] / t
    mu_size = 0.0
    base_size = 0.0
    for a in range(n_free):
        i = int(idx[a])
        mu[i] += t * rhs[a]
        if i >= N_DOF and (a == blocking or base[i] + mu[i] < 0.0):
            mu[i] = -base[i]
    for i in range(m):
        mu_size = max(mu_size, abs(mu[i]))
        base_size = max(base_size, abs(base[i]))
    if mu_size > REBASE_RATIO * base_size:
        for i in range(m):
            base[i] = 0.0 if i >= N_DOF and base[i] + mu[i] <= 0.0 else base[i] + mu[i]
            mu[i] = 0.0


@njit(cache=True, error_model="numpy", forceinline=True)
def _stacked_jacobian(G, e, weights, lo, hi, idx, n_free, cj, rho_r, rho_s, shift, H):
    """Lower triangle of the stacked dual's generalized Jacobian on the free entries ``idx[:n_free]`` (their rows
    of ``Bt`` in ``G``): free muscles' ``g_j g_j^T / 2w``, the reserve and slack curvature, plus ``shift``."""
    for a in range(n_free):
        for b in range(a + 1):
            H[a, b] = shift if a == b else 0.0
    for j in range(weights.shape[0]):
        s = cj[j] * 0.5 / weights[j]
        if lo[j] <= s <= hi[j]:
            inv2w = 0.5 / weights[j]
            for a in range(n_free):
                ga = G[a, j] * inv2w
                for b in range(a + 1):
                    H[a, b] += ga * G[b, j]
    for a in range(n_free):
        ia = int(idx[a])
        if ia < N_DOF:
            H[a, a] += rho_r
        else:
            for b in range(a + 1):
                ib = int(idx[b])
                if ib >= N_DOF:
                    H[a, b] += rho_s * e[ia - N_DOF] * e[ib - N_DOF]


@njit(cache=True, error_model="numpy", forceinline=True)
def _stacked_increment(G, e, D, d, weights, lo, hi, idx, n_free, step, base, mu, ev, rho_r, rho_s, t, work):
    """``g(y + t step) - g(y)`` of the stacked dual for a step on the free entries ``idx[:n_free]`` (as
    :func:`_dual_increment`); ``ev = e . nu`` at y, ``c = Bt^T y`` in ``work``."""
    inc = 0.0
    es = 0.0
    for a in range(n_free):
        i = int(idx[a])
        s = t * step[a]
        if i < N_DOF:
            inc += s * D[i] - rho_r * s * (base[i] + mu[i] + 0.5 * s)
        else:
            inc += s * d[i - N_DOF]
            es += e[i - N_DOF] * s
    inc -= rho_s * es * (ev + 0.5 * es)
    cj = work[:, _CJ]
    for j in range(weights.shape[0]):
        change = 0.0
        for a in range(n_free):
            change += G[a, j] * step[a]
        inc -= _clip_integral(cj[j], t * change, 2.0 * weights[j], lo[j], hi[j])
    return inc


MAX_STACKED_ITERATIONS = 2 * MAX_NEWTON_ITERATIONS
"""Newton iterations allowed in each phase of the stacked solver (a row entering or leaving takes one)."""
ROW_SCALE_FLOOR = 1.0e-6
"""The stacked solver measures each row's residual relative to that row's scale, but not below this fraction of
the largest row scale (torque rows in N m and stability rows in N differ in size)."""
HARD_STALL_RTOL = 1.0e-10
"""Hard phase of the stacked solver: a residual below this (relative) that stops decreasing counts as converged
(rows met at a point, e.g. every facet at the cone's apex, leave the Jacobian singular and the last digits
unresolved)."""
SLACK_SHIFT_RATIO = 1.0e-6
"""The reserve-and-slack phase regularizes its Jacobian by this fraction of the hard phase's shift: the slack term
is curved along ``e`` only, and a shift comparable to its curvature would make the Newton steps miss the line's
maximum in the other directions of ``nu``."""


@njit(cache=True, error_model="numpy", forceinline=True)
def _cholesky_solve(H, rhs, m):
    """Solve ``H x = rhs`` in place (lower triangle of the leading m x m block of H), pivots floored at round-off
    of the trace."""
    trace = 0.0
    for a in range(m):
        trace += H[a, a]
    floor = PIVOT_FLOOR_RTOL * trace
    for a in range(m):
        for b in range(a + 1):
            s = H[a, b]
            for k in range(b):
                s -= H[a, k] * H[b, k]
            if a == b:
                H[a, a] = np.sqrt(max(s, floor)) if floor > 0.0 else np.sqrt(max(s, 1e-300))
            else:
                H[a, b] = s / H[b, b]
    for a in range(m):
        s = rhs[a]
        for k in range(a):
            s -= H[a, k] * rhs[k]
        rhs[a] = s / H[a, a]
    for a in range(m - 1, -1, -1):
        s = rhs[a]
        for k in range(a + 1, m):
            s -= H[k, a] * rhs[k]
        rhs[a] = s / H[a, a]


@njit(cache=True, error_model="numpy", forceinline=True)
def _line_maximum_stacked(G, e, weights, lo, hi, idx, n_free, step, slope, rho_r, rho_s, work):
    """Exact maximiser ``t > 0`` of the stacked dual along ``y + t step`` (``slope > 0`` at t = 0; the step on the
    free entries ``idx[:n_free]``, their rows of ``Bt`` in ``G``, ``c = Bt^T y`` in ``work``): the breakpoint
    walk of :func:`_line_maximum`; ``max(t_last, 1)`` if unbounded."""
    n = weights.shape[0]
    cj, t_enter, t_exit, kappa = work[:n, _CJ], work[:n, _ENTER], work[:n, _EXIT], work[:n, _KAPPA]
    smooth = 0.0
    es = 0.0
    for a in range(n_free):
        i = int(idx[a])
        if i < N_DOF:
            smooth += rho_r * step[a] * step[a]
        else:
            es += e[i - N_DOF] * step[a]
    smooth += rho_s * es * es
    curvature = smooth
    t_next = np.inf
    for j in range(n):
        delta = 0.0
        for a in range(n_free):
            delta += G[a, j] * step[a]
        curvature, t_next = _breakpoint_into(j, delta, cj[j], 2.0 * weights[j], lo[j], hi[j], t_enter, t_exit, kappa,
                                             curvature, t_next)
    return _walk_breakpoints(t_enter, t_exit, kappa, smooth, curvature, t_next, slope)


@njit(cache=True, error_model="numpy", forceinline=True)
def _stacked_targets_into(B, normals, pulls, force0, weights, shift_max, d):
    """The rows' right-hand sides ``d = -normals force0`` into d; returns the hard phase's shift,
    ``min(shift_max, HARD_SHIFT_RTOL * trace)``, ``trace`` that of the stacked ``[B; C] W^-1 [B; C]^T / 2``:
    column j of C has the squared norm ``u_j^T (N^T N) u_j`` (``u_j`` the pull of muscle j, N the normals)."""
    m00 = m01 = m02 = m11 = m12 = m22 = 0.0
    for k in range(normals.shape[0]):
        n0, n1, n2 = normals[k, 0], normals[k, 1], normals[k, 2]
        d[k] = -(n0 * force0[0] + n1 * force0[1] + n2 * force0[2])
        m00 += n0 * n0
        m01 += n0 * n1
        m02 += n0 * n2
        m11 += n1 * n1
        m12 += n1 * n2
        m22 += n2 * n2
    trace = 0.0
    for j in range(weights.shape[0]):
        u0, u1, u2 = pulls[j, 0], pulls[j, 1], pulls[j, 2]
        rows = m00 * u0 * u0 + m11 * u1 * u1 + m22 * u2 * u2 + 2.0 * (m01 * u0 * u1 + m02 * u0 * u2 + m12 * u1 * u2)
        trace += (B[0, j] ** 2 + B[1, j] ** 2 + B[2, j] ** 2 + rows) * 0.5 / weights[j]
    return min(shift_max, HARD_SHIFT_RTOL * trace) if trace > 0.0 else shift_max


@njit(cache=True, error_model="numpy", forceinline=True)
def _solve_spd4(a00, a10, a11, a20, a21, a22, a30, a31, a32, a33, b0, b1, b2, b3):
    """Solve the symmetric positive definite 4 x 4 system ``A x = b`` (lower triangle given) by LDL^T, pivots
    floored at round-off, as :func:`_solve_spd3`."""
    floor = PIVOT_FLOOR_RTOL * (a00 + a11 + a22 + a33)
    d0 = max(a00, floor)
    l10 = a10 / d0
    l20 = a20 / d0
    l30 = a30 / d0
    d1 = max(a11 - l10 * a10, floor)
    l21 = (a21 - l20 * a10) / d1
    l31 = (a31 - l30 * a10) / d1
    d2 = max(a22 - l20 * a20 - l21 * l21 * d1, floor)
    l32 = (a32 - l30 * a20 - l31 * l21 * d1) / d2
    d3 = max(a33 - l30 * a30 - l31 * l31 * d1 - l32 * l32 * d2, floor)
    y1 = b1 - l10 * b0
    y2 = b2 - l20 * b0 - l21 * y1
    y3 = b3 - l30 * b0 - l31 * y1 - l32 * y2
    x3 = y3 / d3
    x2 = y2 / d2 - l32 * x3
    x1 = y1 / d1 - l21 * x2 - l31 * x3
    x0 = b0 / d0 - l10 * x1 - l20 * x2 - l30 * x3
    return x0, x1, x2, x3


@njit(cache=True, error_model="numpy", forceinline=True)
def _evaluate_facet(B, c, D, d_k, lo, hi, base, mu, F, scratch):
    """:func:`_evaluate` for the hard QP with one more equality row ``c . F = d_k`` (:func:`_newton_facet`):
    ``lam = base + mu`` has four entries, the torque rows' multipliers and the row's.  Returns the lower triangle
    of the free-set Jacobian (h00, h10, h11, h20, h21, h22, h30, h31, h32, h33), the residual
    ``(D - B F, d_k - c . F)`` and each row's scale ``|target_i| + sum_j |row_ij F_j|``."""
    h00 = h10 = h11 = h20 = h21 = h22 = h30 = h31 = h32 = h33 = 0.0
    bf0 = bf1 = bf2 = bf3 = 0.0
    s0 = s1 = s2 = s3 = 0.0
    for j in range(F.shape[0]):
        b0, b1, b2, b3 = B[0, j], B[1, j], B[2, j], c[j]
        y = (b0 * base[0] + b1 * base[1] + b2 * base[2] + b3 * base[3]) + (
            b0 * mu[0] + b1 * mu[1] + b2 * mu[2] + b3 * mu[3])
        scratch[_C, j] = y
        inv2w = scratch[_INV_2W, j]
        s = y * inv2w
        f = lo[j] if s < lo[j] else min(s, hi[j])
        F[j] = f
        if lo[j] <= s <= hi[j]:
            h00 += b0 * b0 * inv2w
            h10 += b1 * b0 * inv2w
            h11 += b1 * b1 * inv2w
            h20 += b2 * b0 * inv2w
            h21 += b2 * b1 * inv2w
            h22 += b2 * b2 * inv2w
            h30 += b3 * b0 * inv2w
            h31 += b3 * b1 * inv2w
            h32 += b3 * b2 * inv2w
            h33 += b3 * b3 * inv2w
        bf0 += b0 * f
        bf1 += b1 * f
        bf2 += b2 * f
        bf3 += b3 * f
        s0 += abs(b0 * f)
        s1 += abs(b1 * f)
        s2 += abs(b2 * f)
        s3 += abs(b3 * f)
    return ((h00, h10, h11, h20, h21, h22, h30, h31, h32, h33), (D[0] - bf0, D[1] - bf1, D[2] - bf2, d_k - bf3),
            (abs(D[0]) + s0, abs(D[1]) + s1, abs(D[2]) + s2, abs(d_k) + s3))


@njit(cache=True, error_model="numpy", forceinline=True)
def _line_maximum_facet(B, c, weights, lo, hi, scratch, step, slope):
    """:func:`_line_maximum` (no reserves) along the four-entry ``step`` of :func:`_newton_facet`."""
    t_next = np.inf
    curvature = 0.0
    t_enter, t_exit, kappa = scratch[_T_ENTER], scratch[_T_EXIT], scratch[_CURVATURE]
    for j in range(weights.shape[0]):
        delta = B[0, j] * step[0] + B[1, j] * step[1] + B[2, j] * step[2] + c[j] * step[3]
        curvature, t_next = _breakpoint_into(j, delta, scratch[_C, j], 2.0 * weights[j], lo[j], hi[j], t_enter,
                                             t_exit, kappa, curvature, t_next)
    return _walk_breakpoints(t_enter, t_exit, kappa, 0.0, curvature, t_next, slope)


@njit(cache=True, error_model="numpy", forceinline=True)
def _newton_facet(B, c, D, d_k, weights, lo, hi, lam, F, scratch, shift):
    """The hard QP with the rows ``B F = D`` and one facet's row ``c . F = d_k`` held as an equality, by the
    semismooth Newton ascent of :func:`_newton` on its four-entry dual, from ``(lam, 0)``; ``scratch`` as there,
    with ``1/(2 w)`` in place.  Converged as :func:`_newton_stacked` (each row's residual relative to its own scale,
    floored at :data:`ROW_SCALE_FLOOR` of the largest, below :data:`RESIDUAL_RTOL`, or below
    :data:`HARD_STALL_RTOL` and no longer decreasing).  Returns (converged, iterations, the four multipliers);
    ``F`` is left at the last iterate's forces."""
    base = (lam[0], lam[1], lam[2], 0.0)
    mu = (0.0, 0.0, 0.0, 0.0)
    previous = np.inf
    it = 0
    converged = False
    while True:
        h, e, scale = _evaluate_facet(B, c, D, d_k, lo, hi, base, mu, F, scratch)
        floor = ROW_SCALE_FLOOR * max(max(scale[0], scale[1]), max(scale[2], scale[3]))
        residual = 0.0
        for i in range(4):
            residual = max(residual, abs(e[i]) / max(scale[i], floor))
        if residual <= RESIDUAL_RTOL or (residual >= previous and residual <= HARD_STALL_RTOL):
            converged = True
            break
        previous = residual
        if it == MAX_NEWTON_ITERATIONS:
            break
        it += 1
        step = _solve_spd4(h[0] + shift, h[1], h[2] + shift, h[3], h[4], h[5] + shift, h[6], h[7], h[8],
                           h[9] + shift, e[0], e[1], e[2], e[3])
        slope = e[0] * step[0] + e[1] * step[1] + e[2] * step[2] + e[3] * step[3]
        if not slope > 0.0:
            break
        t = _line_maximum_facet(B, c, weights, lo, hi, scratch, step, slope)
        mu = (mu[0] + t * step[0], mu[1] + t * step[1], mu[2] + t * step[2], mu[3] + t * step[3])
        if max(max(abs(mu[0]), abs(mu[1])), max(abs(mu[2]), abs(mu[3]))) > REBASE_RATIO * max(
                max(abs(base[0]), abs(base[1])), max(abs(base[2]), abs(base[3]))):
            base = (base[0] + mu[0], base[1] + mu[1], base[2] + mu[2], base[3] + mu[3])
            mu = (0.0, 0.0, 0.0, 0.0)
    return converged, it, (base[0] + mu[0], base[1] + mu[1], base[2] + mu[2], base[3] + mu[3])


FACET_ATTEMPTS = 2
""":func:`solve_load_sharing_stable` first tries the stability condition as the one facet that binds, this many
times (the most violated row, then the row the first try leaves most violated) before the stacked solver."""


@njit(cache=True, error_model="numpy", forceinline=True)
def _solve_on_one_facet(B, D, weights, lo, hi, normals, pulls, force0, row, lam, nu, F_out, work, plain):
    """The hard stacked QP solved as the QP with the one binding row ``row`` held as an equality
    (:func:`_newton_facet`, from the multipliers ``lam`` of the QP without rows): the answer when that row's
    multiplier is >= 0 and the forces meet every row, the KKT conditions of the stacked QP with the other
    multipliers zero.  The Newton steps take no shift: the first lands on the solution to round-off where the
    free set is right (with the stacked solver's shift, at about 1e-11, so that a second step was needed), and a
    singular Jacobian (pivots floored) that keeps the ascent from converging sends the problem to the stacked
    solver.  If they miss a row, the row they leave most violated is tried instead, up to
    :data:`FACET_ATTEMPTS` rows.  Returns (solved, iterations); when solved, ``lam``, ``nu`` and ``F_out`` hold the
    answer, else ``lam`` and ``nu`` are unchanged and ``F_out`` holds the last try's forces."""
    n = weights.shape[0]
    c = work[:n, _FACET]
    iters = 0
    for _ in range(FACET_ATTEMPTS):
        for j in range(n):
            c[j] = _stacked_row(B, normals, pulls, N_DOF + row, j)
        d_row = -(normals[row, 0] * force0[0] + normals[row, 1] * force0[1] + normals[row, 2] * force0[2])
        converged, iters_facet, y = _newton_facet(B, c, D, d_row, weights, lo, hi, lam, F_out,
                                                  work[:_N_SCRATCH, plain:plain + n], 0.0)
        iters += iters_facet
        if not (converged and y[3] >= 0.0):
            break
        worst = _violated_row(normals, pulls, force0, F_out)
        if worst < 0:
            lam[0], lam[1], lam[2] = y[0], y[1], y[2]
            nu[row] = y[3]
            return True, iters
        row = worst
    return False, iters


@njit(cache=True, error_model="numpy", forceinline=True)
def _dual_start(lam, base, mu):
    """The stacked dual's start ``y = (lam, 0)``: ``base`` (m,) from the multipliers ``lam`` (3,), ``mu`` zero."""
    for i in range(base.shape[0]):
        base[i] = lam[i] if i < N_DOF else 0.0
        mu[i] = 0.0


@njit(cache=True, error_model="numpy", forceinline=True)
def _dual_into(base, mu, lam, nu):
    """The stacked dual ``y = base + mu`` into ``lam`` (3,) and ``nu`` (p,)."""
    for i in range(base.shape[0]):
        if i < N_DOF:
            lam[i] = base[i] + mu[i]
        else:
            nu[i - N_DOF] = base[i] + mu[i]


@njit(cache=True, error_model="numpy")
def solve_load_sharing_stable(B, D, weights, lo, hi, reserve_weight, normals, pulls, force0, e, stability_weight, lam,
                              nu, F_out, reserve_out, work):
    """The load-sharing QP with a force kept inside a polyhedral cone (the glenoid stability condition).

    The force ``f = force0 + sum_j F_j pulls_j`` must meet ``normals_k . f >= 0`` for every facet k: the rows
    ``C F >= d`` with ``C = normals pulls^T`` (p, n) and ``d = -normals force0`` (p,, N).  ``normals`` (p, 3) the
    cone's inward facet normals, ``pulls`` (n, 3) each muscle's contribution to the force per newton, ``force0``
    (3,, N) the rest of it, all in one frame (as prepared by
    :func:`glenosim.control.stability.stability_rows_into`); ``e`` (p,, > 0); other arguments as
    :func:`solve_load_sharing`.  When muscles alone cannot meet both ``B F = D`` and the rows, the reserves and one
    slack ``s >= 0`` (N) with cost ``stability_weight * s**2`` enter: ``B F + r = D``, ``C F + s e >= d``.
    ``lam`` (3,) and ``nu`` (p,) receive the multipliers (``nu >= 0``), ``F_out`` and ``reserve_out`` the forces
    and reserves; ``work`` scratch of :func:`stable_work_shape` (nothing is allocated).

    The problem without the rows is solved first (:func:`solve_load_sharing`); if its forces meet the rows it is
    the answer (``nu = 0``).  Otherwise, when muscles alone met ``B F = D``, the most violated row is tried as the
    one that binds: held as an equality (:func:`_newton_facet`), its solution is the answer when its multiplier is
    >= 0 and its forces meet every other row (the KKT conditions, the other multipliers zero); else the row the try
    leaves most violated is tried the same way (:data:`FACET_ATTEMPTS`).  On the paper's motion one of the two tries
    is the answer for 89 % of the feedforward problems the rows change and for nearly all feedback problems.
    Otherwise the dual is extended by one multiplier ``nu_k >= 0`` per row (:func:`_newton_stacked`), in the same
    two phases: muscles alone (status ``QP_OK``, reserves and slack zero, or a Farkas proof that muscles cannot meet
    equality and rows together), then reserves and slack.  Returns (status, iterations, slack): the codes of
    :func:`solve_load_sharing`, with :data:`QP_UNSTABLE` or-ed in when the forces do not meet the rows
    (:data:`STABILITY_FEASIBILITY_RTOL`); the slack in N.
    """
    p = normals.shape[0]
    n = weights.shape[0]
    m = N_DOF + p
    plain = _N_STACKED_COLUMNS + m + n  # the plain QP's scratch, after the Jacobian and the gathered rows
    lam[:] = 0.0
    status, iters = _solve_load_sharing(B, D, weights, lo, hi, reserve_weight, lam, F_out, reserve_out,
                                        work[:_N_SCRATCH, plain:plain + n])
    nu[:] = 0.0
    if status == QP_BAD_INPUT:
        return status, iters, np.nan
    row = _violated_row(normals, pulls, force0, F_out)
    if status != QP_MAX_ITER and row < 0:
        return status, iters, 0.0
    solved = False
    iters_hard = 0
    if status == QP_OK:
        solved, iters_hard = _solve_on_one_facet(B, D, weights, lo, hi, normals, pulls, force0, row, lam, nu, F_out,
                                                 work, plain)
    if solved:
        reserve_out[:] = 0.0
        return QP_OK, iters + iters_hard, 0.0
    d = work[:p, _D]
    base, mu = work[:m, _BASE], work[:m, _MU]
    rho_r = 0.5 / reserve_weight
    rho_s = 0.5 / stability_weight
    shift = _stacked_targets_into(B, normals, pulls, force0, weights, min(rho_r, rho_s), d)
    outcome = _NOT_CONVERGED
    if status == QP_OK:
        _dual_start(lam, base, mu)
        outcome, iters_stacked, _ = _newton_stacked(B, e, D, d, pulls, normals, weights, lo, hi, F_out, 0.0, 0.0,
                                                    shift, True, HARD_STALL_RTOL, work)
        iters_hard += iters_stacked
        if outcome == _CONVERGED:
            _dual_into(base, mu, lam, nu)
            reserve_out[:] = 0.0
            return QP_OK, iters + iters_hard, 0.0
    _dual_start(lam, base, mu)
    outcome_reserve, iters_reserve, _ = _newton_stacked(B, e, D, d, pulls, normals, weights, lo, hi,
                                                        F_out, rho_r, rho_s, SLACK_SHIFT_RATIO * shift, False,
                                                        HARD_STALL_RTOL, work)
    _dual_into(base, mu, lam, nu)
    for i in range(N_DOF):
        torque = 0.0
        for j in range(n):
            torque += B[i, j] * F_out[j]
        reserve_out[i] = D[i] - torque
    ev = 0.0
    for k in range(p):
        ev += e[k] * nu[k]
    if outcome_reserve != _CONVERGED:
        result = QP_MAX_ITER
    elif (status == QP_OK and outcome != _PROVEN_INFEASIBLE) or status == QP_RESERVES_FALLBACK:
        result = QP_RESERVES_FALLBACK
    else:
        result = QP_RESERVES_USED
    if _violated_row(normals, pulls, force0, F_out) >= 0:
        result |= QP_UNSTABLE
    return result, iters + iters_hard + iters_reserve, rho_s * ev


class StableLoadSharingResult(NamedTuple):
    """Solution of the load-sharing QP with rows ``C F + s e >= d`` (:func:`load_sharing_stable`).

    As :class:`LoadSharingResult`, plus the slack (N, zero unless the rows could not be met) and the row
    multipliers (p,) ``nu >= 0``; ``status`` may carry :data:`QP_UNSTABLE`.
    """

    forces: np.ndarray
    reserves: np.ndarray
    slack: float
    status: int
    iterations: int
    multipliers: np.ndarray
    row_multipliers: np.ndarray

    @property
    def reserves_used(self) -> bool:
        return (self.status & ~QP_UNSTABLE) in RESERVE_STATUSES

    @property
    def unstable(self) -> bool:
        """True when the forces do not meet the rows: the slack carries the rest."""
        return bool(self.status & QP_UNSTABLE)


def load_sharing_stable(B, D, weights, lo, hi, normals, pulls, force0, e, reserve_weight=DEFAULT_RESERVE_WEIGHT,
                        stability_weight=DEFAULT_STABILITY_WEIGHT) -> StableLoadSharingResult:
    """The load-sharing QP with the force ``force0 + pulls^T F`` inside the cone ``normals f >= 0`` (kernel
    :func:`solve_load_sharing_stable`), raising on bad input.  ``normals`` (p, 3), ``pulls`` (n, 3), ``force0``
    (3,) N, ``e`` (p,) > 0 the slack's coefficients; other arguments as :func:`load_sharing`; stability_weight
    > 0, cost per N**2 of the slack."""
    B = _as_array("B", B, 2)
    normals, pulls, force0, e = (_as_array("normals", normals, 2), _as_array("pulls", pulls, 2),
                                 _as_array("force0", force0, 1), _as_array("e", e, 1))
    p = normals.shape[0]
    if (normals.shape != (p, 3) or pulls.shape != (B.shape[1], 3) or force0.shape != (3,) or e.shape != (p,)
            or not (np.all(np.isfinite(normals)) and np.all(np.isfinite(pulls)) and np.all(np.isfinite(force0))
                    and np.all(e > 0.0) and np.all(np.isfinite(e)))):
        raise InputError("load_sharing(normals, pulls, force0, e)",
                         f"finite arrays of shapes (p, 3), ({B.shape[1]}, 3), (3,), (p,), e > 0",
                         f"shapes {normals.shape}, {pulls.shape}, {force0.shape}, {e.shape}")
    stability_weight = float(stability_weight)
    if not (math.isfinite(stability_weight) and stability_weight > 0.0):
        raise InputError("load_sharing(stability_weight)", "a finite weight > 0", repr(stability_weight))
    D = _as_array("D", D, 1)
    weights = _as_array("weights", weights, 1)
    lo = _as_array("lo", lo, 1)
    hi = _as_array("hi", hi, 1)
    lam, nu = np.zeros(N_DOF), np.empty(p)
    forces, reserves = np.empty(B.shape[1]), np.empty(N_DOF)
    status, iterations, slack = solve_load_sharing_stable(B, D, weights, lo, hi, float(reserve_weight), normals,
                                                          pulls, force0, e, stability_weight, lam, nu, forces,
                                                          reserves,
                                                          np.zeros(stable_work_shape(B.shape[1], p)))
    if status == QP_BAD_INPUT:
        _raise_bad_input(B, D, weights, lo, hi, float(reserve_weight), lam)
    return StableLoadSharingResult(forces, reserves, float(slack), int(status), int(iterations), lam, nu)
