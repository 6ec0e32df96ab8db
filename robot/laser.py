"""A SICK LMS-200 laser ranger: a vectorised numpy ray caster and the skills' stimuli.

The caster works on the world's static geometry (segments of radius 0, circles, convex
polygons) with the same formulas as Chipmunk's segment queries, so that its ranges equal
``space.segment_query_first`` to rounding (the tests check 1e-9 on random poses).  One scan
of 181 beams is a few array operations over the beams times the segments that can be seen
(segments behind the laser or out of range are culled first; only the faces of a polygon
that face the laser are kept).

The stimuli:

- hallway skill: minimum range over the right half of the scan (beams -90 deg .. -0.5 deg),
  over the left half (0.5 deg .. 90 deg), the centre-most beam (0 deg) and the heading
  relative to the corridor's axis (rad, counter-clockwise positive);
- orbit skills: the distance from the robot's centre to the obstacle's boundary and the
  heading relative to the boundary's direction of travel at the nearest point (rad, 0 when
  the robot moves along the boundary in the task's direction, positive when it is turned
  counter-clockwise of it).  They are computed from the pose and the obstacle's shape (a
  map-based perception): the 180-degree laser does not see an obstacle beside or behind
  the robot, and a stimulus must be defined at every pose.

All stimuli are clipped to their variable's range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rulebase.sets import Variable
from rulebase.types import FloatArray

from .world import World

__all__ = [
    "HALLWAY_STIMULI",
    "ORBIT_STIMULI",
    "LaserSpec",
    "RayCaster",
    "hallway_stimuli",
    "orbit_stimuli",
    "wrap_angle",
]

_PI = math.pi

HALLWAY_STIMULI: tuple[Variable, ...] = (
    Variable(
        "right_wall",
        0.0,
        8.0,
        "m",
        (("near", 0.3), ("medium", 0.8), ("far", 2.0)),
        "the minimum laser range on the right",
    ),
    Variable(
        "left_wall",
        0.0,
        8.0,
        "m",
        (("near", 0.3), ("medium", 0.8), ("far", 2.0)),
        "the minimum laser range on the left",
    ),
    Variable(
        "centre",
        0.0,
        8.0,
        "m",
        (("near", 0.6), ("medium", 2.0), ("far", 6.0)),
        "the laser range straight ahead",
    ),
    Variable(
        "heading",
        -_PI,
        _PI,
        "rad",
        (
            ("right", -0.5 * _PI),
            ("slightly-right", -0.35),
            ("straight", 0.0),
            ("slightly-left", 0.35),
            ("left", 0.5 * _PI),
        ),
        "the orientation relative to the hallway",
    ),
)

ORBIT_STIMULI: tuple[Variable, ...] = (
    Variable(
        "obstacle_distance",
        0.0,
        8.0,
        "m",
        (("near", 0.4), ("medium", 0.8), ("far", 1.5)),
        "the distance to the obstacle",
    ),
    Variable(
        "obstacle_heading",
        -_PI,
        _PI,
        "rad",
        (
            ("toward", -0.5 * _PI),
            ("slightly-toward", -0.3),
            ("along", 0.0),
            ("slightly-away", 0.3),
            ("away", 0.5 * _PI),
        ),
        "the orientation relative to the obstacle's edge",
    ),
)


def wrap_angle(a: float) -> float:
    """``a`` wrapped into ``[-pi, pi)``."""
    return (a + _PI) % (2.0 * _PI) - _PI


@dataclass(frozen=True, slots=True)
class LaserSpec:
    """The laser ranger.

    Parameters
    ----------
    n_beams : int
        Beams, evenly spread over ``fov`` (181 for the LMS-200 at 1 degree).
    fov : float
        Field of view (rad), centred on the robot's heading.
    max_range : float
        Range of a beam that hits nothing (m).
    noise_sigma : float
        Standard deviation of the Gaussian range noise (m); beams that hit nothing read
        ``max_range`` exactly.
    mount_x : float
        The laser's position ahead of the robot's centre (m).
    """

    n_beams: int = 181
    fov: float = _PI
    max_range: float = 8.0
    noise_sigma: float = 0.005
    mount_x: float = 0.1

    def __post_init__(self) -> None:
        if (
            isinstance(self.n_beams, bool)
            or not isinstance(self.n_beams, int)
            or self.n_beams < 3
            or self.n_beams % 2 == 0
        ):
            raise ValueError(
                f"LaserSpec n_beams: expected an odd int >= 3, but got {self.n_beams!r}"
            )
        if not 0.0 < self.fov <= 2.0 * _PI:
            raise ValueError(f"LaserSpec fov: expected 0 < fov <= 2 pi, but got {self.fov!r}")
        if not self.max_range > 0.0 or not self.noise_sigma >= 0.0:
            raise ValueError(
                f"LaserSpec: expected max_range > 0 and noise_sigma >= 0, but got "
                f"{self.max_range!r} and {self.noise_sigma!r}"
            )

    def beam_angles(self) -> FloatArray:
        """Beam angles relative to the heading (rad), shape (n_beams,), right to left."""
        return -0.5 * self.fov + self.fov * np.arange(self.n_beams) / (self.n_beams - 1)


class RayCaster:
    """Casts a scan over a world's static geometry.

    Parameters
    ----------
    world : World
    spec : LaserSpec

    Examples
    --------
    >>> from robot.world import hallway_world
    >>> rc = RayCaster(hallway_world())
    >>> r = rc.cast(1.0, 0.0, 0.0)          # at the hallway's start, facing along it
    >>> float(r[0]), float(r[180])           # the right and left walls, 1 m away
    (1.0, 1.0)
    """

    def __init__(self, world: World, spec: LaserSpec | None = None) -> None:
        self.world = world
        self.spec = spec or LaserSpec()
        self._rel = self.spec.beam_angles()
        segs = [world.segment_array()]
        self._n_walls = segs[0].shape[0]
        for i in range(len(world.polygons)):
            segs.append(world.polygon_edges(i))
        s = np.vstack(segs) if segs else np.empty((0, 4))
        self._seg = np.ascontiguousarray(s)
        dx, dy = s[:, 2] - s[:, 0], s[:, 3] - s[:, 1]
        norm = np.hypot(dx, dy)
        # Chipmunk's segment normal: rperp(normalize(b - a)) = (dy, -dx) / |b - a|
        self._nx, self._ny = dy / norm, -dx / norm
        self._is_face = np.zeros(s.shape[0], dtype=bool)
        self._is_face[self._n_walls :] = True  # polygon edges: CCW, so (nx, ny) points outward
        c = np.array(world.circles, dtype=np.float64).reshape(-1, 3)
        self._circles = c
        self._cos = np.cos(self._rel)
        self._sin = np.sin(self._rel)
        self._cull_behind = 0.5 * self.spec.fov <= 0.5 * _PI + 1e-12

    @property
    def n_beams(self) -> int:
        return self.spec.n_beams

    def origin(self, x: float, y: float, theta: float) -> tuple[float, float]:
        """The laser's position for the robot pose ``(x, y, theta)``."""
        m = self.spec.mount_x
        return x + m * math.cos(theta), y + m * math.sin(theta)

    def cast(self, x: float, y: float, theta: float) -> FloatArray:
        """Noise-free ranges for the robot pose ``(x, y, theta)``, shape (n_beams,).

        The beams start at the laser's mount point (``mount_x`` ahead of the centre).
        """
        ox, oy = self.origin(x, y, theta)
        return self.cast_from(ox, oy, theta)

    def cast_from(self, ox: float, oy: float, theta: float) -> FloatArray:
        """Noise-free ranges from the point ``(ox, oy)`` with beams around ``theta``."""
        R = self.spec.max_range
        hx, hy = math.cos(theta), math.sin(theta)
        # beam directions by rotating the precomputed relative ones
        D = np.empty((2, self._rel.shape[0]))
        np.multiply(self._cos, hx, out=D[0])
        D[0] -= self._sin * hy
        np.multiply(self._sin, hx, out=D[1])
        D[1] += self._cos * hy
        # Chipmunk queries from a to b = a + R u; keep its delta exactly
        D *= R
        D[0] += ox
        D[0] -= ox
        D[1] += oy
        D[1] -= oy
        best = np.ones(D.shape[1])
        rel = self._seg - (ox, oy, ox, oy)  # (n, 4): a - o, b - o
        fl = rel.reshape(-1, 2) @ np.array([[hx, -hy], [hy, hx]])  # forward, lateral
        fa, la, fb, lb = fl[0::2, 0], fl[0::2, 1], fl[1::2, 0], fl[1::2, 1]
        d = rel[:, 0] * self._nx + rel[:, 1] * self._ny
        far = R
        drop = ((fa > far) & (fb > far)) | ((la > far) & (lb > far)) | ((la < -far) & (lb < -far))
        if self._cull_behind:
            drop |= (fa < -1e-9) & (fb < -1e-9)
        drop |= self._is_face & (d >= 0.0)  # polygon faces turned away
        idx = np.flatnonzero(~drop)
        n = idx.size
        if n:
            r = rel[idx]
            M = np.empty((3 * n, 2))
            M[:n, 0] = self._nx[idx]
            M[:n, 1] = self._ny[idx]
            M[n : 2 * n, 0] = r[:, 1]
            M[n : 2 * n, 1] = -r[:, 0]
            M[2 * n :, 0] = r[:, 3]
            M[2 * n :, 1] = -r[:, 2]
            P = M @ D  # rows: delta.n, cross(delta, a-o), cross(delta, b-o)
            dn = P[:n]
            side = P[n : 2 * n] * P[2 * n :]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = d[idx, None] / dn
            ok = side <= 0.0
            ok &= t > 0.0
            ok &= t < 1.0
            np.minimum(best, np.where(ok, t, 1.0).min(axis=0), out=best)
        if self._circles.shape[0]:
            dxr, dyr = D[0], D[1]
            qa = dxr * dxr + dyr * dyr  # = |da|^2 - 2 da.db + |db|^2 up to rounding
            for cx, cy, rad in self._circles:
                dax, day = ox - cx, oy - cy
                aa = dax * dax + day * day
                if math.sqrt(aa) - rad >= R:
                    continue
                qb = dax * dxr + day * dyr  # = da.db - |da|^2
                det = qb * qb - qa * (aa - rad * rad)
                t = (-qb - np.sqrt(np.maximum(det, 0.0))) / qa
                ok = det >= 0.0
                ok &= t >= 0.0
                ok &= t <= 1.0
                np.minimum(best, np.where(ok, t, 1.0), out=best)
        best *= R
        return best

    def scan(self, x: float, y: float, theta: float, rng: np.random.Generator) -> FloatArray:
        """A noisy scan: :meth:`cast` plus seeded Gaussian noise, clipped to ``[0, max_range]``.

        Beams that hit nothing read ``max_range`` exactly.
        """
        r = self.cast(x, y, theta)
        sigma = self.spec.noise_sigma
        if sigma > 0.0:
            noise = rng.normal(0.0, sigma, r.shape[0])
            hit = r < self.spec.max_range
            r = np.where(hit, np.clip(r + noise, 0.0, self.spec.max_range), r)
        return r

    def hit_points(self, x: float, y: float, theta: float, ranges: FloatArray) -> FloatArray:
        """World coordinates of the beams' end points, shape (n_beams, 2)."""
        ox, oy = self.origin(x, y, theta)
        ang = self._rel + theta
        return np.column_stack([ox + ranges * np.cos(ang), oy + ranges * np.sin(ang)])


