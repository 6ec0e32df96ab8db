"""Stimulus-response units (SRUs) and skills.

An :class:`SRU` is one fuzzy rule; a :class:`Skill` is a named set of them over declared
stimuli and responses.  A skill compiles its sets once into a
:class:`~rulebase.inference.CompiledSkill`, which computes FALCON's five layers (see
:mod:`rulebase.inference` for the layers and the reading of layer 4).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .errors import UnknownVariableError
from .inference import AND_OPS, OR_OPS, CompiledSkill, SkillArrays
from .sets import Gaussian, Variable
from .types import FloatArray
from .validation import as_matrix
from .wording import format_skill

__all__ = ["AND_OPS", "OR_OPS", "SRU", "Skill", "SkillArrays"]

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]*$")
_CHUNK = 4096  # samples per block in the batch path: keeps (n, K) blocks in cache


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
        Layer 4's OR over SRUs that share a consequent set (see :mod:`rulebase.inference`).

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
    _compiled: CompiledSkill = field(init=False, repr=False, compare=False, hash=False)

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
        object.__setattr__(
            self, "_compiled", CompiledSkill(self.arrays(), self.and_op, self.or_op)
        )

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
        if (
            type(X) is np.ndarray
            and X.ndim == 1
            and X.shape[0] == comp.p
            and X.dtype == np.float64
            and all(map(math.isfinite, X.tolist()))
        ):
            return comp.act_one(X)  # lean path for control loops
        arr, single = as_matrix(X, comp.p, f"Skill {self.name!r} stimuli X")
        if single:
            return comp.act(arr)[0]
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
        return format_skill(self)
