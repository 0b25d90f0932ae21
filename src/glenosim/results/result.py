"""The record of one simulation run: labelled time series, status, counters, settings and provenance.

A :class:`Result` holds what a run produced, sampled at the output times, in SI units: generalized coordinates
``q = (flexion, abduction, external_rotation)`` (rad; the X-Y'-Z'' humerus sequence of
:mod:`glenosim.kinematics.rotations`), muscle forces (N), generalized reserve torques (N m), muscle lengths (m)
and the glenohumeral joint force, the force of the humerus on the glenoid, in the thorax frame (origin IJ,
x lateral, y anterior, z superior) and in the scapula frame (origin AA, x lateral along the spine, y normal to
the scapular plane, z superior; see ``data/epfl_shoulder/DATA.md``).

A run that failed (status ``"diverged"``, ``"interrupted"``, ...) keeps the samples it reached; its last rows
may hold non-finite values.  Summaries, files and figures use the *finite part*: the leading samples at which
every series is finite (:attr:`Result.n_finite`).  A completed run (status ``"ok"`` or ``"reserves_used"``) must
be finite throughout.

:meth:`Result.write` exports a folder: ``kinematics.sto`` (deg), ``muscle_forces.sto``, ``joint_reaction.sto``,
``reserves.sto`` (OpenSim storage, version 1, SI), ``results.csv`` (every series, units in the column labels, read
by ``pandas.read_csv`` as it is) and ``summary.json`` (:meth:`Result.summary`), each written atomically into a
staging folder that becomes visible as a whole (:func:`run_folder`), ``summary.json`` last, so a folder with a
``summary.json`` holds a complete set.
"""

import datetime
import enum
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from glenosim.control.feasibility import UNREACHABLE_THRESHOLD_NM, reserve_counts
from glenosim.errors import InputError
from glenosim.io.atomic import RunFolder, atomic_write_text
from glenosim.io.csvio import TIME_LABEL_S, read_csv, write_csv
from glenosim.io.sto import read_sto, write_sto

SUMMARY_SCHEMA_VERSION = 1

KINEMATICS_FILE = "kinematics.sto"
MUSCLE_FORCES_FILE = "muscle_forces.sto"
JOINT_REACTION_FILE = "joint_reaction.sto"
BODIES_FILE = "bodies.sto"
RESERVES_FILE = "reserves.sto"
TABLE_FILE = "results.csv"
TABLE_TIME_LABEL = TIME_LABEL_S
TABLE_DESCRIPTION = (
    "every series at the output times, SI units at the end of each label (time_s, _rad, _rad_s, _Nm, _N, _m, "
    "_percent_bw, _W, _ratio, _flag: 1 or 0); coordinates flexion, abduction, external_rotation (X-Y'-Z'' humerus "
    "sequence relative to the "
    "thorax); joint_force: force of the humerus on the glenoid, thorax frame (x lateral, y anterior, z superior) "
    "and scapula frame (x along the spine, y normal to the scapular plane, z superior); rows after the first "
    "non-finite sample of a failed run are left out (n_samples_finite)"
)
SUMMARY_FILE = "summary.json"
DATA_FILES = (KINEMATICS_FILE, MUSCLE_FORCES_FILE, JOINT_REACTION_FILE, RESERVES_FILE, BODIES_FILE, TABLE_FILE,
              SUMMARY_FILE)
BODY_NAMES = ("thorax", "clavicle", "scapula", "humerus")  # order of the body_R and body_origin arrays
POSE_BODIES = ("clavicle", "scapula", "humerus")  # the bodies written to bodies.sto
# Written by glenosim.plotting.run_figures; named here so that write() treats them as glenosim's own files.
FIGURE_FILES = ("tracking.png", "tracking_error.png", "muscle_forces.png", "joint_reaction.png", "reserves.png")
VIEWER_FILE = "viewer.html"  # the 3-D viewer (glenosim.plotting.viewer), written with the figures
RESULT_FILES = DATA_FILES + FIGURE_FILES + (VIEWER_FILE,)

COMPLETED_STATUSES = ("ok", "unstable", "reserves_used")
RESERVE_THRESHOLD_NM = 1e-3  # N m: reserve torques above this count as reserve use
SATURATION_RTOL = 1e-6  # a muscle force within this fraction of its upper bound counts as saturated


def run_folder(out_dir, *, overwrite: bool = False) -> RunFolder:
    """The transaction writing one run's files (:data:`RESULT_FILES`) into ``out_dir``, ``summary.json`` last
    (see :class:`glenosim.io.atomic.RunFolder`); ``open()`` it before simulating to check and lock the folder."""
    return RunFolder(out_dir, RESULT_FILES, summary_name=SUMMARY_FILE, overwrite=overwrite)
TRACKING_ERROR_THRESHOLD_DEG = 1.0
OUTSIDE_RATIO_TOL = 1e-9
"""A stability ratio above 1 + this counts as outside the glenoid cone (the inscribed facets meet the ellipse
along their edges, where the ratio is 1 to round-off)."""
# Settings that name a scenario in titles, in this order, with the unit printed after the value.
SCENARIO_SETTINGS = {"controller": "", "gain": " 1/s", "integrator": "", "step": " s", "rtol": "", "atol": "",
                     "sample_period": " s", "hold": "", "hand_load": " kg", "girdle": ""}
