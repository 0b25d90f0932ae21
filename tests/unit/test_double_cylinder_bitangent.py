"""The double cylinder's fixed-point iteration against an independent solver of the same path
(:mod:`double_cylinder_bitangent`: Newton's method on the other bridge end, from its own first guess), in the
source's wrapping mode over the workspace sweeps, wherever the source's path runs over both cylinders with their
full radii (where it shrinks a radius to a bridge end the path is not a bitangent, see docs/wrapping.md)."""

import numpy as np
import pytest
from double_cylinder_bitangent import Bitangent
from test_wrap_continuous import _double_cylinder_inputs

from glenosim.geometry import status as st
from glenosim.geometry.double_cylinder import EXTRAPOLATION_MAX_RATIO, FIXED_POINT_TOLERANCE, double_cylinder_source
from glenosim.geometry.monitor import PathGeometry, workspace_sweeps
from glenosim.model.arrays import OBSTACLE_DOUBLE_CYLINDER
from glenosim.model.load import load_model

# The iteration stops when H moves less than its tolerance; converging linearly at a ratio k it is then within
# k / (1 - k) of that from its limit.
AGREEMENT = FIXED_POINT_TOLERANCE * EXTRAPOLATION_MAX_RATIO / (1.0 - EXTRAPOLATION_MAX_RATIO)


@pytest.mark.parametrize("model_name, step_deg", [("default", 2.0), pytest.param("full", 4.0, marks=pytest.mark.slow)])
def test_fixed_point_path_is_the_bitangent_found_by_newton(model_name, step_deg):
    model = load_model(model_name).with_wrapping("source")
    arrays = model.arrays
    lines = np.flatnonzero(arrays.obstacle_type == OBSTACLE_DOUBLE_CYLINDER)
    geometry = PathGeometry(model)
    compared = solved = 0
    worst = 0.0
    for _, _, qs in workspace_sweeps(step_deg):
        for q in qs:
            geometry.at(q)
            for j in lines:
                inputs = _double_cylinder_inputs(arrays, j, geometry._body_R, geometry._body_origin)
                status, length, points, _, active1, active2 = double_cylinder_source(
                    *(tuple(map(float, x)) if np.ndim(x) else float(x) for x in inputs))
                if status != st.WRAPPED or not (active1 and active2):
                    continue
                compared += 1
                R1, R2 = inputs[4], inputs[7]
                newton = Bitangent(*inputs, np.sign(R1), np.sign(R2))
                found = newton.solve(*newton.start())
                if found is None:
                    continue
                solved += 1
                worst = max(worst, abs(found[0] - length), np.abs(found[1] - points[1]).max(),
                            np.abs(found[2] - points[2]).max())
    print(f"{model_name}: {solved} of {compared} paths over both cylinders solved by Newton; largest difference "
          f"in length, G or H {worst:.1e} m")
    assert compared > 1000
    assert solved >= 0.99 * compared
    assert worst <= AGREEMENT
