"""Learning a skill from demonstrations: FALCON's hybrid learning (Lin & Lee).

:class:`SkillLearner` is a scikit-learn-style estimator.  ``fit(X, Y)`` runs the two
phases of FALCON's hybrid learning on the demonstrations and leaves a
:class:`~rulebase.Skill` in ``skill_``, in physical units, each SRU owning its sets (as in
the paper's Table I).  Everything internal works in normalised coordinates
``(x - low) / (high - low)`` over the training data's range (falcon.md 5.4; a task's
declared ranges can be much wider than its demonstrations, which would make every width
tiny and the learning rates meaningless), converted once on the way in and once on the
way out.

Phase 1, structure (self-organised):

1. *Centres* of the terms by 1-D Kohonen learning on every stimulus and response: the
   centres start evenly over the data's ``[min, max]``, and for each presented sample the
   nearest centre moves towards it by ``alpha``, which falls linearly from 0.5 to 0.01.
2. *Widths* from the first-nearest-neighbour heuristic ``sigma = |m - m_nn| / r`` with the
   overlap ``r``.
3. *Consequent links* by competitive (instar) learning over the full premise grid
   (``n_stimulus_terms ** n_stimuli`` candidate rules, every one linked to every output
   term): ``w_kl <- w_kl + eta nu_l (phi_k - w_kl)``, with ``nu_l`` the target's
   membership in output term ``l``.  The sequential rule is evaluated in closed form for a
   whole pass (one matrix product), not sample by sample.
4. *Rule elimination*: each rule keeps its strongest link per response; rules fired at
   ``support_level`` or more by fewer than ``min_support`` samples are dropped (no data
   support).
5. *Rule combination* (optional): rules with equal consequents that agree on every
   stimulus but one and together cover that stimulus's whole term set become one rule whose
   set on that stimulus covers the data's range (mean 0.5, width 1, normalised).

Phase 2, parameters (supervised): gradient descent on the squared error through the five
layers to every premise and consequent mean and width (:func:`rulebase.network.gradients`),
first on the *shared* term parameters (a term's gradient is the sum over the rules that use
it), then for ``private_epochs`` with per-SRU private copies.  ``method="lbfgs"`` runs
scipy's L-BFGS-B over the same analytic gradient (widths as ``log sigma``, bounded below).
"""

from __future__ import annotations

import inspect
import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .constraints import Interval, check
from .errors import NotFittedError
from .inference import AND_OPS, SkillArrays, forward
from .network import gradients
from .sets import MEAN_MAX, SIGMA_MAX, SIGMA_MIN, Gaussian, Variable
from .skill import SRU, Skill
from .types import FloatArray, IntArray

__all__ = ["DATA_MAX", "DATA_MIN_SPAN", "METHODS", "SkillLearner"]

logger = logging.getLogger(__name__)

METHODS = ("backprop", "lbfgs")
_MAX_CANDIDATES = 200_000
_POSITIVE = Interval(float, 0, None, closed="neither", text="a finite number > 0")
_GRID_BLOCK = 2_000_000  # entries of the (samples, candidate rules) block in phase 1
#: Largest ``|value|`` of a demonstration.  With it, a column's span is at most 2e100, the
#: ranges of variables named by ``fit`` stay within ``[-3e100, 3e100]``, and learned sets map
#: back into ``Gaussian``'s bounds ([-1e150, 1e150]) unless a normalised mean leaves
#: ``[-4e49, 4e49]``.
DATA_MAX = 1e100
#: Smallest span of a column that is not constant: a width of ``sigma_floor`` (the default
#: 1e-3, normalised) is then at least ``1e-3 * 1e-100``, above ``Gaussian``'s 1e-150.
DATA_MIN_SPAN = 1e-100


