"""The feedforward computed ahead on a second thread (glenosim.engine.ahead) changes no result.

Reference: the same run on one thread.  Every output must be bitwise equal, whichever thread computed each
feedforward record.  With unlimited patience every record comes from the second thread, which shows that
:func:`~glenosim.engine.ahead.feedforward_times` lists exactly the times the integration asks for.
"""

import dataclasses

import numpy as np
import pytest

from glenosim import Settings, simulate
from glenosim.engine import ahead
from glenosim.engine.ahead import (
    SCHEDULE_CURSOR,
    SCHEDULE_DONE,
    SCHEDULE_FILLED,
    SCHEDULE_PATIENCE,
    SCHEDULE_TAKEN,
    Schedule,
    new_schedule,
    take_scheduled,
)
from glenosim.engine.controller import feedforward_into
from glenosim.engine.system import (
    FEEDFORWARD_RECORD,
    MEMO_TIME,
    build_system,
    move_feedforward,
    muscle_vectors_of,
    new_workspace,
)
from glenosim.errors import InputError
from glenosim.model.load import load_model
from glenosim.motion.library import paper_motion

RESULT_FIELDS = ("time", "q", "qd", "q_desired", "qd_desired", "force_ff", "force_fb", "reserve", "muscle_length",
                 "joint_force_thorax", "joint_force_scapula", "joint_force_angle")

CASES = {  # settings of a short run each
    "ff": Settings(controller="ff", step=1e-3, duration=0.3),
    "ff+fb": Settings(controller="ff+fb", step=0.01, duration=1.0),
    "ff+fb-single": Settings(controller="ff+fb-single", step=0.01, duration=0.5),
    "zoh-feedback": Settings(controller="ff+fb", step=0.005, duration=0.5, sample_period=0.02, hold="feedback"),
    "dopri54 (FSAL)": Settings(controller="ff+fb", step=0.01, duration=0.5, integrator="dopri54"),
    "several chunks": Settings(controller="ff", step=1e-4, duration=0.45, output_step=0.05),
}


@pytest.mark.parametrize("case", CASES)
def test_second_thread_gives_bitwise_the_one_thread_results(case, monkeypatch):
    settings = CASES[case]
    one = simulate("default", settings=dataclasses.replace(settings, threads=1))
    monkeypatch.setattr(ahead, "PATIENCE", 2**62)  # wait for every record: all of them come from the producer
    two = simulate("default", settings=dataclasses.replace(settings, threads=2))
    assert one.status == two.status == "ok"
    for name in RESULT_FIELDS:
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
    assert one.counters["feedforward_ahead"] == 0
    assert two.counters["feedforward_ahead"] == two.counters["feedforward_evaluations"]  # none on the main thread
    assert two.counters["feedforward_evaluations"] == one.counters["feedforward_evaluations"] > 0


def test_runs_that_cannot_use_it_stay_on_one_thread():
    for settings in (Settings(step=None, rtol=1e-6, threads=2),  # adaptive steps: times unknown in advance
                     Settings(sample_period=0.02, hold="all", threads=2),  # feedforward only at samples
                     Settings(threads=1)):
        assert not settings.feedforward_ahead()
    assert Settings(threads=2).feedforward_ahead()
    with pytest.raises(InputError, match="threads"):
        Settings(threads=3).check()


def _system():
    motion = paper_motion()
    return build_system(load_model("default"), motion.knots, motion.coeffs, controller="ff")


def _record_at(t):
    """The feedforward record of time t computed on a fresh workspace (layout FEEDFORWARD_RECORD)."""
    system = _system()
    work = new_workspace(system)
    feedforward_into(t, system, work)
    out = np.empty(work.previous_feedforward.shape[0])
    move_feedforward(work, out, False, True)
    return out


def test_producer_skips_what_the_consumer_has_passed():
    system = _system()
    schedule = new_schedule(np.array([0.1, 0.2, 0.3, 0.4, 0.5]), system.weights.shape[0], patience=0)
    schedule.state[SCHEDULE_CURSOR] = 2  # the consumer computed the first two itself
    ahead.fill_schedule(system, new_workspace(system), schedule)
    assert np.isnan(schedule.records[:2]).all()
    for k in (2, 3, 4):
        assert np.array_equal(schedule.records[k], _record_at(schedule.time[k]))
    assert schedule.state[SCHEDULE_FILLED] == schedule.time.size and schedule.state[SCHEDULE_DONE] == 1


def test_consumer_takes_only_the_next_published_record():
    system = _system()
    work = new_workspace(system)
    n = system.weights.shape[0]
    times = np.array([0.7, 0.8])
    schedule = Schedule(times, np.stack([_record_at(0.7), _record_at(0.8)]),
                        new_schedule(times, n, patience=0).state)
    state = schedule.state
    assert not take_scheduled(work, schedule, 0.8)  # not its turn: nothing moves
    assert state[SCHEDULE_CURSOR] == 0
    state[SCHEDULE_DONE] = 1  # the producer has stopped before publishing 0.7 (patience 0)
    assert not take_scheduled(work, schedule, 0.7)
    assert state[SCHEDULE_CURSOR] == 1  # computed by the consumer: the producer must skip it
    state[SCHEDULE_FILLED] = 2
    state[SCHEDULE_PATIENCE] = 0
    assert take_scheduled(work, schedule, 0.8)
    assert state[SCHEDULE_CURSOR] == 2 and state[SCHEDULE_TAKEN] == 1
    assert work.feedforward_memo[MEMO_TIME] == 0.8
    force_ff = schedule.records[1, FEEDFORWARD_RECORD:FEEDFORWARD_RECORD + n]
    assert np.array_equal(muscle_vectors_of(work).force_ff, force_ff)
    assert not take_scheduled(work, schedule, 0.9)  # past the end
