"""The batch ray cast: the angular culling finds the single cast's ranges bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot.laser import LaserSpec, RayCaster, orbit_stimuli, orbit_stimuli_many
from robot.world import circle_world, ellipse_world, hallway_obstacle_world, hallway_world

WORLDS = {
    "hallway": hallway_world,
    "circle": circle_world,
    "ellipse": ellipse_world,
    "hallway_obstacle": hallway_obstacle_world,
}


def _batch_parts(caster: RayCaster, poses: np.ndarray) -> tuple:
    """The angular and the padded (unculled) segment minima of the poses, and the unsure."""
    x, y, th = poses[:, 0], poses[:, 1], poses[:, 2]
    hx = np.array([math.cos(t) for t in th])
    hy = np.array([math.sin(t) for t in th])
    m = caster.spec.mount_x
    ox, oy = x + m * hx, y + m * hy
    N, B, S = len(x), caster.n_beams, caster._seg.shape[0]
    D = np.empty((2, N, B))
    D[0] = caster._cos * hx[:, None] - caster._sin * hy[:, None]
    D[1] = caster._sin * hx[:, None] + caster._cos * hy[:, None]
    D *= caster.spec.max_range
    rel = caster._seg[None, :, :] - np.stack([ox, oy, ox, oy], axis=1)[:, None, :]
    H = np.empty((N, 2, 2))
    H[:, 0, 0], H[:, 0, 1], H[:, 1, 0], H[:, 1, 1] = hx, -hy, hy, hx
    fl = rel.reshape(N, 2 * S, 2) @ H
    d = rel[:, :, 0] * caster._nx + rel[:, :, 1] * caster._ny
    drop = caster._is_face & (d >= 0.0)  # only the faces turned away: most segments in view
    by_angle, unsure = caster._segments_by_angle(D, fl, d, drop)
    padded = caster._segments_padded(
        np.ascontiguousarray(D.transpose(1, 0, 2)), rel, d, drop
    )
    return by_angle, padded, unsure


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_angular_culling_equals_the_unculled_cast_on_random_poses(name: str) -> None:
    world = WORLDS[name]()
    caster = RayCaster(world)
    rng = np.random.default_rng(5)
    poses = world.sample_free_poses(400, rng)
    by_angle, padded, unsure = _batch_parts(caster, poses)
    assert unsure.mean() < 0.05  # the angular path is the one taken
    sure = ~unsure
    assert np.array_equal(by_angle[sure], padded[sure])
    assert (padded[sure] < 1.0).mean() > 0.3  # hits, not only misses
    # and the whole batch cast equals the single cast, row by row
    many = caster.cast_many(poses[:, 0], poses[:, 1], poses[:, 2])
    for i, (x, y, th) in enumerate(poses):
        assert np.array_equal(many[i], caster.cast(x, y, th)), (name, i)


def test_a_beam_through_an_end_point_takes_the_unculled_cast() -> None:
    world = hallway_world()
    caster = RayCaster(world)
    seg = caster._seg
    # robots whose centre beam (or one 7 beams to its left) points at a wall's end point
    poses = []
    for k, (ax, ay) in enumerate(seg[:, :2][:8]):
        ox, oy = 1.5 + 0.5 * k, 0.3 * ((k % 3) - 1)
        rel = 0.0 if k % 2 else 7.0 * math.pi / 180.0
        th = math.atan2(ay - oy, ax - ox) - rel
        m = caster.spec.mount_x
        poses.append((ox - m * math.cos(th), oy - m * math.sin(th), th))
    poses = np.array(poses)
    free = np.array([world.is_free(x, y) for x, y, _ in poses])
    poses = poses[free]
    by_angle, padded, unsure = _batch_parts(caster, poses)
    assert unsure.sum() >= 4
    assert np.array_equal(by_angle[~unsure], padded[~unsure])
    many = caster.cast_many(poses[:, 0], poses[:, 1], poses[:, 2])
    for i, (x, y, th) in enumerate(poses):
        assert np.array_equal(many[i], caster.cast(x, y, th)), i


def test_a_laser_wider_than_a_half_plane_is_cast_unculled() -> None:
    world = hallway_obstacle_world()
    caster = RayCaster(world, LaserSpec(n_beams=241, fov=1.5 * math.pi))
    poses = world.sample_free_poses(40, np.random.default_rng(2))
    *_, unsure = _batch_parts(caster, poses)
    assert unsure.all()
    many = caster.cast_many(poses[:, 0], poses[:, 1], poses[:, 2])
    for i, (x, y, th) in enumerate(poses):
        assert np.array_equal(many[i], caster.cast(x, y, th)), i


def test_the_two_products_of_normals_are_both_taken() -> None:
    # the hallway's walls share four normals (one product for all robots); the ellipse's
    # polygon has many (one product per robot of its normals in view)
    assert RayCaster(hallway_world())._other_normals.shape[0] == 0
    assert RayCaster(ellipse_world())._other_normals.shape[0] > 20


@pytest.mark.parametrize("name", ["circle", "ellipse", "hallway_obstacle"])
def test_orbit_stimuli_of_many_poses_equal_pose_by_pose(name: str) -> None:
    world = WORLDS[name]()
    rng = np.random.default_rng(9)
    # free poses, and points inside the obstacle (negative distances) and far from it
    cx, cy = world.target_centre()
    around = rng.uniform(-4.0, 4.0, (200, 3)) + np.array([cx, cy, 0.0])
    pts = np.vstack([world.sample_free_poses(300, rng), around])
    x, y, th = pts[:, 0], pts[:, 1], pts[:, 2]
    dist, tangent = world.target_distance_many(x, y)
    many = orbit_stimuli_many(world, x, y, th, clockwise=True)
    assert (dist < 0.0).any() and (dist > 1.0).any()
    for i, (xi, yi, ti) in enumerate(pts):
        assert (dist[i], tangent[i]) == world.target_distance(float(xi), float(yi)), i
        assert np.array_equal(many[i], orbit_stimuli(world, xi, yi, ti, clockwise=True)), i


def test_circle_beams_near_tangents_and_at_the_edge_equal_the_single_cast() -> None:
    world = hallway_obstacle_world()
    caster = RayCaster(world, LaserSpec(mount_x=0.0))
    (cx, cy, r), = world.circles
    rel = caster.spec.beam_angles()
    poses = []
    for k, rho in enumerate([r * 1.0002, r * 1.01, r * 1.3, r * 3.0, r + 7.9, r + 8.1]):
        for side in (-1.0, 1.0):
            phi = 0.7 * k + 0.3 * side  # where the laser is, around the circle
            x, y = cx + rho * math.cos(phi), cy + rho * math.sin(phi)
            psi = math.atan2(cy - y, cx - x)  # towards the centre
            tangent = psi + side * math.asin(min(1.0, r / rho))
            for j in (3, 90, 177):  # beam j along the tangent
                poses.append((x, y, tangent - rel[j]))
    poses = np.array(poses)
    many = caster.cast_many(poses[:, 0], poses[:, 1], poses[:, 2])
    hits = 0
    for i, (x, y, th) in enumerate(poses):
        one = caster.cast(x, y, th)
        assert np.array_equal(many[i], one), i
        hits += int((one < 8.0).sum())
    assert hits > 1000
