"""fuzzy-skills' symbolic core: fuzzy sets, SRUs, skills, learning, the skill graph.

No environment is needed here; see :mod:`planner` and :mod:`robot` for that.  Names are
imported lazily (PEP 562), so ``import rulebase`` stays cheap and sympy, networkx and
scipy load only when their part is used.
"""

from __future__ import annotations

import importlib
from typing import Any

# public name -> submodule that defines it
_LAZY = {
    "RuleSyntaxError": "errors",
    "FormatError": "errors",
    "UnknownVariableError": "errors",
    "NotFittedError": "errors",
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
    "reduce": "resolution",
    "common_sru_candidates": "common",
    "merge_common": "common",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'rulebase' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
