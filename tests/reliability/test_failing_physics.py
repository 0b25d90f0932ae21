"""Physics that fails is reported, never hidden: reserves when the muscles cannot do it (the run goes on, status
``reserves_used``), divergence of an unstable loop (the run stops within one step, status ``diverged`` with the
time and coordinate), a failing kernel (status ``numerical_error``).  The result up to the failure is kept and
written, and the printed summary starts with the status."""

import re
import subprocess
import sys

import numpy as np
import pytest
from reliability_helpers import default_doc, read_summary, run_cli, write_model

import glenosim.simulation.chunks as chunks_module
from glenosim import Settings, simulate
from glenosim.io.csvio import read_csv
from glenosim.io.sto import read_sto
from glenosim.kinematics.rotations import COORDINATE_NAMES
from glenosim.model.load import load_model
from glenosim.simulation.chunks import CHUNK_S, STATE_LIMIT

DIVERGED = re.compile(r"(?:the )?(\w[\w ]*) left \|\1\| <= ([0-9.]+) (rad|rad/s) \([0-9]+ deg(/s)?\) in the step after "
                      r"t = ([0-9.]+) s")


def test_infeasible_hand_load_continues_with_reserves_and_says_so(tmp_path):
    out = tmp_path / "out"
    code, stdout, _ = run_cli(["run", "--hand-load", "50", "--duration", "1", "--out", str(out), "--no-figures"])
    summary = read_summary(out)
    assert code == 0 and summary["status"] == "reserves_used"
    assert stdout.startswith("*** STATUS RESERVES_USED ***") and "reserves USED" in stdout
    assert summary["time_end_s"] == pytest.approx(1.0)  # the run went on to the end
    assert max(summary["reserve_peak_Nm"].values()) > 1.0
    # With a reserve weight of 1e16 the load-sharing optimum uses reserves only for what the muscles pulling in
    # the demanded direction cannot give at their maximum force (KKT): wherever reserves act, a muscle is at F_max.
    model = load_model("default")
    forces = read_sto(out / "muscle_forces.sto")
    total = np.column_stack([forces.column(name) for name in model.muscle_names])
    table = read_csv(out / "results.csv")
    reserve = np.column_stack([table.column(f"{name}_reserve_Nm") for name in COORDINATE_NAMES])
    assert total.shape[0] == reserve.shape[0] == summary["n_samples"]
    acting = np.abs(reserve).max(axis=1) > 1e-3
    assert np.count_nonzero(acting) == summary["counters"]["reserve_samples"] > 0
    assert np.all(np.any(total[acting] >= model.max_force * (1 - 1e-6), axis=1))


def test_without_the_abductors_reserves_carry_the_arm_and_the_run_says_so(tmp_path):
    doc = default_doc()
    for name in ("DELT_ANT", "DELT_MID", "DELT_POST", "SUPRA"):  # the deltoid and supraspinatus raise the arm
        del doc["muscles"][name]
    path = write_model(tmp_path / "no_abductors.toml", doc)
    result = simulate(path, None, Settings(duration=2.0))
    assert result.status == "reserves_used" and "cannot produce the demanded torques" in result.message
    assert result.counters["reserve_samples"] > result.n_samples // 2
    assert np.abs(result.reserve).max() > 0.5  # N m
    assert np.degrees(np.abs(result.tracking_error).max()) < 0.1  # with the reserves the motion is still tracked


ONE_MUSCLE_RUN = """
import sys, tomllib, tomli_w
from glenosim.model.load import shipped_model_path
from glenosim import Settings, simulate
doc = tomllib.loads(shipped_model_path("default").read_text())
doc["muscles"] = {"DELT_MID": doc["muscles"]["DELT_MID"]}
open(sys.argv[1], "w").write(tomli_w.dumps(doc))
result = simulate(sys.argv[1], None, Settings(duration=0.5))
print(result.status, result.counters["reserve_samples"], result.n_samples)
"""


def test_a_one_muscle_model_runs_on_reserves_without_crashing(tmp_path):
    """In a subprocess: a memory overrun in compiled code must fail this test, not the test session (it did,
    until the scratch workspace was sized from its layout for fewer than 6 muscles)."""
    run = subprocess.run([sys.executable, "-c", ONE_MUSCLE_RUN, str(tmp_path / "one.toml")], capture_output=True,
                         text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    status, reserve_samples, n_samples = run.stdout.split()
    assert status == "reserves_used" and reserve_samples == n_samples


@pytest.mark.parametrize("argv", [["--controller", "ff", "--step", "0.1", "--output-step", "0.1"],
                                  ["--controller", "ff", "--rtol", "1", "--atol", "1"],
                                  ["--step", "0.1", "--lambda", "200", "--output-step", "0.1"]],
                         ids=["ff-only-0.1s", "ff-only-adaptive-rtol-1", "gain-200-at-0.1s"])
def test_an_unstable_loop_stops_within_one_step_and_keeps_its_result(tmp_path, argv):
    out = tmp_path / "out"
    code, stdout, stderr = run_cli(["run", *argv, "--out", str(out), "--no-figures"])
    summary = read_summary(out)
    assert code == 3 and summary["status"] == "diverged", (code, summary["message"])
    assert stdout.startswith("*** STATUS DIVERGED ***") and "Traceback" not in stderr
    match = DIVERGED.search(summary["message"])
    assert match, summary["message"]
    what, limit, t_fail = match.group(1), float(match.group(2)), float(match.group(5))
    name = what.replace(" ", "_")
    # the last kept sample is the start of the failing step: outputs are at every step (fixed 0.1 s, no dense output,
    # whose interpolant may overshoot the limit in the last step before a divergence) or every 0.01 s with adaptive
    # steps clipped to them, so the failure is found in the step after the last output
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
    steps, so that chunks are CHUNK_S of simulated time.  The first call integrates the scratch chunk that loads
    the kernels before the run's clock starts (``chunks._load_kernels``)."""
    real = chunks_module.integrate_adaptive
    calls = []

    def failing(*args, **kwargs):
        calls.append(args[4])
        if len(calls) == 4:
            raise np.linalg.LinAlgError("Array must not contain infs or NaNs.")
        return real(*args, **kwargs)

    monkeypatch.setattr(chunks_module, "integrate_adaptive", failing)
    out = tmp_path / "out"
    code, stdout, _ = run_cli(["run", "--rtol", "1e-4", "--duration", "0.5", "--out", str(out), "--no-figures"])
    summary = read_summary(out)
    assert code == 3 and summary["status"] == "numerical_error"
    assert stdout.startswith("*** STATUS NUMERICAL_ERROR ***")
    assert calls[0][0] == 0.0 and calls[0][1] < CHUNK_S  # the scratch chunk
    t_start = calls[3][0]
    assert summary["time_end_s"] == pytest.approx(t_start) and t_start == pytest.approx(2 * CHUNK_S)
    assert f"results kept up to t = {t_start:.9g} s" in summary["message"]
    assert "LinAlgError" in summary["message"]
