"""A taut rope's length is continuous in the pose: the ``continuous`` wrapping mode on dense 1-D sweeps across the
workspace, along the paper's motion, and the jump detector on functions with known jumps.

The sweeps (``glenosim.geometry.monitor.workspace_sweeps``): elevation 0..150 deg, plane of elevation -30..120 deg
and axial rotation -60..+60 deg, each swept in 0.25 deg steps at fixed values of the other two, the girdle from the
model's rhythm.  No line of ``default`` or ``full`` may change its length by more than 1 mm between neighbouring
poses (a 0.25 deg step moves a point 0.1-0.3 m from the joint by 0.4-1.3 mm, a wrapped path much less).
"""

import numpy as np
import pytest

from glenosim.geometry.monitor import (
    JUMP_THRESHOLD_M,
    PathGeometry,
    find_path_jumps,
    workspace_sweeps,
)
from glenosim.kinematics.rotations import (
    coordinates_from_rotation,
    humerus_rotation,
    isb_from_rotation,
    rotation_from_isb,
)
from glenosim.model.load import SHIPPED_MODELS, load_model
from glenosim.motion.library import paper_motion

DENSE_STEP_DEG = 0.25


@pytest.fixture(scope="module")
def dense_sweeps():
    return workspace_sweeps(DENSE_STEP_DEG)


def _largest_steps(model, sweeps, small_jumps=None):
    """Per muscle: the largest length change between neighbouring poses over all sweeps (m), with where, and the
    number of failed wraps.  ``small_jumps``: a list that collects the jumps found by bisection (a change above 1 mm
    over any fraction of a step, however small)."""
    geometry = PathGeometry(model)
    worst = {name: (0.0, "") for name in model.muscle_names}
    failed = 0
    for label, x, q in sweeps:
        rows = [geometry.at(qq)[0] for qq in q]
        length = np.array([g.length for g in rows])
        failed += sum(int(np.sum(g.status < 0)) for g in rows)
        if small_jumps is not None:
            small_jumps += [(label, j) for j in find_path_jumps(geometry, x, q, length)]
        steps = np.abs(np.diff(length, axis=0))
        for j, name in enumerate(model.muscle_names):
            k = int(np.argmax(steps[:, j]))
            if steps[k, j] > worst[name][0]:
                worst[name] = (float(steps[k, j]), f"{label}, {x[k]:g}..{x[k + 1]:g} deg")
    return worst, failed


MULTILINE_JUMPS = pytest.mark.xfail(strict=True, reason=(
    "multiline: three latissimus lines through outer anchor points step by 1.2-1.7 mm per 0.25 deg near 150 deg of "
    "elevation (LAT_DORSI_LUMB_1, LAT_DORSI_LUMB_3, LAT_DORSI_ILIAC_3).  No jump (bisection finds none): the "
    "length falls like a square root where U's exit point G or the bridge end H enters the other cylinder and the "
    "iteration's radius safeguard shrinks that cylinder to it (docs/wrapping.md)"))


@pytest.mark.parametrize("model_name", [name if name != "multiline" else pytest.param(name, marks=MULTILINE_JUMPS)
                                        for name in SHIPPED_MODELS])
def test_continuous_paths_have_no_jumps_across_the_workspace(model_name, dense_sweeps):
    """Also no discontinuity above 1 mm inside a step (bisection), whatever the motion between the poses."""
    small = []
    worst, failed = _largest_steps(load_model(model_name).with_wrapping("continuous"), dense_sweeps, small)
    for name, (size, where) in worst.items():
        print(f"{name:16s} largest step {size * 1e3:6.3f} mm  ({where})")
    assert failed == 0
    assert all(size <= JUMP_THRESHOLD_M for size, _ in worst.values()), worst
    assert small == []


def test_source_paths_jump_on_the_same_sweeps(dense_sweeps):
    """The sweeps can fail: in the source's mode DELT_MID (opposite-sense retry) and others jump by centimetres."""
    worst, _ = _largest_steps(load_model("default").with_wrapping("source"), dense_sweeps[::6])
    assert worst["DELT_MID"][0] > 0.04


def _paper_geometry(wrapping):
    reference = paper_motion()
    time = np.linspace(0.0, reference.duration, 721)
    q = np.array([reference(t)[0] for t in time])
    return time, q, PathGeometry(load_model("default").with_wrapping(wrapping)).along(time, q)


