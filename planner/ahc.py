"""Reinforcement refinement of a skill with the fuzzy adaptive heuristic critic (AHC).

The third stage of the paper's skill decomposition (Lin & Lee, section 3.3; research
falcon.md section 3): a skill's SRUs are tuned on a task by trial and error, driven only by
a binary critic (0 on every step, -1 on failure).

Two subnets share the SRUs:

Critic subnet (an ACE in the manner of Barto, Sutton and Anderson 1983, with the SRUs as
its features)
    ``p(t) = sum_k v_k phibar_k(t)``, where ``phibar_k = phi_k / sum_j phi_j`` are the
    normalised firing strengths of the SRUs at the state of step ``t``.  The internal
    reinforcement is ``rhat(t) = r(t) + gamma p(t) - p(t-1)`` with ``p(t) = 0`` at the end of
    an episode that ended in failure or success; a timeout counts as a failure for the critic
    (``r = -1``, ``p = 0``) unless ``RefineParams(punish_timeout=False)``, which bootstraps
    ``p(t)`` instead.  Traces ``xbar <- lambda xbar + (1 - lambda) phibar(t-1)`` and weights
    ``v <- v + beta rhat(t) xbar`` (the order of Sutton and Anderson's pole.c: the trace takes
    the state of the step before the update).  ``p(t)`` in ``rhat`` is computed with the
    network and critic before the update of step ``t``; the prediction that steers the next
    action (and becomes ``p(t-1)`` of the next step) is recomputed after it.  The traces are
    zeroed at the start of every trial; the weights start at 0 and carry over between the
    trials of one test.

Action subnet (the skill with Gaussian exploration)
    The applied response is ``yhat_o(t) ~ N(y_o(t), sigma_e(t)^2)``, independent noise per
    response, ``sigma_e(t) = k / (1 + exp(2 p(t)))`` with ``k = omega`` in normalised response
    units (so the physical noise of response ``o`` is ``sigma_e * (high_o - low_o)``), then
    clipped to the environment's action space.  After each step the means and widths of the
    premise and consequent sets are moved by backpropagating the pseudo-error
    ``e_o = rhat(t) (yhat_o(t-1) - y_o(t-1)) / sigma_e(t-1)`` through the network on the
    activations stored at ``t-1`` (:func:`rulebase.network.gradients` with ``dY = -e``):
    ``theta <- theta - alpha_theta dE/dtheta``.  ``yhat`` is the action actually applied
    (after clipping), normalised.

Everything inside works on the skill's parameter arrays in normalised coordinates
``(x - low) / (high - low)`` of each variable (:class:`planner.binding.SkillBinding`), where the
paper's rates act; the tuned skill is built once, in physical units, at the end.

Notes
-----
Readings of the paper taken here (each a decision record in ``docs/readings/refinement.md``):

- A *trial* is one episode; a *test* is up to ``max_trials`` trials from the given skill,
  parameters and critic weights carrying over between trials.  The test stops at the first
  successful trial; ``trials_used`` is its 1-based index (the paper's "trials to finish the
  task").
- Every trial is a learning trial, the successful one included (the paper's Fig. 13 passes
  on a trial of the reinforcement stage).  By default (``greedy_first_trial``, section 15)
  a test's first trial runs the skill as given, without exploration (the critic learns, the
  actor does not move), and exploration starts from the first failure; under
  :meth:`RefineParams.paper` every trial explores.  :func:`evaluate` runs one greedy episode
  without learning for "does it pass on the first trial".
- A timeout is punished like a failure by default (``punish_timeout``): the paper's episodes
  end in a collision or at the hallway's end, and a robot that learned to stop would
  otherwise never be corrected.
- Outcome of an episode: :func:`planner.binding.episode_outcome`.

Options beyond the paper (:meth:`RefineParams.paper` names the paper's values):
``clipped_reference`` (the pseudo-error measured from the clipped output, against the runaway
of the literal reading at a bound), ``premise_step="natural"`` (steps a fraction of a set's
width), ``critic_terms`` (the critic also sees the stimuli), ``critic_tiles`` (the critic
linear in a tile coding of the stimuli), ``actor_trace`` (the ASE's eligibility trace),
``noise_correlation`` (temporally correlated exploration), ``max_step`` (a cap on each update),
``time_step`` (gamma and the traces per second), ``greedy_first_trial``, ``beta_per_visit``
(the tile critic's ``beta`` per visit of a state), ``response_width_step`` and
``response_mean_step`` (the consequent sets' steps scaled to their widths and shares).
The default :class:`RefineParams` takes several of them (the tile critic with ``beta`` per
visit, the actor trace, the clipped reference, natural premise steps, correlated exploration
of 0.3, steps capped, the greedy first trial) with the paper's rates; what each measured,
and with which command, is in ``docs/readings/refinement.md``.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from rulebase.constraints import Boolean, Interval, Options, Tuple, validate
from rulebase.inference import Z_MAX, forward_rows
from rulebase.network import Forward, gradients
from rulebase.skill import Skill, SkillArrays
from rulebase.types import clip

from .binding import OUTCOMES, SkillBinding, check_count, episode_outcome, seed_sequence
from .features import TileCoder

__all__ = ["OUTCOMES", "FuzzyAHC", "RefineParams", "RefineResult", "bind_for_refine", "evaluate",
           "exploration_sigma", "refine", "refine_steps"]

log = logging.getLogger(__name__)

#: Below this many SRUs x stimuli (and SRUs), :func:`rulebase.inference.forward_rows` and
#: :func:`rulebase.network.gradients` take their general paths on one sample, which
#: :class:`FuzzyAHC`'s lean path repeats on 2-D arrays (their thresholds for the paths by
#: stimulus and by column; tests/planner/test_ahc.py checks the lean path against both).
LEAN_CELLS = 256

#: The declared constraint of each RefineParams field (:func:`rulebase.constraints.validate`).
_REFINE_CONSTRAINTS: dict[str, Any] = {
    "rate_response_mean": Interval(float, 0, None),
    "rate_response_sigma": Interval(float, 0, None),
    "rate_stimulus_mean": Interval(float, 0, None),
    "rate_stimulus_sigma": Interval(float, 0, None),
    "exploration": Interval(float, 0, None),
    "gamma": Interval(float, 0, 1),
    "beta": Interval(float, 0, None),
    "lam": Interval(float, 0, 1),
    "min_sigma": Interval(float, 0, None, closed="neither"),
    "max_step": Interval(float, 0, None, closed="neither", inf=True),
    "premise_step": Options("plain", "natural"),
    "response_width_step": Options("plain", "natural"),
    "response_mean_step": Options("plain", "normalised"),
    "actor_trace": Interval(float, 0, 1),
    "critic_terms": Interval(int, 0, None),
    "critic_tiles": Interval(int, 0, None),
    "critic_tilings": Interval(int, 1, None),
    "clipped_reference": Boolean(),
    "noise_correlation": Interval(float, 0, 1, closed="left"),
    "punish_timeout": Boolean(),
    "time_step": [None, Interval(float, 0, None, closed="neither")],
    "response_exploration": [None, Tuple(Interval(float, 0, None),
                                         text="a non-empty sequence of finite numbers >= 0")],
    "greedy_first_trial": Boolean(),
    "beta_per_visit": Boolean(),
}


@dataclass(frozen=True, slots=True)
class RefineParams:
    """Parameters of the fuzzy AHC.

    The defaults are one set for every task (``docs/readings/refinement.md`` section 12):
    the paper's learning rates (0.3) and discount (0.95) with a critic linear in a tile
    coding of the stimuli (``critic_tiles=6``, ``beta=0.5``, ``lam=0.8``), the ASE's actor
    trace (``actor_trace=0.9``), the clipped reference, natural premise steps, an
    exploration of 0.3 correlated at 0.5 from step to step, each update capped at 0.1,
    the first trial of a test run greedily (``greedy_first_trial``, section 15), and
    ``beta`` read per visit of a state, as for one box of the ACE (``beta_per_visit``,
    section 16).
    :meth:`paper` gives the paper's values (falcon.md section 3.2); each field below
    names the paper's value where it differs.

    Parameters
    ----------
    rate_response_mean, rate_response_sigma : float
        ``alpha_m^r``, ``alpha_sigma^r``: learning rates of the consequent (response) sets'
        means and widths, in normalised units.  Paper: 0.3, 0.3.
    rate_stimulus_mean, rate_stimulus_sigma : float
        ``alpha_m^s``, ``alpha_sigma^s``: rates of the premise (stimulus) sets.  Paper: 0.3.
    exploration : float
        ``omega``, read as the exploration scale ``k`` of ``sigma_e = k / (1 + exp(2 p))``
        in normalised response units.  Paper: 0.1; default 0.3.
    gamma : float
        Discount of the internal reinforcement.  Paper: 0.95.
    beta : float
        Critic learning rate.  Paper: 0.1; default 0.5 (per visit, ``beta_per_visit``).
    lam : float
        Critic trace decay ``lambda``.  Paper: 0.1 (the OCR also shows BSA's 0.8); default
        0.8.
    min_sigma : float
        Floor of every set's width after an update, in normalised units.
    max_step : float
        Largest change of any one parameter in one update, in normalised units (the update
        is clipped elementwise).  ``inf`` (the paper): no clipping, the plain gradient
        step; default 0.1.  The premise gradients grow as ``1 / sigma`` and with the
        paper's rates of 0.3 a narrow set can jump far in one step; a cap keeps updates
        local.
    premise_step : {"plain", "natural"}
        ``"plain"`` (the paper): ``m <- m - alpha dE/dm``, ``sigma <- sigma - alpha dE/dsigma``.
        ``"natural"``: the steps are preconditioned by the inverse Fisher information of a
        Gaussian set, ``m <- m - alpha sigma^2 dE/dm`` and
        ``sigma <- sigma - alpha (sigma^2 / 2) dE/dsigma``: a step is then a fraction of
        the set's own width, whatever the width (the plain step grows as ``1 / sigma``).
        Default ``"natural"``.
    response_width_step : {"plain", "natural"}
        How the consequent (response) sets' widths move.  In the network's centre-of-area
        output ``y_o = sum_k w_k s_ko c_ko / sum_k w_k s_ko`` a width ``s_ko`` is its SRU's
        weight, and ``dy_o/ds_ko = w_k (c_ko - y_o) / S_o`` does not shrink with ``s_ko``:
        a plain step moves a narrow set's weight by many times itself.  ``"plain"`` (the
        paper, and the default): ``s <- s - alpha dE/ds``.  ``"natural"``: the width's step
        of ``premise_step="natural"``, ``s <- s - alpha (s^2 / 2) dE/ds``, a fraction of the
        set's own width (``docs/readings/refinement.md`` section 18).  The consequent means
        keep plain steps either way (``response_mean_step``).
    response_mean_step : {"plain", "normalised"}
        How the consequent (response) sets' means move.  The output is linear in them,
        ``y_o = sum_k h_ko c_ko`` with the shares ``h_ko = w_k s_ko / S_o`` (summing to 1),
        so a plain step ``c_ko <- c_ko + alpha e_o h_ko`` moves the output at that state by
        ``alpha e_o sum_k h_ko^2``: by ``alpha e_o`` where one SRU fires, by ``alpha e_o / K``
        where ``K`` SRUs share the state equally.  ``"plain"`` (the paper, and the default).
        ``"normalised"``: the step of each response is divided by ``sum_k h_ko^2`` at the
        state where it is taken (normalised least mean squares, the Gauss-Newton step of a
        layer the output is linear in), so one step moves the output there by
        ``alpha e_o`` whatever the number of SRUs sharing it, as ``beta_per_visit`` does
        for the critic (``docs/readings/refinement.md`` section 18).  With ``actor_trace``
        each step's gradient is normalised before it enters the trace.
    actor_trace : float
        ``delta`` of an eligibility trace of the actor in the manner of Barto, Sutton and
        Anderson's ASE: ``E <- delta E + (1 - delta) g(t-1)`` with ``g`` the gradient of
        ``-(yhat - y) / sigma_e . y`` and ``theta <- theta - alpha rhat(t) E``.  0 (the
        paper): only the step before is credited; default 0.9.
    critic_terms : int
        0 (the paper's reading, falcon.md 3.2): the critic's features are the SRUs'
        normalised firing strengths only.  ``n > 0`` adds, for every stimulus, ``n``
        evenly spaced Gaussian terms over its normalised range (centres ``j / (n - 1)``,
        width ``1 / (n - 1)``; ``n = 1``: one constant term), each stimulus' block
        normalised to sum 1, and the ``p + 1`` blocks (SRUs and stimuli) weighted
        ``1 / (p + 1)`` so that the features still sum to 1.  The critic then sees the
        state apart from how the SRUs carve it: with few, broad SRUs their firing hardly
        changes over the states that decide a failure, and the internal reinforcement
        carries no information about the action taken.
    critic_tiles : int
        0 (the paper's reading): no tile coding; default 6.  ``n > 0``: the critic is
        linear in a tile coding of the normalised stimuli
        (:class:`planner.features.TileCoder` with ``n`` cells per stimulus and
        ``critic_tilings`` grids) instead of the SRUs' firing strengths: it sees the state
        at a resolution of ``1 / (n * critic_tilings)`` of each stimulus' range, as the
        ACE's fine partition of the state did.  The features sum to 1, so ``beta`` means
        the same for any ``n``, number of tilings or stimuli.  The two critics exclude each
        other: ``critic_terms > 0`` together with ``critic_tiles > 0`` is a ValueError, so
        the critic over the SRUs and stimulus terms needs ``critic_tiles=0``.
    critic_tilings : int
        Number of displaced grids of the tile coding (``critic_tiles > 0``).
    noise_correlation : float
        ``rho`` in ``[0, 1)``: the exploration's standard normal draws follow
        ``u(t) = rho u(t-1) + sqrt(1 - rho^2) eps(t)`` (restarted at every trial), so each
        step's noise is still ``N(0, sigma_e^2)`` but consecutive steps agree.  0 (the
        paper): white noise; default 0.5.  At 10 Hz a white perturbation of a turn rate averages out
        before it changes the robot's path, and the critic cannot tell which action was
        better.
    clipped_reference : bool
        False (the literal reading): the pseudo-error is ``yhat - y`` with ``yhat`` the
        applied (clipped) action and ``y`` the network's output.  Once ``y`` lies beyond a
        bound of the action space, ``yhat - y`` has the same sign at every step, whatever
        the noise, and a failure (``rhat < 0``) pushes ``y`` further out: the output runs
        away and stays saturated.  True measures the perturbation from the clipped output,
        ``yhat - clip(y)``, so noise that the bound swallowed credits nothing, and keeps
        every consequent mean inside its response's range.  Default True (the paper: False).
    punish_timeout : bool
        Whether the critic treats a timeout (the episode truncated, or ``max_steps``
        reached, without ``info["success"]``) like a failure: ``r = -1`` and ``p = 0``.
        Without it a binary critic is content with any behaviour that never fails, e.g. a
        robot that stops in the hallway.  False bootstraps ``p`` at a timeout instead.  The
        trial's outcome is ``"timeout"`` either way.
    time_step : float, optional
        None (the paper): ``gamma``, ``lam`` and ``actor_trace`` are per control step, so
        their horizons (``1 / (1 - gamma)`` steps, ...) are as long in seconds as the
        environment's control period makes them.  A period in seconds: the three are given
        per ``time_step`` seconds, and on an environment whose control period is ``dt``
        (``env.unwrapped.dt``) each is taken to the power ``dt / time_step`` per step, so
        that the critic looks as far ahead, and the traces fade as fast, in seconds at any
        control rate.  On an environment of period ``time_step`` the values hold unchanged.
    response_exploration : tuple of float, optional
        A factor on the exploration of each response, in the skill's order (None: 1 for
        every response).  0 holds a response: it is never perturbed, so its pseudo-error
        ``yhat - clip(y)`` is 0 and its consequent sets never move (with
        ``clipped_reference``; without it, an output beyond a bound still moves them).  The
        premise sets still move by the other responses' pseudo-errors.  A learner rewarded
        only for not failing finds that a slower robot fails later; holding the speed keeps
        the demonstrated one.
    greedy_first_trial : bool
        True: the first trial of a test runs the skill as given, with no exploration noise
        (none is drawn); exploration starts from the second trial, i.e. after the first
        failure (a test stops at its first success).  The critic learns during that trial
        as usual; the actor has no perturbation to credit (``yhat - y = 0``,
        :meth:`FuzzyAHC.actor` is skipped at ``sigma_e = 0``), so a skill that passes
        greedily is returned unchanged after one trial.  Default True; False (the
        paper's reading of every trial as a trial of the reinforcement stage): every trial
        explores (``docs/readings/refinement.md`` section 15).
    beta_per_visit : bool
        How ``beta`` is read with the tile critic (``critic_tiles > 0``).  False: the weights
        move by ``beta rhat xbar`` over features that sum to 1, so one visit of a state
        moves the prediction there by ``beta (1 - lambda) rhat / critic_tilings`` (the
        squared norm of the features is ``1 / critic_tilings``).  True: the update is
        multiplied by ``critic_tilings``, so that one visit moves the prediction by
        ``beta (1 - lambda) rhat`` whatever the number of tilings, as one visit of a box of
        Barto, Sutton and Anderson's ACE (one feature of value 1) does with the same
        ``beta`` (``docs/readings/refinement.md`` section 16; with hashed tiles that
        collide the squared norm is larger).  Default True (with the default 8 tilings the
        weights move by ``4 rhat xbar``); :meth:`paper` False.  Used only by the tile critic,
        as ``critic_tilings`` is: the critic over the SRUs (``critic_tiles=0``) takes
        ``beta`` as it is.
    """

    rate_response_mean: float = 0.3
    rate_response_sigma: float = 0.3
    rate_stimulus_mean: float = 0.3
    rate_stimulus_sigma: float = 0.3
    exploration: float = 0.3
    gamma: float = 0.95
    beta: float = 0.5
    lam: float = 0.8
    min_sigma: float = 1e-3
    max_step: float = 0.1
    premise_step: str = "natural"
    response_width_step: str = "plain"
    response_mean_step: str = "plain"
    actor_trace: float = 0.9
    critic_terms: int = 0
    critic_tiles: int = 6
    critic_tilings: int = 8
    clipped_reference: bool = True
    noise_correlation: float = 0.5
    punish_timeout: bool = True
    time_step: float | None = None
    response_exploration: tuple[float, ...] | None = None
    greedy_first_trial: bool = True
    beta_per_visit: bool = True

    @classmethod
    def paper(cls) -> RefineParams:
        """The paper's values (section 5.1): every rate 0.3, omega 0.1, gamma 0.95,
        beta 0.1, lambda 0.1, plain gradient steps, no actor trace."""
        return cls(rate_response_mean=0.3, rate_response_sigma=0.3, rate_stimulus_mean=0.3,
                   rate_stimulus_sigma=0.3, exploration=0.1, gamma=0.95, beta=0.1, lam=0.1,
                   max_step=math.inf, premise_step="plain", response_width_step="plain",
                   response_mean_step="plain", actor_trace=0.0, critic_terms=0,
                   critic_tiles=0, critic_tilings=8, clipped_reference=False,
                   noise_correlation=0.0,
                   punish_timeout=True, time_step=None, response_exploration=None,
                   greedy_first_trial=False, beta_per_visit=False)

    def per_step(self, dt: float | None) -> RefineParams:
        """These parameters with ``gamma``, ``lam`` and ``actor_trace`` per control step of
        ``dt`` seconds (``time_step``), and ``time_step`` None; themselves without
        ``time_step``.

        Raises
        ------
        ValueError
            If ``time_step`` is set and ``dt`` is not a number > 0.

        Examples
        --------
        >>> p = RefineParams(gamma=0.9, lam=0.8, actor_trace=0.0, time_step=0.1).per_step(0.05)
        >>> round(p.gamma, 6), round(p.lam, 6), p.actor_trace, p.time_step
        (0.948683, 0.894427, 0.0, None)
        """
        if self.time_step is None:
            return self
        if (isinstance(dt, bool) or not isinstance(dt, (int, float)) or not math.isfinite(dt)
                or dt <= 0):
            raise ValueError(f"RefineParams time_step: expected the environment's control "
                             f"period (env.unwrapped.dt, a number > 0 in seconds), but got "
                             f"{dt!r}")
        e = float(dt) / self.time_step
        return replace(self, gamma=self.gamma ** e, lam=self.lam ** e,
                       actor_trace=self.actor_trace ** e, time_step=None)

    def __post_init__(self) -> None:
        validate(self, _REFINE_CONSTRAINTS, "RefineParams")
        if self.critic_terms > 0 and self.critic_tiles > 0:
            raise ValueError(
                f"RefineParams critic_terms, critic_tiles: expected at most one of them > 0 "
                f"(the critic over the SRUs and stimulus terms, or the tile critic), but got "
                f"critic_terms={self.critic_terms!r} and critic_tiles={self.critic_tiles!r}; "
                f"for the terms' critic pass critic_tiles=0")


@dataclass(frozen=True, slots=True)
class RefineResult:
    """The outcome of one test of :func:`refine`.

    Attributes
    ----------
    skill : Skill or None
        The tuned skill, in physical units, with the same names as the given one
        (:func:`planner.run_tests` keeps it only for test 0 and sets None elsewhere).
    success : bool
        Whether a trial succeeded within ``max_trials``.
    trials_used : int
        1-based index of the first successful trial, or the number of trials run (=
        ``max_trials``) if none succeeded.
    steps : tuple of int
        Control steps of each trial.
    outcomes : tuple of str
        ``"success"``, ``"failure"`` or ``"timeout"`` for each trial.
    seed : int
        The seed of the test (the entropy drawn when ``refine`` was given ``seed=None``);
        ``refine(skill, env, seed=result.seed, ...)`` repeats it.
    critic : tuple of float
        The critic weights at the end, one per feature (per SRU, then per stimulus term
        with ``critic_terms``; per tile with ``critic_tiles``).
    """

    skill: Skill | None
    success: bool
    trials_used: int
    steps: tuple[int, ...]
    outcomes: tuple[str, ...]
    seed: int
    critic: tuple[float, ...] = ()

    @property
    def total_steps(self) -> int:
        """Control steps over all trials."""
        return sum(self.steps)


def exploration_sigma(p: float, k: float) -> float:
    """Exploration width ``sigma_e = k / (1 + exp(2 p))`` for the critic prediction ``p``.

    With ``p`` in ``[-1, 0]`` it shrinks from ``0.88 k`` (failure predicted) to ``0.5 k``.

    Examples
    --------
    >>> exploration_sigma(0.0, 0.1)
    0.05
    """
    z = 2.0 * p
    if z > 700.0:  # exp overflow: sigma_e -> 0
        return 0.0
    return k / (1.0 + math.exp(z))


def term_grid(n: int) -> tuple[np.ndarray, float]:
    """The centres and width of the critic's ``n`` stimulus terms over [0, 1]
    (``RefineParams.critic_terms``): evenly spaced, one at 0.5 when ``n == 1``."""
    centres = np.linspace(0.0, 1.0, n) if n > 1 else np.full(n, 0.5)
    return centres, (1.0 / (n - 1) if n > 1 else 1.0)


def stimulus_terms(x: np.ndarray, centres: np.ndarray, width: float) -> np.ndarray:
    """The critic's stimulus terms of ``x`` (..., p): shape (..., p, n), Gaussian terms
    ``exp(-min(((x - c) / width)^2, 700))`` normalised over the ``n`` terms of each stimulus."""
    z = x[..., None] - centres
    z /= width
    np.multiply(z, z, out=z)
    np.minimum(z, 700.0, out=z)
    np.negative(z, out=z)
    np.exp(z, out=z)
    z /= np.add.reduce(z, axis=-1, keepdims=True)
    return z


def lean_firing(pm: np.ndarray, ps: np.ndarray, x: np.ndarray, min_and: bool, winners: bool
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """The firing of SRUs with premise means ``pm`` and widths ``ps`` (..., K, p) at the
    stimuli ``x`` (broadcast against them): ``z`` (the clipped standardised distances), the
    log-weights ``L``, the weights ``W`` scaled by the largest (..., K) and, for the min AND
    with ``winners``, the stimulus each SRU's weight comes from.  Each value the same
    operations on the same operands as :func:`rulebase.inference.forward_rows` (the
    reductions over the stimuli, the last axis); FuzzyAHC's lean path and
    :mod:`planner.lockstep` take it."""
    z = x - pm
    z /= ps
    clip(z, -Z_MAX, Z_MAX, out=z)  # np.clip's ufunc: maximum then minimum, NaN kept
    z2 = z * z
    if min_and:
        win = z2.argmax(axis=-1) if winners else None
        L = np.maximum.reduce(z2, axis=-1)
    else:
        win = None
        L = np.add.reduce(z2, axis=-1)
    np.negative(L, out=L)
    W = L - L.max(axis=-1, keepdims=True)
    np.exp(W, out=W)
    return z, L, W, win


def bind_for_refine(skill: Skill, env: Any) -> SkillBinding:
    """Bind ``skill`` to ``env`` as :func:`refine` and :func:`evaluate` need it.

    The observation must be exactly the skill's stimuli and the action exactly its responses
    (matched by name where the environment names them), and the skill's ``or_op`` must be
    ``"sum"``, the network that :func:`refine` backpropagates through.

    Raises
    ------
    ValueError
        If the spaces do not match the skill or its ``or_op`` is not ``"sum"``.
    """
    binding = SkillBinding(skill, env, complete=True)
    if skill.or_op != "sum":
        raise ValueError(f"Skill {skill.name!r} or_op: expected 'sum' (the network that refine "
                         f"backpropagates through), but got {skill.or_op!r}")
    return binding


# --------------------------------------------------------------------------- helpers

class FuzzyAHC:
    """The learner state of one test: the SRU network's arrays, critic weights and traces.

    Works in normalised coordinates; :func:`refine` drives it and is the public entry point.
    The methods are the AHC's steps, in the order :func:`refine` calls them at each control
    step.

    Parameters
    ----------
    arrays : sequence of 4 ndarray
        Normalised premise means/widths ``(K, p)`` and consequent means/widths ``(K, q)``;
        updated in place.
    and_op : {"min", "product"}
    params : RefineParams

    Attributes
    ----------
    arrays : list of ndarray
    v : ndarray of shape (K,)
        Critic weights, starting at 0.
    xbar : ndarray of shape (K,)
        Critic eligibility traces.
    beta : float
        The critic's rate on its weights: ``params.beta``, times ``critic_tilings`` with
        ``params.beta_per_visit``.

    Notes
    -----
    With the tile critic the critic's features are sparse (``critic_tilings``
    nonzero of ``K``): :meth:`forward` returns them as ``(index, value)`` and sums the
    prediction over the active tiles only, and the trace and weight updates touch only the
    tiles active since the traces were last zeroed.  Every other trace is exactly 0 (it was
    zeroed and never fed), where the dense update would leave it and its weight unchanged,
    so the sparse updates compute the same floats as the dense ones.
    """

    __slots__ = ("_ar_p", "_buf", "_cm", "_cs", "_ebuf", "_gbuf", "_grad", "_lean", "_min",
                 "_ps", "_rate_buf", "_widths", "and_op", "arrays", "beta", "centres", "coder",
                 "etrace", "floor", "params", "rates", "seen", "touched", "v", "width", "xbar")

    def __init__(self, arrays: Any, and_op: str, params: RefineParams) -> None:
        # the four arrays are views of one buffer laid out [pm, cm, ps, cs] (the etrace and
        # gradients alike), so that the actor's elementwise updates run on all of them in
        # one numpy call each, and the widths on one slice
        arrays = [np.asarray(a, dtype=np.float64) for a in arrays]
        k0, p0 = arrays[0].shape
        q0 = arrays[2].shape[1] if arrays[2].ndim == 2 else 0
        shapes_ok = (arrays[1].shape == (k0, p0) and arrays[2].shape == (k0, q0)
                     and arrays[3].shape == (k0, q0))
        if shapes_ok:
            self._buf = np.empty(k0 * (2 * p0 + 2 * q0))
            self.arrays = self._views(self._buf, k0, p0, q0)
            for a, b in zip(self.arrays, arrays, strict=True):
                a[...] = b
            self._ebuf = np.zeros_like(self._buf)
            self.etrace = self._views(self._ebuf, k0, p0, q0)
            self._gbuf = np.empty_like(self._buf)
            self._grad = self._views(self._gbuf, k0, p0, q0)
            self._widths = self._buf[k0 * (p0 + q0):]
            self._rate_buf = np.empty_like(self._buf)
            for r, rate in zip(self._views(self._rate_buf, k0, p0, q0),
                               (params.rate_stimulus_mean, params.rate_stimulus_sigma,
                                params.rate_response_mean, params.rate_response_sigma),
                               strict=True):
                r[...] = rate
        else:  # shapes the lean path does not take: separate arrays, the general path
            self._buf = self._ebuf = self._gbuf = self._grad = self._widths = None
            self._rate_buf = None
            self.arrays = [np.array(a, dtype=np.float64) for a in arrays]
        self.and_op = and_op
        self._min = and_op == "min"
        # the lean one-sample path (_fire, _lean_gradients) where forward_rows and gradients
        # take their general paths on (1, K, p) arrays: the same operations on the same
        # operands, on (K, p) arrays
        # the consequent steps of section 18 (response_*_step) only on the general path
        plain = params.response_width_step == "plain" and params.response_mean_step == "plain"
        self._lean = bool(shapes_ok and plain and and_op in ("min", "product") and k0 >= 1
                          and k0 * p0 < LEAN_CELLS and k0 < LEAN_CELLS)
        self._ar_p = np.arange(p0)
        self._ps, self._cm, self._cs = self.arrays[1], self.arrays[2], self.arrays[3]
        self.params = params
        self.rates = (params.rate_stimulus_mean, params.rate_stimulus_sigma,
                      params.rate_response_mean, params.rate_response_sigma)
        self.floor = params.min_sigma
        k, n_stim = self.arrays[0].shape
        n = params.critic_terms
        self.centres, self.width = term_grid(n)
        k += n_stim * n
        self.coder = None
        self.beta = params.beta  # the critic's rate on its weights
        if params.critic_tiles and not n:  # critic_terms > 0 selects the terms' critic
            self.coder = TileCoder(n_stim, params.critic_tiles, params.critic_tilings)
            k = self.coder.size
            if params.beta_per_visit:
                self.beta = params.beta * params.critic_tilings
        self.v = np.zeros(k)
        self.xbar = np.zeros(k)
        self.seen = np.zeros(k, dtype=bool)  # tiles fed to the trace since the last reset
        self.touched = np.zeros(0, dtype=np.int64)  # their indices
        if self._ebuf is None:
            self.etrace = [np.zeros_like(a) for a in self.arrays]

    @staticmethod
    def _views(buf: np.ndarray, k: int, p: int, q: int) -> list[np.ndarray]:
        """``[pm, ps, cm, cs]`` as views of ``buf`` laid out ``[pm, cm, ps, cs]``."""
        a, b, c = k * p, k * (p + q), k * (2 * p + q)
        return [buf[:a].reshape(k, p), buf[b:c].reshape(k, p), buf[a:b].reshape(k, q),
                buf[c:].reshape(k, q)]

    def _fire(self, x0: np.ndarray, outputs: bool = True) -> Forward:
        """:func:`rulebase.inference.forward_rows` on the one sample ``x0`` (p,) with the
        lean path's arrays: each value the same operation on the same operands as its
        general path (``_firing`` and ``_outputs``) on ``(1, K, p)`` arrays, here on
        ``(K, p)`` ones (the reductions over the stimuli are the same; the products with
        the consequents keep their (1, K) operands)."""
        z, L, W, win = lean_firing(self.arrays[0], self._ps, x0, self._min, outputs)
        W = W[None, :]
        L = L[None, :]
        z = z[None]
        if not outputs:  # predict: the weights alone (no winners)
            return Forward(z, L, W, None, None, None)  # type: ignore[arg-type]
        if win is not None:
            win = win[None, :]
        cs = self._cs
        S = W @ cs
        y = (W @ (self._cm * cs)) / S
        return Forward(z, L, W, win, S, y)

    def _lean_gradients(self, fwd: Forward, dY: np.ndarray) -> list[np.ndarray]:
        """:func:`rulebase.network.gradients` for one sample (its general path), written
        into the gradient buffer: the same operations on the same operands on (K, q) and
        (K, p) arrays; the sums over the one sample are ``0.0 + a`` as numpy's are."""
        ps, cm, cs = self._ps, self._cm, self._cs
        g_pm, g_ps, g_cm, g_cs = self._grad
        W = fwd.weights
        G = dY / fwd.S  # (1, q)
        np.multiply(cs, W.T @ G, out=g_cm)
        WGd = W.T * G  # (K, q): w_k G_o
        WGd *= cm - fwd.y
        np.add(WGd, 0.0, out=g_cs)
        WGd *= cs
        dL = np.add.reduce(WGd, axis=1)  # (K,)
        coef = dL[:, None] * (2.0 / ps)
        win = fwd.winner_stimulus
        if win is not None:
            coef = coef * (win[0][:, None] == self._ar_p)
        z = fwd.z[0]
        coef *= z
        np.add(coef, 0.0, out=g_pm)
        coef *= z
        np.add(coef, 0.0, out=g_ps)
        return self._grad

    def forward(self, x: np.ndarray, terms: Any = None) -> tuple[Forward, Any, float]:
        """Forward pass on one sample ``x`` of shape (1, p).

        Returns the activations, the critic's features and the critic prediction
        ``p = v . features``.  The features are the normalised firing strengths ``phibar``
        of shape (K,), followed by the stimulus terms if ``params.critic_terms > 0``; otherwise
        with ``params.critic_tiles > 0`` they are the tile coding of ``x`` instead, given sparse
        as ``(index, value)`` (:meth:`planner.features.TileCoder.sparse`).  They sum to 1.
        ``terms``: the features of ``x`` that depend on ``x`` alone, as :meth:`predict`
        returned them for this ``x`` (the same values, not computed again).
        """
        if self._lean and x.shape[0] == 1:
            f = self._fire(x[0])
        else:
            f = forward_rows(SkillArrays(*self.arrays), x, self.and_op)
        features = self._features(x, f.weights[0], terms)
        return f, features, self._prediction(features)

    def predict(self, x: np.ndarray) -> tuple[float, Any]:
        """The critic's prediction at ``x`` (1, p), the value :meth:`forward` gives, without
        the network's outputs; and the features of ``x`` that depend on ``x`` alone (the
        stimulus terms, or the tiles; None for neither), for :meth:`forward` on the same
        ``x``.  With tiles the network is not run: the prediction does not depend on it."""
        terms = self._terms(x)
        if self.coder is not None:
            return self._prediction(terms), terms
        if self._lean and x.shape[0] == 1:
            f = self._fire(x[0], outputs=False)
        else:
            f = forward_rows(SkillArrays(*self.arrays), x, self.and_op, outputs=False)
        return self._prediction(self._features(x, f.weights[0], terms)), terms

    def _terms(self, x: np.ndarray) -> Any:
        """The features of ``x`` that do not depend on the network: the tiles ``(index,
        value)``, or the stimulus terms (p, n) normalised per stimulus, or None."""
        if self.coder is not None:
            return self.coder.sparse(x[0])
        if not self.centres.size:
            return None
        return stimulus_terms(x[0], self.centres, self.width)

    def _features(self, x: np.ndarray, w: np.ndarray, terms: Any) -> Any:
        """The critic's features at ``x`` from the firing weights ``w`` (K,) there."""
        if terms is None:
            terms = self._terms(x)
        if self.coder is not None:
            return terms
        if terms is None:
            return w / np.add.reduce(w)  # ndarray.sum's reduction
        k = w.shape[0]
        phibar = np.empty(k + terms.size)
        np.divide(w, np.add.reduce(w), out=phibar[:k])
        phibar[k:] = terms.ravel()
        phibar /= 1 + x.shape[1]  # concatenate([w / w.sum(), terms]) / (1 + p)
        return phibar

    def _prediction(self, features: Any) -> float:
        """``p = v . features`` (summed over the active tiles only with tiles)."""
        if self.coder is not None:
            index, value = features
            return float(self.v[index] @ value)
        return float(self.v @ features)

    def reset_traces(self) -> None:
        """Zero the critic's (and actor's) traces (start of a trial)."""
        self.xbar[:] = 0.0
        self.seen[self.touched] = False
        self.touched = self.touched[:0]
        if self._ebuf is not None:
            self._ebuf[:] = 0.0
        else:
            for e in self.etrace:
                e[:] = 0.0

    def trace(self, phibar: Any) -> None:
        """Add the state of the step being taken: ``xbar <- lambda xbar + (1 - lambda) phibar``.

        ``phibar`` is the features as :meth:`forward` returns them (sparse with tiles).
        """
        lam = self.params.lam
        if self.coder is None:
            self.xbar *= lam
            self.xbar += (1.0 - lam) * phibar
            return
        index, value = phibar
        new = index[~self.seen[index]]
        if new.size:
            self.seen[new] = True
            self.touched = np.concatenate([self.touched, new])
        self.xbar[self.touched] *= lam
        self.xbar[index] += (1.0 - lam) * value

    def critic(self, r: float, p_new: float, p_old: float) -> float:
        """Internal reinforcement ``rhat = r + gamma p_new - p_old``; ``v += beta rhat xbar``
        (``beta`` times ``critic_tilings`` with ``params.beta_per_visit``).

        Pass ``p_new = 0`` at the end of a terminated episode.
        """
        rhat = r + self.params.gamma * p_new - p_old
        if self.coder is None:
            self.v += self.beta * rhat * self.xbar
        else:  # the other traces are 0
            t = self.touched
            self.v[t] += self.beta * rhat * self.xbar[t]
        return rhat

    def actor(self, x: np.ndarray, fwd: Forward, yhat: np.ndarray, y: np.ndarray, sigma: float,
              rhat: float) -> None:
        """Move every set by the pseudo-error ``e = rhat (yhat - y) / sigma``.

        ``x`` (1, p), ``fwd``, ``y`` (q,) and ``sigma`` are those of the previous step,
        ``yhat`` (q,) the action applied then (normalised).  Each array moves by
        ``-rate * gradients(..., dY=-e)``; widths are floored at ``params.min_sigma``.
        At ``sigma <= 0`` (a greedy step, no perturbation to credit) nothing moves, the
        actor's trace included.
        """
        if sigma <= 0.0:
            return
        delta = self.params.actor_trace
        z = (yhat - y) / sigma
        if self._lean and fwd.z.shape[0] == 1:
            self._lean_actor(fwd, z, rhat, delta)
            return
        if delta > 0.0:
            g = gradients(SkillArrays(*self.arrays), x, -z[None, :], self.and_op, fwd)
            if self.params.response_mean_step == "normalised":
                g = self._normalised_means(g, fwd)
            for e, ga in zip(self.etrace, g, strict=True):
                e *= delta
                e += (1.0 - delta) * ga
            g = [rhat * e for e in self.etrace]
        else:
            g = list(gradients(SkillArrays(*self.arrays), x, -(rhat * z)[None, :], self.and_op,
                               fwd))
            if self.params.response_mean_step == "normalised":
                g = self._normalised_means(g, fwd)
        if self.params.premise_step == "natural":
            ps2 = self.arrays[1] * self.arrays[1]
            g[0] = g[0] * ps2
            g[1] = g[1] * (0.5 * ps2)
        if self.params.response_width_step == "natural":
            g[3] = g[3] * (0.5 * self.arrays[3] * self.arrays[3])
        self._step_arrays(g)

    def _step_arrays(self, g: Sequence[np.ndarray]) -> None:
        """Each of the four arrays whose rate is not 0 moves by ``-rate * g`` (each step
        capped at ``params.max_step``); widths are floored at ``params.min_sigma``, the
        consequent means clipped to [0, 1] with ``clipped_reference``."""
        cap = self.params.max_step
        for i, (a, ga, rate) in enumerate(zip(self.arrays, g, self.rates, strict=True)):
            if rate:
                step = rate * ga
                if cap < math.inf:
                    clip(step, -cap, cap, out=step)
                a -= step
                if i % 2:  # widths
                    np.maximum(a, self.floor, out=a)
                elif i == 2 and self.params.clipped_reference:  # consequent means
                    clip(a, 0.0, 1.0, out=a)

    def _lean_actor(self, fwd: Forward, z: np.ndarray, rhat: float, delta: float) -> None:
        """:meth:`actor`'s update on the lean path, on the whole buffers at once: every
        element the same operations on the same operands as the loop over the four arrays
        (each rate times its array's elements; widths floored, consequent means clipped)."""
        if delta > 0.0:
            self._lean_gradients(fwd, -z[None, :])
            e = self._ebuf
            e *= delta
            e += (1.0 - delta) * self._gbuf
            g = rhat * e
        else:
            self._lean_gradients(fwd, -(rhat * z)[None, :])
            g = self._gbuf
        if self.params.premise_step == "natural":
            k, n_p = self._ps.shape
            g_pm, g_ps = g[:k * n_p], g[k * (n_p + self._cm.shape[1]):-self._cm.size]
            ps2 = self._ps.ravel() * self._ps.ravel()
            g_pm *= ps2
            ps2 *= 0.5
            g_ps *= ps2  # g[0] * ps2 and g[1] * (0.5 * ps2)
        if not all(self.rates):  # an array held: the loop of actor, which skips it
            self._step_arrays(self._views(g, *self._ps.shape, self._cm.shape[1]))
            return
        step = self._rate_buf * g
        cap = self.params.max_step
        if cap < math.inf:
            clip(step, -cap, cap, out=step)
        self._buf -= step
        np.maximum(self._widths, self.floor, out=self._widths)
        if self.params.clipped_reference:
            clip(self._cm, 0.0, 1.0, out=self._cm)


    def _normalised_means(self, g: Any, fwd: Forward) -> list[Any]:
        """``g`` with the consequent means' gradient of each response divided by the sum of
        the squared shares ``h_ko = w_k s_ko / S_o`` at the state of ``fwd``
        (``response_mean_step="normalised"``)."""
        h = fwd.weights[0][:, None] * self.arrays[3] / fwd.S[0][None, :]
        g = list(g)
        g[2] = g[2] / (h * h).sum(axis=0)
        return g