FRAME_AXES = ("x", "y", "z")
JOINT_LOAD_LABEL = "GH_on_scapula"
"""Label stem of the joint reaction columns, after OpenSim's JointReaction analysis
(``<joint>_on_<body>_in_<frame>_f<axis>``): the load the GH joint transmits onto the scapula (the force of the
humerus on the glenoid)."""

# Relative tolerance on |F_thorax| = |F_scapula| (a rotation keeps the length; float64 round-off is ~1e-16).
_FRAME_NORM_RTOL = 1e-9
_LABEL = re.compile(r'^[^\s,"]+$')
_SERIES_COORD = ("q", "qd", "q_desired", "qd_desired", "reserve")
_SERIES_MUSCLE = ("force_ff", "force_fb", "muscle_length")
_SERIES_VECTOR = ("joint_force_thorax", "joint_force_scapula")
GLENOID_AXES = ("compression", "horizontal", "vertical")
"""Components of the joint force in the glenoid cone's frame: along the centre line (into the glenoid), along the
cone's horizontal axis and along its other axis (glenosim.control.stability.cone_frame)."""
TABLE_COLUMNS = (
    ("q", "{}_rad", "coordinate"), ("q_desired", "{}_desired_rad", "coordinate"),
    ("tracking_error", "{}_error_rad", "coordinate"), ("qd", "{}_speed_rad_s", "coordinate"),
    ("qd_desired", "{}_speed_desired_rad_s", "coordinate"), ("reserve", "{}_reserve_Nm", "coordinate"),
    ("unreachable_torque", "{}_unreachable_Nm", "coordinate"),
    ("strength_factor", "strength_factor_needed_ratio", None),
    ("force_total", "{}_force_N", "muscle"), ("force_ff", "{}_force_ff_N", "muscle"),
    ("force_fb", "{}_force_fb_N", "muscle"), ("muscle_length", "{}_length_m", "muscle"),
    ("joint_force_thorax", "joint_force_thorax_{}_N", "axis"),
    ("joint_force_scapula", "joint_force_scapula_{}_N", "axis"),
    ("joint_force_magnitude", "joint_force_N", None), ("joint_force_bw", "joint_force_percent_bw", None),
    ("joint_force_angle", "joint_force_angle_rad", None), ("girdle_power", "girdle_power_W", None),
    ("joint_force_glenoid", "joint_force_glenoid_{}_N", "glenoid"), ("stability_ratio", "stability_ratio", None),
    ("stability_slack_used", "stability_slack_used_flag", None),
)
"""The columns of results.csv in order: (Result attribute, label or label pattern, what the pattern runs over:
coordinate, muscle, axis (thorax/scapula x, y, z), glenoid (GLENOID_AXES), or None for one column).  The reader
(:meth:`Result.read`) takes the stored attributes back from the same labels."""
_OPTIONAL_TABLE_FIELDS = ("unreachable_torque", "strength_factor", "girdle_power")
_STABILITY_TABLE_FIELDS = ("joint_force_glenoid", "stability_ratio", "stability_slack_used")
_DERIVED_TABLE_FIELDS = ("tracking_error", "force_total", "joint_force_magnitude", "joint_force_bw")


