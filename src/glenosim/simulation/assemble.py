"""From a run's samples to its :class:`~glenosim.results.result.Result`: the physics at the output times
(:func:`glenosim.engine.outputs.sample_outputs`), the glenoid stability, the reachability of the demanded torques,
the path monitor, the flags and their messages, and the provenance summary.json records."""

import hashlib
import platform
import time as wallclock

import numba
import numpy as np
import scipy

from glenosim._version import __version__
from glenosim.control.feasibility import reserve_cause, strength_factor, strength_limited
from glenosim.control.qp import QP_OK, QP_UNSTABLE
from glenosim.control.stability import glenoid_components, glenoid_frame, stability_ratio
from glenosim.dynamics.joint_reaction import angle_to_axis
from glenosim.engine.outputs import sample_outputs
from glenosim.engine.system import control_layout
from glenosim.geometry.monitor import (
    INSIDE_THRESHOLD_M,
    JUMP_THRESHOLD_M,
    PathGeometry,
    find_path_jumps,
    paths_inside,
)
from glenosim.kinematics.rotations import COORDINATE_NAMES
from glenosim.model.load import model_label
from glenosim.results.result import OUTSIDE_RATIO_TOL, RESERVE_THRESHOLD_NM, Result
from glenosim.simulation.settings import Settings

PAPER_MOTION = "paper"
"""The name of the seed paper's motion as ``simulate``'s motion argument and in summary.json."""


def stability_of(model, settings: Settings) -> str:
    """The run's stability condition: the setting, else the model's ``glenoid.stability``; ``off`` with the LQR
    feedback, whose held QP has none."""
    if settings.stability is not None:
        return settings.stability
    return "off" if settings.feedback == "lqr" else model.glenoid.stability


