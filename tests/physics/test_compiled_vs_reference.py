"""The compiled hot path gives the same closed-loop trajectories as its plain-Python source.

Reference: the same plant, controller and fixed-step driver run by the Python interpreter in a subprocess with
``NUMBA_DISABLE_JIT=1`` (numba then returns the undecorated functions), so every kernel -- pose, muscle paths,
dynamics, load-sharing QP, scratch workspace, Runge-Kutta stages -- runs as plain Python.  The compiled run goes
through :func:`glenosim.integrate.solve.integrate_fixed`, the path :func:`glenosim.simulation.simulate.simulate` takes.
Both integrate the paper's motion from a perturbed start so that the feedback has work to do.
"""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from glenosim.engine.controller import controller
from glenosim.engine.plant import plant
from glenosim.engine.system import (
    COUNT_ACTUAL,
    COUNT_FEEDFORWARD,
    DIAGNOSTICS,
    MEMO_TIME,
    build_system,
    control_layout,
    new_workspace,
)
from glenosim.integrate.solve import integrate_fixed
from glenosim.integrate.tableau import RKF45
from glenosim.model.load import load_model
from glenosim.motion.library import paper_motion

RELATIVE_TOLERANCE = 1e-12  # of each array's largest magnitude (at least 1 in its unit)

# (controller, mode, step s, duration s, sample period s or None)
CASES = {
    "ff+fb": ("ff+fb", "continuous", 0.01, 0.05, None),
    "ff": ("ff", "continuous", 1e-3, 0.003, None),
    "ff+fb-single": ("ff+fb-single", "continuous", 0.01, 0.02, None),
    "zoh-feedback": ("ff+fb", "zoh-feedback", 0.005, 0.02, 0.01),
}
START_OFFSET = np.array([0.02, -0.01, 0.03, 0.1, 0.0, -0.1])  # rad, rad/s off the desired start