def test_paper_motion_continuous_has_no_jumps_and_source_has_its_three():
    *_, along = _paper_geometry("continuous")
    assert along.jumps == []
    assert np.all(along.status >= 0)
    *_, source = _paper_geometry("source")
    found = [(j.muscle, round(j.time, 2)) for j in source.jumps]
    assert found == [("DELT_MID", 1.99), ("DELT_MID", 2.3), ("LAT_DORSI_LUMB", 5.86)]
    assert [round(j.size * 1e3) for j in source.jumps] == [58, -62, -12]


def test_delt_mid_elevation_moment_arm_stays_an_abductor_along_the_paper_motion():
    """-dL/d(elevation) of DELT_MID (plane and axial rotation held, girdle still) within 10-40 mm throughout, the
    range of the cadaver literature and of OpenSim's MoBL-ARMS DELT2 over these poses."""
    _, q, along = _paper_geometry("continuous")
    j = load_model("default").muscle_names.index("DELT_MID")
    h = 1e-6
    arm = []
    for k, qk in enumerate(q):
        plane, elevation, axial = isb_from_rotation(humerus_rotation(qk))
        dq = (coordinates_from_rotation(rotation_from_isb(plane, elevation + h, axial))
              - coordinates_from_rotation(rotation_from_isb(plane, elevation - h, axial))) / (2 * h)
        arm.append(along.B[k, :, j] @ dq)
    arm = np.array(arm)
    print(f"DELT_MID elevation moment arm {arm.min() * 1e3:.1f}..{arm.max() * 1e3:.1f} mm")
    assert arm.min() >= 0.010 and arm.max() <= 0.040


class _SteppedGeometry:
    """A fake geometry of two 'muscles' along q[0]: a 5 mm step at q0 = 0.3 on a slope of 20 mm/rad, and a
    continuous 10 mm ramp over 1e-3 rad at q0 = 0.6."""

    class model:
        muscle_names = ("STEP", "RAMP")

    @staticmethod
    def length(q):
        x = q[0]
        return np.array([0.02 * x + (0.005 if x >= 0.3 else 0.0), 0.01 * np.clip((x - 0.6) / 1e-3, 0.0, 1.0)])


@pytest.mark.parametrize("samples", [11, 101, 1001])
def test_jump_detector_finds_steps_and_ignores_fast_continuous_changes(samples):
    geometry = _SteppedGeometry()
    x = np.linspace(0.0, 1.0, samples)
    q = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    jumps = find_path_jumps(geometry, 10.0 * x, q)
    assert [j.muscle for j in jumps] == ["STEP"]
    assert jumps[0].size == pytest.approx(0.005, abs=1e-9)
    assert jumps[0].time == pytest.approx(3.0, abs=1e-6)


MOMENT_ARM_STEP_M = 0.010
MOMENT_ARM_STEPS = pytest.mark.xfail(strict=True, reason=(
    "the shortest path over the sense pairs (double cylinder) or branches (stub) switches between two equally long "
    "paths on different sides of an obstacle: the length has a kink there and the moment arm a step, full's "
    "LAT_DORSI_THOR by 46.5 mm at 1.85 s (from one sense pair to the one with both senses flipped), multiline's "
    "DELT_POST_1, LAT_DORSI_THOR_1-3, SUBSC_1 and LAT_DORSI_LUMB_1 by 33-70 mm; a rope stays on its side"))


@pytest.mark.parametrize("model_name", [name if name == "default" else pytest.param(name, marks=MOMENT_ARM_STEPS)
                                        for name in SHIPPED_MODELS])
def test_moment_arms_have_no_steps_along_the_paper_motion(model_name):
    """Sampled every 0.01 s the paper's motion moves no coordinate by more than 0.4 deg between samples, and no
    moment arm about a coordinate may change by more than 10 mm there: 0.4 deg at a moment-arm slope of 50 mm/rad
    is 0.35 mm.  The radius safeguard's documented kink (DELT_MID at 5.1 s, docs/wrapping.md) stays below it."""
    time, q, along = _paper_geometry_of(model_name)
    assert np.degrees(np.abs(np.diff(q, axis=0)).max()) <= 0.4
    step = np.abs(np.diff(along.B, axis=0)).max(axis=(0, 1))
    names = load_model(model_name).muscle_names
    print(", ".join(f"{names[j]} {step[j] * 1e3:.1f} mm" for j in np.argsort(-step)[:4]))
    assert step.max() <= MOMENT_ARM_STEP_M, {names[j]: step[j] for j in np.flatnonzero(step > MOMENT_ARM_STEP_M)}


def _paper_geometry_of(model_name):
    reference = paper_motion()
    time = np.linspace(0.0, reference.duration, 721)
    q = np.array([reference(t)[0] for t in time])
    return time, q, PathGeometry(load_model(model_name)).along(time, q)
