"""The ``continuous`` wrapping mode of the cylinder and the stub: the path never passes through its obstacle, it is
no longer than the source's path whenever that one does not pass through either, its length is continuous in the
end points, and where the straight line clears the obstacle the path is straight.

The obstacle test is independent of the kernels' own: the straight pieces (and a double cylinder's helices) are
sampled at 2001 points and each point's signed distance to the solid (a stub: the half-infinite cylinder z <= 0 of
radius r capped by the hemisphere z > 0; a cylinder: infinite) is computed directly.
"""

import math

import numpy as np
import pytest

from glenosim.geometry import status as st
from glenosim.geometry.cylinder import wrap_cylinder
from glenosim.geometry.stub import wrap_stub

Z = np.array([0.0, 0.0, 1.0])
O = np.zeros(3)
R0 = 0.5
SAMPLES = np.linspace(0.0, 1.0, 2001)
TOUCH = 1e-9  # a sampled point may lie this far inside (rounding where a piece touches the surface)
HIGH_ELEVATION_DEG = 137.0


def stub_distance(X, r=R0):
    """Signed distance of the points X (..., 3) from the stub's surface, negative inside."""
    radial = np.hypot(X[..., 0], X[..., 1])
    return np.where(X[..., 2] > 0, np.linalg.norm(X, axis=-1), radial) - r


def cylinder_distance(X, r=R0):
    return np.hypot(X[..., 0], X[..., 1]) - r


def piece_clearance(a, b, distance):
    return distance(a[None, :] + SAMPLES[:, None] * (b - a)[None, :]).min()


def path_clearance(P, S, result, distance):
    status, _, Q, T = result[:4]
    if not st.is_wrapped(status):
        return piece_clearance(P, S, distance)
    assert abs(distance(Q)) < 1e-9 and abs(distance(T)) < 1e-9  # the contact points are on the surface
    return min(piece_clearance(P, Q, distance), piece_clearance(T, S, distance))


def outside_pairs(n, distance, seed):
    rng = np.random.default_rng(seed)
    pairs = []
    while len(pairs) < n:
        P, S = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
        if distance(P) > 1e-3 and distance(S) > 1e-3:
            pairs.append((P, S, rng.choice([-1.0, 1.0]) * R0))
    return pairs


@pytest.mark.parametrize("kernel, distance", [(wrap_stub, stub_distance), (wrap_cylinder, cylinder_distance)])
def test_continuous_path_never_passes_through_and_is_not_longer_than_an_admissible_source_path(kernel, distance):
    shorter = 0
    for P, S, R in outside_pairs(1500, distance, seed=11):
        cont = kernel(P, S, O, Z, R, True)
        assert cont[0] >= 0
        assert path_clearance(P, S, cont, distance) >= -TOUCH, (P, S, R)
        assert cont[1] >= np.linalg.norm(S - P) - 1e-12
        if piece_clearance(P, S, distance) >= 0:
            assert cont[0] == st.NO_WRAP and cont[1] == pytest.approx(np.linalg.norm(S - P), abs=1e-15)
        source = kernel(P, S, O, Z, R, False)
        if source[0] >= 0 and path_clearance(P, S, source, distance) >= -TOUCH:
            assert cont[1] <= source[1] + 1e-12, (P, S, R)
            shorter += cont[1] < source[1] - 1e-9
    assert shorter > 0  # the source's rules do take longer branches (pulled round the prescribed side)


@pytest.mark.parametrize("kernel, distance", [(wrap_stub, stub_distance), (wrap_cylinder, cylinder_distance)])
def test_continuous_length_is_continuous_along_random_lines(kernel, distance):
    """Along 200 random straight moves of S in 400 steps (outside the obstacle), no length changes by more than the move
    (a length is 1-Lipschitz in an end point); the source's rules break this."""
    rng = np.random.default_rng(3)
    worst = {True: 0.0, False: 0.0}
    for P, S0, R in outside_pairs(200, distance, seed=12):
        S1 = rng.uniform(-2, 2, 3)
        path = S0[None, :] + np.linspace(0, 1, 400)[:, None] * (S1 - S0)[None, :]
        outside = distance(path) > 1e-6
        neighbours = outside[1:] & outside[:-1]
        step = np.linalg.norm(S1 - S0) / 399
        for continuous in (True, False):
            lengths = np.array([kernel(P, S, O, Z, R, continuous)[1] for S in path])
            ratio = np.abs(np.diff(lengths))[neighbours] / step
            worst[continuous] = max(worst[continuous], ratio.max(initial=0.0))
    assert worst[True] <= 1.0 + 1e-6
    assert worst[False] > 10.0


