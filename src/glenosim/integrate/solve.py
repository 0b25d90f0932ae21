"""Python entry points: validate inputs, run a compiled driver, return a labelled result.

Plant ``f(t, x, u, params) -> xdot`` and controller ``k(t, x, params) -> u`` are numba ``njit`` functions
(``t`` in s; ``x`` the float64 state; ``u`` a C-contiguous float64 array, e.g. muscle forces in N followed by
reserve torques in N m; ``params`` any numba-compatible bundle such as a tuple of arrays).  Both must return
arrays of a fixed length; units and frames of ``x`` and ``u`` are the plant's.  Before a run each is evaluated
once at ``(t0, x0)`` (not counted) to check the lengths.

Control modes (``sample_period``):

- ``None``, continuous: ``u = k(t, x)`` at every Runge-Kutta stage (and again on rejected steps).
- ``Ts`` (s), zero-order hold (sampled-data controller): ``u_k = k(t_k, x(t_k))`` at ``t_k = t0 + k Ts``, held
  until the next sample instant.  Steps subdivide each sample period: in fixed-step mode ``Ts`` must be a
  multiple of ``h``; in adaptive mode steps are clipped so that they never cross a sample instant.

Outputs are sampled on ``t_eval``: in fixed-step mode it must lie on the step grid ``t0 + k h``; in adaptive
mode steps are clipped to end on each output time (no interpolant).  The input ``u`` reported at a time is
``k(t, x)`` (continuous) or the held value in force from that instant on (zero-order hold).

Compilation: the drivers receive plant and controller as first-class function types and are cached on disk per
(params type, plant and controller signatures).  The first run with a new combination compiles for a few
seconds; later runs and later processes reuse the cache.

Divergence never raises: the run stops at the first step whose state is non-finite or leaves
``|x_i| <= state_limit_i`` and returns the outputs reached, the last good state and the counters.
"""

from collections.abc import Sequence
from enum import IntEnum
from typing import NamedTuple

import numba
import numpy as np
from numba import types
from numba.core.registry import CPUDispatcher

from glenosim.errors import InputError
from glenosim.integrate import drivers
from glenosim.integrate.stepper import FAULT_NON_FINITE, FAULT_OUT_OF_BOUNDS
from glenosim.integrate.tableau import DOPRI54, RKF45, Tableau

GRID_TOLERANCE = 1e-6
"""Fixed-step mode: a time is on the step grid if it is within this fraction of a step of a grid point."""
MIN_RTOL = 100.0 * np.finfo(np.float64).eps
"""Smallest relative tolerance accepted (as in scipy)."""
DEFAULT_MAX_STEPS = 10_000_000
"""Default cap on accepted adaptive steps."""


class Status(IntEnum):
    """How a run ended."""

    SUCCESS = drivers.STATUS_SUCCESS
    NON_FINITE = FAULT_NON_FINITE
    """A state component became inf or nan."""
    OUT_OF_BOUNDS = FAULT_OUT_OF_BOUNDS
    """A state component left ``|x_i| <= state_limit_i``."""
    STEP_TOO_SMALL = drivers.STATUS_STEP_TOO_SMALL
    """Adaptive mode: the error test would need a step below ``h_min`` (or a few ulps of ``t``)."""
    MAX_STEPS = drivers.STATUS_MAX_STEPS
    """Adaptive mode: ``max_steps`` accepted steps before the end time."""
    NON_FINITE_DERIVATIVE = drivers.STATUS_NON_FINITE_DERIVATIVE
    """Adaptive mode: the plant returned inf or nan at an accepted state."""


class Counters(NamedTuple):
    """Work done by a run: accepted steps, rejected steps, plant (RHS) and controller evaluations."""

    steps: int
    rejected_steps: int
    rhs_calls: int
    controller_calls: int


