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
