"""A run's integration in chunks of simulated time: one compiled call per chunk, so that a progress bar can follow
and an interrupt (Ctrl-C, SIGTERM) keeps every chunk completed.  Chunk ends lie on the output grid and on sample
instants, so with fixed steps the chunking does not change the result.

Three ways through a chunk, chosen by the settings: fixed steps (the feedforward computed ahead on a second
thread when :meth:`Settings.feedforward_ahead`), adaptive steps, and the sampled LQR feedback (one chunk per
sample period, its held control computed in Python at each sample instant).
"""

import math
import signal
import time as wallclock
from typing import NamedTuple

import numpy as np
from tqdm import tqdm

from glenosim._native.cache import COMPILES
from glenosim.engine import sampled
from glenosim.engine.ahead import FeedforwardAhead, evaluation_counts
from glenosim.engine.controller import controller
from glenosim.engine.plant import plant
from glenosim.engine.system import control_size, new_workspace
from glenosim.integrate.solve import Status, integrate_adaptive, integrate_fixed
from glenosim.kinematics.rotations import COORDINATE_NAMES
from glenosim.simulation.settings import INTEGRATORS, Settings

STATE_LIMIT = np.array([2 * np.pi] * 3 + [200.0] * 3)  # rad, rad/s: beyond this a run has run away
CHUNK_S = 0.1  # s of simulated time per compiled call (progress bar and interrupt granularity)
CHUNK_STEPS = 2000  # fixed steps: chunks grow to this many steps (each call costs ~2 ms of set-up)
MAX_ADAPTIVE_STEPS_PER_CHUNK = 100_000  # accepted steps per CHUNK_S: a mean step of 1 us means the run is grinding
FAILURE_STATUS = {
    Status.NON_FINITE: "diverged", Status.OUT_OF_BOUNDS: "diverged", Status.NON_FINITE_DERIVATIVE: "diverged",
    Status.STEP_TOO_SMALL: "step_too_small", Status.MAX_STEPS: "step_limit",
}
"""Result status of a run that the integrator stopped early, by the integrator's status."""
NUMERICAL_ERRORS = (ArithmeticError, np.linalg.LinAlgError)
"""Exceptions a compiled kernel may raise on non-finite intermediate values; the run stops with the status
``numerical_error`` and keeps the chunks completed before."""
STATE_NAMES = (*COORDINATE_NAMES, *(f"{c}_rate" for c in COORDINATE_NAMES))


class Chunks(NamedTuple):
    """What the integration produced: samples at the output times (``t`` s; states ``xs`` (k, 6) rad, rad/s;
    controls ``us`` (k, m), :func:`glenosim.engine.system.control_layout`), the status word and message, the
    integrator's counters, and whether it reached the end."""

    t: np.ndarray
    xs: np.ndarray
    us: np.ndarray
    status: str
    message: str
    counters: dict
    reached_end: bool


def output_step_of(settings: Settings) -> float:
    """The output step of the integration (s): with fixed steps the nearest whole number of steps, at least one
    (outputs finer than the step come from every step by dense output afterwards)."""
    if settings.step is None:
        return settings.output_step
    return settings.step * max(1, round(settings.output_step / settings.step))


