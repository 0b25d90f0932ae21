"""The shoulder model as frozen data: bodies, muscles, obstacles, the arm's inertia and the rhythm.

Every position is in metres in the frame of the body it belongs to (see ``DATA.md`` of the EPFL data set):
thorax (origin IJ; x right/lateral, y anterior, z superior), clavicle (origin SC), scapula (origin AA),
humerus (origin GH; z proximal along the shaft).  Arrays are read-only float64.
"""

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from glenosim.model.arrays import BODY_INDEX, OBSTACLE_TYPE_CODES, WRAPPING_CODES, MuscleArrays

GH_MOVES_WITH_SCAPULA = "moves_with_scapula"
GH_FIXED_IN_THORAX = "fixed_in_thorax"
GIRDLE_DRIVEN, GIRDLE_CONSTRAINED = "driven", "constrained"
GIRDLE_FORMULATIONS = (GIRDLE_DRIVEN, GIRDLE_CONSTRAINED)
STABILITY_MODES = ("cone", "off")  # the joint force kept inside the glenoid cone, or not
"""How the equations of motion treat the girdle's motion (see :mod:`glenosim.dynamics.kernels`): ``driven``
(imposed, the seed paper's Eq. 1) or ``constrained`` (a workless constraint of the arm-girdle chain)."""


@dataclass(frozen=True)
class PathPoint:
    """A muscle attachment or via point fixed to ``body`` at ``position`` (body frame, m)."""

    body: str
    position: np.ndarray


@dataclass(frozen=True)
class ObstaclePart:
    """One wrapping surface fixed to ``body``: centre (body frame, m), unit axis z (body frame), signed radius (m)."""

    body: str
    centre: np.ndarray
    axis: np.ndarray
    radius: float


@dataclass(frozen=True)
class Obstacle:
    """A wrapping obstacle: ``kind`` is sphere, cylinder, stub or double_cylinder (two parts, origin side first)."""

    kind: str
    parts: tuple[ObstaclePart, ...]


@dataclass(frozen=True)
class Muscle:
    """One muscle line: origin -> via A -> obstacle -> via B -> insertion, with its force capacity."""

    name: str
    description: str
    origin: PathPoint
    insertion: PathPoint
    via_a: PathPoint | None
    via_b: PathPoint | None
    obstacle: Obstacle | None
    pcsa: float  # m^2
    max_force: float  # N
    note: str = ""
    wrapping: str | None = None  # a key of WRAPPING_CODES for this line only; None: the model's mode


@dataclass(frozen=True)
class Body:
    """A bone: its parent, the joint landmark shared with the parent, and named landmarks (body frame, m)."""

    name: str
    parent: str | None
    joint: str | None
    landmarks: dict[str, np.ndarray]


@dataclass(frozen=True)
class Arm:
    """The rigid arm (humerus, forearm and hand; elbow fixed) in the humerus frame.

    mass (kg), com (m), inertia_com (kg m^2, about the COM), load_point (m): where a hand load is applied.
    """

    mass: float
    com: np.ndarray
    inertia_com: np.ndarray
    load_point: np.ndarray
    note: str = ""


@dataclass(frozen=True)
class Rhythm:
    """Scapulohumeral rhythm: clavicle and scapula Euler angles as functions of humerothoracic elevation.

    ``kind`` is ``table`` (samples ``elevation`` (n,), ``clavicle_angles`` and ``scapula_angles`` (n, 3), rad,
    convention R = Rz(z) Ry(y) Rx(x) relative to the thorax) or ``inman`` (clavicle still; scapula rotated
    upward about its scapular-plane normal by ``(elevation - start) / (ratio + 1)`` beyond ``start``, blended C2
    over ``blend``).  Below the first sample / ``start`` the girdle is still; the fit is C2 and continues
    linearly beyond the last sample.  Elevations above ``max_elevation`` are rejected.
    """

    kind: str
    elevation: np.ndarray
    clavicle_angles: np.ndarray
    scapula_angles: np.ndarray
    knot_spacing: float
    max_elevation: float
    ratio: float = 2.0
    start: float = 0.0
    blend: float = 0.0
    note: str = ""


@dataclass(frozen=True)
class Glenoid:
    """The glenoid stability cone (apex at GH, fixed to the scapula): its centre line runs from GH toward the
    base centre; ``horizontal_axis`` (unit, scapula frame) is the direction of the first half-angle (None: the
    direction normal to the centre line in the scapula's x-y plane); ``stability`` the load sharing's default
    stability condition, ``"cone"`` or ``"off"`` (see :mod:`glenosim.control.stability`)."""

    cone_base_centre: np.ndarray  # scapula frame, m
    half_angles: np.ndarray  # rad, (horizontal, vertical)
    horizontal_axis: np.ndarray | None = None  # scapula frame, unit
    stability: str = "cone"


