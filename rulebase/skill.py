"""Stimulus-response units (SRUs) and skills, with FALCON's five-layer inference.

Inference (Lin & Lee's FALCON, one SRU = one fuzzy rule):

- layer 1 passes the stimuli through;
- layer 2 computes Gaussian memberships ``mu_ki = exp(-((x_i - m_ki) / s_ki) ** 2)``;
- layer 3 fires each SRU with AND, ``min`` (FALCON's, the default) or ``product``;
- layer 4 ORs the SRUs that share an output term (the same consequent set of one
  response): ``sum`` (the default) or ``max``;
- layer 5 defuzzifies by centre of area weighted by the terms' widths,
  ``y_o = sum_l c_ol s_ol g_ol / sum_l s_ol g_ol``.

Reading of layer 4.  FALCON's down-up OR is the bounded sum ``min(1, sum phi)``.  Once
the SRUs own their sets (after learning, as in the paper's Table I) no two SRUs share a
term, and below saturation the bounded sum is the plain sum; with ``sum`` the skill is
exactly a Takagi-Sugeno weighted average with constant outputs ``c`` and rule weights
``s``, which fuzzylite reproduces.  The saturating branch (one more non-smooth point that
no TSK engine shares) is dropped; ``max`` is offered for the classical fuzzy OR, which
fuzzylite also reproduces by grouping terms with ``Maximum``.

Everything is computed in the log domain: the firing strengths are rescaled by the
largest one before the centre of area, so an input far from every rule gives the output
of the most activated rules instead of ``0/0``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np

from ._validation import as_matrix
from .errors import UnknownVariableError
from .sets import Gaussian, Variable
from .types import FloatArray

__all__ = ["AND_OPS", "OR_OPS", "SRU", "Skill", "SkillArrays"]

AND_OPS = ("min", "product")
OR_OPS = ("sum", "max")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")
_CHUNK = 4096  # samples per block in the batch path: keeps (n, K) blocks in cache
# (rows x SRUs) per block inside _Compiled.act: each (rows, K) temporary stays under glibc's
# 128 KiB mmap threshold, so it comes from the heap; bigger ones are fresh mmap pages on every
# call, and their page faults made the 128-SRU batch 2-3x slower
_BLOCK_CELLS = 16000
# |x - m| / sigma is clipped here before squaring: exp(-1e300) is 0 to any float, and the
# square stays finite even summed over many stimuli, so any finite input has a finite output
_Z_MAX = 1e150


def _check_name(name: Any, what: str) -> str:
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(
            f"{what}: expected a name of letters, digits, '_', '-' or '.', "
            f"starting with a letter or '_', but got {name!r}"
        )
    return name


def _gaussians(sets: Any, what: str) -> tuple[Gaussian, ...]:
    try:
        out = tuple(sets)
    except TypeError:
        raise TypeError(f"{what}: expected a sequence of Gaussian, but got {sets!r}") from None
    for g in out:
        if not isinstance(g, Gaussian):
            raise TypeError(f"{what}: expected Gaussian sets, but got {g!r}")
    return out


@dataclass(frozen=True, slots=True)
class SRU:
    """A stimulus-response unit: one fuzzy rule ``IF x_1 is A_1 AND ... THEN y_1 is B_1 ...``.

    Parameters
    ----------
    premise : tuple of Gaussian
        One set per stimulus, in the skill's stimulus order.
    consequent : tuple of Gaussian
        One set per response, in the skill's response order.
    name : str
        Unique within its skill.

    Examples
    --------
    >>> SRU((Gaussian(0.5, 0.2),), (Gaussian(1.0, 0.1),), "r1")
    SRU(premise=(Gaussian(0.5, 0.2),), consequent=(Gaussian(1.0, 0.1),), name='r1')
    """

    premise: tuple[Gaussian, ...]
    consequent: tuple[Gaussian, ...]
    name: str = "sru"

    def __post_init__(self) -> None:
        object.__setattr__(self, "premise", _gaussians(self.premise, "SRU premise"))
        object.__setattr__(self, "consequent", _gaussians(self.consequent, "SRU consequent"))
        _check_name(self.name, "SRU name")
        if not self.premise:
            raise ValueError(f"SRU {self.name!r}: expected at least one premise set, but got none")
        if not self.consequent:
            raise ValueError(
                f"SRU {self.name!r}: expected at least one consequent set, but got none"
            )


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


class _Compiled:
    """Arrays derived once from a skill for fast inference (never exposed)."""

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

    def __init__(self, skill: Skill) -> None:
        a = skill.arrays()
        self.p = len(skill.stimuli)
        self.q = len(skill.responses)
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
        self.and_min = skill.and_op == "min"
        self.groups: list[tuple[Any, Any, Any, Any]] | None = None
        if skill.or_op == "max":
            # per response: order of SRUs by term, the start of each term's run, the
            # terms' c*s and s.
            self.groups = []
            for o in range(self.q):
                keys = [(sru.consequent[o].mean, sru.consequent[o].sigma) for sru in skill.srus]
                uniq = sorted(set(keys))
                index = {k: j for j, k in enumerate(uniq)}
                term = np.array([index[k] for k in keys])
                order = np.argsort(term, kind="stable")
                starts = np.searchsorted(term[order], np.arange(len(uniq)))
                cu = np.array([k[0] for k in uniq])
                su = np.array([k[1] for k in uniq])
                self.groups.append((order, starts, cu * su, su))

    def log_firing(self, X: FloatArray) -> FloatArray:
        """Layer 3 in the log domain, ``(n, K)``."""
        if self.and_min:
            acc = np.zeros((X.shape[0], self.mean.shape[0]))
            with np.errstate(over="ignore"):
                for i in range(self.p):
                    z = np.subtract.outer(X[:, i], self.mean[:, i])
                    z *= self.inv[:, i]
                    np.abs(z, out=z)
                    np.maximum(acc, z, out=acc)
            np.minimum(acc, _Z_MAX, out=acc)  # keep z^2 finite for any finite input
            acc *= acc
            np.negative(acc, out=acc)
            return acc
        if not self._quadratic_ok(X):  # large inputs or narrow sets: no expansion
            acc = np.zeros((X.shape[0], self.mean.shape[0]))
            with np.errstate(over="ignore"):
                for i in range(self.p):
                    z = np.abs(np.subtract.outer(X[:, i], self.mean[:, i]))
                    z *= self.inv[:, i]
                    np.minimum(z, _Z_MAX, out=z)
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
        """Layers 4-5 from rescaled firing strengths ``W`` (n, K)."""
        if self.groups is None:
            v = W @ self.cs_s  # numerator and denominator in one pass over W
            return v[:, : self.q] / v[:, self.q :]
        out = np.empty((W.shape[0], self.q))
        for o, (order, starts, cs, s) in enumerate(self.groups):
            g = np.maximum.reduceat(W[:, order], starts, axis=1)
            out[:, o] = (g @ cs) / (g @ s)
        return out

    def act(self, X: FloatArray) -> FloatArray:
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
        # an overflow here (|x - m| / sigma > 1e154) gives a non-finite output, which
        # Skill.act sends through the clipped batch path: no warning for it
        with np.errstate(over="ignore", invalid="ignore"):
            return self._act_one(x)

    def _act_one(self, x: FloatArray) -> FloatArray:
        if self.and_min:
            z = x - self.mean
            z *= self.inv
            np.abs(z, out=z)
            L = z.max(axis=1)
            L *= L
            L = L.min() - L
        else:
            z = x - self.mean
            z *= self.inv
            z *= z
            L = z.sum(axis=1)
            L = L.min() - L
        np.exp(L, out=L)
        if self.groups is None:
            v = L @ self.cs_s
            return v[: self.q] / v[self.q :]
        return self.defuzzify(L.reshape(1, -1))[0]


@dataclass(frozen=True, slots=True)
class Skill:
    """A skill: a named set of SRUs over declared stimuli and responses.

    Parameters
    ----------
    name : str
        The skill's name.
    stimuli : tuple of Variable
        The inputs, in column order of ``X``.
    responses : tuple of Variable
        The outputs, in column order of ``act(X)``.
    srus : tuple of SRU
        At least one; names unique; each with one premise set per stimulus and one
        consequent set per response.
    and_op : {"min", "product"}
        Layer 3's AND.
    or_op : {"sum", "max"}
        Layer 4's OR over SRUs that share a consequent set (see the module docstring).

    Examples
    --------
    >>> x = Variable("x", 0.0, 1.0)
    >>> y = Variable("y", -1.0, 1.0)
    >>> sk = Skill("demo", (x,), (y,), (
    ...     SRU((Gaussian(0.0, 0.3),), (Gaussian(-1.0, 0.2),), "low"),
    ...     SRU((Gaussian(1.0, 0.3),), (Gaussian(1.0, 0.2),), "high")))
    >>> float(sk.act([0.5])[0])
    0.0
    >>> sk.act([[0.0], [1.0]]).shape
    (2, 1)
    """

    name: str
    stimuli: tuple[Variable, ...]
    responses: tuple[Variable, ...]
    srus: tuple[SRU, ...]
    and_op: str = "min"
    or_op: str = "sum"
    _compiled: _Compiled = field(init=False, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        _check_name(self.name, "Skill name")
        for what in ("stimuli", "responses"):
            vs = tuple(getattr(self, what))
            if not vs:
                raise ValueError(
                    f"Skill {self.name!r}: expected at least one of {what}, but got none"
                )
            for v in vs:
                if not isinstance(v, Variable):
                    raise TypeError(f"Skill {self.name!r} {what}: expected Variable, but got {v!r}")
            object.__setattr__(self, what, vs)
        names = [v.name for v in self.stimuli + self.responses]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(
                f"Skill {self.name!r}: expected unique variable names, but {dup} repeat"
            )
        srus = tuple(self.srus)
        if not srus:
            raise ValueError(f"Skill {self.name!r}: expected at least one SRU, but got none")
        seen: set[str] = set()
        for sru in srus:
            if not isinstance(sru, SRU):
                raise TypeError(f"Skill {self.name!r}: expected SRU objects, but got {sru!r}")
            if sru.name in seen:
                raise ValueError(
                    f"Skill {self.name!r}: expected unique SRU names, but {sru.name!r} repeats"
                )
            seen.add(sru.name)
            if len(sru.premise) != len(self.stimuli):
                raise ValueError(
                    f"SRU {sru.name!r}: expected {len(self.stimuli)} premise sets "
                    f"(one per stimulus), but got {len(sru.premise)}"
                )
            if len(sru.consequent) != len(self.responses):
                raise ValueError(
                    f"SRU {sru.name!r}: expected {len(self.responses)} consequent sets (one per "
                    f"response), but got {len(sru.consequent)}"
                )
        object.__setattr__(self, "srus", srus)
        if self.and_op not in AND_OPS:
            raise ValueError(f"Skill and_op: expected one of {AND_OPS}, but got {self.and_op!r}")
        if self.or_op not in OR_OPS:
            raise ValueError(f"Skill or_op: expected one of {OR_OPS}, but got {self.or_op!r}")
        object.__setattr__(self, "_compiled", _Compiled(self))

    # ------------------------------------------------------------------ access
    @property
    def n_srus(self) -> int:
        """Number of SRUs."""
        return len(self.srus)

    @property
    def stimulus_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.stimuli)

    @property
    def response_names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.responses)

    def variable(self, name: str) -> Variable:
        """The stimulus or response called ``name``."""
        for v in self.stimuli + self.responses:
            if v.name == name:
                return v
        raise UnknownVariableError(
            f"Skill {self.name!r}: expected one of the variables "
            f"{list(self.stimulus_names + self.response_names)}, but got {name!r}"
        )

    def sru(self, name: str) -> SRU:
        """The SRU called ``name``."""
        for s in self.srus:
            if s.name == name:
                return s
        raise KeyError(
            f"Skill {self.name!r} has no SRU {name!r}; it has {[s.name for s in self.srus]}"
        )

    def arrays(self) -> SkillArrays:
        """The parameters as ``(n_srus, n_stimuli)`` and ``(n_srus, n_responses)`` arrays."""
        pm = np.array([[g.mean for g in s.premise] for s in self.srus], dtype=np.float64)
        ps = np.array([[g.sigma for g in s.premise] for s in self.srus], dtype=np.float64)
        cm = np.array([[g.mean for g in s.consequent] for s in self.srus], dtype=np.float64)
        cs = np.array([[g.sigma for g in s.consequent] for s in self.srus], dtype=np.float64)
        return SkillArrays(pm, ps, cm, cs)

    def with_arrays(self, arrays: SkillArrays | tuple[Any, Any, Any, Any], **changes: Any) -> Skill:
        """A new skill with the same structure and the given parameter arrays.

        ``changes`` are passed on to :func:`dataclasses.replace` (e.g. ``name=``).
        """
        pm, ps, cm, cs = (np.asarray(a, dtype=np.float64) for a in arrays)
        k, p, q = self.n_srus, len(self.stimuli), len(self.responses)
        for a, shape, what in (
            (pm, (k, p), "premise_mean"),
            (ps, (k, p), "premise_sigma"),
            (cm, (k, q), "consequent_mean"),
            (cs, (k, q), "consequent_sigma"),
        ):
            if a.shape != shape:
                raise ValueError(f"with_arrays {what}: expected shape {shape}, but got {a.shape}")
        srus = tuple(
            SRU(
                tuple(Gaussian(float(m), float(s)) for m, s in zip(pm[i], ps[i], strict=True)),
                tuple(Gaussian(float(m), float(s)) for m, s in zip(cm[i], cs[i], strict=True)),
                sru.name,
            )
            for i, sru in enumerate(self.srus)
        )
        return replace(self, srus=srus, **changes)

    # --------------------------------------------------------------- inference
    def act(self, X: Any) -> FloatArray:
        """The skill's responses to stimuli ``X``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_stimuli) or (n_stimuli,)
            Finite stimuli in physical units.

        Returns
        -------
        ndarray of shape (n_samples, n_responses) or (n_responses,)
        """
        comp = self._compiled
        if type(X) is np.ndarray and X.ndim == 1 and X.shape[0] == comp.p and X.dtype == np.float64:
            y = comp.act_one(X)  # lean path for control loops
            if math.isfinite(y.sum()):
                return y
        arr, single = as_matrix(X, comp.p, f"Skill {self.name!r} stimuli X")
        if single:
            return comp.act(arr)[0]  # the clipped batch path: finite for any finite input
        if arr.shape[0] <= _CHUNK:
            return comp.act(arr)
        return np.concatenate(
            [comp.act(arr[i : i + _CHUNK]) for i in range(0, arr.shape[0], _CHUNK)]
        )

    __call__ = act

    def log_firing(self, X: Any) -> FloatArray:
        """Layer 3 in the log domain: ``log phi``, shape (n_samples, n_srus) or (n_srus,)."""
        arr, single = as_matrix(X, self._compiled.p, f"Skill {self.name!r} stimuli X")
        L = self._compiled.log_firing(arr)
        return L[0] if single else L

    def firing(self, X: Any) -> FloatArray:
        """Firing strengths of the SRUs (layer 3), shape (n_samples, n_srus) or (n_srus,)."""
        return np.exp(self.log_firing(X))

    def winner(self, X: Any) -> Any:
        """Index of the most activated SRU for each sample (ties: the first)."""
        return np.argmax(self.log_firing(X), axis=-1)

    # ------------------------------------------------------------------ text
    def __str__(self) -> str:
        from .text import format_skill

        return format_skill(self)
