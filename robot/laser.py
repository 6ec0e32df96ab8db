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

Every function has a batch form over many robots (``cast_many``, ``scan_many``,
``hallway_stimuli_many``, ``orbit_stimuli_many``) whose row ``i`` equals the single-robot
result for robot ``i`` bit for bit (the vector environment, :mod:`robot.vector_env`, relies
on it).  The batch cast tests each segment only against the beams that pass between its
end points (about one segment per beam instead of every segment in view).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from rulebase.sets import Variable
from rulebase.types import FloatArray, clip

from .world import World

__all__ = [
    "HALLWAY_STIMULI",
    "ORBIT_STIMULI",
    "LaserSpec",
    "RayCaster",
    "hallway_stimuli",
    "hallway_stimuli_many",
    "orbit_stimuli",
    "orbit_stimuli_many",
    "wrap_angle",
]

_PI = math.pi
#: Elements (segments x beams x robots) of one chunk of the batch ray cast.
_CHUNK_ELEMENTS = 16384
#: Beam spacings within which a segment's end point makes the angular test of
#: ``RayCaster._segments_by_angle`` unsure (rounding moves the angles by ~1e-13 of one).
_ANGLE_MARGIN = 1e-6
#: Distances (m) below which an end point or a segment's line counts as at the laser.
_NEAR = 1e-6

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
        self._seg2 = self._seg.reshape(-1, 2, 2)  # (n, end, xy)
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
        self._cs = np.stack([self._cos, self._sin])  # the batch cast's rotation
        self._sc = np.stack([self._sin, -self._cos])
        self._cull_behind = 0.5 * self.spec.fov <= 0.5 * _PI + 1e-12
        # the distinct normals (bit for bit) for the batch cast's products
        nrm = np.ascontiguousarray(np.column_stack([self._nx, self._ny]).reshape(-1, 2))
        self._normals_all = nrm
        # a normal along an axis, (+-1, +-0) or (+-0, +-1), gives the beam's delta along it
        # as +-dx or +-dy exactly (one product is +-0, the other exact); the others come
        # from a BLAS product: row ``_seg_row`` of the table [dx; dy; products], times
        # ``_seg_sign``
        self._seg_row = np.zeros(nrm.shape[0], dtype=np.int64)
        self._seg_sign = np.ones(nrm.shape[0])
        self._other_normals = np.empty((0, 2))
        self._n_normals = 0  # distinct normals
        if nrm.shape[0]:
            keys, inverse = np.unique(nrm.view(np.uint64), axis=0, return_inverse=True)
            normals = np.ascontiguousarray(keys).view(np.float64)
            inverse = inverse.reshape(-1)
            a = np.abs(normals)
            along_x = (a[:, 0] == 1.0) & (a[:, 1] == 0.0)
            along_y = (a[:, 1] == 1.0) & (a[:, 0] == 0.0)
            other = ~(along_x | along_y)
            row = np.where(along_x, 0, np.where(along_y, 1, 1 + np.cumsum(other)))
            sign = np.where(along_x, normals[:, 0], np.where(along_y, normals[:, 1], 1.0))
            self._seg_row = row[inverse]
            self._seg_sign = sign[inverse]
            others = normals[other]
            if others.shape[0] == 1:  # a product of one row would go through gemv
                others = np.vstack([others, others])
            self._other_normals = others
            self._n_normals = normals.shape[0]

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

    def cast_many(self, x: FloatArray, y: FloatArray, theta: FloatArray) -> FloatArray:
        """Noise-free scans of many robots at once, shape (n_robots, n_beams).

        Row ``i`` equals ``cast(x[i], y[i], theta[i])`` bit for bit.  The segments in view
        are the same; each is tested only against the beams that pass between its end
        points (:meth:`_segments_by_angle`), with the same arithmetic for those; a robot
        for which that angular test is unsure is cast against every segment in view
        (:meth:`_segments_padded`).

        Parameters
        ----------
        x, y, theta : array_like of shape (n_robots,)
            The robots' poses (m, m, rad).
        """
        x = np.asarray(x, dtype=np.float64).reshape(-1)
        y = np.asarray(y, dtype=np.float64).reshape(-1)
        th = np.asarray(theta, dtype=np.float64).reshape(-1)
        if not x.shape == y.shape == th.shape:
            raise ValueError(
                f"cast_many: expected x, y and theta of one length, but got {x.size}, "
                f"{y.size} and {th.size}"
            )
        # the scalar libm cos/sin of the single-robot path (numpy's may differ by an ulp)
        hx = np.array([math.cos(t) for t in th.tolist()])
        hy = np.array([math.sin(t) for t in th.tolist()])
        m = self.spec.mount_x
        return self._cast_batch(x + m * hx, y + m * hy, hx, hy)

    def _cast_batch(
        self, ox: FloatArray, oy: FloatArray, hx: FloatArray, hy: FloatArray
    ) -> FloatArray:
        """Ranges (n, n_beams) from the points ``(ox, oy)``, heading vectors ``(hx, hy)``."""
        R = self.spec.max_range
        N, B = ox.shape[0], self._rel.shape[0]
        # beam directions by rotating the precomputed relative ones
        # x, y by robot by beam: (cos hx - sin hy, sin hx - (-cos) hy), the single cast's
        # products and sums (negation is exact)
        D = self._cs[:, None, :] * hx[:, None]
        D -= self._sc[:, None, :] * hy[:, None]
        # Chipmunk queries from a to b = a + R u; keep its delta exactly
        D *= R
        org = np.empty((2, N, 1))
        org[0, :, 0] = ox
        org[1, :, 0] = oy
        D += org
        D -= org
        S = self._seg.shape[0]
        if S:
            o = np.empty((N, 1, 1, 2))
            o[:, 0, 0, 0] = ox
            o[:, 0, 0, 1] = oy
            rel = (self._seg2 - o).reshape(N, S, 4)  # a - o, b - o
            H = np.empty((N, 2, 2))
            H[:, 0, 0] = hx
            H[:, 1, 1] = hx
            H[:, 1, 0] = hy
            np.negative(hy, out=H[:, 0, 1])
            fl = rel.reshape(N, 2 * S, 2) @ H  # forward, lateral
            fa, la = fl[:, 0::2, 0], fl[:, 0::2, 1]
            fb, lb = fl[:, 1::2, 0], fl[:, 1::2, 1]
            d = rel[:, :, 0] * self._nx + rel[:, :, 1] * self._ny
            far = R
            drop = (fa > far) & (fb > far)
            drop |= (la > far) & (lb > far)
            drop |= (la < -far) & (lb < -far)
            if self._cull_behind:
                drop |= (fa < -1e-9) & (fb < -1e-9)
            if self._n_walls < S:
                drop |= self._is_face & (d >= 0.0)  # polygon faces turned away
            best, unsure = self._segments_by_angle(D, fl, d, drop)
            if unsure.any():
                k = np.flatnonzero(unsure)
                Dk = np.ascontiguousarray(D[:, k].transpose(1, 0, 2))
                best[k] = self._segments_padded(Dk, rel[k], d[k], drop[k])
        else:
            best = np.ones((N, B))
        if self._circles.shape[0]:
            flat_best = best.reshape(-1)
            for cx, cy, rad in self._circles:
                dax, day = ox - cx, oy - cy
                aa = dax * dax + day * day
                near = np.sqrt(aa) - rad < R
                if not near.any():
                    continue
                col, r = self._circle_beams(dax, day, aa, rad, hx, hy, near)
                if not col.size:
                    continue
                # cast_from's arithmetic, element by element, on those beams
                dxr, dyr = D[0].reshape(-1)[col], D[1].reshape(-1)[col]
                qa = dxr * dxr + dyr * dyr  # = |da|^2 - 2 da.db + |db|^2 up to rounding
                qb = dax[r] * dxr + day[r] * dyr  # = da.db - |da|^2
                det = qb * qb - qa * (aa - rad * rad)[r]
                t = (-qb - np.sqrt(np.maximum(det, 0.0))) / qa
                ok = det >= 0.0
                ok &= t >= 0.0
                ok &= t <= 1.0
                flat_best[col] = np.minimum(flat_best[col], np.where(ok, t, 1.0))
        best *= R
        return best

    def _circle_beams(
        self,
        dax: FloatArray,
        day: FloatArray,
        aa: FloatArray,
        rad: float,
        hx: FloatArray,
        hy: FloatArray,
        near: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray]:
        """The beams (robot * n_beams + beam, and the robot) that can reach a circle of
        radius ``rad`` at ``(laser - centre) = (dax, day)``, ``aa = |dax, day|^2``: those
        within one beam spacing of the circle's angular extent seen from the laser.

        A beam farther out than that passes the circle by a margin far above rounding
        (its ``det`` in :meth:`cast_from` is negative), or points away from it (``t <
        0``), so it misses there too.  Robots out of range (``~near``) have none; robots
        at the circle's edge (or a fan wider than a half-plane) have every beam.
        """
        N, B = dax.shape[0], self._rel.shape[0]
        fov = self.spec.fov
        spacing = fov / (B - 1)
        dist = np.sqrt(aa)
        # the centre seen from the laser, in the robot's frame
        psi = np.arctan2(-day * hx + dax * hy, -dax * hx - day * hy)
        ratio = rad / dist
        every = ~(ratio < 0.999)
        if fov > _PI + 1e-12:
            every[:] = True
        w = np.arcsin(np.minimum(ratio, 1.0))
        lo = np.ceil((psi - w + 0.5 * fov) / spacing - 1.0)
        hi = np.floor((psi + w + 0.5 * fov) / spacing + 1.0)
        lo[every] = 0.0
        hi[every] = B - 1.0
        lo = np.maximum(lo, 0.0).astype(np.int64)
        hi = np.minimum(hi, B - 1.0).astype(np.int64)
        counts = np.maximum(hi - lo + 1, 0)
        counts[~near] = 0
        total = int(counts.sum())
        start = np.cumsum(counts) - counts
        r = np.repeat(np.arange(N), counts)
        col = np.arange(total) + np.repeat(np.arange(N) * B + lo - start, counts)
        return col, r

    def _segments_by_angle(
        self, D: FloatArray, fl: FloatArray, d: FloatArray, drop: np.ndarray
    ) -> tuple[FloatArray, np.ndarray]:
        """The segments' nearest hits (as fractions of the range), beam by beam, over only
        the beams that pass between each segment's end points; and the robots left unsure.

        ``D``: the beams' deltas (2, n, n_beams); ``fl``: the end points' forward and
        lateral offsets (n, 2 n_segments, 2); ``d``: the laser's offset along each
        segment's normal (n, n_segments); ``drop``: the segments culled (n, n_segments).

        :meth:`cast_from` tests every segment in view against every beam: ``t = d / dn``
        (``dn``, the beam's delta along the normal, from a BLAS product) must lie in
        (0, 1), and the end points must lie on opposite sides of the beam (their cross
        products with it, from the same product).  A beam that passes between the end
        points, seen from the laser, at least ``_ANGLE_MARGIN`` beam spacings from either
        of them has cross products of opposite signs whatever their rounding; a beam
        farther than that outside misses.  So the same hits are found from the end points'
        angles, and ``t`` is computed only for the beams between them, with ``dn`` taken
        from one BLAS product of the world's distinct normals by the beams (the same kernel
        as :meth:`cast_from`'s, so the same bits).  A robot with a beam within the margin
        of an end point, an end point or a segment's line very near the laser, or a
        segment that spans nearly the half-plane is returned as unsure (its row is then
        computed as in :meth:`cast_from` by :meth:`_segments_padded`).
        """
        N, S = d.shape
        B = self._rel.shape[0]
        fov = self.spec.fov
        if fov > _PI + 1e-12:  # beams behind the laser: the wedges may wrap round
            return np.ones((N, B)), np.ones(N, dtype=bool)
        spacing = fov / (B - 1)
        m = _ANGLE_MARGIN
        ang = np.arctan2(fl[:, :, 1], fl[:, :, 0])  # (N, 2 S): a, b of each segment
        pa, pb = ang[:, 0::2], ang[:, 1::2]
        diff = pb - pa  # from a to b the short way
        diff += _PI
        diff %= 2.0 * _PI
        diff -= _PI
        half = np.abs(diff)
        half *= 0.5
        mid = diff * 0.5
        mid += pa
        mid += _PI
        mid %= 2.0 * _PI
        mid -= _PI
        U = np.empty((N, S, 2))  # the wedge's ends in beam indices
        np.subtract(mid, half, out=U[:, :, 0])
        np.add(mid, half, out=U[:, :, 1])
        U += 0.5 * fov
        U /= spacing
        keep = ~drop
        # (an end point outside the fan may also make a robot unsure: rare, and harmless)
        off = U - np.rint(U)
        np.abs(off, out=off)
        near = off < m
        near_end = near[:, :, 0] | near[:, :, 1]
        # |d| <= an end point's distance: this also catches end points at the laser
        near_end |= np.abs(d) < _NEAR
        near_end |= half > 0.5 * _PI - 1e-6
        near_end &= keep
        unsure = near_end.any(axis=1)
        lo = np.ceil(U[:, :, 0]).astype(np.int64)
        np.maximum(lo, 0, out=lo)
        hi = np.floor(U[:, :, 1]).astype(np.int64)
        np.minimum(hi, B - 1, out=hi)
        counts = hi - lo
        counts += 1
        np.maximum(counts, 0, out=counts)
        counts *= keep
        counts[unsure] = 0
        best = np.ones(N * B)
        flat = counts.reshape(-1)
        total = int(flat.sum())
        if total:
            # pair k of group g (robot r, segment s) is beam lo[g] + k - start[g]
            start = np.cumsum(flat) - flat
            group = np.arange(N)[:, None] * B + lo - start.reshape(N, S)  # col - pair index
            ar = np.arange(total)
            col = ar + np.repeat(group.reshape(-1), flat)  # robot * n_beams + beam
            n_other = self._other_normals.shape[0]
            n = max(int(keep.sum(axis=1).max()), 2) if n_other else 2
            d_pair = d
            if n_other <= n:
                # the table [dx; dy; the other distinct normals by every robot's beams]
                G = D.reshape(2, N * B)
                if self._other_normals.shape[0]:
                    G = np.concatenate([G, self._other_normals @ G])
                into = group + self._seg_row * (N * B)
                d_pair = d * self._seg_sign  # d / (-x) is (-d) / x
            else:
                # one product per robot of its normals in view (first, in index order)
                order = np.argsort(drop, axis=1, kind="stable")[:, :n]
                G = self._normals_all[order] @ D.transpose(1, 0, 2)  # (N, n, n_beams)
                pos = np.cumsum(keep, axis=1) - 1
                into = group + (np.arange(N)[:, None] * (n - 1) + pos) * B
            dn = G.reshape(-1).take(ar + np.repeat(into.reshape(-1), flat))
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.repeat(d_pair.reshape(-1), flat) / dn
            ok = t > 0.0
            ok &= t < 1.0
            np.minimum.at(best, col, np.where(ok, t, 1.0))  # (best starts at 1)
        return best.reshape(N, B), unsure

    def _segments_padded(
        self, D: FloatArray, rel: FloatArray, d: FloatArray, drop: np.ndarray
    ) -> FloatArray:
        """The segments' nearest hits of robots (n, n_beams) as :meth:`cast_from` finds them:
        every segment in view against every beam, one BLAS product per robot.

        ``D``: the beams' deltas (n, 2, n_beams), robot by robot; ``rel``: the end points
        relative to the laser (n, n_segments, 4); see :meth:`_segments_by_angle` for the
        other arguments.
        """
        N, S = d.shape
        B = D.shape[2]
        best = np.ones((N, B))
        counts = S - drop.sum(axis=1)
        n = int(counts.max())
        if not n:
            return best
        # each robot's segments in view first, in index order, then padding
        if N == 1:
            order = np.flatnonzero(~drop[0])[None, :]
            rows: FloatArray | int = 0
        else:
            order = np.argsort(drop, axis=1, kind="stable")[:, :n]
            rows = np.arange(N)[:, None]
        r = rel[rows, order]
        # a matrix of one row would go through another BLAS kernel (gemv): keep >= 3
        M = np.empty((N, 3 * n, 2))
        M[:, :n, 0] = self._nx[order]
        M[:, :n, 1] = self._ny[order]
        M[:, n : 2 * n, 0] = r[:, :, 1]
        M[:, n : 2 * n, 1] = -r[:, :, 0]
        M[:, 2 * n :, 0] = r[:, :, 3]
        M[:, 2 * n :, 1] = -r[:, :, 2]
        # rows: delta.n, cross(delta, a-o), cross(delta, b-o); one gemm per robot, as
        # the single-robot path (the same kernel gives the same rounding)
        dk = d[rows, order][:, :, None]
        if n > int(counts.min()):  # padding: a numerator that never gives 0 < t < 1
            dk[np.arange(n)[None, :] >= counts[:, None]] = np.nan
        # robots in chunks whose temporaries stay in cache; the arithmetic per element
        # is the same whatever the chunk
        step = max(1, _CHUNK_ELEMENTS // (n * B))
        for c in range(0, N, step):
            sl = slice(c, c + step)
            P = M[sl] @ D[sl]  # one gemm per robot, as the single-robot path
            side = P[:, n : 2 * n]
            side *= P[:, 2 * n :]
            t = P[:, :n]
            with np.errstate(divide="ignore", invalid="ignore"):
                np.divide(dk[sl], t, out=t)
            bad = side > 0.0
            bad |= t <= 0.0
            bad |= t >= 1.0
            bad |= np.isnan(t)
            np.copyto(t, 1.0, where=bad)
            np.minimum(best[sl], t.min(axis=1), out=best[sl])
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
            r = np.where(hit, clip(r + noise, 0.0, self.spec.max_range), r)
        return r

    def scan_many(
        self,
        x: FloatArray,
        y: FloatArray,
        theta: FloatArray,
        rngs: Sequence[np.random.Generator],
    ) -> FloatArray:
        """Noisy scans of many robots, shape (n_robots, n_beams): :meth:`cast_many` plus noise.

        Robot ``i``'s noise comes from ``rngs[i]`` (one draw of ``n_beams`` normals, as
        :meth:`scan`), so row ``i`` equals ``scan(x[i], y[i], theta[i], rngs[i])``.
        """
        r = self.cast_many(x, y, theta)
        if len(rngs) != r.shape[0]:
            raise ValueError(
                f"scan_many: expected one generator per robot ({r.shape[0]}), but got "
                f"{len(rngs)}"
            )
        sigma = self.spec.noise_sigma
        if sigma > 0.0:
            # rng.normal(0, sigma, n) draws the same standard normals and returns
            # 0 + sigma z: added to a range > 0, the same sum as sigma z's
            noise = np.empty_like(r)
            for i, rng in enumerate(rngs):
                rng.standard_normal(out=noise[i])
            noise *= sigma
            R = self.spec.max_range
            hit = r < R
            noise += r  # clipped to [0, R] as np.clip does
            np.maximum(noise, 0.0, out=noise)
            np.minimum(noise, R, out=noise)
            r = np.where(hit, noise, r)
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
    return hallway_stimuli_many(ranges[None, :], np.array([theta]), axis, max_range)[0]


def hallway_stimuli_many(
    ranges: FloatArray, theta: FloatArray, axis: float = 0.0, max_range: float = 8.0
) -> FloatArray:
    """The hallway stimuli of many scans, shape (n_robots, 4); row ``i`` from ``ranges[i]``.

    ``ranges`` has shape (n_robots, n_beams), ``theta`` shape (n_robots,); see
    :func:`hallway_stimuli`.
    """
    r = np.asarray(ranges, dtype=np.float64)
    if r.ndim != 2 or r.shape[1] < 3:
        raise ValueError(
            f"hallway_stimuli: expected scans of shape (n_robots, n_beams >= 3), but got "
            f"shape {r.shape}"
        )
    mid = r.shape[1] // 2
    out = np.empty((r.shape[0], 4))
    out[:, 0] = r[:, :mid].min(axis=1)
    out[:, 1] = r[:, mid + 1 :].min(axis=1)
    out[:, 2] = r[:, mid]
    clip(out[:, :3], 0.0, max_range, out=out[:, :3])
    out[:, 3] = wrap_angle(np.asarray(theta, dtype=np.float64) - axis)
    return out


def orbit_stimuli(
    world: World, x: float, y: float, theta: float, clockwise: bool = True, max_range: float = 8.0
) -> FloatArray:
    """The orbit skills' stimuli, shape (2,): ``obstacle_distance`` (m), ``obstacle_heading`` (rad).

    The distance is from the robot's centre to the target's boundary.  The heading is the
    robot's heading minus the boundary's direction of travel at the nearest point
    (clockwise travel keeps the obstacle on the robot's right).
    """
    return orbit_stimuli_many(
        world, np.array([x]), np.array([y]), np.array([theta]), clockwise, max_range
    )[0]


def orbit_stimuli_many(
    world: World,
    x: FloatArray,
    y: FloatArray,
    theta: FloatArray,
    clockwise: bool = True,
    max_range: float = 8.0,
) -> FloatArray:
    """The orbit stimuli of many poses, shape (n_robots, 2); see :func:`orbit_stimuli`.

    The distance and tangent come from :meth:`robot.world.World.target_distance_many`
    (each pose's value that of :meth:`robot.world.World.target_distance`); the rest is
    array arithmetic.
    """
    dist, tangent = world.target_distance_many(x, y)
    if clockwise:
        tangent += _PI
    out = np.empty((dist.shape[0], 2))
    clip(dist, 0.0, max_range, out=out[:, 0])
    out[:, 1] = wrap_angle(np.asarray(theta, dtype=np.float64) - tangent)
    return out
