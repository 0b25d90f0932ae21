"""Status codes returned by the obstacle kernels and the muscle path assembly.

Non-negative codes are valid results; negative codes are failures.  A failed wrap never returns NaN for
finite input: its geometry falls back to the straight line P -> S (length ``|PS|``, entry point P, exit point S)
so that a simulation can go on, and the status says why.

The radius safeguard of the source (WRAPPING.md, "Radius safeguard"): when an end point lies inside the
obstacle, ``|R|`` is reduced to that point's distance from the axis (from the centre for a sphere) before the
tangent construction.  The reference moment arms were computed with it, so the kernels reproduce it, but flag
it with its own codes: the obstacle size then depends on the pose, so ``arm = -dL/dq`` no longer holds there.
"""

from numba import njit

NO_WRAP = 0
WRAPPED = 1
WRAPPED_RADIUS_REDUCED = 2
NO_WRAP_RADIUS_REDUCED = 3
WRAPPED_OPPOSITE_SENSE = 4

END_POINT_ON_AXIS = -1
COLLINEAR = -2
NOT_CONVERGED = -3
NO_JUNCTION = -4
ZERO_AXIS = -5
NON_FINITE_INPUT = -6
UNKNOWN_OBSTACLE = -7

STATUS_TEXT = {
    NO_WRAP: "straight: the obstacle is not touched",
    WRAPPED: "wrapped over the obstacle",
    WRAPPED_RADIUS_REDUCED: "wrapped with the radius reduced: an end point lies inside the obstacle",
    NO_WRAP_RADIUS_REDUCED: "straight, radius reduced for the test: an end point lies inside the obstacle",
    WRAPPED_OPPOSITE_SENSE: "stub: wrapped against the sign of R, no path in the prescribed sense exists",
    END_POINT_ON_AXIS: "an end point is on the obstacle axis (sphere: at the centre): no tangent exists",
    COLLINEAR: "sphere: end points and centre collinear, the wrapping plane is undefined",
    NOT_CONVERGED: "iteration did not converge (double cylinder: or its active flags alternate)",
    NO_JUNCTION: "stub: no smooth cylinder-to-sphere junction point found",
    ZERO_AXIS: "obstacle axis has zero length",
    NON_FINITE_INPUT: "an input is NaN or infinite",
    UNKNOWN_OBSTACLE: "obstacle type code is none of the OBSTACLE_* codes (malformed MuscleArrays)",
}


@njit(cache=True, error_model="numpy", forceinline=True)
def is_wrapped(status):
    """True for a valid result whose path touches the obstacle."""
    return status == WRAPPED or status == WRAPPED_RADIUS_REDUCED or status == WRAPPED_OPPOSITE_SENSE