def _double_cylinder_inputs(arrays, j, body_R, body_origin):
    """P, S, C1, z1, R1, C2, z2, R2 of muscle j's double cylinder in one pose (thorax frame, m)."""
    pb, local = arrays.point_body, arrays.point_local

    def at(k):
        return body_R[pb[j, k]] @ local[j, k] + body_origin[pb[j, k]]

    P = at(1) if pb[j, 1] >= 0 else at(0)
    S = at(2) if pb[j, 2] >= 0 else at(3)
    b0, b1 = arrays.obstacle_body[j]
    return (P, S, body_R[b0] @ arrays.obstacle_centre[j, 0] + body_origin[b0], body_R[b0] @ arrays.obstacle_axis[j, 0],
            arrays.obstacle_radius[j, 0], body_R[b1] @ arrays.obstacle_centre[j, 1] + body_origin[b1],
            body_R[b1] @ arrays.obstacle_axis[j, 1], arrays.obstacle_radius[j, 1])


def axis_distance(X, C, z):
    """Distance of the points X (..., 3) from the infinite axis through C along z (m)."""
    z = z / np.linalg.norm(z)
    v = X - C
    return np.linalg.norm(v - (v @ z)[..., None] * z, axis=-1)


def helix_points(A, B, C, z, samples):
    """Points of the helix on the cylinder about the axis through C along z from its point A to its point B the
    short way round (a wrap's arc, at most 180 deg), at the fractions ``samples`` (k, 1) of the way (m)."""
    z = z / np.linalg.norm(z)
    a, b = A - C, B - C
    a_plane, b_plane = a - (a @ z) * z, b - (b @ z) * z
    e = a_plane / np.linalg.norm(a_plane)
    f = np.cross(z, e)
    angle = samples * math.atan2(b_plane @ f, b_plane @ e)
    height = a @ z + samples * ((b - a) @ z)
    return C + np.linalg.norm(a_plane) * (np.cos(angle) * e + np.sin(angle) * f) + height * z


def double_cylinder_clearance(inputs, contacts, gh):
    """The smallest clearance (m) of a double-cylinder path from the cylinders its pieces must clear, each piece
    sampled at 2001 points: the first straight piece from U, the bridge from both, the last from V (with one
    cylinder active, the piece towards the other one's end from that one too), each helix from the other cylinder;
    the radii reduced to the distance of the cylinder's own fixed end (P for U, S for V) where that lies inside, as
    the source's safeguard does.  Also the furthest point toward S, along V's axis from the GH centre ``gh``, of a
    helix inside the other cylinder (m; NaN where none is).  ``contacts``: Q1, T1, Q2, T2, active1, active2."""
    P, S, C1, z1, R1, C2, z2, R2 = inputs
    Q1, T1, Q2, T2, active1, active2 = contacts
    r1 = min(abs(R1), axis_distance(P, C1, z1))
    r2 = min(abs(R2), axis_distance(S, C2, z2))
    if active1 and active2:
        checks = [(P, Q1, 1), (T1, Q2, 1), (T1, Q2, 2), (T2, S, 2)]  # (a, b, cylinder): a piece, what it must clear
    elif active1:
        checks = [(P, Q1, 1), (T1, S, 1), (T1, S, 2)]
    elif active2:
        checks = [(P, Q2, 1), (P, Q2, 2), (T2, S, 2)]
    else:
        checks = [(P, S, 1), (P, S, 2)]
    samples = SAMPLES[:, None]
    clearance = np.inf
    for a, b, r in checks:
        C, z, radius = (C1, z1, r1) if r == 1 else (C2, z2, r2)
        clearance = min(clearance, (axis_distance(a + samples * (b - a), C, z) - radius).min())
    toward_S = np.sign((S - gh) @ z2) * z2 / np.linalg.norm(z2)
    reach = np.nan
    for A, B, C, z, other in ((Q1, T1, C1, z1, 2), (Q2, T2, C2, z2, 1)):
        if not (active1 if other == 2 else active2):
            continue
        X = helix_points(A, B, C, z, samples)
        Co, zo, ro = (C2, z2, r2) if other == 2 else (C1, z1, r1)
        gap = axis_distance(X, Co, zo) - ro
        clearance = min(clearance, gap.min())
        if gap.min() < -TOUCH:
            reach = np.nanmax([reach, ((X[gap < -TOUCH] - gh) @ toward_S).max()])
    return clearance, reach


