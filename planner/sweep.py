"""Sweeps of independent seeded tests of :func:`planner.refine` over any Executor.

A *test* is one call of :func:`~planner.ahc.refine` from the given skill with its own seed;
:func:`run_tests` runs ``n_tests`` of them over a :class:`concurrent.futures.Executor` and
reports the paper's statistics (achievement rate, mean and variance of the trials used).

Seeds.  Test ``i`` of a sweep with seed ``s`` uses the integer
``SeedSequence(s).spawn(n_tests)[i].generate_state(1, numpy.uint64)[0]`` (see
:func:`sweep_seeds`), so a result depends only on ``(s, i)``, never on the executor, the
number of workers or the chunking; each test also builds its own environment.

Lockstep.  The tests of one chunk run one after the other by :func:`~planner.ahc.refine`,
or, when their environments offer a vector environment over themselves (the robot's tasks:
``RobotEnv.lockstep``), together: each test is a generator of requests
(:func:`~planner.ahc.refine_steps`), and every round resets the robots that asked for it
and steps those that asked to step, in one call each.  A test's requests are answered with
the values its own environment would give, so its result is the same bit for bit.  Under
the options :func:`planner.lockstep.refine_lockstep` covers (the experiments' critic over
the SRUs and stimulus terms), the tests' AHC arithmetic is stacked too, one numpy pass over
the chunk's tests for each step (the same values per test).

Executors.  :func:`make_executor` gives a local process pool (the default), an in-process
serial executor (``workers=0``), or a Dask cluster's executor when a scheduler address is
named (the optional ``dask`` extra; ``"local"`` starts a ``LocalCluster``).  Dask's traps
(research/ecosystem.md section 5) are handled here: the executor is made with
``pure=False`` (with the default ``pure=True`` identical calls would be computed once), the
local cluster's HTTP server takes a free port (``dashboard_address=":0"``: with None the
scheduler still binds 8787, which clashes with any other cluster), and the workers must
be able to import the module of the environment factory (install the project on every
node; ``functools.partial(gymnasium.make, "robot:fuzzy_skills/HallwayPass-v0")`` makes
the worker import ``robot``, which registers the ids).
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import math
import os
from collections.abc import Callable, Generator, Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from rulebase.constraints import Interval, check, validate
from rulebase.skill import Skill

from .ahc import RefineParams, RefineResult, bind_for_refine, refine, refine_steps
from .lockstep import refine_lockstep

__all__ = ["InlineExecutor", "PendingSweep", "SweepStats", "make_executor", "run_tests",
           "start_tests", "sweep_seeds"]


@dataclass(frozen=True, slots=True)
class SweepStats:
    """Statistics of a sweep of independent tests.

    Attributes
    ----------
    results : tuple of RefineResult
        One per test, in test order.  Test 0 and the successful tests keep their tuned
        skill; the others' ``skill`` is None, to keep the results small.
    achievement_rate : float
        Fraction of tests that succeeded within ``max_trials``.
    trials_mean : float
        Mean of ``trials_used`` over the successful tests (NaN if none succeeded).
    trials_var : float
        Population variance (``ddof=0``) of ``trials_used`` over the successful tests (NaN if
        none succeeded; 0 for one).  The paper's "variance" is not defined further; its
        square root is :attr:`trials_std`.
    n_tests : int
    max_trials : int
    seed : int
        The sweep's seed.
    skills : tuple of (Skill or None), optional
        With ``run_tests(..., keep_skills=True)``: every test's tuned skill, in test order,
        None for a test that failed; None otherwise.
    """

    results: tuple[RefineResult, ...]
    achievement_rate: float
    trials_mean: float
    trials_var: float
    n_tests: int
    max_trials: int
    seed: int
    skills: tuple[Skill | None, ...] | None = None

    @property
    def trials_std(self) -> float:
        """Square root of :attr:`trials_var`."""
        return math.sqrt(self.trials_var)

    @property
    def skill(self) -> Skill | None:
        """The tuned skill of test 0."""
        return self.results[0].skill if self.results else None

    @property
    def first_success(self) -> RefineResult | None:
        """The first test (in test order) that succeeded, with its tuned skill, or None."""
        return next((r for r in self.results if r.success), None)

    def figures(self) -> dict[str, Any]:
        """The figures as plain JSON-ready values (NaN becomes None)."""
        def num(v: float) -> float | None:
            return None if math.isnan(v) else float(v)

        return {"tests": self.n_tests, "max_trials": self.max_trials,
                "achievement_rate": float(self.achievement_rate),
                "trials_mean": num(self.trials_mean), "trials_var": num(self.trials_var),
                "trials_used": [r.trials_used for r in self.results],
                "success": [bool(r.success) for r in self.results], "seed": self.seed}


class InlineExecutor(cf.Executor):
    """An Executor that runs every call at once in the calling thread (serial sweeps)."""

    def __init__(self) -> None:
        self._shutdown = False

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> cf.Future:
        if self._shutdown:
            raise RuntimeError("cannot schedule new futures after shutdown")
        future: cf.Future = cf.Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as exc:  # delivered through the future, as a pool does
            future.set_exception(exc)
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._shutdown = True


class _DaskExecutor(cf.Executor):
    """A Dask ``ClientExecutor`` that also closes its client (and local cluster) on shutdown."""

    def __init__(self, client: Any, cluster: Any = None) -> None:
        self._client = client
        self._cluster = cluster
        self._executor = client.get_executor(pure=False)

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> cf.Future:
        return self._executor.submit(fn, *args, **kwargs)

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._executor.shutdown(wait=wait)
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_executor(workers: int | None = None, scheduler: str | None = None) -> cf.Executor:
    """An Executor for :func:`run_tests`; use it as a context manager.

    Parameters
    ----------
    workers : int, optional
        Number of worker processes (default: the number of CPUs); ``0`` runs serially in
        this process.  With ``scheduler="local"``, the local cluster's worker count.
    scheduler : str, optional
        None: a local :class:`~concurrent.futures.ProcessPoolExecutor`.  ``"local"``: a Dask
        ``LocalCluster(n_workers=workers, threads_per_worker=1, dashboard_address=":0")``
        (its HTTP server on a free port).
        Anything else: the address of a running Dask scheduler (``"tcp://host:8786"``).
        Dask's ``distributed`` loggers are set to the root logger's level (WARNING unless
        the application configured more), so a cluster starts without its INFO lines.

    Returns
    -------
    concurrent.futures.Executor

    Raises
    ------
    ImportError
        If a scheduler is named and dask.distributed is not installed.
    """
    check(workers, [None, Interval(int, 0, None)], "workers")
    if scheduler is None:
        if workers == 0:
            return InlineExecutor()
        return cf.ProcessPoolExecutor(max_workers=workers)
    if not isinstance(scheduler, str) or not scheduler:
        raise ValueError(f"scheduler: expected 'local' or a Dask scheduler address, "
                         f"but got {scheduler!r}")
    try:
        from distributed import Client, LocalCluster
    except ImportError as exc:
        raise ImportError(
            f"scheduler {scheduler!r}: expected dask.distributed (the dask extra), but it is "
            "not installed: pip install -e \".[dask]\" (or pip install 'dask[distributed]')",
            name=exc.name,
        ) from exc
    # distributed sets its loggers to INFO when imported (a cluster's start is some 30 INFO
    # lines per worker); they follow the application's root level instead, WARNING unless
    # it asked for more
    logging.getLogger("distributed").setLevel(
        max(logging.getLogger().getEffectiveLevel(), logging.DEBUG)
    )
    if scheduler == "local":
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, dashboard_address=":0",
                               processes=True)
        return _DaskExecutor(Client(cluster), cluster)
    return _DaskExecutor(Client(scheduler))


def sweep_seeds(seed: int, n_tests: int) -> list[int]:
    """The seed of each test of a sweep: ``SeedSequence(seed).spawn(n_tests)[i]`` as an int.

    Examples
    --------
    >>> sweep_seeds(0, 3) == sweep_seeds(0, 5)[:3]
    True
    """
    return [int(c.generate_state(1, np.uint64)[0])
            for c in np.random.SeedSequence(seed).spawn(n_tests)]


def _run_chunk(skill: Skill, env_factory: Callable[[], Any], indices: Sequence[int],
               seeds: Sequence[int], kwargs: dict[str, Any]) -> list[RefineResult]:
    """Run the tests ``indices``, one fresh environment each; keep the tuned skills of test 0
    and of the successful tests only.

    When the environments offer a vector environment over themselves (:func:`_lockstep_env`:
    the robot's tasks, :class:`robot.vector_env.RobotVectorEnv`), the tests are stepped
    together through it, their AHCs stacked (:func:`planner.lockstep.refine_lockstep`) or,
    for options that loop does not cover, one generator each (:func:`_run_lockstep`);
    otherwise one after the other by :func:`~planner.ahc.refine`.  Either way test ``i``
    gives the same result: its requests (:func:`~planner.ahc.refine_steps`) are answered
    with the same values, and the stacked arithmetic computes each test's values.
    """
    first = env_factory()
    envs = [first]
    try:
        vec = _lockstep_env([first]) if len(indices) > 1 else None
        if vec is not None:
            envs += [env_factory() for _ in indices[1:]]
            vec = _lockstep_env(envs)
        if vec is not None:
            steps = [refine_steps(skill, e, seed=s, **kwargs)  # the arguments checked
                     for e, s in zip(envs, seeds, strict=True)]
            results = refine_lockstep(skill, envs, vec, seeds, **kwargs)
            if results is None:  # parameters the stacked loop does not cover
                results = _run_lockstep(steps, vec)
        else:
            results = []
            for j, s in enumerate(seeds):
                if j:
                    _close(envs.pop())
                    envs.append(env_factory())
                results.append(refine(skill, envs[-1], seed=s, **kwargs))
    finally:
        for env in envs:
            _close(env)
    return [r if i == 0 or r.success else replace(r, skill=None)
            for i, r in zip(indices, results, strict=True)]


def _close(env: Any) -> None:
    close = getattr(env, "close", None)
    if close is not None:
        close()


#: Gymnasium's wrappers that change nothing :func:`~planner.ahc.refine` sees of an
#: environment (``gymnasium.make``'s checks); ``TimeLimit`` becomes the vector environment's
#: ``max_episode_steps``.
_TRANSPARENT_WRAPPERS = frozenset({"OrderEnforcing", "PassiveEnvChecker"})


def _lockstep_core(env: Any) -> tuple[Any, int | None] | None:
    """``(core, max_episode_steps)``: the environment inside ``env``'s Gymnasium
    ``TimeLimit`` and checking wrappers (the limit None without one), if its class offers
    ``lockstep``; None for any other wrapper or environment."""
    limit = None
    while type(env).__module__.split(".")[0] == "gymnasium" and hasattr(env, "env"):
        name = type(env).__name__
        if name == "TimeLimit" and limit is None:
            limit = int(env._max_episode_steps)
        elif name not in _TRANSPARENT_WRAPPERS:
            return None
        env = env.env
    return (env, limit) if callable(getattr(type(env), "lockstep", None)) else None


def _lockstep_env(envs: Sequence[Any]) -> Any:
    """A vector environment that steps ``envs`` together, or None.

    An environment class offers it by a classmethod ``lockstep(envs, max_episode_steps)``
    (:meth:`robot.envs.RobotEnv.lockstep`) that returns an object whose
    ``reset_rows(rows, seeds, options)`` and ``step_rows(rows, actions)`` answer, for the
    robots ``rows``, what each environment's ``reset`` and ``step`` would (observations
    ``(len(rows), p)``, then lists of rewards, terminated, truncated and infos), or None
    when it cannot.  The environments may be under Gymnasium's ``TimeLimit`` (one limit for
    all) and ``gymnasium.make``'s checking wrappers, which change none of the values."""
    cores = [_lockstep_core(e) for e in envs]
    if any(c is None for c in cores):
        return None
    kinds = {type(c[0]) for c in cores}  # type: ignore[index]
    limits = {c[1] for c in cores}  # type: ignore[index]
    if len(kinds) != 1 or len(limits) != 1:
        return None
    try:
        return kinds.pop().lockstep([c[0] for c in cores],  # type: ignore[index]
                                    max_episode_steps=limits.pop())
    except ValueError:  # environments of different settings
        return None


