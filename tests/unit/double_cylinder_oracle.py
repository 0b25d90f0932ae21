"""An independent reference for the double-cylinder wrap: the shortest polyline from P to S outside two solid
infinite cylinders, by constrained minimisation (scipy SLSQP), test-only.

The polyline has n free vertices.  Each of its n + 1 segments is constrained to stay outside each cylinder exactly:
the smallest squared distance of the segment from the axis (in the plane normal to it, a clamped quadratic in the
segment parameter) is at least r^2.  Every admissible polyline is an admissible path, so the result bounds the
shortest admissible path from above (up to the solver's tolerance), and approaches it as n grows (the polyline
cuts no corner of a wrapped arc, it runs outside it) if one of its starts leads to the shortest path's class.
The starts: the straight line and the same line bent sideways in six directions, pushed out of both cylinders;
a caller may add one of its own (a test: the kernel's path, so that the minimiser also searches that class; the
optimum is still the minimiser's).  The shortest admissible local optimum is kept.  Thorax frame, m.
"""

import numpy as np
from scipy.optimize import minimize

SIDE_BENDS = 6  # initial guesses bent sideways, besides the straight line
BEND_FRACTION = 0.3  # the bend's height at mid-path, over |S - P|
FEASIBLE = 1e-12  # a constraint value (m^2) this far below zero still counts as outside


def _in_plane(v, z):
    return v - (v @ z)[..., None] * z


def _segment_clearance(X, C, z, r):
    """Per segment of the polyline X (m+1, 3): the smallest squared distance from the axis minus r^2, the closest
    in-plane offset w and its segment parameter t."""
    u = _in_plane(X[:-1] - C, z)
    d = _in_plane(X[1:] - X[:-1], z)
    dd = (d * d).sum(-1)
    t = np.clip(-(u * d).sum(-1) / np.where(dd > 0.0, dd, 1.0), 0.0, 1.0)
    w = u + t[:, None] * d
    return (w * w).sum(-1) - r * r, w, t


def _pushed_out(X, cylinders, margin=1.002):
    """X with every vertex inside a cylinder moved radially onto it (a vertex on the axis along a fixed normal)."""
    X = X.copy()
    for _ in range(4):
        for C, z, r in cylinders:
            offset = _in_plane(X - C, z)
            d = np.linalg.norm(offset, axis=1)
            on_axis = d < 1e-9 * r
            offset[on_axis] = 1e-9 * r * _in_plane(np.array([z[1] - z[2], z[2] - z[0], z[0] - z[1]]), z)
            d = np.linalg.norm(offset, axis=1)
            inside = d < r * margin
            X[inside] += offset[inside] * (r * margin / np.maximum(d[inside], 1e-12) - 1.0)[:, None]
    return X


def initial_guesses(P, S, cylinders, n):
    """The straight line and the line bent sideways (a half sine) in ``SIDE_BENDS`` directions, pushed out."""
    t = np.linspace(0.0, 1.0, n + 2)[1:-1, None]
    line = P + t * (S - P)
    e = (S - P) / np.linalg.norm(S - P)
    a = np.array([1.0, 0.0, 0.0]) if abs(e[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    f1 = np.cross(e, a)
    f1 /= np.linalg.norm(f1)
    f2 = np.cross(e, f1)
    bend = BEND_FRACTION * np.linalg.norm(S - P) * np.sin(np.pi * t)
    guesses = [_pushed_out(line, cylinders)]
    for k in range(SIDE_BENDS):
        angle = 2.0 * np.pi * k / SIDE_BENDS
        guesses.append(_pushed_out(line + bend * (np.cos(angle) * f1 + np.sin(angle) * f2), cylinders))
    return guesses


def _clear_of_both(P, S, X, cylinders):
    """The free vertices X pushed out onto a margin over the radius, the smallest of 1 + 1e-8 * 2^k (k < 25) with
    which every segment of P, X, S clears every cylinder (a polyline through points of a surface cuts inside it
    along its chords; the minimiser may stop a hair inside).  An admissible polyline bounds the shortest admissible
    path from above, and a minimiser's result is kept only if it is no longer than its start."""
    for margin in 1.0 + 1e-8 * 2.0 ** np.arange(25):
        pushed = _pushed_out(X, cylinders, margin)
        polyline = np.vstack([P, pushed, S])
        if min(_segment_clearance(polyline, C, z, r)[0].min() for C, z, r in cylinders) >= 0.0:
            break
    return pushed


def resampled(points, n):
    """n vertices spaced evenly by arc length along the polyline ``points`` (its ends excluded)."""
    points = np.asarray(points, float)
    at = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    t = np.linspace(0.0, at[-1], n + 2)[1:-1]
    return np.stack([np.interp(t, at, points[:, k]) for k in range(3)], axis=1)


def shortest_polyline(P, S, cylinders, n=32, start=None):
    """``(length, vertices)`` of the shortest admissible polyline P -> S with n free vertices found from the
    initial guesses, or None when no guess reached an admissible optimum.  ``cylinders``: ``(C, z, r)`` each;
    ``start``: the corner points of one more initial guess (P, ..., S), resampled and pushed out until admissible."""
    P, S = np.asarray(P, float), np.asarray(S, float)
    cylinders = [(np.asarray(C, float), np.asarray(z, float) / np.linalg.norm(z), float(r)) for C, z, r in cylinders]

    def full(x):
        return np.vstack([P, x.reshape(n, 3), S])

    def length(x):
        d = np.diff(full(x), axis=0)
        seg = np.maximum(np.linalg.norm(d, axis=1), 1e-15)
        u = d / seg[:, None]
        g = np.zeros((n + 2, 3))
        g[:-1] -= u
        g[1:] += u
        return seg.sum(), g[1:-1].ravel()

    def clearance(x):
        X = full(x)
        return np.concatenate([_segment_clearance(X, C, z, r)[0] for C, z, r in cylinders])

    def clearance_jacobian(x):
        X = full(x)
        rows = []
        i = np.arange(n + 1)
        for C, z, r in cylinders:
            _, w, t = _segment_clearance(X, C, z, r)  # envelope theorem: t held at its minimiser
            J = np.zeros((n + 1, n + 2, 3))
            J[i, i, :] = 2.0 * w * (1.0 - t)[:, None]
            J[i, i + 1, :] = 2.0 * w * t[:, None]
            rows.append(J[:, 1:-1, :].reshape(n + 1, 3 * n))
        return np.vstack(rows)

    guesses = initial_guesses(P, S, cylinders, n)
    if start is not None:
        guesses.append(_clear_of_both(P, S, resampled(start, n), cylinders))
    best = None
    for guess in guesses:
        result = minimize(length, guess.ravel(), jac=True, method="SLSQP",
                          constraints=[{"type": "ineq", "fun": clearance, "jac": clearance_jacobian}],
                          options={"maxiter": 1000, "ftol": 1e-13})
        if not np.all(np.isfinite(result.x)):
            continue
        # the minimiser may stop a hair inside a cylinder: pushed out, its polyline is admissible
        x = _clear_of_both(P, S, result.x.reshape(n, 3), cylinders).ravel()
        value = length(x)[0]
        descended = value <= length(guess.ravel())[0]  # not a diverged run
        if descended and clearance(x).min() >= -FEASIBLE and (best is None or value < best[0]):
            best = (float(value), full(x))
    return best
