"""Pictures of runs: trajectories over the map (matplotlib, Agg) and fast RGB frames (numpy).

:func:`plot_trajectories` draws in the manner of the paper's figures: the map's walls and
obstacles in black, the robot's footprint every couple of seconds along its path, start
and end marked.  It uses a bare :class:`matplotlib.figure.Figure` with the Agg canvas, so
it never touches pyplot's global state or the user's backend.

:func:`render_frame` rasterises a frame with numpy only (for ``render_mode="rgb_array"``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from rulebase.files import atomic_path
from rulebase.types import FloatArray

from .pioneer import PioneerSpec
from .trajectory import Trajectory
from .world import World

__all__ = ["plot_refinement_trials", "plot_trajectories", "render_frame", "robot_outline",
           "save_figure", "world_polylines"]


def robot_outline(x: float, y: float, theta: float, spec: PioneerSpec | None = None) -> FloatArray:
    """Corners of the robot's footprint, shape (5, 2) (closed)."""
    s = spec or PioneerSpec()
    hl, hw = 0.5 * s.length, 0.5 * s.width
    c = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw], [hl, hw]])
    ct, st = math.cos(theta), math.sin(theta)
    return np.column_stack([x + c[:, 0] * ct - c[:, 1] * st, y + c[:, 0] * st + c[:, 1] * ct])


def world_polylines(world: World) -> list[FloatArray]:
    """The map as polylines: each wall segment, each circle (73 points, closed) and each
    polygon (closed), each an array of shape (n, 2)."""
    lines = [np.array([[a, b], [c, d]]) for a, b, c, d in world.segments]
    for cx, cy, r in world.circles:
        t = np.linspace(0.0, 2.0 * math.pi, 73)
        lines.append(np.column_stack([cx + r * np.cos(t), cy + r * np.sin(t)]))
    for verts in world.polygons:
        v = np.array(verts)
        lines.append(np.vstack([v, v[:1]]))
    return lines


def save_figure(fig: Any, path: str | Path, **savefig_kw: Any) -> Path:
    """Write ``fig`` to ``path`` whole or not at all.

    The figure is written to a temporary name in ``path``'s folder (with the same suffix, so
    the format chosen by suffix is the same) and renamed to ``path`` when complete; if
    writing fails, ``path`` is untouched and the temporary file removed.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
        Where to write it; the suffix chooses the format (``.png``, ``.pdf``, ``.svg``, ...).
    **savefig_kw
        Passed to ``fig.savefig`` (``dpi``, ``bbox_inches``, ...).

    Returns
    -------
    Path
        ``path``.
    """
    target = Path(path)
    fmt = savefig_kw.pop("format", None) or target.suffix.lstrip(".").lower() or None
    with atomic_path(target) as tmp:
        fig.savefig(tmp, format=fmt, **savefig_kw)
    return target