class IntegrationResult(NamedTuple):
    """Solution at the output times reached.

    ``t`` (n_out,) s; ``x`` (n_out, n_state) and ``u`` (n_out, n_input) in the plant's units.  ``t_reached`` (s)
    and ``x_reached`` are the last state that passed the checks (the end state on success); ``fault_index`` is
    the state component at fault (-1 if none).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    status: Status
    message: str
    counters: Counters
    t_reached: float
    x_reached: np.ndarray
    fault_index: int


def integrate_fixed(
    plant,
    controller,
    params,
    x0,
    t_span: tuple[float, float],
    h: float,
    *,
    tableau: Tableau = RKF45,
    t_eval=None,
    sample_period: float | None = None,
    state_limit=np.inf,
    state_names: Sequence[str] | None = None,
    use_numba: bool = True,
) -> IntegrationResult:
    """Integrate with the fixed step ``h`` (s) from ``t_span[0]`` to ``t_span[1]`` (s).

    ``tableau`` defaults to the classic Fehlberg 4(5) propagating 4th order (the paper's method); only its
    propagated weights are used, so only the stages they need are evaluated (:attr:`Tableau.fixed_step_stages`:
    five of RKF45's six).  ``t_eval`` defaults to every step.  ``sample_period`` (s) selects zero-order
    hold (a multiple of ``h``).  ``state_limit`` (scalar or per component, state units) bounds ``|x_i|``.
    ``use_numba=False`` runs the driver's plain-Python source (slow; for checking the compiled one).
    """
    x0 = _state("x0", x0)
    t0, t_end = _span(t_span)
    h = _positive("h", h)
    span = t_end - t0
    n_steps = _grid_index("t_span[1]", span, h)
    grid = t0 + h * np.arange(n_steps + 1)
    if t_eval is None:
        out_steps = np.arange(n_steps + 1, dtype=np.int64)
    else:
        times = _times("t_eval", t_eval, t0, t_end)
        out_steps = _grid_steps("t_eval", times - t0, h)
    steps_per_sample = 0
    if sample_period is not None:
        steps_per_sample = _grid_index("sample_period", _positive("sample_period", sample_period), h)
        if steps_per_sample < 1:
            raise InputError("sample_period", f"a positive multiple of h = {h} s", f"{sample_period} s")
    limit = _per_component("state_limit", state_limit, x0.size)
    names = _names(state_names, x0.size)
    a, b, c = tableau.fixed_step_arrays()
    args = (params, a, b, c, tableau.fsal, x0, t0, h, n_steps, steps_per_sample, out_steps, limit)
    raw = _run(drivers.fixed_kernel, plant, controller, params, x0, t0, args, use_numba)
    return _result(raw, grid[out_steps], names, limit, h_min=0.0, max_steps=n_steps)


def integrate_adaptive(
    plant,
    controller,
    params,
    x0,
    t_span: tuple[float, float],
    *,
    tableau: Tableau = DOPRI54,
    rtol: float = 1e-6,
    atol=1e-9,
    first_step: float | None = None,
    h_min: float = 0.0,
    h_max: float = np.inf,
    max_steps: int = DEFAULT_MAX_STEPS,
    t_eval=None,
    sample_period: float | None = None,
    state_limit=np.inf,
    state_names: Sequence[str] | None = None,
    use_numba: bool = True,
) -> IntegrationResult:
    """Integrate with error control from ``t_span[0]`` to ``t_span[1]`` (s).

    Steps are accepted when the RMS of ``err_i / (atol_i + rtol max(|x_i|, |x_new_i|))`` is at most 1 (see
    :mod:`.step_control`).  ``tableau`` defaults to Dormand-Prince 5(4).  ``first_step`` (s) defaults to the
    Hairer-Norsett-Wanner starting-step heuristic; ``h_min``, ``h_max`` (s) bound the step (steps clipped to an
    output time or sample instant may be shorter than ``h_min``).  ``t_eval`` defaults to the sample instants
    (zero-order hold) or ``(t0, t_end)``.  ``atol`` and ``state_limit`` are scalars or per component (state
    units).
    """
    x0 = _state("x0", x0)
    t0, t_end = _span(t_span)
    rtol = float(rtol)
    if not (np.isfinite(rtol) and rtol >= MIN_RTOL):
        raise InputError("rtol", f"a finite relative tolerance >= {MIN_RTOL:.3g}", repr(rtol))
    atol_arr = _per_component("atol", atol, x0.size, allow_zero=True)
    if not np.all(np.isfinite(atol_arr)):
        raise InputError("atol", "finite absolute tolerances >= 0", repr(atol))
    first = 0.0 if first_step is None else _positive("first_step", first_step)
    h_min = float(h_min)
    if not (np.isfinite(h_min) and h_min >= 0.0):
        raise InputError("h_min", "a finite step >= 0 s", repr(h_min))
    h_max = float(h_max)
    if not (h_max > h_min and h_max > 0.0):
        raise InputError("h_max", f"a step > h_min = {h_min} s and > 0", repr(h_max))
    if int(max_steps) != max_steps or max_steps < 1:
        raise InputError("max_steps", "a positive integer", repr(max_steps))
    ts = 0.0 if sample_period is None else _positive("sample_period", sample_period)
    if t_eval is None:
        if ts > 0.0:
            n_samples = int(np.floor((t_end - t0) / ts * (1.0 + drivers.TIME_EPS)))
            times = t0 + ts * np.arange(n_samples + 1)
            if t_end - times[-1] > drivers.TIME_EPS * max(1.0, abs(t_end)):
                times = np.append(times, t_end)
        else:
            times = np.array([t0, t_end])
    else:
        times = _times("t_eval", t_eval, t0, t_end)
    limit = _per_component("state_limit", state_limit, x0.size)
    names = _names(state_names, x0.size)
    a, b, b_err, c = tableau.arrays()
    args = (params, a, b, b_err, c, tableau.fsal, tableau.error_exponent, x0, t0, t_end, times, ts, rtol,
            atol_arr, first, h_min, h_max, int(max_steps), limit)
    raw = _run(drivers.adaptive_kernel, plant, controller, params, x0, t0, args, use_numba)
    return _result(raw, times, names, limit, h_min=h_min, max_steps=int(max_steps))


def _run(kernel, plant, controller, params, x0, t0, args, use_numba):
    """Check plant and controller (types, then sizes by one probe call), then run the driver."""
    for label, function in (("plant", plant), ("controller", controller)):
        if not isinstance(function, CPUDispatcher):
            raise InputError(label, "a numba.njit function", f"{type(function).__name__} {function!r}")
    param_type = numba.typeof(params)
    state_type = types.float64[::1]
    controller_sig = _signature("controller", controller, (types.float64, state_type, param_type))
    if controller_sig.return_type != state_type:
        raise InputError("controller(t0, x0, params)", f"to return {state_type}", str(controller_sig.return_type))
    plant_sig = _signature("plant", plant, (types.float64, state_type, state_type, param_type))
    xdot_type = plant_sig.return_type
    if not (isinstance(xdot_type, types.Array) and xdot_type.ndim == 1 and xdot_type.dtype == types.float64):
        raise InputError("plant(t0, x0, u0, params)", "to return a 1-D float64 array", str(xdot_type))
    xdot0 = plant(t0, x0, controller(t0, x0, params), params)
    if xdot0.shape != x0.shape:
        raise InputError("plant(t0, x0, u0, params)", f"a derivative of shape {x0.shape}", str(xdot0.shape))
    call_args = (plant, controller) + args
    if not use_numba:
        return kernel.py_func(*call_args)
    signature = (types.FunctionType(plant_sig), types.FunctionType(controller_sig), param_type) + tuple(
        numba.typeof(v) for v in args[1:]  # args[0] is params, typed above (a system's type takes ~1 ms)
    )
    return kernel.compile(signature)(*call_args)


def _signature(label: str, function, arg_types: tuple):
    """Compiled signature of ``function`` for ``arg_types`` (compiling it if needed)."""
    if arg_types not in function.overloads:
        try:
            function.compile(arg_types)
        except RuntimeError:
            found = ", ".join(str(sig) for sig in function.signatures)
            raise InputError(label, f"a signature ({', '.join(map(str, arg_types))})", found) from None
    return function.overloads[arg_types].signature


def _result(raw, times, names, limit, h_min, max_steps) -> IntegrationResult:
    status_code, fault_index, t_reached, n_filled, x_out, u_out, x_reached, counts = raw
    status = Status(int(status_code))
    t_reached = float(t_reached)
    where = f"in the step after t = {t_reached:.9g} s"
    name = names[fault_index] if fault_index >= 0 else ""
    messages = {
        Status.SUCCESS: f"reached t = {t_reached:.9g} s",
        Status.NON_FINITE: f"state {name} became non-finite {where}",
        Status.OUT_OF_BOUNDS: f"state {name} left |{name}| <= {limit[max(fault_index, 0)]:.6g} {where}",
        Status.STEP_TOO_SMALL: f"error test needs a step below h_min = {h_min:.3g} s at t = {t_reached:.9g} s "
        "(stiffness, a discontinuity or a singularity)",
        Status.MAX_STEPS: f"max_steps = {max_steps} accepted steps reached at t = {t_reached:.9g} s",
        Status.NON_FINITE_DERIVATIVE: f"plant returned a non-finite derivative of {name} at t = {t_reached:.9g} s",
    }
    return IntegrationResult(
        t=np.asarray(times[:n_filled], dtype=np.float64),
        x=x_out[:n_filled],
        u=u_out[:n_filled],
        status=status,
        message=messages[status],
        counters=Counters(*(int(v) for v in counts)),
        t_reached=t_reached,
        x_reached=x_reached,
        fault_index=int(fault_index),
    )


def _state(label: str, x0) -> np.ndarray:
    x = np.array(x0, dtype=np.float64, copy=True)
    if x.ndim != 1 or x.size == 0 or not np.all(np.isfinite(x)):
        raise InputError(label, "a non-empty 1-D array of finite floats", repr(x0))
    return x


def _span(t_span) -> tuple[float, float]:
    try:
        t0, t_end = (float(v) for v in t_span)
    except (TypeError, ValueError):
        raise InputError("t_span", "two times (t0, t_end) in s", repr(t_span)) from None
    if not (np.isfinite(t0) and np.isfinite(t_end) and t_end > t0):
        raise InputError("t_span", "finite times with t_end > t0", repr(t_span))
    return t0, t_end


def _positive(label: str, value) -> float:
    v = float(value)
    if not (np.isfinite(v) and v > 0.0):
        raise InputError(label, "a finite value > 0 (s)", repr(value))
    return v


def _grid_index(label: str, duration: float, h: float) -> int:
    """Number of steps ``h`` in ``duration`` (s), which must be a whole number of steps."""
    return int(_grid_steps(label, duration, h)[0])


def _grid_steps(label: str, durations, h: float) -> np.ndarray:
    """Numbers of steps ``h`` in ``durations`` (s, a number or an array), each a whole number of steps; the error
    names the first entry that is not (``label[i]`` for an array)."""
    ratio = np.atleast_1d(np.asarray(durations, dtype=np.float64)) / h
    steps = np.rint(ratio)
    bad = np.flatnonzero(np.abs(ratio - steps) > GRID_TOLERANCE)
    if bad.size:
        where = label if np.ndim(durations) == 0 else f"{label}[{bad[0]}]"
        raise InputError(where, f"a whole number of steps h = {h} s (from t0)", f"{ratio[bad[0]]} steps")
    return steps.astype(np.int64)


def _times(label: str, t_eval, t0: float, t_end: float) -> np.ndarray:
    times = np.array(t_eval, dtype=np.float64, copy=True).reshape(-1)
    if times.size == 0 or not np.all(np.isfinite(times)):
        raise InputError(label, "a non-empty array of finite times (s)", repr(t_eval))
    if np.any(np.diff(times) <= 0.0):
        raise InputError(label, "strictly increasing times", repr(t_eval))
    if times[0] < t0 or times[-1] > t_end:
        raise InputError(label, f"times within t_span = [{t0}, {t_end}] s", f"[{times[0]}, {times[-1]}]")
    return times


def _per_component(label: str, value, n: int, allow_zero: bool = False) -> np.ndarray:
    try:
        arr = np.array(np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)), dtype=np.float64)
    except (TypeError, ValueError):
        raise InputError(label, f"a scalar or {n} values", repr(value)) from None
    bad = (arr < 0.0) if allow_zero else (arr <= 0.0)
    if np.any(bad | np.isnan(arr)):
        bound = ">= 0" if allow_zero else "> 0"
        raise InputError(label, f"a scalar or {n} values {bound}", repr(value))
    return arr


def _names(state_names, n: int) -> list[str]:
    if state_names is None:
        return [f"x[{i}]" for i in range(n)]
    names = [str(s) for s in state_names]
    if len(names) != n:
        raise InputError("state_names", f"{n} names", f"{len(names)}")
    return names
