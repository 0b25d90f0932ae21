"""The feedforward computed ahead of a fixed-step integration, on a second thread.

The feedforward (paper Eq. 3: inverse dynamics and the load-sharing QP along the desired motion) depends on time
only, and with fixed steps every time a run will ask for is known before it starts: the stage times
``t_i + c_s h``.  :func:`feedforward_times` lists them in the order the driver asks for them, leaving out those the
workspace's memo records will serve, and :func:`fill_schedule` computes them on a second thread (with its own
workspace) while the driver integrates, publishing each record as it completes it
(:mod:`glenosim._native.handoff`).  :class:`FeedforwardAhead` installs :func:`scheduled_plant` and
:func:`scheduled_controller` for such a chunk: where the time asked for is in neither of the workspace's records,
they take the schedule's next record when it is that of that time (:func:`take_scheduled`), and then call the
plain plant and controller, which find it there (or compute it when the schedule did not have it).  The two are
thin: the physics stays compiled once, in the plain kernels.  A record is the same function of time on the same
arrays, so a run gives bitwise the results it gives on one thread.

If the producer falls behind for longer than the schedule's patience (another process on the core, say), the
integrating thread computes that record itself and the producer skips past it: a busy machine costs at most the
patience per record, never a wrong or a lost result.  Only fixed-step runs that evaluate the feedforward at every
stage use it (continuous control and ``hold="feedback"``).
"""

import os
from concurrent.futures import ThreadPoolExecutor
from typing import NamedTuple

import numpy as np
from numba import njit

from glenosim._native.borrow import borrowed
from glenosim._native.handoff import load_acquire, spin_pause, store_release
from glenosim.engine.controller import controller, feedforward_into
from glenosim.engine.plant import plant
from glenosim.engine.system import (
    COUNT_FEEDFORWARD,
    MEMO_TIME,
    feedforward_record_size,
    holds_feedforward,
    move_feedforward,
    new_workspace,
)
from glenosim.integrate.stepper import stage_time

PATIENCE = 500
"""Pauses (about 25 ns each here) the integrating thread waits for a record before computing it itself; a few
feedforward evaluations' worth."""


class Schedule(NamedTuple):
    """The feedforward records of one chunk, computed ahead: ``time`` (m,) s in the order they are asked for,
    ``records`` (m, feedforward_record_size(n)) in the layout of :func:`glenosim.engine.system.move_feedforward`, and
    ``state`` (N_SCHEDULE_STATE,) int64, the hand-off counters (SCHEDULE_*)."""

    time: np.ndarray
    records: np.ndarray
    state: np.ndarray


SCHEDULE_FILLED, SCHEDULE_CURSOR, SCHEDULE_DONE, SCHEDULE_STOP, SCHEDULE_PATIENCE, SCHEDULE_TAKEN = range(6)
"""Entries of Schedule.state: records complete below this index (written by the producer); the next record the
consumer asks for (written by the consumer); the producer has finished; the consumer asks it to stop; how many
pauses the consumer waits for a record before it computes it itself; records the consumer took."""
N_SCHEDULE_STATE = SCHEDULE_TAKEN + 1


def new_schedule(times, n_muscles: int, patience: int) -> Schedule:
    """An empty :class:`Schedule` of ``times`` (s)."""
    state = np.zeros(N_SCHEDULE_STATE, dtype=np.int64)
    state[SCHEDULE_PATIENCE] = patience
    return Schedule(times, np.full((times.shape[0], feedforward_record_size(n_muscles)), np.nan), state)


@njit(cache=True, error_model="numpy", forceinline=True)
def take_scheduled(work, schedule, t):
    """Make the schedule's next record the current feedforward of ``work`` if it is that of time t (s), waiting up
    to the schedule's patience for the producer to publish it; True when taken.  Either way a time asked for in its
    turn moves the cursor on, so the producer skips what the consumer computes itself."""
    state = schedule.state
    k = state[SCHEDULE_CURSOR]
    if k >= schedule.time.shape[0] or schedule.time[k] != t:
        return False
    waited = 0
    while load_acquire(state, SCHEDULE_FILLED) <= k:
        if waited >= state[SCHEDULE_PATIENCE] or load_acquire(state, SCHEDULE_DONE) != 0:
            break
        spin_pause()
        waited += 1
    taken = load_acquire(state, SCHEDULE_FILLED) > k
    store_release(state, SCHEDULE_CURSOR, k + 1)  # the producer skips entries below the cursor
    if not taken:
        return False
    move_feedforward(work, schedule.records[k], True, False)
    state[SCHEDULE_TAKEN] += 1
    return True


@njit(cache=True, error_model="numpy", forceinline=True)
def take_from_schedule(t, work, schedule):
    """Where the feedforward of time t (s) is in neither of the workspace's records, make the schedule's record of
    it the current one as :func:`glenosim.engine.controller.feedforward_into` would make a computed one (the
    current record becomes the previous); otherwise, or when the schedule does not have it, leave the workspace as
    it is for the plain kernels to find or compute it."""
    if holds_feedforward(work, t) or work.previous_feedforward[MEMO_TIME] == t:
        return
    move_feedforward(work, work.previous_feedforward, True, True)
    if not take_scheduled(work, schedule, t):
        move_feedforward(work, work.previous_feedforward, True, True)  # undone: the plain kernel computes it