def refine(skill: Skill, env: Any, *, max_trials: int = 100, params: RefineParams | None = None,
           seed: Any = None, options: dict[str, Any] | None = None, max_steps: int | None = None,
           callback: Callable[[int, str, int], Any] | None = None) -> RefineResult:
    """Tune a skill on a task with the fuzzy adaptive heuristic critic (one test).

    Parameters
    ----------
    skill : Skill
        The skill to refine (``or_op="sum"``); its stimuli are the environment's
        observations in order, its responses the actions in order.
    env : gymnasium.Env
        Any environment with a Box observation space of shape ``(n_stimuli,)`` and a Box
        action space of shape ``(n_responses,)``, reporting failure as ``terminated`` without
        ``info["success"]``.
    max_trials : int
        Upper limit of trials (the paper: 100).
    params : RefineParams, optional
        The AHC's rates; default ``RefineParams()``.  With ``params.time_step`` the
        environment must declare its control period as ``env.unwrapped.dt`` (seconds).
    seed : int, optional
        Seed of the test (an integer >= 0): ``SeedSequence(seed)`` spawns one stream for the
        exploration noise and one that draws the reset seed of every trial.  None draws
        fresh entropy (kept in the result).
    options : dict, optional
        Passed to every ``env.reset`` (e.g. ``{"start_angle_deg": 30}``).
    max_steps : int, optional
        Cap on the control steps of a trial (a timeout), on top of the environment's own.
    callback : callable, optional
        Called as ``callback(trial, outcome, steps)`` after each trial (``trial`` 1-based).

    Returns
    -------
    RefineResult

    Raises
    ------
    ValueError
        If the spaces do not match the skill, or an argument is out of range.
    """
    test = refine_steps(skill, env, max_trials=max_trials, params=params, seed=seed,
                        options=options, max_steps=max_steps, callback=callback)
    try:
        request = next(test)
        while True:
            if request[0] == "step":
                request = test.send(env.step(request[1]))
            else:
                request = test.send(env.reset(seed=request[1], options=request[2]))
    except StopIteration as stop:
        return stop.value


