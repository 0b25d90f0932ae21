"""Figure: generalized moment arms of every muscle along an arm elevation."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..kinematics.rotations import COORDINATE_NAMES  # noqa: E402


def plot_moment_arms(path: Path, elevation_deg, generalized, names, model_name: str, plane_deg: float) -> Path:
    """One panel per coordinate: moment arm (mm, = -dL/dq with the girdle held still) vs elevation (deg)."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8), sharex=True, constrained_layout=True)
    colours = plt.cm.tab20(np.linspace(0, 1, max(len(names), 2)))
    for c, (ax, coord) in enumerate(zip(axes, COORDINATE_NAMES)):
        for j, name in enumerate(names):
            ax.plot(elevation_deg, 1000 * generalized[:, c, j], color=colours[j], label=name, lw=1.6)
        ax.axhline(0, color="0.6", lw=0.8)
        ax.set_title(f"{coord.replace('_', ' ')} moment arm")
        ax.set_xlabel("humerothoracic elevation (deg)")
        ax.set_ylabel("moment arm (mm)")
        ax.grid(alpha=0.3)
    axes[-1].legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=8)
    fig.suptitle(f"glenosim model '{model_name}': muscle moment arms along an elevation in the {plane_deg:g} deg plane")
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
