"""Analytic gradients of FALCON's five layers with respect to every set's mean and width.

The supervised learner (:class:`rulebase.SkillLearner`) and the reinforcement learner
(:func:`planner.refine`) backpropagate through these.  They work on the
:class:`~rulebase.SkillArrays` of a skill, in whatever coordinates the caller chooses (the
learners use normalised ones), for ``or_op="sum"``, from the activations of
:func:`rulebase.inference.forward` (re-exported here with :class:`~rulebase.inference.Forward`).

With ``z_ki = (x_i - m_ki) / sigma_ki`` and the log firing ``L_k = -sum_i z_ki^2``
(product AND) or ``L_k = -max_i z_ki^2`` (min AND), rescaled strengths
``w_k = exp(L_k - max_j L_j)``, ``S_o = sum_k s_ko w_k`` and ``y_o = sum_k c_ko s_ko w_k / S_o``:

- ``dy_o/dc_ko = s_ko w_k / S_o``
- ``dy_o/ds_ko = w_k (c_ko - y_o) / S_o``
- ``dy_o/dL_k = s_ko w_k (c_ko - y_o) / S_o``
- ``dL_k/dm_ki = 2 z_ki / sigma_ki`` and ``dL_k/dsigma_ki = 2 z_ki^2 / sigma_ki``, for min AND
  only at the stimulus that attains the minimum membership (FALCON's rule: the derivative
  of min is 1 at the minimum, 0 elsewhere).

Multiplying ``dy/dL`` by ``phi = exp(L)`` gives falcon.md's ``delta`` form; the log-domain
form is the same gradient and stays finite far from every rule.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .inference import Forward, SkillArrays, forward

__all__ = ["Forward", "forward", "gradients"]

# samples x SRUs from which gradients works one response and one stimulus at a time (below,
# the extra numpy calls cost more than the short loops they replace)
_BY_COLUMN = 256


def gradients(
    arrays: SkillArrays, X: Any, dY: Any, and_op: str = "min", fwd: Forward | None = None
) -> SkillArrays:
    """Gradient of a loss with respect to every set's mean and width, summed over samples.

    Parameters
    ----------
    arrays : SkillArrays
    X : ndarray of shape (n, p)
        Stimuli.
    dY : ndarray of shape (n, q)
        ``dE/dy`` at each sample; for the squared error ``E = 1/2 sum (y - y*)^2`` this is
        ``y - y*``.  The reinforcement learner passes ``-e`` for its pseudo-error ``e``.
    and_op : {"min", "product"}
    fwd : Forward, optional
        A forward pass already computed on ``X`` with ``arrays``.

    Returns
    -------
    SkillArrays
        ``dE/d premise_mean``, ``dE/d premise_sigma`` of shape (K, p) and
        ``dE/d consequent_mean``, ``dE/d consequent_sigma`` of shape (K, q).
    """
    _pm, ps, cm, cs = arrays
    f = fwd if fwd is not None else forward(arrays, X, and_op)
    dY = np.asarray(dY, dtype=np.float64).reshape(f.y.shape)
    G = dY / f.S  # (n, q)
    # consequents
    g_cm = cs * (f.weights.T @ G)  # sum_n w_nk G_no s_ko
    if _by_column(f, ps, cm, cs):
        return _by_columns(f, G, g_cm, ps, cm, cs)
    diff = cm[None, :, :] - f.y[:, None, :]  # (n, K, q)
    WG = f.weights[:, :, None] * G[:, None, :]  # (n, K, q)
    WGd = WG * diff
    g_cs = WGd.sum(axis=0)
    # back to the log firing: dE/dL_k = sum_o G_o s_ko w_k (c_ko - y_o)
    dL = (WGd * cs[None, :, :]).sum(axis=2)  # (n, K)
    # premises
    coef = dL[:, :, None] * (2.0 / ps[None, :, :])  # (n, K, p)
    if f.winner_stimulus is not None:
        # 1.0 at the stimulus of each SRU's minimum membership, 0.0 elsewhere
        coef = coef * (f.winner_stimulus[:, :, None] == np.arange(f.z.shape[2]))
    cz = coef * f.z
    g_pm = cz.sum(axis=0)
    g_ps = (cz * f.z).sum(axis=0)
    return SkillArrays(g_pm, g_ps, g_cm, g_cs)


def _by_column(f: Forward, ps: Any, cm: Any, cs: Any) -> bool:
    """Whether :func:`_by_columns` applies: two responses (numpy's sum over an axis of two
    is ``a0 + (0.0 + a1)``, written out there), at least two SRUs (so that every sum over
    the samples runs in sample order in both layouts), float64 arrays of matching shapes,
    enough samples x SRUs to pay for the extra numpy calls."""
    n, K, p = f.z.shape
    return (K >= 2 and n * K >= _BY_COLUMN and f.y.shape == (n, 2) and all(
        isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 2
        for a in (ps, cm, cs, f.z[0], f.weights)) and ps.shape == (K, p)
        and cm.shape == cs.shape == (K, 2) and f.z.dtype == np.float64)


def _by_columns(f: Forward, G: Any, g_cm: Any, ps: Any, cm: Any, cs: Any) -> SkillArrays:
    """:func:`gradients` after ``g_cm``, one response and one stimulus at a time on
    ``(n, K)`` arrays (numpy's loops over the short last axes are slow): each value is the
    same operation on the same operands, each sum over the samples runs in the same order,
    so the results are equal to the bit."""
    _n, K, p = f.z.shape
    W = f.weights
    g_cs = np.empty((K, 2))
    terms = []
    for o in range(2):
        WGd = W * G[:, o, None]  # w_nk G_no
        WGd *= cm[None, :, o] - f.y[:, o, None]  # (c_ko - y_no)
        g_cs[:, o] = WGd.sum(axis=0)
        WGd *= cs[None, :, o]
        terms.append(WGd)
    # dE/dL_k = sum_o G_o s_ko w_k (c_ko - y_o), summed as numpy sums an axis of two
    dL = np.add(terms[0], np.add(0.0, terms[1]))
    two = 2.0 / ps
    g_pm, g_ps = np.empty((K, p)), np.empty((K, p))
    win = f.winner_stimulus
    for i in range(p):
        coef = dL * two[None, :, i]
        if win is not None:
            coef *= win == i  # 1.0 at the stimulus of each SRU's minimum membership
        z = f.z[:, :, i]
        coef *= z
        g_pm[:, i] = coef.sum(axis=0)
        coef *= z
        g_ps[:, i] = coef.sum(axis=0)
    return SkillArrays(g_pm, g_ps, g_cm, g_cs)
