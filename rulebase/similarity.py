"""Similarity of fuzzy sets and rules (Lin & Lee eqs 2-5) and merging (eq 1).

``|A n B|`` is the area under ``min(mu_A, mu_B)``.  Two ways to compute it:

- ``"lin-lee"`` (the paper's, after Lin & Lee's ref. [38]): each Gaussian is replaced by
  the isosceles triangle of height 1 and the same area (base ``2 sqrt(pi) sigma``) and the
  triangles' overlap is computed in closed form;
- ``"exact"``: the Gaussians' own overlap, integrated between their crossing points with
  ``erf``/``erfc``.

``S_set(A, B) = |A n B| / (|A| + |B| - |A n B|)`` with ``|A| = sqrt(pi) sigma_A`` (eq 4),
``SRP`` and ``SRC`` are the minima of ``S_set`` over premise and consequent sets (eqs 2-3)
and ``S_rule = min(SRP, SRC)`` (eq 5).

All functions here are vectorised over NumPy arrays of means and widths as well.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.special import erfc

from .sets import SQRT_PI, Gaussian
from .skill import SRU
from .types import FloatArray

__all__ = [
    "METHODS",
    "intersection_area",
    "merge_sets",
    "merge_srus",
    "rule_similarity",
    "set_similarity",
    "set_similarity_arrays",
]

METHODS = ("lin-lee", "exact")


def _h2(z: FloatArray) -> FloatArray:
    return np.square(np.maximum(z, 0.0))


def _triangle_area(ma: Any, sa: Any, mb: Any, sb: Any) -> FloatArray:
    ma, sa, mb, sb = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (ma, sa, mb, sb))
    )
    swap = ma < mb  # the formula wants m_A >= m_B
    ma, mb = np.where(swap, mb, ma), np.where(swap, ma, mb)
    sa, sb = np.where(swap, sb, sa), np.where(swap, sa, sb)
    d = mb - ma
    T = SQRT_PI * (sa + sb)
    D = SQRT_PI * (sa - sb)
    out = _h2(d + T) / (2.0 * T)
    nz = D != 0.0
    Dn = np.where(nz, D, 1.0)
    extra = _h2(d + D) / (-2.0 * Dn) + _h2(d - D) / (2.0 * Dn)
    return out + np.where(nz, extra, 0.0)


def _gauss_integral(m: FloatArray, s: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """``int_a^b exp(-((x-m)/s)^2) dx`` accurately, also in the tails (a, b may be +-inf)."""
    ua = (a - m) / s
    ub = (b - m) / s
    # erf(ub) - erf(ua) as a difference of erfc on the side where it is accurate
    pos = ua >= 0.0
    diff = np.where(pos, erfc(ua) - erfc(ub), erfc(-ub) - erfc(-ua))
    return 0.5 * SQRT_PI * s * diff


def _exact_area(ma: Any, sa: Any, mb: Any, sb: Any) -> FloatArray:
    ma, sa, mb, sb = np.broadcast_arrays(
        *(np.asarray(v, dtype=np.float64) for v in (ma, sa, mb, sb))
    )
    shape = ma.shape
    ma, sa, mb, sb = (v.ravel() for v in (ma, sa, mb, sb))
    x1 = (ma * sb + mb * sa) / (sa + sb)
    same = sa == sb
    den = np.where(same, 1.0, sb - sa)
    x2 = np.where(same, np.nan, (ma * sb - mb * sa) / den)
    pts = np.stack([np.full_like(x1, -np.inf), x1, x2, np.full_like(x1, np.inf)], axis=1)
    pts = np.sort(pts, axis=1)  # NaN sorts last: (-inf, x1, inf, nan) when sa == sb
    total = np.zeros_like(x1)
    for j in range(3):
        a, b = pts[:, j], pts[:, j + 1]
        valid = ~np.isnan(b) & (b > a)
        # the lower curve on (a, b), judged at an interior point in the log domain
        mid = np.where(
            np.isinf(a),
            np.where(np.isinf(b), 0.0, b - 1.0),
            np.where(np.isinf(b), a + 1.0, 0.5 * (a + b)),
        )
        za = ((mid - ma) / sa) ** 2
        zb = ((mid - mb) / sb) ** 2
        use_a = za >= zb  # larger exponent = lower membership
        m = np.where(use_a, ma, mb)
        s = np.where(use_a, sa, sb)
        aa = np.where(valid, a, 0.0)
        bb = np.where(valid, b, 0.0)
        total += np.where(valid, _gauss_integral(m, s, aa, bb), 0.0)
    return total.reshape(shape)


def intersection_area(a: Gaussian, b: Gaussian, method: str = "lin-lee") -> float:
    """``|A n B|``, the area under ``min(mu_A, mu_B)`` (triangle form or exact)."""
    return float(_area(method)(a.mean, a.sigma, b.mean, b.sigma))


def _area(method: str) -> Any:
    if method == "lin-lee":
        return _triangle_area
    if method == "exact":
        return _exact_area
    raise ValueError(f"similarity method: expected one of {METHODS}, but got {method!r}")


def set_similarity_arrays(
    ma: Any, sa: Any, mb: Any, sb: Any, method: str = "lin-lee"
) -> FloatArray:
    """Vectorised eq 4 over broadcastable arrays of means and widths."""
    inter = _area(method)(ma, sa, mb, sb)
    union = SQRT_PI * (np.asarray(sa, dtype=np.float64) + np.asarray(sb, dtype=np.float64)) - inter
    return np.clip(inter / union, 0.0, 1.0)


def set_similarity(a: Gaussian, b: Gaussian, method: str = "lin-lee") -> float:
    """Similarity of two fuzzy sets, eq 4, in ``[0, 1]``.

    Parameters
    ----------
    a, b : Gaussian
    method : {"lin-lee", "exact"}
        The triangle approximation of the paper (default) or the exact Gaussian overlap.

    Examples
    --------
    >>> round(set_similarity(Gaussian(0, 1), Gaussian(1, 1)), 3)
    0.347
    >>> round(set_similarity(Gaussian(0, 1), Gaussian(1, 1), method="exact"), 3)
    0.315
    >>> set_similarity(Gaussian(0, 1), Gaussian(0, 1))
    1.0
    """
    for g in (a, b):
        if not isinstance(g, Gaussian):
            raise TypeError(f"set_similarity: expected Gaussian sets, but got {g!r}")
    return float(set_similarity_arrays(a.mean, a.sigma, b.mean, b.sigma, method))


def _check_pair(a: SRU, b: SRU, what: str) -> None:
    for s in (a, b):
        if not isinstance(s, SRU):
            raise TypeError(f"{what}: expected SRU objects, but got {s!r}")
    if len(a.premise) != len(b.premise) or len(a.consequent) != len(b.consequent):
        raise ValueError(
            f"{what}: expected SRUs over the same variables, but {a.name!r} has "
            f"{len(a.premise)} stimuli and {len(a.consequent)} responses and {b.name!r} has "
            f"{len(b.premise)} and {len(b.consequent)}"
        )


def rule_similarity(a: SRU, b: SRU, method: str = "lin-lee") -> float:
    """``S_rule = min(SRP, SRC)`` of two SRUs (eqs 2, 3, 5), in ``[0, 1]``."""
    _check_pair(a, b, "rule_similarity")
    sa, sb = a.premise + a.consequent, b.premise + b.consequent
    sims = set_similarity_arrays(
        [g.mean for g in sa],
        [g.sigma for g in sa],
        [g.mean for g in sb],
        [g.sigma for g in sb],
        method,
    )
    return float(sims.min())


def merge_sets(a: Gaussian, b: Gaussian) -> Gaussian:
    """Eq 1: ``m' = (m_A + m_B) / 2``, ``sigma' = |m_A - m_B| / 2 + max(sigma_A, sigma_B)``.

    Examples
    --------
    >>> merge_sets(Gaussian(0.0, 1.0), Gaussian(2.0, 0.5))
    Gaussian(1.0, 2.0)
    """
    return Gaussian(0.5 * (a.mean + b.mean), 0.5 * abs(a.mean - b.mean) + max(a.sigma, b.sigma))


def merge_srus(a: SRU, b: SRU, name: str | None = None) -> SRU:
    """Eq 1 applied to every premise and consequent set of two SRUs."""
    _check_pair(a, b, "merge_srus")
    return SRU(
        tuple(merge_sets(x, y) for x, y in zip(a.premise, b.premise, strict=True)),
        tuple(merge_sets(x, y) for x, y in zip(a.consequent, b.consequent, strict=True)),
        name if name is not None else f"{a.name}-{b.name}",
    )