def plot_trajectories(
    world: World,
    trajectories: Trajectory | Sequence[Trajectory],
    path: str | Path | None = None,
    labels: Sequence[str] | None = None,
    title: str | None = None,
    robot_every: float = 2.0,
    spec: PioneerSpec | None = None,
    dpi: int = 120,
) -> Any:
    """Draw trajectories over the map.

    Parameters
    ----------
    world : World
    trajectories : Trajectory or sequence of Trajectory
    path : str or Path, optional
        Write the figure there, whole or not at all (:func:`save_figure`; format by suffix,
        e.g. ``.png``).
    labels : sequence of str, optional
        Legend entries, one per trajectory, drawn below the map (outside the axes, so the
        legend covers no path).
    title : str, optional
    robot_every : float
        Seconds between drawn footprints (0: none).
    spec : PioneerSpec, optional
        The robot's size for the footprints.
    dpi : int

    Returns
    -------
    matplotlib.figure.Figure
        The map is ``fig.axes[0]``; with labels, the legend is in ``fig.axes[1]``.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    trajs = [trajectories] if isinstance(trajectories, Trajectory) else list(trajectories)
    xmin, ymin, xmax, ymax = world.bounds
    w, h = xmax - xmin, ymax - ymin
    width = 10.0 if w >= h else 6.0
    height = max(2.5, min(8.0, width * h / w + 0.8))
    ncol = 3 if width >= 10.0 else 2
    legend_h = 0.25 * math.ceil(len(labels) / ncol) + 0.15 if labels else 0.0
    fig = Figure(figsize=(width, height + legend_h), dpi=dpi)
    FigureCanvasAgg(fig)
    if labels:  # the legend in an axes of its own below the map, so it covers no path
        ax, legend_ax = fig.subplots(2, 1, height_ratios=[height, legend_h])
        legend_ax.set_axis_off()
    else:
        ax, legend_ax = fig.add_subplot(1, 1, 1), None
    for line in world_polylines(world):
        ax.plot(line[:, 0], line[:, 1], color="black", lw=1.5)
    if world.hallway is not None:
        hw = world.hallway
        yf = -0.5 * hw.width - hw.finish_depth
        ax.plot([hw.length - hw.width, hw.length], [yf, yf], color="0.5", lw=1, ls="--")
    colors = ["tab:blue", "tab:red", "tab:green", "tab:orange", "tab:purple", "tab:brown"]
    for k, tr in enumerate(trajs):
        col = colors[k % len(colors)]
        lab = labels[k] if labels is not None and k < len(labels) else None
        ax.plot(tr.x, tr.y, color=col, lw=1.2, label=lab)
        if robot_every > 0 and tr.t.size:
            nxt = 0.0
            for i in range(tr.t.size):
                if tr.t[i] + 1e-9 >= nxt:
                    o = robot_outline(tr.x[i], tr.y[i], tr.theta[i], spec)
                    ax.plot(o[:, 0], o[:, 1], color=col, lw=0.6, alpha=0.6)
                    nxt = tr.t[i] + robot_every
        ax.plot(tr.x[:1], tr.y[:1], "o", color=col, ms=4)
        ax.plot(tr.x[-1:], tr.y[-1:], "s", color=col, ms=4)
    ax.set_aspect("equal")
    ax.set_xlim(xmin - 0.3, xmax + 0.3)
    ax.set_ylim(ymin - 0.3, ymax + 0.3)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    if title:
        ax.set_title(title)
    if legend_ax is not None:
        handles, texts = ax.get_legend_handles_labels()
        legend_ax.legend(handles, texts, loc="center", ncol=ncol, fontsize=8, frameon=False)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


_LEVEL_MARKERS = ("o", "s", "^", "D", "v", "P", "<", ">", "h", "*")
_FAILED_MARKER = "x"


def plot_refinement_trials(
    rows: Sequence[dict[str, Any]],
    path: str | Path | None = None,
    title: str = "AHC refinement: trials per test",
    dpi: int = 110,
) -> Any:
    """Trials to pass of each refinement test, one line per level, failed tests apart.

    Each row's passed tests are sorted by the trials they took and drawn as a line with the
    level's own marker; its failed tests (no success within the trial cap) follow them,
    drawn at the cap with an ``x`` and no line, so a failure never reads as a pass at the cap.
    The levels are offset a little along the test axis, with markers of decreasing size
    (the smallest on top), so that levels with equal trials all show.  The legend is
    outside the axes, on the right.

    Parameters
    ----------
    rows : sequence of dict
        One per level and start angle, with ``srus`` (int), ``start_angle_deg`` (float),
        ``trials_used`` (one int per test: the trial of the first success, or the cap),
        ``success`` (one bool per test) and ``max_trials`` (the cap).
    path : str or Path, optional
        Write the figure there, whole or not at all (:func:`save_figure`).
    title : str
    dpi : int

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    needed = ("srus", "start_angle_deg", "trials_used", "success", "max_trials")
    for i, row in enumerate(rows):
        missing = [k for k in needed if k not in row]
        if missing:
            raise ValueError(f"plot_refinement_trials: expected rows with {list(needed)}, but "
                             f"row {i} has no {missing}")
        if len(row["trials_used"]) != len(row["success"]):
            raise ValueError(f"plot_refinement_trials: expected one success flag per test, but "
                             f"row {i} has {len(row['trials_used'])} tests and "
                             f"{len(row['success'])} flags")
    fig = Figure(figsize=(8.0, 3.8), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    colors = ["tab:blue", "tab:red", "tab:green", "tab:orange", "tab:purple", "tab:brown",
              "tab:pink", "tab:gray", "tab:olive", "tab:cyan"]
    n = len(rows)
    handles = []
    for k, row in enumerate(rows):
        col, marker = colors[k % len(colors)], _LEVEL_MARKERS[k % len(_LEVEL_MARKERS)]
        dx = 0.1 * (k - 0.5 * (n - 1))
        ms = 4.0 + 1.5 * (n - 1 - k)
        passed = sorted(int(t) for t, ok in zip(row["trials_used"], row["success"], strict=True)
                        if ok)
        failed = len(row["success"]) - len(passed)
        label = (f"{row['srus']} SRUs, {row['start_angle_deg']:g} deg: "
                 f"{len(passed)}/{len(row['success'])} pass")
        xs = np.arange(1, len(passed) + 1) + dx
        (line,) = ax.plot(xs, passed, color=col, marker=marker, ms=ms, mfc="none", lw=1.0,
                          zorder=2 + k, label=label)
        handles.append(line)
        if failed:
            xf = np.arange(len(passed) + 1, len(passed) + failed + 1) + dx
            ax.plot(xf, [row["max_trials"]] * failed, color=col, marker=_FAILED_MARKER,
                    ls="none", ms=7, mew=1.5, zorder=2 + n + k)
    caps = sorted({int(row["max_trials"]) for row in rows})
    for cap in caps:
        ax.axhline(cap, color="0.5", ls=":", lw=1.0, zorder=1)
    if any(not all(row["success"]) for row in rows):
        handles.append(Line2D([], [], color="0.3", marker=_FAILED_MARKER, ls="none", ms=7,
                              mew=1.5, label=f"failed (no success in {'/'.join(map(str, caps))} "
                              "trials), drawn at the cap"))
    ax.set_xlabel("test (passes sorted by trials, then failures)")
    ax.set_ylabel("trials to pass")
    ax.set_title(title)
    if handles:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                  borderaxespad=0.0, fontsize=7)
    fig.tight_layout()
    if path is not None:
        save_figure(fig, path)
    return fig