def _run_lockstep(tests: list[Generator[tuple[Any, ...], Any, RefineResult]],
                  vec: Any) -> list[RefineResult]:
    """Drive the tests (generators of :func:`~planner.ahc.refine_steps`, test ``j`` on robot
    ``j`` of ``vec``) together: each round resets the robots whose tests asked for a reset
    (``vec.reset_rows``), then steps every robot whose test asks for a step
    (``vec.step_rows``), until every test has returned its result."""
    results: list[RefineResult | None] = [None] * len(tests)
    requests: dict[int, tuple[Any, ...]] = {j: next(t) for j, t in enumerate(tests)}

    def answer(j: int, value: Any) -> None:
        try:
            requests[j] = tests[j].send(value)
        except StopIteration as stop:
            results[j] = stop.value
            del requests[j]

    while requests:
        rows = [j for j in sorted(requests) if requests[j][0] == "reset"]
        if rows:
            obs, infos = vec.reset_rows(rows, [requests[j][1] for j in rows],
                                        [requests[j][2] for j in rows])
            for k, j in enumerate(rows):
                answer(j, (obs[k], infos[k]))
        rows = [j for j in sorted(requests) if requests[j][0] == "step"]
        if rows:
            obs, rew, term, trunc, infos = vec.step_rows(rows, [requests[j][1] for j in rows])
            for k, j in enumerate(rows):
                answer(j, (obs[k], rew[k], term[k], trunc[k], infos[k]))
    return results  # type: ignore[return-value]


