"""Muscle path geometry speed: microseconds per pose for every line of a shipped model (default: ``default``).

    python benchmarks/bench_geometry.py [--model M] [--poses N] [--repeats K] [--cold]

Prints the first call's time (JIT compilation, or loading numba's on-disk cache; ``--cold`` uses an empty
temporary cache so the compilation itself is timed), then the median over repeats of the time per pose: inside a
compiled loop over poses (what an integrator's right-hand side pays), and per call from Python (``muscle_geometry``
and the allocating ``evaluate``).  Then one row per muscle and its obstacle type.  Poses: humerus orientations
over a grid of ISB plane of elevation x elevation x axial rotation, girdle from the model's rhythm.
"""

import argparse
import os
import sys
import tempfile
import time


def _parse():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--model", default="default", help="a shipped model (default, full, multiline)")
    parser.add_argument("--poses", type=int, default=512)
    parser.add_argument("--repeats", type=int, default=25)
    parser.add_argument("--cold", action="store_true", help="compile into an empty temporary numba cache")
    return parser.parse_args()


ARGS = _parse()
if ARGS.cold:
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="glenosim-bench-")

import numpy as np  # noqa: E402
from numba import njit  # noqa: E402

from glenosim.geometry.paths import evaluate, muscle_geometry  # noqa: E402
from glenosim.kinematics.girdle import kinematics_arrays, shoulder_pose  # noqa: E402
from glenosim.kinematics.rotations import coordinates_from_rotation, rotation_from_isb  # noqa: E402
from glenosim.model.arrays import OBSTACLE_TYPE_CODES, MuscleArrays  # noqa: E402
from glenosim.model.load import load_model  # noqa: E402

TYPE_NAMES = {code: name for name, code in OBSTACLE_TYPE_CODES.items()}


@njit
def _all_poses(body_R, body_origin, rate, arrays, length, arm, pull, girdle_arm, point, direction, status, hints):
    for k in range(body_R.shape[0]):
        muscle_geometry(body_R[k], body_origin[k], rate[k], arrays, length, arm, pull, girdle_arm, point, direction,
                        status, hints, False, hints)


def _poses(model, n):
    kin = kinematics_arrays(model)
    side = max(2, round(n ** (1 / 3)))
    planes = np.radians(np.linspace(-20, 100, side))
    elevations = np.radians(np.linspace(5, 130, side))
    axials = np.radians(np.linspace(-50, 50, side))
    grid = [(p, e, a) for p in planes for e in elevations for a in axials][:n]
    body_R, body_origin = np.empty((len(grid), 4, 3, 3)), np.empty((len(grid), 4, 3))
    rate = np.empty((len(grid), 4, 2, 3))
    for k, (p, e, a) in enumerate(grid):
        q = coordinates_from_rotation(rotation_from_isb(p, e, a - p))
        shoulder_pose(kin, q, np.zeros(3), body_R[k], body_origin[k], np.empty((3, 3)), np.empty(3), rate[k],
                      np.empty(3))
    return body_R, body_origin, rate


def _outputs(n):
    return (np.empty(n), np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.empty((n, 3)), np.empty((n, 3)),
            np.empty(n, np.int64), np.empty(n))


def _median_us_per_pose(run, n_poses, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return 1e6 * float(np.median(times)) / n_poses


def main():
    model = load_model(ARGS.model)
    arrays = MuscleArrays(*(np.ascontiguousarray(a) for a in model.arrays))
    body_R, body_origin, rate = _poses(model, ARGS.poses)
    n_poses, n = len(body_R), model.n_muscles
    out = _outputs(n)

    t0 = time.perf_counter()
    muscle_geometry(body_R[0], body_origin[0], rate[0], arrays, *out, False, out[-1])
    first_call = time.perf_counter() - t0
    t0 = time.perf_counter()
    _all_poses(body_R[:1], body_origin[:1], rate[:1], arrays, *out)
    driver_compile = time.perf_counter() - t0

    compiled = _median_us_per_pose(lambda: _all_poses(body_R, body_origin, rate, arrays, *out), n_poses, ARGS.repeats)

    def from_python():
        for k in range(n_poses):
            muscle_geometry(body_R[k], body_origin[k], rate[k], arrays, *out, False, out[-1])

    def allocating():
        for k in range(n_poses):
            evaluate(body_R[k], body_origin[k], arrays, rate[k])

    python_call = _median_us_per_pose(from_python, n_poses, max(3, ARGS.repeats // 5))
    evaluate_call = _median_us_per_pose(allocating, n_poses, max(3, ARGS.repeats // 5))

    print(f"glenosim muscle geometry, model {ARGS.model}, {n} lines, {n_poses} poses, median of {ARGS.repeats} repeats")
    print(f"  first call ({'cold compile' if ARGS.cold else 'compile or cache load'}): {first_call:8.3f} s"
          f"   (benchmark loop: {driver_compile:.3f} s)")
    target = "   (target <= 5 us)" if ARGS.model == "default" else ""
    print(f"  compiled loop over poses          : {compiled:8.2f} us/pose{target}")
    print(f"  muscle_geometry called from Python: {python_call:8.2f} us/pose   ({python_call / compiled:.1f} x)")
    print(f"  evaluate (allocates outputs)      : {evaluate_call:8.2f} us/pose   ({evaluate_call / compiled:.1f} x)")
    statuses = np.empty((n_poses, n), np.int64)
    for k in range(n_poses):
        statuses[k] = evaluate(body_R[k], body_origin[k], arrays).status
    print(f"  {'muscle':16s} {'obstacle':16s} {'us/pose':>8s}  wrapped  failed")
    for j, name in enumerate(model.muscle_names):
        one = MuscleArrays(*(np.ascontiguousarray(a[j:j + 1]) for a in arrays))
        out1 = _outputs(1)
        _all_poses(body_R[:1], body_origin[:1], rate[:1], one, *out1)
        us = _median_us_per_pose(lambda: _all_poses(body_R, body_origin, rate, one, *out1), n_poses, ARGS.repeats)
        s = statuses[:, j]
        wrapped = np.isin(s, (1, 2, 4)).mean()
        kind = TYPE_NAMES[int(arrays.obstacle_type[j])]
        print(f"  {name:16s} {kind:16s} {us:8.3f}  {wrapped:6.0%}  {(s < 0).sum():6d}")


if __name__ == "__main__":
    sys.exit(main())
