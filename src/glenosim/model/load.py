"""Load and validate a model file (TOML, ``schema_version = 1``, SI units named in every key).

Everything is checked before a Model exists: unknown keys, missing keys, types, shapes, finite values,
plausible magnitudes (a value typed in mm instead of m is caught), references to bodies and landmarks.
Each problem raises :class:`glenosim.errors.ModelFileError` naming the file, the key path, what was expected
and what was found.  The shipped models are ``default`` (the paper's 11 muscles), ``full`` (all 15 lines that
span the GH joint) and ``multiline`` (each GH-spanning muscle as three lines); any other argument is a path to a
model file.
"""

import hashlib
import math
import re
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from glenosim.errors import ModelFileError
from glenosim.model.arrays import BODY_NAMES, WRAPPING_CODES
from glenosim.model.spec import (
    GH_FIXED_IN_THORAX,
    GH_MOVES_WITH_SCAPULA,
    GIRDLE_DRIVEN,
    GIRDLE_FORMULATIONS,
    STABILITY_MODES,
    Arm,
    Body,
    Glenoid,
    Model,
    Muscle,
    Obstacle,
    ObstaclePart,
    PathPoint,
    Rhythm,
)

SCHEMA_VERSION = 1
SHIPPED_MODELS = ("default", "full", "multiline")
PARENTS = {"thorax": None, "clavicle": "thorax", "scapula": "clavicle", "humerus": "scapula"}
OBSTACLE_PARTS = {"sphere": 1, "cylinder": 1, "stub": 1, "double_cylinder": 2}

# Plausible magnitudes in SI; a value outside is almost always a unit mistake (mm for m, cm^2 for m^2).
MAX_POSITION_M = 1.0
RADIUS_RANGE_M = (1e-3, 0.2)
PCSA_RANGE_M2 = (1e-6, 1e-2)
FORCE_RANGE_N = (1.0, 1e4)
ARM_MASS_RANGE_KG = (0.5, 20.0)
BODY_MASS_RANGE_KG = (10.0, 300.0)
INERTIA_MAX_KG_M2 = 2.0
GRAVITY_RANGE_M_PER_S2 = (1.0, 30.0)  # |g|: the Moon's 1.6 to well above the Earth's 9.81
MAX_MODEL_BYTES = 16 * 2**20  # the shipped models are about 20 kB
MUSCLE_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")  # a name that labels output columns (.sto, .csv)


def shipped_model_path(name: str) -> Path:
    """Path of a model file shipped with the package (one of :data:`SHIPPED_MODELS`)."""
    return Path(str(resources.files("glenosim.model") / "data" / f"{name}.toml"))


def model_label(model: Model) -> str:
    """How a model is named to people: a shipped model by its name, any other file by its file name (an edited
    copy of ``default.toml`` keeps ``name = "default"`` inside but is not the default model)."""
    if model.name in SHIPPED_MODELS and Path(model.path).resolve() == shipped_model_path(model.name).resolve():
        return model.name
    return Path(model.path).name


def load_model(name_or_path: str | Path = "default") -> Model:
    """Load a shipped model by name or a model file by path, validating everything."""
    if str(name_or_path) in SHIPPED_MODELS:
        path = shipped_model_path(str(name_or_path))
    else:
        path = Path(name_or_path)
    if path.is_dir():
        raise ModelFileError(str(path), "a model file (TOML)", "a directory")
    if not path.exists():
        raise ModelFileError(
            str(path), f"a model file or one of the shipped models {', '.join(SHIPPED_MODELS)}", "no such file"
        )
    if not path.is_file():
        raise ModelFileError(str(path), "a regular model file (TOML)", "a FIFO, device or socket")
    with open(path, "rb") as handle:
        raw = handle.read(MAX_MODEL_BYTES + 1)
    if len(raw) > MAX_MODEL_BYTES:
        raise ModelFileError(str(path), f"a model file of at most {MAX_MODEL_BYTES // 2**20} MiB", "a larger file")
    try:
        data = tomllib.loads(raw.decode("utf-8-sig"))  # a BOM, as some editors write, is dropped
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise ModelFileError(str(path), "valid UTF-8 TOML", str(exc)) from None
    except RecursionError:
        raise ModelFileError(str(path), "TOML tables and arrays nested a few levels deep",
                             "nesting too deep to read") from None
    return _Reader(str(path)).model(data, hashlib.sha256(raw).hexdigest())


