"""The tests of one chunk refined together: :func:`refine_lockstep`, the AHC's arithmetic of
every test in one numpy pass.

:func:`planner.sweep.run_tests` steps the tests of a chunk in lockstep through a vector
environment (:class:`robot.vector_env.RobotVectorEnv`).  Driven one generator per test
(:func:`planner.ahc.refine_steps`), each test's forward pass, critic and actor updates are
still one test's small numpy calls; here the tests' parameter arrays, critic weights and
traces are stacked (one row per test) and each operation runs once over the rows of the
tests that take it.  Every row's values are the same operations on the same operands as
:func:`planner.ahc.refine` computes for that test alone: elementwise operations are the
same per element, each reduction runs over the same axis of one row (a sample's
stimuli, SRUs, responses), and each product with the consequents or the critic is numpy's
stacked matmul, which computes one row as the two-dimensional product does
(``tests/robot/test_lockstep_refine.py`` checks the results against :func:`planner.ahc.refine`
bit for bit).  Each test keeps its own random streams, trial counter and robot.

It covers the critic over the SRUs (and stimulus terms) of the experiments' parameters;
for the tile critic, a rate of 0, skills beyond :class:`planner.ahc.FuzzyAHC`'s lean sizes
or parameters it does not know, :func:`refine_lockstep` returns None and the caller drives
the generators instead.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from rulebase.skill import Skill
from rulebase.types import clip

from .ahc import (
    LEAN_CELLS,
    RefineParams,
    RefineResult,
    bind_for_refine,
    exploration_sigma,
    lean_firing,
    stimulus_terms,
    term_grid,
)
from .binding import episode_outcome, seed_sequence

__all__ = ["DECLINED_PARAMS", "HANDLED_PARAMS", "refine_lockstep"]

log = logging.getLogger("planner.ahc")  # the messages of refine's trials

#: The :class:`planner.ahc.RefineParams` fields this loop reads as :func:`planner.ahc.refine`
#: does; a field beyond them (a new option) set to other than its default sends the tests to
#: the generators (at its default it must leave refine as it was).
HANDLED_PARAMS = frozenset({
    "rate_response_mean", "rate_response_sigma", "rate_stimulus_mean", "rate_stimulus_sigma",
    "exploration", "gamma", "beta", "lam", "min_sigma", "max_step", "premise_step",
    "actor_trace", "critic_terms", "critic_tiles", "critic_tilings", "clipped_reference",
    "noise_correlation", "punish_timeout", "time_step", "response_exploration",
    "greedy_first_trial", "beta_per_visit"})

#: The fields this loop does not implement: set to other than their defaults, the tests go
#: to the generators (the consequent steps of ``docs/readings/refinement.md`` section 18).
DECLINED_PARAMS = frozenset({"response_width_step", "response_mean_step"})

def _views(buf: np.ndarray, k: int, p: int, q: int) -> list[np.ndarray]:
    """``[pm, ps, cm, cs]`` of every row of ``buf`` (B, K (2p + 2q)), laid out
    ``[pm, cm, ps, cs]`` as :class:`planner.ahc.FuzzyAHC`'s buffer."""
    n = buf.shape[0]
    a, b, c = k * p, k * (p + q), k * (2 * p + q)
    return [buf[:, :a].reshape(n, k, p), buf[:, b:c].reshape(n, k, p),
            buf[:, a:b].reshape(n, k, q), buf[:, c:].reshape(n, k, q)]


