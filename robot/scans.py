"""Laser scans of any laser on the task's beams, and the hallway's direction from a scan.

Pure numpy: no simulator, no ROS.  Used by the bag reader (:mod:`robot.bags`) and by the
controller that runs on a robot (:mod:`robot.controller`).

- :func:`task_ranges` maps a scan of any angular range and resolution onto the task's
  beams (:class:`robot.laser.LaserSpec`: the LMS-200's 181 beams over 180 degrees, 8 m).
  Each task beam takes the range of the recorded beam nearest to it in angle; the scan
  must cover every task beam to within half its angle increment, else a
  :class:`~rulebase.errors.FormatError` says which angles it covers.  A recorded range
  that is NaN, infinite, below the scan's ``range_min`` or above its ``range_max`` is the
  laser's no-return, read as the task's maximum range (what the simulated laser reads
  for a beam that hits nothing); ranges beyond the task's maximum are clipped to it.
- :func:`wall_heading` is the robot's heading relative to the hallway from the scan's
  wall lines: a Hough vote over directions and offsets finds the dominant lines, and a
  total-least-squares fit to the inliers of the strongest one refines its direction.
"""

from __future__ import annotations

import math

import numpy as np

from rulebase.errors import FormatError
from rulebase.types import FloatArray

from .laser import LaserSpec, wrap_angle

__all__ = ["scan_angles", "task_ranges", "wall_heading"]

_DEG = math.pi / 180.0


def scan_angles(angle_min: float, angle_increment: float, n: int) -> FloatArray:
    """The beam angles of a ROS ``LaserScan``: ``angle_min + i * angle_increment``."""
    return float(angle_min) + float(angle_increment) * np.arange(int(n), dtype=np.float64)


def task_ranges(
    ranges: FloatArray,
    angles: FloatArray,
    range_min: float = 0.0,
    range_max: float = math.inf,
    spec: LaserSpec | None = None,
    where: str = "scan",
) -> FloatArray:
    """The scan's ranges on the task's beams, shape ``(spec.n_beams,)``, right to left.

    Parameters
    ----------
    ranges : array of shape (n,)
        The recorded ranges (m).
    angles : array of shape (n,)
        Their beam angles (rad, relative to the laser's forward direction, counter-clockwise
        positive), evenly spaced in either direction.
    range_min, range_max : float
        The laser's valid interval; ranges outside it are no-returns.
    spec : LaserSpec, optional
        The task's laser (default: the LMS-200 of the simulation).
    where : str
        How an error names the scan (``"/scan at 3.200 s"``).

    Returns
    -------
    ndarray of shape (spec.n_beams,)
        Ranges in ``[0, spec.max_range]``; no-returns read ``spec.max_range``.

    Raises
    ------
    FormatError
        Shapes that differ, too few beams, uneven angles, or a scan that does not cover
        the task's beams.

    Examples
    --------
    >>> a = np.radians(np.linspace(-135, 135, 360))
    >>> r = task_ranges(np.full(360, 2.0), a)
    >>> r.shape, float(r[90])
    ((181,), 2.0)
    """
    spec = spec or LaserSpec()
    r = np.asarray(ranges, dtype=np.float64).reshape(-1)
    a = np.asarray(angles, dtype=np.float64).reshape(-1)
    if r.shape != a.shape or r.size < 2:
        raise FormatError(f"{where}: expected ranges and angles of one length >= 2, but got "
                          f"{r.size} ranges and {a.size} angles")
    if not np.isfinite(a).all():
        raise FormatError(f"{where}: expected finite beam angles, but got NaN or infinities")
    step = np.diff(a)
    inc = float(np.median(step))
    if inc == 0.0 or not np.allclose(step, inc, rtol=1e-3, atol=1e-9):
        raise FormatError(f"{where}: expected evenly spaced beam angles, but got increments "
                          f"from {step.min():.6g} to {step.max():.6g} rad")
    if inc < 0.0:  # a laser scanning clockwise (mounted upside down): right to left
        r, a, inc = r[::-1], a[::-1], -inc
    want = spec.beam_angles()
    lo, hi = a[0] - 0.5 * inc, a[-1] + 0.5 * inc
    tol = 1e-6
    if want[0] < lo - tol or want[-1] > hi + tol:
        raise FormatError(
            f"{where}: expected beams covering {math.degrees(want[0]):.1f} to "
            f"{math.degrees(want[-1]):.1f} degrees (the task's {spec.n_beams} beams), but "
            f"the scan covers {math.degrees(a[0]):.1f} to {math.degrees(a[-1]):.1f} degrees "
            f"in {r.size} beams")
    idx = np.clip(np.rint((want - a[0]) / inc).astype(np.int64), 0, r.size - 1)
    out = r[idx]
    with np.errstate(invalid="ignore"):
        no_return = ~np.isfinite(out) | (out < range_min) | (out > range_max)
    out = np.where(no_return, spec.max_range, out)
    np.clip(out, 0.0, spec.max_range, out=out)
    return out