def _chunks(n: int, size: int) -> Iterable[range]:
    return (range(i, min(n, i + size)) for i in range(0, n, size))


#: Tests per chunk (at most) when a chunk's tests are stepped together through a vector
#: environment (:func:`_lockstep_env`).  A chunk's robots step together while its tests
#: last; as they end, the tail runs with fewer robots, and beyond this size a chunk gains
#: little per test (``benchmarks/refinement.py``'s batched rows) while fewer chunks balance
#: the workers worse.
LOCKSTEP_CHUNK = 16

#: The checked arguments of :func:`run_tests`.
_RUN_TESTS_CONSTRAINTS = {"n_tests": Interval(int, 1, None), "max_trials": Interval(int, 1, None),
                          "seed": Interval(int, 0, None)}


def start_tests(skill: Skill, env_factory: Callable[[], Any], *, n_tests: int, seed: int,
                max_trials: int = 100, options: dict[str, Any] | None = None,
                params: RefineParams | None = None, max_steps: int | None = None,
                executor: cf.Executor | None = None, workers: int | None = None,
                chunk_size: int | None = None,
                progress: Callable[[int], Any] | None = None,
                keep_skills: bool = False) -> PendingSweep:
    """Submit ``n_tests`` independent seeded tests of :func:`~planner.ahc.refine` to
    ``executor`` and return at once; :meth:`PendingSweep.result` waits for them and gives
    what :func:`run_tests` gives.  Several sweeps started before any is collected share the
    executor's workers (the figures are the same: every test has its own seed).

    Parameters
    ----------
    skill : Skill
        The skill every test starts from.
    env_factory : callable
        ``env_factory()`` builds a fresh environment; must be picklable for process pools
        and Dask (a module-level function, or ``functools.partial(gymnasium.make, "id")``).
    n_tests : int
        Number of tests (the paper: 100).
    seed : int
        Seed of the sweep; test ``i`` uses ``sweep_seeds(seed, n_tests)[i]``.
    max_trials, options, params, max_steps
        Passed to :func:`~planner.ahc.refine`.
    executor : concurrent.futures.Executor, optional
        Where to run; it is not shut down.  Default: ``make_executor(workers)``, shut down
        when :meth:`PendingSweep.result` returns (a process pool; ``workers=0`` is serial).
    workers : int, optional
        Worker count of the default executor.
    chunk_size : int, optional
        Tests per task; does not change the results.  Default: for environments stepped
        together (the robot's tasks: a chunk's tests run in lockstep through one vector
        environment) ``min(LOCKSTEP_CHUNK, ceil(n_tests / workers))``, otherwise about 16
        tasks per worker.
    progress : callable, optional
        Called as ``progress(k)`` when a chunk of ``k`` tests has finished.
    keep_skills : bool
        Also return every test's tuned skill as :attr:`SweepStats.skills` (None for a test
        that failed), so that any of them can be replayed.

    Returns
    -------
    PendingSweep
    """
    checked = validate({"n_tests": n_tests, "max_trials": max_trials, "seed": seed},
                       _RUN_TESTS_CONSTRAINTS)
    n_tests, max_trials, seed = checked["n_tests"], checked["max_trials"], checked["seed"]
    if not isinstance(keep_skills, bool):
        raise TypeError(f"keep_skills: expected a bool, but got {keep_skills!r}")
    if not callable(env_factory):
        raise TypeError(f"env_factory: expected a callable that builds an environment, "
                        f"but got {env_factory!r}")
    # fail early and clearly in this process on a mismatching environment
    probe = env_factory()
    try:
        bind_for_refine(skill, probe)
        lockstep = _lockstep_core(probe) is not None
    finally:
        if hasattr(probe, "close"):
            probe.close()
    seeds = sweep_seeds(int(seed), int(n_tests))
    kwargs = {"max_trials": int(max_trials), "options": options, "params": params,
              "max_steps": max_steps}
    own = executor is None
    ex = make_executor(workers) if own else executor
    try:
        if chunk_size is None:
            n_workers = workers or getattr(ex, "_max_workers", None) or os.cpu_count() or 1
            if lockstep:
                # tests stepped together: up to LOCKSTEP_CHUNK a chunk, the tests spread
                # over every worker
                chunk_size = max(1, min(LOCKSTEP_CHUNK, math.ceil(n_tests / n_workers)))
            else:
                # ~16 tasks per worker: balances tests of very different lengths (1 to
                # max_trials trials) while keeping Dask's few ms of overhead per task
                # negligible
                chunk_size = max(1, math.ceil(n_tests / (16 * n_workers)))
        futures = {ex.submit(_run_chunk, skill, env_factory, list(c), [seeds[i] for i in c],
                             kwargs): c for c in _chunks(int(n_tests), int(chunk_size))}
    except BaseException:
        if own:
            ex.shutdown(wait=True, cancel_futures=True)
        raise
    return PendingSweep(futures, ex if own else None, int(n_tests), int(max_trials), int(seed),
                        keep_skills, progress)