def _double_cylinder_clearances(model_name):
    """Per double-cylinder line of the model in ``continuous`` mode over the workspace sweeps at 1 deg and the
    paper's motion: the smallest clearance of its straight pieces and its helices from the cylinders they must
    clear (m; a helix on one cylinder must clear the other), whether the
    pose is a kinked one (:func:`glenosim.geometry.paths.kinked_double_cylinder`), the axial positions of G and H
    along V's axis from the GH centre (m, positive toward S; NaN for an inactive cylinder), the furthest point
    toward S of a helix inside the other cylinder along that axis (m; NaN where none is); counts of wrapped poses."""
    from glenosim.geometry.double_cylinder import wrap_double_cylinder
    from glenosim.geometry.monitor import PathGeometry, workspace_sweeps
    from glenosim.geometry.paths import kinked_double_cylinder
    from glenosim.kinematics.rotations import humerus_rotation, isb_from_rotation
    from glenosim.model.arrays import BODY_INDEX, OBSTACLE_DOUBLE_CYLINDER
    from glenosim.model.load import load_model
    from glenosim.motion.library import paper_motion

    model = load_model(model_name).with_wrapping("continuous")
    arrays = model.arrays
    lines = np.flatnonzero(arrays.obstacle_type == OBSTACLE_DOUBLE_CYLINDER)
    geometry = PathGeometry(model)
    reference = paper_motion()
    poses = [q for _, _, qs in workspace_sweeps(1.0) for q in qs]
    poses += [reference(t)[0] for t in np.linspace(0.0, reference.duration, 721)]
    clearances, kinked, elevation, axial, helix_reach, wrapped, both = [], [], [], [], [], 0, 0
    for q in poses:
        geometry.at(q)
        kinks = kinked_double_cylinder(geometry._body_R, geometry._body_origin, arrays)
        for j in lines:
            P, S, C1, z1, R1, C2, z2, R2 = _double_cylinder_inputs(arrays, j, geometry._body_R, geometry._body_origin)
            status, _, Q1, T1, Q2, T2, active1, active2 = wrap_double_cylinder(P, S, C1, z1, R1, C2, z2, R2, True)
            assert status >= 0, (model.muscle_names[j], np.degrees(q))
            r1 = min(abs(R1), axis_distance(P, C1, z1))
            r2 = min(abs(R2), axis_distance(S, C2, z2))
            both += bool(active1 and active2)
            wrapped += bool(active1 or active2)
            for contact, on, r in ((Q1, active1, 1), (T1, active1, 1), (Q2, active2, 2), (T2, active2, 2)):
                if on:
                    C, z, radius = (C1, z1, r1) if r == 1 else (C2, z2, r2)
                    assert axis_distance(contact, C, z) <= radius + 1e-9  # on (or inside, kinked: G = H) its cylinder
            gh = geometry._body_origin[BODY_INDEX["humerus"]]
            toward_S = np.sign((S - gh) @ z2) * z2 / np.linalg.norm(z2)
            clearance, reach = double_cylinder_clearance((P, S, C1, z1, R1, C2, z2, R2),
                                                         (Q1, T1, Q2, T2, active1, active2), gh)
            clearances.append(clearance)
            helix_reach.append(reach)
            kinked.append(kinks[j])
            axial.append([(X - gh) @ toward_S if on else np.nan for X, on in ((T1, active1), (Q2, active2))])
            elevation.append(isb_from_rotation(humerus_rotation(q))[1])
    return (np.array(clearances), np.array(kinked), np.degrees(elevation), np.array(axial), np.array(helix_reach),
            wrapped, both)