def refine_steps(skill: Skill, env: Any, *, max_trials: int = 100,
                 params: RefineParams | None = None, seed: Any = None,
                 options: dict[str, Any] | None = None, max_steps: int | None = None,
                 callback: Callable[[int, str, int], Any] | None = None,
                 ) -> Generator[tuple[Any, ...], Any, RefineResult]:
    """:func:`refine` as a generator that asks for the environment's calls instead of
    making them, so that a caller can step many tests together (:func:`planner.run_tests`
    through :class:`robot.vector_env.RobotVectorEnv`).

    The arguments are checked, and ``env`` is bound (its spaces, ``env.unwrapped.dt``),
    when this is called; ``env`` is not reset or stepped.  The generator yields
    ``("reset", seed, options)``, to be answered by ``send`` of ``env.reset(seed=seed,
    options=options)``'s return value, and ``("step", action)``, answered by
    ``env.step(action)``'s; it returns (``StopIteration.value``) the test's
    :class:`RefineResult`.  :func:`refine` is this generator driven by one environment, so
    any environment that answers the same requests with the same values gives the same
    result, bit for bit.
    """
    params = RefineParams() if params is None else params
    if not isinstance(params, RefineParams):
        raise TypeError(f"params: expected RefineParams, but got {params!r}")
    if not isinstance(skill, Skill):
        raise TypeError(f"skill: expected a rulebase.Skill, but got {skill!r}")
    max_trials = check_count(max_trials, "max_trials", False)  # type: ignore[assignment]
    max_steps = check_count(max_steps, "max_steps", True)
    binding = bind_for_refine(skill, env)
    if params.time_step is not None:
        params = params.per_step(getattr(env.unwrapped, "dt", None))
    ss, seed_value = seed_sequence(seed)
    noise_ss, env_ss = ss.spawn(2)
    rng = np.random.default_rng(noise_ss)
    env_rng = np.random.default_rng(env_ss)  # one draw per trial: trial i's seed is the same
    # whatever max_trials is
    ahc = FuzzyAHC(binding.to_normalised(skill.arrays()), skill.and_op, params)
    scale = params.response_exploration
    if scale is not None and len(scale) != len(skill.responses):
        raise ValueError(
            f"RefineParams response_exploration: expected {len(skill.responses)} factors (the "
            f"skill's responses {list(skill.response_names)}), but got {len(scale)}")

    return _refine_loop(skill, binding, ahc, params, env_rng, rng, options, max_trials,
                        max_steps, callback, seed_value, env.action_space.dtype)


