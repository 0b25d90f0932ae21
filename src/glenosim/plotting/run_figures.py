"""Figures of one simulation run, drawn from a :class:`glenosim.results.result.Result` only.

Figures are drawn on the Agg canvas directly (no pyplot, no global backend switch) and saved atomically.
Series of the simulated state stop at the end of the finite part of a failed run (:attr:`Result.n_finite`);
the desired motion is drawn wherever it is finite.  Every axis scales to its data: tracking errors, which
range over many decades, on a log scale.

Titles are short: what is shown, then the run (controller, feedback law, sampling, integrator, model), then the
status word when the run did not end ``ok`` (its sentence is in ``summary.json`` and the printed summary).
"""

import io
import textwrap
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from glenosim.io.atomic import atomic_write
from glenosim.kinematics.rotations import ISB_ANGLE_NAMES, humerus_rotation, isb_from_rotation
from glenosim.results.report import run_label
from glenosim.results.result import FIGURE_FILES, RESERVE_THRESHOLD_NM, TRACKING_ERROR_THRESHOLD_DEG

TRACKING_FILE, TRACKING_ERROR_FILE, MUSCLE_FORCES_FILE, JOINT_REACTION_FILE, RESERVES_FILE = FIGURE_FILES
DPI = 110
ISB_UNDEFINED_ELEVATION_DEG = 1.0  # below this elevation the plane of elevation and axial rotation are not drawn
UNUSED_FORCE_N = 0.01  # N: a muscle whose peak force is below this is called unused in its panel
MUSCLE_PANEL_FLOOR_N = 10.0  # N: smallest upper limit of a muscle panel, so that noise does not fill it
ERROR_FLOOR_DEG = 1e-14  # deg: |error| drawn no lower than this on the log axis (exact zeros included)
ISB_LABELS = {"plane_of_elevation": "plane of elevation", "elevation": "elevation",
              "axial_rotation": "axial rotation (+ internal)"}


def draw_run_figures(result) -> dict:
    """The run's figures as matplotlib Figures by file name: ``tracking.png``, ``tracking_error.png``,
    ``muscle_forces.png``, ``joint_reaction.png``, ``reserves.png``."""
    drawings = ((TRACKING_FILE, _tracking), (TRACKING_ERROR_FILE, _tracking_error),
                (MUSCLE_FORCES_FILE, _muscle_forces), (JOINT_REACTION_FILE, _joint_reaction),
                (RESERVES_FILE, _reserves))
    return {name: draw(result) for name, draw in drawings}


