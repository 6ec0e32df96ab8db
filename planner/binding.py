"""One skill bound to one Gymnasium environment: columns, normalisation, clipping, outcome, seed.

A :class:`SkillBinding` says where a skill's stimuli are in the environment's observation and
where its responses go in the action vector, holds the normalisation constants of its
variables and the action space's bounds, and turns the skill's responses into an action the
environment accepts.  The AHC (:func:`planner.refine`), the SOS (:func:`planner.synthesize`)
and the robot's episode runner (:func:`robot.simulate.run_episode`) all bind a skill through
it.  :func:`episode_outcome` names how an episode ended and :func:`seed_sequence` turns a
test's seed into the random streams of a run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from rulebase.constraints import Interval, check
from rulebase.sets import Variable
from rulebase.skill import Skill, SkillArrays
from rulebase.types import FloatArray, IntArray, clip

__all__ = ["OUTCOMES", "SkillBinding", "check_count", "env_responses", "env_stimuli",
           "episode_outcome", "seed_sequence"]

#: How an episode can end, as :func:`episode_outcome` names it.
OUTCOMES = ("success", "failure", "timeout")


def seed_sequence(seed: Any) -> tuple[np.random.SeedSequence, int]:
    """The ``SeedSequence`` of a run and the integer seed that repeats it.

    Parameters
    ----------
    seed : int or None
        An integer >= 0, or None to draw fresh entropy.

    Returns
    -------
    sequence : numpy.random.SeedSequence
    seed : int
        ``seed`` itself, or the entropy drawn for None (passing it again repeats the run).

    Raises
    ------
    ParameterError
        If ``seed`` is neither None nor an integer >= 0 (a ValueError).
    """
    seed = check(seed, [None, Interval(int, 0, None)], "seed")
    if seed is None:
        ss = np.random.SeedSequence()
        return ss, int(ss.entropy)  # type: ignore[arg-type]
    return np.random.SeedSequence(seed), seed


def episode_outcome(terminated: bool, info: dict[str, Any]) -> str:
    """How an episode ended: one of :data:`OUTCOMES`.

    ``"success"`` if ``info["success"]`` is true, ``"failure"`` if the episode ``terminated``
    without it, ``"timeout"`` otherwise (truncated, or stopped by a step cap).
    """
    if info.get("success"):
        return "success"
    return "failure" if terminated else "timeout"


def check_count(value: Any, what: str, allow_none: bool) -> int | None:
    """``value`` as an int >= 1 (a number of trials or steps); None passes if ``allow_none``.

    Raises
    ------
    ParameterError
        ``"<what>: expected an integer >= 1, but got <value>"`` (a ValueError).
    """
    if value is None and allow_none:
        return None
    return check(value, Interval(int, 1, None), what)


def _box(env: Any, attr: str) -> Any:
    from gymnasium import spaces

    box = getattr(env, attr, None)
    if not isinstance(box, spaces.Box) or len(box.shape) != 1:
        raise ValueError(f"environment {attr}: expected a 1-D gymnasium Box, but got {box!r}")
    return box


def env_stimuli(env: Any, stimulus_names: Sequence[str] | None = None,
                skills: Sequence[Skill] = ()) -> tuple[Variable, ...]:
    """The environment's stimuli as Variables, in observation order.

    Parameters
    ----------
    env : gymnasium.Env
        With a 1-D Box observation space.
    stimulus_names : sequence of str, optional
        The observation's column names, for an environment that does not declare its stimuli
        (``env.unwrapped.stimuli``, a tuple of :class:`rulebase.Variable`).  A name that a
        skill of ``skills`` has takes that skill's variable; others take the observation
        space's bounds (``[-1, 1]`` where those are not finite).
    skills : sequence of Skill
        Where the variables of named columns come from.

    Raises
    ------
    ValueError
        No names declared nor given, names not unique, a count or shape that does not match.
    TypeError
        Declared stimuli that are not Variables, names that are not str.
    """
    obs = _box(env, "observation_space")
    if stimulus_names is None:
        declared = getattr(getattr(env, "unwrapped", env), "stimuli", None)
        if declared is None:
            raise ValueError("stimulus_names: the environment does not declare its stimuli "
                             "(env.stimuli); expected the observation's column names")
        variables = tuple(declared)
        if not all(isinstance(v, Variable) for v in variables):
            raise TypeError(f"environment stimuli: expected rulebase.Variable objects, "
                            f"but got {variables!r}")
    else:
        if isinstance(stimulus_names, str):
            stimulus_names = (stimulus_names,)
        names = tuple(stimulus_names)
        if not all(isinstance(n, str) for n in names):
            raise TypeError(f"stimulus_names: expected a sequence of str, but got "
                            f"{stimulus_names!r}")
        if len(names) != obs.shape[0]:
            raise ValueError(f"stimulus_names: expected {obs.shape[0]} names (one per "
                             f"observation column), but got {len(names)}: {list(names)}")
        known = {v.name: v for sk in skills for v in sk.stimuli}
        found = []
        for j, n in enumerate(names):
            if n in known:
                found.append(known[n])
                continue
            lo, hi = float(obs.low[j]), float(obs.high[j])
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                lo, hi = -1.0, 1.0  # only the covering width of a new SRU's set uses it
            found.append(Variable(n, lo, hi))
        variables = tuple(found)
    names = [v.name for v in variables]
    if len(set(names)) != len(names):
        raise ValueError(f"environment stimuli: expected unique names, but got {names}")
    if obs.shape != (len(variables),):
        raise ValueError(f"environment observation_space: expected shape ({len(variables)},) "
                         f"for the stimuli {names}, but got shape {obs.shape}")
    return variables


def env_responses(env: Any, skills: Sequence[Skill]) -> tuple[Variable, ...]:
    """The environment's responses in action order: declared (``env.unwrapped.responses``) or,
    if it declares none, the first skill's.

    Raises
    ------
    ValueError
        If the action space is not a 1-D Box with one column per response.
    """
    act = _box(env, "action_space")
    declared = getattr(getattr(env, "unwrapped", env), "responses", None)
    responses = tuple(declared) if declared is not None else tuple(skills[0].responses)
    if act.shape != (len(responses),):
        rnames = [v.name for v in responses]
        raise ValueError(f"environment action_space: expected shape ({len(rnames)},) for "
                         f"the responses {rnames}, but got shape {act.shape}")
    return responses


class SkillBinding:
    """A skill bound to an environment's observation and action columns.

    Parameters
    ----------
    skill : Skill
    env : gymnasium.Env
        Box observation and action spaces.
    stimuli : sequence of Variable, optional
        The observation's columns (:func:`env_stimuli`).  Default: the environment's declared
        ``env.unwrapped.stimuli``; if it declares none, the skill's stimuli in order.
    responses : sequence of Variable, optional
        The action's columns (:func:`env_responses`).  Default: the declared
        ``env.unwrapped.responses``; if none, the skill's responses in order.
    complete : bool
        True: the observation must be exactly the skill's stimuli and the action exactly its
        responses (shapes ``(n_stimuli,)`` and ``(n_responses,)``), as a learner that moves
        every set needs.  False: the skill may read some of the columns and drive some of the
        responses; the others take ``env.unwrapped.default_action``.
    all_responses : bool
        Require the skill to drive every response of the environment (in any order).

    Attributes
    ----------
    skill : Skill
    columns : ndarray of int, shape (n_stimuli,)
        Observation column of each of the skill's stimuli.
    outputs : ndarray of int, shape (n_responses,)
        Action column of each of the skill's responses.
    s_low, s_span, r_low, r_span : ndarray
        Low bound and span of each stimulus and response, in the skill's order.
    act_low, act_high : ndarray
        The action space's bounds, in the environment's order.
    dtype : numpy.dtype
        The action space's dtype.
    default : ndarray or None
        The action of the responses the skill does not drive (None if it drives all).

    Raises
    ------
    ValueError
        If a space is not a Box of the expected shape, a stimulus is not observed, or a
        response is not the environment's.

    Notes
    -----
    Columns are matched by name whenever the environment names them (or ``stimuli`` is
    given), and by position otherwise.  A skill's stimuli are normalised as
    ``(x - low) / (high - low)`` over each variable's range, the coordinates in which the
    paper's learning rates act (falcon.md section 5, item 4).
    """

    __slots__ = ("_out_high", "_out_low", "_placed", "act_high", "act_low", "columns",
                 "default", "dtype", "n_actions", "outputs", "r_low", "r_span", "s_low",
                 "s_span", "skill")

    def __init__(self, skill: Skill, env: Any, *, stimuli: Sequence[Variable] | None = None,
                 responses: Sequence[Variable] | None = None, complete: bool = False,
                 all_responses: bool = False) -> None:
        from gymnasium import spaces

        p, q = len(skill.stimuli), len(skill.responses)
        obs, act = getattr(env, "observation_space", None), getattr(env, "action_space", None)
        if complete:
            if not isinstance(obs, spaces.Box):
                raise ValueError(
                    f"environment observation_space: expected a gymnasium Box of shape ({p},) "
                    f"(the skill's stimuli {list(skill.stimulus_names)}), but got {obs!r}")
            if not isinstance(act, spaces.Box):
                raise ValueError(
                    f"environment action_space: expected a gymnasium Box of shape ({q},) "
                    f"(the skill's responses {list(skill.response_names)}), but got {act!r}")
            if obs.shape != (p,):
                raise ValueError(
                    f"environment observation_space: expected shape ({p},) for the skill's "
                    f"stimuli {list(skill.stimulus_names)}, but got shape {obs.shape}")
            if act.shape != (q,):
                raise ValueError(
                    f"environment action_space: expected shape ({q},) for the skill's "
                    f"responses {list(skill.response_names)}, but got shape {act.shape}")
        else:
            obs, act = _box(env, "observation_space"), _box(env, "action_space")
        base = getattr(env, "unwrapped", env)
        if stimuli is None:
            stimuli = getattr(base, "stimuli", None)
        if responses is None:
            responses = getattr(base, "responses", None)
        self.skill = skill
        self.columns = self._match(skill.stimulus_names, stimuli, obs.shape[0], "stimuli")
        rnames = None if responses is None else [v.name for v in responses]
        if all_responses and rnames is not None and sorted(skill.response_names) != sorted(rnames):
            raise ValueError(f"skill {skill.name!r} responses: expected the environment's "
                             f"responses {rnames}, but got {list(skill.response_names)}")
        self.outputs = self._match(skill.response_names, responses, act.shape[0], "responses")
        self.n_actions = int(act.shape[0])
        self.default = None
        if self.outputs.size != self.n_actions or len(set(self.outputs.tolist())) != q:
            default = getattr(base, "default_action", None)
            if default is None:
                raise ValueError(f"skill {skill.name!r} responses: expected all of the "
                                 f"environment's {self.n_actions} responses, or an "
                                 f"environment with a default_action, but got "
                                 f"{list(skill.response_names)}")
            self.default = np.asarray(default, dtype=np.float64)
        self.s_low = np.array([v.low for v in skill.stimuli])
        self.s_span = np.array([v.span for v in skill.stimuli])
        self.r_low = np.array([v.low for v in skill.responses])
        self.r_span = np.array([v.span for v in skill.responses])
        self.act_low = np.asarray(act.low, dtype=np.float64)
        self.act_high = np.asarray(act.high, dtype=np.float64)
        self.dtype = act.dtype
        # the bounds of the skill's responses, and whether the responses are the action
        # vector in order (then place(y) is a copy of y)
        self._out_low = self.act_low[self.outputs]
        self._out_high = self.act_high[self.outputs]
        self._placed = self.default is None and np.array_equal(
            self.outputs, np.arange(self.n_actions))

    def _match(self, wanted: Sequence[str], have: Sequence[Variable] | None, n: int,
               what: str) -> IntArray:
        sk = self.skill
        if have is None:  # positional
            if len(wanted) > n:
                raise ValueError(f"skill {sk.name!r} {what}: expected at most {n} (the "
                                 f"environment's columns), but got {len(wanted)}")
            return np.arange(len(wanted), dtype=np.intp)
        names = [v.name for v in have]
        missing = [w for w in wanted if w not in names]
        if missing:
            if what == "stimuli":
                raise ValueError(f"skill {sk.name!r} stimuli: expected names among the "
                                 f"environment's stimuli {names}, but {missing} are missing "
                                 f"(not observed)")
            raise ValueError(f"skill {sk.name!r} responses: expected names among the "
                             f"environment's responses {names}, but got {missing}")
        return np.array([names.index(w) for w in wanted], dtype=np.intp)

    # ---- stimuli
    def observe(self, obs: Any) -> FloatArray:
        """The skill's stimuli from an observation, physical units, float64, shape (p,)."""
        return np.asarray(obs, dtype=np.float64).reshape(-1)[self.columns]

    def normalised_stimuli(self, obs: Any) -> FloatArray:
        """The skill's stimuli normalised to their ranges, shape (1, p).

        Raises
        ------
        ValueError
            If a value is not finite.
        """
        x = np.asarray(obs, dtype=np.float64).reshape(-1)[self.columns]  # observe(obs)
        x -= self.s_low
        x /= self.s_span
        # the sum is finite when every value is (an overflow of it: the full check)
        if not math.isfinite(np.add.reduce(x)) and not np.isfinite(x).all():
            raise ValueError(f"environment observation: expected finite values, but got {obs!r}")
        return x[None, :]

    # ---- responses
    def place(self, y: FloatArray) -> FloatArray:
        """The action vector with the skill's responses ``y`` in their columns (the others the
        environment's default action)."""
        a = np.empty(self.n_actions) if self.default is None else self.default.copy()
        a[self.outputs] = y
        return a

    def clip(self, a: FloatArray) -> FloatArray:
        """An action vector clipped to the action space."""
        return clip(a, self.act_low, self.act_high)

    def policy(self, obs: Any) -> FloatArray:
        """The skill's action at ``obs`` (greedy, unclipped) as an action vector."""
        return self.place(self.skill.act(self.observe(obs)))

    def normalised_action(self, y_norm: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The action vector of the normalised responses ``y_norm``, clipped to the action
        space, and the same clipped responses normalised again (skill order)."""
        a = self._clipped(y_norm)
        return (a if self._placed else self.place(a)), (a - self.r_low) / self.r_span

    def clipped_normalised(self, y_norm: FloatArray) -> FloatArray:
        """``normalised_action(y_norm)[1]`` alone: the normalised responses clipped to the
        action space."""
        return (self._clipped(y_norm) - self.r_low) / self.r_span

    def _clipped(self, y_norm: FloatArray) -> FloatArray:
        """The responses of ``y_norm`` in physical units, clipped to the action space."""
        a = y_norm * self.r_span
        a += self.r_low  # r_low + y_norm * r_span
        return clip(a, self._out_low, self._out_high, out=a)

    # ---- parameters
    def to_normalised(self, a: SkillArrays) -> list[FloatArray]:
        """The skill's parameter arrays in normalised units."""
        pm, ps, cm, cs = a
        return [(pm - self.s_low) / self.s_span, ps / self.s_span,
                (cm - self.r_low) / self.r_span, cs / self.r_span]

    def to_physical(self, a: Sequence[FloatArray]) -> SkillArrays:
        """Normalised parameter arrays back in physical units."""
        pm, ps, cm, cs = a
        return SkillArrays(self.s_low + pm * self.s_span, ps * self.s_span,
                           self.r_low + cm * self.r_span, cs * self.r_span)
