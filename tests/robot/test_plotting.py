"""robot.plotting: the map's polylines, figures written whole, and figures that can be read."""

from __future__ import annotations

import numpy as np

from robot import plotting
from robot.world import hallway_world


def test_world_polylines_is_public_and_the_old_name_still_works():
    world = hallway_world()
    lines = plotting.world_polylines(world)
    assert "world_polylines" in plotting.__all__
    assert plotting._world_polylines is plotting.world_polylines  # robot.mcap_log imports it
    assert len(lines) == len(world.segments) + len(world.circles) + len(world.polygons)
    assert all(line.ndim == 2 and line.shape[1] == 2 for line in lines)
    assert np.allclose(lines[0], np.reshape(world.segments[0], (2, 2)))