def run_figures(result, out_dir) -> list[Path]:
    """Write the run's figures (:func:`draw_run_figures`) into ``out_dir`` (created if missing), replacing
    earlier versions; return their paths."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    return [_save(fig, folder / name) for name, fig in draw_run_figures(result).items()]


def _title(result, what):
    """Figure title: what is shown, the run (:func:`run_label`), the status word when it is not ``ok``."""
    lines = [what] + textwrap.wrap(run_label(result), 110)
    if not result.ok:
        lines.append(f"status {result.status.upper()} (summary.json says why)")
    return "\n".join(lines)


def _finite(values):
    """Float copy with non-finite entries as NaN (drawn as gaps)."""
    values = np.array(values, dtype=float)
    values[~np.isfinite(values)] = np.nan
    return values


def _mark_end(ax, result):
    """A vertical line where the simulated series stop, for a run that did not complete."""
    if result.n_finite < result.n_samples and result.n_finite > 0:
        ax.axvline(result.time[result.n_finite - 1], color="tab:red", lw=1.0, ls=":",
                   label=f"end of finite results ({result.status})")


def isb_angles(q) -> np.ndarray:
    """ISB humerothoracic angles (k, 3; deg: plane of elevation, elevation, axial rotation) of coordinates q
    (k, 3; rad), the plane and axial rotation unwrapped over time and NaN where the elevation is below
    :data:`ISB_UNDEFINED_ELEVATION_DEG` (the Y-X-Y sequence is singular with the arm hanging)."""
    q = np.asarray(q, dtype=float)
    angles = np.full(q.shape, np.nan)
    for i, pose in enumerate(q):
        if np.all(np.isfinite(pose)):
            angles[i] = isb_from_rotation(humerus_rotation(np.ascontiguousarray(pose)))
    hanging = ~(np.degrees(angles[:, 1]) >= ISB_UNDEFINED_ELEVATION_DEG)
    for j in (0, 2):
        good = ~hanging
        if good.any():
            angles[good, j] = np.unwrap(angles[good, j])
        angles[hanging, j] = np.nan
    return np.degrees(angles)


def _tracking(result):
    k = result.n_finite
    fig = Figure(figsize=(12, 8.5), layout="constrained")
    axes = fig.subplots(3, 2, sharex=True)
    desired = np.degrees(_finite(result.q_desired))
    simulated = np.degrees(result.q[:k])
    for i, name in enumerate(result.coordinate_names):
        ax = axes[i, 0]
        ax.plot(result.time, desired[:, i], color="black", lw=1.6, ls="-", label="desired")
        ax.plot(result.time[:k], simulated[:, i], color="tab:blue", lw=1.6, ls="--", label="simulated")
        _mark_end(ax, result)
        ax.set_ylabel(f"{name.replace('_', ' ')} (deg)")
    isb_desired = isb_angles(_finite(result.q_desired))
    isb_simulated = isb_angles(result.q[:k])
    for i, name in enumerate(ISB_ANGLE_NAMES):
        ax = axes[i, 1]
        ax.plot(result.time, isb_desired[:, i], color="black", lw=1.6, ls="-", label="desired")
        ax.plot(result.time[:k], isb_simulated[:, i], color="tab:orange", lw=1.6, ls="--", label="simulated")
        if name == "axial_rotation":
            ax.plot(result.time, isb_desired[:, 2] + isb_desired[:, 0], color="0.55", lw=1.2, ls=":",
                    label="axial + plane (MoBL shoulder_rot), desired")
        _mark_end(ax, result)
        ax.set_ylabel(f"{ISB_LABELS[name]} (deg)")
    axes[0, 0].set_title("glenosim coordinates (X-Y'-Z'' humerus sequence)", fontsize=10)
    axes[0, 1].set_title(f"ISB humerothoracic angles (Y-X-Y; undefined below {ISB_UNDEFINED_ELEVATION_DEG:g} deg "
                         "elevation)", fontsize=10)
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        _legend(ax, loc="best", fontsize=8)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.suptitle(_title(result, "Tracking: desired (solid) and simulated (dashed)"))
    return fig


def _tracking_error(result):
    k = result.n_finite
    fig = Figure(figsize=(10, 5), layout="constrained")
    ax = fig.subplots()
    error = np.abs(np.degrees(result.tracking_error[:k]))
    for i, name in enumerate(result.coordinate_names):
        ax.plot(result.time[:k], np.maximum(error[:, i], ERROR_FLOOR_DEG), lw=1.5, label=name.replace("_", " "))
    ax.set_yscale("log")
    ax.axhline(TRACKING_ERROR_THRESHOLD_DEG, color="0.5", lw=0.9, ls=":",
               label=f"{TRACKING_ERROR_THRESHOLD_DEG:g} deg (the summary's threshold)")
    _mark_end(ax, result)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|q - q_desired| (deg, log scale)")
    ax.grid(alpha=0.3, which="both")
    _legend(ax, loc="best", fontsize=9)
    fig.suptitle(_title(result, "Tracking error"))
    return fig


def _muscle_forces(result):
    """One panel per muscle, each scaled to its own peak (at least :data:`MUSCLE_PANEL_FLOOR_N`): feedforward +
    feedback force, its upper bound dashed and the samples at the bound marked in red."""
    k = result.n_finite
    n = len(result.muscle_names)
    n_cols = 4 if n > 6 else max(1, n)
    n_rows = -(-n // n_cols)
    fig = Figure(figsize=(3.4 * n_cols, 2.1 * n_rows + 1.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(n_rows, n_cols, sharex=True, squeeze=False)).ravel()
    force = result.force_total[:k]
    saturated = result.saturated
    time = result.time[:k]
    jumps = getattr(result, "path_jumps", ())  # path_jump flags (muscle, time_s, size_m) where the result has them
    for j, name in enumerate(result.muscle_names):
        ax = axes[j]
        peak = float(np.max(force[:, j])) if k else 0.0
        ax.plot(time, force[:, j], color="tab:blue", lw=1.3)
        top = max(1.1 * peak, MUSCLE_PANEL_FLOOR_N)
        note = "unused" if peak < UNUSED_FORCE_N else f"peak {peak:.0f} N"
        if saturated is not None:
            bound = float(result.muscle_force_max[j])
            at_bound = saturated[:k, j]
            if bound <= 1.3 * top:
                ax.axhline(bound, color="tab:red", lw=0.9, ls="--")
                top = max(top, 1.08 * bound)
            if at_bound.any():
                ax.plot(time[at_bound], force[at_bound, j], ls="none", marker="|", ms=7, color="tab:red")
                note += f", at F_max {bound:.0f} N for {int(at_bound.sum())} samples"
        own_jumps = [jump for jump in jumps if jump.get("muscle") == name]
        for jump in own_jumps:
            ax.axvline(jump["time_s"], color="tab:orange", lw=1.0, ls=":")
        if own_jumps:
            note += f", {len(own_jumps)} path jump{'s' if len(own_jumps) > 1 else ''}"
        own_inside = [run for run in getattr(result, "paths_inside", ()) if run.get("muscle") == name]
        for run in own_inside:  # path_inside flags: the path passes through one of its cylinders
            ax.axvspan(run["start_s"], run["end_s"], color="tab:purple", alpha=0.25, lw=0)
        if own_inside:
            note += f", path {max(run['depth_m'] for run in own_inside) * 1e3:.0f} mm inside (shaded)"
        ax.set_ylim(-0.03 * top, top)
        _mark_end(ax, result)
        ax.set_title(f"{name}: {note}", fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[n:]:
        ax.set_visible(False)
    for ax in axes[:n][-n_cols:]:
        ax.set_xlabel("time (s)")
        ax.tick_params(labelbottom=True)
    for row in range(n_rows):
        axes[row * n_cols].set_ylabel("force (N)")
    marks = " Red dashes: upper bound F_max; red ticks: samples at it." if saturated is not None else ""
    if jumps:
        marks += " Orange dots: path-length jumps."
    if getattr(result, "paths_inside", ()):
        marks += " Purple: the path passes inside a wrapping cylinder."
    fig.suptitle(_title(result, "Muscle forces, feedforward + feedback (each panel on its own scale)." + marks))
    return fig


def _colours(n):
    """``n`` colours: tab10 repeated."""
    palette = colormaps["tab10"]
    return [palette(j % 10) for j in range(n)]


def _legend(ax, **options):
    """A legend when the axes hold labelled artists (an empty legend would only warn)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**options)


