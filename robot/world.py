"""The four worlds of the paper's experiments, built from parameters (metres, radians).

A :class:`World` is an immutable description of static geometry: wall segments (radius 0),
round obstacles and convex polygons (the ellipse), plus what the task needs to judge a run
(the hallway's shape, or the obstacle to travel around).  :func:`build_space` turns it into
a pymunk space; pymunk is imported only there, so the geometry (and the ray caster on it)
loads without it.

Coordinates: the hallway runs along +x from ``x = 0``, centred on ``y = 0``, and ends in a
right turn (its last leg runs along -y).  Orbit worlds have the obstacle's centre at the
origin inside a square arena.

Examples
--------
>>> w = hallway_world()
>>> w.hallway.length, w.hallway.width
(20.0, 2.0)
>>> small = ellipse_world(scale=0.6)          # the paper's "smaller ellipse" is one call
>>> round(small.polygons[0][0][0], 3)
1.2
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rulebase.types import FloatArray, clip
from rulebase.validation import as_finite_float

__all__ = [
    "DEFAULT_DOORS",
    "HEADING_AXES",
    "WALL_TYPE",
    "HallwaySpec",
    "World",
    "build_space",
    "circle_world",
    "ellipse_world",
    "hallway_obstacle_world",
    "hallway_world",
    "make_world",
]

WALL_TYPE = 2  # pymunk collision_type of all static geometry
# (side, centre x, width, depth): door recesses of a real building's corridor
DEFAULT_DOORS: tuple[tuple[str, float, float, float], ...] = (
    ("left", 4.0, 0.9, 0.25),
    ("right", 7.5, 0.9, 0.25),
    ("left", 11.0, 0.9, 0.25),
    ("right", 14.5, 0.9, 0.25),
)

Segment = tuple[float, float, float, float]


#: What a hallway task's ``heading`` stimulus may be relative to
#: (:attr:`robot.envs.HallwayPassEnv.heading_axis`): the corridor everywhere, or the part of
#: the hallway the robot is in (:meth:`HallwaySpec.segment_axis`).
HEADING_AXES: tuple[str, ...] = ("first_leg", "segment")


@dataclass(frozen=True, slots=True)
class HallwaySpec:
    """The hallway's shape: a corridor along +x that ends in a right turn, or open.

    Parameters
    ----------
    length : float
        Length of the straight part (m), from the back wall to the end wall.
    width : float
        Width of the corridor and of the turn leg (m).
    turn_length : float
        Length of the leg after the right turn (m), along -y from the corridor's right wall.
        0: no turn; the corridor is open at its far end (:attr:`straight`).
    finish_depth : float
        The task is passed when the robot's centre is this far (m) into the turn leg (a
        straight hallway: when it is this far from the open end, ``x >= length -
        finish_depth``, so that its laser still sees both walls).
    """

    length: float = 20.0
    width: float = 2.0
    turn_length: float = 4.0
    finish_depth: float = 1.5

    @property
    def straight(self) -> bool:
        """True for a hallway without the right turn, open at its far end."""
        return self.turn_length == 0.0

    def progress(self, x: float, y: float) -> float:
        """Rough distance travelled along the corridor (m): ``x`` up to the turn, then depth."""
        if self.straight:
            return min(x, self.length)
        p = min(x, self.length - 0.5 * self.width)
        if x >= self.length - self.width:
            p += max(0.0, -y)
        return p

    def passed(self, x: float, y: float) -> bool:
        """True once the centre ``(x, y)`` is ``finish_depth`` into the turn leg (or out of
        ``finish_depth`` from the open end of a straight hallway)."""
        if self.straight:
            return x >= self.length - self.finish_depth
        return x > self.length - self.width and y < -0.5 * self.width - self.finish_depth

    def segment_axis(self, x: Any, y: Any) -> FloatArray:
        """The direction (rad) of the part of the hallway each centre ``(x, y)`` is in: 0 in
        the corridor (its end's square included), -pi/2 once past the corridor's right wall
        into the turn leg (``y < -width / 2`` there)."""
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        if self.straight:
            return np.zeros(np.broadcast(x, y).shape)
        leg = (x > self.length - self.width) & (y < -0.5 * self.width)
        return np.where(leg, -0.5 * math.pi, 0.0)

    def inside(self, x: float, y: float) -> bool:
        """True if ``(x, y)`` lies in the corridor or the turn leg (door recesses excluded)."""
        half = 0.5 * self.width
        if self.straight:
            return 0.0 <= x and -half <= y <= half
        in_main = 0.0 <= x <= self.length and -half <= y <= half
        in_leg = (
            self.length - self.width <= x <= self.length and -half - self.turn_length <= y <= half
        )
        return in_main or in_leg


@dataclass(frozen=True, slots=True)
class World:
    """Static geometry of one task.

    Parameters
    ----------
    name : str
        ``"hallway"``, ``"circle"``, ``"ellipse"`` or ``"hallway_obstacle"`` (or your own).
    segments : tuple of (x1, y1, x2, y2)
        Walls, radius 0.
    circles : tuple of (cx, cy, r)
        Round obstacles.
    polygons : tuple of tuple of (x, y)
        Convex polygons, vertices counter-clockwise.
    bounds : (xmin, ymin, xmax, ymax)
        The drawing area.
    hallway : HallwaySpec or None
        Set for hallway tasks.
    target : ("circle" | "polygon", index) or None
        The obstacle whose distance and relative heading the orbit stimuli measure.
    """

    name: str
    segments: tuple[Segment, ...]
    circles: tuple[tuple[float, float, float], ...] = ()
    polygons: tuple[tuple[tuple[float, float], ...], ...] = ()
    bounds: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 1.0)
    hallway: HallwaySpec | None = None
    target: tuple[str, int] | None = None
    _edges: tuple[FloatArray, ...] = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        edges = []
        for verts in self.polygons:
            v = np.array(verts, dtype=np.float64).reshape(-1, 2)
            e = np.hstack([v, np.roll(v, -1, axis=0)])
            e.setflags(write=False)
            edges.append(e)
        object.__setattr__(self, "_edges", tuple(edges))

    # ------------------------------------------------------------------ arrays
    def segment_array(self) -> FloatArray:
        """Walls as an array of shape (n_segments, 4): ``x1, y1, x2, y2``."""
        return np.array(self.segments, dtype=np.float64).reshape(-1, 4)

    def polygon_edges(self, index: int) -> FloatArray:
        """Edges of polygon ``index`` as (n_vertices, 4), counter-clockwise (read-only)."""
        return self._edges[index]

    # ------------------------------------------------------------------ target
    def target_centre(self) -> tuple[float, float]:
        """Centre of the target obstacle (circle centre or polygon centroid of vertices)."""
        kind, i = self._target()
        if kind == "circle":
            cx, cy, _ = self.circles[i]
            return cx, cy
        v = np.array(self.polygons[i])
        return float(v[:, 0].mean()), float(v[:, 1].mean())

    def _target(self) -> tuple[str, int]:
        if self.target is None:
            raise ValueError(f"World {self.name!r}: expected a target obstacle, but it has none")
        return self.target

    def target_distance(self, x: float, y: float) -> tuple[float, float]:
        """Distance from ``(x, y)`` to the target's boundary and the boundary's direction there.

        Returns
        -------
        distance : float
            Metres from the point to the nearest boundary point (negative inside).
        tangent : float
            Angle (rad) of the boundary's counter-clockwise tangent at the nearest point.
        """
        kind, i = self._target()
        if kind == "circle":
            cx, cy, r = self.circles[i]
            dx, dy = x - cx, y - cy
            rho = math.hypot(dx, dy)
            return rho - r, math.atan2(dy, dx) + 0.5 * math.pi
        e = self.polygon_edges(i)
        ax, ay, bx, by = e[:, 0], e[:, 1], e[:, 2], e[:, 3]
        ex, ey = bx - ax, by - ay
        t = clip(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
        px, py = ax + t * ex, ay + t * ey
        d2 = (x - px) ** 2 + (y - py) ** 2
        k = int(np.argmin(d2))
        dist = math.sqrt(float(d2[k]))
        # outside a CCW convex polygon <=> on the right of no edge
        cross = ex * (y - ay) - ey * (x - ax)
        if bool(np.all(cross >= 0.0)):
            dist = -dist
        if 0.0 < t[k] < 1.0 or dist <= 0.0:
            tangent = math.atan2(float(ey[k]), float(ex[k]))
        else:  # nearest point is a vertex: tangent perpendicular to the vertex direction
            tangent = math.atan2(y - float(py[k]), x - float(px[k])) + 0.5 * math.pi
        return dist, tangent

    def target_distance_many(self, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`target_distance` of many points, two arrays of shape (n,).

        Element ``i`` equals ``target_distance(x[i], y[i])`` bit for bit: a polygon's edge
        arithmetic is the same element by element, done for all points at once, and the
        square roots and angles are the same scalar ``math`` calls.
        """
        xs = np.asarray(x, dtype=np.float64).reshape(-1)
        ys = np.asarray(y, dtype=np.float64).reshape(-1)
        kind, i = self._target()
        n = xs.shape[0]
        dist, tangent = np.empty(n), np.empty(n)
        if kind == "circle" or n == 0:
            for j, (xj, yj) in enumerate(zip(xs.tolist(), ys.tolist(), strict=True)):
                dist[j], tangent[j] = self.target_distance(xj, yj)
            return dist, tangent
        e = self.polygon_edges(i)
        ax, ay, bx, by = e[:, 0], e[:, 1], e[:, 2], e[:, 3]
        ex, ey = bx - ax, by - ay
        X, Y = xs[:, None], ys[:, None]
        t = clip(((X - ax) * ex + (Y - ay) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
        px, py = ax + t * ex, ay + t * ey
        d2 = (X - px) ** 2 + (Y - py) ** 2
        k = np.argmin(d2, axis=1)
        rows = np.arange(n)
        cross = ex * (Y - ay) - ey * (X - ax)
        inside = np.all(cross >= 0.0, axis=1).tolist()
        d2k, tk = d2[rows, k].tolist(), t[rows, k].tolist()
        pxk, pyk = px[rows, k].tolist(), py[rows, k].tolist()
        exk, eyk = ex[k].tolist(), ey[k].tolist()
        for j, (xj, yj) in enumerate(zip(xs.tolist(), ys.tolist(), strict=True)):
            dj = math.sqrt(d2k[j])
            if inside[j]:
                dj = -dj
            dist[j] = dj
            if 0.0 < tk[j] < 1.0 or dj <= 0.0:
                tangent[j] = math.atan2(eyk[j], exk[j])
            else:
                tangent[j] = math.atan2(yj - pyk[j], xj - pxk[j]) + 0.5 * math.pi
        return dist, tangent

    # ------------------------------------------------------------------ sampling
    def is_free(self, x: float, y: float) -> bool:
        """True if the point lies in free space (inside the walls, outside obstacles)."""
        for cx, cy, r in self.circles:
            if math.hypot(x - cx, y - cy) <= r:
                return False
        for i in range(len(self.polygons)):
            e = self.polygon_edges(i)
            cross = (e[:, 2] - e[:, 0]) * (y - e[:, 1]) - (e[:, 3] - e[:, 1]) * (x - e[:, 0])
            if bool(np.all(cross >= 0.0)):
                return False
        if self.hallway is not None:
            return self.hallway.inside(x, y)
        xmin, ymin, xmax, ymax = self.bounds
        return xmin < x < xmax and ymin < y < ymax

    def sample_free_poses(
        self, n: int, rng: np.random.Generator, margin: float = 0.01
    ) -> FloatArray:
        """``n`` random poses ``(x, y, theta)`` in free space, shape (n, 3)."""
        xmin, ymin, xmax, ymax = self.bounds
        out = np.empty((n, 3))
        k = 0
        while k < n:
            x = rng.uniform(xmin + margin, xmax - margin)
            y = rng.uniform(ymin + margin, ymax - margin)
            if self.is_free(x, y):
                out[k] = (x, y, rng.uniform(-math.pi, math.pi))
                k += 1
        return out


# ---------------------------------------------------------------------- builders
def _pos(value: Any, what: str) -> float:
    v = as_finite_float(value, what)
    if v <= 0.0:
        raise ValueError(f"{what}: expected a number > 0, but got {v!r}")
    return v


def _wall_with_doors(
    x0: float, x1: float, y: float, outward: float, doors: list[tuple[float, float, float]]
) -> list[Segment]:
    """A wall along x at height ``y`` with rectangular recesses toward ``outward`` (+1/-1)."""
    segs: list[Segment] = []
    x = x0
    for xc, w, d in sorted(doors):
        a, b = xc - 0.5 * w, xc + 0.5 * w
        if not x0 < a < b < x1 or a < x:
            raise ValueError(
                f"door at x={xc!r} (width {w!r}): expected it inside the wall from {x0!r} to "
                f"{x1!r} and clear of the previous door, but it is not"
            )
        yd = y + outward * d
        segs += [(x, y, a, y), (a, y, a, yd), (a, yd, b, yd), (b, yd, b, y)]
        x = b
    segs.append((x, y, x1, y))
    return segs


def hallway_world(
    length: float = 20.0,
    width: float = 2.0,
    turn_length: float = 4.0,
    finish_depth: float = 1.5,
    doors: tuple[tuple[str, float, float, float], ...] = DEFAULT_DOORS,
    obstacle: tuple[float, float, float] | None = None,
    name: str = "hallway",
) -> World:
    """A corridor along +x ending in a right turn (or open: ``turn_length=0``), with door recesses.

    Parameters
    ----------
    length, width, turn_length, finish_depth : float
        See :class:`HallwaySpec` (m).
    doors : tuple of (side, x, width, depth)
        Recesses in the ``"left"`` (+y) or ``"right"`` (-y) wall, centred at ``x``.
    obstacle : (x, y, radius) or None
        A round obstacle in the corridor; it becomes the world's target.
    name : str
        The world's name.

    Returns
    -------
    World
    """
    L = _pos(length, "hallway length")
    W = _pos(width, "hallway width")
    T = as_finite_float(turn_length, "hallway turn_length")
    if T < 0.0:
        raise ValueError(f"hallway turn_length: expected a number >= 0, but got {T!r}")
    F = _pos(finish_depth, "hallway finish_depth")
    if L <= 2 * W:
        raise ValueError(f"hallway length: expected more than twice the width {W!r}, but got {L!r}")
    if T and F >= T:
        raise ValueError(
            f"hallway finish_depth: expected less than turn_length {T!r}, but got {F!r}"
        )
    h = 0.5 * W
    left, right = [], []
    for side, xc, dw, dd in doors:
        if side not in ("left", "right"):
            raise ValueError(f"door side: expected 'left' or 'right', but got {side!r}")
        item = (as_finite_float(xc, "door x"), _pos(dw, "door width"), _pos(dd, "door depth"))
        (left if side == "left" else right).append(item)
    segs: list[Segment] = [(0.0, -h, 0.0, h)]  # back wall
    segs += _wall_with_doors(0.0, L, h, +1.0, left)  # left wall
    if T == 0.0:  # straight, open at the far end
        segs += _wall_with_doors(0.0, L, -h, -1.0, right)
    else:
        segs += _wall_with_doors(0.0, L - W, -h, -1.0, right)  # right wall, to the corner
        segs += [
            (L, h, L, -h - T),  # end (outer) wall
            (L - W, -h, L - W, -h - T),  # inner wall of the turn leg
            (L - W, -h - T, L, -h - T),
        ]  # bottom of the leg
    circles: tuple[tuple[float, float, float], ...] = ()
    target = None
    if obstacle is not None:
        ox, oy, r = (as_finite_float(v, "obstacle") for v in obstacle)
        circles = ((ox, oy, _pos(r, "obstacle radius")),)
        target = ("circle", 0)
    depth = max([d for *_, d in doors] + [0.0])
    return World(
        name=name,
        segments=tuple(segs),
        circles=circles,
        bounds=(0.0, -h - T, L, h + depth),
        hallway=HallwaySpec(L, W, T, F),
        target=target,
    )


def hallway_obstacle_world(
    obstacle_x: float = 10.0, obstacle_y: float = 0.0, obstacle_radius: float = 0.45, **hallway: Any
) -> World:
    """The hallway with a round obstacle on its centre line (experiment 3).

    With the default radius the gaps beside the obstacle are 0.55 m for a 0.381 m robot:
    passable, but the plain hallway behaviour, which drifts across the centre line, runs
    into it.
    """
    hallway.setdefault("name", "hallway_obstacle")
    return hallway_world(obstacle=(obstacle_x, obstacle_y, obstacle_radius), **hallway)


def _arena(half_x: float, half_y: float) -> tuple[Segment, ...]:
    return (
        (-half_x, -half_y, half_x, -half_y),
        (half_x, -half_y, half_x, half_y),
        (half_x, half_y, -half_x, half_y),
        (-half_x, half_y, -half_x, -half_y),
    )


def circle_world(
    radius: float = 1.0, scale: float = 1.0, arena: float = 4.0, name: str = "circle"
) -> World:
    """A round obstacle of ``radius * scale`` at the origin in a square arena.

    ``arena`` is the clearance (m) from the obstacle to the arena walls.
    """
    r = _pos(radius, "circle radius") * _pos(scale, "scale")
    half = r + _pos(arena, "arena clearance")
    return World(
        name=name,
        segments=_arena(half, half),
        circles=((0.0, 0.0, r),),
        bounds=(-half, -half, half, half),
        target=("circle", 0),
    )


def ellipse_world(
    a: float = 2.0,
    b: float = 1.0,
    scale: float = 1.0,
    n_vertices: int = 64,
    arena: float = 4.0,
    name: str = "ellipse",
) -> World:
    """An elliptic obstacle (semi-axes ``a, b`` times ``scale``) as a convex polygon.

    The ``n_vertices`` lie on the ellipse, counter-clockwise from ``(a, 0)``.
    """
    s = _pos(scale, "scale")
    A, B = _pos(a, "ellipse a") * s, _pos(b, "ellipse b") * s
    if isinstance(n_vertices, bool) or not isinstance(n_vertices, int) or n_vertices < 8:
        raise ValueError(f"ellipse n_vertices: expected an int >= 8, but got {n_vertices!r}")
    phi = 2.0 * np.pi * np.arange(n_vertices) / n_vertices
    verts = tuple((float(A * math.cos(p)), float(B * math.sin(p))) for p in phi)
    hx, hy = A + _pos(arena, "arena clearance"), B + arena
    return World(
        name=name,
        segments=_arena(hx, hy),
        polygons=(verts,),
        bounds=(-hx, -hy, hx, hy),
        target=("polygon", 0),
    )


_BUILDERS = {
    "hallway": hallway_world,
    "hallway_obstacle": hallway_obstacle_world,
    "circle": circle_world,
    "ellipse": ellipse_world,
}


def make_world(name: str, **params: Any) -> World:
    """Build a named world: ``hallway``, ``hallway_obstacle``, ``circle`` or ``ellipse``."""
    try:
        builder = _BUILDERS[name.replace("-", "_")]
    except (KeyError, AttributeError):
        raise ValueError(f"world: expected one of {sorted(_BUILDERS)}, but got {name!r}") from None
    return builder(**params)


def build_space(world: World) -> Any:
    """A pymunk ``Space`` holding the world's static geometry.

    ``collision_slop`` is 1 mm (pymunk's default of 0.1 suits pixels, not metres); every
    static shape has ``collision_type`` :data:`WALL_TYPE`.
    """
    import pymunk

    space = pymunk.Space()
    space.collision_slop = 0.001
    static = space.static_body
    shapes: list[Any] = []
    for x1, y1, x2, y2 in world.segments:
        shapes.append(pymunk.Segment(static, (x1, y1), (x2, y2), 0.0))
    for cx, cy, r in world.circles:
        shapes.append(pymunk.Circle(static, r, offset=(cx, cy)))
    for verts in world.polygons:
        shapes.append(pymunk.Poly(static, verts, radius=0.0))
    for s in shapes:
        s.collision_type = WALL_TYPE
        s.friction = 0.5
        s.elasticity = 0.0
    space.add(*shapes)
    return space