@njit(cache=True, error_model="numpy", nogil=True)
def scheduled_plant(t, x, u, params):
    """The plant with ``params = (system, workspace, schedule)``: the feedforward it needs (``hold="feedback"``)
    taken from the schedule when there."""
    system, work, schedule = borrowed(params)  # the caller holds params until we return
    if system.hold_feedback:
        take_from_schedule(t, work, schedule)
    return plant(t, x, u, (system, work))  # a call, not inlined: the physics is compiled once, in the plant


@njit(cache=True, error_model="numpy", nogil=True)
def scheduled_controller(t, x, params):
    """The controller with ``params = (system, workspace, schedule)``: its feedforward taken from the schedule when
    there."""
    system, work, schedule = borrowed(params)  # the caller holds params until we return
    take_from_schedule(t, work, schedule)
    return controller(t, x, (system, work))  # a call, not inlined: the physics is compiled once, in the controller


@njit(cache=True)
def feedforward_times(t0, h, n_steps, c, current, previous):
    """Times (s) at which a fixed-step run of ``n_steps`` steps ``h`` from ``t0`` with nodes ``c`` evaluates a
    feedforward it does not hold, in order, given the times of the workspace's current and previous records
    (NaN: empty).  Every stage of every step asks (continuous control, or the plant under ``hold="feedback"``), as do
    the start and the end; a time found in one of the two records costs nothing and swaps them as in
    :func:`glenosim.engine.controller.feedforward_into`."""
    n_stages = c.shape[0]
    out = np.empty(1 + n_steps * n_stages)
    m = 0
    for i in range(n_steps + 1):
        t = t0 + i * h
        t_next = t0 + (i + 1) * h
        for s in range(n_stages if i < n_steps else 1):
            ts = stage_time(t, c[s], h, t_next)
            if ts == current:
                continue
            if ts == previous:
                current, previous = previous, current
                continue
            out[m] = ts
            m += 1
            current, previous = ts, current
    return out[:m].copy()


@njit(cache=True, nogil=True, error_model="numpy")
def fill_schedule(system, work, schedule):
    """Compute the feedforward at the schedule's times on ``system`` with ``work`` (the producer's own workspace)
    into its records, publishing each as complete, skipping those the consumer has passed and stopping when asked
    to."""
    system, work, schedule = borrowed((system, work, schedule))  # the caller holds them until we return
    times, records, state = schedule
    k = 0
    while k < times.shape[0]:
        if load_acquire(state, SCHEDULE_STOP) != 0:
            break
        k = max(k, load_acquire(state, SCHEDULE_CURSOR))
        if k >= times.shape[0]:
            break
        feedforward_into(times[k], system, work)
        move_feedforward(work, records[k], False, True)
        store_release(state, SCHEDULE_FILLED, k + 1)
        k += 1
    store_release(state, SCHEDULE_DONE, 1)


@njit(cache=True, error_model="numpy")
def feedforward_loop(system, work, times):
    """Evaluate the feedforward at each of ``times`` (s) in turn, on this thread (a benchmark of one evaluation);
    returns the sum of the QP status codes."""
    system, work = borrowed((system, work))  # the caller holds them until we return
    total = 0
    for k in range(times.shape[0]):
        total += feedforward_into(times[k], system, work)[0]
    return total


def available_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class FeedforwardAhead:
    """A second thread that computes a fixed-step chunk's feedforward while the driver integrates it.

    ``system`` and ``work``: the run's :class:`~glenosim.engine.system.SystemArrays` and workspace; ``c``: the
    tableau's nodes; ``patience``: see :data:`PATIENCE` (its default).  :meth:`start` starts the producer on a chunk
    and returns the plant, controller and params to integrate it with; :meth:`finish` stops and joins it; ``taken``
    counts the records the run took from it.
    """

    def __init__(self, system, work, c, patience: int | None = None):
        self._system, self._work = system, work
        self._producer = new_workspace(system)
        self._c = np.ascontiguousarray(c, dtype=np.float64)
        self._patience = int(PATIENCE if patience is None else patience)
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="glenosim-feedforward")
        self._job = None
        self._schedule = None
        self.taken = 0

    def start(self, t0: float, h: float, n_steps: int):
        """``(plant, controller, params)`` for a chunk of ``n_steps`` steps ``h`` (s) from ``t0`` (s), its
        feedforward under way."""
        times = feedforward_times(float(t0), float(h), int(n_steps), self._c, self._work.feedforward_memo[MEMO_TIME],
                                  self._work.previous_feedforward[MEMO_TIME])
        self._schedule = new_schedule(times, self._system.weights.shape[0], self._patience)
        self._job = self._pool.submit(_produce, self._system, self._producer, self._schedule)
        return scheduled_plant, scheduled_controller, (self._system, self._work, self._schedule)

    def finish(self) -> None:
        """Stop the producer (it may be ahead of an integration that stopped early) and wait for it."""
        if self._job is None:
            return
        self._schedule.state[SCHEDULE_STOP] = 1
        job, self._job = self._job, None
        job.result()
        self.taken += int(self._schedule.state[SCHEDULE_TAKEN])

    def close(self) -> None:
        self.finish()
        self._pool.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _produce(system, work, schedule):
    try:
        fill_schedule(system, work, schedule)
    finally:
        schedule.state[SCHEDULE_DONE] = 1  # also if it failed: the consumer then computes what is missing itself


def evaluation_counts(work, ahead: FeedforwardAhead | None = None) -> dict:
    """Feedforward evaluations of a run so far, and how many of them the second thread computed (which depends
    on how the threads happened to run)."""
    taken = ahead.taken if ahead else 0
    return dict(feedforward_evaluations=int(work.counts[COUNT_FEEDFORWARD]) + taken, feedforward_ahead=taken)