def integrate_in_chunks(system, work, reference, settings: Settings, duration: float, stop, *,
                        progress: bool) -> Chunks:
    """Integrate ``system`` with the workspace ``work`` along ``reference`` from its start to ``duration`` (s) in
    chunks; ``stop`` is the :func:`glenosim.interrupts.stop_requests` of the run (a request ends it after the
    current chunk)."""
    tableau = INTEGRATORS[settings.integrator]
    output_step = output_step_of(settings)
    lqr = settings.feedback == "lqr"
    gains = None
    if lqr:
        gains = sampled.design_gains(system, work, reference, settings.sample_period, duration)
        edges = np.append(np.arange(0.0, duration - 1e-12, settings.sample_period), duration)
    else:
        edges = _chunk_edges(duration, output_step, settings.sample_period, settings.step)
    q0, qd0, _ = reference(0.0)
    x = np.concatenate([q0, qd0])
    ahead = FeedforwardAhead(system, work, tableau.fixed_step_arrays()[2]) if settings.feedforward_ahead() else None
    _load_kernels(system, reference, settings, x, gains, tableau, output_step, edges[1])
    times, states, controls = [], [], []
    counters = dict(steps=0, rejected_steps=0, rhs_calls=0, controller_calls=0)
    status, message = "ok", "finished"
    start, cpu_start = wallclock.perf_counter(), wallclock.process_time()
    loop_compile_start, loop_compile_cpu_start = COMPILES.seconds, COMPILES.cpu_seconds
    bar = tqdm(total=len(edges) - 1, desc="simulating", unit="chunk", delay=1.0, disable=not progress,
               leave=False)
    compile_seen = COMPILES.seconds
    try:
        for k in range(len(edges) - 1):
            if stop.requested:
                raise KeyboardInterrupt
            t0, t1 = edges[k], edges[k + 1]
            common = dict(t_eval=np.linspace(t0, t1, max(1, int(round((t1 - t0) / output_step))) + 1),
                          sample_period=settings.sample_period, state_limit=STATE_LIMIT,
                          state_names=list(STATE_NAMES), tableau=tableau)
            try:
                run = _integrate_chunk(system, work, reference, settings, k, t0, t1, x, common, gains, ahead)
            except NUMERICAL_ERRORS as exc:
                status = "numerical_error"
                message = (f"a kernel failed on non-finite values between t = {t0:.9g} and {t1:.9g} s "
                           f"({type(exc).__name__}: {exc}); results kept up to t = {t0:.9g} s")
                break
            first = 0 if k == 0 else 1
            times.append(run.t[first:])
            states.append(run.x[first:])
            controls.append(run.u[first:])
            stop.keep = True  # from here on a stop request keeps what was computed
            for name in counters:
                counters[name] += getattr(run.counters, name)
            if lqr:  # the held controller is not a controller evaluation; the sample instant is
                counters["controller_calls"] += 1 - run.counters.controller_calls
            COMPILES.finish_notice()
            if progress:  # the progress bar's rate and time left leave out compilation
                bar.start_t += COMPILES.seconds - compile_seen
                bar.last_print_t += COMPILES.seconds - compile_seen
            compile_seen = COMPILES.seconds
            bar.update(1)
            if run.status != Status.SUCCESS:
                status, message = FAILURE_STATUS[run.status], _failure_message(run)
                if run.status == Status.MAX_STEPS:
                    message += f" (within {t1 - t0:.3g} s of simulated time: the adaptive steps became tiny)"
                break
            x = run.x_reached.copy()
    except KeyboardInterrupt:
        if not times:  # nothing computed: the request ends the call
            raise
        status, message = "interrupted", interrupted_message(stop, float(times[-1][-1]))
    finally:
        bar.close()
        if ahead:
            ahead.close()
    # the first chunk compiles the drivers on a first run: their time is the compile time, not the run's
    wall = max(0.0, wallclock.perf_counter() - start - (COMPILES.seconds - loop_compile_start))
    cpu = max(0.0, wallclock.process_time() - cpu_start - (COMPILES.cpu_seconds - loop_compile_cpu_start))
    counters.update(evaluation_counts(work, ahead), cpu_time_s=cpu, wall_time_s=wall)
    t = np.concatenate(times) if times else np.zeros(0)
    xs = np.concatenate(states) if states else np.zeros((0, 6))
    us = np.concatenate(controls) if controls else np.zeros((0, control_size(system.weights.shape[0])))
    return Chunks(t, xs, us, status, message, counters, status == "ok")