def hallway_stimuli(
    ranges: FloatArray, theta: float, axis: float = 0.0, max_range: float = 8.0
) -> FloatArray:
    """The hallway skill's stimuli from one scan, shape (4,).

    Parameters
    ----------
    ranges : ndarray of shape (n_beams,)
        A scan, right to left.
    theta : float
        The robot's heading (rad).
    axis : float
        Direction of the corridor (rad).
    max_range : float
        Upper clip of the ranges.

    Returns
    -------
    ndarray of shape (4,)
        ``right_wall, left_wall, centre, heading`` in m, m, m, rad.
    """
    n = ranges.shape[0]
    mid = n // 2
    out = np.empty(4)
    out[0] = ranges[:mid].min()
    out[1] = ranges[mid + 1 :].min()
    out[2] = ranges[mid]
    np.clip(out[:3], 0.0, max_range, out=out[:3])
    out[3] = wrap_angle(theta - axis)
    return out


def orbit_stimuli(
    world: World, x: float, y: float, theta: float, clockwise: bool = True, max_range: float = 8.0
) -> FloatArray:
    """The orbit skills' stimuli, shape (2,): ``obstacle_distance`` (m), ``obstacle_heading`` (rad).

    The distance is from the robot's centre to the target's boundary.  The heading is the
    robot's heading minus the boundary's direction of travel at the nearest point
    (clockwise travel keeps the obstacle on the robot's right).
    """
    dist, tangent = world.target_distance(x, y)
    if clockwise:
        tangent += _PI
    return np.array([min(max(dist, 0.0), max_range), wrap_angle(theta - tangent)])
