"""An independent solver for the double cylinder's path over both cylinders, for tests.

The kernel (:mod:`glenosim.geometry.double_cylinder`) finds the path by the source's fixed-point iteration on the
bridge end H.  Here the unknown is the other bridge end, G = (angle, height) on U, and the path is found as the
root of two equations by Newton's method:

- the bridge leaves G along the tangent of U's helix from P (the unrolled P -> G is a straight line), and that
  line must touch V on the side of V's turning sense: its signed distance from V's axis, measured in V's cross
  section, equals ``s2 * r2``;
- at the touching point H the bridge's pitch (axial over in-plane component) equals the pitch of V's helix from H
  to S.

Arcs are measured in each cylinder's turning sense from the tangent points of the fixed ends (Q1 from P, T2 from
S), V's in [-90, 270) deg.  Radii: |R| reduced to the fixed end's distance from the axis where that is smaller.
Plain numpy; thorax frame, m.
"""

import math

import numpy as np


def _basis(z):
    z = z / np.linalg.norm(z)
    t = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e = t - (t @ z) * z
    e /= np.linalg.norm(e)
    return z, e, np.cross(z, e)


def _cylindrical(X, C, frame):
    z, e, f = frame
    v = X - C
    return v @ z, math.hypot(v @ e, v @ f), math.atan2(v @ f, v @ e)


class Bitangent:
    """The path P -> U -> bridge -> V -> S with the turning senses ``s1``, ``s2`` (+1 counter-clockwise about the
    axis).  :meth:`solve` returns ``None`` where Newton's method does not converge or the path is not over both
    cylinders (an arc below zero, or H behind G)."""

    def __init__(self, P, S, C1, z1, R1, C2, z2, R2, s1, s2):
        self.P, self.S, self.C1, self.C2 = (np.asarray(x, float) for x in (P, S, C1, C2))
        self.frame1, self.frame2 = _basis(np.asarray(z1, float)), _basis(np.asarray(z2, float))
        self.s1, self.s2 = s1, s2
        self.hP, rhoP, angP = _cylindrical(self.P, self.C1, self.frame1)
        self.hS, rhoS, angS = _cylindrical(self.S, self.C2, self.frame2)
        self.r1, self.r2 = min(abs(R1), rhoP), min(abs(R2), rhoS)
        self.a1 = math.sqrt(max(rhoP**2 - self.r1**2, 0.0))
        self.c2 = math.sqrt(max(rhoS**2 - self.r2**2, 0.0))
        self.angle_Q1 = angP + s1 * math.acos(min(self.r1 / rhoP, 1.0))
        self.angle_T2 = angS - s2 * math.acos(min(self.r2 / rhoS, 1.0))

    def _path(self, angle, height):
        z1, e1, f1 = self.frame1
        z2, e2, f2 = self.frame2
        radial = math.cos(angle) * e1 + math.sin(angle) * f1
        G = self.C1 + self.r1 * radial + height * z1
        arc1 = self.s1 * (angle - self.angle_Q1)
        d = self.s1 * np.cross(z1, radial) + (height - self.hP) / (self.a1 + self.r1 * arc1) * z1
        d /= np.linalg.norm(d)
        g = G - self.C2
        g_plane = g - (g @ z2) * z2
        d_plane = d - (d @ z2) * z2
        n = np.linalg.norm(d_plane)
        touch = (np.cross(g_plane, d_plane) @ z2) / n - self.s2 * self.r2
        bridge = -(g_plane @ d_plane) / n**2
        H = G + bridge * d
        hH, _, angH = _cylindrical(H, self.C2, self.frame2)
        arc2 = (self.s2 * (self.angle_T2 - angH) + 0.5 * math.pi) % (2 * math.pi) - 0.5 * math.pi
        pitch = (d @ z2) / n - (self.hS - hH) / (self.c2 + self.r2 * arc2)
        length = (math.hypot(self.a1 + self.r1 * arc1, height - self.hP) + bridge
                  + math.hypot(self.c2 + self.r2 * arc2, self.hS - hH))
        return np.array([touch, pitch * self.r2]), length, arc1, arc2, bridge, G, H

    def solve(self, angle, height, max_steps=60):
        """Newton from G = (angle about U's axis in its frame, height along it); ``(length, G, H)`` or None."""
        x = np.array([angle, height])
        for _ in range(max_steps):
            F = self._path(*x)[0]
            J = np.empty((2, 2))
            for k, step in enumerate((1e-7, 1e-7 * self.r1)):
                dx = np.zeros(2)
                dx[k] = step
                J[:, k] = (self._path(*(x + dx))[0] - F) / step
            delta = -np.linalg.solve(J, F)
            delta /= max(1.0, abs(delta[0]) / 0.3, abs(delta[1]) / 0.03)  # at most 0.3 rad, 30 mm a step
            scale = 1.0
            while np.abs(self._path(*(x + scale * delta))[0]).sum() >= np.abs(F).sum() and scale > 1e-3:
                scale *= 0.5
            x = x + scale * delta
            if abs(scale * delta[0]) * self.r1 + abs(scale * delta[1]) < 1e-13:
                F, length, arc1, arc2, bridge, G, H = self._path(*x)
                if np.abs(F).sum() > 1e-9 or arc1 < 0 or arc2 < 0 or bridge <= 0:
                    return None
                return length, G, H
        return None

    def start(self):
        """A first guess: G where U alone would release the straight line P -> S (or at Q1 if it would not wrap)."""
        hS1, rhoS1, angS1 = _cylindrical(self.S, self.C1, self.frame1)
        rhoS1 = max(rhoS1, self.r1)
        arc = (self.s1 * (angS1 - self.angle_Q1) - math.acos(self.r1 / rhoS1)) % (2 * math.pi)
        arc = min(max(arc, 0.05), math.pi)
        c = math.sqrt(rhoS1**2 - self.r1**2)
        height = self.hP + (hS1 - self.hP) * (self.a1 + self.r1 * arc) / (self.a1 + self.r1 * arc + c)
        return self.angle_Q1 + self.s1 * arc, height
