"""The ``continuous`` double-cylinder wrap against an independent reference, the shortest polyline outside both
cylinders (``double_cylinder_oracle.py``, scipy SLSQP; about a minute per case, so all slow).

The polyline is an admissible path, so a kernel path that is admissible and the shortest one is never longer than
it (beyond rounding) and shorter by at most the polyline's own excess.  Both cylinders are solid and infinite, with
the radius safeguard of their fixed ends (r1 = min(|R1|, dist(P, axis U)), r2 = min(|R2|, dist(S, axis V))).
"""

import math

import numpy as np
import pytest
from double_cylinder_oracle import shortest_polyline
from test_wrap_continuous import HIGH_ELEVATION_DEG, _double_cylinder_inputs, axis_distance, helix_points

from glenosim.geometry.double_cylinder import wrap_double_cylinder

ORACLE_VERTICES = 32
# The largest excess of the polyline over the shortest path allowed, m: 0.017 mm in the planar analytic case below,
# 0.02-0.05 mm at poses of the models where the kernel's path is admissible (16 and 32 vertices differ by as much).
# A kernel path shorter than the polyline by more than this is not the shortest admissible path.
POLYLINE_EXCESS = 1e-4
ROUNDING = 1e-9  # m
Z = np.array([0.0, 0.0, 1.0])


@pytest.mark.slow
def test_oracle_reproduces_the_planar_analytic_case():
    """Circles of radius r at (0, -c) and (0, c), ends at (x0, -d) and (x0, d) with 0 < x0 < r: the path runs round
    both on the +x side, over the common tangent x = r.  With rho = |P - C1| and beta the angle of P - C1, the
    tangent from P touches at beta + acos(r / rho), so L = 2 (sqrt(rho^2 - r^2) - r (beta + acos(r / rho))) + 2 c."""
    r, c, d, x0 = 0.05, 0.1, 0.2, 0.01
    rho = math.hypot(x0, d - c)
    beta = math.atan2(-(d - c), x0)
    expected = 2 * (math.sqrt(rho**2 - r**2) - r * (beta + math.acos(r / rho))) + 2 * c
    C1, C2 = np.array([0.0, -c, 0.0]), np.array([0.0, c, 0.0])
    length, vertices = shortest_polyline(np.array([x0, -d, 0.0]), np.array([x0, d, 0.0]), [(C1, Z, r), (C2, Z, r)],
                                         ORACLE_VERTICES)
    print(f"oracle {length:.7f} analytic {expected:.7f} excess {length - expected:.2e}")
    assert expected - ROUNDING <= length <= expected + POLYLINE_EXCESS
    assert np.all(axis_distance(vertices, C1, Z) >= r - 1e-6) and np.all(axis_distance(vertices, C2, Z) >= r - 1e-6)


def _piece_clearances(inputs, result):
    """The smallest clearance of a kernel path's straight pieces from the cylinders next to them (as in
    test_wrap_continuous: the first piece outside U, the bridge outside both, the last outside V), and of its far
    pieces from the other cylinder (the first from V, the last from U), m.  The kernel does not hold the far pieces
    to the other cylinder (its infinite extension far from its bone is no obstacle); the polyline, outside both
    cylinders everywhere, is its reference only where they clear it too."""
    P, S, C1, z1, R1, C2, z2, R2 = inputs
    _, _, Q1, T1, Q2, T2, _, _ = result
    r1 = min(abs(R1), axis_distance(P, C1, z1))
    r2 = min(abs(R2), axis_distance(S, C2, z2))
    samples = np.linspace(0.0, 1.0, 2001)[:, None]

    def clearance(pieces):
        return min((axis_distance(a + samples * (b - a), C, z) - r).min() for a, b, C, z, r in pieces)

    return (clearance(((P, Q1, C1, z1, r1), (T1, Q2, C1, z1, r1), (T1, Q2, C2, z2, r2), (T2, S, C2, z2, r2))),
            clearance(((P, Q1, C2, z2, r2), (T2, S, C1, z1, r1))))