MULTILINE_INSIDE = pytest.mark.xfail(strict=True, reason=(
    "multiline: the outer latissimus lines pass up to 12 mm inside V below 137 deg as well (U's helix from 131 deg, "
    "and where U's exit point lies inside V; docs/wrapping.md)"))


@pytest.fixture(scope="module", params=["default", "full", pytest.param("multiline", marks=pytest.mark.slow)])
def double_cylinder_clearances(request):
    return request.param, _double_cylinder_clearances(request.param)


def test_continuous_double_cylinder_path_never_passes_through_either_cylinder(double_cylinder_clearances, request):
    """Each straight piece, sampled at 2001 points, stays outside the cylinders next to it (the first piece outside
    U, the bridge outside both, the last outside V; with one cylinder active, the piece towards the other one's end
    outside that one too), and each helix outside the other cylinder, the radius reduced to the distance of the
    cylinder's own fixed end (P for U, S for V) where that lies inside, as the source's safeguard does; the contact
    points are not outside their cylinders.  Up to 137 deg of elevation; above it see the next test."""
    model_name, (clearance, kinked, elevation, _, _, wrapped, both) = double_cylinder_clearances
    if model_name == "multiline":
        request.applymarker(MULTILINE_INSIDE)
    below = elevation <= HIGH_ELEVATION_DEG
    print(f"{model_name}: {clearance.size} line poses: {wrapped} wrapped, {both} over both cylinders, "
          f"{kinked.sum()} kinked; smallest clearance up to {HIGH_ELEVATION_DEG:g} deg {clearance[below].min():.2e} m, "
          f"above {clearance[~below].min():.2e} m ({np.sum(clearance[~below] < -TOUCH)} line poses inside)")
    assert clearance[below].min() >= -TOUCH
    assert both > 0.1 * clearance.size


@pytest.mark.xfail(strict=True, reason=(
    "from 138 deg of elevation the humerus cylinder V's extension past the joint reaches into the thorax cylinder "
    "U: U's helix passes up to 14 mm inside V there, and where U's exit point G or the bridge end H lies inside the "
    "other cylinder, the iteration shrinks that cylinder to it (the source's radius safeguard), so the last piece "
    "passes up to 16 mm inside V (docs/wrapping.md)"))
def test_continuous_double_cylinder_path_above_137_deg(double_cylinder_clearances):
    _, (clearance, _, elevation, _, _, _, _) = double_cylinder_clearances
    assert clearance[elevation > HIGH_ELEVATION_DEG].min() >= -TOUCH


def test_where_a_path_passes_inside_a_cylinder_its_bridge_lies_beyond_the_joint(double_cylinder_clearances):
    """Where a continuous path passes inside a cylinder (the poses of the xfail above), U's exit G and V's entry H
    lie beyond the GH centre along V's axis, on the side away from the insertion, and so does every point of a
    helix inside the other cylinder: in the humerus cylinder's infinite extension past the joint, not along the
    humeral shaft (docs/wrapping.md)."""
    model_name, (clearance, _, elevation, axial, helix_reach, _, _) = double_cylinder_clearances
    inside = clearance < -TOUCH
    g, h = 1e3 * axial[inside, 0], 1e3 * axial[inside, 1]
    print(f"{model_name}: {inside.sum()} line poses inside, elevation {elevation[inside].min():.0f}-"
          f"{elevation[inside].max():.0f} deg; G at {np.nanmin(g):.0f} to {np.nanmax(g):.0f} mm, H at "
          f"{np.nanmin(h):.0f} to {np.nanmax(h):.0f} mm from the GH centre")
    helix = ~np.isnan(helix_reach)
    print(f"{model_name}: {helix.sum()} line poses with a helix inside the other cylinder, elevation "
          f"{elevation[helix].min():.0f}-{elevation[helix].max():.0f} deg, its inside points up to "
          f"{-1e3 * np.nanmax(helix_reach):.0f} mm short of the GH centre")
    assert inside.any()
    assert np.nanmax(axial[inside]) < 0.0
    assert np.nanmax(helix_reach) < 0.0


