"""FALCON's five-layer inference over a skill's parameter arrays (Lin & Lee).

One SRU is one fuzzy rule; a skill's parameters are the arrays of
:class:`SkillArrays` (each row one SRU).  The layers:

- layer 1 passes the stimuli through;
- layer 2 computes Gaussian memberships ``mu_ki = exp(-((x_i - m_ki) / s_ki) ** 2)``;
- layer 3 fires each SRU with AND, ``min`` (FALCON's, the default) or ``product``;
- layer 4 ORs the SRUs that share an output term (the same consequent set of one
  response): ``sum`` (the default) or ``max``;
- layer 5 defuzzifies by centre of area weighted by the terms' widths,
  ``y_o = sum_l c_ol s_ol g_ol / sum_l s_ol g_ol``.

Two entry points compute them:

- :class:`CompiledSkill`, the arrays of one skill prepared once for fast inference
  (:meth:`rulebase.Skill.act`, :meth:`~rulebase.Skill.firing` use it): outputs and log
  firing strengths, in blocks of samples, for both ORs;
- :func:`forward`, one pass for ``or_op="sum"`` that keeps every activation
  (:class:`Forward`) for the gradients of :mod:`rulebase.network`, on arrays in whatever
  coordinates the caller chooses (the learners use normalised ones).

Notes
-----
Reading of layer 4.  FALCON's down-up OR is the bounded sum ``min(1, sum phi)``.  Once
the SRUs own their sets (after learning, as in the paper's Table I) no two SRUs share a
term, and below saturation the bounded sum is the plain sum; with ``sum`` the skill is
exactly a Takagi-Sugeno weighted average with constant outputs ``c`` and rule weights
``s``, which fuzzylite reproduces.  The saturating branch (one more non-smooth point that
no TSK engine shares) is dropped; ``max`` is offered for the classical fuzzy OR, which
fuzzylite also reproduces by grouping terms with ``Maximum``.

Everything is computed in the log domain: the firing strengths are rescaled by the
largest one before the centre of area, so an input far from every rule gives the output
of the most activated rules instead of ``0/0``.  The standardised distance
``|x - m| / sigma`` is clipped at ``Z_MAX = 1e150`` before it is squared.  With the bounds
of :class:`rulebase.Gaussian` (widths in ``[1e-150, 1e150]``, means in ``[-1e150, 1e150]``)
every intermediate is then finite for every finite input in float64's range, for fewer than
``1e8`` SRUs and stimuli: outputs are never NaN or infinite.  Rules farther than
``Z_MAX`` widths from an input (membership ``exp(-1e300)``, 0 to any float) tie with each
other.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from .types import FloatArray, IntArray
from .validation import as_real_array

__all__ = ["AND_OPS", "OR_OPS", "Z_MAX", "CompiledSkill", "Forward", "SkillArrays", "forward",
           "forward_rows"]

AND_OPS = ("min", "product")
OR_OPS = ("sum", "max")
# (rows x SRUs) per block inside CompiledSkill.act: each (rows, K) temporary stays under glibc's
# 128 KiB mmap threshold, so it comes from the heap; bigger ones are fresh mmap pages on every
# call, and their page faults made the 128-SRU batch 2-3x slower
_BLOCK_CELLS = 16000
#: ``|x - m| / sigma`` is clipped here before squaring: ``exp(-1e300)`` is 0 to any float, and
#: the square stays finite even summed over many stimuli, so any finite input has a finite output
Z_MAX = 1e150
# samples x SRUs from which forward computes min AND one stimulus at a time, and the
# elements of z per block there (2 MiB of float64 temporaries)
_BY_STIMULUS = 256
_BY_STIMULUS_CELLS = 262144


class SkillArrays(NamedTuple):
    """A skill's parameters as arrays (each row one SRU), in physical units.

    Attributes
    ----------
    premise_mean, premise_sigma : ndarray of shape (n_srus, n_stimuli)
    consequent_mean, consequent_sigma : ndarray of shape (n_srus, n_responses)
    """

    premise_mean: FloatArray
    premise_sigma: FloatArray
    consequent_mean: FloatArray
    consequent_sigma: FloatArray


class CompiledSkill:
    """A skill's arrays prepared once for fast inference.

    Parameters
    ----------
    arrays : SkillArrays
        ``premise_mean``/``premise_sigma`` of shape (K, p), ``consequent_mean``/
        ``consequent_sigma`` of shape (K, q); widths > 0.
    and_op : {"min", "product"}
        Layer 3's AND.
    or_op : {"sum", "max"}
        Layer 4's OR over SRUs that share a consequent set.

    Notes
    -----
    Inputs are not checked here: :class:`rulebase.Skill` checks them at its boundary and
    passes C-contiguous float64 arrays of shape ``(n, p)`` (``(p,)`` to :meth:`act_one`).
    """

    __slots__ = (
        "and_min",
        "c",
        "cs",
        "cs_s",
        "groups",
        "inv",
        "inv2",
        "mean",
        "mean_inv2",
        "p",
        "q",
        "quad",
        "s",
        "x_limit",
    )

    def __init__(self, arrays: SkillArrays, and_op: str = "min", or_op: str = "sum") -> None:
        if and_op not in AND_OPS:
            raise ValueError(f"and_op: expected one of {AND_OPS}, but got {and_op!r}")
        if or_op not in OR_OPS:
            raise ValueError(f"or_op: expected one of {OR_OPS}, but got {or_op!r}")
        a = SkillArrays(*arrays)
        self.p = a.premise_mean.shape[1]
        self.q = a.consequent_mean.shape[1]
        self.mean = a.premise_mean
        self.inv = 1.0 / a.premise_sigma
        with np.errstate(over="ignore"):
            inv2 = self.inv**2
            self.inv2 = np.ascontiguousarray(inv2.T)  # (p, K)
            self.mean_inv2 = np.ascontiguousarray((2.0 * a.premise_mean * inv2).T)
            self.quad = (a.premise_mean**2 * inv2).sum(axis=1)  # (K,)
            # the expanded quadratic form loses about eps * (x^2 + m^2) / sigma^2 to
            # cancellation: use it only where that stays below ~1e-10 (see log_firing)
            # x^2 * max(1/sigma^2) + max(m^2/sigma^2) < 1e6  <=>  |x| < x_limit
            spare = max(1e6 - float((a.premise_mean**2 * inv2).max()), 0.0)
            self.x_limit = math.sqrt(spare / float(inv2.max())) if math.isfinite(spare) else 0.0
        self.c = a.consequent_mean
        self.s = a.consequent_sigma
        self.cs = np.ascontiguousarray(a.consequent_mean * a.consequent_sigma)
        self.cs_s = np.ascontiguousarray(np.hstack([self.cs, self.s]))  # one mat-vec, (K, 2q)
        self.and_min = and_op == "min"
        self.groups: list[tuple[Any, Any, Any, Any]] | None = None
        if or_op == "max":
            # per response: order of SRUs by term, the start of each term's run, the
            # terms' c*s and s.
            self.groups = []
            for o in range(self.q):
                keys = list(
                    zip(a.consequent_mean[:, o].tolist(), a.consequent_sigma[:, o].tolist(),
                        strict=True)
                )
                uniq = sorted(set(keys))
                index = {k: j for j, k in enumerate(uniq)}
                term = np.array([index[k] for k in keys])
                order = np.argsort(term, kind="stable")
                starts = np.searchsorted(term[order], np.arange(len(uniq)))
                cu = np.array([k[0] for k in uniq])
                su = np.array([k[1] for k in uniq])
                self.groups.append((order, starts, cu * su, su))

    @property
    def n_srus(self) -> int:
        """Number of SRUs, ``K``."""
        return int(self.mean.shape[0])

    def log_firing(self, X: FloatArray) -> FloatArray:
        """Layer 3 in the log domain, ``log phi`` of shape ``(n, K)`` for ``X`` ``(n, p)``."""
        if self.and_min:
            acc = np.zeros((X.shape[0], self.mean.shape[0]))
            with np.errstate(over="ignore"):
                for i in range(self.p):
                    z = np.subtract.outer(X[:, i], self.mean[:, i])
                    z *= self.inv[:, i]
                    np.abs(z, out=z)
                    np.maximum(acc, z, out=acc)
            np.minimum(acc, Z_MAX, out=acc)  # keep z^2 finite for any finite input
            acc *= acc
            np.negative(acc, out=acc)
            return acc
        if not self._quadratic_ok(X):  # large inputs or narrow sets: no expansion
            acc = np.zeros((X.shape[0], self.mean.shape[0]))
            with np.errstate(over="ignore"):
                for i in range(self.p):
                    z = np.abs(np.subtract.outer(X[:, i], self.mean[:, i]))
                    z *= self.inv[:, i]
                    np.minimum(z, Z_MAX, out=z)
                    z *= z
                    acc += z
            np.negative(acc, out=acc)
            return acc
        # product: -sum_i ((x_i - m_ki) / s_ki)^2 expanded into two matrix products
        L = (X * X) @ self.inv2
        L -= X @ self.mean_inv2
        L += self.quad
        np.negative(L, out=L)
        np.minimum(L, 0.0, out=L)  # rounding of the expansion can leave +1e-13
        return L

    def _quadratic_ok(self, X: FloatArray) -> bool:
        return not X.size or float(np.abs(X).max()) < self.x_limit

    def defuzzify(self, W: FloatArray) -> FloatArray:
        """Layers 4-5 from rescaled firing strengths ``W`` ``(n, K)``: outputs ``(n, q)``."""
        if self.groups is None:
            v = W @ self.cs_s  # numerator and denominator in one pass over W
            return v[:, : self.q] / v[:, self.q :]
        out = np.empty((W.shape[0], self.q))
        for o, (order, starts, cs, s) in enumerate(self.groups):
            g = np.maximum.reduceat(W[:, order], starts, axis=1)
            out[:, o] = (g @ cs) / (g @ s)
        return out

    def act(self, X: FloatArray) -> FloatArray:
        """Outputs ``(n, q)`` for stimuli ``X`` ``(n, p)``, finite for every finite input."""
        # rows per block so that a block's (rows, K) arrays stay small (see _BLOCK_CELLS):
        # with 128 SRUs this is 2-4x faster than one pass over 4096 rows
        rows = max(64, _BLOCK_CELLS // self.mean.shape[0])
        if X.shape[0] <= rows:
            return self._act_block(X)
        out = np.empty((X.shape[0], self.q))
        for i in range(0, X.shape[0], rows):
            out[i : i + rows] = self._act_block(X[i : i + rows])
        return out

    def _act_block(self, X: FloatArray) -> FloatArray:
        L = self.log_firing(X)
        L -= L.max(axis=1, keepdims=True)
        np.exp(L, out=L)
        return self.defuzzify(L)

    def act_one(self, x: FloatArray) -> FloatArray:
        """Outputs ``(q,)`` for one sample ``x`` ``(p,)``: the lean path for control loops.

        The same as ``act(x[None])[0]`` to rounding, distances clipped as there.
        """
        with np.errstate(over="ignore"):  # |x - m| / sigma > 1e308 is inf, clipped below
            return self._act_one(x)

    def _act_one(self, x: FloatArray) -> FloatArray:
        if self.and_min:
            z = x - self.mean
            z *= self.inv
            np.abs(z, out=z)
            L = z.max(axis=1)
            np.minimum(L, Z_MAX, out=L)
            L *= L
            L = L.min() - L
        else:
            z = x - self.mean
            z *= self.inv
            np.abs(z, out=z)
            np.minimum(z, Z_MAX, out=z)
            z *= z
            L = z.sum(axis=1)
            L = L.min() - L
        np.exp(L, out=L)
        if self.groups is None:
            v = L @ self.cs_s
            return v[: self.q] / v[self.q :]
        return self.defuzzify(L.reshape(1, -1))[0]


class Forward(NamedTuple):
    """Activations of one forward pass over ``n`` samples and ``K`` SRUs.

    Attributes
    ----------
    z : ndarray of shape (n, K, p)
        Standardised distances ``(x - m) / sigma``, clipped to ``[-Z_MAX, Z_MAX]``.
    log_firing : ndarray of shape (n, K)
        ``L = log phi`` (layer 3).
    weights : ndarray of shape (n, K)
        ``exp(L - max L)`` per sample.
    winner_stimulus : ndarray of shape (n, K) or None
        For min AND, the stimulus attaining each SRU's minimum membership.
    S : ndarray of shape (n, q)
        Denominators ``sum_k s_ko w_k``.
    y : ndarray of shape (n, q)
        Outputs (layer 5).
    """

    z: FloatArray
    log_firing: FloatArray
    weights: FloatArray
    winner_stimulus: IntArray | None
    S: FloatArray
    y: FloatArray


def forward(arrays: SkillArrays, X: Any, and_op: str = "min", *,
            activations: bool = True) -> Forward:
    """Forward pass of the five-layer network with ``or_op="sum"``, keeping its activations.

    Parameters
    ----------
    arrays : SkillArrays
        ``premise_mean``/``premise_sigma`` of shape (K, p), ``consequent_mean``/
        ``consequent_sigma`` of shape (K, q).
    X : ndarray of shape (n, p)
    and_op : {"min", "product"}
    activations : bool
        False: for larger min-AND inputs (one stimulus at a time), ``z`` and the winners
        are not kept (None), for a caller that needs the outputs alone (the same values).

    Returns
    -------
    Forward
    """
    if and_op not in AND_OPS:
        raise ValueError(f"and_op: expected one of {AND_OPS}, but got {and_op!r}")
    pm, ps, cm, cs = arrays
    X = as_real_array(X, "forward X")
    if and_op == "min" and X.ndim == 2 and np.ndim(pm) == 2 and np.ndim(ps) == 2 \
            and X.size * np.shape(pm)[0] >= _BY_STIMULUS and X.shape[1] == np.shape(pm)[1] > 0:
        z, L, win = _min_by_stimulus(X, np.asarray(pm), np.asarray(ps), activations)
    else:
        with np.errstate(over="ignore"):
            z, L, win = _firing(X, pm, ps, and_op)
    return _outputs(z, L, win, cm, cs)


def _firing(X: FloatArray, pm: Any, ps: Any, and_op: str
            ) -> tuple[FloatArray, FloatArray, IntArray | None]:
    """:func:`forward`'s ``z``, ``L`` and winners on ``(n, K, p)`` arrays (its general
    path; :func:`_min_by_stimulus` gives the same values for large min-AND inputs)."""
    z = (X[:, None, :] - pm[None, :, :]) / ps[None, :, :]
    # clipped to [-Z_MAX, Z_MAX] (as np.clip, NaN kept): z^2 is finite for finite input
    np.minimum(np.maximum(z, -Z_MAX, out=z), Z_MAX, out=z)
    z2 = z * z
    if and_op == "min":
        win = np.argmax(z2, axis=2)
        L = -np.maximum.reduce(z2, axis=2)  # the value at win (NaN where a NaN won)
    else:
        win = None
        L = -z2.sum(axis=2)
    return z, L, win


def _outputs(z: Any, L: FloatArray, win: Any, cm: Any, cs: Any,
             outputs: bool = True) -> Forward:
    """The normalised firing ``W`` and, with ``outputs``, ``S`` and ``y`` from ``L``."""
    W = np.exp(L - L.max(axis=1, keepdims=True))
    if not outputs:
        return Forward(z, L, W, win, None, None)  # type: ignore[arg-type]
    S = W @ cs
    y = (W @ (cm * cs)) / S
    return Forward(z, L, W, win, S, y)


def forward_rows(arrays: SkillArrays, X: FloatArray, and_op: str = "min",
                 outputs: bool = True) -> Forward:
    """:func:`forward` without its checks, for callers that run it on every control step.

    ``X`` must be a float64 array of shape (n, p) and ``arrays`` float64 arrays of the
    shapes :func:`forward` takes, with ``and_op`` one of :data:`AND_OPS`; the values are
    those of :func:`forward` (the same operations on the same operands), except that an
    overflow of ``(x - m) / sigma`` (clipped to ``Z_MAX`` all the same) is not silenced.
    With ``outputs=False`` only the firing is computed (``S`` and ``y`` are None), for a
    caller that needs the weights alone.
    """
    pm, ps, cm, cs = arrays
    if and_op == "min" and X.size * pm.shape[0] >= _BY_STIMULUS:
        return forward(arrays, X, and_op)
    return _outputs(*_firing(X, pm, ps, and_op), cm, cs, outputs)


def _min_by_stimulus(X: FloatArray, pm: FloatArray, ps: FloatArray, keep: bool = True
                     ) -> tuple[FloatArray, FloatArray, IntArray]:
    """:func:`forward`'s ``z``, ``L`` and winners for min AND, computed one stimulus at a
    time on ``(rows, K)`` arrays (numpy's loops over the short stimulus axis are slow), over
    blocks of rows whose temporaries stay in cache.  Every value is the same operation on
    the same operands as in :func:`forward`'s general path, so the results are equal.
    ``keep=False``: ``L`` alone (``z`` and the winners None)."""
    n, p = X.shape
    K = pm.shape[0]
    dtype = np.result_type(X, pm, ps)
    z = np.empty((n, K, p), dtype=dtype) if keep else None
    top = np.empty((n, K), dtype=dtype)
    win = np.zeros((n, K), dtype=np.intp) if keep else None
    rows = max(1, _BY_STIMULUS_CELLS // (K * p))
    zt = np.empty((p, min(rows, n), K), dtype=dtype)
    z2 = np.empty_like(zt)
    pmt, pst = pm.T, ps.T
    for a in range(0, n, rows):
        b = min(n, a + rows)
        zb, z2b, tb = zt[:, :b - a], z2[:, :b - a], top[a:b]
        with np.errstate(over="ignore"):
            for i in range(p):
                np.subtract(X[a:b, i, None], pmt[i], out=zb[i])
                np.divide(zb[i], pst[i], out=zb[i])
        # clipped to [-Z_MAX, Z_MAX] (as np.clip, NaN kept): z^2 is finite for finite input
        np.minimum(np.maximum(zb, -Z_MAX, out=zb), Z_MAX, out=zb)
        np.multiply(zb, zb, out=z2b)
        np.copyto(tb, z2b[0])
        if keep:
            wb = win[a:b]
            for i in range(1, p):
                np.copyto(wb, i, where=z2b[i] > tb)  # strictly: the first of equal largest wins
                np.maximum(tb, z2b[i], out=tb)
        else:
            for i in range(1, p):
                np.maximum(tb, z2b[i], out=tb)
        if np.isnan(tb).any():  # argmax's NaN: the first NaN wins
            wb = np.argmax(z2b, axis=0)
            if keep:
                win[a:b] = wb
            tb[...] = np.take_along_axis(z2b, wb[None], axis=0)[0]
        if keep:
            z[a:b] = zb.transpose(1, 2, 0)
    return z, np.negative(top, out=top), (win if keep else None)
