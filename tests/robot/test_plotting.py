"""robot.plotting: the map's polylines, figures written whole, and figures that can be read."""

from __future__ import annotations

import numpy as np
import pytest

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


def _hallway_run():
    from robot.envs import make_env
    from robot.simulate import run_episode
    from rulebase.io import example_path, load_skill

    env = make_env("hallway")
    try:
        return env.world, run_episode(load_skill(example_path("hallway")), env, seed=0,
                                      options={"start_angle_deg": 30.0}, max_steps=60).trajectory
    finally:
        env.close()


def test_a_figure_is_written_whole_or_not_at_all(tmp_path, monkeypatch):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    world, traj = _hallway_run()
    out = tmp_path / "run.png"
    plotting.plot_trajectories(world, traj, out)
    complete = out.read_bytes()
    assert complete.startswith(b"\x89PNG")

    def broken(self, filename_or_obj, *args, **kw):  # a writer that dies halfway
        if hasattr(filename_or_obj, "write"):
            filename_or_obj.write(b"\x89PNG half")
        else:
            with open(filename_or_obj, "wb") as f:
                f.write(b"\x89PNG half")
        raise OSError("disk full")

    monkeypatch.setattr(FigureCanvasAgg, "print_png", broken)
    with pytest.raises(OSError, match="disk full"):
        plotting.plot_trajectories(world, traj, out)
    assert out.read_bytes() == complete  # the old figure stays, whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.png"]  # no temporary left
    with pytest.raises(OSError, match="disk full"):
        plotting.save_figure(plotting.plot_trajectories(world, traj), tmp_path / "new.png")
    assert not (tmp_path / "new.png").exists()