@pytest.mark.parametrize("model_name, step_deg", [("default", 2.0), ("full", 4.0)])
def test_the_depth_a_run_reports_is_the_sampled_clearance(model_name, step_deg):
    """A run reports a path through its obstacle from :func:`glenosim.geometry.paths.double_cylinder_depths` (the
    kernel's depth: the deepest of 65 points of a helix, refined by a golden-section search); over the workspace
    sweeps it agrees with the clearance of :func:`double_cylinder_clearance` (2001 points a piece) to 1 um, and it
    is zero where that finds the path outside."""
    from glenosim.geometry.double_cylinder import wrap_double_cylinder
    from glenosim.geometry.monitor import PathGeometry, workspace_sweeps
    from glenosim.geometry.paths import double_cylinder_depths
    from glenosim.model.arrays import BODY_INDEX, OBSTACLE_DOUBLE_CYLINDER
    from glenosim.model.load import load_model

    model = load_model(model_name).with_wrapping("continuous")
    arrays = model.arrays
    lines = np.flatnonzero(arrays.obstacle_type == OBSTACLE_DOUBLE_CYLINDER)
    geometry = PathGeometry(model)
    reported, sampled = [], []
    for _, _, qs in workspace_sweeps(step_deg):
        for q in qs:
            geometry.at(q)
            depth = double_cylinder_depths(geometry._body_R, geometry._body_origin, arrays)
            for j in lines:
                inputs = _double_cylinder_inputs(arrays, j, geometry._body_R, geometry._body_origin)
                contacts = wrap_double_cylinder(*inputs, True)[2:]
                clearance, _ = double_cylinder_clearance(inputs, contacts, geometry._body_origin[BODY_INDEX["humerus"]])
                reported.append(depth[j])
                sampled.append(max(-clearance, 0.0))
    reported, sampled = np.array(reported), np.array(sampled)
    print(f"{model_name}: {np.sum(sampled > TOUCH)} of {sampled.size} line poses inside, deepest "
          f"{sampled.max() * 1e3:.2f} mm; largest difference {np.abs(reported - sampled).max() * 1e3:.4f} mm")
    assert sampled.max() > 1e-3
    np.testing.assert_allclose(reported, sampled, rtol=0, atol=1e-6)
    assert np.all(reported[sampled == 0.0] <= TOUCH)


@pytest.mark.parametrize("model_name", ["default", "full"])
def test_double_cylinder_search_order_changes_no_choice(model_name):
    """The continuous double cylinder skips the sense pairs whose bound is no shorter than an admissible path it
    has found; over the workspace sweeps at 2 deg it keeps the path that an exhaustive search over all four pairs
    keeps (same admissibility test and iteration tolerance, written here), and every admissible path over both
    cylinders is at least as long as its pair's bound (each cylinder's wrap alone, computed here with the cylinder
    kernel), except where the iteration shrank a cylinder to the bridge (the kinked high-elevation poses,
    counted)."""
    from glenosim.geometry.cylinder import axial_split, cylinder_absolute, unit_axis
    from glenosim.geometry.double_cylinder import (
        CONTINUOUS_TOLERANCE,
        _cylinder_penetration,
        _pieces_clear,
        double_cylinder_continuous,
        double_cylinder_source,
    )
    from glenosim.geometry.monitor import PathGeometry, workspace_sweeps
    from glenosim.model.arrays import OBSTACLE_DOUBLE_CYLINDER
    from glenosim.model.load import load_model

    def wrap_alone_length(P, S, C, z, R):
        status, length = cylinder_absolute(P, S, C, z, R)[:2]
        return length if st.is_wrapped(status) else float(np.linalg.norm(np.subtract(S, P)))

    model = load_model(model_name).with_wrapping("continuous")
    arrays = model.arrays
    lines = np.flatnonzero(arrays.obstacle_type == OBSTACLE_DOUBLE_CYLINDER)
    geometry = PathGeometry(model)
    compared = below_bound = 0
    for _, _, qs in workspace_sweeps(2.0):
        for q in qs:
            geometry.at(q)
            for j in lines:
                P, S, C1, z1, R1, C2, z2, R2 = (
                    tuple(map(float, x)) if np.ndim(x) else float(x)
                    for x in _double_cylinder_inputs(arrays, j, geometry._body_R, geometry._body_origin))
                u1, u2 = unit_axis(z1)[1], unit_axis(z2)[1]
                r1 = min(abs(R1), axial_split(np.subtract(P, C1), u1)[2])
                r2 = min(abs(R2), axial_split(np.subtract(S, C2), u2)[2])
                if max(_cylinder_penetration(P, S, C1, u1, r1), _cylinder_penetration(P, S, C2, u2, r2)) <= 0.0:
                    continue
                best = None
                for sense1 in (1.0, -1.0):
                    for sense2 in (1.0, -1.0):
                        c = double_cylinder_source(P, S, C1, z1, sense1 * abs(R1), C2, z2, sense2 * abs(R2),
                                                   None, CONTINUOUS_TOLERANCE)
                        if c[0] < 0:
                            continue
                        ok = _pieces_clear(P, S, c[2], c[4], c[5], C1, u1, r1, C2, u2, r2)
                        if ok and c[4] and c[5]:
                            bound = max(wrap_alone_length(P, S, C1, z1, sense1 * abs(R1)),
                                        wrap_alone_length(P, S, C2, z2, sense2 * abs(R2)))
                            if c[0] == st.WRAPPED_RADIUS_REDUCED:
                                below_bound += c[1] < bound - 1e-12
                            else:
                                assert c[1] >= bound - 1e-12, (model.muscle_names[j], np.degrees(q))
                        if best is None or (ok and not best[1]) or (ok == best[1] and c[1] < best[0]):
                            best = (c[1], ok)
                kept = double_cylinder_continuous(P, S, C1, z1, R1, C2, z2, R2)[1]
                assert kept == pytest.approx(best[0], abs=1e-12), (model.muscle_names[j], np.degrees(q))
                compared += 1
    print(f"{model_name}: {compared} wrapped line poses; {below_bound} kinked paths below their bound")
    assert compared > 1000