def assemble(model, reference, system, settings, t, xs, us, status, message, counters, *,
             motion_sha256=None, motion_name=PAPER_MOTION) -> Result:
    """Post-process the sampled run into a Result: desired motion, lengths, body poses, joint reaction, girdle
    power, glenoid stability, reachability, flags."""
    layout = control_layout(model.n_muscles)
    k = t.shape[0]
    out = sample_outputs(system, t, xs, us)
    desired = [reference(ti) for ti in t]
    q_d = np.array([d[0] for d in desired]).reshape(k, 3)
    qd_d = np.array([d[1] for d in desired]).reshape(k, 3)
    reserve, unreachable, jf_scapula = out.reserve, out.unreachable, out.joint_force_scapula
    wrap_failures, jf_angle = out.wrap_failures, np.zeros(k)
    frame = glenoid_frame(model)  # rows: the glenoid centre line and the cone's two axes, scapula frame
    if k:  # a zero force has no direction: angle 0
        jf_angle = np.where(np.linalg.norm(jf_scapula, axis=1) > 0, angle_to_axis(jf_scapula, frame[0]), 0.0)
    jf_glenoid = glenoid_components(jf_scapula, frame)
    ratio = stability_ratio(jf_scapula, frame, model.glenoid.half_angles) if k else np.zeros(0)
    last_qp = layout["qp_status_ff" if settings.controller == "ff" else "qp_status_fb"].start
    slack_used = (us[:, last_qp].astype(np.int64) & QP_UNSTABLE) != 0
    strength = np.zeros(k)
    for i in np.flatnonzero(strength_limited(reserve, unreachable)):
        strength[i] = strength_factor(out.arms[i], out.demanded[i], system.force_max)
    qp_bad = (us[:, layout["qp_status_ff"]] != QP_OK) | (us[:, layout["qp_status_fb"]] != QP_OK)
    reserve_samples = int(np.sum(np.abs(reserve).max(axis=1) > RESERVE_THRESHOLD_NM)) if k else 0
    qp_in_plant = counters["rhs_calls"] if system.hold_feedback else 0  # the per-stage feedforward
    jumps = find_path_jumps(PathGeometry(model), t, xs[:, :3], out.length)
    inside = paths_inside(model, t, out.body_R, out.body_origin)
    counters.update(stability_slack_samples=int(slack_used.sum()))
    counters.update(qp_calls=counters["controller_calls"] * (1 if settings.controller == "ff" else 2) + qp_in_plant,
                    qp_nonzero_status_samples=int(qp_bad.sum()), reserve_samples=reserve_samples,
                    wrap_failures=wrap_failures, path_jumps=len(jumps), paths_inside=len(inside))
    flags = []  # most severe first: a failed wrap makes the geometry approximate, reserves keep it exact
    if wrap_failures:
        flags.append(("wrap_failed", f"{wrap_failures} muscle wraps failed at output times; a straight line was "
                                     "used for them"))
    outside = ratio > 1.0 + OUTSIDE_RATIO_TOL
    if outside.any():
        if stability_of(model, settings) == "off":
            why = "the stability condition is off"
        else:
            why = (f"the muscles cannot keep it inside at {int((outside & slack_used).sum())} of them (the load "
                   "sharing needed its stability slack)")
            if (outside & ~slack_used).any():
                why += (f"; at {int((outside & ~slack_used).sum())} the forces were computed for another state "
                        "(held control or feedforward only)")
        flags.append(("unstable", f"joint force outside the glenoid stability cone at {int(outside.sum())} of {k} "
                                  f"output times ({time_ranges(t, outside)}; peak stability ratio "
                                  f"{ratio.max():.3g}): {why}"))
    if reserve_samples:
        flags.append(("reserves_used", f"reserve torques above {RESERVE_THRESHOLD_NM:g} N m at {reserve_samples} "
                                       f"of {k} output times (peak {np.abs(reserve).max():.3g} N m): the muscles "
                                       f"cannot produce the demanded torques ({reserve_cause(reserve, unreachable)})"))
    if status == "ok" and flags:
        status, message = flags[0][0], "; ".join(text for _, text in flags)
    elif flags:
        message = "; ".join([message] + [text for _, text in flags])
    if jumps:  # a warning: the geometry is the model's, the status stays
        message += (f"; path_jump: {len(jumps)} path-length jumps above {JUMP_THRESHOLD_M * 1e3:g} mm between output "
                    f"times (wrapping {model.wrapping_label}), first {jumps[0].text()}")
    if inside:  # a warning too: the model's obstacles overlap there and no rule keeps the path outside both
        message += (f"; path_inside: a muscle path passes more than {INSIDE_THRESHOLD_M * 1e3:g} mm inside its "
                    f"thorax or humerus cylinder, where the two overlap (docs/wrapping.md), in {len(inside)} "
                    f"interval{'s' if len(inside) > 1 else ''} of output times, first {inside[0].text()}")
    provenance = {
        "glenosim_version": __version__, "model_name": model.name, "model_label": model_label(model),
        "model_path": model.path,
        "model_sha256": model.sha256, "model_wrapping_lines": model.wrapping_lines,
        "motion": motion_name, "motion_sha256": motion_sha256,
        "motion_notes": list(reference.notes),
        "motion_data_sha256": hashlib.sha256(reference.knots.tobytes() + reference.coeffs.tobytes()).hexdigest(),
        "python_version": platform.python_version(), "numpy_version": np.__version__,
        "scipy_version": scipy.__version__, "numba_version": numba.__version__, "platform": platform.platform(),
        "created": wallclock.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    settings_dict = {k: v for k, v in settings.__dict__.items() if k != "extra"} | settings.extra
    settings_dict["girdle"] = settings.girdle or model.girdle
    settings_dict["wrapping"] = model.wrapping
    settings_dict["stability"] = stability_of(model, settings)
    return Result(
        time=t, coordinate_names=COORDINATE_NAMES, muscle_names=model.muscle_names,
        q=xs[:, :3], qd=xs[:, 3:], q_desired=q_d, qd_desired=qd_d,
        force_ff=out.force_ff, force_fb=out.force_fb, reserve=reserve,
        muscle_length=out.length, joint_force_thorax=out.joint_force_thorax, joint_force_scapula=jf_scapula,
        joint_force_angle=jf_angle, joint_force_glenoid=jf_glenoid, stability_ratio=ratio,
        stability_slack_used=slack_used.astype(float), reserve_threshold_Nm=RESERVE_THRESHOLD_NM,
        flags=tuple(word for word, _ in flags), body_weight_N=model.body_mass * float(np.linalg.norm(model.gravity)),
        status=status, message=message, counters=counters, settings=settings_dict, provenance=provenance,
        girdle_power=out.girdle_power, body_R=out.body_R, body_origin=out.body_origin,
        muscle_force_max=system.force_max,
        path_jumps=tuple(jump.as_dict() for jump in jumps),
        paths_inside=tuple(run.as_dict() for run in inside),
        unreachable_torque=unreachable, strength_factor=strength,
    )


def time_ranges(t, mask, limit=4) -> str:
    """``t = a-b s, c s, ...`` for the runs of True in ``mask`` (at most ``limit``, then how many more)."""
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    runs = list(zip(edges[::2], edges[1::2] - 1))
    parts = [f"{t[a]:.4g} s" if a == b else f"{t[a]:.4g}-{t[b]:.4g} s" for a, b in runs[:limit]]
    more = f" and {len(runs) - limit} more" if len(runs) > limit else ""
    return "t = " + ", ".join(parts) + more