def _load_kernels(system, reference, settings, x, gains, tableau, output_step, first_edge):
    """Integrate the shortest chunk the run could start with (:func:`_chunk_unit`, at most its first chunk) with
    its own kernels on a scratch workspace, and throw it away, before the run's clock starts: the first run in a
    process loads the compiled kernels from numba's cache there, about half a second that is neither the run's
    wall time nor its compile time (:data:`COMPILES` counts compilation only).  A kernel's failure is left to the
    run itself."""
    span = min(first_edge, _chunk_unit(output_step, settings.sample_period, settings.step))
    work = new_workspace(system)
    ahead = FeedforwardAhead(system, work, tableau.fixed_step_arrays()[2]) if settings.feedforward_ahead() else None
    common = dict(t_eval=np.linspace(0.0, span, max(1, int(round(span / output_step))) + 1),
                  sample_period=settings.sample_period, state_limit=STATE_LIMIT, state_names=list(STATE_NAMES),
                  tableau=tableau)
    try:
        _integrate_chunk(system, work, reference, settings, 0, 0.0, span, x, common, gains, ahead)
    except NUMERICAL_ERRORS:
        pass
    finally:
        if ahead:
            ahead.close()


def _integrate_chunk(system, work, reference, settings, k, t0, t1, x, common, gains, ahead):
    """Chunk ``k`` from ``t0`` to ``t1`` (s) from the state ``x``: with LQR ``gains`` its held control computed
    at the sample instant t0; with fixed steps the feedforward computed ahead when ``ahead``; else adaptive."""
    if gains is not None:
        held = sampled.sample_control(system, work, reference, gains, k, t0, x)
        return integrate_fixed(sampled.held_plant, sampled.held_controller, ((system, work), held), x, (t0, t1),
                               settings.step, **(common | {"sample_period": None}))
    if settings.step is None:
        return integrate_adaptive(plant, controller, (system, work), x, (t0, t1), rtol=settings.rtol,
                                  atol=settings.atol if settings.atol is not None else settings.rtol,
                                  max_steps=MAX_ADAPTIVE_STEPS_PER_CHUNK, **common)
    kernels = (plant, controller, (system, work))
    if ahead:
        kernels = ahead.start(t0, settings.step, round((t1 - t0) / settings.step))
    try:
        return integrate_fixed(*kernels, x, (t0, t1), settings.step, **common)
    finally:
        if ahead:
            ahead.finish()


def _chunk_unit(output_step: float, sample_period: float | None, step: float | None) -> float:
    """The shortest interval (s) a chunk can span: a whole number of output steps, sample periods and steps."""
    unit = output_step
    for period in (sample_period, step):
        if period:
            unit = np.lcm(int(round(unit * 1e9)), int(round(period * 1e9))) / 1e9
    return unit


def _chunk_edges(t_end: float, output_step: float, sample_period: float | None, step: float | None) -> np.ndarray:
    unit = _chunk_unit(output_step, sample_period, step)
    chunk = CHUNK_S if step is None else max(CHUNK_S, CHUNK_STEPS * step)
    n = max(1, int(round(chunk / unit)))
    edges = np.arange(0.0, t_end, n * unit)
    return np.append(edges, t_end)


def interrupted_message(stop, reached: float) -> str:
    who = "the user" if stop.signum == signal.SIGINT else stop.words
    return f"interrupted by {who}; results kept up to t = {reached:.9g} s"


def _failure_message(run) -> str:
    """The integrator's message, with the state named and the runaway limit in units, for a diverged run."""
    if run.status not in (Status.OUT_OF_BOUNDS, Status.NON_FINITE) or run.fault_index < 0:
        return run.message
    index = run.fault_index
    coordinate = COORDINATE_NAMES[index % 3].replace("_", " ")
    symbol = coordinate if index < 3 else f"{coordinate} rate"
    what = symbol if index < 3 else f"the {symbol}"
    when = f"in the step after t = {run.t_reached:.9g} s"
    if run.status == Status.NON_FINITE:
        return f"{what} became NaN or infinite {when}"
    unit = "rad" if index < 3 else "rad/s"
    limit = STATE_LIMIT[index]
    return (f"{what} left |{symbol}| <= {limit:.6g} {unit} ({math.degrees(limit):.0f} {unit.replace('rad', 'deg')}) "
            f"{when}: the arm ran away from the motion")
