"""The ``.tex`` skill file: a LaTeX document of the skill's formulas, export only.

Each SRU's firing strength and each response as sympy expressions built from the numbers
(:func:`skill_expressions` gives them as sympy objects).
"""

from __future__ import annotations

from typing import Any

from ..skill import Skill
from . import refuse_export_only

__all__ = ["dumps", "loads", "skill_expressions"]


def _expressions(skill: Skill, evaluate: bool) -> tuple[tuple[Any, ...], dict[str, Any], list[Any]]:
    import sympy as sp

    xs = tuple(sp.Symbol(v.name, real=True) for v in skill.stimuli)
    with sp.evaluate(evaluate):
        firing = []
        for sru in skill.srus:
            zs = [
                ((x - sp.Float(g.mean)) / sp.Float(g.sigma)) ** 2
                for x, g in zip(xs, sru.premise, strict=True)
            ]
            if skill.and_op == "product":
                firing.append(sp.exp(-sp.Add(*zs)))
            else:
                firing.append(sp.Min(*[sp.exp(-z) for z in zs]) if len(zs) > 1 else sp.exp(-zs[0]))
    return xs, _responses(skill, firing, evaluate), firing


def skill_expressions(skill: Skill) -> tuple[tuple[Any, ...], dict[str, Any]]:
    """Each response as a sympy expression of the stimuli, built from the numbers.

    Returns
    -------
    symbols : tuple of sympy.Symbol
        One per stimulus, named after it, in column order.
    expressions : dict of str to sympy.Expr
        Response name -> ``sum c s g / sum s g`` with the firing strengths written out.
        ``sympy.lambdify(symbols, expr)`` evaluates it (in the linear domain: far from
        every rule it underflows to ``0/0``, where :meth:`Skill.act` still answers).
    """
    xs, out, _ = _expressions(skill, evaluate=True)
    return xs, out


def _tex_escape(name: str) -> str:
    return name.replace("_", r"\_")


def _tex_name(name: str) -> str:
    return rf"\mathit{{{_tex_escape(name)}}}"


def dumps(skill: Skill) -> str:
    """A LaTeX document: the firing strength of each SRU and each response in terms of them."""
    import sympy as sp

    xs, _, firing = _expressions(skill, evaluate=False)
    names = {x: _tex_name(x.name) for x in xs}
    phis = [sp.Symbol(f"varphi_{k}") for k in range(1, skill.n_srus + 1)]
    phi_names = {p: rf"\varphi_{{{k}}}" for k, p in enumerate(phis, start=1)}
    lines = [
        r"\documentclass{article}",
        r"\usepackage{amsmath}",
        r"\begin{document}",
        rf"\section*{{Skill \texttt{{{_tex_escape(skill.name)}}}}}",
        f"AND: {skill.and_op}, OR over rules sharing an output term: {skill.or_op}, centre of "
        r"area weighted by the terms' widths.  $\mu(x) = e^{-((x - m)/\sigma)^2}$.",
        r"\begin{align*}",
    ]
    rows = []
    for k, (sru, phi) in enumerate(zip(skill.srus, firing, strict=True), start=1):
        tex = sp.latex(phi, symbol_names=names)
        rows.append(rf"\varphi_{{{k}}} &= {tex} && \text{{({_tex_escape(sru.name)})}}")
    lines.append(" \\\\\n".join(rows))
    lines.append(r"\end{align*}")
    sub = _responses(skill, phis, evaluate=False)
    for v in skill.responses:
        name = _tex_name(v.name)
        lines += [
            r"\begin{equation*}",
            f"{name} = {sp.latex(sub[v.name], symbol_names=phi_names)}",
            r"\end{equation*}",
        ]
    lines.append(r"\end{document}")
    return "\n".join(lines) + "\n"


def _responses(skill: Skill, phis: list[Any], evaluate: bool) -> dict[str, Any]:
    """Layers 4-5 over the firing strengths ``phis`` (expressions or symbols)."""
    import sympy as sp

    out = {}
    with sp.evaluate(evaluate):
        for o, v in enumerate(skill.responses):
            groups: dict[tuple[float, float], list[Any]] = {}
            for sru, phi in zip(skill.srus, phis, strict=True):
                c = sru.consequent[o]
                groups.setdefault((c.mean, c.sigma), []).append(phi)
            if skill.or_op == "max":
                terms = [(c, s, sp.Max(*p) if len(p) > 1 else p[0]) for (c, s), p in groups.items()]
            else:
                terms = [(c, s, g) for (c, s), p in groups.items() for g in p]
            num = sp.Add(*[sp.Mul(sp.Float(c), sp.Float(s), g) for c, s, g in terms])
            den = sp.Add(*[sp.Mul(sp.Float(s), g) for _, s, g in terms])
            out[v.name] = num / den
    return out


def loads(text: str) -> Skill:
    """Refuse: LaTeX is written, not read.

    Raises
    ------
    ValueError
        Always (the message names the formats that can be read).
    """
    refuse_export_only(".tex")