def refine_lockstep(skill: Skill, envs: Sequence[Any], vec: Any, seeds: Sequence[int], *,
                    max_trials: int = 100, params: RefineParams | None = None,
                    options: dict[str, Any] | None = None, max_steps: int | None = None,
                    callback: Callable[[int, str, int], Any] | None = None,
                    ) -> list[RefineResult] | None:
    """Test ``j`` of :func:`planner.ahc.refine` (``seed=seeds[j]``) on robot ``j`` of
    ``vec``, all together; None where this loop does not apply (see the module).

    ``envs`` are the robots' environments (their spaces and ``dt`` bind the skill), ``vec``
    answers ``reset_rows`` and ``step_rows`` for them (:func:`planner.sweep._lockstep_env`).
    The arguments must have been checked by :func:`planner.ahc.refine_steps` (the caller
    creates the generators first).  Returns each test's :class:`RefineResult`, the one
    :func:`planner.ahc.refine` gives.
    """
    params = RefineParams() if params is None else params
    if type(params) is not RefineParams or any(
            f.name not in HANDLED_PARAMS and getattr(params, f.name) != f.default
            for f in dataclasses.fields(params)):  # an option this loop does not know, set
        return None
    if params.critic_tiles and not params.critic_terms:  # the tile critic
        return None
    rates = (params.rate_stimulus_mean, params.rate_stimulus_sigma, params.rate_response_mean,
             params.rate_response_sigma)
    if not all(rates) or skill.and_op not in ("min", "product"):
        return None
    bindings = [bind_for_refine(skill, e) for e in envs]
    per = [params.per_step(getattr(e.unwrapped, "dt", None)) for e in envs]
    if any(p != per[0] for p in per):
        return None
    params = per[0]
    binding = bindings[0]
    for b in bindings[1:]:
        if not (np.array_equal(b.columns, binding.columns)
                and np.array_equal(b.outputs, binding.outputs)
                and np.array_equal(b.act_low, binding.act_low)
                and np.array_equal(b.act_high, binding.act_high) and b.dtype == binding.dtype):
            return None
    dtypes = {e.action_space.dtype for e in envs}
    if len(dtypes) != 1:
        return None
    arrays = [np.asarray(a, dtype=np.float64) for a in binding.to_normalised(skill.arrays())]
    K, p = arrays[0].shape
    if not (K * p < LEAN_CELLS and K < LEAN_CELLS):
        return None
    return _Lockstep(skill, binding, arrays, params, rates, seeds, vec, options, max_trials,
                     max_steps, callback, dtypes.pop()).run()