def _draw_polyline(
    img: np.ndarray, pts: FloatArray, color: tuple[int, int, int], to_px: Any, step: float
) -> None:
    if pts.shape[0] < 2:
        return
    seg = np.diff(pts, axis=0)
    length = np.hypot(seg[:, 0], seg[:, 1])
    samples = [pts[:1]]
    for i in range(seg.shape[0]):
        k = max(2, int(length[i] / step) + 2)
        u = np.linspace(0.0, 1.0, k)[:, None]
        samples.append(pts[i] + u * seg[i])
    p = np.vstack(samples)
    c, r = to_px(p)
    ok = (r >= 0) & (r < img.shape[0]) & (c >= 0) & (c < img.shape[1])
    img[r[ok], c[ok]] = color


def render_frame(
    world: World,
    pose: tuple[float, float, float],
    hits: FloatArray | None = None,
    path: FloatArray | None = None,
    spec: PioneerSpec | None = None,
    scale: float = 40.0,
) -> np.ndarray:
    """An RGB frame of the world, the robot, its laser hits and its path.

    Parameters
    ----------
    world : World
    pose : (x, y, theta)
    hits : ndarray of shape (n_beams, 2), optional
        Laser end points.
    path : ndarray of shape (n, 2), optional
        The path so far.
    spec : PioneerSpec, optional
    scale : float
        Pixels per metre.

    Returns
    -------
    ndarray of shape (H, W, 3), dtype uint8
    """
    xmin, ymin, xmax, ymax = world.bounds
    pad = 0.3
    W = math.ceil((xmax - xmin + 2 * pad) * scale)
    H = math.ceil((ymax - ymin + 2 * pad) * scale)
    img = np.full((H, W, 3), 255, dtype=np.uint8)

    def to_px(p: FloatArray) -> tuple[np.ndarray, np.ndarray]:
        c = np.floor((p[:, 0] - xmin + pad) * scale).astype(np.intp)
        r = np.floor((ymax + pad - p[:, 1]) * scale).astype(np.intp)
        return c, r

    step = 0.5 / scale
    for line in world_polylines(world):
        _draw_polyline(img, line, (0, 0, 0), to_px, step)
    if path is not None and len(path) > 1:
        _draw_polyline(img, np.asarray(path, dtype=np.float64), (31, 119, 180), to_px, step)
    if hits is not None:
        c, r = to_px(np.asarray(hits, dtype=np.float64))
        ok = (r >= 0) & (r < H) & (c >= 0) & (c < W)
        img[r[ok], c[ok]] = (214, 39, 40)
    x, y, th = pose
    _draw_polyline(img, robot_outline(x, y, th, spec), (44, 160, 44), to_px, step)
    s = spec or PioneerSpec()
    nose = np.array(
        [[x, y], [x + 0.5 * s.length * math.cos(th), y + 0.5 * s.length * math.sin(th)]]
    )
    _draw_polyline(img, nose, (44, 160, 44), to_px, step)
    return img
