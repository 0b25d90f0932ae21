"""Step-size control for embedded Runge-Kutta pairs: error norm, step factors, starting step.

The error norm and the factor rule follow the conventions of scipy's ``integrate._ivp.rk`` (and Hairer,
Norsett & Wanner, *Solving ODE I*, Sec. II.4): with the per-component scale
``s_i = atol_i + rtol * max(|x_i|, |x_new_i|)`` (units of ``x_i``), the error norm is the RMS of ``err_i / s_i``
(dimensionless); a step is accepted when the norm is at most 1.  The next step is the current one times
``SAFETY * norm**error_exponent``, limited to ``[MIN_FACTOR, MAX_FACTOR]``, and never grown right after a
rejection.
"""

import numpy as np
from numba import njit

SAFETY = 0.9
"""Safety factor on the optimal step-size ratio."""
MIN_FACTOR = 0.2
"""Smallest step-size ratio after a rejected (or non-finite) trial step."""
MAX_FACTOR = 10.0
"""Largest step-size ratio after an accepted step."""
STEP_FLOOR_SPACINGS = 10.0
"""Steps shorter than this many floating-point spacings of ``t`` count as too small (as in scipy)."""


@njit(cache=True)
def error_norm(x_err, x, x_new, rtol, atol):
    """RMS of ``x_err / (atol + rtol * max(|x|, |x_new|))`` (dimensionless); inf or nan if a trial blew up."""
    n = x.shape[0]
    total = 0.0
    for i in range(n):
        scale = atol[i] + rtol * max(abs(x[i]), abs(x_new[i]))
        r = x_err[i] / scale
        total += r * r
    return np.sqrt(total / n)


@njit(cache=True)
def accepted_step_factor(norm, error_exponent, after_rejection):
    """Ratio of the next step to an accepted step with error norm ``norm <= 1``."""
    if norm == 0.0:
        factor = MAX_FACTOR
    else:
        factor = min(MAX_FACTOR, SAFETY * norm**error_exponent)
    if after_rejection:
        factor = min(1.0, factor)
    return factor


@njit(cache=True)
def rejected_step_factor(norm, error_exponent):
    """Ratio of the retry to a rejected step with error norm ``norm > 1`` (or non-finite)."""
    if not np.isfinite(norm):
        return MIN_FACTOR
    return max(MIN_FACTOR, SAFETY * norm**error_exponent)


@njit(cache=True)
def smallest_step(t, h_min):
    """Smallest admissible (unclipped) step at time ``t`` (s): ``h_min`` or a few spacings of ``t``."""
    return max(h_min, STEP_FLOOR_SPACINGS * (np.nextafter(t, np.inf) - t))


@njit(cache=True)
def rms_scaled(v, x, rtol, atol):
    """RMS of ``v_i / (atol_i + rtol |x_i|)``, the norm of the starting-step heuristic."""
    n = x.shape[0]
    total = 0.0
    for i in range(n):
        r = v[i] / (atol[i] + rtol * abs(x[i]))
        total += r * r
    return np.sqrt(total / n)


@njit(cache=True)
def trial_start_step(x0, f0, rtol, atol):
    """First guess ``h0`` (s) of the starting step from ``|x0|`` and ``|f(t0, x0)|`` (Hairer et al., II.4)."""
    d0 = rms_scaled(x0, x0, rtol, atol)
    d1 = rms_scaled(f0, x0, rtol, atol)
    if d0 < 1e-5 or d1 < 1e-5:
        return 1e-6
    return 0.01 * d0 / d1


@njit(cache=True)
def refined_start_step(h0, x0, f0, f1, rtol, atol, error_order):
    """Starting step (s) from the trial ``h0`` and the derivative ``f1`` after an Euler step of ``h0``.

    ``error_order`` is the order of the error estimate: the controlled local error is ``O(h**(error_order + 1))``
    (4 for both shipped pairs).
    """
    n = x0.shape[0]
    total = 0.0
    for i in range(n):
        r = (f1[i] - f0[i]) / (atol[i] + rtol * abs(x0[i]))
        total += r * r
    d1 = rms_scaled(f0, x0, rtol, atol)
    d2 = np.sqrt(total / n) / h0
    d = max(d1, d2)
    if d <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / d) ** (1.0 / (error_order + 1))
    return min(100.0 * h0, h1)
