"""Muscle paths along a motion: lengths, moment arms, wrap status, path-length jumps, and paths through an obstacle.

A taut rope's length is continuous in the pose, so a jump in a path length is the artefact of a wrapping rule
(docs/wrapping.md).  :func:`find_path_jumps` finds them between consecutive poses of a motion: where a length
changes by more than :data:`JUMP_THRESHOLD_M` between two poses, the interval is bisected in the coordinates
(the poses in between interpolated linearly) until the change is either below the threshold (a fast but
continuous change: no jump) or confined to an interval 2^-:data:`JUMP_BISECTIONS` of the original (a jump, of
the size of that last change).  A continuous path is never flagged, whatever the spacing of the poses, and a
jump is reported with its own size, not with the motion between the poses around it.

Where the thorax and humerus cylinders of a double-cylinder line overlap (above about 137 deg of elevation for
the shipped models, docs/wrapping.md), no rule of the kernel keeps the path outside both: :func:`paths_inside`
reports where a path passes inside one of its cylinders by more than :data:`INSIDE_THRESHOLD_M`.

Frames and units: coordinates q (rad, :data:`~glenosim.kinematics.rotations.COORDINATE_NAMES`), lengths (m),
moment arms ``B = E^T W`` about the coordinates (m per rad, girdle held still, so ``B = -dL/dq`` for the arm
alone).
"""

from dataclasses import dataclass

import numpy as np

from glenosim.geometry.paths import double_cylinder_depths, evaluate, moment_arm_matrix
from glenosim.kinematics.girdle import kinematics_arrays, shoulder_pose
from glenosim.kinematics.rotations import coordinates_from_rotation, partial_angular_velocities, rotation_from_isb
from glenosim.model.arrays import OBSTACLE_DOUBLE_CYLINDER
from glenosim.model.spec import Model

JUMP_THRESHOLD_M = 1e-3  # a path-length change above this between neighbouring poses is examined, m
JUMP_BISECTIONS = 30  # halvings of an interval before a change that stays above the threshold counts as a jump
INSIDE_THRESHOLD_M = 1e-4  # a path this far inside one of its double-cylinder obstacles is reported, m

# The physiological workspace of the continuity sweeps, ISB humerothoracic angles (deg): plane of elevation,
# elevation, and axial rotation from the plane-corrected neutral (axial angle = value - plane).
WORKSPACE_PLANES_DEG = (-30.0, 120.0)
WORKSPACE_ELEVATIONS_DEG = (0.0, 150.0)
WORKSPACE_AXIAL_DEG = (-60.0, 60.0)
SWEEP_PLANES_DEG = (-30.0, 0.0, 30.0, 60.0, 90.0, 120.0)
SWEEP_ELEVATIONS_DEG = (5.0, 30.0, 60.0, 90.0, 120.0, 150.0)
SWEEP_AXIAL_DEG = (-60.0, 0.0, 60.0)


@dataclass(frozen=True)
class PathJump:
    """A discontinuity of one muscle's path length: ``size`` (m, signed, length after minus before) at ``time``
    (s; the motion's time interpolated at the bisected pose)."""

    muscle: str
    time: float
    size: float

    def as_dict(self) -> dict:
        return {"flag": "path_jump", "muscle": self.muscle, "time_s": self.time, "size_m": self.size}

    def text(self) -> str:
        return f"{self.muscle} at t = {self.time:.4g} s ({self.size * 1e3:+.1f} mm)"


@dataclass(frozen=True)
class PathInside:
    """One muscle's path inside one of its double-cylinder obstacles at the consecutive samples from ``start`` to
    ``end`` (s), by up to ``depth`` (m)."""

    muscle: str
    start: float
    end: float
    depth: float

    def as_dict(self) -> dict:
        return {"flag": "path_inside", "muscle": self.muscle, "start_s": self.start, "end_s": self.end,
                "depth_m": self.depth}

    def text(self) -> str:
        when = f"{self.start:.4g} s" if self.start == self.end else f"{self.start:.4g}-{self.end:.4g} s"
        return f"{self.muscle} at t = {when} (up to {self.depth * 1e3:.1f} mm)"


