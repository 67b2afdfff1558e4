"""Exact gaps between convex primitives (boxes, cylinders, spheres) by GJK.

A ``Convex`` is a primitive placed in some frame: ``T`` (4x4) and its dimensions. ``gap(a,
b)`` is the Euclidean distance between the two solids, 0 when they touch or overlap: the
Gilbert-Johnson-Keerthi iteration on the Minkowski difference a - b, its simplex reduced
to the face nearest the origin at each step (every face of a tetrahedron at most is
tried). What the collision checker uses it for: the pairs that no configuration changes
(a held object against the gripper's rigid bodies), where the sphere model's over-cover
would find overlaps that the primitives do not have.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from euroc_description.poses import pose_to_matrix

GAP_TOLERANCE = 1e-7  # m: the iteration stops when its lower and upper bounds are this close
ITERATIONS = 200  # a bound; boxes converge in a few steps, curved surfaces in tens


@dataclass(frozen=True)
class Convex:
    """``kind`` box (``dims`` = full edges), cylinder along its z (radius, length) or
    sphere (radius), its centre placed by ``T``."""

    kind: str
    T: np.ndarray
    dims: tuple[float, ...]

    @classmethod
    def of_primitive(cls, p, T=None) -> Convex:
        """From a euroc_description.model.Primitive, placed by T @ p.origin."""
        M = p.origin if T is None else np.asarray(T) @ p.origin
        if p.type == "box":
            return cls("box", M, tuple(p.size))
        if p.type == "cylinder":
            return cls("cylinder", M, (p.radius, p.length))
        return cls("sphere", M, (p.radius,))

    @classmethod
    def of_shape(cls, s, T=None) -> Convex:
        """From a description Shape (box or cylinder), placed by T @ its pose."""
        M = pose_to_matrix(s.pose)
        if T is not None:
            M = np.asarray(T) @ M
        if s.type == "box":
            return cls("box", M, tuple(s.size))
        return cls("cylinder", M, (s.radius, s.length))

    def support(self, d: np.ndarray) -> np.ndarray:
        """The solid's farthest point along direction d."""
        R, t = self.T[:3, :3], self.T[:3, 3]
        u = R.T @ d
        if self.kind == "box":
            local = np.where(u >= 0.0, 0.5, -0.5) * np.asarray(self.dims)
        elif self.kind == "cylinder":
            r, length = self.dims
            n = math.hypot(u[0], u[1])
            xy = (r * u[0] / n, r * u[1] / n) if n > 0.0 else (0.0, 0.0)
            local = np.array([xy[0], xy[1], math.copysign(length / 2.0, u[2])])
        else:
            n = float(np.linalg.norm(u))
            local = u * (self.dims[0] / n) if n > 0.0 else np.zeros(3)
        return R @ local + t


def _bounding_radius(c: Convex) -> float:
    """Radius of a sphere about c's centre holding c."""
    if c.kind == "box":
        return 0.5 * math.sqrt(sum(d * d for d in c.dims))
    if c.kind == "cylinder":
        return math.hypot(c.dims[0], c.dims[1] / 2.0)
    return c.dims[0]


def _nearest_on_simplex(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The point of the hull of W (k <= 4 points) nearest the origin, and the smallest
    subset of W whose hull holds it (every face tried: k <= 4 keeps it to 15)."""
    best, best_idx = None, None
    for size in range(1, len(W) + 1):
        for idx in itertools.combinations(range(len(W)), size):
            P = W[list(idx)]
            if size == 1:
                v = P[0]
            else:
                A = P[1:] - P[0]
                G = A @ A.T
                if abs(np.linalg.det(G)) < 1e-18:
                    continue  # a degenerate face: its points lie on a smaller one
                mu = np.linalg.solve(G, -A @ P[0])
                if mu.min() < -1e-12 or mu.sum() > 1.0 + 1e-12:
                    continue  # the nearest point of its affine hull lies outside the face
                v = P[0] + mu @ A
            if best is None or v @ v < best @ best - 1e-18:
                best, best_idx = v, idx
    return best, W[list(best_idx)]


def gap(a: Convex, b: Convex, enough: float = math.inf) -> float:
    """Distance (m) between the solids a and b; 0 if they touch or overlap. A distance
    of at least ``enough`` may be answered by a lower bound of it that is >= enough."""
    v = a.T[:3, 3] - b.T[:3, 3]
    W = np.zeros((0, 3))
    for _ in range(ITERATIONS):
        if v @ v <= GAP_TOLERANCE**2:
            return 0.0
        w = a.support(-v) - b.support(v)
        # |v| bounds the distance from above, v.w / |v| from below
        n = math.sqrt(v @ v)
        if v @ v - v @ w <= GAP_TOLERANCE * n:
            return n
        if v @ w >= enough * n:
            return float(v @ w) / n
        if any(np.allclose(w, p, atol=1e-15) for p in W):
            return float(np.linalg.norm(v))
        v, W = _nearest_on_simplex(np.vstack([W, w]))
        if len(W) == 4:
            return 0.0  # the origin lies in the tetrahedron: the solids overlap
    return float(np.linalg.norm(v))


def tcp_rigid_bodies(model, tcp: str = "tcp") -> list[tuple[str, Convex]]:
    """(frame, primitive in the TCP frame) of every link joined to the TCP by fixed joints
    alone (the gripper body, the TCP cameras, the flange; not the fingers, which slide): a
    held object keeps its gaps to these in every configuration."""
    fixed = [j for j in model.joints.values() if j.type == "fixed"]
    rigid, grew = {tcp}, True
    while grew:
        grew = False
        for j in fixed:
            if (j.parent in rigid) != (j.child in rigid):
                rigid |= {j.parent, j.child}
                grew = True
    out = []
    for f in sorted(rigid):
        if model.links[f].primitives:
            T = model.transform(tcp, f)
            out += [(f, Convex.of_primitive(p, T)) for p in model.links[f].primitives]
    return out


def separation(a: Convex, b: Convex, d) -> float:
    """How far apart a and b lie along the unit direction d (from b towards a): a lower
    bound of their gap."""
    d = np.asarray(d, dtype=float)
    return float(d @ a.support(-d) - d @ b.support(d))


def held_rigid_gap(bodies, held: list[Convex], enough: float = math.inf) -> tuple[float, str]:
    """The smallest gap between the held shapes and the bodies of tcp_rigid_bodies (both
    in the TCP frame), and the frame it is to ((inf, "") without either). Gaps of at
    least ``enough`` may be left out or answered by a bound >= enough (see gap)."""
    best = (math.inf, "")
    for f, b in bodies:
        R, rb = b.T[:3, :3], _bounding_radius(b)
        for s in held:
            limit = min(best[0], enough)
            # cheap lower bounds first: the bounding spheres, the body's own axes
            if np.linalg.norm(s.T[:3, 3] - b.T[:3, 3]) - rb - _bounding_radius(s) >= limit:
                continue
            if any(separation(s, b, sg * R[:, k]) >= limit for k in range(3) for sg in (1, -1)):
                continue
            best = min(best, (gap(s, b, enough), f))
    return best