class PendingSweep:
    """The submitted tests of one sweep (:func:`start_tests`); :meth:`result` collects them."""

    def __init__(self, futures: dict[cf.Future, range], own: cf.Executor | None, n_tests: int,
                 max_trials: int, seed: int, keep_skills: bool,
                 progress: Callable[[int], Any] | None) -> None:
        self._futures = futures
        self._own = own
        self._args = (n_tests, max_trials, seed, keep_skills)
        self._progress = progress
        self._stats: SweepStats | None = None

    def cancel(self) -> None:
        """Cancel the tests not yet started (those running finish; their results are
        dropped); :meth:`result` must not be called after."""
        for fut in self._futures:
            fut.cancel()
        self._futures = {}
        if self._own is not None:
            self._own.shutdown(wait=False, cancel_futures=True)
            self._own = None

    def result(self) -> SweepStats:
        """Wait for every test and return the sweep's :class:`SweepStats` (the same value
        on every call)."""
        if self._stats is not None:
            return self._stats
        n_tests, max_trials, seed, keep_skills = self._args
        if not self._futures:
            raise RuntimeError("PendingSweep.result: the sweep was cancelled")
        results: dict[int, RefineResult] = {}
        try:
            for fut in cf.as_completed(self._futures):
                c = self._futures[fut]
                for i, r in zip(c, fut.result(), strict=True):
                    results[i] = r
                if self._progress is not None:
                    self._progress(len(c))
        finally:
            if self._own is not None:
                self._own.shutdown(wait=True, cancel_futures=True)
                self._own = None
        ordered = tuple(results[i] for i in range(n_tests))
        used = np.array([r.trials_used for r in ordered if r.success], dtype=np.float64)
        rate = used.size / len(ordered)
        mean = float(used.mean()) if used.size else math.nan
        var = float(used.var(ddof=0)) if used.size else math.nan
        skills = tuple(r.skill if r.success else None for r in ordered) if keep_skills else None
        self._stats = SweepStats(ordered, rate, mean, var, n_tests, max_trials, seed, skills)
        return self._stats


def run_tests(skill: Skill, env_factory: Callable[[], Any], *, n_tests: int, seed: int,
              max_trials: int = 100, options: dict[str, Any] | None = None,
              params: RefineParams | None = None, max_steps: int | None = None,
              executor: cf.Executor | None = None, workers: int | None = None,
              chunk_size: int | None = None,
              progress: Callable[[int], Any] | None = None,
              keep_skills: bool = False) -> SweepStats:
    """Run ``n_tests`` independent seeded tests of :func:`~planner.ahc.refine`: the
    arguments of :func:`start_tests`, whose sweep this waits for.

    Returns
    -------
    SweepStats
    """
    return start_tests(skill, env_factory, n_tests=n_tests, seed=seed, max_trials=max_trials,
                       options=options, params=params, max_steps=max_steps,
                       executor=executor, workers=workers, chunk_size=chunk_size,
                       progress=progress, keep_skills=keep_skills).result()