REFERENCE_SCRIPT = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    from glenosim.engine.plant import plant
    from glenosim.engine.controller import controller
    from glenosim.motion.library import paper_motion
    from glenosim.integrate import drivers
    from glenosim.integrate.tableau import RKF45
    from glenosim.model.load import load_model
    from glenosim.engine.system import build_system, new_workspace

    assert not hasattr(plant, "py_func"), "numba JIT is not disabled"
    cases, offset, out = json.loads(sys.argv[1]), np.array(json.loads(sys.argv[2])), sys.argv[3]
    model, motion = load_model("default"), paper_motion()
    a, b, _, c = RKF45.arrays()
    results = {}
    for name, (ctrl, mode, step, duration, period) in cases.items():
        system = build_system(model, motion.knots, motion.coeffs, controller=ctrl,
                              hold_feedback=mode == "zoh-feedback")
        x0 = np.concatenate(motion(0.0)[:2]) + offset
        n_steps = int(round(duration / step))
        per_sample = int(round(period / step)) if period else 0
        params = (system, new_workspace(system))
        raw = drivers.fixed_kernel(plant, controller, params, a, b, c, RKF45.fsal, x0, 0.0, step, n_steps,
                                   per_sample, np.arange(n_steps + 1), np.full(6, np.inf))
        results[name + "_x"], results[name + "_u"] = raw[4], raw[5]
    np.savez(out, **results)
    """
)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference") / "reference.npz"
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    subprocess.run([sys.executable, "-c", REFERENCE_SCRIPT, json.dumps(CASES), json.dumps(START_OFFSET.tolist()),
                    str(out)], check=True, env=env, timeout=300)
    return np.load(out)


def _compiled(ctrl, mode, step, duration, period):
    model, motion = load_model("default"), paper_motion()
    system = build_system(model, motion.knots, motion.coeffs, controller=ctrl,
                          hold_feedback=mode == "zoh-feedback")
    x0 = np.concatenate(motion(0.0)[:2]) + START_OFFSET
    return integrate_fixed(plant, controller, (system, new_workspace(system)), x0, (0.0, duration), step, tableau=RKF45,
                           sample_period=period)


def _assert_same(name, compiled, reference):
    assert compiled.shape == reference.shape, name
    assert np.all(np.isfinite(reference)), name
    scale = max(1.0, float(np.abs(reference).max()))
    diff = float(np.abs(compiled - reference).max())
    assert diff <= RELATIVE_TOLERANCE * scale, f"{name}: max difference {diff:.3g} (scale {scale:.3g})"


@pytest.mark.parametrize("case", CASES)
def test_compiled_matches_plain_python(case, reference):
    run = _compiled(*CASES[case])
    n = load_model("default").n_muscles
    layout = control_layout(n)
    _assert_same(f"{case} state", run.x, reference[case + "_x"])
    u_ref = reference[case + "_u"]
    for part in ("force_ff", "force_fb", "reserve_ff", "reserve_fb", "qp_status_ff", "qp_status_fb"):
        _assert_same(f"{case} {part}", run.u[:, layout[part]], u_ref[:, layout[part]])
    assert not np.array_equal(run.x[0], run.x[-1]), "the run did not move"


CALL_ORDERS = {  # (time s, state offset index) of a sequence of calls, repeats on purpose
    "stage pattern": [(0.5, 0), (0.5, 0), (0.6, 1), (0.6, 1), (0.5, 0), (0.6, 2)],
    "same time, new state": [(1.2, 0), (1.2, 1), (1.2, 2), (1.2, 0)],
    "same state, new time": [(2.0, 0), (2.1, 0), (2.0, 0)],
    "two times alternating": [(0.5, 0), (0.6, 1), (0.5, 2), (0.6, 0), (0.7, 1), (0.5, 0), (0.7, 2)],
}


@pytest.mark.parametrize("order", CALL_ORDERS)
@pytest.mark.parametrize("controller_name", ["ff", "ff+fb", "ff+fb-single"])
def test_workspace_memo_never_changes_a_result(order, controller_name):
    """Controller and plant called in any order on one workspace (so its memo records are hit or missed) give
    bitwise the results of the same calls each on a fresh workspace."""
    model, motion = load_model("default"), paper_motion()
    rng = np.random.default_rng(7)
    offsets = rng.normal(scale=[0.05, 0.05, 0.05, 0.2, 0.2, 0.2], size=(3, 6))

    system = build_system(model, motion.knots, motion.coeffs, controller=controller_name)

    def fresh():
        return system, new_workspace(system)

    shared = fresh()
    for t, k in CALL_ORDERS[order]:
        x = np.concatenate(motion(t)[:2]) + offsets[k]
        u = controller(t, x, shared)
        xdot = plant(t, x, u, shared)
        assert np.array_equal(u, controller(t, x, fresh()), equal_nan=True)
        assert np.array_equal(xdot, plant(t, x, u, fresh()))
        assert np.array_equal(shared[1].actual_memo[:6], x)
        assert shared[1].feedforward_memo[MEMO_TIME] == t


@pytest.mark.parametrize("controller_name", ["ff", "ff+fb"])
def test_fixed_step_evaluates_each_feedforward_time_once(controller_name):
    """RKF45 at a fixed step asks for the feedforward at five stage times per step (the sixth stage feeds only the
    error estimate and is not evaluated), one of them (c = 1) where the next step starts: the memo's two records
    make that four evaluations per step, plus the start; the actual-state terms are evaluated once per stage (the
    plant reuses the controller's)."""
    model, motion = load_model("default"), paper_motion()
    system = build_system(model, motion.knots, motion.coeffs, controller=controller_name)
    work = new_workspace(system)
    x0 = np.concatenate(motion(0.0)[:2]) + START_OFFSET
    n_steps = 40
    run = integrate_fixed(plant, controller, (system, work), x0, (0.0, n_steps * 1e-3), 1e-3, tableau=RKF45)
    assert run.counters.steps == n_steps
    # integrate_fixed's probe call of controller and plant at (t0, x0) computes what the first stage reuses; the
    # control stored at the last output time comes from one more controller call, at the final state
    final_control = controller_name != "ff"  # FF-only needs no state terms at x
    assert work.counts[COUNT_FEEDFORWARD] == 4 * n_steps + 1
    assert work.counts[COUNT_ACTUAL] == run.counters.rhs_calls + final_control


@pytest.mark.parametrize("hold_feedback", [False, True])
def test_plant_reads_no_diagnostics(hold_feedback):
    """The control vector's diagnostics record (QP status codes, failed wraps) is the controller's report, not an
    input: the plant's derivative is bitwise the same whatever it holds."""
    model, motion = load_model("default"), paper_motion()
    system = build_system(model, motion.knots, motion.coeffs, hold_feedback=hold_feedback)
    layout = control_layout(model.n_muscles)
    x = np.concatenate(motion(1.3)[:2]) + START_OFFSET
    u = controller(1.3, x, (system, new_workspace(system)))
    scrambled = u.copy()
    for name, _ in DIAGNOSTICS:
        scrambled[layout[name]] = np.nan
    assert np.array_equal(plant(1.3, x, u, (system, new_workspace(system))),
                          plant(1.3, x, scrambled, (system, new_workspace(system))))
