"""One call from a model, a motion and settings to a simulated shoulder: :func:`simulate`.

The call checks its inputs before any work (:mod:`glenosim.simulation.settings`, the motion's duration and grid,
the muscle paths along the desired motion), builds the compiled system (:func:`glenosim.engine.system.
build_system`), integrates it in chunks (:mod:`glenosim.simulation.chunks`), and assembles the Result
(:mod:`glenosim.simulation.assemble`).
"""

import dataclasses
import sys
from pathlib import Path

import numpy as np

from glenosim._native.cache import COMPILES
from glenosim.dynamics.forward import state_terms
from glenosim.engine.outputs import dense_outputs
from glenosim.engine.system import build_system, new_workspace
from glenosim.errors import InputError, ModelFileError
from glenosim.integrate.solve import GRID_TOLERANCE
from glenosim.interrupts import stop_requests
from glenosim.kinematics.rotations import COORDINATE_NAMES
from glenosim.model.load import load_model
from glenosim.model.spec import Model
from glenosim.motion.files import read_motion
from glenosim.motion.library import paper_motion
from glenosim.motion.reference import Reference
from glenosim.results.result import Result
from glenosim.simulation.assemble import PAPER_MOTION, assemble, stability_of
from glenosim.simulation.chunks import integrate_in_chunks, interrupted_message
from glenosim.simulation.settings import Settings, check_number

MAX_OUTPUT_SAMPLES = 10_000_000  # output times of one run: about 8 GB of results
MIN_MUSCLE_LENGTH_M = 1e-3  # m: a shorter muscle path has no direction to pull in


def _motion(motion, model: Model, duration: float | None) -> Reference:
    if motion is None or motion == PAPER_MOTION:
        return paper_motion()
    if isinstance(motion, Reference):
        return motion
    return read_motion(motion, max_elevation=model.rhythm.max_elevation, t_final=duration)


def _motion_name(motion, reference: Reference) -> str:
    """What summary.json's provenance calls the motion: :data:`PAPER_MOTION`, the motion file as given, or the
    description of a motion made in Python."""
    if motion is None or motion == PAPER_MOTION or (isinstance(motion, Reference) and _is_paper_motion(motion)):
        return PAPER_MOTION
    return reference.source if isinstance(motion, Reference) else str(motion)


def _is_paper_motion(reference: Reference) -> bool:
    paper = paper_motion()
    return (reference.knots.shape == paper.knots.shape and reference.coeffs.shape == paper.coeffs.shape
            and bool(np.all(reference.knots == paper.knots)) and bool(np.all(reference.coeffs == paper.coeffs)))


def _check_grid(settings: Settings, duration: float) -> None:
    """Refuse, before simulating, a duration with more output samples than :data:`MAX_OUTPUT_SAMPLES`, a sample
    period longer than the duration (s), and with fixed steps a duration or sample period that is not a whole
    number of steps."""
    if duration / settings.output_step > MAX_OUTPUT_SAMPLES:
        raise InputError("duration", f"at most {MAX_OUTPUT_SAMPLES:,} output samples "
                         f"({MAX_OUTPUT_SAMPLES * settings.output_step:g} s at output steps of "
                         f"{settings.output_step:g} s)", f"{duration:g} s")
    if settings.sample_period is not None and settings.sample_period > duration:
        raise InputError("sample_period", f"a sample period at most the duration of {duration:g} s",
                         f"{settings.sample_period:g} s")
    if settings.step is None:
        return
    checks = [("duration" if settings.duration is not None else "duration (the motion's)", duration, "--duration")]
    if settings.sample_period is not None:
        checks.append(("sample_period", settings.sample_period, "--sample-period"))
    for name, value, flag in checks:
        ratio = value / settings.step
        if ratio < 1.0 - GRID_TOLERANCE or abs(ratio - round(ratio)) > GRID_TOLERANCE:
            raise InputError(name, f"a whole number of steps of {settings.step:g} s (--step), or another {flag}",
                             f"{value:g} s = {ratio:.6g} steps")


def _check_muscle_lengths(model: Model, system, reference: Reference, duration: float) -> None:
    """Refuse, before simulating, a muscle path shorter than :data:`MIN_MUSCLE_LENGTH_M` on the desired motion
    (at 51 evenly spaced times of ``[0, duration]`` s): it has no direction to pull in."""
    for t in np.linspace(0.0, duration, 51):
        q, qd, _ = reference(t)
        length = state_terms(system, q, qd)[0].length
        j = int(np.argmin(length))
        if not length[j] >= MIN_MUSCLE_LENGTH_M:
            raise ModelFileError(f"{model.path}: muscles.{model.muscle_names[j]}",
                                 f"a muscle path at least {MIN_MUSCLE_LENGTH_M * 1e3:g} mm long",
                                 f"{length[j] * 1e3:.3g} mm on the desired motion at t = {t:.6g} s")