@pytest.mark.parametrize("model_name", ["default", pytest.param("full", marks=pytest.mark.slow), "multiline"])
def test_a_sense_hint_from_a_nearby_pose_changes_no_path(model_name):
    """The continuous double cylinder given the sense-pair hint of a pose whose coordinates differ by the engine's
    HINT_RADIUS keeps bitwise the path (status, length, contacts, tangents, active cylinders) it keeps without a
    hint, over the 2 deg workspace sweeps (4 deg for multiline); and the hints name pairs to leave out at most of
    those poses, so the runs are spared iterations."""
    from glenosim.engine.system import HINT_RADIUS
    from glenosim.geometry.double_cylinder import NO_HINT, double_cylinder_search
    from glenosim.geometry.monitor import PathGeometry, workspace_sweeps
    from glenosim.model.arrays import OBSTACLE_DOUBLE_CYLINDER
    from glenosim.model.load import load_model

    model = load_model(model_name).with_wrapping("continuous")
    arrays = model.arrays
    lines = np.flatnonzero(arrays.obstacle_type == OBSTACLE_DOUBLE_CYLINDER)
    geometry = PathGeometry(model)

    def inputs(j):
        return tuple(tuple(map(float, x)) if np.ndim(x) else float(x)
                     for x in _double_cylinder_inputs(arrays, j, geometry._body_R, geometry._body_origin))

    compared = naming = 0
    for _, _, qs in workspace_sweeps(4.0 if model_name == "multiline" else 2.0):
        for q in qs:
            geometry.at(q)
            hints = [double_cylinder_search(*inputs(j), NO_HINT)[1] for j in lines]
            geometry.at(q + HINT_RADIUS * np.array([1.0, -1.0, 1.0]))
            for j, hint in zip(lines, hints):
                near = inputs(j)
                assert double_cylinder_search(*near, hint)[0] == double_cylinder_search(*near, NO_HINT)[0], (
                    model.muscle_names[j], np.degrees(q), hint)
                compared += 1
                naming += hint >> 4 != 0
    print(f"{model_name}: {compared} line poses, {naming} hints naming pairs to leave out")
    assert compared > 1000
    assert naming > 0.5 * compared


