"""`glenosim bench` rows: the JSON fields the speed issue asks for, with values that agree with the run's own
counters (timings are printed, never asserted)."""

import json

import numpy as np
import pytest

from glenosim.commands import bench
from glenosim.commands.bench import PAPER_S, simulation_row, table
from glenosim.engine.ahead import feedforward_loop
from glenosim.engine.system import COUNT_FEEDFORWARD, build_system, new_workspace
from glenosim.model.load import load_model
from glenosim.motion.library import paper_motion


@pytest.mark.parametrize("arm, threads", [("default", 1), ("source", 1), ("default", 2), ("multiline", 1)])
def test_simulation_row_has_the_documented_fields(arm, threads):
    row = simulation_row("ff+fb", 0.1, repeats=2, arm=arm, threads=threads)
    row = json.loads(json.dumps(row))  # what --json writes
    assert row["controller"] == "ff+fb" and row["step_s"] == 0.1 and row["arm"] == arm
    assert row["threads"] == threads
    assert row["paper_s"] == pytest.approx(PAPER_S[("ff+fb", 0.1)])
    assert row["rhs_calls"] == 5 * 72  # RKF45: five stages per fixed step, 72 steps of 0.1 s
    assert row["simulated_s"] == pytest.approx(7.2)
    assert row["us_per_rhs"] == pytest.approx(row["wall_s_median"] / row["rhs_calls"] * 1e6)
    assert row["rhs_per_s"] == pytest.approx(row["rhs_calls"] / row["wall_s_median"])
    assert row["cpu_us_per_rhs"] == pytest.approx(row["cpu_s_median"] / row["rhs_calls"] * 1e6)
    assert row["paper_ratio"] == pytest.approx(row["paper_s"] / row["wall_s_median"])
    assert row["total_s_median"] >= row["wall_s_median"] > 0
    variant = {"source": ", source arm", "multiline": ", multiline"}.get(arm, "")
    assert f"FF+FB h=0.1 s{variant}, {threads} thr" in table([row])



def test_evaluation_row_times_one_feedforward_per_time(monkeypatch):
    monkeypatch.setattr(bench, "EVALUATION_TIMES", 50)
    row = json.loads(json.dumps(bench.evaluation_row(repeats=2)))
    assert row["kind"] == "evaluation" and row["evaluations"] == 50
    assert row["us_per_rhs"] == pytest.approx(row["wall_s_median"] / 50 * 1e6)
    assert "one evaluation: 11 paths" in table([row])
    motion = paper_motion()
    system = build_system(load_model("default"), motion.knots, motion.coeffs, controller="ff")
    work = new_workspace(system)
    feedforward_loop(system, work, np.linspace(0.0, motion.duration, 50))
    assert work.counts[COUNT_FEEDFORWARD] == 50  # distinct times: every one evaluated, none from a memo