def _refine_loop(skill: Skill, binding: SkillBinding, ahc: FuzzyAHC, params: RefineParams,
                 env_rng: np.random.Generator, rng: np.random.Generator,
                 options: dict[str, Any] | None, max_trials: int, max_steps: int | None,
                 callback: Callable[[int, str, int], Any] | None, seed_value: int,
                 dtype: Any) -> Generator[tuple[Any, ...], Any, RefineResult]:
    """The trials of :func:`refine_steps` (the generator it returns)."""
    k = params.exploration
    punish_timeout = params.punish_timeout
    clip_reference = params.clipped_reference
    rho = params.noise_correlation
    greedy_first = params.greedy_first_trial
    rho_c = math.sqrt(1.0 - rho * rho)
    scale = params.response_exploration
    scale = None if scale is None else np.asarray(scale)

    steps: list[int] = []
    outcomes: list[str] = []
    for trial in range(max_trials):
        obs, _ = yield ("reset", int(env_rng.integers(2**31 - 1)), options)
        ahc.reset_traces()
        u = None  # the correlated exploration restarts
        x = binding.normalised_stimuli(obs)
        fwd, phibar, p = ahc.forward(x)
        greedy = greedy_first and trial == 0  # no noise drawn; the actor is skipped at sig 0
        n = 0
        while True:
            y = fwd.y[0]
            if greedy:
                sig = 0.0
                a, yhat = binding.normalised_action(y)
            else:
                sig = exploration_sigma(p, k)
                eps = rng.standard_normal(y.shape[0])
                if rho:
                    u = eps if u is None else rho * u + rho_c * eps
                    eps = u
                if scale is not None:
                    eps = eps * scale
                a, yhat = binding.normalised_action(y + sig * eps)
            if clip_reference:  # the perturbation actually applied: noise past a bound is none
                y = binding.clipped_normalised(y)
            ahc.trace(phibar)
            obs, _, terminated, truncated, info = yield ("step", a.astype(dtype))
            n += 1
            done = terminated or truncated or (max_steps is not None and n >= max_steps)
            success = bool(info.get("success"))
            timeout = done and not terminated and not success
            failed = not success and (bool(terminated) or (timeout and punish_timeout))
            if terminated or success or failed:
                p_new = 0.0
            else:
                x_new = binding.normalised_stimuli(obs)
                p_new, terms = ahc.predict(x_new)  # the sets and critic before the update
            rhat = ahc.critic(-1.0 if failed else 0.0, p_new, p)
            ahc.actor(x, fwd, yhat, y, sig, rhat)
            if done:
                outcome = episode_outcome(bool(terminated), info)
                break
            x = x_new
            fwd, phibar, p = ahc.forward(x, terms)  # with the updated sets and critic
        steps.append(n)
        outcomes.append(outcome)
        log.debug("refine %s trial %d: %s after %d steps", skill.name, trial + 1, outcome, n)
        if callback is not None:
            callback(trial + 1, outcome, n)
        if outcome == "success":
            break
    tuned = skill.with_arrays(binding.to_physical(ahc.arrays))
    return RefineResult(tuned, outcomes[-1] == "success", len(outcomes), tuple(steps),
                        tuple(outcomes), seed_value, tuple(float(v) for v in ahc.v))


def evaluate(skill: Skill, env: Any, options: dict[str, Any] | None = None, seed: Any = None,
             max_steps: int | None = None) -> tuple[str, int]:
    """Run one greedy episode of ``skill`` (no exploration, no learning).

    Parameters
    ----------
    skill : Skill
    env : gymnasium.Env
        As for :func:`refine`.
    options : dict, optional
        Passed to ``env.reset``.
    seed : int, optional
        Passed to ``env.reset``.
    max_steps : int, optional
        Cap on the control steps (a timeout).

    Returns
    -------
    outcome : str
        ``"success"``, ``"failure"`` or ``"timeout"``.
    steps : int
    """
    binding = bind_for_refine(skill, env)
    max_steps = check_count(max_steps, "max_steps", True)
    if seed is not None:
        seed = int(seed_sequence(seed)[1])
    obs, _ = env.reset(seed=seed, options=options)
    dtype = env.action_space.dtype
    n = 0
    while True:
        a = binding.clip(binding.policy(obs)).astype(dtype)
        obs, _, terminated, truncated, info = env.step(a)
        n += 1
        if terminated or truncated or (max_steps is not None and n >= max_steps):
            return episode_outcome(bool(terminated), info), n
