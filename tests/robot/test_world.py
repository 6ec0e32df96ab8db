"""Worlds built from parameters."""

import math

import numpy as np
import pytest

from robot.world import (
    build_space,
    circle_world,
    ellipse_world,
    hallway_obstacle_world,
    hallway_world,
    make_world,
)


def test_hallway_shape_follows_parameters():
    w = hallway_world(length=12.0, width=1.6, turn_length=3.0, doors=(("left", 4.0, 0.8, 0.2),))
    segs = w.segment_array()
    assert w.hallway.length == 12.0 and w.hallway.width == 1.6
    # the left wall is at +0.8 with one recess 0.2 deep
    assert np.isclose(segs[:, [1, 3]].max(), 1.0)
    assert np.isclose(segs[:, [0, 2]].max(), 12.0)
    assert np.isclose(segs[:, [1, 3]].min(), -0.8 - 3.0)
    assert w.is_free(1.0, 0.0) and not w.is_free(1.0, 1.0 + 1e-3)
    assert w.hallway.passed(11.0, -0.8 - 1.6) and not w.hallway.passed(11.0, -0.5)


def test_hallway_has_door_recesses_and_turn_by_default():
    w = hallway_world()
    # back wall; left and right walls with two recesses each (4 segments each + 1); 3 in the turn
    assert len(w.segments) == 1 + (2 * 4 + 1) * 2 + 3
    assert w.hallway.inside(19.0, -3.0)  # in the turn leg
    assert not w.hallway.inside(10.0, -3.0)


def test_straight_hallway_is_open_at_its_end_and_passed_before_it():
    w = hallway_world(turn_length=0.0)
    h = w.hallway
    assert h.straight and not hallway_world().hallway.straight
    segs = w.segment_array()
    # no end wall and no turn leg: every wall segment lies within the corridor's width
    assert np.isclose(segs[:, [1, 3]].min(), -1.0 - 0.25) and segs[:, [0, 2]].max() == 20.0
    assert not any(np.isclose(x1, 20.0) and np.isclose(x2, 20.0) for x1, _, x2, _ in segs)
    assert h.passed(18.5, 0.0) and not h.passed(18.4, 0.0)  # finish_depth 1.5 before the end
    assert h.inside(10.0, 0.9) and not h.inside(10.0, 1.1) and not h.inside(10.0, -3.0)
    assert h.progress(12.0, 0.5) == 12.0
    assert hallway_world(turn_length=0.0, finish_depth=6.0).hallway.passed(14.0, 0.0)


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="expected a number > 0"):
        hallway_world(width=-1.0)
    with pytest.raises(ValueError, match="turn_length: expected a number >= 0"):
        hallway_world(turn_length=-1.0)
    with pytest.raises(ValueError, match="door"):
        hallway_world(doors=(("left", 30.0, 0.9, 0.2),))
    with pytest.raises(ValueError, match="expected one of"):
        make_world("maze")


def test_smaller_ellipse_and_circle_are_one_call():
    big, small = ellipse_world(), ellipse_world(scale=0.6)
    assert np.allclose(np.array(small.polygons[0]), 0.6 * np.array(big.polygons[0]))
    assert circle_world(scale=0.6).circles[0][2] == pytest.approx(0.6)
    assert make_world("circle", scale=0.5).circles[0][2] == pytest.approx(0.5)


def test_target_distance_and_tangent():
    c = circle_world(radius=1.0)
    d, tangent = c.target_distance(0.0, -2.0)
    assert d == pytest.approx(1.0) and math.cos(tangent) == pytest.approx(1.0)  # CCW at bottom: +x
    e = ellipse_world(a=2.0, b=1.0, n_vertices=256)
    d, _ = e.target_distance(3.0, 0.0)
    assert d == pytest.approx(1.0, abs=1e-3)
    assert e.target_distance(0.0, 0.0)[0] < 0.0


def test_space_holds_static_geometry_with_small_slop():
    w = hallway_obstacle_world()
    space = build_space(w)
    assert space.collision_slop == pytest.approx(0.001)
    assert len(space.shapes) == len(w.segments) + 1
    assert w.target == ("circle", 0)


def test_segment_axis_is_the_turn_legs_direction_past_the_corridors_right_wall():
    from robot.world import HallwaySpec

    h = HallwaySpec(length=20.0, width=2.0, turn_length=4.0)
    x, y = np.array([19.0, 19.0, 19.0, 17.5, 10.0]), np.array([-1.2, -1.0, 0.5, -1.2, 0.0])
    assert h.segment_axis(x, y).tolist() == [-0.5 * np.pi, 0.0, 0.0, 0.0, 0.0]
    assert h.segment_axis(19.0, -3.0) == -0.5 * np.pi
    assert not HallwaySpec(turn_length=0.0).segment_axis(x, y).any()  # a straight hallway