def _load_sharing_arrays(model: Model, settings: Settings):
    """Per-muscle weights and force bounds (model order) from the settings' name -> value maps."""
    weights = 1.0 / model.pcsa**2
    force_min = np.zeros(model.n_muscles)
    force_max = model.max_force.copy()
    for key, target in (("muscle_weights", weights), ("force_min", force_min), ("force_max", force_max)):
        for name, value in (getattr(settings, key) or {}).items():
            if name not in model.muscle_names:
                raise InputError(f"{key}[{name!r}]", f"a muscle of model {model.name} "
                                 f"({', '.join(model.muscle_names)})", repr(name))
            check_number(f"{key}[{name!r}]", value, "a finite number", positive=key == "muscle_weights")
            target[model.muscle_names.index(name)] = float(value)
    for j, name in enumerate(model.muscle_names):
        if force_min[j] > force_max[j]:
            raise InputError(f"force_min/force_max[{name!r}]", "force_min <= force_max",
                             f"{force_min[j]:g} N > {force_max[j]:g} N")
    return weights, force_min, force_max


def simulate(model: str | Path | Model = "default", motion: str | Path | Reference | None = None,
             settings: Settings | None = None, *, progress: bool = False) -> Result:
    """Simulate ``motion`` (None or ``"paper"``: the paper's motion; a Reference; or a .mot/.sto/.csv path) on
    ``model`` (a shipped model's name, a model file path or a Model).

    Returns a :class:`glenosim.results.result.Result`; physics that fails (divergence, reserves) is reported in
    its status and message, with everything computed up to the failure.
    """
    settings = settings or Settings()
    COMPILES.install()
    compile_start = COMPILES.seconds
    model = (model if isinstance(model, Model) else load_model(model)).with_wrapping(settings.wrapping)
    _check_output_names(model)
    reference = _motion(motion, model, settings.duration)
    if progress:
        _tell_notes(reference.notes)
    duration = settings.duration if settings.duration is not None else reference.duration
    reference.check_duration(duration)
    _check_grid(settings, duration)
    try:
        weights, force_min, force_max = _load_sharing_arrays(model, settings)
        system = build_system(model, reference.knots, reference.coeffs, controller=settings.controller,
                              gain=settings.gain, hand_load=settings.hand_load, reserve_weight=settings.reserve_weight,
                              hold_feedback=settings.held == "feedback", weights=weights,
                              force_min=force_min, force_max=force_max, girdle=settings.girdle,
                              stability=stability_of(model, settings), stability_weight=settings.stability_weight)
    except np.linalg.LinAlgError as exc:  # the girdle rhythm's spline fit is the only solve in the set-up
        raise ModelFileError(f"{model.path}: rhythm", "a rhythm table that determines its spline fit",
                             f"a singular fit ({exc})") from None
    _check_muscle_lengths(model, system, reference, duration)
    with stop_requests() as stop:
        run = integrate_in_chunks(system, new_workspace(system), reference, settings, duration, stop, progress=progress)
        t, xs, us = run.t, run.xs, run.us
        if settings.step is not None and settings.output_step < settings.step * (1 - 1e-9) and t.size > 1:
            t, xs, us = dense_outputs(system, settings.held is not None, settings.output_step, t, xs, us)
        result = assemble(model, reference, system, settings, t, xs, us, run.status, run.message, run.counters,
                          motion_sha256=reference.sha256, motion_name=_motion_name(motion, reference))
        if stop.requested and run.reached_end:  # a stop request during the post-processing
            message = (f"{interrupted_message(stop, float(t[-1]))} (the run had reached its end; the request came "
                       "while post-processing)")
            result = dataclasses.replace(result, status="interrupted",
                                         message="; ".join([message] + ([result.message] if result.status != "ok"
                                                                        else [])))
    compiled = COMPILES.seconds - compile_start
    COMPILES.finish_notice()
    return dataclasses.replace(result, counters={**result.counters, "compile_time_s": compiled})


def _tell_notes(notes) -> None:
    """Print the motion's notes (columns not used, a shifted start) on stderr, one line each."""
    for note in notes:
        print(f"glenosim: note: {note}", file=sys.stderr, flush=True)


def _check_output_names(model: Model) -> None:
    """Refuse, before simulating, muscle names whose output columns would clash (e.g. ``joint`` with the joint
    force magnitude ``joint_force_N``, ``SUPRA_ff`` with SUPRA's feedforward part): an empty Result checks them."""
    n = model.n_muscles
    empty = {name: np.zeros((0, 3)) for name in ("q", "qd", "q_desired", "qd_desired", "reserve",
                                                 "joint_force_thorax", "joint_force_scapula")}
    try:
        Result(time=np.zeros(0), coordinate_names=COORDINATE_NAMES, muscle_names=model.muscle_names,
               force_ff=np.zeros((0, n)), force_fb=np.zeros((0, n)), muscle_length=np.zeros((0, n)),
               joint_force_angle=np.zeros(0), joint_force_glenoid=np.zeros((0, 3)), stability_ratio=np.zeros(0),
               body_weight_N=1.0, status="ok", message="", counters={},
               settings={}, provenance={}, **empty)
    except ValueError as exc:
        raise ModelFileError(f"{model.path}: muscles", "muscle names that give distinct output columns",
                             str(exc)) from None

