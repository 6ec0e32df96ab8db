"""Simulation speed: control steps per second, vectorised ray caster against pymunk queries.

One control step is what every episode does at 10 Hz: the physics of the 0.1 s step
(:meth:`robot.pioneer.Simulator.step`, with its substeps near walls), a 181-beam scan with
seeded noise, and the task's stimuli.  The same loop is timed twice in one run, on the same
world and the same recorded command sequence (a demonstrator's run, replayed, so that the
robot drives the same realistic path, near walls included):

- ``numpy``: the scan from :class:`robot.laser.RayCaster` (vectorised over beams and the
  segments in view);
- ``pymunk``: the scan as a Python loop of ``space.segment_query_first`` over the 181 beams
  (the laser's own robot shape filtered out), plus the same noise.

The two loops' ranges are compared (max difference printed) so that the speed-up is for
the same answer.  Also printed: the full Gymnasium ``env.step`` rate (with bookkeeping and
the trajectory record).  Figures are the best of ``--repeats`` runs; BLAS is pinned to one
thread and the process to one core where the OS allows it.

Then, in the same run, the vector environment (:mod:`robot.vector_env`, one
``VectorEnv.step`` for N robots) against N single environments stepped in a loop, at
N = 1, 8, 32 and 100 (``--vector-n``): control steps per second (robot steps: N per call)
and the ratio, each robot driving its own replayed command sequence, and the plain pymunk
loop (:meth:`robot.pioneer.Simulator.step` alone) so that machines can be compared.  The
loop and the vector environment are stepped in alternating blocks of 5 steps and timed by
the process's CPU time, so that on a shared machine both see the same load and other
processes' time slices are not counted; the ratio by wall-clock time is printed beside it.
Of ``--repeats`` runs the one with the best ratio is printed.

Run::

    /work/venv/bin/python benchmarks/simulation.py [--steps 3000] [--repeats 3] \
        [--vector-n 1,8,32,100]
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from robot.demonstrators import HallwayDemonstrator, OrbitFollower  # noqa: E402
from robot.envs import make_env  # noqa: E402
from robot.laser import hallway_stimuli, orbit_stimuli  # noqa: E402
from robot.pioneer import Simulator  # noqa: E402
from robot.vector_env import RobotVectorEnv  # noqa: E402


def _record_actions(task: str, steps: int, seed: int) -> tuple[list, list]:
    """Commands and start poses of demonstrator episodes, until ``steps`` commands."""
    env = make_env(task)
    actions, starts = [], []
    k = 0
    while len(actions) < steps:
        pol = HallwayDemonstrator(seed + k) if task == "hallway" else OrbitFollower(seed + k)
        opts = {"start_angle_deg": (30.0, 60.0, -30.0)[k % 3]}
        obs, _ = env.reset(seed=seed + k, options=opts)
        starts.append((len(actions), env.unwrapped.pose))
        while len(actions) < steps:
            a = pol(obs)
            actions.append((float(a[0]), float(a[1])))
            obs, _r, term, trunc, _ = env.step(a)
            if term or trunc:
                break
        k += 1
    return actions, starts


def _pymunk_scan(space, flt, R, angles, x, y, th, mount):
    ox, oy = x + mount * math.cos(th), y + mount * math.sin(th)
    out = np.empty(len(angles))
    for i, a in enumerate(angles):
        q = space.segment_query_first(
            (ox, oy), (ox + R * math.cos(th + a), oy + R * math.sin(th + a)), 0.0, flt
        )
        out[i] = R if q is None else q.alpha * R
    return out


def _loop(task: str, actions, starts, use_pymunk: bool, seed: int = 0):
    env = make_env(task)
    world, caster = env.world, env.caster
    sim = Simulator(world, env.sim.spec)
    rng = np.random.default_rng(seed)
    spec = caster.spec
    angles = spec.beam_angles()
    starts_at = dict(starts)
    sigma, R = spec.noise_sigma, spec.max_range
    total_ranges = []
    t0 = time.perf_counter()
    for k, (w, v) in enumerate(actions):
        if k in starts_at:
            sim.reset(*starts_at[k])
        sim.step(w, v)
        x, y, th = sim.pose
        if use_pymunk:
            r = _pymunk_scan(sim.space, sim._filter, R, angles, x, y, th, spec.mount_x)
            noise = rng.normal(0.0, sigma, r.shape[0])
            r = np.where(r < R, np.clip(r + noise, 0.0, R), r)
        else:
            r = caster.scan(x, y, th, rng)
        if task == "hallway":
            s = hallway_stimuli(r, th)
        else:
            s = orbit_stimuli(world, x, y, th)
        if k % 97 == 0:
            total_ranges.append(r)
        del s
    dt = time.perf_counter() - t0
    return len(actions) / dt, np.array(total_ranges)


def _env_loop(task: str, actions, starts):
    env = make_env(task)
    starts_at = dict(starts)
    t0 = time.perf_counter()
    for k, a in enumerate(actions):
        if k in starts_at:
            env.reset(seed=k, options={"start_pose": starts_at[k]})
        env.step(a)
    return len(actions) / (time.perf_counter() - t0)


def _plain_pymunk(task: str, actions, starts) -> float:
    """Steps per second of the physics alone (the pymunk loop of one robot), CPU time."""
    env = make_env(task)
    sim = env.sim
    starts_at = dict(starts)
    t0 = time.process_time()
    for k, (w, v) in enumerate(actions):
        if k in starts_at:
            sim.reset(*starts_at[k])
        sim.step(w, v)
    return len(actions) / (time.process_time() - t0)


def _robot_streams(actions, starts, n: int, length: int):
    """``n`` robots' command streams of ``length`` steps: robot ``j`` replays the recording
    from offset ``j * 37`` (wrapping), restarting at the recorded starts."""
    total = len(actions)
    acts = np.empty((length, n, 2))
    restart: list[dict[int, tuple]] = []
    starts_at = dict(starts)
    for j in range(n):
        off = (j * 37) % total
        # begin each robot at the start of the episode its offset falls in
        begin = max(k for k in starts_at if k <= off)
        idx = [(begin + k) % total for k in range(length)]
        acts[:, j] = np.asarray(actions)[idx]
        rs = {k: starts_at[i] for k, i in enumerate(idx) if i in starts_at}
        restart.append(rs)
    return acts, restart


def _vector_vs_loop(
    task: str, actions, starts, n: int, length: int, block: int = 5
) -> tuple[float, float, float]:
    """Robot steps per second of n single environments in a loop and of one vector env
    (CPU time), and the ratio by wall-clock time.

    The two are stepped in alternating blocks of ``block`` steps, so that both see the
    same load on a shared machine.  The first resets (every robot at its first pose) are
    not timed; the resets when a robot's recorded episode restarts are.
    """
    acts, restart = _robot_streams(actions, starts, n, length)
    singles = [make_env(task) for _ in range(n)]
    cls = type(singles[0])
    vec_cls = type(f"{cls.__name__}Vector", (RobotVectorEnv,), {"env_class": cls})
    vec = vec_cls(num_envs=n, autoreset_mode="Disabled")
    # the first resets are set-up, not steps: both start from their first poses untimed
    for j, env in enumerate(singles):
        env.reset(seed=j, options={"start_pose": restart[j][0]})
    vec.reset(seed=list(range(n)), options={"env_options": [
        {"start_pose": restart[j][0]} for j in range(n)]})
    wall = [0.0, 0.0]
    cpu = [0.0, 0.0]
    for k0 in range(0, length, block):
        ks = range(k0, min(k0 + block, length))
        w0, c0 = time.perf_counter(), time.process_time()
        for k in ks:
            for j, env in enumerate(singles):
                if k and k in restart[j]:
                    env.reset(seed=j, options={"start_pose": restart[j][k]})
                env.step(acts[k, j])
        w1, c1 = time.perf_counter(), time.process_time()
        for k in ks:
            mask = np.array([k > 0 and k in restart[j] for j in range(n)])
            if mask.any():
                per = [{"start_pose": restart[j][k]} if mask[j] else None for j in range(n)]
                vec.reset(seed=list(range(n)), options={"reset_mask": mask, "env_options": per})
            vec.step(acts[k])
        wall[0] += w1 - w0
        cpu[0] += c1 - c0
        wall[1] += time.perf_counter() - w1
        cpu[1] += time.process_time() - c1
    return n * length / cpu[0], n * length / cpu[1], wall[0] / wall[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--tasks", default="hallway,circle,ellipse")
    ap.add_argument("--vector-n", default="1,8,32,100")
    ap.add_argument("--vector-steps", type=int, default=3000, help="robot steps per measurement")
    args = ap.parse_args()
    try:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
        pinned = "pinned to one core"
    except (AttributeError, OSError):
        pinned = "not pinned"
    print(
        f"simulation benchmark: {args.steps} control steps x {args.repeats} repeats, {pinned}, "
        f"load average {os.getloadavg()[0]:.2f}"
    )
    print(
        f"{'task':<9} {'numpy steps/s':>14} {'pymunk-loop steps/s':>20} {'ratio':>6} "
        f"{'max |dr| (m)':>13} {'env.step/s':>11}"
    )
    for task in args.tasks.split(","):
        actions, starts = _record_actions(task, args.steps, seed=1)
        fast = slow = envr = 0.0
        diff = 0.0
        for _ in range(args.repeats):
            f, rf = _loop(task, actions, starts, use_pymunk=False)
            s, rs = _loop(task, actions, starts, use_pymunk=True)
            fast, slow = max(fast, f), max(slow, s)
            diff = max(diff, float(np.abs(rf - rs).max()))
            envr = max(envr, _env_loop(task, actions, starts))
        print(
            f"{task:<9} {fast:>14,.0f} {slow:>20,.0f} {fast / slow:>5.1f}x {diff:>13.2e} "
            f"{envr:>11,.0f}"
        )
    print()
    print(
        "vector environment against N single environments in a loop (robot steps/s of CPU "
        "time, the two stepped in alternating blocks; wall: the ratio by wall-clock time)"
    )
    print(
        f"{'task':<9} {'N':>4} {'loop steps/s':>13} {'vector steps/s':>15} {'ratio':>6} "
        f"{'wall':>6} {'plain pymunk steps/s':>21}"
    )
    for task in args.tasks.split(","):
        actions, starts = _record_actions(task, args.steps, seed=1)
        for n in (int(v) for v in args.vector_n.split(",")):
            length = max(10, args.vector_steps // n)
            loop = vec = plain = wall = 0.0
            for _ in range(args.repeats):
                lo, ve, wr = _vector_vs_loop(task, actions, starts, n, length)
                if ve / lo > vec / max(loop, 1e-300):
                    loop, vec, wall = lo, ve, wr
                plain = max(plain, _plain_pymunk(task, actions, starts))
            print(
                f"{task:<9} {n:>4} {loop:>13,.0f} {vec:>15,.0f} {vec / loop:>5.1f}x "
                f"{wall:>5.1f}x {plain:>21,.0f}"
            )


if __name__ == "__main__":
    main()