class _Lockstep:
    """The stacked state of the tests and the loop (:func:`refine_lockstep`)."""

    def __init__(self, skill: Skill, binding: Any, arrays: list[np.ndarray],
                 params: RefineParams, rates: tuple[float, ...], seeds: Sequence[int],
                 vec: Any, options: dict[str, Any] | None, max_trials: int,
                 max_steps: int | None, callback: Callable[[int, str, int], Any] | None,
                 dtype: Any) -> None:
        self.skill, self.b, self.params, self.vec = skill, binding, params, vec
        self.options, self.max_trials, self.max_steps = options, max_trials, max_steps
        self.callback, self.dtype = callback, dtype
        B = self.B = len(seeds)
        K, p = arrays[0].shape
        q = arrays[2].shape[1]
        self.K, self.p, self.q = K, p, q
        self.min = skill.and_op == "min"
        # parameters, actor traces and gradients, one row per test ([pm, cm, ps, cs])
        self.P = np.empty((B, K * (2 * p + 2 * q)))
        for a, b in zip(_views(self.P, K, p, q), arrays, strict=True):
            a[...] = b
        self.E = np.zeros_like(self.P)
        self.rate = np.empty(self.P.shape[1])
        for r, rate in zip(_views(self.rate[None, :], K, p, q), rates, strict=True):
            r[...] = rate
        n = params.critic_terms
        self.centres, self.width = term_grid(n)
        self.F = K + p * n
        self.v = np.zeros((B, self.F))
        self.xbar = np.zeros((B, self.F))
        self.ar_p = np.arange(p)
        # each test's streams, as refine_steps draws them
        self.rng, self.env_rng, self.seed_value = [], [], []
        for s in seeds:
            ss, value = seed_sequence(s)
            noise_ss, env_ss = ss.spawn(2)
            self.rng.append(np.random.default_rng(noise_ss))
            self.env_rng.append(np.random.default_rng(env_ss))
            self.seed_value.append(value)
        # the state of each test's current step
        self.X = np.zeros((B, p))  # normalised stimuli of the step
        self.Z = np.zeros((B, K, p))  # its forward pass: z, weights, winners, S, y
        self.W = np.zeros((B, K))
        self.WIN = np.zeros((B, K), dtype=np.intp)
        self.S = np.ones((B, q))
        self.Y = np.zeros((B, q))
        self.PH = np.zeros((B, self.F))  # critic features and prediction
        self.PRED = np.zeros(B)
        self.A = np.zeros((B, binding.n_actions))  # the action applied, normalised yhat,
        self.YHAT = np.zeros((B, q))  # the reference y of the pseudo-error, sigma_e
        self.YREF = np.zeros((B, q))
        self.SIG = np.zeros(B)
        self.U = np.zeros((B, q))  # correlated exploration
        self.has_u = [False] * B
        self.trial = [0] * B
        self.n = [0] * B
        self.greedy = [False] * B
        self.steps: list[list[int]] = [[] for _ in range(B)]
        self.outcomes: list[list[str]] = [[] for _ in range(B)]
        self.results: list[RefineResult | None] = [None] * B
        k = params.exploration
        self.k = k
        self.rho = params.noise_correlation
        self.rho_c = math.sqrt(1.0 - self.rho * self.rho)
        scale = params.response_exploration
        self.scale = None if scale is None else np.asarray(scale)

    # ------------------------------------------------------------------ pieces
    def _idx(self, rows: list[int]) -> Any:
        """An index of the rows ``rows`` (increasing): a slice for all of them (views)."""
        return slice(None) if len(rows) == self.B else np.array(rows, dtype=np.intp)

    def _stimuli(self, obs: np.ndarray) -> np.ndarray:
        """:meth:`SkillBinding.normalised_stimuli` of each row of ``obs``, shape (R, p)."""
        b = self.b
        x = np.asarray(obs, dtype=np.float64)[:, b.columns]
        x -= b.s_low
        x /= b.s_span
        if not np.isfinite(x).all():
            bad = int(np.flatnonzero(~np.isfinite(x).all(axis=1))[0])
            raise ValueError(f"environment observation: expected finite values, but got "
                             f"{obs[bad]!r}")
        return x

    def _terms(self, x: np.ndarray) -> np.ndarray | None:
        """FuzzyAHC._terms of each row of ``x`` (R, p): (R, p, n), or None."""
        if not self.centres.size:
            return None
        return stimulus_terms(x, self.centres, self.width)

    def _fire(self, idx: Any, x: np.ndarray, outputs: bool) -> tuple[Any, ...]:
        """FuzzyAHC._fire of the rows ``idx`` at ``x`` (R, p): z, W, winners, S, y."""
        pm, ps, cm, cs = _views(self.P[idx], self.K, self.p, self.q)
        z, _L, W, win = lean_firing(pm, ps, x[:, None, :], self.min, outputs)
        if not outputs:
            return z, W, None, None, None
        W3 = W[:, None, :]
        S = (W3 @ cs)[:, 0, :]
        y = (W3 @ (cm * cs))[:, 0, :] / S
        return z, W, win, S, y

    def _features(self, idx: Any, W: np.ndarray, terms: np.ndarray | None
                  ) -> tuple[np.ndarray, np.ndarray]:
        """FuzzyAHC._features and _prediction of the rows ``idx``: (R, F) and (R,)."""
        K = self.K
        total = np.add.reduce(W, axis=1)[:, None]
        if terms is None:
            ph = W / total
        else:
            ph = np.empty((W.shape[0], self.F))
            np.divide(W, total, out=ph[:, :K])
            ph[:, K:] = terms.reshape(W.shape[0], -1)
            ph /= 1 + self.p
        pred = (self.v[idx][:, None, :] @ ph[:, :, None])[:, 0, 0]
        return ph, pred

    def _forward(self, rows: list[int], terms: np.ndarray | None) -> None:
        """The forward pass of ``rows`` at their ``X`` with the current sets and critic."""
        idx = self._idx(rows)
        x = self.X[idx]
        if terms is None:
            terms = self._terms(x)
        z, W, win, S, y = self._fire(idx, x, True)
        self.Z[idx], self.W[idx], self.S[idx], self.Y[idx] = z, W, S, y
        if win is not None:
            self.WIN[idx] = win
        self.PH[idx], self.PRED[idx] = self._features(idx, W, terms)

    def _act(self, rows: list[int]) -> None:
        """Each row's action (exploration from its own stream), the pseudo-error's
        reference, and the critic's trace of the step (refine's loop before a step)."""
        idx = self._idx(rows)
        b, q = self.b, self.q
        Y = self.Y[idx]
        Yn = Y.copy()
        noisy = [j for j in rows if not self.greedy[j]]
        if noisy:
            eps = np.empty((len(noisy), q))
            sig = np.empty(len(noisy))
            cont = []
            for i, j in enumerate(noisy):
                s = exploration_sigma(float(self.PRED[j]), self.k)
                self.SIG[j] = s
                sig[i] = s
                eps[i] = self.rng[j].standard_normal(q)
                if self.rho and self.has_u[j]:
                    cont.append(i)
            if self.rho:
                if cont:
                    c = np.array(cont, dtype=np.intp)
                    rows_c = np.array([noisy[i] for i in c], dtype=np.intp)
                    eps[c] = self.rho * self.U[rows_c] + self.rho_c * eps[c]
                nz = np.array(noisy, dtype=np.intp)
                self.U[nz] = eps
                for j in noisy:
                    self.has_u[j] = True
            if self.scale is not None:
                eps = eps * self.scale
            pos = [i for i, j in enumerate(rows) if not self.greedy[j]]
            if len(pos) == len(rows):
                Yn = Y + sig[:, None] * eps
            else:
                Yn[pos] = Y[pos] + sig[:, None] * eps
        for j in rows:
            if self.greedy[j]:
                self.SIG[j] = 0.0
        a = Yn * b.r_span
        a += b.r_low
        clip(a, b._out_low, b._out_high, out=a)
        yhat = (a - b.r_low) / b.r_span
        if b._placed:
            self.A[idx] = a
        else:
            full = np.empty((len(rows), b.n_actions)) if b.default is None else np.tile(
                b.default, (len(rows), 1))
            full[:, b.outputs] = a
            self.A[idx] = full
        self.YHAT[idx] = yhat
        if self.params.clipped_reference:
            r = Y * b.r_span
            r += b.r_low
            clip(r, b._out_low, b._out_high, out=r)
            r -= b.r_low
            r /= b.r_span
            self.YREF[idx] = r
        else:
            self.YREF[idx] = Y
        lam = self.params.lam
        xb = self.xbar[idx]
        xb *= lam
        xb += (1.0 - lam) * self.PH[idx]
        self.xbar[idx] = xb

    def _actor(self, rows: list[int], rhat: np.ndarray) -> None:
        """FuzzyAHC._lean_actor of the rows ``rows`` (sigma_e > 0) by their ``rhat``."""
        idx = self._idx(rows)
        K, p, q = self.K, self.p, self.q
        params = self.params
        Psub = self.P[idx]
        _pm, ps, cm, cs = _views(Psub, K, p, q)
        z = (self.YHAT[idx] - self.YREF[idx]) / self.SIG[idx][:, None]
        delta = params.actor_trace
        dY = -z if delta > 0.0 else -(rhat[:, None] * z)
        # gradients (FuzzyAHC._lean_gradients), one row per test
        gbuf = np.empty_like(Psub)
        g_pm, g_ps, g_cm, g_cs = _views(gbuf, K, p, q)
        W = self.W[idx]
        G = dY / self.S[idx]
        np.multiply(cs, W[:, :, None] @ G[:, None, :], out=g_cm)
        WGd = W[:, :, None] * G[:, None, :]
        WGd *= cm - self.Y[idx][:, None, :]
        np.add(WGd, 0.0, out=g_cs)
        WGd *= cs
        dL = np.add.reduce(WGd, axis=2)
        coef = dL[:, :, None] * (2.0 / ps)
        if self.min:
            coef = coef * (self.WIN[idx][:, :, None] == self.ar_p)
        Z = self.Z[idx]
        coef *= Z
        np.add(coef, 0.0, out=g_pm)
        coef *= Z
        np.add(coef, 0.0, out=g_ps)
        if delta > 0.0:
            e = self.E[idx]
            e *= delta
            e += (1.0 - delta) * gbuf
            self.E[idx] = e
            g = rhat[:, None] * e
        else:
            g = gbuf
        if params.premise_step == "natural":
            a = K * p
            g_pm, g_ps = g[:, :a], g[:, K * (p + q):K * (2 * p + q)]
            ps2 = ps.reshape(ps.shape[0], -1) * ps.reshape(ps.shape[0], -1)
            g_pm *= ps2
            ps2 *= 0.5
            g_ps *= ps2
        step = self.rate * g
        cap = params.max_step
        if cap < math.inf:
            clip(step, -cap, cap, out=step)
        Psub -= step
        widths = Psub[:, K * (p + q):]
        np.maximum(widths, params.min_sigma, out=widths)
        if params.clipped_reference:
            clip(cm, 0.0, 1.0, out=cm)
        self.P[idx] = Psub

    def _start(self, rows: list[int]) -> None:
        """Reset the robots of ``rows`` for their next trial; the first step's action."""
        seeds = [int(self.env_rng[j].integers(2**31 - 1)) for j in rows]
        obs, _ = self.vec.reset_rows(rows, seeds, [self.options] * len(rows))
        idx = self._idx(rows)
        self.xbar[idx] = 0.0
        self.E[idx] = 0.0
        gf = self.params.greedy_first_trial
        for j in rows:
            self.has_u[j] = False
            self.n[j] = 0
            self.greedy[j] = gf and self.trial[j] == 0
        self.X[idx] = self._stimuli(obs)
        self._forward(rows, None)
        self._act(rows)

    def _finish(self, j: int) -> None:
        b = self.b
        K, p, q = self.K, self.p, self.q
        arrays = [a[0] for a in _views(self.P[j:j + 1], K, p, q)]
        tuned = self.skill.with_arrays(b.to_physical(arrays))
        outcomes = self.outcomes[j]
        self.results[j] = RefineResult(tuned, outcomes[-1] == "success", len(outcomes),
                                       tuple(self.steps[j]), tuple(outcomes),
                                       self.seed_value[j], tuple(float(v) for v in self.v[j]))

    # ------------------------------------------------------------------- loop
    def run(self) -> list[RefineResult]:
        params = self.params
        punish_timeout = params.punish_timeout
        gamma, beta = params.gamma, params.beta
        max_steps = self.max_steps
        to_start = list(range(self.B))
        running: list[int] = []
        while to_start or running:
            if to_start:
                self._start(to_start)
                running = sorted(running + to_start)
                to_start = []
            rows = running
            idx = self._idx(rows)
            obs, _rew, term, trunc, infos = self.vec.step_rows(
                rows, self.A[idx].astype(self.dtype))
            R = len(rows)
            r = np.zeros(R)
            cont, cont_pos = [], []
            dones = []
            for i, j in enumerate(rows):
                self.n[j] += 1
                n = self.n[j]
                terminated, info = term[i], infos[i]
                done = terminated or trunc[i] or (max_steps is not None and n >= max_steps)
                success = bool(info.get("success"))
                timeout = done and not terminated and not success
                failed = not success and (bool(terminated) or (timeout and punish_timeout))
                if failed:
                    r[i] = -1.0
                if not (terminated or success or failed):
                    cont.append(j)
                    cont_pos.append(i)
                elif not done:
                    raise RuntimeError("refine_lockstep: a step reported success without "
                                       "ending its episode")
                dones.append(done)
            p_new = np.zeros(R)
            terms = x_new = None
            if cont:
                cidx = self._idx(cont) if len(cont) < self.B else slice(None)
                x_new = self._stimuli(obs[cont_pos] if len(cont) < R else obs)
                terms = self._terms(x_new)
                _z, W, _w, _s, _y = self._fire(cidx, x_new, False)
                _ph, pred = self._features(cidx, W, terms)
                p_new[cont_pos] = pred
            # the critic: rhat = r + gamma p_new - p_old, v += beta rhat xbar
            rhat = r + gamma * p_new - self.PRED[idx]
            v = self.v[idx]
            v += (beta * rhat)[:, None] * self.xbar[idx]
            self.v[idx] = v
            moving = [i for i, j in enumerate(rows) if self.SIG[j] > 0.0]
            if moving:
                mrows = [rows[i] for i in moving]
                self._actor(mrows, rhat if len(moving) == R else rhat[moving])
            going, go_pos = [], []
            for i, j in enumerate(rows):
                if not dones[i]:
                    going.append(j)
                    go_pos.append(i)
                    continue
                outcome = episode_outcome(bool(term[i]), infos[i])
                self.steps[j].append(self.n[j])
                self.outcomes[j].append(outcome)
                trial = self.trial[j]
                log.debug("refine %s trial %d: %s after %d steps", self.skill.name, trial + 1,
                          outcome, self.n[j])
                if self.callback is not None:
                    self.callback(trial + 1, outcome, self.n[j])
                if outcome == "success" or trial + 1 >= self.max_trials:
                    self._finish(j)
                else:
                    self.trial[j] = trial + 1
                    to_start.append(j)
            running = going
            if going:
                # continuing rows are among cont (not terminated, success or failed)
                pos_in_cont = {j: k for k, j in enumerate(cont)}
                sel = [pos_in_cont[j] for j in going]
                gidx = self._idx(going)
                self.X[gidx] = x_new[sel] if len(sel) < len(cont) else x_new
                t = None if terms is None else (terms[sel] if len(sel) < len(cont) else terms)
                self._forward(going, t)
                self._act(going)
        return self.results  # type: ignore[return-value]
