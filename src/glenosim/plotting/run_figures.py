"""Figures of one simulation run, drawn from a :class:`glenosim.results.result.Result` only.

Figures are drawn on the Agg canvas directly (no pyplot, no global backend switch) and saved atomically.
Series of the simulated state stop at the end of the finite part of a failed run (:attr:`Result.n_finite`);
the desired motion is drawn wherever it is finite.
"""

import io
import textwrap
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..results.atomic import atomic_write
from ..results.result import FIGURE_FILES, TRACKING_ERROR_THRESHOLD_DEG

TRACKING_FILE, TRACKING_ERROR_FILE, MUSCLE_FORCES_FILE, JOINT_REACTION_FILE = FIGURE_FILES
DPI = 110
_LINE_STYLES = ("-", "--", "-.", ":")


def run_figures(result, out_dir) -> list[Path]:
    """Write ``tracking.png``, ``tracking_error.png``, ``muscle_forces.png`` and ``joint_reaction.png`` into
    ``out_dir`` (created if missing), replacing earlier versions; return their paths."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    drawings = ((TRACKING_FILE, _tracking), (TRACKING_ERROR_FILE, _tracking_error),
                (MUSCLE_FORCES_FILE, _muscle_forces), (JOINT_REACTION_FILE, _joint_reaction))
    paths = []
    for name, draw in drawings:
        fig = draw(result)
        paths.append(_save(fig, folder / name))
    return paths


def _title(result, what):
    """Figure title: what is shown, the scenario, the model, and the status when the run did not end ``ok``."""
    model = result.provenance.get("model_name")
    run = result.scenario + (f"; model {model}" if model else "")
    lines = [what] + textwrap.wrap(run, 110)
    if not result.ok:
        status = f"status {result.status.upper()}" + (f": {result.message}" if result.message else "")
        lines += textwrap.wrap(status, 110)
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


def _tracking(result):
    k = result.n_finite
    fig = Figure(figsize=(10, 8.5), layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    desired = np.degrees(_finite(result.q_desired))
    simulated = np.degrees(result.q[:k])
    for i, (ax, name) in enumerate(zip(axes, result.coordinate_names)):
        ax.plot(result.time, desired[:, i], color="black", lw=1.6, ls="-", label="desired")
        ax.plot(result.time[:k], simulated[:, i], color="tab:blue", lw=1.6, ls="--", label="simulated")
        _mark_end(ax, result)
        ax.set_ylabel(f"{name.replace('_', ' ')} (deg)")
        ax.grid(alpha=0.3)
        _legend(ax, loc="best", fontsize=9)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(_title(result, "Tracking, desired (solid) vs simulated (dashed)"))
    return fig


def _tracking_error(result):
    k = result.n_finite
    fig = Figure(figsize=(10, 5), layout="constrained")
    ax = fig.subplots()
    error = np.degrees(result.tracking_error[:k])
    for i, name in enumerate(result.coordinate_names):
        ax.plot(result.time[:k], error[:, i], lw=1.5, label=name.replace("_", " "))
    for sign in (1.0, -1.0):
        ax.axhline(sign * TRACKING_ERROR_THRESHOLD_DEG, color="0.5", lw=0.9, ls=":",
                   label=f"+/- {TRACKING_ERROR_THRESHOLD_DEG:g} deg" if sign > 0 else None)
    _mark_end(ax, result)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("tracking error q - q_desired (deg)")
    ax.grid(alpha=0.3)
    _legend(ax, loc="best", fontsize=9)
    fig.suptitle(_title(result, "Tracking error"))
    return fig


def _muscle_forces(result):
    k = result.n_finite
    fig = Figure(figsize=(12, 6), layout="constrained")
    ax = fig.subplots()
    n = len(result.muscle_names)
    colours = _colours(n)
    force = result.force_total[:k]
    for j, name in enumerate(result.muscle_names):
        ax.plot(result.time[:k], force[:, j], color=colours[j], ls=_LINE_STYLES[(j // 10) % len(_LINE_STYLES)],
                lw=1.4, label=name)
    _mark_end(ax, result)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("muscle force, feedforward + feedback (N)")
    ax.grid(alpha=0.3)
    _legend(ax, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8, ncols=1 + n // 24)
    fig.suptitle(_title(result, "Muscle forces"))
    return fig


def _colours(n):
    """``n`` colours: tab10 repeated (the line style changes every 10 muscles)."""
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
    bottom.plot(result.time[:k], np.degrees(result.joint_force_angle[:k]), color="tab:orange", lw=1.6,
                label="angle to glenoid centre line")
    _mark_end(bottom, result)
    bottom.set_ylabel("angle to glenoid centre line (deg)")
    bottom.set_xlabel("time (s)")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
        _legend(ax, loc="best", fontsize=9)
    fig.suptitle(_title(result, "Glenohumeral joint force (humerus on glenoid)"))
    return fig


def _save(fig, path):
    """Render ``fig`` as PNG and replace ``path`` atomically.

    :func:`glenosim.results.atomic.atomic_write` writes text; Latin-1 maps bytes 0-255 one-to-one onto
    characters and ``newline=""`` turns off line-ending translation, so the PNG bytes reach the file unchanged.
    """
    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=DPI)
    with atomic_write(path, encoding="latin-1") as handle:
        handle.write(buffer.getvalue().decode("latin-1"))
    return path
