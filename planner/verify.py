"""Common SRUs of two skills, verified by refinement on both tasks (Lin & Lee §4.1, §5.2).

Two skills over the same stimuli and responses (the paper: travelling around a circle and
around an ellipse) may share SRUs.  :func:`find_common_srus` searches cross-skill pairs by
rule similarity ``S_rule`` (:mod:`rulebase.common`), merges each candidate by eq 1 into one
SRU that replaces the pair in both skills, and keeps the merge only if both tasks are still
achieved: every candidate is *verified* by independent AHC refinement tests
(:func:`planner.run_tests`) on both tasks.

The procedure (falcon.md §5 items 13-14, with the readings below):

1. The thresholds are walked from high to low: by default from the highest ``S_rule`` of
   any cross pair, rounded down to a multiple of 0.01, down to 0 in steps of 0.01 (the
   paper's "lowering the threshold"); or the given ``thresholds``, sorted from high to low.
   The walk stops early once every SRU of the smaller skill has been decided (with
   ``rematch``: shared).
2. At each threshold the candidates are :func:`rulebase.common_sru_candidates` of the two
   skills *as given* (greedy one-to-one matching by decreasing ``S_rule``).  The matching
   at a lower threshold extends the one at a higher threshold, so each threshold offers
   only new pairs; they are verified one at a time, most similar first.
3. Verifying a pair: the pair is merged together with every merge accepted so far
   (:func:`rulebase.common.merge_common` on the graph of the two given skills), and
   ``n_tests`` refinement tests of at most ``max_trials`` trials each run from the merged
   skills, first on task a, then on task b.  The achievement rate of a task is the
   fraction of tests whose refinement reached a successful trial.
4. The merge is accepted if both rates are at least ``required_rate`` (the paper: 1),
   otherwise reverted.

Readings chosen here:

- *What is kept.*  An accepted merge keeps the eq-1 merged SRU, not a refined one: the
  refinement tests tune the SRU separately on each task (and differently in each test), so
  there is no single refined SRU that both skills could share; the test only certifies
  that, from the merged skills, refinement achieves both tasks within ``max_trials``.
  The final skills are therefore the given skills with the accepted pairs replaced by
  their merges, exactly as :func:`~rulebase.common.merge_common` builds them, and the
  returned graph carries the ``merged_from`` provenance edges with each pair's
  ``similarity`` and the ``threshold`` at which it was found.
- *Verification starts from the given parameters.*  Every verification refines from the
  given (e.g. already refined) skills with the merges applied, never from the tuned
  skills of an earlier verification, so a result does not depend on which tests
  happened to succeed before.
- *Rejected pairs stay rejected.*  A reverted pair is not offered again and, by default,
  its two SRUs are not re-paired with other partners at lower thresholds: the candidates
  are the fixed greedy matching of the given skills (which is what the candidate-count
  table counts).  With ``rematch=True`` the greedy matching is redone among the SRUs not
  yet shared instead: at each threshold the most similar untried pair of free SRUs is
  verified, until no such pair reaches the threshold, so an SRU whose first partner was
  reverted can still be shared with another one (the paper's pool of 16 from 24 needs
  every circle SRU shared).  Without rejections both give the same result; with them
  ``rematch`` may verify many more pairs at the low thresholds (each reverted pair costs
  up to ``n_tests x max_trials`` trials).
- *Short cut.*  With ``stop_early=True`` (default) task b is not tested when task a has
  already failed the required rate (``rate_b`` is then None).
- *Rates after sharing.*  The rates of the last accepted verification are those of the
  final skills (it tested exactly the final set of merges); with no accepted merge they
  are the baseline's (the given skills, tested when ``check_baseline=True``).
- *Seeds.*  Test sweep ``t`` (0 for task a, 1 for task b) of verification ``k`` (0 is the
  baseline, ``k >= 1`` the ``k``-th candidate verified) uses the sweep seed
  ``SeedSequence([seed, k, t]).generate_state(1)[0]``; within a sweep the tests' seeds
  come from :func:`planner.sweep_seeds`.  The result therefore depends only on ``seed``,
  never on the executor or the number of workers.
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from rulebase.common import (
    CommonPair,
    common_sru_candidates,
    merge_common,
    similarity_matrix,
)
from rulebase.constraints import Boolean, Interval, Options, check, validate
from rulebase.graph import SkillGraph
from rulebase.similarity import METHODS
from rulebase.skill import Skill

from .ahc import RefineParams
from .sweep import InlineExecutor, PendingSweep, SweepStats, make_executor, start_tests

__all__ = [
    "CommonSRUResult",
    "CommonVerdict",
    "ThresholdRow",
    "candidate_table",
    "default_thresholds",
    "find_common_srus",
]

log = logging.getLogger(__name__)

#: Step of the default threshold walk.
THRESHOLD_STEP = 0.01


@dataclass(frozen=True, slots=True)
class CommonVerdict:
    """The verification of one common-SRU candidate.

    Attributes
    ----------
    pair : CommonPair
        The candidate (positions and names in the given skills, ``S_rule``, and the
        threshold at which it was found).
    accepted : bool
        Whether both rates reached the required rate.
    rate_a, rate_b : float or None
        Achievement rates of the refinement tests on task a and task b from the skills
        with this merge (and those accepted before it); ``rate_b`` is None when task b
        was not tested (``stop_early`` after task a failed).
    stats_a, stats_b : SweepStats or None
        The sweeps themselves.
    """

    pair: CommonPair
    accepted: bool
    rate_a: float
    rate_b: float | None
    stats_a: SweepStats
    stats_b: SweepStats | None

    def figures(self) -> dict[str, Any]:
        """JSON-ready summary (names, ``S_rule``, threshold, rates, mean trials)."""
        def mean(st: SweepStats | None) -> float | None:
            if st is None or math.isnan(st.trials_mean):
                return None
            return float(st.trials_mean)

        return {
            "sru_a": self.pair.name_a,
            "sru_b": self.pair.name_b,
            "similarity": float(self.pair.similarity),
            "threshold": float(self.pair.threshold),
            "accepted": bool(self.accepted),
            "rate_a": float(self.rate_a),
            "rate_b": None if self.rate_b is None else float(self.rate_b),
            "trials_mean_a": mean(self.stats_a),
            "trials_mean_b": mean(self.stats_b),
        }


@dataclass(frozen=True, slots=True)
class ThresholdRow:
    """One step of the threshold walk.

    Attributes
    ----------
    threshold : float
    candidates : int
        Size of the greedy one-to-one matching of the given skills at this threshold
        (before verification): the paper's "number of common SRUs" against the threshold.
    tested : int
        Candidates first offered (and verified) at this threshold.
    accepted : int
        Merges accepted so far, this threshold included.
    """

    threshold: float
    candidates: int
    tested: int
    accepted: int


@dataclass(frozen=True, slots=True)
class CommonSRUResult:
    """What :func:`find_common_srus` found.

    Attributes
    ----------
    skill_a, skill_b : Skill
        The final skills: the given ones with every accepted pair replaced, at its
        position, by the pair's eq-1 merge (named ``<name_a>-<name_b>``).
    graph : SkillGraph
        Both skills, each accepted merge one SRU node with two ``has`` edges and
        ``merged_from`` edges to the two given SRUs.
    accepted, rejected : tuple of CommonVerdict
        In the order verified.
    thresholds : tuple of ThresholdRow
        The walk, from high to low.
    pool_before, pool_after : int
        Distinct SRUs of the two skills before and after sharing.
    baseline : tuple of (SweepStats, SweepStats) or None
        Refinement tests of the given skills on tasks a and b (``check_baseline=True``).
    rate_a, rate_b : float or None
        Achievement rates of the final skills (see the module docstring); None when
        nothing was accepted and no baseline was run.
    required_rate : float
    seed : int
    """

    skill_a: Skill
    skill_b: Skill
    graph: SkillGraph
    accepted: tuple[CommonVerdict, ...]
    rejected: tuple[CommonVerdict, ...]
    thresholds: tuple[ThresholdRow, ...]
    pool_before: int
    pool_after: int
    baseline: tuple[SweepStats, SweepStats] | None
    rate_a: float | None
    rate_b: float | None
    required_rate: float
    seed: int

    @property
    def n_common(self) -> int:
        """Number of accepted common SRUs."""
        return len(self.accepted)

    def figures(self) -> dict[str, Any]:
        """The result as plain JSON-ready values."""
        return {
            "skills": [self.skill_a.name, self.skill_b.name],
            "srus": [self.skill_a.n_srus, self.skill_b.n_srus],
            "thresholds": [
                {"threshold": r.threshold, "candidates": r.candidates, "tested": r.tested,
                 "accepted": r.accepted}
                for r in self.thresholds
            ],
            "accepted": [v.figures() for v in self.accepted],
            "rejected": [v.figures() for v in self.rejected],
            "pool_before": self.pool_before,
            "pool_after": self.pool_after,
            "baseline": None if self.baseline is None else {
                "rate_a": float(self.baseline[0].achievement_rate),
                "rate_b": float(self.baseline[1].achievement_rate),
            },
            "rate_a": self.rate_a,
            "rate_b": self.rate_b,
            "required_rate": self.required_rate,
            "seed": self.seed,
        }


# ------------------------------------------------------------------ thresholds and counts


def _check_skills(a: Any, b: Any) -> None:
    for what, s in (("skill_a", a), ("skill_b", b)):
        if not isinstance(s, Skill):
            raise TypeError(f"{what}: expected a rulebase.Skill, but got {type(s).__name__}")
    if a.name == b.name:
        raise ValueError(f"find_common_srus: expected two skills of different names, "
                         f"but both are called {a.name!r}")
    if a.stimulus_names != b.stimulus_names or a.response_names != b.response_names:
        raise ValueError(
            f"find_common_srus: expected skills over the same stimuli and responses, but "
            f"{a.name!r} has {list(a.stimulus_names)} -> {list(a.response_names)} and "
            f"{b.name!r} has {list(b.stimulus_names)} -> {list(b.response_names)}")


def default_thresholds(skill_a: Skill, skill_b: Skill, method: str = "lin-lee",
                       lowest: float = 0.0) -> tuple[float, ...]:
    """The default walk: from the highest cross ``S_rule`` down to ``lowest`` by 0.01.

    Parameters
    ----------
    skill_a, skill_b : Skill
    method : {"lin-lee", "exact"}
    lowest : float
        Last threshold, in ``[0, 1]``.

    Returns
    -------
    tuple of float
        Multiples of 0.01 (rounded to 2 decimals), decreasing; the first is the highest
        ``S_rule`` of any pair rounded down, so it already offers a candidate.

    Examples
    --------
    >>> from rulebase import Gaussian, Variable, SRU, Skill
    >>> x, y = Variable("x", 0.0, 1.0), Variable("y", 0.0, 1.0)
    >>> def sk(name, ms):
    ...     return Skill(name, (x,), (y,), tuple(
    ...         SRU((Gaussian(m, 0.1),), (Gaussian(m, 0.1),), f"r{i}") for i, m in enumerate(ms)))
    >>> default_thresholds(sk("a", [0.1, 0.5]), sk("b", [0.52, 0.9]), lowest=0.77)
    (0.8, 0.79, 0.78, 0.77)
    """
    lo = _check_unit(lowest, "lowest")
    return _thresholds_below(similarity_matrix(skill_a, skill_b, method), lo)


def _thresholds_below(S: Any, lo: float) -> tuple[float, ...]:
    """:func:`default_thresholds` from the similarity matrix ``S``."""
    top = float(S.max()) if S.size else 0.0
    k_hi = math.floor(top / THRESHOLD_STEP + 1e-9)
    k_lo = math.ceil(lo / THRESHOLD_STEP - 1e-9)
    return tuple(round(k * THRESHOLD_STEP, 2) for k in range(k_hi, k_lo - 1, -1))


_UNIT = Interval(float, 0, 1)
_METHOD = Options(*METHODS, text=f"one of {METHODS}")


def _check_unit(value: Any, what: str) -> float:
    return check(value, _UNIT, what)


def _walk(S: Any, thresholds: Iterable[float] | None) -> tuple[float, ...]:
    """The thresholds to walk, high to low (default: every 0.01 below ``S``'s maximum)."""
    if thresholds is None:
        return _thresholds_below(S, 0.0)
    if isinstance(thresholds, (str, bytes)) or not isinstance(thresholds, Iterable):
        raise TypeError(f"thresholds: expected an iterable of numbers in [0, 1], "
                        f"but got {thresholds!r}")
    ts = sorted({_check_unit(t, "thresholds") for t in thresholds}, reverse=True)
    if not ts:
        raise ValueError("thresholds: expected at least one threshold, but got none")
    return tuple(ts)


def candidate_table(skill_a: Skill, skill_b: Skill, thresholds: Iterable[float] | None = None,
                    method: str = "lin-lee") -> list[tuple[float, int]]:
    """Number of common-SRU candidates (before verification) at each threshold.

    Parameters
    ----------
    skill_a, skill_b : Skill
        Over the same stimuli and responses.
    thresholds : iterable of float, optional
        Default :func:`default_thresholds`; sorted from high to low.
    method : {"lin-lee", "exact"}

    Returns
    -------
    list of (threshold, count)
        ``count`` is ``len(common_sru_candidates(skill_a, skill_b, threshold))``; it never
        falls as the threshold falls.

    Examples
    --------
    >>> from rulebase import Gaussian, Variable, SRU, Skill
    >>> x, y = Variable("x", 0.0, 1.0), Variable("y", 0.0, 1.0)
    >>> def sk(name, ms):
    ...     return Skill(name, (x,), (y,), tuple(
    ...         SRU((Gaussian(m, 0.1),), (Gaussian(m, 0.1),), f"r{i}") for i, m in enumerate(ms)))
    >>> candidate_table(sk("a", [0.1, 0.5]), sk("b", [0.52, 0.9]), [0.9, 0.5, 0.0])
    [(0.9, 0), (0.5, 1), (0.0, 2)]
    """
    _check_skills(skill_a, skill_b)
    check(method, _METHOD, "method")
    S = similarity_matrix(skill_a, skill_b, method)
    return [(t, len(common_sru_candidates(skill_a, skill_b, t, similarity=S)))
            for t in _walk(S, thresholds)]


# ------------------------------------------------------------------ the search


def _sweep_seed(seed: int, k: int, task: int) -> int:
    return int(np.random.SeedSequence([seed, k, task]).generate_state(1)[0])


def _best_free_pair(S: Any, t: float, used_a: set[int], used_b: set[int],
                    tried: set[tuple[int, int]], skill_a: Skill, skill_b: Skill
                    ) -> CommonPair | None:
    """The most similar pair with ``S_rule >= t`` of SRUs not yet shared and not yet tried
    (ties: lower index in a, then in b), or None."""
    best: tuple[float, int, int] | None = None
    for i, j in zip(*np.nonzero(S >= t), strict=True):
        i, j = int(i), int(j)
        if i in used_a or j in used_b or (i, j) in tried:
            continue
        key = (-float(S[i, j]), i, j)
        if best is None or key < best:
            best = key
    if best is None:
        return None
    _, i, j = best
    return CommonPair(i, skill_a.srus[i].name, j, skill_b.srus[j].name, float(S[i, j]), t)


#: The checked arguments of :func:`find_common_srus`.
_FIND_CONSTRAINTS = {
    "n_tests": Interval(int, 1, None),
    "max_trials": Interval(int, 1, None),
    "seed": Interval(int, 0, None),
    "required_rate": _UNIT,
    "method": _METHOD,
    "check_baseline": Boolean(),
    "stop_early": Boolean(),
    "rematch": Boolean(),
}


def find_common_srus(
    skill_a: Skill,
    env_a: Callable[[], Any],
    skill_b: Skill,
    env_b: Callable[[], Any],
    *,
    thresholds: Iterable[float] | None = None,
    n_tests: int = 100,
    max_trials: int = 100,
    required_rate: float = 1.0,
    params: RefineParams | None = None,
    seed: int = 0,
    options_a: dict[str, Any] | None = None,
    options_b: dict[str, Any] | None = None,
    max_steps: int | None = None,
    method: str = "lin-lee",
    check_baseline: bool = True,
    stop_early: bool = True,
    rematch: bool = False,
    executor: cf.Executor | None = None,
    workers: int | None = None,
    progress: Callable[[str, int], Any] | None = None,
) -> CommonSRUResult:
    """Find the SRUs two skills can share, verified by refinement tests on both tasks.

    Parameters
    ----------
    skill_a, skill_b : Skill
        Over the same stimuli and responses (by name, in order), with different names.
    env_a, env_b : callable
        Zero-argument factories of the two tasks' environments, as :func:`run_tests`
        takes them (picklable for process pools and Dask).
    thresholds : iterable of float, optional
        ``S_rule`` thresholds in ``[0, 1]``, walked from high to low.  Default: from the
        highest cross ``S_rule`` (rounded down to 0.01) to 0 by 0.01.
    n_tests, max_trials : int
        Refinement tests per task and verification, and the trial limit of each (the
        paper: 100 and 100 in simulation).
    required_rate : float
        A merge is kept if the achievement rate on both tasks is at least this (the
        paper: 1).
    params : RefineParams, optional
        The AHC's parameters (default ``RefineParams()``).
    seed : int
        Seed of the whole search (see the module docstring).
    options_a, options_b : dict, optional
        ``reset`` options of each task (e.g. ``{"start_angle_deg": 20}``).
    max_steps : int, optional
        Cap on the control steps of a refinement trial.
    method : {"lin-lee", "exact"}
        How ``|A n B|`` is computed for ``S_rule``.
    check_baseline : bool
        First test the given skills on both tasks (reported; merges are verified anyway).
    stop_early : bool
        Skip task b when task a already fails the required rate.
    rematch : bool
        False (default): the candidates are the fixed greedy matching of the given skills;
        a reverted pair's SRUs are not offered again.  True: at each threshold the most
        similar pair of SRUs not yet shared and not yet tried is verified, again and
        again until none is left at the threshold, so an SRU whose first partner was
        reverted may be shared with another (see the module docstring).
    executor : concurrent.futures.Executor, optional
        Where the tests run (not shut down).  Default: ``make_executor(workers)`` for the
        duration of the call.
    workers : int, optional
        Workers of the default executor (0: serial, in this process).
    progress : callable, optional
        Called as ``progress(stage, 1)`` after each verification (stage ``"baseline"`` or
        ``"verify"``).

    Returns
    -------
    CommonSRUResult

    Raises
    ------
    TypeError, ValueError
        Bad skills, factories, thresholds, counts or rates.

    Examples
    --------
    A skill compared with a renamed copy of itself shares every SRU at threshold 1 (the
    refinement tests pass on an environment that always succeeds):

    >>> import gymnasium as gym, numpy as np
    >>> from rulebase import Gaussian, Variable, SRU, Skill
    >>> class Easy(gym.Env):
    ...     observation_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    ...     action_space = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    ...     def reset(self, *, seed=None, options=None):
    ...         return np.zeros(1, np.float32), {}
    ...     def step(self, action):
    ...         return np.zeros(1, np.float32), 0.0, True, False, {"success": True}
    >>> x, u = Variable("x", -1.0, 1.0), Variable("u", -1.0, 1.0)
    >>> a = Skill("a", (x,), (u,), (SRU((Gaussian(-1, 0.5),), (Gaussian(0.5, 0.2),), "r0"),
    ...                             SRU((Gaussian(1, 0.5),), (Gaussian(-0.5, 0.2),), "r1")))
    >>> b = Skill("b", a.stimuli, a.responses, a.srus)
    >>> res = find_common_srus(a, Easy, b, Easy, n_tests=2, max_trials=1, workers=0)
    >>> [(v.pair.name_a, v.pair.name_b) for v in res.accepted], res.pool_before, res.pool_after
    ([('r0', 'r0'), ('r1', 'r1')], 4, 2)
    >>> res.graph.shared_srus("a", "b")
    ('a+b/r0', 'a+b/r1')
    """
    _check_skills(skill_a, skill_b)
    for what, f in (("env_a", env_a), ("env_b", env_b)):
        if not callable(f):
            raise TypeError(f"{what}: expected a zero-argument environment factory, "
                            f"but got {f!r}")
    kw = validate({"n_tests": n_tests, "max_trials": max_trials, "seed": seed,
                   "required_rate": required_rate, "method": method,
                   "check_baseline": check_baseline, "stop_early": stop_early,
                   "rematch": rematch}, _FIND_CONSTRAINTS)
    n_tests, max_trials, seed = kw["n_tests"], kw["max_trials"], kw["seed"]
    required = kw["required_rate"]
    if params is not None and not isinstance(params, RefineParams):
        raise TypeError(f"params: expected RefineParams, but got {params!r}")
    S = similarity_matrix(skill_a, skill_b, method)
    walk = _walk(S, thresholds)
    tick = progress or (lambda stage, n: None)

    base_graph = SkillGraph.from_skills(skill_a, skill_b)
    na, nb = skill_a.name, skill_b.name
    own = executor is None
    ex = make_executor(workers) if own else executor
    inline = isinstance(ex, InlineExecutor)

    def sweep(sk: Skill, env: Callable[[], Any], options: dict[str, Any] | None,
              k: int, task: int) -> PendingSweep:
        # submitted at once: both tasks' tests share the workers; collected by .result()
        return start_tests(sk, env, n_tests=n_tests, seed=_sweep_seed(seed, k, task),
                           max_trials=max_trials, options=options, params=params,
                           max_steps=max_steps, executor=ex, workers=workers)

    accepted: list[CommonVerdict] = []
    rejected: list[CommonVerdict] = []
    rows: list[ThresholdRow] = []
    baseline: tuple[SweepStats, SweepStats] | None = None
    limit = min(skill_a.n_srus, skill_b.n_srus)
    counter = [0]

    def verify(pair: CommonPair) -> bool:
        counter[0] += 1
        k = counter[0]
        g = merge_common(base_graph, na, nb, [v.pair for v in accepted] + [pair])
        pending_a = sweep(g.skill(na), env_a, options_a, k, 0)
        # b's tests beside a's on the workers (dropped if a fails early); in this process
        # (an InlineExecutor runs at submit) only when they are needed
        pending_b = None if inline else sweep(g.skill(nb), env_b, options_b, k, 1)
        st_a = pending_a.result()
        st_b = None
        if stop_early and st_a.achievement_rate < required:
            if pending_b is not None:
                pending_b.cancel()
        else:
            st_b = (pending_b or sweep(g.skill(nb), env_b, options_b, k, 1)).result()
        ok = st_a.achievement_rate >= required and (
            st_b is not None and st_b.achievement_rate >= required)
        verdict = CommonVerdict(pair, ok, st_a.achievement_rate,
                                None if st_b is None else st_b.achievement_rate, st_a, st_b)
        (accepted if ok else rejected).append(verdict)
        log.info("common SRUs: %s/%s + %s/%s (S_rule %.3f, threshold %.2f): rates %.3f, %s "
                 "-> %s", na, pair.name_a, nb, pair.name_b, pair.similarity, pair.threshold,
                 verdict.rate_a, verdict.rate_b, "kept" if ok else "reverted")
        tick("verify", 1)
        return ok

    decided: set[tuple[int, int]] = set()  # fixed matching: pairs verified
    used_a: set[int] = set()  # rematch: SRUs already shared
    used_b: set[int] = set()
    try:
        if check_baseline:
            pending = (sweep(skill_a, env_a, options_a, 0, 0),
                       sweep(skill_b, env_b, options_b, 0, 1))
            baseline = (pending[0].result(), pending[1].result())
            log.info("common SRUs: baseline rates %s %.3f, %s %.3f", na,
                     baseline[0].achievement_rate, nb, baseline[1].achievement_rate)
            tick("baseline", 1)
        for t in walk:
            if (len(accepted) if rematch else len(decided)) >= limit:
                break
            cands = common_sru_candidates(skill_a, skill_b, t, similarity=S)
            tested = 0
            if not rematch:
                for pair in [p for p in cands if (p.index_a, p.index_b) not in decided]:
                    decided.add((pair.index_a, pair.index_b))
                    tested += 1
                    verify(pair)
            else:
                while True:
                    pair = _best_free_pair(S, t, used_a, used_b, decided, skill_a, skill_b)
                    if pair is None:
                        break
                    decided.add((pair.index_a, pair.index_b))
                    tested += 1
                    if verify(pair):
                        used_a.add(pair.index_a)
                        used_b.add(pair.index_b)
            rows.append(ThresholdRow(float(t), len(cands), tested, len(accepted)))
    finally:
        if own:
            ex.shutdown(wait=True, cancel_futures=True)

    graph = merge_common(base_graph, na, nb, [v.pair for v in accepted])
    if accepted:
        last = accepted[-1]
        rate_a: float | None = float(last.rate_a)
        rate_b: float | None = None if last.rate_b is None else float(last.rate_b)
    elif baseline is not None:
        rate_a, rate_b = (float(baseline[0].achievement_rate),
                          float(baseline[1].achievement_rate))
    else:
        rate_a = rate_b = None
    return CommonSRUResult(
        skill_a=graph.skill(na),
        skill_b=graph.skill(nb),
        graph=graph,
        accepted=tuple(accepted),
        rejected=tuple(rejected),
        thresholds=tuple(rows),
        pool_before=base_graph.pool_size(),
        pool_after=graph.pool_size(),
        baseline=baseline,
        rate_a=rate_a,
        rate_b=rate_b,
        required_rate=required,
        seed=seed,
    )
