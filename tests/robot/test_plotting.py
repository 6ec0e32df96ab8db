"""robot.plotting: the map's polylines, figures written whole, and figures that can be read."""

from __future__ import annotations

import numpy as np
import pytest

from robot import plotting
from robot.world import hallway_world


def test_world_polylines_is_public():
    world = hallway_world()
    lines = plotting.world_polylines(world)
    assert "world_polylines" in plotting.__all__
    assert not hasattr(plotting, "_world_polylines")  # the old alias is gone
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


def _rows():
    # the 2-SRU level's trials equal the 8-SRU level's: both lines must still show
    return [
        {"srus": 8, "start_angle_deg": 30.0, "trials_used": [3, 100, 5, 100, 7],
         "success": [True, False, True, True, True], "max_trials": 100},
        {"srus": 4, "start_angle_deg": 30.0, "trials_used": [4, 9, 100, 100, 6],
         "success": [True, True, False, False, True], "max_trials": 100},
        {"srus": 2, "start_angle_deg": 30.0, "trials_used": [3, 100, 5, 100, 7],
         "success": [True, False, True, True, True], "max_trials": 100},
    ]


def _level_lines(ax):
    return {line.get_label().split(",")[0]: line for line in ax.get_lines()
            if "SRUs" in line.get_label()}


def test_refinement_figure_draws_failures_apart_from_passes():
    fig = plotting.plot_refinement_trials(_rows())
    ax = fig.axes[0]
    levels = _level_lines(ax)
    failures = [line for line in ax.get_lines() if line.get_marker() == "x"]
    assert all(line.get_linestyle() == "None" for line in failures)  # points, no line
    # one failure artist per level with failures, as many points as failed tests
    assert sorted(len(line.get_ydata()) for line in failures) == [1, 1, 2]
    assert all(set(line.get_ydata()) == {100} for line in failures)
    # passes: the level's own marker, never the failure's; a pass at the cap is a pass
    assert all(line.get_marker() not in ("x", "None", "", None) for line in levels.values())
    assert sorted(levels["8 SRUs"].get_ydata()) == [3, 5, 7, 100]
    # the legend says what the failure marker means
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("failed") and "100 trials" in t for t in texts), texts


def test_refinement_figure_shows_every_level_even_when_equal():
    fig = plotting.plot_refinement_trials(_rows())
    ax = fig.axes[0]
    levels = _level_lines(ax)
    assert set(levels) == {"8 SRUs", "4 SRUs", "2 SRUs"}
    markers = {name: line.get_marker() for name, line in levels.items()}
    assert len(set(markers.values())) == 3, markers
    eight, two = levels["8 SRUs"], levels["2 SRUs"]
    assert list(eight.get_ydata()) == list(two.get_ydata())
    assert not np.allclose(eight.get_xdata(), two.get_xdata())  # offset, so both show
    assert all(line.get_visible() and line.get_markersize() > 0 for line in levels.values())
    assert two.get_zorder() > eight.get_zorder()  # the smaller marker above the larger
    assert two.get_markersize() < eight.get_markersize()


def test_refinement_figure_needs_the_success_flags():
    rows = [{k: v for k, v in _rows()[0].items() if k != "success"}]
    with pytest.raises(ValueError, match=r"row 0 has no \['success'\]"):
        plotting.plot_refinement_trials(rows)


def _overlaps(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def test_trajectory_legend_covers_no_path_end(tmp_path):
    world, traj = _hallway_run()
    labels = [f"run {k}" for k in range(5)]
    fig = plotting.plot_trajectories(world, [traj] * 5, tmp_path / "f.png", labels=labels)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    legends = [a.get_legend() for a in fig.axes if a.get_legend() is not None]
    assert len(legends) == 1
    box = legends[0].get_window_extent(renderer)
    assert [t.get_text() for t in legends[0].get_texts()] == labels
    assert not _overlaps(box, ax.get_window_extent(renderer))  # outside the map's axes
    ends = ax.transData.transform(np.c_[traj.x[-1:], traj.y[-1:]])
    assert not any(box.contains(x, y) for x, y in ends)
