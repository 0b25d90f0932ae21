"""What a run reports at its output times, from the sampled states and controls: the physics of each sample.

The integrator keeps the state ``x = (q, qd)`` and control ``u`` at each output time; the forward stage
(:func:`glenosim.dynamics.forward.state_terms`) recomputes the pose, paths and equations of motion there, and
from them the actual acceleration, the joint reaction force (:mod:`glenosim.dynamics.joint_reaction`), the power
the moving girdle delivers, and the part of the demanded torque no muscle forces can produce
(:mod:`glenosim.control.feasibility`).  With the feedback held alone the feedforward reported is the one in force
at each output time (the plant's), not the one held with the feedback.
"""

from typing import NamedTuple

import numpy as np

from glenosim.control.feasibility import unreachable_torque
from glenosim.dynamics.forward import solve3, state_terms
from glenosim.dynamics.joint_reaction import girdle_power
from glenosim.dynamics.kernels import joint_reaction
from glenosim.engine.controller import controller, feedforward
from glenosim.engine.plant import plant
from glenosim.engine.system import control_layout, new_workspace
from glenosim.integrate.dense import hermite_states, output_times


class SampleOutputs(NamedTuple):
    """Per output time (k samples, n muscles; thorax frame unless named): ``force_ff``, ``force_fb`` (k, n) N as
    reported; ``reserve`` (k, 3) N m; ``length`` (k, n) m; ``body_R`` (k, 4, 3, 3), ``body_origin`` (k, 4, 3) m;
    ``joint_force_thorax`` and ``joint_force_scapula`` (k, 3) N, the force of the humerus on the glenoid;
    ``girdle_power`` (k,) W; ``demanded`` (k, 3) N m, the generalized torque of the forces and reserves;
    ``arms`` (k, 3, n) m, the generalized muscle matrix B; ``unreachable`` (k, 3) N m; ``wrap_failures``."""

    force_ff: np.ndarray
    force_fb: np.ndarray
    reserve: np.ndarray
    length: np.ndarray
    body_R: np.ndarray
    body_origin: np.ndarray
    joint_force_thorax: np.ndarray
    joint_force_scapula: np.ndarray
    girdle_power: np.ndarray
    demanded: np.ndarray
    arms: np.ndarray
    unreachable: np.ndarray
    wrap_failures: int


def sample_outputs(system, t, xs, us) -> SampleOutputs:
    """The physics at each output time ``t`` (s) of the states ``xs`` (k, 6) under the controls ``us``, on
    ``system`` (:class:`glenosim.engine.system.SystemArrays`)."""
    n = system.weights.shape[0]
    work = new_workspace(system)
    layout = control_layout(n)
    k = t.shape[0]
    length = np.zeros((k, n))
    body_R, body_origin = np.zeros((k, 4, 3, 3)), np.zeros((k, 4, 3))
    jf_thorax, jf_scapula, power = np.zeros((k, 3)), np.zeros((k, 3)), np.zeros(k)
    unreachable, demanded, arms = np.zeros((k, 3)), np.zeros((k, 3)), np.zeros((k, 3, n))
    wrap_failures = 0
    force_ff = us[:, layout["force_ff"]].copy()
    reserve_ff = us[:, layout["reserve_ff"]].copy()
    force_fb, reserve_fb = us[:, layout["force_fb"]], us[:, layout["reserve_fb"]]
    for i in range(k):
        if system.hold_feedback:  # the feedforward in force at t[i], not the one held with the feedback
            feedforward(t[i], system, work, force_ff[i], reserve_ff[i])
        q, qd = xs[i, :3].copy(), xs[i, 3:].copy()
        terms, fails = state_terms(system, q, qd)
        wrap_failures += fails
        length[i], body_R[i], body_origin[i] = terms.length, terms.body_R, terms.body_origin
        force = force_ff[i] + force_fb[i]
        if system.hold_feedback:
            force = np.minimum(np.maximum(force, system.force_min), system.force_max)
        reserve = reserve_ff[i] + reserve_fb[i]
        demanded[i], arms[i] = terms.B @ force + reserve, terms.B
        if np.any(reserve):  # without reserves D = B F with F >= 0 lies in the cone: nothing is unreachable
            unreachable[i] = unreachable_torque(terms.B, demanded[i])
        qdd = solve3(terms.M, demanded[i] - terms.C - terms.G)
        jf_thorax[i] = joint_reaction(q, qd, qdd, system.mass, system.com, system.gravity, terms.J, terms.bias, force,
                                      np.ascontiguousarray(terms.humerus_pull))
        power[i] = girdle_power(system, q, qd, qdd, terms, force, reserve, -jf_thorax[i])
        jf_scapula[i] = terms.body_R[2].T @ jf_thorax[i]
    return SampleOutputs(force_ff, force_fb.copy(), reserve_ff + reserve_fb, length, body_R, body_origin, jf_thorax,
                         jf_scapula, power, demanded, arms, unreachable, wrap_failures)


def dense_outputs(system, held: bool, output_step: float, t, xs, us):
    """Outputs every ``output_step`` (s) from a fixed-step run sampled at every step: states by cubic Hermite
    interpolation (:mod:`glenosim.integrate.dense`) with the derivatives under the control in force during each
    step; the control at each output time as the run would report it (the controller there, or the value held
    when ``held``)."""
    finite = np.flatnonzero(~np.all(np.isfinite(xs), axis=1))
    last = int(finite[0]) if finite.size else t.size  # interpolate the finite part; keep a failure's last rows
    if last < 2:
        return t, xs, us
    params = (system, new_workspace(system))
    slope_start = np.array([plant(t[i], xs[i], us[i], params) for i in range(last - 1)])
    slope_end = np.array([plant(t[i + 1], xs[i + 1], us[i] if held else us[i + 1], params) for i in range(last - 1)])
    t_out = output_times(t[0], t[last - 1], output_step)
    x_out, _ = hermite_states(t[:last], xs[:last], slope_start, slope_end, t_out)
    if held:
        u_out = us[np.searchsorted(t[:last], t_out, side="right") - 1]
    else:
        u_out = np.array([controller(ti, xi, params) for ti, xi in zip(t_out, x_out)])
    return (np.concatenate([t_out, t[last:]]), np.concatenate([x_out, xs[last:]]),
            np.concatenate([u_out, us[last:]]))