def _line_poses(model_name, high, step_deg):
    """``(muscle, elevation in deg, wrap inputs, kernel result, clearance)`` of the model's double-cylinder lines
    with both cylinders touched and the far pieces clear of the other cylinder (see :func:`_piece_clearances`),
    over the workspace sweeps at ``step_deg``, above ``HIGH_ELEVATION_DEG`` (``high``) or at most that."""
    from glenosim.geometry.monitor import PathGeometry, workspace_sweeps
    from glenosim.kinematics.rotations import humerus_rotation, isb_from_rotation
    from glenosim.model.arrays import OBSTACLE_DOUBLE_CYLINDER
    from glenosim.model.load import load_model

    model = load_model(model_name).with_wrapping("continuous")
    arrays = model.arrays
    lines = np.flatnonzero(arrays.obstacle_type == OBSTACLE_DOUBLE_CYLINDER)
    geometry = PathGeometry(model)
    found = []
    for _, _, poses in workspace_sweeps(step_deg):
        for q in poses:
            elevation = math.degrees(isb_from_rotation(humerus_rotation(q))[1])
            if (elevation > HIGH_ELEVATION_DEG) != high:
                continue
            geometry.at(q)
            for j in lines:
                inputs = _double_cylinder_inputs(arrays, j, geometry._body_R, geometry._body_origin)
                result = wrap_double_cylinder(*inputs, True)
                if result[6] and result[7]:
                    near, far = _piece_clearances(inputs, result)
                    if far >= -ROUNDING:
                        found.append((model.muscle_names[j], elevation, inputs, result, near))
    return found


def _spread(cases, count=4):
    """``count`` of the cases, evenly spaced (the oracle takes about a minute per case)."""
    return [cases[int(k)] for k in np.linspace(0, len(cases) - 1, min(count, len(cases)))]


def _deepest(cases, count=4):
    """The ``count`` cases whose kernel path comes deepest inside (or nearest to) a cylinder."""
    return sorted(cases, key=lambda case: case[4])[:count]


def _compare(cases):
    """Per case: (kernel - oracle length, clearance of the kernel's straight pieces), m."""
    rows = []
    for name, elevation, (P, S, C1, z1, R1, C2, z2, R2), result, clearance in cases:
        r1 = min(abs(R1), axis_distance(P, C1, z1))
        r2 = min(abs(R2), axis_distance(S, C2, z2))
        _, _, Q1, T1, Q2, T2, _, _ = result
        along = np.linspace(0.0, 1.0, 33)[:, None]  # the kernel's path with its helices, as one start
        start = np.vstack([P, helix_points(Q1, T1, C1, z1, along), helix_points(Q2, T2, C2, z2, along), S])
        oracle = shortest_polyline(P, S, [(C1, z1, r1), (C2, z2, r2)], ORACLE_VERTICES, start=start)
        if oracle is None:
            raise RuntimeError(f"{name} at {elevation:.1f} deg: the oracle found no admissible polyline")
        rows.append((result[1] - oracle[0], clearance))
        print(f"{name:16s} {elevation:5.1f} deg: kernel - oracle {(result[1] - oracle[0]) * 1e3:+.4f} mm, "
              f"clearance {clearance * 1e3:+.4f} mm")
    return np.array(rows)


def _assert_shortest_admissible(rows):
    """The kernel's path is clear of both cylinders and no longer than the polyline, nor shorter by more than the
    polyline's own excess (rows of :func:`_compare`)."""
    assert np.all(rows[:, 1] >= -ROUNDING)
    assert np.all(rows[:, 0] <= ROUNDING)
    assert np.all(rows[:, 0] >= -POLYLINE_EXCESS)


@pytest.mark.slow
@pytest.mark.parametrize("model_name", ["default", "full"])
def test_continuous_double_cylinder_is_the_shortest_path_up_to_137_deg(model_name):
    _assert_shortest_admissible(_compare(_spread(_line_poses(model_name, high=False, step_deg=10.0))))


@pytest.mark.slow
@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "above 137 deg the kernel's path passes inside V (the iteration's radius safeguard on the bridge) and is shorter "
    "than every admissible path, or the shortest admissible path rides the line where the two surfaces meet, which "
    "no candidate of the kernel does (docs/wrapping.md)"))
@pytest.mark.parametrize("model_name", ["default", "full"])
def test_continuous_double_cylinder_is_the_shortest_admissible_path_above_137_deg(model_name):
    _assert_shortest_admissible(_compare(_deepest(_line_poses(model_name, high=True, step_deg=2.0))))