def model_from_data(data: dict, where: str, sha256: str) -> Model:
    """Validate the parsed TOML tables of a model (as :func:`load_model` does for a file) and build the Model.

    ``where`` prefixes every error location (a file name, or e.g. a sweep case); ``sha256`` identifies the
    data in provenance records."""
    return _Reader(where).model(data, sha256)


class _Reader:
    """Walks the parsed TOML, checking each key; ``self.file`` prefixes every error location."""

    def __init__(self, file: str):
        self.file = file

    def fail(self, key: str, expected: str, found) -> None:
        raise ModelFileError(f"{self.file}: {key}", expected, found if isinstance(found, str) else repr(found))

    # -- generic checks -------------------------------------------------------------------------------------

    def table(self, d, key: str, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> dict:
        if not isinstance(d, dict):
            self.fail(key, "a table", type(d).__name__)
        for k in required:
            if k not in d:
                self.fail(f"{key}.{k}" if key else k, "this key to be present", "it missing")
        allowed = set(required) | set(optional)
        for k in d:
            if k not in allowed:
                self.fail(
                    f"{key}.{k}" if key else k, f"one of the keys {', '.join(sorted(allowed))}", "an unknown key"
                )
        return d

    def string(self, d: dict, key: str, path: str, choices: tuple[str, ...] | None = None, default=None) -> str:
        if key not in d and default is not None:
            return default
        v = d[key]
        if not isinstance(v, str):
            self.fail(f"{path}.{key}" if path else key, "a string", type(v).__name__)
        if choices is not None and v not in choices:
            self.fail(f"{path}.{key}" if path else key, f"one of {', '.join(choices)}", repr(v))
        return v

    def number(self, d: dict, key: str, path: str, lo: float | None = None, hi: float | None = None,
               unit: str = "", nonzero: bool = False, positive: bool = False) -> float:
        where = f"{path}.{key}" if path else key
        v = d[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(where, f"a number{' in ' + unit if unit else ''}", type(v).__name__)
        v = float(v)
        if not math.isfinite(v):
            self.fail(where, "a finite number", repr(v))
        if nonzero and v == 0.0:
            self.fail(where, "a non-zero number", "0")
        if positive and v <= 0.0:
            self.fail(where, f"a positive number{' in ' + unit if unit else ''}", f"{v:g}")
        if lo is not None and hi is not None and not lo <= abs(v) <= hi:
            self.fail(where, f"a magnitude between {lo:g} and {hi:g} {unit} (SI units)", f"{v:g}")
        return v

    def array(self, d: dict, key: str, path: str, shape: tuple, max_abs: float | None = None,
              unit: str = "") -> np.ndarray:
        where = f"{path}.{key}" if path else key
        v = d[key]
        try:
            a = np.array(v, dtype=float)
        except (TypeError, ValueError):
            self.fail(where, f"numbers in an array of shape {shape}", repr(v)[:80])
        for x in np.ravel(np.array(v, dtype=object)):
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                self.fail(where, "numbers", f"a {type(x).__name__} ({x!r:.40})")
        if len(shape) == 2 and shape[0] == -1 and a.ndim == 2 and a.shape[1] == shape[1]:
            shape = a.shape
        if a.shape != shape:
            self.fail(where, f"an array of shape {tuple(s if s != -1 else 'n' for s in shape)}", f"shape {a.shape}")
        if not np.all(np.isfinite(a)):
            self.fail(where, "finite numbers", "NaN or inf")
        if max_abs is not None and np.any(np.abs(a) > max_abs):
            self.fail(where, f"values within +/-{max_abs:g} {unit} (SI units)", f"{np.abs(a).max():g}")
        a.setflags(write=False)
        return a

    def unit_vector(self, d: dict, key: str, path: str) -> np.ndarray:
        a = np.array(self.array(d, key, path, (3,)))
        norm = float(np.linalg.norm(a))
        if norm < 1e-9:
            self.fail(f"{path}.{key}", "a non-zero axis direction", f"{a.tolist()}")
        a /= norm
        a.setflags(write=False)
        return a

    # -- sections -------------------------------------------------------------------------------------------

    def model(self, d: dict, sha256: str) -> Model:
        top = self.table(
            d, "",
            ("schema_version", "name", "body_mass_kg", "gravity_m_per_s2", "gh_centre", "bodies", "arm",
             "glenoid", "rhythm", "muscles"),
            ("description", "source", "girdle", "wrapping"),
        )
        version = top["schema_version"]
        if isinstance(version, bool) or version != SCHEMA_VERSION:
            self.fail("schema_version", f"{SCHEMA_VERSION} (the version this glenosim reads)", repr(version))
        source = top.get("source", {})
        self.table(source, "source", (), tuple(source) if isinstance(source, dict) else ())
        for k in source:
            self.string(source, k, "source")
        bodies = self.bodies(top["bodies"])
        muscles = self.muscles(top["muscles"], bodies)
        return Model(
            name=self.string(top, "name", ""),
            description=self.string(top, "description", "", default=""),
            source=dict(source),
            path=self.file,
            sha256=sha256,
            body_mass=self.number(top, "body_mass_kg", "", *BODY_MASS_RANGE_KG, unit="kg", positive=True),
            gravity=self.gravity(top),
            gh_centre=self.string(top, "gh_centre", "", (GH_MOVES_WITH_SCAPULA, GH_FIXED_IN_THORAX)),
            girdle=self.string(top, "girdle", "", GIRDLE_FORMULATIONS, default=GIRDLE_DRIVEN),
            bodies=bodies,
            arm=self.arm(top["arm"]),
            rhythm=self.rhythm(top["rhythm"]),
            glenoid=self.glenoid(top["glenoid"]),
            muscles=muscles,
            wrapping=self.string(top, "wrapping", "", tuple(WRAPPING_CODES), default="continuous"),
        )

    def gravity(self, d: dict) -> np.ndarray:
        g = self.array(d, "gravity_m_per_s2", "", (3,), max_abs=GRAVITY_RANGE_M_PER_S2[1], unit="m/s^2")
        if g[2] > 0.0:
            self.fail("gravity_m_per_s2", "gravity without an upward part (z, superior in the thorax frame, <= 0)",
                      f"{g.tolist()}")
        magnitude = float(np.linalg.norm(g))
        if not GRAVITY_RANGE_M_PER_S2[0] <= magnitude <= GRAVITY_RANGE_M_PER_S2[1]:
            low, high = GRAVITY_RANGE_M_PER_S2
            self.fail("gravity_m_per_s2", f"a magnitude between {low:g} and {high:g} m/s^2 (joint forces are "
                      "reported in body weights)", f"{magnitude:g} m/s^2")
        return g

    def bodies(self, d) -> dict[str, Body]:
        self.table(d, "bodies", BODY_NAMES)
        bodies = {}
        for name in BODY_NAMES:
            path = f"bodies.{name}"
            parent = PARENTS[name]
            b = self.table(d[name], path, ("landmarks_m",) + (("parent", "joint") if parent else ()))
            lm_table = b["landmarks_m"]
            self.table(lm_table, f"{path}.landmarks_m", (), tuple(lm_table) if isinstance(lm_table, dict) else ())
            landmarks = {
                k: self.array(lm_table, k, f"{path}.landmarks_m", (3,), MAX_POSITION_M, "m") for k in lm_table
            }
            joint = None
            if parent:
                self.string(b, "parent", path, (parent,))
                joint = self.string(b, "joint", path)
                if joint not in landmarks:
                    self.fail(f"{path}.joint", f"a landmark of {name} ({', '.join(landmarks)})", repr(joint))
                if joint not in bodies[parent].landmarks:
                    self.fail(f"{path}.joint", f"a landmark also defined on the parent {parent}", repr(joint))
            bodies[name] = Body(name, parent, joint, landmarks)
        return bodies

    def arm(self, d) -> Arm:
        a = self.table(d, "arm", ("mass_kg", "com_m", "inertia_com_kg_m2", "load_point_m"), ("note",))
        inertia = self.array(a, "inertia_com_kg_m2", "arm", (3, 3), INERTIA_MAX_KG_M2, "kg m^2")
        if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-9):
            self.fail("arm.inertia_com_kg_m2", "a symmetric matrix", f"{inertia.tolist()}")
        eig = np.linalg.eigvalsh(inertia)
        if eig[0] <= 0 or eig[2] > eig[0] + eig[1] + 1e-12:
            self.fail("arm.inertia_com_kg_m2", "a positive definite inertia satisfying the triangle inequality",
                      f"principal moments {eig.tolist()}")
        return Arm(
            mass=self.number(a, "mass_kg", "arm", *ARM_MASS_RANGE_KG, unit="kg", positive=True),
            com=self.array(a, "com_m", "arm", (3,), MAX_POSITION_M, "m"),
            inertia_com=inertia,
            load_point=self.array(a, "load_point_m", "arm", (3,), MAX_POSITION_M, "m"),
            note=self.string(a, "note", "arm", default=""),
        )

    def glenoid(self, d) -> Glenoid:
        g = self.table(d, "glenoid", ("cone_base_centre_m", "half_angles_rad"), ("cone_horizontal_axis", "stability"))
        centre = self.array(g, "cone_base_centre_m", "glenoid", (3,), MAX_POSITION_M, "m")
        half_angles = self.array(g, "half_angles_rad", "glenoid", (2,), math.pi / 2, "rad")
        if np.any(half_angles <= 0.0):
            self.fail("glenoid.half_angles_rad", "half-angles > 0 rad (the glenoid's angular extent)",
                      f"{half_angles.tolist()}")
        horizontal = self.unit_vector(g, "cone_horizontal_axis", "glenoid") if "cone_horizontal_axis" in g else None
        stability = self.string(g, "stability", "glenoid", STABILITY_MODES, default="cone")
        return Glenoid(centre, half_angles, horizontal, stability)

    def rhythm(self, d) -> Rhythm:
        r = self.table(d, "rhythm", ("kind", "knot_spacing_rad", "max_elevation_rad"),
                       ("elevation_rad", "clavicle_angles_rad", "scapula_angles_rad", "ratio", "start_rad",
                        "blend_rad", "rest_clavicle_angles_rad", "rest_scapula_angles_rad", "note"))
        kind = self.string(r, "kind", "rhythm", ("table", "inman"))
        spacing = self.number(r, "knot_spacing_rad", "rhythm", 0.005, 1.0, "rad")
        max_elev = self.number(r, "max_elevation_rad", "rhythm", 0.1, math.radians(178), "rad")
        note = self.string(r, "note", "rhythm", default="")
        if kind == "table":
            self.table(r, "rhythm", ("elevation_rad", "clavicle_angles_rad", "scapula_angles_rad", "kind",
                                     "knot_spacing_rad", "max_elevation_rad"), ("note",))
            if not isinstance(r["elevation_rad"], list):
                self.fail("rhythm.elevation_rad", "an array of elevations", type(r["elevation_rad"]).__name__)
            n = len(r["elevation_rad"])
            elev = self.array(r, "elevation_rad", "rhythm", (n,), math.pi, "rad")
            if n < 8:
                self.fail("rhythm.elevation_rad", "at least 8 samples", f"{n}")
            steps = np.diff(elev)
            if np.any(steps <= 0):
                i = int(np.argmax(steps <= 0))
                self.fail(f"rhythm.elevation_rad[{i + 1}]", "strictly increasing elevations",
                          f"{elev[i + 1]:g} after {elev[i]:g}")
            if steps.max() > spacing:
                i = int(np.argmax(steps))
                self.fail(f"rhythm.elevation_rad[{i + 1}]", f"samples at most knot_spacing_rad = {spacing:g} apart "
                          "(every interval of the rhythm spline needs data)", f"a gap of {steps[i]:g} rad")
            clav = self.array(r, "clavicle_angles_rad", "rhythm", (n, 3), 2 * math.pi, "rad")
            scap = self.array(r, "scapula_angles_rad", "rhythm", (n, 3), 2 * math.pi, "rad")
            if elev[-1] - elev[0] < 2 * spacing:
                self.fail("rhythm.knot_spacing_rad", "a spacing at most half the table's elevation range",
                          f"{spacing:g} for a range of {elev[-1] - elev[0]:g}")
            if max_elev < elev[-1]:
                self.fail("rhythm.max_elevation_rad", "a limit at or beyond the table's last elevation",
                          f"{max_elev:g} < {elev[-1]:g}")
            return Rhythm("table", elev, clav, scap, spacing, max_elev, note=note)
        self.table(r, "rhythm", ("kind", "knot_spacing_rad", "max_elevation_rad", "ratio", "start_rad",
                                 "blend_rad", "rest_clavicle_angles_rad", "rest_scapula_angles_rad"), ("note",))
        clav = self.array(r, "rest_clavicle_angles_rad", "rhythm", (3,), 2 * math.pi, "rad")
        scap = self.array(r, "rest_scapula_angles_rad", "rhythm", (3,), 2 * math.pi, "rad")
        return Rhythm(
            "inman", np.zeros(0), clav.reshape(1, 3), scap.reshape(1, 3), spacing, max_elev,
            ratio=self.number(r, "ratio", "rhythm", 0.1, 100.0, ""),
            start=self.number(r, "start_rad", "rhythm", 0.0, math.pi / 2, "rad"),
            blend=self.number(r, "blend_rad", "rhythm", 0.01, math.pi / 4, "rad"),
            note=note,
        )

    def point(self, d, path: str, bodies: dict[str, Body]) -> PathPoint:
        p = self.table(d, path, ("body", "position_m"))
        body = self.string(p, "body", path)
        if body not in bodies:
            self.fail(f"{path}.body", f"one of the bodies {', '.join(BODY_NAMES)}", repr(body))
        return PathPoint(body, self.array(p, "position_m", path, (3,), MAX_POSITION_M, "m"))

    def muscles(self, d, bodies: dict[str, Body]) -> tuple[Muscle, ...]:
        if not isinstance(d, dict) or not d:
            self.fail("muscles", "a table with at least one muscle", repr(d)[:60])
        out = []
        for name, m in d.items():
            path = f"muscles.{name}"
            if not MUSCLE_NAME.fullmatch(name):
                self.fail(path, "a muscle name of letters, digits and _ starting with a letter (it labels output "
                          "columns)", repr(name))
            self.table(m, path, ("pcsa_m2", "max_force_N", "origin", "insertion"),
                       ("description", "note", "via_a", "via_b", "obstacle", "wrapping"))
            origin = self.point(m["origin"], f"{path}.origin", bodies)
            insertion = self.point(m["insertion"], f"{path}.insertion", bodies)
            if insertion.body != "humerus":
                self.fail(f"{path}.insertion.body", "humerus (every muscle of the model spans the GH joint)",
                          repr(insertion.body))
            if origin.body == "humerus":
                self.fail(f"{path}.origin.body", "a body proximal to the humerus", "humerus")
            via_a = self.point(m["via_a"], f"{path}.via_a", bodies) if "via_a" in m else None
            via_b = self.point(m["via_b"], f"{path}.via_b", bodies) if "via_b" in m else None
            obstacle = self.obstacle(m["obstacle"], f"{path}.obstacle", bodies) if "obstacle" in m else None
            out.append(Muscle(
                name=name,
                description=self.string(m, "description", path, default=""),
                origin=origin, insertion=insertion, via_a=via_a, via_b=via_b, obstacle=obstacle,
                pcsa=self.number(m, "pcsa_m2", path, *PCSA_RANGE_M2, unit="m^2", positive=True),
                max_force=self.number(m, "max_force_N", path, *FORCE_RANGE_N, unit="N", positive=True),
                note=self.string(m, "note", path, default=""),
                wrapping=self.string(m, "wrapping", path, tuple(WRAPPING_CODES)) if "wrapping" in m else None,
            ))
        return tuple(out)

    def obstacle(self, d, path: str, bodies: dict[str, Body]) -> Obstacle:
        o = self.table(d, path, ("kind", "parts"))
        kind = self.string(o, "kind", path, tuple(OBSTACLE_PARTS))
        parts_raw = o["parts"]
        if not isinstance(parts_raw, list) or len(parts_raw) != OBSTACLE_PARTS[kind]:
            self.fail(f"{path}.parts", f"{OBSTACLE_PARTS[kind]} part(s) for a {kind}",
                      f"{len(parts_raw) if isinstance(parts_raw, list) else type(parts_raw).__name__}")
        parts = []
        for i, p in enumerate(parts_raw):
            ppath = f"{path}.parts[{i}]"
            self.table(p, ppath, ("body", "centre_m", "axis", "radius_m"))
            body = self.string(p, "body", ppath)
            if body not in bodies:
                self.fail(f"{ppath}.body", f"one of the bodies {', '.join(BODY_NAMES)}", repr(body))
            radius = self.number(p, "radius_m", ppath, *RADIUS_RANGE_M, unit="m", nonzero=True)
            parts.append(ObstaclePart(body, self.array(p, "centre_m", ppath, (3,), MAX_POSITION_M, "m"),
                                      self.unit_vector(p, "axis", ppath), radius))
        return Obstacle(kind, tuple(parts))