class PathGeometry:
    """Muscle geometry of ``model`` as a function of the coordinates q (girdle from the model's rhythm)."""

    def __init__(self, model: Model):
        self.model = model
        self._kin = kinematics_arrays(model)
        self._body_R, self._body_origin = np.empty((4, 3, 3)), np.empty((4, 3))
        self._J, self._bias = np.empty((3, 3)), np.empty(3)
        self._girdle_rate, self._elevation_gradient = np.empty((4, 2, 3)), np.empty(3)

    def at(self, q):
        """:class:`~glenosim.geometry.paths.MuscleGeometry` and B (3, n, m) at coordinates q (rad)."""
        q = np.ascontiguousarray(q, dtype=np.float64)
        shoulder_pose(self._kin, q, np.zeros(3), self._body_R, self._body_origin, self._J, self._bias,
                      self._girdle_rate, self._elevation_gradient)
        g = evaluate(self._body_R, self._body_origin, self.model.arrays)
        return g, moment_arm_matrix(partial_angular_velocities(q), g.arm)

    def length(self, q) -> np.ndarray:
        return self.at(q)[0].length

    def along(self, time, q_samples) -> "PathsAlong":
        """Everything at the poses ``q_samples`` (k, 3) of a motion sampled at ``time`` (k,), jumps included."""
        q_samples = np.asarray(q_samples, dtype=float)
        k, n = len(q_samples), self.model.n_muscles
        length, arm, B = np.empty((k, n)), np.empty((k, n, 3)), np.empty((k, 3, n))
        status = np.empty((k, n), dtype=np.int64)
        depth = np.zeros((k, n))
        for i, q in enumerate(q_samples):
            g, B[i] = self.at(q)
            length[i], arm[i], status[i] = g.length, g.arm, g.status
            depth[i] = double_cylinder_depths(self._body_R, self._body_origin, self.model.arrays)
        time = np.asarray(time, dtype=float)
        jumps = find_path_jumps(self, time, q_samples, length)
        return PathsAlong(time, q_samples, length, arm, B, status, jumps, depth, _inside_runs(self.model, time, depth))


@dataclass(frozen=True)
class PathsAlong:
    """Muscle paths along a motion: ``time`` (k,) s, ``q`` (k, 3) rad, ``length`` (k, n) m, ``arm`` (k, n, 3) GH
    moment-arm vectors (thorax frame, m), ``B`` (k, 3, n) moment arms about the coordinates (m), ``status``
    (k, n) wrap status codes, ``jumps`` the path-length jumps, ``depth`` (k, n) how deep a double-cylinder path
    passes inside one of its cylinders (m), ``inside`` the stretches where that exceeds :data:`INSIDE_THRESHOLD_M`."""

    time: np.ndarray
    q: np.ndarray
    length: np.ndarray
    arm: np.ndarray
    B: np.ndarray
    status: np.ndarray
    jumps: list
    depth: np.ndarray
    inside: list


def workspace_sweeps(step_deg: float = 0.25):
    """1-D sweeps across the workspace, each ``(label, swept angle values (deg), q (k, 3) rad)``: elevation over
    its range at every plane of :data:`SWEEP_PLANES_DEG` and axial rotation of :data:`SWEEP_AXIAL_DEG`; the plane
    over its range at every elevation of :data:`SWEEP_ELEVATIONS_DEG` and axial rotation; axial rotation over its
    range at every plane and elevation.  Steps of ``step_deg``; the girdle follows from the rhythm."""

    def span(bounds):
        return np.linspace(bounds[0], bounds[1], round((bounds[1] - bounds[0]) / step_deg) + 1)

    def poses(triples):
        return np.array([coordinates_from_rotation(rotation_from_isb(np.radians(pe), np.radians(el),
                                                                     np.radians(ax - pe))) for pe, el, ax in triples])

    sweeps = []
    for pe in SWEEP_PLANES_DEG:
        for ax in SWEEP_AXIAL_DEG:
            x = span(WORKSPACE_ELEVATIONS_DEG)
            sweeps.append((f"elevation at plane {pe:g}, axial {ax:g} deg", x, poses((pe, v, ax) for v in x)))
    for el in SWEEP_ELEVATIONS_DEG:
        for ax in SWEEP_AXIAL_DEG:
            x = span(WORKSPACE_PLANES_DEG)
            sweeps.append((f"plane at elevation {el:g}, axial {ax:g} deg", x, poses((v, el, ax) for v in x)))
    for pe in SWEEP_PLANES_DEG:
        for el in SWEEP_ELEVATIONS_DEG:
            x = span(WORKSPACE_AXIAL_DEG)
            sweeps.append((f"axial rotation at plane {pe:g}, elevation {el:g} deg", x, poses((pe, el, v) for v in x)))
    return sweeps