@dataclass(frozen=True)
class Model:
    """A complete shoulder model, loaded and validated from a model file (see :mod:`glenosim.model.load`)."""

    name: str
    description: str
    source: dict[str, str]
    path: str
    sha256: str
    body_mass: float  # kg, for reporting joint forces in % body weight
    gravity: np.ndarray  # thorax frame, m/s^2
    gh_centre: str  # GH_MOVES_WITH_SCAPULA or GH_FIXED_IN_THORAX
    bodies: dict[str, Body]
    arm: Arm
    rhythm: Rhythm
    glenoid: Glenoid
    muscles: tuple[Muscle, ...] = field(default_factory=tuple)
    girdle: str = GIRDLE_DRIVEN  # one of GIRDLE_FORMULATIONS
    wrapping: str = "continuous"  # a key of WRAPPING_CODES: how paths choose among an obstacle's branches

    @property
    def wrapping_lines(self) -> dict[str, str]:
        """The lines whose own ``wrapping`` key differs from the model's mode: name -> mode."""
        return {m.name: m.wrapping for m in self.muscles if m.wrapping not in (None, self.wrapping)}

    @property
    def wrapping_label(self) -> str:
        """The wrapping mode, with the lines that have their own: ``"continuous, LAT_DORSI_LUMB: source"``."""
        by_mode = {}
        for name, mode in self.wrapping_lines.items():
            by_mode.setdefault(mode, []).append(name)
        return self.wrapping + "".join(f", {', '.join(names)}: {mode}" for mode, names in by_mode.items())

    def with_wrapping(self, wrapping: str | None) -> "Model":
        """This model with another wrapping mode (None: unchanged) for the lines without their own (a muscle's
        ``wrapping`` key is part of the model and stays); the arrays are rebuilt for it."""
        if wrapping is None or wrapping == self.wrapping:
            return self
        if wrapping not in WRAPPING_CODES:
            raise ValueError(f"wrapping: expected one of {', '.join(WRAPPING_CODES)}, found {wrapping!r}")
        return replace(self, wrapping=wrapping)

    @property
    def muscle_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.muscles)

    @property
    def n_muscles(self) -> int:
        return len(self.muscles)

    def muscle(self, name: str) -> Muscle:
        for m in self.muscles:
            if m.name == name:
                return m
        raise KeyError(f"model {self.name!r} has no muscle {name!r}; it has {', '.join(self.muscle_names)}")

    @property
    def pcsa(self) -> np.ndarray:
        return np.array([m.pcsa for m in self.muscles])

    @property
    def max_force(self) -> np.ndarray:
        return np.array([m.max_force for m in self.muscles])

    @cached_property
    def arrays(self) -> MuscleArrays:
        """The muscle paths as flat arrays for the compiled geometry kernels."""
        n = self.n_muscles
        point_body = -np.ones((n, 4), dtype=np.int64)
        point_local = np.zeros((n, 4, 3))
        obstacle_type = np.zeros(n, dtype=np.int64)
        obstacle_body = -np.ones((n, 2), dtype=np.int64)
        obstacle_centre = np.zeros((n, 2, 3))
        obstacle_axis = np.zeros((n, 2, 3))
        obstacle_radius = np.zeros((n, 2))
        for j, m in enumerate(self.muscles):
            for k, point in enumerate((m.origin, m.via_a, m.via_b, m.insertion)):
                if point is not None:
                    point_body[j, k] = BODY_INDEX[point.body]
                    point_local[j, k] = point.position
            if m.obstacle is not None:
                obstacle_type[j] = OBSTACLE_TYPE_CODES[m.obstacle.kind]
                for k, part in enumerate(m.obstacle.parts):
                    obstacle_body[j, k] = BODY_INDEX[part.body]
                    obstacle_centre[j, k] = part.centre
                    obstacle_axis[j, k] = part.axis
                    obstacle_radius[j, k] = part.radius
        wrapping = np.array([WRAPPING_CODES[m.wrapping or self.wrapping] for m in self.muscles], dtype=np.int64)
        return MuscleArrays(
            point_body, point_local, obstacle_type, obstacle_body, obstacle_centre, obstacle_axis, obstacle_radius,
            wrapping,
        )

    def landmark(self, body: str, name: str) -> np.ndarray:
        return self.bodies[body].landmarks[name]

    def joint(self, body: str) -> str:
        """Name of the landmark at the joint of ``body`` with its parent (``bodies.<body>.joint``: SC, AC, GH in
        the shipped models), defined on both bones."""
        return self.bodies[body].joint