def test_a_line_with_its_own_wrapping_mode_takes_that_modes_path():
    """LAT_DORSI_LUMB in ``source`` mode inside a ``continuous`` model: its length and moment arms along the paper's
    motion are those of the all-``source`` model, every other line's those of the all-``continuous`` one (the
    modes are per line in the kernels)."""
    from dataclasses import replace

    from glenosim.geometry.monitor import PathGeometry
    from glenosim.model.load import load_model
    from glenosim.motion.library import paper_motion

    model = load_model("default")
    lat = model.muscle_names.index("LAT_DORSI_LUMB")
    mixed = replace(model, muscles=tuple(replace(m, wrapping="source") if j == lat else m
                                         for j, m in enumerate(model.muscles)))
    reference = paper_motion()
    time = np.linspace(0.0, reference.duration, 145)
    q = np.array([reference(t)[0] for t in time])
    along = {name: PathGeometry(m).along(time, q) for name, m in
             (("mixed", mixed), ("source", model.with_wrapping("source")), ("continuous", model))}
    others = [j for j in range(model.n_muscles) if j != lat]
    assert np.array_equal(along["mixed"].length[:, lat], along["source"].length[:, lat])
    assert np.array_equal(along["mixed"].B[:, :, lat], along["source"].B[:, :, lat])
    assert np.array_equal(along["mixed"].length[:, others], along["continuous"].length[:, others])
    assert np.array_equal(along["mixed"].B[:, :, others], along["continuous"].B[:, :, others])
    assert not np.allclose(along["source"].B[:, 2, lat], along["continuous"].B[:, 2, lat])


def test_a_run_into_the_overlap_flags_where_the_path_passes_inside():
    """A run to 150 deg of elevation in the 60 deg plane (no axial rotation from the plane-corrected neutral), where
    the latissimus path enters the humerus cylinder's extension from about 138 deg, flags ``path_inside`` for
    LAT_DORSI_LUMB at the output times where :func:`double_cylinder_clearance` finds its path more than 0.1 mm
    inside (to within 1 um), in the message and in summary.json; the paper's motion flags none."""
    from glenosim import Settings, simulate
    from glenosim.geometry.double_cylinder import wrap_double_cylinder
    from glenosim.geometry.monitor import INSIDE_THRESHOLD_M, PathGeometry
    from glenosim.kinematics.rotations import coordinates_from_rotation, rotation_from_isb
    from glenosim.model.arrays import BODY_INDEX
    from glenosim.model.load import load_model
    from glenosim.motion.library import min_jerk, paper_motion

    model = load_model("default")
    end = coordinates_from_rotation(rotation_from_isb(math.radians(60.0), math.radians(150.0), 0.0))
    result = simulate(model, min_jerk(np.zeros(3), end, 3.0), Settings(output_step=0.02))
    flagged = np.zeros(result.time.size, dtype=bool)
    for run in result.paths_inside:
        assert run["flag"] == "path_inside" and run["muscle"] == "LAT_DORSI_LUMB"
        flagged |= (result.time >= run["start_s"]) & (result.time <= run["end_s"])
    geometry = PathGeometry(model.with_wrapping("continuous"))
    j = model.muscle_names.index("LAT_DORSI_LUMB")
    depth = np.zeros(result.time.size)
    for i, q in enumerate(result.q):
        geometry.at(q)
        inputs = _double_cylinder_inputs(model.arrays, j, geometry._body_R, geometry._body_origin)
        contacts = wrap_double_cylinder(*inputs, True)[2:]
        depth[i] = -double_cylinder_clearance(inputs, contacts, geometry._body_origin[BODY_INDEX["humerus"]])[0]
    print(f"{flagged.sum()} of {flagged.size} output times flagged, from t = {result.time[flagged].min():.2f} s; "
          f"sampled depth up to {depth.max() * 1e3:.2f} mm")
    assert flagged.any() and "path_inside" in result.message
    assert np.all(flagged[depth > INSIDE_THRESHOLD_M + 1e-6]) and not np.any(flagged[depth < INSIDE_THRESHOLD_M - 1e-6])
    assert result.summary()["paths_inside"] == [dict(run) for run in result.paths_inside]
    along = geometry.along(result.time, result.q)  # what `glenosim paths` shows and prints
    assert [run.as_dict() for run in along.inside] == list(result.paths_inside)
    reference = paper_motion()
    time = np.linspace(0.0, reference.duration, 721)
    assert geometry.along(time, np.array([reference(t)[0] for t in time])).inside == []
