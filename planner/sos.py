"""Skill synthesis by the self-organizing-skill (SOS) algorithm: nested Q-learning.

The second stage of the paper's skill synthesis (Lin & Lee, section 4.2, steps S1-S12;
research falcon.md section 5, items 15-22): learned skills are sequenced by an outer
Q-learning loop, and where every learned skill keeps failing (a *singular* state) an inner
Q-learning loop learns new SRUs from a set of candidates that partition the responses.

:func:`synthesize` runs one test (up to ``max_trials`` episodes) and returns an
:class:`SOSResult`; :func:`run_policy` replays its policy greedily; :func:`check_skills`
checks skills against an environment without running it.  Skills are bound to the
environment's columns by name (:class:`planner.binding.SkillBinding`).

Notes
-----
Readings of the paper taken here; each is a decision record in ``docs/readings/synthesis.md``
(the section number in brackets), with what the alternatives measured.

- *State* [1]: the index of the most activated SRU in the union of the skills' SRUs, each
  fired (layer 3, log domain) on its own skill's stimuli; ties to the first SRU in skill
  order.  Given a :class:`rulebase.SkillGraph`, a common SRU is one state owned by both skills.
  ``SOSParams.state_grid`` takes the cells of a uniform grid instead (the paper's Fig. 9;
  cell ids ``"grid/i,j,..."``), which no skill owns.
- *The skill graph* [12]: the machine learns over a :class:`rulebase.SkillGraph`: its states
  are nodes of it (the SRU nodes, or the grid's cells added as ``state`` nodes with their
  bounds, :func:`state_nodes`), each with ``state_index``, its row of the Q-table; its
  options are the graph's skill nodes, then the new skill.  The arithmetic runs on arrays;
  :attr:`SOSResult.graph` is the graph with the learned values on its edges
  (:func:`policy_graph`), from which :meth:`SOSResult.values_from_graph` reads ``Q`` back.
- *I(m)* [2]: ``s`` is in ``I(m)`` when ``m`` owns the winner SRU or its own strongest SRU
  fires at least ``SOSParams.applicable_firing`` at the observation (None: the owner only; on
  a grid, every skill).  The new skill is applicable in the states that have a new SRU.  The
  options of the outer loop are the skills, then the new skill (column ``n_skills`` of ``q``).
- *An option* [3] runs its controller until the state changes (after at least
  ``min_segment_steps``), the episode ends or ``max_segment_steps`` have passed: one semi-MDP
  step.  Candidates and new SRUs apply their consequent centres as crisp responses.
- *Q updates* [4]: ``Q(s, m) <- Q(s, m) + alpha (r + gamma V(s') - Q(s, m))`` (the literal
  S4/S9 subtract ``Q`` twice), target ``r`` at the end of an episode, ``r = failure_reward``
  on failure (and on a timeout with ``punish_timeout``); ``Q_new`` likewise with ``beta``,
  ``delta``.  ``V(s')`` is ``max_a Q_new(s', a)`` in a singular state still learning, else the
  largest ``Q(s', m)`` over the options applicable at ``s'``.  Epsilon-greedy choices, ties at
  random (seeded).
- *Singular states* [5]: ``n(s)`` counts the failures charged to the last decision state (or,
  with ``charge_steps=k``, to the last one whose option began ``k`` steps before; with
  ``charge_escape`` [11], to the latest one from whose recorded pose a replayed candidate
  gets away); at
  ``n_accept`` a state becomes singular, once, if every learned skill taken in it has a
  negative ``Q(s, m)`` (``all_fail``; ``direct_fail``: a failure charged to ``(s, m)``).
- *New SRUs* [6]: in a singular state without a new SRU the inner loop chooses among the
  :func:`candidate_actions`; ``n_new(s)`` counts the trials in which it acted in ``s``; at
  ``n_accept_new`` the new SRU of ``s`` is recorded from the tried candidate of largest
  ``Q_new(s, .)`` that ever left ``s`` safely (premise: the mean stimuli at the inner loop's
  decisions in ``s``), else the synthesis ends (S11, ``give_up``) or abandons ``s``.
- *Trials* [7]: a trial is an episode from a seeded ``env.reset``; the synthesis stops at the
  first success (S12), or after ``passes_to_stop`` consecutive ones, unless
  ``stop_at_success=False``.  With ``restart_at_singular`` (S7, ``s <- s_new``) a trial that
  failed after the inner loop acted in a singular state is followed by one from the pose
  where the robot entered it; its success is not a pass.  With ``confirm_greedy`` the trials
  after a pass run without exploration until one does not pass (a pass confirmed greedily);
  with ``confirm_runs`` a test stops only once the values learned pass that many greedy runs
  (with ``confirm_values="pass"``, the values the pass started with).
- *Greedy runs* [9]: ``greedy_ties`` breaks ties while learning as the greedy run does, so
  that a trial without exploration is the greedy run of the values it started with
  (:attr:`SOSResult.q_pass`).  Outcomes:
  :func:`planner.binding.episode_outcome`.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from itertools import product
from typing import Any

import numpy as np

from rulebase.constraints import (
    Boolean,
    Custom,
    Interval,
    Options,
    ParameterError,
    Tuple,
    check,
    validate,
)
from rulebase.graph import SkillGraph, sru_node_id
from rulebase.sets import Gaussian, Variable
from rulebase.skill import SRU, Skill
from rulebase.types import FloatArray, IntArray

from .binding import (
    SkillBinding,
    check_count,
    env_responses,
    env_stimuli,
    episode_outcome,
    seed_sequence,
)

__all__ = ["NEW_OPTION", "PolicyRun", "SOSMachine", "SOSParams", "SOSResult",
           "candidate_actions", "check_skills", "pass_values", "policy_graph", "policy_rows",
           "q_from_graph", "run_policy", "state_nodes", "synthesize"]

log = logging.getLogger(__name__)

#: Name of the option column of the new SRUs in :attr:`SOSResult.options`.
NEW_OPTION = "new"

_PART = Interval(int, 1, None, text="integers >= 1")


def _check_partitions(value: Any) -> int | tuple[int, ...]:
    """``SOSParams.partitions`` as an int or a tuple of ints >= 1."""
    label = "SOSParams partitions"
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return check(value, _PART, label)
    try:
        parts = tuple(value)
    except TypeError:
        raise TypeError(f"{label}: expected an int or a tuple of ints, "
                        f"but got {value!r}") from None
    try:
        return check(parts, Tuple(_PART), label)
    except ParameterError:
        raise ParameterError(f"{label}: expected integers >= 1, but got {value!r}") from None


def _check_grid(value: Any) -> tuple[tuple[Any, ...], ...]:
    """``SOSParams.state_grid`` as a tuple of ``(name, bins, low or None, high or None)``."""
    bad = (f"SOSParams state_grid: expected a non-empty sequence of (stimulus name, bins) or "
           f"(stimulus name, bins, low, high) (low, high may both be None), but got {value!r}")
    if isinstance(value, (str, bytes)):
        raise TypeError(bad)
    try:
        entries = tuple(tuple(e) if not isinstance(e, (str, bytes)) else None for e in value)
    except TypeError:
        raise TypeError(bad) from None
    if not entries:
        raise ValueError(bad)
    out = []
    for e in entries:
        if e is None or len(e) not in (2, 4) or not isinstance(e[0], str):
            raise TypeError(bad)
        bins = check(e[1], Interval(int, 1, None, text=f"bins >= 1 for {e[0]!r}"),
                     "SOSParams state_grid")
        lo = hi = None
        if len(e) == 4 and not (e[2] is None and e[3] is None):  # None, None: the normal form
            lo, hi = e[2], e[3]
            if any(isinstance(v, bool) or not isinstance(v, (int, float, np.number))
                   or not math.isfinite(v) for v in (lo, hi)) or not lo < hi:
                raise ValueError(f"SOSParams state_grid: expected finite low < high for "
                                 f"{e[0]!r}, but got {lo!r}, {hi!r}")
            lo, hi = float(lo), float(hi)
        out.append((e[0], int(bins), lo, hi))
    names = [e[0] for e in out]
    if len(set(names)) != len(names):
        raise ValueError(f"SOSParams state_grid: expected each stimulus once, but got {names}")
    return tuple(out)


#: The declared constraint of each SOSParams field (:func:`rulebase.constraints.validate`).
_SOS_CONSTRAINTS: dict[str, Any] = {
    "alpha": Interval(float, 0, 1),
    "gamma": Interval(float, 0, 1),
    "beta": Interval(float, 0, 1),
    "delta": Interval(float, 0, 1),
    "epsilon": Interval(float, 0, 1),
    "epsilon_new": Interval(float, 0, 1),
    "q_init": Interval(float),
    "q_new_init": Interval(float),
    "failure_reward": Interval(float, None, 0, closed="neither", text="a negative number"),
    "n_accept": Interval(int, 1, None),
    "n_accept_new": Interval(int, 1, None),
    "partitions": Custom(lambda value, _label: _check_partitions(value)),
    "applicable_firing": [None, Interval(float, 0, 1)],
    "max_segment_steps": Interval(int, 1, None),
    "min_segment_steps": Interval(int, 1, None),
    "state_grid": Custom(lambda value, _label: None if value is None else _check_grid(value)),
    "punish_timeout": Boolean(),
    "create_srus": Boolean(),
    "all_fail": Boolean(),
    "charge_steps": Interval(int, 0, None),
    "direct_fail": Boolean(),
    "give_up": Boolean(),
    "record_on_escape": Boolean(),
    "record_safe_steps": Interval(int, 0, None),
    "inner_chain": Boolean(),
    "chain_states": Options("negative", "charged"),
    "inner_random_ties": Boolean(),
    "bind_new_srus": Boolean(),
    "restart_new_singular": Boolean(),
    "keep_option": Boolean(),
    "greedy_ties": Boolean(),
    "restart_at_singular": Boolean(),
    "confirm_greedy": Boolean(),
    "confirm_runs": Interval(int, 0, None),
    "confirm_values": Options("final", "pass"),
    "charge_escape": Interval(int, 0, None),
    "escape_lookback": Interval(int, 1, None),
    "escape_motion": Options("rest", "recorded"),
}


@dataclass(frozen=True, slots=True)
class SOSParams:
    """Parameters of the SOS algorithm; the defaults are the paper's readings (falcon.md 18-20).

    Parameters
    ----------
    alpha, gamma : float
        Learning rate and discount of the outer loop (S4).  Paper: 0.5, 0.5.
    beta, delta : float
        Learning rate and discount of the inner loop (S9).  Paper's reading: 0.5, 0.5.
    epsilon, epsilon_new : float
        Exploration of the epsilon-greedy choices of the outer and inner loops, in [0, 1].
    q_init : float
        Initial ``Q(s, m)``: "a small positive number" (S1).  0.01.
    q_new_init : float
        Initial ``Q_new(s, a)`` ("arbitrarily", S6).  0.
    failure_reward : float
        ``r`` on failure (0 otherwise).  Paper: -100.
    n_accept : int
        Failures charged to a state before it is singular (S5).  10.
    n_accept_new : int
        Trials of the inner loop in a singular state before its new SRU is recorded (S10).
        20 (the paper's robot; 100 in its simulation).
    partitions : int or tuple of int
        ``N_i``, parts per response (S6); one int for every response.  Paper: 4.
    applicable_firing : float or None
        A skill is applicable in a state (``s`` in ``I(m)``) when it owns the winner SRU or
        its own strongest SRU fires at least this much at the observation; None: the owner
        only (see the module docstring).  0.5.
    max_segment_steps : int
        ``T_max``: control steps after which an option's execution ends even if the state
        did not change.  50 (5 s at 10 Hz).
    min_segment_steps : int
        Control steps an option runs at least before a change of state ends it (beyond the
        paper, whose options end at the first change: 1).
    state_grid : tuple of (str, int) or (str, int, float, float), or None
        None (the paper's reading, falcon.md 15): the state is the winner SRU.  Otherwise
        the state is the cell of a uniform grid (falcon.md 15's alternative, the paper's
        Fig. 9): per entry, the stimulus named, cut into ``bins`` equal parts of
        ``[low, high]`` (default, or ``None, None``, the form the parameters keep: the
        stimulus's range; values outside go to the end cells).  Then no skill owns a
        state: ``s`` is in ``I(m)`` when ``m``'s strongest SRU fires at least
        ``applicable_firing`` (None: every skill is applicable).
    punish_timeout : bool
        A timeout is rewarded and counted like a failure.  True.
    create_srus : bool
        Whether singular states lead to new SRUs (S6-S10); False sequences the learned
        skills only.
    all_fail : bool
        True: a state whose ``n(s)`` reached ``n_accept`` is singular only while every
        learned skill taken in it has a negative ``Q(s, m)`` (the paper's "always fails the
        task using all existing learned skills"); it is checked again after each later
        failure there.  False: ``n(s)`` alone decides (the literal S5), so failures of
        exploratory choices in a state that the greedy skill handles also make it singular.
    charge_steps : int
        0 (the paper's reading, falcon.md 19): a failure is charged to the last decision
        state.  ``k > 0``: to the last decision state whose option began at least ``k``
        control steps before the failure (the first decision state if none did), so that a
        state where the robot is already doomed does not take the blame.
    direct_fail : bool
        With ``all_fail``: False (default) reads "fails using every learned skill" as a
        negative ``Q(s, m)`` for every skill taken in ``s``; True as every applicable skill
        taken in ``s`` having had a failure charged to ``(s, m)`` (a negative value that
        only came back from later states does not count).
    give_up : bool
        True (S11): the synthesis ends when a singular state reaches ``n_accept_new``
        trials and no candidate ever left it without a failure.  False: that state is
        abandoned instead (listed in :attr:`SOSResult.abandoned_states`, handed back to the
        learned skills, never singular again) and the trials go on.
    record_on_escape : bool
        False: ``n_new(s)`` counts the trials in which the inner loop acted in ``s``, and at
        ``n_accept_new`` the new SRU is recorded from the best candidate that ever left
        ``s`` safely.  True (S10 as written): the new SRU of ``s`` is recorded at the end
        of the first trial in which a candidate took the robot from ``s`` into another state
        and the trial then did not fail (the action that took it from ``s_new`` back to
        safety); ``n_new(s)`` counts the trials in which the inner loop acted in ``s`` and
        that failed: at ``n_accept_new`` of them, S11 (``give_up``).
    record_safe_steps : int
        With ``record_on_escape``: when a trial in which a candidate left ``s`` counts as
        one that "does not fail the task" for ``s``.  0: the trial's outcome is a success
        (or a timeout when timeouts are not punished).  ``H > 0``
        (docs/readings/synthesis.md section 13): also a trial that failed at least ``H``
        control steps after the candidate left ``s``, its failure charged to a later
        decision in a state other than ``s``: the robot was safe again when it left ``s``,
        and what failed later is charged (and in time learned) where it happened.
    inner_chain : bool
        With ``record_on_escape``.  False: the inner loop acts only in singular states
        still learning their new SRU; a candidate's execution that leaves such a state
        hands control back to the learned skills.  True (S10's "record the actions from
        s_new to s as the set of new SRUs", docs/readings/synthesis.md section 13): the
        inner loop keeps control in the states it enters where every learned skill
        applicable has a negative ``Q(s, m)`` (the robot is not yet in the ``I`` of a
        learned skill that has not failed there), until it reaches a state where one has
        not; each state of such a chain that a candidate left gets its new SRU when the
        head's would (the same test of "does not fail the task").
    chain_states : {"negative", "charged"}
        With ``inner_chain``, which states the chain goes on in.  ``"negative"``: those
        where every applicable learned skill has a negative ``Q(s, m)`` (a skill never taken
        there, at ``q_init``, puts ``s`` in its ``I``).  ``"charged"``
        (docs/readings/synthesis.md section 17): those where no applicable learned skill has
        been taken without a failure charged to ``(s, m)``, the test of ``direct_fail``
        (``s`` is in ``I(m)`` once ``m`` was taken there and no failure was charged to it;
        a state no skill was taken in is in no skill's ``I``).
    inner_random_ties : bool
        False: the inner loop breaks ties of ``Q_new`` as ``greedy_ties`` says (with it, the
        first candidate: untried candidates are tried in index order).  True
        (docs/readings/synthesis.md section 13): at random while learning, whatever
        ``greedy_ties`` (the candidates of equal value are tried in a random order, drawn
        from the stream of the choices).
    bind_new_srus : bool
        False: in a state with a new SRU, the new SRU is one more option of the outer loop,
        chosen by its ``Q(s, new)`` beside the learned skills.  True (S12's "the policy of
        Q(s, m) is the new skill, and N(s, a) is the set of new SRUs",
        docs/readings/synthesis.md section 14): a state's new SRU acts there whenever the
        robot is in it, while learning and in the greedy run; ``Q(s, m)`` chooses among
        the learned skills in the other states.
    restart_new_singular : bool
        With ``restart_at_singular``.  False: a trial starts in ``s_new`` only after one in
        which the inner loop acted there.  True (S5's "s_new <- s and go to S6", then S7's
        "s <- s_new", docs/readings/synthesis.md section 14): the trial after the one in
        which a state became singular also starts in it, at the robot's pose at the
        decision the failure was charged to.
    keep_option : bool
        True: at a decision the running learned skill keeps control unless another
        applicable option has a strictly larger ``Q(s, m)`` (ties, such as in a state never
        visited, go to the running skill), outside exploration.  False: ties go to a random
        option (in greedy runs the first).
    greedy_ties : bool
        False: while learning, ties of ``Q`` (and of ``Q_new``) go to a random option (the
        greedy run takes the first, or with ``keep_option`` the running skill).  True: while
        learning, ties are broken as the greedy run breaks them, so that a trial without
        exploratory choices is the greedy run of the values it started with.
    restart_at_singular : bool
        False: every trial starts from the environment's reset.  True (S7 as written,
        ``s <- s_new``): after a trial that failed once the inner loop had acted in a
        singular state still learning its new SRU, the next trial starts from the pose at
        which the robot first entered that state in the failed trial (``env.reset`` with
        ``options["start_pose"]``, the pose read from ``env.unwrapped.pose``).  Such a
        trial is listed in :attr:`SOSResult.restarted` and its success is not a pass of the
        task (:attr:`SOSResult.first_success`).
    confirm_greedy : bool
        False: every trial explores (``epsilon``, ``epsilon_new``).  True (a pass confirmed
        greedily, docs/readings/synthesis.md section 10): once a trial from the
        environment's start has passed, the trials that follow run without exploration
        (learning as usual) until one does not pass, so that with ``passes_to_stop`` of
        ``k`` a test ends on ``k - 1`` greedy passes, the last of them the greedy run of
        the values it started with (:attr:`SOSResult.q_pass`).
    confirm_runs : int
        0: a test stops on its passes alone (``passes_to_stop``).  ``k > 0`` (the task
        passed with the learned new skill, docs/readings/synthesis.md section 10): when
        the passes would stop the test, the values learned so far are first run greedily
        ``k`` times from the environment's start, without learning, each with a fresh
        reset seed (a stream of its own), as the saved synthesized skill runs them (a
        singular state still without a new SRU left to the learned skills); the test
        stops only if all ``k`` pass, else the trials go on and the check is made again
        after the next pass (:attr:`SOSResult.confirmations`).
    confirm_values : {"final", "pass"}
        The values the check of ``confirm_runs`` runs: ``"final"``, those learned so far;
        ``"pass"`` (a pass confirmed by the policy that made it, docs/readings/synthesis.md
        section 16), those the passing trial that prompted the check started with
        (:attr:`SOSResult.q_pass`; the new SRUs and their values as they are at its end),
        the values a saved skill takes with ``values="checked"``.
    charge_escape : int
        0: a failure is charged as ``charge_steps`` says.  ``H > 0`` (a failure charged
        where an action could still have saved the robot, docs/readings/synthesis.md
        section 11): on a collision, the decisions of the trial that began at most
        ``escape_lookback`` control steps before it are replayed, the latest first, from
        the pose the robot had there (``env.reset`` with ``options["start_pose"]``, at rest,
        with the trial's reset seed): each of S6's candidates in turn for one option's
        execution, then the greedy policy of the values learned so far, without learning.
        The failure is charged (``n(s)`` and the failure count of ``(s, m)``) to the state
        and option of the latest decision from which some candidate then goes ``H`` control
        steps without a failure (the trial's success counts as one); if none does, as
        ``charge_steps`` says.  Timeouts are charged as ``charge_steps`` says.
    escape_lookback : int
        With ``charge_escape``: how many control steps before the collision the replayed
        decisions may begin.  50.
    escape_motion : {"rest", "recorded"}
        With ``charge_escape``: how a replay starts at the recorded pose.  ``"rest"``: at
        rest.  ``"recorded"`` (docs/readings/synthesis.md section 11d): with the velocity
        command the robot held at that decision (``env.unwrapped.motion``, given back as
        the reset options ``start_speed`` and ``start_turn_rate``), so that the replay
        starts where the trial was, its speed included.
    """

    alpha: float = 0.5
    gamma: float = 0.5
    beta: float = 0.5
    delta: float = 0.5
    epsilon: float = 0.1
    epsilon_new: float = 0.1
    q_init: float = 0.01
    q_new_init: float = 0.0
    failure_reward: float = -100.0
    n_accept: int = 10
    n_accept_new: int = 20
    partitions: int | tuple[int, ...] = 4
    applicable_firing: float | None = 0.5
    max_segment_steps: int = 50
    min_segment_steps: int = 1
    state_grid: tuple[tuple[Any, ...], ...] | None = None
    punish_timeout: bool = True
    create_srus: bool = True
    all_fail: bool = True
    charge_steps: int = 0
    direct_fail: bool = False
    give_up: bool = True
    record_on_escape: bool = False
    record_safe_steps: int = 0
    inner_chain: bool = False
    chain_states: str = "negative"
    inner_random_ties: bool = False
    bind_new_srus: bool = False
    restart_new_singular: bool = False
    keep_option: bool = False
    greedy_ties: bool = False
    restart_at_singular: bool = False
    confirm_greedy: bool = False
    confirm_runs: int = 0
    confirm_values: str = "final"
    charge_escape: int = 0
    escape_lookback: int = 50
    escape_motion: str = "rest"

    def __post_init__(self) -> None:
        validate(self, _SOS_CONSTRAINTS, "SOSParams")

    def parts_for(self, n_responses: int) -> tuple[int, ...]:
        """``N_i`` for each of ``n_responses`` responses."""
        parts = self.partitions
        if isinstance(parts, int):
            return (parts,) * n_responses
        if len(parts) != n_responses:
            raise ValueError(f"SOSParams partitions: expected one count per response "
                             f"({n_responses}), but got {parts!r}")
        return parts


def candidate_actions(responses: Sequence[Variable], parts: Sequence[int]
                      ) -> tuple[FloatArray, FloatArray]:
    """S6's candidates: every combination of the centres of ``N_i`` equal parts per response.

    Parameters
    ----------
    responses : sequence of Variable
        The responses, with their ranges ``[low, high]``.
    parts : sequence of int
        ``N_i`` per response.

    Returns
    -------
    centres : ndarray of shape (prod(parts), n_responses)
        ``low + (j - 1/2) (high - low) / N_i``, the first response varying slowest.
    sigmas : ndarray of shape (prod(parts), n_responses)
        ``(high - low) / (2 N_i)``: half the distance to the nearest other centre.

    Examples
    --------
    >>> c, s = candidate_actions([Variable("u", -1.0, 1.0)], [4])
    >>> c.ravel().tolist(), s.ravel().tolist()
    ([-0.75, -0.25, 0.25, 0.75], [0.25, 0.25, 0.25, 0.25])
    """
    if len(responses) != len(parts):
        raise ValueError(f"candidate_actions: expected one part count per response "
                         f"({len(responses)}), but got {list(parts)}")
    axes = [v.low + (np.arange(n) + 0.5) * v.span / n for v, n in zip(responses, parts,
                                                                      strict=True)]
    centres = np.array(list(product(*axes)), dtype=np.float64).reshape(-1, len(responses))
    sig = np.array([v.span / (2.0 * n) for v, n in zip(responses, parts, strict=True)])
    return centres, np.broadcast_to(sig, centres.shape).copy()


@dataclass(frozen=True, slots=True, eq=False)
class SOSResult:
    """What :func:`synthesize` learned, and how the trials went.

    Attributes
    ----------
    skills : tuple of Skill
        The learned skills (the outer loop's options, in order).
    states : tuple of str
        The skill-graph node id of each state's SRU (``"<skill>/<sru>"``), or with
        ``state_grid`` the cell id (``"grid/i,j,..."``), shape (n_states,).
    owners : tuple of tuple of str
        The skills that own each state's SRU.
    options : tuple of str
        The outer loop's options: the skills' names, then :data:`NEW_OPTION`.
    q : ndarray of shape (n_states, n_skills + 1)
        The learned ``Q(s, m)``; the last column is the new SRUs' option (meaningful in
        :attr:`new_states` only).
    q_new : ndarray of shape (n_states, n_candidates)
        The inner loop's ``Q_new(s, a)`` (rows of states that were never singular stay at
        the initial value).
    candidates : ndarray of shape (n_candidates, n_responses)
        The candidates' crisp responses (S6).
    new_skill : Skill or None
        The new SRUs, over the environment's stimuli, or None if none was created.
    new_states : tuple of int
        The state of each new SRU, in the new skill's order.
    new_actions : tuple of int
        The candidate each new SRU took (index into :attr:`candidates`).
    new_sru_trials : tuple of int
        The (1-based) trial at whose end each new SRU was recorded.
    singular_states : tuple of int
        The states that became singular, in order.
    singular_trials : tuple of int
        The trial in which each became singular.
    outcomes : tuple of str
        ``"success"``, ``"failure"`` or ``"timeout"`` per trial.
    steps : tuple of int
        Control steps per trial.
    sequences : tuple of tuple of str
        Per trial, the options executed, consecutive repeats merged (a candidate shows as
        ``"candidate"``).
    failures : ndarray of shape (n_states,)
        ``n(s)``, failures charged to each state by the outer loop.
    inner_trials : ndarray of shape (n_states,)
        ``n_new(s)``, trials in which the inner loop acted in each state.
    visits : ndarray of shape (n_states, n_skills + 1 + n_candidates)
        Decisions taken per state and option (skills, the new option, the candidates).
    abandoned_states : tuple of int
        Singular states where no candidate got away, given up (``give_up=False``).
    terminated : bool
        True if the synthesis ended at S11 (a singular state where no candidate ever got
        away); then :attr:`terminated_state` names it.
    terminated_state : int or None
    seed : int
        The seed (the entropy drawn when ``synthesize`` was given ``seed=None``).
    stimuli, responses : tuple of Variable
        The environment's stimuli and responses, in observation and action order.
    params : SOSParams
    restarted : tuple of int
        The trials that started in a singular state (``restart_at_singular``).
    confirmations : tuple of (int, int)
        With ``confirm_runs``: per check, the trial after which it was made and how many
        of its greedy runs passed.
    charged_states : tuple of (int or None)
        Per trial, the state its failure was charged to (S5's ``s``; None for a trial that
        did not fail).
    q_pass : ndarray of shape (n_states, n_skills + 1), or None
        ``Q(s, m)`` at the start of the last trial that passed from the environment's start
        (the values whose greedy choices that trial made, outside exploration), None if no
        trial passed.
    graph : SkillGraph
        The graph learned over, with what was learned (:func:`policy_graph`): the skills
        and the new skill; the states as nodes (the SRU nodes, or with ``state_grid`` the
        cells as ``state`` nodes with ``<stimulus>_low``, ``<stimulus>_high``), each with
        ``state_index`` (its row of :attr:`q`), ``failures`` (``n(s)``), ``singular``
        (bool) and ``inner_trials`` (``n_new(s)``); ``transition`` edges state -> option
        (``q = Q(s, m)``, ``role="policy"``, ``visits``, ``failures`` charged to ``(s, m)``,
        ``greedy``: the first option of largest ``q``, :meth:`policy`) for every option
        taken at least once in the state and the new SRUs' option in the states of
        :attr:`new_states`; new SRU -> the state it was born in (``role="new_sru_state"``,
        ``q = 0``, ``trial``, ``candidate``); skill -> skill (``q`` = mean ``Q(s', m')`` of
        the switches observed, ``role="switch"``, ``count``) for every switch from one
        learned skill to another.  ``Q_new`` stays in :attr:`q_new` (the candidates are not
        nodes).
    """

    skills: tuple[Skill, ...]
    states: tuple[str, ...]
    owners: tuple[tuple[str, ...], ...]
    options: tuple[str, ...]
    q: FloatArray
    q_new: FloatArray
    candidates: FloatArray
    new_skill: Skill | None
    new_states: tuple[int, ...]
    new_actions: tuple[int, ...]
    new_sru_trials: tuple[int, ...]
    singular_states: tuple[int, ...]
    singular_trials: tuple[int, ...]
    outcomes: tuple[str, ...]
    steps: tuple[int, ...]
    sequences: tuple[tuple[str, ...], ...]
    failures: IntArray
    inner_trials: IntArray
    visits: IntArray
    abandoned_states: tuple[int, ...]
    terminated: bool
    terminated_state: int | None
    seed: int
    stimuli: tuple[Variable, ...]
    responses: tuple[Variable, ...]
    params: SOSParams
    graph: SkillGraph
    restarted: tuple[int, ...] = ()
    q_pass: FloatArray | None = None
    confirmations: tuple[tuple[int, int], ...] = ()
    charged_states: tuple[int | None, ...] = ()

    @property
    def trials(self) -> int:
        """Trials run."""
        return len(self.outcomes)

    @property
    def success(self) -> bool:
        """Whether some trial from the environment's own start succeeded."""
        return self.first_success is not None

    @property
    def first_success(self) -> int | None:
        """The (1-based) trial at which sequencing first succeeded (a trial restarted in a
        singular state, :attr:`restarted`, does not count), or None."""
        skip = set(self.restarted)
        return next((t for t, o in enumerate(self.outcomes, 1)
                     if o == "success" and t not in skip), None)

    @property
    def confirmed(self) -> bool:
        """Whether the run stopped on a pass that its greedy check
        (:attr:`SOSParams.confirm_runs`) confirmed: its last check passed every run."""
        return bool(self.confirmations) and \
            self.confirmations[-1][1] >= self.params.confirm_runs

    def policy(self) -> dict[str, str]:
        """The greedy option per visited state: ``{state node id: option name}`` (the
        targets of the ``greedy`` edges of :attr:`graph`)."""
        rows = policy_rows(self.states, self.options, self.q, self.visits, self.new_states,
                           self.params.bind_new_srus)
        return {self.states[s]: self.options[max(opts, key=lambda o: self.q[s, o])]
                for s, opts in rows.items()}

    def option_nodes(self) -> tuple[str, ...]:
        """The options as node ids of :attr:`graph`: the skills' names, then the new skill's
        (:data:`NEW_OPTION` when there is none)."""
        if self.new_skill is None:
            return self.options
        return (*self.options[:-1], self.new_skill.name)

    def values_from_graph(self, graph: SkillGraph | None = None) -> FloatArray:
        """``Q(s, m)`` read back from the policy edges of ``graph`` (default :attr:`graph`;
        e.g. one read from its GraphML file): equal to :attr:`q`
        (:func:`q_from_graph`)."""
        return q_from_graph(self.graph if graph is None else graph, self.option_nodes(),
                            self.params.q_init)

    def figures(self) -> dict[str, Any]:
        """JSON-ready figures of the run."""
        st = self.states
        return {
            "trials": self.trials,
            "success": self.success,
            "first_success": self.first_success,
            "success_rate": float(self.outcomes.count("success") / max(self.trials, 1)),
            "outcomes": list(self.outcomes),
            "steps": list(self.steps),
            "singular_states": [st[s] for s in self.singular_states],
            "singular_trials": list(self.singular_trials),
            "new_srus": len(self.new_states),
            "new_sru_states": [st[s] for s in self.new_states],
            "new_sru_trials": list(self.new_sru_trials),
            "new_sru_actions": [[float(v) for v in self.candidates[a]]
                                for a in self.new_actions],
            "abandoned_states": [st[s] for s in self.abandoned_states],
            "terminated": self.terminated,
            "terminated_state": None if self.terminated_state is None
            else st[self.terminated_state],
            "seed": self.seed,
        }


@dataclass(frozen=True, slots=True)
class PolicyRun:
    """One greedy episode of a learned policy (:func:`run_policy`).

    Attributes
    ----------
    outcome : str
        ``"success"``, ``"failure"`` or ``"timeout"``.
    steps : int
    sequence : tuple of str
        Options executed, consecutive repeats merged.
    states : tuple of int
        The decision states, in order.
    """

    outcome: str
    steps: int
    sequence: tuple[str, ...]
    states: tuple[int, ...]


# --------------------------------------------------------------------------- helpers
def _as_graph(skills: Any) -> SkillGraph:
    if isinstance(skills, SkillGraph):
        if not skills.skills():
            raise ValueError("skills: expected a skill graph with at least one skill, "
                             "but it has none")
        return skills
    if isinstance(skills, Skill):
        skills = (skills,)
    try:
        items = tuple(skills)
    except TypeError:
        raise TypeError(f"skills: expected a sequence of rulebase.Skill or a SkillGraph, "
                        f"but got {skills!r}") from None
    if not items:
        raise ValueError("skills: expected at least one learned skill, but got none")
    for sk in items:
        if not isinstance(sk, Skill):
            raise TypeError(f"skills: expected rulebase.Skill objects, but got {sk!r}")
    names = [sk.name for sk in items]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ValueError(f"skills: expected unique skill names, but {dup} repeat")
    if NEW_OPTION in names:
        raise ValueError(f"skills: the name {NEW_OPTION!r} is the new SRUs' option; "
                         f"rename that skill")
    return SkillGraph.from_skills(*items)


class SOSMachine:
    """Everything fixed during a synthesis: columns, states, options, candidates (also the
    state space of a :class:`planner.composite.CompositeSkill`'s greedy runs).

    :attr:`graph` is the graph learned over: the given one with the states as nodes
    (:func:`state_nodes`; the grid's cells added as ``state`` nodes), :attr:`states` their
    node ids in the order of the Q-table's rows, :attr:`option_names` the graph's skills
    in order, then :data:`NEW_OPTION`."""

    def __init__(self, graph: SkillGraph, env: Any, stimulus_names: Any,
                 params: SOSParams) -> None:
        self.graph = graph
        self.params = params
        names = graph.skills()
        self.skills = tuple(graph.skill(n) for n in names)
        self.stimuli = env_stimuli(env, stimulus_names, self.skills)
        index = {v.name: j for j, v in enumerate(self.stimuli)}
        # responses: the environment's, matched by name when it names them
        self.responses = env_responses(env, self.skills)
        self.bindings = [SkillBinding(sk, env, stimuli=self.stimuli, responses=self.responses,
                                      all_responses=True) for sk in self.skills]
        self.columns = [b.columns for b in self.bindings]
        self.act_low = self.bindings[0].act_low
        self.act_high = self.bindings[0].act_high
        self.dtype = self.bindings[0].dtype
        # states: the pool of SRUs, each fired through its owners
        # the pool in skill order (a common SRU once, where its first owner has it)
        pool = self.pool_states(graph)
        pos = {node: i for i, node in enumerate(pool)}
        self.slots = [np.array([pos[node] for node in graph.srus(n)], dtype=np.intp)
                      for n in names]
        self.grid = params.state_grid
        if self.grid is None:
            self.states = pool
            self.owners = tuple(tuple(names.index(o) for o in graph.owners(node))
                                for node in self.states)
        else:  # a uniform grid: the cells, no owners
            missing = [e[0] for e in self.grid if e[0] not in index]
            if missing:
                raise ValueError(f"SOSParams state_grid: expected stimuli among the "
                                 f"environment's {list(index)}, but {missing} are missing")
            self.grid_cols = np.array([index[e[0]] for e in self.grid], dtype=np.intp)
            self.grid_bins = np.array([e[1] for e in self.grid], dtype=np.intp)
            self.grid_lo = np.array([self.stimuli[index[e[0]]].low if e[2] is None else e[2]
                                     for e in self.grid])
            self.grid_hi = np.array([self.stimuli[index[e[0]]].high if e[3] is None else e[3]
                                     for e in self.grid])
            self.grid_width = (self.grid_hi - self.grid_lo) / self.grid_bins
            cells = list(product(*(range(int(b)) for b in self.grid_bins)))
            self.states = tuple("grid/" + ",".join(map(str, c)) for c in cells)
            self.owners = tuple(() for _ in cells)
        # the states are nodes of the graph learned over, each with its row of the Q-table
        self.graph = graph.with_states(state_nodes(self.states, self.grid, self.stimuli))
        self.n_states = len(self.states)
        self.n_pool = len(pool)
        self.n_skills = len(self.skills)
        self.new = self.n_skills  # the option index of the new SRUs
        self.option_names = (*names, NEW_OPTION)
        self.parts = params.parts_for(len(self.responses))
        self.centres, self.cand_sigmas = candidate_actions(self.responses, self.parts)
        self.log_threshold = (None if params.applicable_firing is None
                              else (math.log(params.applicable_firing)
                                    if params.applicable_firing > 0 else -math.inf))

    @staticmethod
    def pool_states(graph: SkillGraph) -> tuple[str, ...]:
        """The SRU states of ``graph``: its pool in skill order, a common SRU once, where
        its first owner has it (the rows of the Q-table without ``state_grid``)."""
        return tuple(dict.fromkeys(s for n in graph.skills() for s in graph.srus(n)))

    def observe(self, obs: Any) -> tuple[FloatArray, int, FloatArray]:
        """Stimuli ``x``, the state, and each skill's largest log firing."""
        x = np.asarray(obs, dtype=np.float64).reshape(-1)
        if x.shape[0] != len(self.stimuli) or not np.isfinite(x).all():
            raise ValueError(f"environment observation: expected {len(self.stimuli)} finite "
                             f"values, but got {obs!r}")
        L = np.full(self.n_pool, -np.inf)
        best = np.empty(self.n_skills)
        for m, sk in enumerate(self.skills):
            lf = sk.log_firing(x[self.columns[m]])
            np.maximum.at(L, self.slots[m], lf)
            best[m] = lf.max()
        if self.grid is None:
            return x, int(np.argmax(L)), best
        return x, self.cell(x), best

    def cell(self, x: FloatArray) -> int:
        """The grid cell of the stimuli ``x`` (row-major over ``state_grid``)."""
        k = np.floor((x[self.grid_cols] - self.grid_lo) / self.grid_width).astype(np.intp)
        k = np.clip(k, 0, self.grid_bins - 1)
        return int(np.ravel_multi_index(tuple(k), tuple(self.grid_bins)))

    def applicable(self, s: int, best: FloatArray) -> list[int]:
        """The skills applicable in state ``s`` at this observation (``s`` in ``I(m)``)."""
        out = set(self.owners[s])
        if self.log_threshold is not None:
            out.update(int(m) for m in np.flatnonzero(best >= self.log_threshold))
        elif self.grid is not None:
            return list(range(self.n_skills))
        return sorted(out)

    def options(self, s: int, best: FloatArray, has_new: bool, bind: bool) -> list[int]:
        """The options of the outer loop in state ``s``: the applicable skills, and the new
        SRUs' option where ``s`` has a new SRU (with ``bind``, that option alone:
        :attr:`SOSParams.bind_new_srus`)."""
        if has_new and bind:
            return [self.new]
        allowed = self.applicable(s, best)
        return [*allowed, self.new] if has_new else allowed

    def skill_action(self, m: int, x: FloatArray) -> FloatArray:
        b = self.bindings[m]
        return b.clip(b.policy(x))

    def crisp_action(self, a: int) -> FloatArray:
        return np.clip(self.centres[a], self.act_low, self.act_high)


def _choose(values: FloatArray, allowed: Sequence[int], epsilon: float,
            rng: np.random.Generator | None, keep: int | None = None,
            first_ties: bool = False) -> int:
    """Epsilon-greedy over ``allowed`` with random ties (greedy, first on ties, if no rng or
    ``first_ties``); ``keep`` (an option in ``allowed``) wins the greedy choice on ties."""
    if rng is not None and epsilon > 0.0 and rng.random() < epsilon:
        return int(allowed[int(rng.integers(len(allowed)))])
    v = values[list(allowed)]
    if keep is not None and keep in allowed and values[keep] >= v.max():
        return int(keep)
    if rng is None or first_ties:
        return int(allowed[int(np.argmax(v))])
    top = np.flatnonzero(v >= v.max())
    return int(allowed[int(top[rng.integers(top.size)])]) if top.size > 1 \
        else int(allowed[int(top[0])])


def _merge(seq: list[str], name: str) -> None:
    if not seq or seq[-1] != name:
        seq.append(name)


class _State:
    """The mutable learning state of one synthesis."""

    def __init__(self, mach: SOSMachine, params: SOSParams) -> None:
        S, M, A = mach.n_states, mach.n_skills, mach.centres.shape[0]
        self.q = np.full((S, M + 1), params.q_init)
        self.q_new = np.full((S, A), params.q_new_init)
        self.failures = np.zeros(S, dtype=np.intp)
        self.inner_trials = np.zeros(S, dtype=np.intp)
        self.inner_failures = np.zeros(S, dtype=np.intp)  # n_new(s) with record_on_escape
        self.trial = 0
        self.escaped: dict[int, int] = {}  # this trial's last escaping candidate per state
        # record_safe_steps: per state, this trial's (decision index, step) after that
        # escape; the (decision index, state, step) of the trial's charged failure
        self.escaped_at: dict[int, tuple[int, int]] = {}
        self.charged_at: tuple[int, int, int] | None = None
        self.charged_pose: tuple[float, ...] | None = None  # restart_new_singular
        self.entry_pose: dict[int, tuple[float, ...]] = {}  # this trial's pose entering s
        self.visits = np.zeros((S, M + 1 + A), dtype=np.intp)
        self.escapes = np.zeros((S, A), dtype=np.intp)
        self.charged = np.zeros((S, M + 1 + A), dtype=np.intp)  # failures per (s, option)
        self.tried = np.zeros((S, A), dtype=bool)
        self.obs_sum = np.zeros((S, len(mach.stimuli)))
        self.obs_n = np.zeros(S, dtype=np.intp)
        self.pending: set[int] = set()  # singular, no new SRU yet
        self.abandoned: list[int] = []  # singular, given up (give_up=False)
        self.singular: list[tuple[int, int]] = []
        self.new_srus: dict[int, int] = {}  # state -> candidate
        self.new_order: list[tuple[int, int, int]] = []  # (state, candidate, trial)
        self.switches: dict[tuple[int, int], list[float]] = {}


def _no_escape(mach: SOSMachine, st: _State, s: int, trial: int, params: SOSParams) -> bool:
    """No candidate left state ``s`` safely: with ``give_up``, whether the run ends (S11);
    otherwise the state is abandoned and handed back to the learned skills (False)."""
    log.info("SOS trial %d: no candidate left state %s safely", trial, mach.states[s])
    if params.give_up:  # S11
        return True
    st.pending.discard(s)
    st.abandoned.append(s)
    return False


def _record(mach: SOSMachine, st: _State, s: int, a: int) -> None:
    """S10: the new SRU of state ``s`` takes candidate ``a`` (a state with a new SRU that
    became singular again gets a new one in its place, recorded at this trial)."""
    st.pending.discard(s)
    st.new_srus[s] = a
    st.new_order = [entry for entry in st.new_order if entry[0] != s]
    st.new_order.append((s, a, st.trial))
    st.q[s, mach.new] = st.q_new[s, a]
    log.info("SOS trial %d: new SRU in state %s, action %s", st.trial, mach.states[s],
             mach.centres[a].tolist())


def _value(mach: SOSMachine, st: _State, s: int, best: FloatArray) -> float:
    """``V(s)``: the best value among the options available in ``s`` at this observation."""
    if s in st.pending:
        return float(st.q_new[s].max())
    allowed = mach.options(s, best, s in st.new_srus, mach.params.bind_new_srus)
    return float(st.q[s, allowed].max())


def _charged_where_taken(st: _State, s: int, skills: Sequence[int]) -> bool:
    """Whether every one of ``skills`` taken in state ``s`` has had a failure charged to
    ``(s, m)`` (``direct_fail``'s test; ``chain_states="charged"``)."""
    return all(st.charged[s, m] > 0 for m in skills if st.visits[s, m] > 0)


def _chain_goes_on(mach: SOSMachine, st: _State, s: int, best: FloatArray) -> bool:
    """``inner_chain``: whether the inner loop keeps control in state ``s`` (no applicable
    learned skill has ``s`` in its ``I``, as :attr:`SOSParams.chain_states` reads it)."""
    skills = mach.applicable(s, best)
    if mach.params.chain_states == "charged":
        return _charged_where_taken(st, s, skills)
    return float(st.q[s, skills].max()) < 0.0


def _episode(mach: SOSMachine, st: _State | None, env: Any, reset_seed: int | None,
             options: dict[str, Any] | None, max_steps: int | None,
             rng: np.random.Generator | None, learn: bool, q: FloatArray | None = None,
             new_srus: dict[int, int] | None = None, pending: set[int] | None = None,
             q_new: FloatArray | None = None, explore: bool = True,
             first: int | None = None
             ) -> tuple[str, int, list[str], list[int], set[int]]:
    """Run one episode; learn (update ``st``) if ``learn``, with epsilon-greedy choices if
    also ``explore``; ``first``: the candidate the first decision takes (the replays of
    ``charge_escape``).  Returns the outcome, steps, merged option sequence, decision
    states and the states where the inner loop acted."""
    p = mach.params
    eps, eps_new = (p.epsilon, p.epsilon_new) if learn and explore else (0.0, 0.0)
    qt = st.q if st is not None else q
    qn = st.q_new if st is not None else q_new
    news = st.new_srus if st is not None else (new_srus or {})
    pend = st.pending if st is not None else (pending or set())
    obs, _ = env.reset(seed=reset_seed, options=options)
    x, s, best = mach.observe(obs)
    n = 0
    seq: list[str] = []
    decisions: list[int] = []
    inner_here: set[int] = set()
    starts: list[tuple[int, int, int]] = []  # (step, state, option) of each decision
    escape = st is not None and learn and p.charge_escape > 0
    # the pose at each decision (charge_escape), and with escape_motion="recorded" the
    # motion the robot held there: (x, y, theta[, speed, turn_rate])
    poses: list[tuple[float, ...]] = []
    motion = escape and p.escape_motion == "recorded"
    # restart_new_singular: the pose at each decision, for S7 after S5
    dposes: list[tuple[float, ...]] | None = (
        [] if st is not None and learn and p.restart_at_singular and p.restart_new_singular
        else None)
    last_option: int | None = None
    chain = st is not None and learn and p.inner_chain and p.record_on_escape
    run: list[int] = []  # the states of the inner loop's decisions since it took control
    seg_cap = p.max_segment_steps
    seg_min = min(p.min_segment_steps, seg_cap)
    while True:
        # ---- decide (S3 outer, S8 inner) -------------------------------------------
        inner = p.create_srus and first is None and (
            s in pend or (chain and bool(run) and s not in news
                          and _chain_goes_on(mach, st, s, best)))
        if inner:
            run.append(s)
        else:
            run.clear()
        if first is not None:  # a replay of charge_escape: the candidate given
            option, name, first = mach.new + 1 + first, "candidate", None
        elif inner:
            A = qn.shape[1]
            a = _choose(qn[s], range(A), eps_new, rng,
                        first_ties=p.greedy_ties and not p.inner_random_ties)
            option, name = mach.new + 1 + a, "candidate"
            inner_here.add(s)
            if st is not None and p.restart_at_singular and s not in st.entry_pose:
                st.entry_pose[s] = tuple(float(v) for v in getattr(env, "unwrapped", env).pose)
            if st is not None:
                st.tried[s, a] = True
                st.obs_sum[s] += x
                st.obs_n[s] += 1
        else:
            allowed = mach.options(s, best, s in news, p.bind_new_srus)
            m = _choose(qt[s], allowed, eps, rng,
                        last_option if p.keep_option else None, p.greedy_ties)
            option, name = m, mach.option_names[m]
            if st is not None and last_option is not None and last_option < mach.new \
                    and m != last_option and m < mach.new:
                st.switches.setdefault((last_option, m), []).append(float(qt[s, m]))
        decisions.append(s)
        starts.append((n, s, option))
        if dposes is not None:
            dposes.append(tuple(float(v) for v in getattr(env, "unwrapped", env).pose))
        if escape:
            base = getattr(env, "unwrapped", env)
            poses.append(tuple(float(v) for v in (*base.pose, *(base.motion if motion else ()))))
        _merge(seq, name)
        if st is not None:
            st.visits[s, option] += 1
        # ---- execute one semi-MDP step ----------------------------------------------
        k = 0
        while True:
            if option < mach.new:
                y = mach.skill_action(option, x)
            elif option == mach.new:
                y = mach.crisp_action(news[s])
            else:
                y = mach.crisp_action(option - mach.new - 1)
            obs, _, terminated, truncated, info = env.step(y.astype(mach.dtype))
            n += 1
            k += 1
            done = bool(terminated or truncated or (max_steps is not None and n >= max_steps))
            x, s2, best = mach.observe(obs)
            if done or (s2 != s and k >= seg_min) or k >= seg_cap:
                break
        outcome = episode_outcome(bool(terminated), info) if done else ""
        failed = outcome == "failure" or (outcome == "timeout" and p.punish_timeout)
        # ---- update (S4 outer, S9 inner) -------------------------------------------
        if learn and st is not None:
            r = p.failure_reward if failed else 0.0
            if inner:
                a = option - mach.new - 1
                target = r if done else r + p.delta * _value(mach, st, s2, best)
                st.q_new[s, a] += p.beta * (target - st.q_new[s, a])
                if not failed and (s2 != s or outcome == "success"):
                    st.escapes[s, a] += 1
                    if p.record_on_escape:  # S10: kept if the trial does not fail
                        st.escaped[s] = a
                        for c in run:  # the robot is out of the states the loop ran
                            st.escaped_at[c] = (len(starts), n)
            else:
                target = r if done else r + p.gamma * _value(mach, st, s2, best)
                st.q[s, option] += p.alpha * (target - st.q[s, option])
            if failed:
                # S5: charged to the last decision (or the one charge_steps before)
                j = (_escapable(mach, st, env, reset_seed, options, starts, poses, n)
                     if escape and outcome == "failure" else None)
                if j is None:
                    j = len(starts) - 1
                    if p.charge_steps > 0:
                        j = next((i for i in range(len(starts) - 1, -1, -1)
                                  if n - starts[i][0] >= p.charge_steps), 0)
                _, cs, co = starts[j]
                st.charged_at = (j, cs, n)
                if dposes is not None:
                    st.charged_pose = dposes[j]
                if not inner or cs != s:
                    st.failures[cs] += 1
                st.charged[cs, co] += 1
        if done:
            return outcome, n, seq, decisions, inner_here
        last_option = option if option < mach.new else None
        s = s2


def _escapable(mach: SOSMachine, st: _State, env: Any, reset_seed: int | None,
               options: dict[str, Any] | None, starts: list[tuple[int, int, int]],
               poses: list[tuple[float, ...]], contact: int) -> int | None:
    """``charge_escape``: the index in ``starts`` of the latest decision, begun at most
    ``escape_lookback`` steps before the collision at step ``contact``, from whose pose some
    candidate (one option's execution, then the greedy policy of ``st``'s values) goes
    ``charge_escape`` steps without a failure; None if none does.  Replays only: nothing
    is learned, and the episode they follow has ended (the environment is reset)."""
    p = mach.params
    for j in range(len(starts) - 1, -1, -1):
        if contact - starts[j][0] > p.escape_lookback:
            break
        opts = {**(options or {}), "start_pose": poses[j][:3]}
        if len(poses[j]) > 3:  # escape_motion="recorded": the speed the robot had there
            opts["start_speed"], opts["start_turn_rate"] = poses[j][3], poses[j][4]
        for a in range(mach.centres.shape[0]):
            outcome = _episode(mach, None, env, reset_seed, opts, p.charge_escape, None,
                               False, q=st.q, new_srus=st.new_srus, pending=set(),
                               q_new=st.q_new, first=a)[0]
            if outcome != "failure":
                return j
    return None


def _new_skill(mach: SOSMachine, st: _State, name: str) -> Skill | None:
    """The new SRUs recorded so far as a skill over the environment's stimuli."""
    if not st.new_order:
        return None
    srus = []
    for j, (s, a, _trial) in enumerate(st.new_order):
        mean = st.obs_sum[s] / max(int(st.obs_n[s]), 1)
        sig = np.array([v.span for v in mach.stimuli])
        if mach.grid is None:
            node = mach.states[s]
            owner = mach.owners[s][0]
            sru = mach.graph.sru(node)
            for g, col in zip(sru.premise, mach.columns[owner], strict=True):
                sig[col] = g.sigma
        else:  # half a cell on the grid's stimuli
            sig[mach.grid_cols] = mach.grid_width / 2.0
        premise = tuple(Gaussian(float(m), float(w)) for m, w in zip(mean, sig, strict=True))
        consequent = tuple(Gaussian(float(c), float(w)) for c, w in
                           zip(mach.centres[a], mach.cand_sigmas[a], strict=True))
        srus.append(SRU(premise, consequent, f"new{j + 1}"))
    return Skill(name, mach.stimuli, mach.responses, tuple(srus))


def state_nodes(states: Sequence[str], grid: Sequence[tuple[Any, ...]] | None = None,
                stimuli: Sequence[Variable] = ()) -> list[tuple[str, dict[str, Any]]]:
    """The states as skill-graph nodes: ``(node id, attrs)`` for
    :meth:`rulebase.SkillGraph.with_states`.

    Every state gets ``state_index``, its row of the Q-table (the order of ``states``).  With
    a ``grid`` (:attr:`SOSParams.state_grid`; ``states`` its cells in row-major order) each
    cell also gets, per stimulus of the grid, ``<stimulus>_low`` and ``<stimulus>_high``: its
    part of ``[low, high]`` (``stimuli`` give the ranges of the entries whose bounds are
    None, the first of each name; values outside the range fall into the end cells).
    """
    if grid is None:
        return [(node, {"state_index": i}) for i, node in enumerate(states)]
    by_name: dict[str, Variable] = {}
    for v in stimuli:  # the first variable of a name counts
        by_name.setdefault(v.name, v)
    axes = []
    for e in grid:
        name, bins = e[0], int(e[1])
        lo, hi = (e[2], e[3]) if len(e) == 4 and e[2] is not None else (None, None)
        if lo is None:
            if name not in by_name:
                raise ValueError(f"state grid: expected the range of stimulus {name!r} "
                                 f"among {list(by_name)}, but it is missing")
            lo, hi = by_name[name].low, by_name[name].high
        w = (float(hi) - float(lo)) / bins
        axes.append([(f"{name}_low", float(lo) + k * w, f"{name}_high",
                      float(hi) if k + 1 == bins else float(lo) + (k + 1) * w)
                     for k in range(bins)])
    cells = list(product(*axes))
    if len(cells) != len(states):
        raise ValueError(f"state grid: expected {len(cells)} cells, but got {len(states)} "
                         f"states")
    out = []
    for i, (node, cell) in enumerate(zip(states, cells, strict=True)):
        attrs: dict[str, Any] = {"state_index": i}
        for k_lo, v_lo, k_hi, v_hi in cell:
            attrs[k_lo] = v_lo
            attrs[k_hi] = v_hi
        out.append((node, attrs))
    return out


def pass_values(q_pass: FloatArray, q: FloatArray) -> FloatArray:
    """The values of a pass: ``Q(s, m)`` as the passing trial started with them (``q_pass``),
    the new SRUs' option (the last column) as it is in ``q`` (the check of
    ``confirm_values="pass"`` and :meth:`planner.composite.CompositeSkill.from_result`'s
    ``values="pass"``)."""
    out = q_pass.copy()
    out[:, -1] = q[:, -1]
    return out


def policy_rows(states: Sequence[str], options: Sequence[str], q: FloatArray,
                visits: IntArray, new_states: Sequence[int], bind_new: bool = False
                ) -> dict[int, list[int]]:
    """The (state, option) pairs of a learned policy: ``{state row: [option columns]}``.

    A state's options are those taken there at least once (``visits[s, o] > 0`` among the
    ``len(options)`` option columns), and the new SRUs' option (the last column) in the
    states of :attr:`SOSResult.new_states` (with ``bind_new``, that option alone:
    :attr:`SOSParams.bind_new_srus`); states with none are left out.  The greedy option of
    a row is its first of largest ``q``.
    """
    n_opt = len(options)
    news = set(new_states)
    out: dict[int, list[int]] = {}
    for s in range(len(states)):
        if bind_new and s in news:
            out[s] = [n_opt - 1]
            continue
        seen = [o for o in range(n_opt) if visits[s, o] > 0 or (o == n_opt - 1 and s in news)]
        if seen:
            out[s] = seen
    return out


def policy_graph(graph: SkillGraph,
                 rows: Mapping[str, Mapping[str, tuple[float, Mapping[str, Any]]]],
                 new_skill: Skill | None = None,
                 new_states: Mapping[str, tuple[str, Mapping[str, Any]]] | None = None,
                 state_attrs: Iterable[tuple[str, Mapping[str, Any]]] = (),
                 switches: Iterable[tuple[str, str, float, Mapping[str, Any]]] = (),
                 bound: Iterable[str] = ()) -> SkillGraph:
    """The skill graph of a learned policy (docs/readings/synthesis.md section 12).

    :attr:`SOSResult.graph` and :meth:`planner.composite.CompositeSkill.graph` are this
    function of what they hold.

    Parameters
    ----------
    graph : SkillGraph
        The graph learned over: the skills and the states (:func:`state_nodes`).
    rows : mapping
        ``{state id: {option node id: (q, attrs)}}``, options in option order: one
        ``transition`` edge state -> option each, ``q``, ``role="policy"``, ``greedy``
        (the first option of largest ``q`` in the row) and ``attrs``.
    new_skill : Skill, optional
        The new SRUs, added as a skill.
    new_states : mapping, optional
        ``{new SRU name: (state id, attrs)}``: a ``transition`` edge from the new SRU's node
        to the state it was born in, ``role="new_sru_state"``, ``q=0`` (no value is learned
        on it) and ``attrs``.
    state_attrs : iterable of (state id, attrs)
        Scalar attributes set on state nodes (:meth:`rulebase.SkillGraph.with_states`).
    switches : iterable of (skill, skill, q, attrs)
        ``transition`` edges skill -> skill, ``role="switch"``.
    bound : iterable of str
        States whose new SRU acts alone (:attr:`SOSParams.bind_new_srus`): the edge to the
        new SRUs' option is the greedy one, whatever the values the learned skills' edges
        there keep.
    """
    bound = set(bound)
    if bound and new_skill is None:
        raise ValueError(f"policy_graph: expected a new skill for the bound states, but got "
                         f"None for {sorted(bound)[:3]}")
    g = graph
    if new_skill is not None:
        g = g.add_skill(new_skill)
    g = g.with_states(state_attrs)
    edges: list[tuple[Any, ...]] = []
    for s, row in rows.items():
        if not row:
            continue
        if s in bound:
            if new_skill.name not in row:
                raise ValueError(f"policy_graph: expected an edge to {new_skill.name!r} in "
                                 f"the bound state {s!r}, but its options are {list(row)}")
            greedy = new_skill.name
        else:
            greedy = max(row, key=lambda o: row[o][0])  # the first of largest q
        for o, (qv, attrs) in row.items():
            edges.append((s, o, qv, {"role": "policy", **attrs, "greedy": o == greedy}))
    for sru, (s, attrs) in (new_states or {}).items():
        if new_skill is None:
            raise ValueError(f"policy_graph: expected a new skill with the new SRUs, but "
                             f"got None for {sru!r}")
        edges.append((sru_node_id(new_skill.name, sru), s, 0.0,
                      {"role": "new_sru_state", **attrs}))
    for a, b, qv, attrs in switches:
        edges.append((a, b, qv, {"role": "switch", **attrs}))
    return g.with_transitions(edges)


def q_from_graph(graph: SkillGraph, options: Sequence[str], q_init: float) -> FloatArray:
    """The Q-table read back from a policy graph's edges (the inverse of
    :func:`policy_graph` on :attr:`SOSResult.graph`).

    Rows: the nodes with a ``state_index``, in its order; columns: ``options`` (node ids of
    the options, in column order); each ``role="policy"`` edge state -> option gives its
    ``q``, every other entry is ``q_init``.
    """
    G = graph.graph
    found = sorted((d["state_index"], n) for n, d in G.nodes(data=True) if "state_index" in d)
    index = [i for i, _ in found]
    if index != list(range(len(found))):
        raise ValueError(f"q_from_graph: expected state_index 0..{len(found) - 1} once each, "
                         f"but got {index[:12]}")
    rows = {i: n for i, n in found}
    col = {o: j for j, o in enumerate(options)}
    q = np.full((len(rows), len(options)), float(q_init))
    for i, n in rows.items():
        for _, o, d in G.out_edges(n, data=True):
            if d["kind"] == "transition" and d.get("role") == "policy":
                if o not in col:
                    raise ValueError(f"q_from_graph: expected options among {list(options)}, "
                                     f"but state {n!r} has an edge to {o!r}")
                q[i, col[o]] = d["q"]
    return q


def _graph(mach: SOSMachine, st: _State, new_skill: Skill | None) -> SkillGraph:
    """:attr:`SOSResult.graph` (:func:`policy_graph` of the learning state): every value
    learned, the learned skills' in a state bound to its new SRU too, so that
    :func:`q_from_graph` gives ``Q`` back."""
    names = mach.option_names
    if new_skill is not None:
        names = (*names[:-1], new_skill.name)
    new_states = [s for s, _, _ in st.new_order]
    rows = {mach.states[s]: {names[o]: (float(st.q[s, o]),
                                        {"visits": int(st.visits[s, o]),
                                         "failures": int(st.charged[s, o])})
                             for o in opts}
            for s, opts in policy_rows(mach.states, mach.option_names, st.q, st.visits,
                                       new_states).items()}
    bound = [mach.states[s] for s in new_states] if mach.params.bind_new_srus else []
    singular = {s for s, _ in st.singular}
    state_attrs = [(node, {"failures": int(st.failures[s]), "singular": s in singular,
                           "inner_trials": int(st.inner_trials[s])})
                   for s, node in enumerate(mach.states)]
    born = {} if new_skill is None else {
        sru.name: (mach.states[s], {"trial": int(t), "candidate": int(a)})
        for sru, (s, a, t) in zip(new_skill.srus, st.new_order, strict=True)}
    switches = [(names[a], names[b], float(np.mean(qs)), {"count": len(qs)})
                for (a, b), qs in sorted(st.switches.items())]
    return policy_graph(mach.graph, rows, new_skill, born, state_attrs, switches, bound)


# --------------------------------------------------------------------------- public
def check_skills(skills: Sequence[Skill] | SkillGraph, env: Any, *,
                 stimulus_names: Sequence[str] | None = None,
                 params: SOSParams | None = None) -> tuple[str, ...]:
    """Check that ``skills`` can run on ``env`` as :func:`synthesize` needs; return the states.

    Raises the errors :func:`synthesize` would raise (``ValueError``, ``TypeError``), without
    running an episode.

    Returns
    -------
    tuple of str
        The skill-graph node ids of the states (the pool of SRUs, in skill order).
    """
    params = SOSParams() if params is None else params
    if not isinstance(params, SOSParams):
        raise TypeError(f"params: expected SOSParams, but got {params!r}")
    return tuple(SOSMachine(_as_graph(skills), env, stimulus_names, params).states)


def _check_state_access(env: Any, params: SOSParams) -> None:
    """A clear error when an option that puts the robot back where it was
    (``restart_at_singular``, ``charge_escape``, ``escape_motion="recorded"``) meets an
    environment that cannot say where it is."""
    base = getattr(env, "unwrapped", env)
    needs = [(opt, "pose", "(env.unwrapped.pose) and a start_pose reset option")
             for opt, on in (("restart_at_singular", params.restart_at_singular),
                             ("charge_escape", params.charge_escape)) if on]
    if params.charge_escape and params.escape_motion == "recorded":
        needs.append(("escape_motion='recorded'", "motion",
                      "(env.unwrapped.motion, (speed, turn_rate)) and start_speed and "
                      "start_turn_rate reset options"))
    for opt, attr, what in needs:
        if not (hasattr(type(base), attr) or hasattr(base, attr)):
            raise ValueError(f"{opt}: expected an environment with a {attr} {what}, but "
                             f"{type(env).__name__} has no {attr}")


def synthesize(skills: Sequence[Skill] | SkillGraph, env: Any, *, max_trials: int = 100,
               params: SOSParams | None = None, seed: Any = None,
               options: dict[str, Any] | None = None, max_steps: int | None = None,
               callback: Callable[[int, str, int], Any] | None = None,
               stimulus_names: Sequence[str] | None = None, stop_at_success: bool = True,
               new_skill_name: str = "new_srus", passes_to_stop: int = 1) -> SOSResult:
    """Synthesize a new skill from learned ones by the SOS algorithm (one test).

    Parameters
    ----------
    skills : sequence of Skill, or SkillGraph
        The learned skills.  Their stimuli are taken from the environment's observation by
        name; their responses must be the environment's (any order).  A skill graph's
        common SRUs are one state each, owned by both skills.
    env : gymnasium.Env
        Box observation and action spaces; failure is ``terminated`` without
        ``info["success"]``.
    max_trials : int
        Upper limit of trials.
    params : SOSParams, optional
        Default: the paper's readings (``SOSParams()``).
    seed : int, optional
        An integer >= 0: ``SeedSequence(seed)`` spawns the streams of the outer choices, the
        inner choices and the trials' reset seeds.  None draws fresh entropy (kept in the
        result).
    options : dict, optional
        Passed to every ``env.reset``.
    max_steps : int, optional
        Cap on the control steps of a trial (a timeout), on top of the environment's own.
    callback : callable, optional
        ``callback(trial, outcome, steps)`` after each trial (``trial`` 1-based).
    stimulus_names : sequence of str, optional
        The observation's column names, for environments that do not declare
        ``env.stimuli`` (a tuple of :class:`rulebase.Variable`).
    stop_at_success : bool
        Stop at the first successful trial (S12).  False runs all ``max_trials``.
    new_skill_name : str
        Name of the skill that holds the new SRUs.
    passes_to_stop : int
        With ``stop_at_success``: stop once this many consecutive trials succeeded (1: at
        the first success).

    Returns
    -------
    SOSResult

    Raises
    ------
    ValueError
        A skill's stimuli that the environment lacks, responses that differ from the
        environment's, spaces of the wrong shape, arguments out of range.
    TypeError
        Arguments of the wrong type.

    Examples
    --------
    >>> import numpy as np
    >>> from rulebase import SRU, Gaussian, Skill, Variable
    >>> from toyenv import BandEnv                         # doctest: +SKIP
    >>> x, u = Variable("x0", -1, 1), Variable("u0", -1, 1)
    >>> push = Skill("push", (x,), (u,), (SRU((Gaussian(0, 1),), (Gaussian(-0.5, 0.1),)),))
    >>> r = synthesize([push], BandEnv(1), max_trials=3, seed=0,
    ...                stimulus_names=["x0"])             # doctest: +SKIP
    """
    params = SOSParams() if params is None else params
    if not isinstance(params, SOSParams):
        raise TypeError(f"params: expected SOSParams, but got {params!r}")
    max_trials = check_count(max_trials, "max_trials", False)  # type: ignore[assignment]
    max_steps = check_count(max_steps, "max_steps", True)
    passes_to_stop = check(passes_to_stop, Interval(int, 1, None), "passes_to_stop")
    if callback is not None and not callable(callback):
        raise TypeError(f"callback: expected a callable, but got {callback!r}")
    if not isinstance(new_skill_name, str):
        raise TypeError(f"new_skill_name: expected a str, but got {new_skill_name!r}")
    graph = _as_graph(skills)
    if new_skill_name in graph.skills():
        raise ValueError(f"new_skill_name: expected a name other than the skills', "
                         f"but got {new_skill_name!r}")
    mach = SOSMachine(graph, env, stimulus_names, params)
    ss, seed_value = seed_sequence(seed)
    outer_ss, env_ss = ss.spawn(2)
    rng = np.random.default_rng(outer_ss)
    env_rng = np.random.default_rng(env_ss)
    st = _State(mach, params)
    outcomes: list[str] = []
    steps: list[int] = []
    sequences: list[tuple[str, ...]] = []
    terminated, term_state = False, None
    run = 0  # consecutive successful trials
    q_pass: FloatArray | None = None
    restart: tuple[float, ...] | None = None  # S7: the pose of s_new for the next trial
    restarted: list[int] = []
    confirm_rng: np.random.Generator | None = None  # the reset seeds of confirm_runs
    confirmations: list[tuple[int, int]] = []
    charged_states: list[int | None] = []
    _check_state_access(env, params)
    for trial in range(1, max_trials + 1):
        reset_seed = int(env_rng.integers(2**31 - 1))
        st.trial = trial
        st.escaped = {}
        st.escaped_at = {}
        st.charged_at = None
        st.charged_pose = None
        st.entry_pose = {}
        before = st.failures.copy()
        opts = options if restart is None else {**(options or {}), "start_pose": restart}
        q_start = st.q.copy()
        if restart is not None:
            restarted.append(trial)
        explore = not (params.confirm_greedy and run > 0)
        outcome, n, seq, _dec, inner_here = _episode(mach, st, env, reset_seed, opts,
                                                     max_steps, rng, True, explore=explore)
        outcomes.append(outcome)
        steps.append(n)
        sequences.append(tuple(seq))
        charged_states.append(None if st.charged_at is None else int(st.charged_at[1]))
        # S5: a state whose failure count reached n_accept becomes singular
        s5_pose: tuple[float, ...] | None = None  # restart_new_singular: S7 after S6
        if params.create_srus:
            for s in np.flatnonzero((st.failures >= params.n_accept) & (st.failures > before)):
                s = int(s)
                if s in st.pending or any(s == t for t, _ in st.singular):
                    continue
                if params.all_fail and params.direct_fail:
                    if not _charged_where_taken(st, s, range(mach.n_skills)):
                        continue
                elif params.all_fail:
                    tried = st.visits[s, :mach.n_skills] > 0
                    if not (st.q[s, :mach.n_skills][tried] < 0).all():
                        continue
                st.pending.add(s)
                st.singular.append((s, trial))
                if st.charged_at is not None and st.charged_at[1] == s:
                    s5_pose = st.charged_pose
                log.info("SOS trial %d: state %s is singular", trial, mach.states[s])
        # S10: inner trials counted; at n_accept_new, record the new SRU or give up (S11)
        for s in sorted(inner_here):
            st.inner_trials[s] += 1
            if params.record_on_escape:  # n_new(s): the failed trials of the inner loop in s
                safe = outcome == "success" or (outcome == "timeout" and
                                                not params.punish_timeout)
                if not safe and params.record_safe_steps and s in st.escaped \
                        and st.charged_at is not None:
                    (j_out, n_out), (j, cs, n_fail) = st.escaped_at[s], st.charged_at
                    safe = (j >= j_out and cs != s
                            and n_fail - n_out >= params.record_safe_steps)
                if s in st.pending and s in st.escaped and safe:
                    _record(mach, st, s, st.escaped[s])
                    continue
                if s not in st.pending:  # inner_chain: a state of a chain
                    if safe and s in st.escaped and s not in st.new_srus:
                        _record(mach, st, s, st.escaped[s])
                    continue
                if not safe:
                    st.inner_failures[s] += 1
                if (s in st.pending and st.inner_failures[s] >= params.n_accept_new
                        and _no_escape(mach, st, s, trial, params)):
                    terminated, term_state = True, s
                continue
            if st.inner_trials[s] < params.n_accept_new:
                continue
            tried = np.flatnonzero(st.tried[s])
            safe = tried[st.escapes[s, tried] > 0]
            if safe.size == 0:
                if _no_escape(mach, st, s, trial, params):
                    terminated, term_state = True, s
                continue
            a = int(max(safe, key=lambda j: (st.q_new[s, j], st.escapes[s, j], -j)))
            _record(mach, st, s, a)
        log.debug("SOS trial %d: %s after %d steps, %s", trial, outcome, n, seq)
        if callback is not None:
            callback(trial, outcome, n)
        from_start = restart is None
        restart = None
        if params.restart_at_singular and outcome != "success":
            # S7: s <- s_new, the last state still learning where the inner loop acted
            back = [s for s in st.entry_pose if s in st.pending]
            if back:
                restart = st.entry_pose[back[-1]]
            elif s5_pose is not None:
                restart = s5_pose
        if from_start:
            run = run + 1 if outcome == "success" else 0
            if outcome == "success":
                q_pass = q_start
        if stop_at_success and run >= passes_to_stop and params.confirm_runs \
                and not terminated:
            if confirm_rng is None:
                confirm_rng = np.random.default_rng(ss.spawn(1)[0])
            q_check = pass_values(q_start, st.q) if params.confirm_values == "pass" else st.q
            passed = sum(
                _episode(mach, None, env, int(confirm_rng.integers(2**31 - 1)), options,
                         max_steps, None, False, q=q_check, new_srus=st.new_srus,
                         pending=set(), q_new=st.q_new)[0] == "success"
                for _ in range(params.confirm_runs))
            confirmations.append((trial, passed))
            if passed < params.confirm_runs:
                continue
        if terminated or (stop_at_success and run >= passes_to_stop):
            break
    new_skill = _new_skill(mach, st, new_skill_name)
    return SOSResult(
        skills=mach.skills,
        states=tuple(mach.states),
        owners=tuple(tuple(mach.option_names[o] for o in os) for os in mach.owners),
        options=mach.option_names,
        q=st.q.copy(),
        q_new=st.q_new.copy(),
        candidates=mach.centres.copy(),
        new_skill=new_skill,
        new_states=tuple(s for s, _, _ in st.new_order),
        new_actions=tuple(a for _, a, _ in st.new_order),
        new_sru_trials=tuple(t for _, _, t in st.new_order),
        singular_states=tuple(s for s, _ in st.singular),
        singular_trials=tuple(t for _, t in st.singular),
        outcomes=tuple(outcomes),
        steps=tuple(steps),
        sequences=tuple(sequences),
        failures=st.failures.copy(),
        inner_trials=st.inner_trials.copy(),
        visits=st.visits.copy(),
        abandoned_states=tuple(st.abandoned),
        terminated=terminated,
        terminated_state=term_state,
        seed=seed_value,
        stimuli=mach.stimuli,
        responses=mach.responses,
        params=params,
        graph=_graph(mach, st, new_skill),
        restarted=tuple(restarted),
        q_pass=q_pass,
        confirmations=tuple(confirmations),
        charged_states=tuple(charged_states),
    )


def run_policy(result: SOSResult, env: Any, *, seed: Any = None,
               options: dict[str, Any] | None = None, max_steps: int | None = None,
               stimulus_names: Sequence[str] | None = None) -> PolicyRun:
    """Replay a learned policy greedily for one episode (no exploration, no learning).

    In each state the option of largest ``Q(s, m)`` among those applicable is executed (the
    new SRU where one was recorded); in a singular state still without a new SRU, the
    candidate of largest ``Q_new``.  Ties go to the first option.

    Parameters
    ----------
    result : SOSResult
    env : gymnasium.Env
        The task (the same stimuli and responses as in :func:`synthesize`).
    seed : int, optional
        Passed to ``env.reset``.
    options : dict, optional
        Passed to ``env.reset``.
    max_steps : int, optional
        Cap on the control steps (a timeout).
    stimulus_names : sequence of str, optional
        As for :func:`synthesize`.

    Returns
    -------
    PolicyRun
    """
    if not isinstance(result, SOSResult):
        raise TypeError(f"result: expected an SOSResult, but got {result!r}")
    max_steps = check_count(max_steps, "max_steps", True)
    if seed is not None:
        seed = seed_sequence(seed)[1]
    graph = _pool_graph(result)
    mach = SOSMachine(graph, env, stimulus_names, result.params)
    if tuple(mach.states) != result.states:
        raise ValueError("result: its states do not match the skills' SRUs")
    news = dict(zip(result.new_states, result.new_actions, strict=True))
    done_inner = set(result.new_states)
    pending = {s for s in result.singular_states
               if s not in done_inner and s not in result.abandoned_states}
    outcome, n, seq, decisions, _ = _episode(
        mach, None, env, seed, options, max_steps, None, False, q=result.q, new_srus=news,
        pending=pending, q_new=result.q_new)
    return PolicyRun(outcome, n, tuple(seq), tuple(decisions))


def _pool_graph(result: SOSResult) -> SkillGraph:
    """The learned skills' part of the result's graph (with its common SRUs; the grid's
    state nodes are made again by the machine)."""
    H = result.graph.to_networkx()
    keep = set(n for n in result.options if n != NEW_OPTION)
    drop = [n for n, d in H.nodes(data=True)
            if d["kind"] == "state" or (d["kind"] == "skill" and n not in keep)
            or (d["kind"] == "sru" and not any(u in keep for u in H.predecessors(n)
                                               if H.nodes[u]["kind"] == "skill"))]
    H.remove_nodes_from(drop)
    H.remove_edges_from([(u, v) for u, v, d in H.edges(data=True) if d["kind"] == "transition"])
    return SkillGraph(H)
