"""fuzzy-skills' symbolic core: fuzzy sets, SRUs, skills, learning, the skill graph.

No environment is needed here; see :mod:`planner` and :mod:`robot` for that.  Names are
imported lazily (PEP 562), so ``import rulebase`` stays cheap and sympy, networkx and
scipy load only when their part is used.
"""

from __future__ import annotations

from .lazy import lazy_exports

# public name -> submodule that defines it
_LAZY = {
    "RuleSyntaxError": "errors",
    "FormatError": "errors",
    "UnknownVariableError": "errors",
    "NotFittedError": "errors",
    "ParameterError": "errors",
    "Gaussian": "sets",
    "Variable": "sets",
    "SRU": "skill",
    "Skill": "skill",
    "SkillArrays": "skill",
    "set_similarity": "similarity",
    "rule_similarity": "similarity",
    "merge_sets": "similarity",
    "merge_srus": "similarity",
    "forward": "network",
    "gradients": "network",
    "parse_skill": "text",
    "format_skill": "text",
    "reading": "text",
    "load_skill": "io",
    "save_skill": "io",
    "SkillLearner": "learning",
    "SkillGraph": "graph",
    "resolution_tree": "resolution",
    "resolution_levels": "resolution",
    "reduce_skill": "resolution",
    "common_sru_candidates": "common",
    "merge_common": "common",
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