@dataclass(frozen=True, eq=False)
class Result:
    """One simulation run.  Arrays are (k,) or (k, columns), sampled at ``time``; stored as read-only float64 copies.

    ``time`` (s), strictly increasing.  ``q``, ``qd``, ``q_desired``, ``qd_desired`` (k, 3) in rad and rad/s,
    columns in ``coordinate_names`` order.  ``force_ff``, ``force_fb`` (k, n) N, the feedforward and feedback
    parts of each muscle force, columns in ``muscle_names`` order.  ``reserve`` (k, 3) N m, generalized reserve
    torques (feedforward + feedback).  ``muscle_length`` (k, n) m.  ``joint_force_thorax``,
    ``joint_force_scapula`` (k, 3) N, force of the humerus on the glenoid in the thorax and scapula frames.
    ``joint_force_angle`` (k,) rad, angle between that force and the glenoid centre line.
    ``joint_force_glenoid`` (k, 3) N, its components along the cone's centre line and two axes
    (:data:`GLENOID_AXES`); ``stability_ratio`` (k,) that angle over the cone's half-angle in the force's
    direction (< 1 inside; :func:`glenosim.control.stability.stability_ratio`); both NaN when not given (and then
    left out of the files).  ``stability_slack_used`` (k,) 1 where the load sharing could not meet the stability
    condition and used its slack, else 0.
    ``reserve_threshold_Nm``: reserve torques above it count as reserve use (the reserve-free joint-force peak
    leaves those samples out).  ``flags``: every physics flag the run raised (``unstable``, ``reserves_used``,
    ...), the status being the most severe.  ``body_weight_N``
    (N) scales the joint force to percent body weight.  ``muscle_force_max`` (n,) N, optional: the upper force
    bound of each muscle in the run (saturation is a force within :data:`SATURATION_RTOL` of it).
    ``status`` is a word (``"ok"``, ``"reserves_used"``,
    ``"diverged"``, ``"interrupted"``, ``"wrap_failed"``, ...), ``message`` a sentence for people.  ``counters``
    maps names (steps, rejected_steps, rhs_calls, controller_calls, qp_calls, qp_failures, reserve_samples,
    wrap_failures, wall_time_s) to numbers; ``settings`` and ``provenance`` are stored as JSON-ready copies
    (numbers, strings, booleans, None, lists, string-keyed mappings; NaN becomes None).  Optional:
    ``girdle_power`` (k,) W, the power the moving girdle delivers to the arm and the ropes; ``body_R``
    (k, 4, 3, 3) and ``body_origin`` (k, 4, 3) m, the bone poses (:data:`BODY_NAMES` order; rotations body to
    thorax, columns the body axes; origins in the thorax frame, the humerus origin at the GH centre).
    Each entry of ``path_jumps`` is a ``path_jump`` flag (muscle, time_s, size_m; :mod:`glenosim.geometry.monitor`),
    each of ``paths_inside`` a ``path_inside`` flag (muscle, start_s, end_s, depth_m: a path through one of its
    double-cylinder obstacles), stored as JSON-ready mappings.
    ``unreachable_torque`` (k, 3) N m, the part of the demanded generalized torque that no non-negative muscle
    forces can produce (:mod:`glenosim.control.feasibility`; zero where the torque is reachable);
    ``strength_factor`` (k,), at output times with a reserve and a reachable torque the least factor on every
    F_max that would let the muscles produce it (0 at the other times, where it is not computed).
    """

    time: np.ndarray
    coordinate_names: tuple[str, ...]
    muscle_names: tuple[str, ...]
    q: np.ndarray
    qd: np.ndarray
    q_desired: np.ndarray
    qd_desired: np.ndarray
    force_ff: np.ndarray
    force_fb: np.ndarray
    reserve: np.ndarray
    muscle_length: np.ndarray
    joint_force_thorax: np.ndarray
    joint_force_scapula: np.ndarray
    joint_force_angle: np.ndarray
    body_weight_N: float
    status: str
    message: str
    counters: dict
    settings: dict
    provenance: dict
    girdle_power: np.ndarray | None = None
    body_R: np.ndarray | None = None
    body_origin: np.ndarray | None = None
    muscle_force_max: np.ndarray | None = None
    path_jumps: tuple = ()  # path-length jumps: mappings with muscle, time_s, size_m (glenosim.geometry.monitor)
    paths_inside: tuple = ()  # paths through an obstacle: mappings with muscle, start_s, end_s, depth_m
    joint_force_glenoid: np.ndarray | None = None
    stability_ratio: np.ndarray | None = None
    stability_slack_used: np.ndarray | None = None
    reserve_threshold_Nm: float = RESERVE_THRESHOLD_NM
    flags: tuple[str, ...] = ()
    unreachable_torque: np.ndarray | None = None
    strength_factor: np.ndarray | None = None

    def __post_init__(self):
        put = object.__setattr__
        time = _sample_times(self.time)
        k = time.shape[0]
        put(self, "time", time)
        coordinates = _names("coordinate_names", self.coordinate_names)
        if len(coordinates) != 3:
            raise ValueError(f"coordinate_names: expected 3 names, found {len(coordinates)}")
        muscles = _names("muscle_names", self.muscle_names)
        put(self, "coordinate_names", coordinates)
        put(self, "muscle_names", muscles)
        shapes = {name: (k, 3) for name in _SERIES_COORD + _SERIES_VECTOR}
        shapes.update({name: (k, len(muscles)) for name in _SERIES_MUSCLE})
        shapes["joint_force_angle"] = (k,)
        optional = {"girdle_power": (k,), "body_R": (k, 4, 3, 3), "body_origin": (k, 4, 3),
                    "unreachable_torque": (k, 3), "strength_factor": (k,)}
        shapes.update({name: shape for name, shape in optional.items() if getattr(self, name) is not None})
        for name, shape in shapes.items():
            array = _frozen_array(name, getattr(self, name), ndim=len(shape))
            if array.shape != shape:
                raise ValueError(f"{name}: expected shape {shape} (samples, columns), found {array.shape}")
            put(self, name, array)
        if self.muscle_force_max is not None:
            bound = _frozen_array("muscle_force_max", self.muscle_force_max, ndim=1)
            if bound.shape != (len(muscles),):
                raise ValueError(f"muscle_force_max: expected shape {(len(muscles),)} (one bound per muscle), "
                                 f"found {bound.shape}")
            put(self, "muscle_force_max", bound)
        weight = float(self.body_weight_N)
        if not (math.isfinite(weight) and weight > 0):
            raise ValueError(f"body_weight_N: expected a positive finite weight (N), found {self.body_weight_N!r}")
        put(self, "body_weight_N", weight)
        put(self, "flags", _status_words(self.status, self.message, self.flags))
        put(self, "counters", _counters(self.counters))
        put(self, "settings", _plain("settings", self.settings, mapping=True))
        put(self, "provenance", _plain("provenance", self.provenance, mapping=True))
        put(self, "path_jumps", tuple(_plain("path_jumps", jump, mapping=True) for jump in self.path_jumps))
        put(self, "paths_inside", tuple(_plain("paths_inside", run, mapping=True) for run in self.paths_inside))
        put(self, "_has_stability", self.stability_ratio is not None and self.joint_force_glenoid is not None)
        if self.stability_slack_used is None:
            put(self, "stability_slack_used", np.zeros(k))
        for name, shape in (("joint_force_glenoid", (k, 3)), ("stability_ratio", (k,)),
                            ("stability_slack_used", (k,))):  # NaN when not given
            value = getattr(self, name)
            array = _frozen_array(name, np.full(shape, np.nan) if value is None else value, ndim=len(shape))
            if array.shape != shape:
                raise ValueError(f"{name}: expected shape {shape} (samples, columns), found {array.shape}")
            put(self, name, array)
        n_finite = _finite_prefix(time, [getattr(self, name) for name in shapes])
        put(self, "_n_finite", n_finite)
        thorax = np.linalg.norm(self.joint_force_thorax[:n_finite], axis=1)
        scapula = np.linalg.norm(self.joint_force_scapula[:n_finite], axis=1)
        mismatch = np.flatnonzero(np.abs(thorax - scapula) > _FRAME_NORM_RTOL * np.maximum(thorax, 1.0))
        if mismatch.size:
            row = mismatch[0]
            raise ValueError(
                f"joint_force_scapula: expected the thorax-frame joint force rotated (same magnitude), found "
                f"{scapula[row]:.17g} N against {thorax[row]:.17g} N at t = {time[row]:.17g} s"
            )
        if self.status in COMPLETED_STATUSES and n_finite < k:
            raise ValueError(
                f"status {self.status!r} claims a completed run, but the series are not finite from "
                f"t = {time[n_finite]:.17g} s: {', '.join(self._nonfinite_fields(n_finite))}"
            )
        for columns in (self._kinematics_columns, self._muscle_columns, self._joint_columns, self._reserve_columns,
                        self._table_columns):
            columns(0)

    # ----- derived series -------------------------------------------------------------------------------------

    @property
    def n_samples(self) -> int:
        """Number of output samples k."""
        return self.time.shape[0]

    @property
    def n_finite(self) -> int:
        """Number of leading samples at which every series is finite (k for a completed run)."""
        return self._n_finite

    @property
    def ok(self) -> bool:
        """True when the status is ``"ok"``."""
        return self.status == "ok"

    @property
    def tracking_error(self) -> np.ndarray:
        """(k, 3) rad: ``q - q_desired``."""
        return self.q - self.q_desired

    @property
    def force_total(self) -> np.ndarray:
        """(k, n) N: muscle force, feedforward + feedback."""
        return self.force_ff + self.force_fb

    @property
    def saturated(self) -> np.ndarray | None:
        """(k, n) bool: muscle force at its upper bound (None without ``muscle_force_max``)."""
        if self.muscle_force_max is None:
            return None
        return self.force_total >= self.muscle_force_max * (1.0 - SATURATION_RTOL)

    @property
    def joint_force_magnitude(self) -> np.ndarray:
        """(k,) N: magnitude of the glenohumeral joint force."""
        return np.linalg.norm(self.joint_force_thorax, axis=1)

    @property
    def joint_force_bw(self) -> np.ndarray:
        """(k,) percent: joint force magnitude as a percentage of body weight."""
        return self.joint_force_magnitude / self.body_weight_N * 100.0

    @property
    def scenario(self) -> str:
        """A one-line name of the run for titles and tables.

        ``settings["scenario"]`` if given; else the settings named in :data:`SCENARIO_SETTINGS` that are set (with
        their units); else every scalar setting; else ``"glenosim run"``.
        """
        given = self.settings.get("scenario")
        if isinstance(given, str) and given:
            return given
        scalars = {key: value for key, value in self.settings.items()
                   if isinstance(value, str | int | float | bool) and value != ""}
        named = {key: scalars[key] for key in SCENARIO_SETTINGS if key in scalars}
        parts = [f"{key} {_text(value)}{SCENARIO_SETTINGS.get(key, '')}" for key, value in (named or scalars).items()]
        return ", ".join(parts) if parts else "glenosim run"

    # ----- summary --------------------------------------------------------------------------------------------

    def summary(self) -> dict:
        """Key numbers of the run as a JSON-ready dict (None where a number does not exist, never NaN).

        Statistics use the finite part (:attr:`n_finite`).  Tracking-error and reserve RMS values are
        time-weighted, ``sqrt(integral e^2 dt / duration)`` by the trapezoidal rule (the sample value itself when
        there is a single sample).  ``time_error_exceeds_1deg_s`` is the first output time at which any
        coordinate's ``|q - q_desired|`` exceeds 1 deg.  Peaks are maxima over the samples: ``|error|``,
        ``|reserve|``, muscle force (feedforward + feedback), joint force magnitude and angle.
        """
        k = self.n_finite
        time = self.time[:k]
        error = np.abs(self.tracking_error[:k])
        reserve = np.abs(self.reserve[:k])
        magnitude = self.joint_force_magnitude[:k]
        exceeds = np.flatnonzero(np.any(error > math.radians(TRACKING_ERROR_THRESHOLD_DEG), axis=1))
        peak_row = int(np.argmax(magnitude)) if k else None
        ratio = self.stability_ratio[:k]
        known = k > 0 and bool(np.all(np.isfinite(ratio)))
        reserve_free = np.flatnonzero(reserve.max(axis=1) <= self.reserve_threshold_Nm) if k else np.zeros(0, int)
        free_row = int(reserve_free[np.argmax(magnitude[reserve_free])]) if reserve_free.size else None
        counters = dict(self.counters)
        return {
            "schema_version": SUMMARY_SCHEMA_VERSION,
            "status": self.status,
            "flags": list(self.flags),
            "message": self.message,
            "scenario": self.scenario,
            "coordinate_names": list(self.coordinate_names),
            "muscle_names": list(self.muscle_names),
            "n_samples": self.n_samples,
            "n_samples_finite": k,
            "time_start_s": _number(time[0]) if k else None,
            "time_end_s": _number(time[-1]) if k else None,
            "tracking_error_max_deg": self._by_coordinate(np.degrees(_column_max(error))),
            "tracking_error_rms_deg": self._by_coordinate(np.degrees(_column_rms(time, error))),
            "time_error_exceeds_1deg_s": _number(time[exceeds[0]]) if exceeds.size else None,
            "reserve_peak_Nm": self._by_coordinate(_column_max(reserve)),
            "reserve_rms_Nm": self._by_coordinate(_column_rms(time, reserve)),
            "reachability": self._reachability(k),
            "muscle_force_peak_N": dict(zip(self.muscle_names, map(_number, _column_max(self.force_total[:k])))),
            "muscle_force_max_N": (None if self.muscle_force_max is None
                                   else dict(zip(self.muscle_names, map(_number, self.muscle_force_max)))),
            "muscle_saturated_samples": (None if self.muscle_force_max is None
                                         else dict(zip(self.muscle_names,
                                                       map(int, self.saturated[:k].sum(axis=0))))),
            "joint_force_peak_N": _number(magnitude[peak_row]) if k else None,
            "joint_force_peak_bw": _number(self.joint_force_bw[peak_row]) if k else None,
            "joint_force_peak_time_s": _number(time[peak_row]) if k else None,
            "joint_force_angle_max_deg": _number(np.degrees(np.max(self.joint_force_angle[:k]))) if k else None,
            "girdle_work_J": _number(_integral(time, self.girdle_power[:k])) if self.girdle_power is not None
            and k else None,
            "joint_force_peak_reserve_free_N": _number(magnitude[free_row]) if free_row is not None else None,
            "joint_force_peak_reserve_free_bw": (_number(self.joint_force_bw[free_row]) if free_row is not None
                                                 else None),
            "joint_force_peak_reserve_free_time_s": _number(time[free_row]) if free_row is not None else None,
            "stability_ratio_peak": _number(np.max(ratio)) if known else None,
            "stability_ratio_peak_time_s": _number(time[int(np.argmax(ratio))]) if known else None,
            "time_outside_cone_fraction": _number(np.mean(ratio > 1.0 + OUTSIDE_RATIO_TOL)) if known else None,
            "body_weight_N": self.body_weight_N,
            "reserve_threshold_Nm": self.reserve_threshold_Nm,
            "wall_time_s": counters.get("wall_time_s"),
            "compile_time_s": counters.get("compile_time_s"),
            "counters": counters,
            "files": {TABLE_FILE: TABLE_DESCRIPTION},
            "path_jumps": [dict(jump) for jump in self.path_jumps],
            "paths_inside": [dict(run) for run in self.paths_inside],
            "settings": self.settings,
            "provenance": self.provenance,
        }

    def _reachability(self, k):
        """Whether the demanded torques lie in the cone of the moment arms (None when not computed): output times
        outside it (the norm of the part outside above :data:`UNREACHABLE_THRESHOLD_NM`), the peak of that norm
        and its first time, and the reserve times split into strength limits (reachable) and geometry limits."""
        if self.unreachable_torque is None:
            return None
        norm = np.linalg.norm(self.unreachable_torque[:k], axis=1)
        outside = np.flatnonzero(norm > UNREACHABLE_THRESHOLD_NM)
        weak, unreachable = reserve_counts(self.reserve[:k], self.unreachable_torque[:k])
        return {
            "threshold_Nm": UNREACHABLE_THRESHOLD_NM,
            "unreachable_samples": int(outside.size),
            "unreachable_peak_Nm": _number(norm.max()) if k else None,
            "unreachable_first_time_s": _number(self.time[outside[0]]) if outside.size else None,
            "unreachable_peak_by_coordinate_Nm": self._by_coordinate(_column_max(np.abs(self.unreachable_torque[:k]))),
            "reserve_samples_strength_limit": weak,
            "reserve_samples_geometry_limit": unreachable,
            "strength_factor_needed_max": _number(self.strength_factor[:k].max()) if weak and
            self.strength_factor is not None else None,
        }

    def _by_coordinate(self, values):
        return dict(zip(self.coordinate_names, map(_number, values)))

    # ----- files ----------------------------------------------------------------------------------------------

    def write(self, out_dir, *, overwrite: bool = False, figures: bool = True, folder: RunFolder | None = None
              ) -> list[Path]:
        """Write the run folder ``glenosim run`` writes into ``out_dir`` as one transaction; return the paths.

        The data files (:meth:`write_files`), and with ``figures`` the PNG figures and the 3-D viewer, are staged
        and become visible together, ``summary.json`` last (:func:`run_folder`).  A folder holding glenosim result
        files is refused (:class:`glenosim.errors.InputError` naming the folder and the files) unless
        ``overwrite``; then only the files of the earlier run that its manifest lists are replaced or removed,
        once the new set is complete.  Nothing else in the folder is touched.  ``folder``: a :func:`run_folder`
        opened (checked and locked) before the run, instead of opening one here.
        """
        folder = folder if folder is not None else run_folder(out_dir, overwrite=overwrite)
        with folder:
            self.write_files(folder.staging)
            if figures:  # deferred: plotting draws Results (tests/unit/test_layers.py)
                from glenosim.plotting.run_figures import run_figures
                from glenosim.plotting.viewer import write_viewer

                run_figures(self, folder.staging)
                write_viewer(folder.staging)
            return folder.commit()

    def plot(self, out_dir=None):
        """The run's figures (tracking, tracking error, muscle forces, joint reaction, reserves): with ``out_dir``
        written there as PNG files (paths returned), else returned as matplotlib Figures by file name."""
        from glenosim.plotting.run_figures import draw_run_figures, run_figures  # deferred, as in write()

        return draw_run_figures(self) if out_dir is None else run_figures(self, out_dir)

    def to_pandas(self):
        """Every series of ``results.csv`` at every output time as a ``pandas.DataFrame`` indexed by ``time_s``,
        the SI unit at the end of each column label (``_rad``, ``_N``, ``_Nm``, ...; see :data:`TABLE_DESCRIPTION`).
        Needs pandas (``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Result.to_pandas needs pandas: pip install pandas") from None
        columns = self._table_columns(self.n_samples)
        return pd.DataFrame(columns, index=pd.Index(self.time, name=TABLE_TIME_LABEL))

    @classmethod
    def read(cls, folder) -> "Result":
        """The Result a run folder holds (``summary.json``, ``results.csv``, ``bodies.sto``), every array bit for
        bit as written.  A failed run's files hold its finite part (``n_samples_finite`` rows): that part comes
        back.  A folder that is not a complete glenosim run is an :class:`~glenosim.errors.InputError`."""
        try:
            return _read_run_folder(cls, Path(folder))
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, InputError):
                raise
            raise InputError(str(folder), "a run folder as glenosim writes it",
                             f"{type(exc).__name__}: {exc}") from None

    def write_files(self, folder) -> list[Path]:
        """Write the data files into the existing ``folder`` (a staging folder of :func:`run_folder`), ``summary.json``
        last; return their paths."""
        folder = Path(folder)
        k = self.n_finite
        time = self.time[:k]
        paths = [folder / name for name in DATA_FILES]
        write_sto(paths[0], time, self._kinematics_columns(k), in_degrees=True, title="glenosim kinematics")
        write_sto(paths[1], time, self._muscle_columns(k), in_degrees=False, title="glenosim muscle forces")
        write_sto(paths[2], time, self._joint_columns(k), in_degrees=False, title="glenosim joint reaction")
        write_sto(paths[3], time, self._reserve_columns(k), in_degrees=False, title="glenosim reserve torques")
        if self.body_R is not None and self.body_origin is not None:
            write_sto(folder / BODIES_FILE, time, self._body_columns(k), in_degrees=False,
                      title="glenosim body kinematics")
        else:
            paths.remove(folder / BODIES_FILE)
        write_csv(folder / TABLE_FILE, time, self._table_columns(k), time_label=TABLE_TIME_LABEL)
        text = json.dumps(self.summary(), indent=2, allow_nan=False) + "\n"
        atomic_write_text(folder / SUMMARY_FILE, text)
        return paths

    def _body_columns(self, k):
        """Bone poses (OpenSim BodyKinematics style, thorax frame): ``<body>_x_m`` .. ``_z_m`` the body origin (m;
        the humerus origin is the GH centre) and ``<body>_R11`` .. ``_R33`` its rotation matrix row by row (body
        axes as columns)."""
        columns = []
        for body in POSE_BODIES:
            b = BODY_NAMES.index(body)
            columns += [(f"{body}_{axis}_m", self.body_origin[:k, b, i]) for i, axis in enumerate(FRAME_AXES)]
            columns += [(f"{body}_R{i + 1}{j + 1}", self.body_R[:k, b, i, j]) for i in range(3) for j in range(3)]
        return _columns(columns)

    def _kinematics_columns(self, k):
        """Coordinates and desired coordinates (deg), labels ``<coordinate>`` and ``<coordinate>_desired``."""
        columns = [(name, np.degrees(self.q[:k, i])) for i, name in enumerate(self.coordinate_names)]
        columns += [(f"{name}_desired", np.degrees(self.q_desired[:k, i]))
                    for i, name in enumerate(self.coordinate_names)]
        return _columns(columns)

    def _muscle_columns(self, k):
        """Muscle forces (N): ``<muscle>`` total, then ``<muscle>_ff`` and ``<muscle>_fb``."""
        total = self.force_total
        columns = [(name, total[:k, j]) for j, name in enumerate(self.muscle_names)]
        columns += [(f"{name}_ff", self.force_ff[:k, j]) for j, name in enumerate(self.muscle_names)]
        columns += [(f"{name}_fb", self.force_fb[:k, j]) for j, name in enumerate(self.muscle_names)]
        return _columns(columns)

    def _joint_columns(self, k):
        """Joint force of the humerus on the glenoid, labelled as OpenSim's JointReaction analysis does
        (:data:`JOINT_LOAD_LABEL`): components ``..._in_thorax_f<axis>`` and ``..._in_scapula_f<axis>`` (N), then
        ``..._f_magnitude`` (N), ``..._f_percent_bw`` (percent body weight) and
        ``..._f_angle_to_glenoid_centre_line`` (rad, like every angle of a file with ``inDegrees=no``)."""
        stem = JOINT_LOAD_LABEL
        columns = []
        for frame, series in (("thorax", self.joint_force_thorax), ("scapula", self.joint_force_scapula)):
            columns += [(f"{stem}_in_{frame}_f{axis}", series[:k, i]) for i, axis in enumerate(FRAME_AXES)]
        columns += [(f"{stem}_f_magnitude", self.joint_force_magnitude[:k]),
                    (f"{stem}_f_percent_bw", self.joint_force_bw[:k]),
                    (f"{stem}_f_angle_to_glenoid_centre_line", self.joint_force_angle[:k])]
        if self._has_stability:
            columns += [(f"{stem}_glenoid_{axis}", self.joint_force_glenoid[:k, i])
                        for i, axis in enumerate(GLENOID_AXES)]
            columns += [(f"{stem}_stability_ratio", self.stability_ratio[:k])]
        return _columns(columns)

    def _reserve_columns(self, k):
        """Generalized reserve torques (N m), labelled ``<coordinate>_reserve`` as OpenSim's reserve
        CoordinateActuators of a CMC set-up."""
        return _columns([(f"{name}_reserve", self.reserve[:k, i]) for i, name in enumerate(self.coordinate_names)])

    def _table_columns(self, k):
        """Every series in SI units, the unit at the end of each label (:data:`TABLE_COLUMNS`)."""
        names = {"coordinate": self.coordinate_names, "muscle": self.muscle_names, "axis": FRAME_AXES,
                 "glenoid": GLENOID_AXES}
        columns = []
        for field, label, over in TABLE_COLUMNS:
            absent = (field in _OPTIONAL_TABLE_FIELDS and getattr(self, field) is None
                      or field in _STABILITY_TABLE_FIELDS and not self._has_stability)
            if absent:
                continue
            series = getattr(self, field)
            if over is None:
                columns.append((label, series[:k]))
            else:
                columns += [(label.format(name), series[:k, i]) for i, name in enumerate(names[over])]
        return _columns(columns)

    def _nonfinite_fields(self, row):
        """``field (column, ...)`` for each series with a non-finite value at sample ``row``."""
        columns = dict.fromkeys(_SERIES_COORD, self.coordinate_names)
        columns.update(dict.fromkeys(_SERIES_MUSCLE, self.muscle_names))
        columns.update(dict.fromkeys(_SERIES_VECTOR, FRAME_AXES))
        found = []
        for name, labels in columns.items():
            bad = [label for label, value in zip(labels, getattr(self, name)[row]) if not math.isfinite(value)]
            if bad:
                found.append(f"{name} ({', '.join(bad)})")
        if not math.isfinite(self.joint_force_angle[row]):
            found.append("joint_force_angle")
        return found



# ----- reading a run folder -----------------------------------------------------------------------------------


def _read_run_folder(cls, folder: Path):
    """:meth:`Result.read`: the arrays from ``results.csv`` (SI, shortest round-trip decimals) and ``bodies.sto``,
    the rest from ``summary.json``; the thorax pose is the identity at the origin (the thorax frame itself)."""
    summary_path = folder / SUMMARY_FILE
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(str(summary_path), "the summary.json of a glenosim run folder",
                         exc.strerror or str(exc)) from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(str(summary_path), "a summary.json in valid JSON", str(exc)) from None
    if not isinstance(summary, dict) or summary.get("schema_version") != SUMMARY_SCHEMA_VERSION:
        found = summary.get("schema_version") if isinstance(summary, dict) else type(summary).__name__
        raise InputError(f"{summary_path}: schema_version", f"{SUMMARY_SCHEMA_VERSION}", repr(found))
    table = read_csv(folder / TABLE_FILE)
    names = set(table.names)
    coordinates, muscles = tuple(summary["coordinate_names"]), tuple(summary["muscle_names"])
    over = {"coordinate": coordinates, "muscle": muscles, "axis": FRAME_AXES, "glenoid": GLENOID_AXES}
    stored = {}
    for field, label, kind in TABLE_COLUMNS:
        if field in _DERIVED_TABLE_FIELDS:  # computed from the stored series
            continue
        wanted = [label] if kind is None else [label.format(name) for name in over[kind]]
        if not set(wanted) <= names:
            if field in _OPTIONAL_TABLE_FIELDS or field in _STABILITY_TABLE_FIELDS:
                continue
            raise InputError(f"{folder / TABLE_FILE}", f"the columns glenosim writes ({', '.join(wanted[:3])} ...)",
                             "them missing")
        values = np.column_stack([table.column(w) for w in wanted]) if wanted else np.zeros((table.n_rows, 0))
        stored[field] = values[:, 0].copy() if kind is None else values

    k = table.n_rows
    body_R = body_origin = None
    if (folder / BODIES_FILE).exists():
        bodies = read_sto(folder / BODIES_FILE)
        body_R, body_origin = np.zeros((k, 4, 3, 3)), np.zeros((k, 4, 3))
        body_R[:, 0] = np.eye(3)
        for body in POSE_BODIES:
            b = BODY_NAMES.index(body)
            for i, axis in enumerate(FRAME_AXES):
                body_origin[:, b, i] = bodies.column(f"{body}_{axis}_m")
                for j in range(3):
                    body_R[:, b, i, j] = bodies.column(f"{body}_R{i + 1}{j + 1}")
    force_max = summary.get("muscle_force_max_N")
    return cls(
        time=table.time.copy(), coordinate_names=coordinates, muscle_names=muscles, **stored,
        body_weight_N=summary["body_weight_N"], status=summary["status"], message=summary["message"],
        counters=summary["counters"], settings=summary["settings"], provenance=summary["provenance"],
        body_R=body_R, body_origin=body_origin,
        muscle_force_max=None if force_max is None else [force_max[name] for name in muscles],
        path_jumps=tuple(summary.get("path_jumps", ())),
        paths_inside=tuple(summary.get("paths_inside", ())),
        reserve_threshold_Nm=summary.get("reserve_threshold_Nm", RESERVE_THRESHOLD_NM),
        flags=tuple(summary.get("flags", ())),
    )


# ----- helpers ------------------------------------------------------------------------------------------------


def _sample_times(value):
    """The sample times as a read-only array, checked: finite and strictly increasing (s)."""
    time = _frozen_array("time", value, ndim=1)
    if not np.all(np.isfinite(time)):
        raise ValueError("time: expected finite sample times (s), found non-finite values")
    if time.shape[0] > 1 and not np.all(np.diff(time) > 0):
        row = int(np.argmin(np.diff(time) > 0))
        raise ValueError(
            f"time: expected strictly increasing sample times, found {time[row]:.17g} then {time[row + 1]:.17g} s"
        )
    return time


def _status_words(status, message, flags):
    """Check the status word, the message and the flags; return the flags as a tuple."""
    if not isinstance(status, str) or not re.fullmatch(r"[a-z][a-z0-9_]*", status):
        raise ValueError(f"status: expected a lower-case word such as 'ok' or 'diverged', found {status!r}")
    if not isinstance(message, str):
        raise ValueError(f"message: expected a string, found {type(message).__name__}")
    if isinstance(flags, str) or not all(isinstance(f, str) and re.fullmatch(r"[a-z][a-z0-9_]*", f) for f in flags):
        raise ValueError(f"flags: expected lower-case words such as 'unstable', found {flags!r}")
    return tuple(flags)


def _frozen_array(name, value, *, ndim):
    try:
        array = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a numeric array, found {type(value).__name__}") from None
    if array.ndim != ndim:
        raise ValueError(f"{name}: expected a {ndim}-D array, found shape {array.shape}")
    array.setflags(write=False)
    return array


def _names(field, value):
    if isinstance(value, str):
        raise ValueError(f"{field}: expected a sequence of names, found the string {value!r}")
    names = tuple(value)
    for name in names:
        if not isinstance(name, str) or not _LABEL.match(name):
            raise ValueError(f"{field}: expected names without spaces, commas or quotes, found {name!r}")
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise ValueError(f"{field}: expected each name once, found {', '.join(repeated)} repeated")
    return names


def _columns(pairs):
    """Mapping of file column labels to series; a label made twice (or ``time``) from the names is a ValueError."""
    labels = [label for label, _ in pairs]
    repeated = sorted({label for label in labels if labels.count(label) > 1 or label == "time"})
    if repeated:
        raise ValueError(
            "coordinate_names, muscle_names: expected names that give distinct file columns, found "
            f"{', '.join(repeated)} more than once or clashing with 'time'"
        )
    return dict(pairs)


def _finite_prefix(time, arrays):
    finite = np.ones(time.shape[0], dtype=bool)
    for array in arrays:
        row_finite = np.isfinite(array)
        finite &= row_finite.reshape(row_finite.shape[0], -1).all(axis=1) if row_finite.size else finite
    bad = np.flatnonzero(~finite)
    return int(bad[0]) if bad.size else time.shape[0]


def _column_max(values):
    return np.max(values, axis=0) if values.shape[0] else np.full(values.shape[1], np.nan)


def _column_rms(time, values):
    """Time-weighted RMS of each column by the trapezoidal rule (NaN for no samples)."""
    if values.shape[0] == 0:
        return np.full(values.shape[1], np.nan)
    if values.shape[0] == 1:
        return np.abs(values[0])
    squares = values**2
    integral = np.sum(0.5 * (squares[1:] + squares[:-1]) * np.diff(time)[:, None], axis=0)
    return np.sqrt(integral / (time[-1] - time[0]))


def _integral(time, values):
    """Trapezoidal integral of ``values`` over ``time`` (0 for a single sample)."""
    return float(np.sum(0.5 * (values[1:] + values[:-1]) * np.diff(time))) if values.shape[0] > 1 else 0.0


def _text(value):
    """A setting as short text: floats in %g form."""
    return format(value, "g") if isinstance(value, float) else str(value)


def _number(value):
    value = float(value)
    return value if math.isfinite(value) else None


def _counters(counters):
    if not isinstance(counters, Mapping):
        raise ValueError(f"counters: expected a mapping of names to numbers, found {type(counters).__name__}")
    out = {}
    for key, value in counters.items():
        if not isinstance(key, str):
            raise ValueError(f"counters: expected names as keys, found {key!r}")
        if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
            raise ValueError(f"counters['{key}']: expected a number, found {value!r}")
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"counters['{key}']: expected a finite number >= 0, found {value!r}")
        out[key] = int(value) if isinstance(value, int | np.integer) else float(value)
    return out


def _plain(where, value, *, mapping=False):
    """A JSON-ready copy of ``value``: numbers, strings, booleans, None, lists and string-keyed dicts.

    numpy scalars and arrays become Python numbers and lists, paths strings, enums their value, dates ISO 8601
    text; non-finite floats become None.  Anything else is a TypeError naming ``where``.
    """
    if mapping and not isinstance(value, Mapping):
        raise TypeError(f"{where}: expected a mapping, found {type(value).__name__}")
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise TypeError(f"{where}: expected string keys, found {key!r}")
            out[key] = _plain(f"{where}['{key}']", item)
        return out
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return _number(value)
    if isinstance(value, enum.Enum):
        return _plain(where, value.value)
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, datetime.date | datetime.datetime):
        return value.isoformat()
    if isinstance(value, np.ndarray):
        return _plain(where, value.tolist())
    if isinstance(value, list | tuple):
        return [_plain(f"{where}[{i}]", item) for i, item in enumerate(value)]
    raise TypeError(
        f"{where}: expected a JSON-ready value (number, string, list, mapping), found {type(value).__name__}"
    )
