"""3-vectors as tuples of floats for the wrapping kernels (no allocation, same code compiled or in plain Python),
and the straight-line kernel result."""

import math

import numpy as np
from numba import njit

# An end point closer than this to an obstacle axis (or sphere centre) has no defined tangent direction, m;
# two path points closer than this are taken as one.
POINT_TOLERANCE = 1e-10


@njit(cache=True, error_model="numpy", forceinline=True)
def vec(a):
    """Tuple copy of a float64[3] array."""
    return (a[0], a[1], a[2])


@njit(cache=True, error_model="numpy", forceinline=True)
def store(out, a):
    """Write tuple ``a`` into the float64[3] array ``out``."""
    out[0] = a[0]
    out[1] = a[1]
    out[2] = a[2]


@njit(cache=True, error_model="numpy", forceinline=True)
def to_array(a):
    """New float64[3] array from tuple ``a``."""
    out = np.empty(3)
    store(out, a)
    return out


@njit(cache=True, error_model="numpy", forceinline=True)
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit(cache=True, error_model="numpy", forceinline=True)
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit(cache=True, error_model="numpy", forceinline=True)
def scale(k, a):
    return (k * a[0], k * a[1], k * a[2])


@njit(cache=True, error_model="numpy", forceinline=True)
def combine(ka, a, kb, b):
    """``ka * a + kb * b``."""
    return (ka * a[0] + kb * b[0], ka * a[1] + kb * b[1], ka * a[2] + kb * b[2])


@njit(cache=True, error_model="numpy", forceinline=True)
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(cache=True, error_model="numpy", forceinline=True)
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(cache=True, error_model="numpy", forceinline=True)
def norm(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@njit(cache=True, error_model="numpy", forceinline=True)
def unit_or_zero(a):
    """``a / |a|``, or the zero vector when ``|a|`` is not above :data:`POINT_TOLERANCE` squared."""
    n = norm(a)
    if n <= POINT_TOLERANCE * POINT_TOLERANCE:
        return (0.0, 0.0, 0.0)
    return scale(1.0 / n, a)


@njit(cache=True, error_model="numpy", forceinline=True)
def distance(a, b):
    return norm(sub(a, b))


@njit(cache=True, error_model="numpy", forceinline=True)
def all_finite(a):
    return math.isfinite(a[0]) and math.isfinite(a[1]) and math.isfinite(a[2])


@njit(cache=True, error_model="numpy", forceinline=True)
def straight_result(status, p, s):
    """The straight line p -> s as a wrapping-kernel result ``(status, length, q, t, tq, tt)``: contact points at
    the ends, both tangents along the line (zero if p = s)."""
    line = sub(s, p)
    length = norm(line)
    tangent = scale(1.0 / length, line) if length > 0.0 else (0.0, 0.0, 0.0)
    return status, length, p, s, tangent, tangent