# --------------------------------------------------------------------------- helpers
def _as_data(A: Any, what: str) -> FloatArray:
    """``A`` as a finite float64 2-D array (a 1-D ``Y`` is one response) within the bounds.

    Raises ``TypeError`` for complex values and ``ValueError`` for values that are not
    numbers, NaN or infinite, beyond ``[-DATA_MAX, DATA_MAX]``, or a column whose values
    span less than ``DATA_MIN_SPAN`` without being constant.
    """
    try:
        raw = np.asarray(A)
        if raw.dtype.kind == "c":
            raise TypeError(f"{what}: expected real numbers, but got complex values "
                            f"({raw.dtype})")
        arr = np.asarray(raw, dtype=np.float64)
    except ValueError as exc:
        raise ValueError(f"{what}: expected an array of real numbers, but got "
                         f"{type(A).__name__} ({exc})") from None
    if arr.ndim == 1 and what == "Y":
        arr = arr.reshape(-1, 1)
    if arr.ndim != 2 or arr.shape[0] == 0 or arr.shape[1] == 0:
        cols = "n_stimuli" if what == "X" else "n_responses"
        raise ValueError(f"{what}: expected a 2-D array of shape (n_samples, {cols}), "
                         f"but got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        rows = np.flatnonzero(bad.any(axis=1))
        r, c = np.argwhere(bad)[0]
        raise ValueError(f"{what}: expected finite values, but got {float(arr[r, c])!r} at "
                         f"row {r}, column {c} ({rows.size} row(s) with NaN or infinity, "
                         f"first rows {rows[:5].tolist()})")
    big = np.abs(arr) > DATA_MAX
    if big.any():
        r, c = np.argwhere(big)[0]
        raise ValueError(f"{what} column {c}: expected values in [-1e100, 1e100] (rescale the "
                         f"column), but got {float(arr[r, c])!r} at row {r}")
    span = arr.max(axis=0) - arr.min(axis=0)
    narrow = np.flatnonzero((span > 0) & (span < DATA_MIN_SPAN))
    if narrow.size:
        c = int(narrow[0])
        raise ValueError(f"{what} column {c}: expected values that span at least 1e-100 "
                         f"(rescale the column), but got a span of {float(span[c])!r}")
    return np.ascontiguousarray(arr)


def _variables(spec: Any, data: FloatArray, what: str, margin: float) -> tuple[Variable, ...]:
    """Variables for the columns of ``data``: given, named, or ``x0, x1, ...``."""
    n_cols = data.shape[1]
    lo, hi = data.min(axis=0), data.max(axis=0)
    const = np.flatnonzero(hi <= lo)
    if spec is None:
        prefix = "x" if what == "stimuli" else "y"
        spec = [f"{prefix}{j}" for j in range(n_cols)]
    elif isinstance(spec, (str, Variable)):
        spec = [spec]
    spec = list(spec)
    if len(spec) != n_cols:
        raise ValueError(f"{what}: expected {n_cols} names or Variables (one per column), "
                         f"but got {len(spec)}: {[getattr(s, 'name', s) for s in spec]}")
    out = []
    for j, s in enumerate(spec):
        if isinstance(s, Variable):
            out.append(s)
        elif isinstance(s, str):
            span = float(hi[j] - lo[j])
            pad = margin * span if span > 0 else 1.0
            out.append(Variable(s, float(lo[j] - pad), float(hi[j] + pad)))
        else:
            raise TypeError(f"{what}[{j}]: expected a name (str) or a Variable, but got {s!r}")
    if const.size:
        j = int(const[0])
        raise ValueError(f"{what} column {j} ({out[j].name!r}): expected a varying column, but got "
                         f"the constant {float(lo[j])!r} in every sample")
    return tuple(out)


def _kohonen(Z: FloatArray, sizes: Sequence[int], steps: int,
             rng: np.random.Generator) -> list[FloatArray]:
    """1-D Kohonen learning of ``sizes[v]`` centres on every column ``v`` of ``Z``.

    Centres start evenly over each column's ``[min, max]``; sample ``t`` (of ``steps``, in
    seeded shuffled passes over the rows) moves every column's nearest centre towards it by
    ``alpha_t``, falling linearly from 0.5 to 0.01.  Winner-only moves keep the centres
    sorted, so the winner is found by bisection.
    """
    n, V = Z.shape
    order = np.concatenate([rng.permutation(n) for _ in range(-(-steps // n))])[:steps]
    alpha = np.linspace(0.5, 0.01, steps).tolist() if steps > 1 else [0.5]
    out = []
    for v in range(V):
        col = Z[:, v]
        c = np.linspace(col.min(), col.max(), sizes[v]).tolist()
        last = len(c) - 1
        for z, a in zip(col[order].tolist(), alpha, strict=True):
            # bisection on the sorted centres; then the nearer of the two neighbours
            lo, hi = 0, last
            while lo < hi:
                mid = (lo + hi) >> 1
                if c[mid] < z:
                    lo = mid + 1
                else:
                    hi = mid
            j = lo
            if j > 0 and z - c[j - 1] <= c[j] - z:
                j -= 1
            c[j] += a * (z - c[j])
        out.append(np.array(c))
    return out


def _nn_widths(centres: FloatArray, overlap: float, floor: float) -> FloatArray:
    """First-nearest-neighbour widths ``|m - m_nn| / r`` (floored)."""
    c = np.asarray(centres, dtype=np.float64)
    if c.size == 1:
        return np.array([max(1.0 / overlap, floor)])
    d = np.abs(c[:, None] - c[None, :])
    np.fill_diagonal(d, np.inf)
    return np.maximum(d.min(axis=1) / overlap, floor)


def _log_memberships(U: FloatArray, m: FloatArray, s: FloatArray) -> FloatArray:
    """``-((u - m) / s)^2`` for one column ``U`` (n,) against terms (J,) -> (n, J)."""
    z = (U[:, None] - m[None, :]) / s[None, :]
    return -(z * z)


@dataclass(frozen=True, slots=True)
class _Structure:
    """The rule base as indices into flat term tables (normalised coordinates).

    ``premise`` (K, p) indexes the flat stimulus-term table, ``consequent`` (K, q) the flat
    response-term table.
    """

    premise: IntArray
    consequent: IntArray
    n_stimulus_terms: int
    n_response_terms: int

    def arrays(self, theta: FloatArray) -> SkillArrays:
        """Per-SRU arrays from the shared parameter vector ``[sm, ss, rm, rs]``."""
        a, b = self.n_stimulus_terms, self.n_response_terms
        sm, ss = theta[:a], theta[a:2 * a]
        rm, rs = theta[2 * a:2 * a + b], theta[2 * a + b:]
        return SkillArrays(sm[self.premise], ss[self.premise],
                           rm[self.consequent], rs[self.consequent])

    def aggregate(self, g: SkillArrays) -> FloatArray:
        """Sum per-SRU gradients into the shared terms they use."""
        a, b = self.n_stimulus_terms, self.n_response_terms
        out = np.zeros(2 * a + 2 * b)
        np.add.at(out, self.premise, g.premise_mean)
        np.add.at(out, self.premise + a, g.premise_sigma)
        np.add.at(out, self.consequent + 2 * a, g.consequent_mean)
        np.add.at(out, self.consequent + 2 * a + b, g.consequent_sigma)
        return out

    def kinds(self) -> IntArray:
        """Kind of each parameter: 0/1 premise mean/width, 2/3 consequent mean/width."""
        a, b = self.n_stimulus_terms, self.n_response_terms
        return np.repeat(np.arange(4), [a, a, b, b])


def _loss_grad(arrays: SkillArrays, X: FloatArray, Y: FloatArray,
               and_op: str) -> tuple[float, SkillArrays]:
    """Loss ``E = 1/(2n) sum (y - y*)^2`` and its gradient w.r.t. the per-SRU arrays.

    Computed over blocks of samples, so that the ``(n, K, p)`` intermediates of the
    network stay small for long demonstrations.
    """
    n = X.shape[0]
    rows = _rows_per_block(arrays)
    total = 0.0
    acc = [np.zeros_like(a) for a in arrays]
    for start in range(0, n, rows):
        Xb, Yb = X[start:start + rows], Y[start:start + rows]
        f = forward(arrays, Xb, and_op)
        E = f.y - Yb
        g = gradients(arrays, Xb, E / n, and_op, fwd=f)
        total += float(np.sum(E * E))
        for a, b in zip(acc, g, strict=True):
            a += b
    return 0.5 * total / n, SkillArrays(*acc)


def _rows_per_block(arrays: SkillArrays) -> int:
    K, p = arrays.premise_mean.shape
    return max(64, 4_000_000 // (K * max(p, arrays.consequent_mean.shape[1])))


def _loss(arrays: SkillArrays, X: FloatArray, Y: FloatArray, and_op: str) -> float:
    """Loss ``E = 1/(2n) sum (y - y*)^2`` alone, over blocks of samples."""
    rows = _rows_per_block(arrays)
    total = 0.0
    for start in range(0, X.shape[0], rows):
        e = forward(arrays, X[start:start + rows], and_op, activations=False).y \
            - Y[start:start + rows]
        total += float(np.sum(e * e))
    return 0.5 * total / X.shape[0]


def _shared_loss_grad(theta: FloatArray, st: _Structure, X: FloatArray, Y: FloatArray,
                      and_op: str) -> tuple[float, FloatArray]:
    """Loss and its gradient w.r.t. the shared term parameters ``[sm, ss, rm, rs]``."""
    loss, g = _loss_grad(st.arrays(theta), X, Y, and_op)
    return loss, st.aggregate(g)


def _pack(a: SkillArrays) -> FloatArray:
    return np.concatenate([np.ravel(v) for v in a])


def _unpack(theta: FloatArray, K: int, p: int, q: int) -> SkillArrays:
    i = np.cumsum([K * p, K * p, K * q])
    pm, ps, cm, cs = np.split(theta, i)
    return SkillArrays(pm.reshape(K, p), ps.reshape(K, p), cm.reshape(K, q), cs.reshape(K, q))


def _private_loss_grad(theta: FloatArray, shape: tuple[int, int, int], X: FloatArray, Y: FloatArray,
                       and_op: str) -> tuple[float, FloatArray]:
    """Loss and gradient w.r.t. the per-SRU parameters, packed ``[pm, ps, cm, cs]``."""
    loss, g = _loss_grad(_unpack(theta, *shape), X, Y, and_op)
    return loss, _pack(g)


def _private_kinds(K: int, p: int, q: int) -> IntArray:
    return np.repeat(np.arange(4), [K * p, K * p, K * q, K * q])


# --------------------------------------------------------------------------- estimator
class SkillLearner:
    """FALCON's hybrid learning of a skill (a set of SRUs) from demonstrations.

    Parameters
    ----------
    n_stimulus_terms : int
        Fuzzy terms per stimulus (the paper: 5).
    n_response_terms : int
        Fuzzy terms per response (the paper: 10).
    and_op : {"min", "product"}
        Layer 3's AND, used for learning and in the learned skill.
    overlap : float
        ``r`` of the nearest-neighbour width heuristic ``sigma = |m - m_nn| / r``;
        neighbouring terms cross at membership ``exp(-(r / 2) ** 2)``.
    som_epochs : int
        Passes of 1-D Kohonen learning over the data (phase 1, step 1).
    link_rate : float or None
        ``eta`` of the competitive learning of the consequent links; ``None`` uses
        ``1 / n_samples``, so that a pass leaves each weight close to the firing-weighted
        vote of the samples for that output term.
    support_level : float
        A sample supports a candidate rule when it fires the rule with at least this
        strength (layer 3).
    min_support : int
        A rule is kept when at least this many samples support it (phase 1, step 4).
    combine_rules : bool
        Apply rule combination (phase 1, step 5).  Off by default: a combined rule has
        a range-covering set on the dropped stimulus, which distorts rule distances.
    method : {"backprop", "lbfgs"}
        Phase 2: mini-batch gradient descent with momentum, or scipy's L-BFGS-B.
    learning_rate : float
        Largest step size of backpropagation (learning coordinates).  An epoch that raises
        the loss over all samples is undone and the rates halved; each good epoch regrows
        them by 10%, up to this value (the "bold driver").
    premise_learning_rate : float or None
        Step size for the premise means and widths; ``None`` uses ``learning_rate``.
    momentum : float
        Momentum of backpropagation, in ``[0, 1)``; 0 is FALCON's plain gradient descent.
    batch_size : int or None
        Samples per mini-batch; ``None`` is full-batch.
    epochs : int
        Maximum epochs of the shared-term stage (iterations for ``"lbfgs"``).
    private_epochs : int
        Epochs (iterations for ``"lbfgs"``) with per-SRU private sets after the shared stage.
    tol : float
        The shared stage stops when the loss has not improved by ``tol`` for
        ``n_iter_no_change`` epochs (``"lbfgs"``: scipy's ``ftol``).
    n_iter_no_change : int
    sigma_floor : float
        Smallest width, in the learning coordinates (the data's range is 1).  A learned width
        below Gaussian's bound 1e-150 in physical units (only for ``sigma_floor < 1e-50``) is
        raised to it.
    margin : float
        Ranges of variables given by name are the data's ``[min, max]`` widened by this
        fraction of the span on each side.
    name : str
        Name of the learned skill.
    random_state : int, numpy.random.Generator or None
        Seed of the Kohonen presentation order and of the mini-batch shuffling; the same
        seed gives the same skill, bit for bit.
    progress : bool
        Show a tqdm progress bar.

    Attributes
    ----------
    skill_ : Skill
        The learned skill, physical units.
    initial_skill_ : Skill
        The skill after phase 1 (structure only, before phase 2).
    stimuli_, responses_ : tuple of Variable
    loss_curve_ : list of float
        Loss ``1/(2n) sum (y - y*)^2`` over all samples (learning coordinates) after each
        epoch or iteration, both stages.
    n_iter_ : int
        Epochs (iterations) run, both stages.
    n_candidate_rules_ : int
        Size of the premise grid.
    n_initial_rules_ : int
        Rules left after elimination (and combination): the number of SRUs.
    support_ : ndarray of shape (n_srus,)
        Samples supporting each kept rule (for a combined rule, the sum over its parts).
    rmse_ : ndarray of shape (n_responses,)
        Root-mean-square error on the training data per response, physical units.
    fit_time_ : float
        Seconds spent in ``fit``.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(0, 1, (300, 2))
    >>> Y = np.c_[X[:, 0] - X[:, 1]]
    >>> est = SkillLearner(n_stimulus_terms=3, n_response_terms=5, epochs=20,
    ...                    random_state=0).fit(X, Y, stimuli=["a", "b"], responses=["y"])
    >>> est.predict(X).shape
    (300, 1)
    >>> est.skill_.stimulus_names
    ('a', 'b')
    """

    def __init__(
        self,
        n_stimulus_terms: int = 5,
        n_response_terms: int = 10,
        and_op: str = "min",
        overlap: float = 2.0,
        som_epochs: int = 20,
        link_rate: float | None = None,
        support_level: float = 0.1,
        min_support: int = 2,
        combine_rules: bool = False,
        method: str = "backprop",
        learning_rate: float = 0.5,
        premise_learning_rate: float | None = None,
        momentum: float = 0.0,
        batch_size: int | None = 64,
        epochs: int = 100,
        private_epochs: int = 10,
        tol: float = 1e-7,
        n_iter_no_change: int = 10,
        sigma_floor: float = 1e-3,
        margin: float = 0.05,
        name: str = "learned",
        random_state: Any = None,
        progress: bool = False,
    ) -> None:
        self.n_stimulus_terms = n_stimulus_terms
        self.n_response_terms = n_response_terms
        self.and_op = and_op
        self.overlap = overlap
        self.som_epochs = som_epochs
        self.link_rate = link_rate
        self.support_level = support_level
        self.min_support = min_support
        self.combine_rules = combine_rules
        self.method = method
        self.learning_rate = learning_rate
        self.premise_learning_rate = premise_learning_rate
        self.momentum = momentum
        self.batch_size = batch_size
        self.epochs = epochs
        self.private_epochs = private_epochs
        self.tol = tol
        self.n_iter_no_change = n_iter_no_change
        self.sigma_floor = sigma_floor
        self.margin = margin
        self.name = name
        self.random_state = random_state
        self.progress = progress

    # ------------------------------------------------------------ sklearn protocol
    @classmethod
    def _param_names(cls) -> list[str]:
        sig = inspect.signature(cls.__init__)
        return [p for p in sig.parameters if p != "self"]

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """Hyper-parameters as a dict (scikit-learn protocol)."""
        return {k: getattr(self, k) for k in self._param_names()}

    def set_params(self, **params: Any) -> SkillLearner:
        """Set hyper-parameters (scikit-learn protocol); returns ``self``."""
        names = self._param_names()
        for k, v in params.items():
            if k not in names:
                raise ValueError(f"SkillLearner.set_params: expected one of {names}, but got {k!r}")
            setattr(self, k, v)
        return self

    def __repr__(self) -> str:
        sig = inspect.signature(type(self).__init__)
        default = {k: p.default for k, p in sig.parameters.items()}
        changed = [f"{k}={v!r}" for k, v in self.get_params().items() if v != default[k]]
        return f"SkillLearner({', '.join(changed)})"

    def _check_params(self) -> None:
        def integer(name: str, low: int) -> None:
            check(getattr(self, name), Interval(int, low, None), f"SkillLearner {name}")

        def positive(name: str) -> None:
            check(getattr(self, name), _POSITIVE, f"SkillLearner {name}")

        integer("n_stimulus_terms", 1)
        integer("n_response_terms", 1)
        integer("som_epochs", 1)
        integer("min_support", 1)
        integer("epochs", 0)
        integer("private_epochs", 0)
        integer("n_iter_no_change", 1)
        for k in ("overlap", "learning_rate", "sigma_floor", "support_level"):
            positive(k)
        if not (isinstance(self.tol, (int, float)) and self.tol >= 0):
            raise ValueError(f"SkillLearner tol: expected a number >= 0, but got {self.tol!r}")
        if not (isinstance(self.margin, (int, float)) and 0 <= self.margin < 1):
            raise ValueError(f"SkillLearner margin: expected a number in [0, 1), "
                             f"but got {self.margin!r}")
        if not (isinstance(self.momentum, (int, float)) and 0 <= self.momentum < 1):
            raise ValueError(f"SkillLearner momentum: expected a number in [0, 1), "
                             f"but got {self.momentum!r}")
        if self.link_rate is not None:
            positive("link_rate")
            if self.link_rate >= 1:
                raise ValueError(f"SkillLearner link_rate: expected a number in (0, 1) or None, "
                                 f"but got {self.link_rate!r}")
        if not self.support_level <= 1.0:
            raise ValueError(f"SkillLearner support_level: expected a number in (0, 1], "
                             f"but got {self.support_level!r}")
        if self.premise_learning_rate is not None:
            positive("premise_learning_rate")
        if self.batch_size is not None:
            integer("batch_size", 1)
        if self.and_op not in AND_OPS:
            raise ValueError(f"SkillLearner and_op: expected one of {AND_OPS}, "
                             f"but got {self.and_op!r}")
        if self.method not in METHODS:
            raise ValueError(f"SkillLearner method: expected one of {METHODS}, "
                             f"but got {self.method!r}")

    # ------------------------------------------------------------------ fit
    def fit(self, X: Any, Y: Any, stimuli: Any = None, responses: Any = None) -> SkillLearner:
        """Learn a skill from demonstrations.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_stimuli)
            Stimuli, physical units: real, finite, within ``[-1e100, 1e100]``
            (``DATA_MAX``), each column constant (rejected with its own message) or spanning
            at least ``1e-100`` (``DATA_MIN_SPAN``).
        Y : array-like of shape (n_samples, n_responses) or (n_samples,)
            Responses, physical units, under the same conditions.
        stimuli, responses : sequence of Variable or str, optional
            The variables (names, ranges, units, labels are kept in the skill), or their
            names (ranges from the data, widened by ``margin``).  Default ``x0, x1, ...`` and
            ``y0, y1, ...``.

        Returns
        -------
        SkillLearner
            ``self``.

        Raises
        ------
        TypeError
            Complex ``X`` or ``Y`` (not cut to the real part).
        ValueError
            Data outside the conditions above (the message names the column: rescale it),
            too few samples, or parameters out of their ranges.
        """
        t0 = time.perf_counter()
        self._check_params()
        X = _as_data(X, "X")
        Y = _as_data(Y, "Y")
        if X.shape[0] != Y.shape[0]:
            raise ValueError(f"fit: expected X and Y with the same number of samples, but got "
                             f"{X.shape[0]} rows in X and {Y.shape[0]} in Y")
        n, p = X.shape
        need = max(self.n_stimulus_terms, self.n_response_terms)
        if n < need:
            raise ValueError(f"fit: expected at least {need} samples (no fewer than terms per "
                             f"variable), but got {n}")
        stim = _variables(stimuli, X, "stimuli", self.margin)
        resp = _variables(responses, Y, "responses", self.margin)
        names = [v.name for v in stim + resp]
        dup = sorted({s for s in names if names.count(s) > 1})
        if dup:
            raise ValueError(f"fit: expected distinct variable names, but {dup} repeat")
        J = self.n_stimulus_terms
        if J**p > _MAX_CANDIDATES:
            raise ValueError(f"fit: expected at most {_MAX_CANDIDATES} candidate rules, but "
                             f"{J} terms on {p} stimuli give {J**p}; use fewer terms")
        rng = np.random.default_rng(self.random_state)
        # learning coordinates: each column normalised over the training data's [min, max],
        # so that rates, widths and the sigma floor mean the same whatever ranges the
        # variables declare (a task's ranges can be far wider than its demonstrations)
        lo_x, lo_y = X.min(axis=0), Y.min(axis=0)
        sp_x, sp_y = X.max(axis=0) - lo_x, Y.max(axis=0) - lo_y
        scale = (lo_x, sp_x, lo_y, sp_y)
        U = (X - lo_x) / sp_x
        V = (Y - lo_y) / sp_y

        from tqdm.auto import tqdm

        bar = tqdm(total=self.epochs + self.private_epochs, desc="learn", unit="epoch",
                   disable=not self.progress, leave=False)
        try:
            st, theta, support = self._structure(U, V, rng)
            self.n_initial_rules_ = int(st.premise.shape[0])
            self.support_ = support
            logger.info("phase 1: %d of %d candidate rules kept", self.n_initial_rules_,
                        self.n_candidate_rules_)
            self.stimuli_, self.responses_ = stim, resp
            self.initial_skill_ = self._to_skill(st.arrays(theta), stim, resp, scale)
            arrays, curve = self._parameters(st, theta, U, V, rng, bar)
        finally:
            bar.close()
        self.loss_curve_ = curve
        self.n_iter_ = len(curve)
        self.skill_ = self._to_skill(arrays, stim, resp, scale)
        err = self.skill_.act(X) - Y
        self.rmse_ = np.sqrt(np.mean(err * err, axis=0))
        self.fit_time_ = time.perf_counter() - t0
        return self

    # ------------------------------------------------------------ phase 1
    def _structure(self, U: FloatArray, V: FloatArray,
                   rng: np.random.Generator) -> tuple[_Structure, FloatArray, IntArray]:
        n, p = U.shape
        q = V.shape[1]
        J, L = self.n_stimulus_terms, self.n_response_terms
        centres = _kohonen(np.hstack([U, V]), [J] * p + [L] * q, self.som_epochs * n, rng)
        sm = [centres[i] for i in range(p)]
        rm = [centres[p + o] for o in range(q)]
        ss = [_nn_widths(c, self.overlap, self.sigma_floor) for c in sm]
        rs = [_nn_widths(c, self.overlap, self.sigma_floor) for c in rm]

        # layer-2 log memberships per stimulus, and the candidate grid's log firing
        LM = [_log_memberships(U[:, i], sm[i], ss[i]) for i in range(p)]
        grid = np.indices((J,) * p).reshape(p, -1).T          # (K0, p), rule k's term per stimulus
        K0 = grid.shape[0]
        self.n_candidate_rules_ = int(K0)
        # competitive learning of the links, one seeded pass in closed form:
        # w <- w (1 - eta nu_t) + eta nu_t phi_t, so that after the pass
        # w_T = sum_t phi_t eta nu_t prod_{s>t} (1 - eta nu_s)
        eta = self.link_rate if self.link_rate is not None else 1.0 / n
        order = rng.permutation(n)
        Wl = [np.zeros((K0, L)) for _ in range(q)]
        support = np.zeros(K0, dtype=np.intp)
        coef = []
        for o in range(q):
            nu = np.exp(_log_memberships(V[order, o], rm[o], rs[o]))   # (n, L)
            log1m = np.log1p(-eta * nu)
            after = np.cumsum(log1m[::-1], axis=0)[::-1] - log1m         # sum over s > t
            coef.append(eta * nu * np.exp(after))
        chunk = max(1, _GRID_BLOCK // K0)
        for start in range(0, n, chunk):
            idx = order[start:start + chunk]
            logphi = self._grid_log_firing([m[idx] for m in LM], grid)
            phi = np.exp(logphi)                                          # (b, K0)
            support += np.count_nonzero(phi >= self.support_level, axis=0)
            for o in range(q):
                Wl[o] += phi.T @ coef[o][start:start + chunk]
        cons = np.stack([np.argmax(w, axis=1) for w in Wl], axis=1)    # (K0, q)
        keep = np.flatnonzero(support >= self.min_support)
        if keep.size == 0:
            raise ValueError(f"fit: expected at least one rule fired at >= {self.support_level} "
                             f"by {self.min_support} samples, but the most supported rule has "
                             f"{int(support.max())}; lower min_support or support_level")
        prem, cons, support = grid[keep], cons[keep], support[keep]
        cover = False
        if self.combine_rules:
            prem, cons, support, cover = _combine(prem, cons, support, J)
        # flat term tables: stimulus i's terms at i*Jc + j (Jc = J, plus one covering set)
        Jc = J + 1 if cover else J
        smf = np.concatenate([np.append(m, 0.5) if cover else m for m in sm])
        ssf = np.concatenate([np.append(s, 1.0) if cover else s for s in ss])
        prem_idx = np.where(prem < 0, J, prem) + Jc * np.arange(p)
        cons_idx = cons + L * np.arange(q)
        st = _Structure(prem_idx.astype(np.intp), cons_idx.astype(np.intp), p * Jc, q * L)
        theta = np.concatenate([smf, ssf, np.concatenate(rm), np.concatenate(rs)])
        return st, theta, support

    def _grid_log_firing(self, LM: list[FloatArray], grid: IntArray) -> FloatArray:
        """Log firing of every candidate rule, (n, K0), from per-stimulus log memberships."""
        out = LM[0][:, grid[:, 0]].copy()
        for i in range(1, len(LM)):
            if self.and_op == "min":
                np.minimum(out, LM[i][:, grid[:, i]], out=out)
            else:
                out += LM[i][:, grid[:, i]]
        return out

    # ------------------------------------------------------------ phase 2
    def _parameters(self, st: _Structure, theta: FloatArray, U: FloatArray, V: FloatArray,
                    rng: np.random.Generator, bar: Any) -> tuple[SkillArrays, list[float]]:
        K, p = st.premise.shape
        q = st.consequent.shape[1]
        curve: list[float] = []
        and_op = self.and_op

        def shared(t: FloatArray, Xb: FloatArray, Yb: FloatArray) -> tuple[float, FloatArray]:
            return _shared_loss_grad(t, st, Xb, Yb, and_op)

        shape = (K, p, q)

        def private(t: FloatArray, Xb: FloatArray, Yb: FloatArray) -> tuple[float, FloatArray]:
            return _private_loss_grad(t, shape, Xb, Yb, and_op)

        def loss_of(a: SkillArrays) -> float:
            return _loss(a, U, V, and_op)

        run = self._lbfgs if self.method == "lbfgs" else self._backprop
        theta = run(shared, theta, st.kinds(), U, V, rng, self.epochs, curve, bar, stop=True,
                    loss=lambda t: loss_of(st.arrays(t)))
        arrays = st.arrays(theta)
        if self.private_epochs:
            t = run(private, _pack(arrays), _private_kinds(K, p, q), U, V, rng,
                    self.private_epochs, curve, bar, stop=False,
                    loss=lambda t: loss_of(_unpack(t, *shape)))
            arrays = _unpack(t, *shape)
        return arrays, curve

    def _backprop(self, fun: Any, theta: FloatArray, kinds: IntArray, U: FloatArray,
                  V: FloatArray, rng: np.random.Generator, epochs: int, curve: list[float],
                  bar: Any, stop: bool, loss: Any) -> FloatArray:
        """Mini-batch gradient descent with a bold-driver guard on the rate.

        After each epoch the loss over all samples is computed; an epoch that raised it is
        undone and the rates are halved, a good epoch regrows them by 10% (up to the
        given rates).
        """
        smask = kinds % 2 == 1
        prate = self.learning_rate if self.premise_learning_rate is None else \
            self.premise_learning_rate
        rates = np.where(kinds < 2, prate, self.learning_rate)
        n = U.shape[0]
        bs = n if self.batch_size is None else min(self.batch_size, n)
        theta = theta.copy()
        vel = np.zeros_like(theta)
        current = loss(theta)
        scale, stale = 1.0, 0
        for _ in range(epochs):
            before = theta.copy()
            order = rng.permutation(n)
            step = scale * rates
            for start in range(0, n, bs):
                idx = order[start:start + bs]
                _, g = fun(theta, U[idx], V[idx])
                vel *= self.momentum
                vel -= step * g
                theta += vel
                np.maximum(theta, self.sigma_floor, out=theta, where=smask)
            new = loss(theta)
            if new <= current:  # also False for NaN
                improved = current - new > self.tol
                current = new
                scale = min(1.0, 1.1 * scale)
            else:
                theta = before
                vel[:] = 0.0
                scale *= 0.5
                improved = False
            curve.append(current)
            bar.update(1)
            if stop:
                stale = 0 if improved else stale + 1
                if stale >= self.n_iter_no_change:
                    break
        return theta

    def _lbfgs(self, fun: Any, theta: FloatArray, kinds: IntArray, U: FloatArray,
               V: FloatArray, rng: np.random.Generator, epochs: int, curve: list[float],
               bar: Any, stop: bool, loss: Any = None) -> FloatArray:
        from scipy.optimize import minimize

        smask = kinds % 2 == 1
        if epochs == 0:
            return theta
        floor = math.log(self.sigma_floor)

        def to_theta(x: FloatArray) -> FloatArray:
            t = x.copy()
            t[smask] = np.exp(x[smask])
            return t

        def f(x: FloatArray) -> tuple[float, FloatArray]:
            t = to_theta(x)
            loss, g = fun(t, U, V)
            g = g.copy()
            g[smask] *= t[smask]  # d/d log sigma
            return loss, g

        x0 = theta.copy()
        x0[smask] = np.log(np.maximum(theta[smask], self.sigma_floor))
        bounds = [(floor, None) if m else (None, None) for m in smask]

        def callback(intermediate_result: Any) -> None:
            curve.append(float(intermediate_result.fun))
            bar.update(1)

        res = minimize(f, x0, jac=True, method="L-BFGS-B", bounds=bounds, callback=callback,
                       options={"maxiter": epochs, "ftol": self.tol if stop else 0.0,
                                "gtol": 1e-10})
        logger.info("L-BFGS-B: %s after %d iterations", res.message, res.nit)
        return to_theta(res.x)

    # ------------------------------------------------------------ output
    def _to_skill(self, a: SkillArrays, stim: tuple[Variable, ...],
                  resp: tuple[Variable, ...], scale: tuple[FloatArray, ...]) -> Skill:
        lo_s, sp_s, lo_r, sp_r = scale
        # physical sets, held to Gaussian's bounds: within them unless a width went below
        # sigma_floor * DATA_MIN_SPAN or a normalised set diverged past ~1e49
        pm = np.clip(a.premise_mean * sp_s + lo_s, -MEAN_MAX, MEAN_MAX)
        ps = np.clip(a.premise_sigma * sp_s, SIGMA_MIN, SIGMA_MAX)
        cm = np.clip(a.consequent_mean * sp_r + lo_r, -MEAN_MAX, MEAN_MAX)
        cs = np.clip(a.consequent_sigma * sp_r, SIGMA_MIN, SIGMA_MAX)
        K = pm.shape[0]
        width = max(3, len(str(K)))
        srus = tuple(
            SRU(tuple(Gaussian(float(m), float(s)) for m, s in zip(pm[k], ps[k], strict=True)),
                tuple(Gaussian(float(m), float(s)) for m, s in zip(cm[k], cs[k], strict=True)),
                f"r{k + 1:0{width}d}")
            for k in range(K)
        )
        return Skill(self.name, stim, resp, srus, self.and_op, "sum")

    # ------------------------------------------------------------ predict
    def predict(self, X: Any) -> FloatArray:
        """The learned skill's responses, ``skill_.act(X)``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_stimuli) or (n_stimuli,)

        Returns
        -------
        ndarray of shape (n_samples, n_responses) or (n_responses,)
        """
        skill = getattr(self, "skill_", None)
        if skill is None:
            raise NotFittedError("SkillLearner.predict: expected a fitted learner (call fit "
                                 "first), but got one that is not fitted")
        return skill.act(X)


def _combine(prem: IntArray, cons: IntArray, support: IntArray,
             J: int) -> tuple[IntArray, IntArray, IntArray, bool]:
    """Rule combination (phase 1, step 5); ``-1`` marks a stimulus the rule ignores.

    Rules merge into one ignoring stimulus ``i`` when their consequents are equal, their
    premises agree on every other stimulus, and their terms on ``i`` are all of ``i``'s
    terms.  Repeated over the stimuli until nothing changes.
    """
    rules = {(tuple(int(v) for v in pr), tuple(int(v) for v in co)): int(s)
             for pr, co, s in zip(prem, cons, support, strict=True)}
    p = prem.shape[1]
    changed = True
    combined = False
    while changed:
        changed = False
        for i in range(p):
            groups: dict[tuple[Any, ...], list[tuple[Any, ...]]] = {}
            for key in rules:
                pr, co = key
                if pr[i] < 0:
                    continue
                groups.setdefault((pr[:i] + pr[i + 1:], co), []).append(key)
            for (rest, co), keys in sorted(groups.items()):
                if {k[0][i] for k in keys} == set(range(J)):
                    total = sum(rules.pop(k) for k in keys)
                    rules[((*rest[:i], -1, *rest[i:]), co)] = total
                    changed = combined = True
    keys = sorted(rules)
    prem = np.array([k[0] for k in keys], dtype=np.intp).reshape(-1, p)
    cons = np.array([k[1] for k in keys], dtype=np.intp).reshape(len(keys), -1)
    sup = np.array([rules[k] for k in keys], dtype=np.intp)
    return prem, cons, sup, combined