def find_path_jumps(geometry: PathGeometry, time, q_samples, length=None, *,
                    threshold: float = JUMP_THRESHOLD_M) -> list[PathJump]:
    """Path-length jumps along the poses ``q_samples`` (k, 3, rad) at ``time`` (k,, s), in time order.

    ``length`` (k, n, m): the lengths at those poses if already known.  Pairs with a non-finite pose or length
    are skipped.
    """
    q_samples = np.asarray(q_samples, dtype=float)
    if length is None:
        length = np.array([geometry.length(q) for q in q_samples])
    names = geometry.model.muscle_names
    jumps = []
    for i in range(len(time) - 1):
        change = np.abs(length[i + 1] - length[i])
        if not np.all(np.isfinite(change)) or not np.all(np.isfinite(q_samples[i:i + 2])):
            continue
        for j in np.flatnonzero(change > threshold):
            found = _bisect(geometry, q_samples[i], q_samples[i + 1], length[i, j], length[i + 1, j], j, threshold)
            if found is not None:
                fraction, size = found
                jumps.append(PathJump(names[j], float(time[i] + fraction * (time[i + 1] - time[i])), size))
    return jumps


def _bisect(geometry, qa, qb, la, lb, j, threshold):
    """``(fraction of the interval, size)`` of a jump of muscle j's length between poses qa and qb, or None."""
    lo, hi = 0.0, 1.0
    for _ in range(JUMP_BISECTIONS):
        mid = 0.5 * (lo + hi)
        lm = geometry.length(qa + mid * (qb - qa))[j]
        if abs(lm - la) >= abs(lb - lm):
            hi, lb = mid, lm
        else:
            lo, la = mid, lm
        if abs(lb - la) <= threshold:
            return None
    return 0.5 * (lo + hi), float(lb - la)


def paths_inside(model: Model, time, body_R, body_origin, *, threshold: float = INSIDE_THRESHOLD_M) -> list[PathInside]:
    """Per muscle, each run of consecutive samples at ``time`` (k,, s) where its path passes more than ``threshold``
    (m) inside one of its double-cylinder obstacles, the bones posed by ``body_R`` (k, 4, 3, 3) and ``body_origin``
    (k, 4, 3) as a run's outputs record them (thorax frame, m); samples with a non-finite pose count as clear."""
    depth = np.zeros((len(time), model.n_muscles))
    if np.any(model.arrays.obstacle_type == OBSTACLE_DOUBLE_CYLINDER):
        for i in range(len(time)):
            if np.all(np.isfinite(body_R[i])) and np.all(np.isfinite(body_origin[i])):
                depth[i] = double_cylinder_depths(body_R[i], body_origin[i], model.arrays)
    return _inside_runs(model, time, depth, threshold)


def _inside_runs(model, time, depth, threshold=INSIDE_THRESHOLD_M) -> list[PathInside]:
    """The :class:`PathInside` stretches of ``depth`` (k, n, m) at ``time`` (k,, s), in time order of their starts."""
    found = []
    for j in np.flatnonzero(model.arrays.obstacle_type == OBSTACLE_DOUBLE_CYLINDER):
        inside = depth[:, j] > threshold
        edges = np.flatnonzero(np.diff(np.r_[0, inside.astype(np.int8), 0]))
        for a, b in zip(edges[::2], edges[1::2] - 1):
            found.append(PathInside(model.muscle_names[j], float(time[a]), float(time[b]),
                                    float(depth[a:b + 1, j].max())))
    return sorted(found, key=lambda run: run.start)