def wall_heading(
    ranges: FloatArray,
    angles: FloatArray,
    max_range: float = 8.0,
    previous: float | None = None,
    resolution_deg: float = 1.0,
    tolerance: float = 0.05,
) -> float | None:
    """The robot's heading relative to the hallway from the walls in a scan (rad).

    The beams that returned (range below ``max_range``) are points in the laser's frame.
    Every direction ``phi`` in [-90, 90) degrees (steps of ``resolution_deg``) votes the
    points into bins of ``tolerance`` metres along its normal; the direction whose two
    fullest bins (the two walls) hold the most points wins, and a total-least-squares fit
    to the points within ``tolerance`` of its fullest bin refines it.  The hallway then runs
    along ``phi`` seen from the robot, so the heading relative to it is ``-phi``.

    A line's direction is known only up to a half turn, and a hallway's end wall or its
    turn is a line at right angles: without ``previous`` the heading is taken in
    [-90, 90) degrees; with it, the one of ``-phi + k * 90 deg`` nearest ``previous``
    (so a sequence of scans follows the robot through a turn, as the simulation's
    heading relative to the hallway's first leg does).

    Parameters
    ----------
    ranges, angles : array of shape (n,)
        Ranges (m) and beam angles (rad) of one scan.
    max_range : float
        Ranges at or beyond it are no-returns and are left out.
    previous : float, optional
        The heading of the scan before (rad).
    resolution_deg : float
        Step of the direction search (degrees).
    tolerance : float
        Width of a line (m): bins of the vote and inliers of the fit.

    Returns
    -------
    float or None
        The heading (rad), or None when fewer than 10 beams returned.

    Examples
    --------
    >>> a = np.radians(np.arange(-90.0, 90.5, 1.0))
    >>> # walls 1 m to either side, the robot turned 20 degrees to the left of them
    >>> th = np.radians(20.0)
    >>> with np.errstate(divide="ignore"):
    ...     r = np.abs(1.0 / np.sin(a + th))
    >>> r = np.where(np.isfinite(r), np.minimum(r, 8.0), 8.0)
    >>> round(math.degrees(wall_heading(r, a)), 1)
    20.0
    """
    r = np.asarray(ranges, dtype=np.float64).reshape(-1)
    a = np.asarray(angles, dtype=np.float64).reshape(-1)
    ok = np.isfinite(r) & (r < max_range) & (r > 0.0)
    if int(ok.sum()) < 10:
        return None
    px, py = r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])
    phis = np.arange(-90.0, 90.0, resolution_deg) * _DEG
    # offsets along each direction's normal (-sin phi, cos phi): shape (n_phi, n_points)
    off = np.outer(-np.sin(phis), px) + np.outer(np.cos(phis), py)
    bins = np.floor(off / tolerance).astype(np.int64)
    best, best_score, best_bin = 0, -1, 0
    for i in range(phis.size):
        values, counts = np.unique(bins[i], return_counts=True)
        order = np.argsort(counts)[::-1]
        score = int(counts[order[:2]].sum())
        if score > best_score:
            best, best_score, best_bin = i, score, int(values[order[0]])
    phi = float(phis[best])
    # refine: total least squares on the points of the strongest line (and its neighbours)
    inl = np.abs(bins[best] - best_bin) <= 1
    if int(inl.sum()) >= 3:
        q = np.column_stack([px[inl], py[inl]])
        q = q - q.mean(axis=0)
        _u, _s, vt = np.linalg.svd(q, full_matrices=False)
        dx, dy = float(vt[0, 0]), float(vt[0, 1])
        fit = math.atan2(dy, dx)
        # the same line as phi, up to a half turn
        fit = (fit - phi + 0.5 * math.pi) % math.pi - 0.5 * math.pi + phi
        phi = fit
    heading = wrap_angle(-phi)
    if previous is None:
        return (heading + 0.5 * math.pi) % math.pi - 0.5 * math.pi
    k = round((float(previous) - heading) / (0.5 * math.pi))
    return heading + k * 0.5 * math.pi
