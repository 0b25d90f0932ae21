"""The double cylinder's fixed-point iteration against an independent solver of the same path
(:mod:`double_cylinder_bitangent`: Newton's method on the other bridge end, from its own first guess), in both
wrapping modes over the workspace sweeps, wherever the path runs over both cylinders with their full radii (where
it shrinks a radius to a bridge end the path is not a bitangent, see docs/wrapping.md)."""

import numpy as np
import pytest
from double_cylinder_bitangent import Bitangent
from test_wrap_continuous import _double_cylinder_inputs

from glenosim.geometry import status as st
from glenosim.geometry.double_cylinder import (
    CONTINUOUS_TOLERANCE,
    EXTRAPOLATION_MAX_RATIO,
    FIXED_POINT_TOLERANCE,
    double_cylinder_absolute,
)
from glenosim.geometry.monitor import PathGeometry, workspace_sweeps
from glenosim.model.arrays import OBSTACLE_DOUBLE_CYLINDER
from glenosim.model.load import load_model

# The iteration stops when H moves less than its tolerance; converging linearly at a ratio k it is then within
# k / (1 - k) of that from its limit.  The length is stationary there, so it is held to the source's bound in
# both modes.
RATIO = EXTRAPOLATION_MAX_RATIO / (1.0 - EXTRAPOLATION_MAX_RATIO)
AGREEMENT = {"source": FIXED_POINT_TOLERANCE * RATIO, "continuous": CONTINUOUS_TOLERANCE * RATIO}


def _turning_sense(C, z, q, t):
    """+1 where the arc from q to t (under 180 deg) turns counter-clockwise about z, else -1."""
    return 1.0 if np.dot(z, np.cross(np.subtract(q, C), np.subtract(t, C))) >= 0.0 else -1.0


@pytest.mark.parametrize("model_name, step_deg, mode", [
    ("default", 2.0, "source"),
    ("default", 2.0, "continuous"),
    pytest.param("full", 4.0, "source", marks=pytest.mark.slow),
    pytest.param("full", 4.0, "continuous", marks=pytest.mark.slow),
])
def test_fixed_point_path_is_the_bitangent_found_by_newton(model_name, step_deg, mode):
    """Length, G and H against Newton's bitangent in the turning senses the path takes (the model's in
    ``source`` mode, the shortest pair's in ``continuous``)."""
    model = load_model(model_name).with_wrapping(mode)
    arrays = model.arrays
    lines = np.flatnonzero(arrays.obstacle_type == OBSTACLE_DOUBLE_CYLINDER)
    geometry = PathGeometry(model)
    compared = solved = 0
    worst = worst_length = 0.0
    for _, _, qs in workspace_sweeps(step_deg):
        for q in qs:
            geometry.at(q)
            for j in lines:
                inputs = _double_cylinder_inputs(arrays, j, geometry._body_R, geometry._body_origin)
                status, length, points, _, active1, active2 = double_cylinder_absolute(
                    *(tuple(map(float, x)) if np.ndim(x) else float(x) for x in inputs), mode == "continuous")
                if status != st.WRAPPED or not (active1 and active2):
                    continue
                compared += 1
                P, S, C1, z1, R1, C2, z2, R2 = inputs
                newton = Bitangent(*inputs, _turning_sense(C1, z1, points[0], points[1]),
                                   _turning_sense(C2, z2, points[2], points[3]))
                found = newton.solve(*newton.start())
                if found is None:
                    continue
                solved += 1
                worst_length = max(worst_length, abs(found[0] - length))
                worst = max(worst, np.abs(found[1] - points[1]).max(), np.abs(found[2] - points[2]).max())
    print(f"{model_name}, {mode}: {solved} of {compared} paths over both cylinders solved by Newton; largest "
          f"difference in length {worst_length:.1e} m, in G or H {worst:.1e} m")
    assert compared > 1000
    assert solved >= 0.99 * compared
    assert worst_length <= AGREEMENT["source"]
    assert worst <= AGREEMENT[mode]