def _joint_reaction(result):
    k = result.n_finite
    fig = Figure(figsize=(10, 7), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    summary = result.summary()
    top.plot(result.time[:k], result.joint_force_bw[:k], color="tab:purple", lw=1.6, label="|F| / body weight")
    _mark_end(top, result)
    top.set_ylabel("joint force (% body weight)")
    if summary["joint_force_peak_N"] is not None:
        top.set_title(f"peak {summary['joint_force_peak_N']:.0f} N = {summary['joint_force_peak_bw']:.0f} % of "
                      f"body weight {result.body_weight_N:.0f} N", fontsize=10)
    ratio = result.stability_ratio[:k]
    bottom.plot(result.time[:k], ratio, color="tab:orange", lw=1.6,
                label="stability ratio: angle to glenoid centre line / cone half-angle in that direction")
    bottom.axhline(1.0, color="black", lw=1.0, ls="--", label="cone boundary (outside above)")
    if k and np.any(ratio > 1.0):
        bottom.fill_between(result.time[:k], 1.0, ratio, where=ratio > 1.0, color="tab:red", alpha=0.25,
                            label=f"outside the cone ({100 * np.mean(ratio > 1.0):.1f} % of the time)")
    bottom.set_ylim(0.0, max(1.2, 1.05 * float(np.nanmax(ratio))) if k and np.any(np.isfinite(ratio)) else 1.2)
    _mark_end(bottom, result)
    bottom.set_ylabel("stability ratio")
    bottom.set_xlabel("time (s)")
    stability = result.settings.get("stability")
    if stability:
        bottom.set_title(f"glenoid stability condition in the load sharing: {stability}", fontsize=10)
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
        _legend(ax, loc="best", fontsize=9)
    fig.suptitle(_title(result, "Glenohumeral joint force (humerus on glenoid)"))
    return fig


def _reserves(result):
    """Generalized reserve torques per coordinate (N m), with the level counted as reserve use."""
    k = result.n_finite
    fig = Figure(figsize=(10, 5), layout="constrained")
    ax = fig.subplots()
    reserve = result.reserve[:k]
    for i, (name, colour) in enumerate(zip(result.coordinate_names, _colours(3))):
        peak = float(np.max(np.abs(reserve[:, i]))) if k else 0.0
        ax.plot(result.time[:k], reserve[:, i], color=colour, lw=1.5,
                label=f"{name.replace('_', ' ')} (largest |reserve| {peak:.3g} N m)")
    for sign in (1.0, -1.0):
        ax.axhline(sign * RESERVE_THRESHOLD_NM, color="0.5", lw=0.9, ls=":",
                   label=f"+/- {RESERVE_THRESHOLD_NM:g} N m (counted as reserve use)" if sign > 0 else None)
    _mark_end(ax, result)
    used = int(np.sum(np.abs(reserve).max(axis=1) > RESERVE_THRESHOLD_NM)) if k else 0
    ax.set_title(f"reserves above {RESERVE_THRESHOLD_NM:g} N m at {used} of {k} output times" if used
                 else "no reserve torque used: the muscles produce the demanded torques", fontsize=10)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("reserve torque (N m; + drives the coordinate positive)")
    ax.grid(alpha=0.3)
    _legend(ax, loc="best", fontsize=9)
    fig.suptitle(_title(result, "Reserve torques (what the muscles could not produce)"))
    return fig


def _save(fig, path):
    """Render ``fig`` as PNG and replace ``path`` atomically.

    :func:`glenosim.io.atomic.atomic_write` writes text; Latin-1 maps bytes 0-255 one-to-one onto
    characters and ``newline=""`` turns off line-ending translation, so the PNG bytes reach the file unchanged.
    """
    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI)
    with atomic_write(path, encoding="latin-1") as handle:
        handle.write(buffer.getvalue().decode("latin-1"))
    return path
