"""The vectorised ray caster against pymunk, and the stimuli."""

import math

import numpy as np
import pymunk
import pytest

from robot.laser import (
    HALLWAY_STIMULI,
    ORBIT_STIMULI,
    LaserSpec,
    RayCaster,
    hallway_stimuli,
    orbit_stimuli,
)
from robot.world import (
    build_space,
    circle_world,
    ellipse_world,
    hallway_obstacle_world,
    hallway_world,
)

WORLDS = {
    "hallway": hallway_world,
    "circle": circle_world,
    "ellipse": ellipse_world,
    "hallway_obstacle": hallway_obstacle_world,
}


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_caster_equals_segment_query_first(name):
    world = WORLDS[name]()
    space = build_space(world)
    caster = RayCaster(world)
    R = caster.spec.max_range
    rng = np.random.default_rng(11)
    poses = world.sample_free_poses(1000, rng)
    flt = pymunk.ShapeFilter()
    angles = caster.spec.beam_angles()
    worst = 0.0
    hits = 0
    for x, y, th in poses:
        mine = caster.cast_from(x, y, th)
        for i, a in enumerate(angles):
            b = (x + R * math.cos(th + a), y + R * math.sin(th + a))
            q = space.segment_query_first((x, y), b, 0.0, flt)
            ref = R if q is None else q.alpha * R
            worst = max(worst, abs(mine[i] - ref))
            hits += q is not None
    assert worst <= 1e-9
    assert hits > 1000 * 181 * 0.3  # the comparison is not about misses only


def test_scan_noise_is_seeded_and_bounded():
    caster = RayCaster(circle_world(), LaserSpec(noise_sigma=0.01))
    a = caster.scan(0.0, -2.0, 0.0, np.random.default_rng(3))
    b = caster.scan(0.0, -2.0, 0.0, np.random.default_rng(3))
    exact = caster.cast(0.0, -2.0, 0.0)
    assert np.array_equal(a, b)
    assert np.all((a >= 0) & (a <= 8.0))
    hit = exact < 8.0
    assert 0.003 < np.std(a[hit] - exact[hit]) < 0.02
    assert np.array_equal(a[~hit], exact[~hit])


def test_hallway_stimuli_at_the_start():
    caster = RayCaster(hallway_world(), LaserSpec(mount_x=0.0))
    s = hallway_stimuli(caster.cast(1.0, 0.2, 0.0), 0.0)
    right, left, centre, heading = s
    assert right == pytest.approx(1.2) and left == pytest.approx(0.8)
    assert centre == pytest.approx(8.0)  # the end wall is 19 m away: clipped to the range
    assert heading == 0.0
    assert hallway_stimuli(caster.cast(1.0, 0.0, 0.3), 0.3 + 2 * math.pi)[3] == pytest.approx(0.3)
    assert [v.name for v in HALLWAY_STIMULI] == ["right_wall", "left_wall", "centre", "heading"]


def test_orbit_stimuli_along_and_away():
    w = circle_world(radius=1.0)
    # below the circle, heading -x: clockwise travel with the obstacle on the right
    d, rel = orbit_stimuli(w, 0.0, -1.8, math.pi, clockwise=True)
    assert d == pytest.approx(0.8) and rel == pytest.approx(0.0, abs=1e-12)
    _, rel = orbit_stimuli(w, 0.0, -1.8, math.pi + 0.4, clockwise=True)
    assert rel == pytest.approx(0.4)
    assert ORBIT_STIMULI[0].unit == "m" and ORBIT_STIMULI[1].unit == "rad"
