"""Physics that fails is reported, never hidden: reserves when the muscles cannot do it (the run goes on, status
``reserves_used``), divergence of an unstable loop (the run stops within one step, status ``diverged`` with the
time and coordinate), a failing kernel (status ``numerical_error``).  The result up to the failure is kept and
written, and the printed summary starts with the status."""

import re

import numpy as np
import pytest
from reliability_helpers import default_doc, read_summary, run_cli, write_model

import glenosim.simulate as simulate_module
from glenosim.kinematics.rotations import COORDINATE_NAMES
from glenosim.model.load import load_model
from glenosim.results.sto import read_sto
from glenosim.simulate import CHUNK_S, STATE_LIMIT, Settings, simulate

DIVERGED = re.compile(r"state (\w+) left \|\1\| <= ([0-9.]+) in the step after t = ([0-9.]+) s")


def test_infeasible_hand_load_continues_with_reserves_and_says_so(tmp_path):
    out = tmp_path / "out"
    code, stdout, _ = run_cli(["run", "--hand-load", "50", "--duration", "1", "--out", str(out), "--no-figures"])
    summary = read_summary(out)
    assert code == 0 and summary["status"] == "reserves_used"
    assert stdout.startswith("*** STATUS RESERVES_USED ***") and "reserves USED" in stdout
    assert summary["time_end_s"] == pytest.approx(1.0)  # the run went on to the end
    assert max(summary["reserve_peak_Nm"].values()) > 1.0
    # With a reserve weight of 1e16 reserves only make up what saturated muscles cannot give: where they are
    # largest some muscle is at its maximum force.
    model = load_model("default")
    forces = read_sto(out / "muscle_forces.sto")
    total = np.column_stack([forces.column(name) for name in model.muscle_names])
    assert total.shape[0] == summary["n_samples"]
    saturated = np.any(total >= model.max_force * (1 - 1e-6), axis=1)
    assert np.count_nonzero(saturated) >= summary["counters"]["reserve_samples"]


def test_a_direction_no_muscle_can_actuate_is_carried_by_reserves(tmp_path):
    doc = default_doc()
    doc["muscles"] = {"DELT_MID": doc["muscles"]["DELT_MID"]}  # one line cannot give three independent torques
    path = write_model(tmp_path / "one_muscle.toml", doc)
    result = simulate(path, None, Settings(duration=0.5))
    assert result.status == "reserves_used" and "cannot produce the demanded torques" in result.message
    assert result.counters["reserve_samples"] == result.n_samples  # at every output time
    assert np.count_nonzero(np.abs(result.reserve).max(axis=0) > 1e-3) >= 2
    assert np.degrees(np.abs(result.tracking_error).max()) < 0.1  # with the reserves the motion is still tracked


@pytest.mark.parametrize("argv", [["--controller", "ff", "--step", "0.1"],
                                  ["--controller", "ff", "--rtol", "1", "--atol", "1"],
                                  ["--step", "0.1", "--lambda", "200"]],
                         ids=["ff-only-0.1s", "ff-only-adaptive-rtol-1", "gain-200-at-0.1s"])
def test_an_unstable_loop_stops_within_one_step_and_keeps_its_result(tmp_path, argv):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli(["run", *argv, "--out", str(out), "--no-figures"])
    summary = read_summary(out)
    assert code == 3 and summary["status"] == "diverged", (code, summary["message"])
    assert stdout.startswith("*** STATUS DIVERGED ***") and "Traceback" not in stderr
    match = DIVERGED.search(summary["message"])
    assert match, summary["message"]
    name, limit, t_fail = match.group(1), float(match.group(2)), float(match.group(3))
    # the last kept sample is the start of the failing step: outputs are at every step (fixed 0.1 s) or every
    # 0.01 s with adaptive steps clipped to them, so the failure is found in the step after the last output
    assert summary["time_end_s"] == pytest.approx(t_fail, abs=1e-9)
    kinematics = read_sto(out / "kinematics.sto")
    assert kinematics.time.shape[0] == summary["n_samples"] > 1
    assert kinematics.time[-1] == pytest.approx(t_fail, abs=1e-6)
    states = [np.radians(kinematics.column(c)) for c in COORDINATE_NAMES]
    assert np.all(np.isfinite(states)) and np.all(np.abs(states) <= STATE_LIMIT[:3, None])
    component = [*COORDINATE_NAMES, *(f"{c}_rate" for c in COORDINATE_NAMES)].index(name)
    assert limit == pytest.approx(STATE_LIMIT[component], rel=1e-5)


def test_a_kernel_failure_keeps_the_chunks_before_it(tmp_path, monkeypatch):
    """Fault injection: the integrator raises on the third chunk (as numba's linear algebra does on NaN).  Adaptive
    steps, so that chunks are CHUNK_S of simulated time."""
    real = simulate_module.integrate_adaptive
    calls = []

    def failing(*args, **kwargs):
        calls.append(args[4])
        if len(calls) == 3:
            raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
        return real(*args, **kwargs)

    monkeypatch.setattr(simulate_module, "integrate_adaptive", failing)
    out = tmp_path / "out"
    code, stdout, _ = run_cli(["run", "--rtol", "1e-4", "--duration", "0.5", "--out", str(out), "--no-figures"])
    summary = read_summary(out)
    assert code == 3 and summary["status"] == "numerical_error"
    assert stdout.startswith("*** STATUS NUMERICAL_ERROR ***")
    t_start = calls[2][0]
    assert summary["time_end_s"] == pytest.approx(t_start) and t_start == pytest.approx(2 * CHUNK_S)
    assert f"results kept up to t = {t_start:.9g} s" in summary["message"]
    assert "LinAlgError" in summary["message"]
