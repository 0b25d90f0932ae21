"""Figure: one panel per muscle along a motion: moment arms about the three coordinates, path length, wrap status,
path-length jumps and paths inside an obstacle (the ``paths`` command)."""

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from glenosim.geometry import status as st
from glenosim.geometry.monitor import INSIDE_THRESHOLD_M
from glenosim.kinematics.rotations import COORDINATE_NAMES

COORDINATE_COLOURS = ("tab:blue", "tab:orange", "tab:green")


def _spans(mask):
    """``(start, end)`` index pairs of the runs of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return list(zip(edges[::2], edges[1::2]))


def plot_paths(path: Path, x, x_label: str, along, names, title: str) -> Path:
    """Per muscle: moment arms (mm, left axis, = -dL/dq with the girdle held still), length (mm, right axis,
    grey), wrapped samples shaded blue, failed wraps red, a double-cylinder path inside one of its cylinders purple,
    path-length jumps as red vertical lines with their size."""
    n = len(names)
    cols = 4 if n > 9 else 3
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 2.9 * rows + 0.8), sharex=True, squeeze=False,
                             constrained_layout=True)
    x = np.asarray(x)
    step = (x[-1] - x[0]) / max(len(x) - 1, 1)
    for j, name in enumerate(names):
        ax = axes.flat[j]
        status = along.status[:, j]
        for mask, colour, alpha in (([st.is_wrapped(s) for s in status], "tab:blue", 0.10),
                                    (status < 0, "tab:red", 0.10),
                                    (along.depth[:, j] > INSIDE_THRESHOLD_M, "tab:purple", 0.25)):
            for a, b in _spans(np.asarray(mask)):
                ax.axvspan(x[a] - step / 2, x[b - 1] + step / 2, color=colour, alpha=alpha, lw=0)
        for c, coord in enumerate(COORDINATE_NAMES):
            ax.plot(x, 1000 * along.B[:, c, j], color=COORDINATE_COLOURS[c], lw=1.4, label=coord.replace("_", " "))
        ax.axhline(0, color="0.6", lw=0.7)
        ax.set_title(name, fontsize=10, loc="left")
        ax.grid(alpha=0.3)
        twin = ax.twinx()
        twin.plot(x, 1000 * along.length[:, j], color="0.35", lw=1.1, ls="--", label="length")
        twin.tick_params(labelsize=7, colors="0.35")
        for k, jump in enumerate(jump for jump in along.jumps if jump.muscle == name):
            ax.axvline(jump.time, color="red", lw=1.3)
            ax.annotate(f" {jump.size * 1e3:+.0f} mm", (jump.time, 0.98 - 0.1 * (k % 4)),
                        xycoords=("data", "axes fraction"), color="red", fontsize=7, ha="left", va="top")
        if j % cols == 0:
            ax.set_ylabel("moment arm (mm)", fontsize=8)
        if j % cols == cols - 1 or j == n - 1:
            twin.set_ylabel("length (mm)", fontsize=8, color="0.35")
        ax.tick_params(labelsize=7)
    for k in range(n, rows * cols):
        axes.flat[k].axis("off")
    for c in range(min(cols, n)):  # the lowest panel of each column
        ax = axes[(n - 1 - c) // cols, c]
        ax.set_xlabel(x_label)
        ax.xaxis.set_tick_params(labelbottom=True)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    handles += [plt.Line2D([], [], color="0.35", ls="--"), plt.Rectangle((0, 0), 1, 1, color="tab:blue", alpha=0.2),
                plt.Rectangle((0, 0), 1, 1, color="tab:red", alpha=0.2), plt.Line2D([], [], color="red"),
                plt.Rectangle((0, 0), 1, 1, color="tab:purple", alpha=0.3)]
    labels += ["length (right axis)", "wrapped", "wrap failed", "path-length jump", "inside a cylinder"]
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    n_jumps, n_inside = len(along.jumps), len(along.inside)
    summary = f"{n_jumps} path-length jump{'s' if n_jumps != 1 else ''}" if n_jumps else "no path-length jumps"
    if n_inside:
        summary += f", {n_inside} stretch{'es' if n_inside != 1 else ''} of a path inside a cylinder"
    fig.suptitle(f"{title}: {summary}")
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
