"""Learning that needs an environment: AHC refinement, common-SRU verification, SOS synthesis,
and sweeps of seeded tests over any ``concurrent.futures.Executor``.

Names are imported lazily (PEP 562), so ``import planner`` stays cheap.
"""

from __future__ import annotations

import importlib
from typing import Any

# public name -> submodule that defines it
_LAZY = {
    "OUTCOMES": "ahc",
    "RefineParams": "ahc",
    "RefineResult": "ahc",
    "evaluate": "ahc",
    "exploration_sigma": "ahc",
    "refine": "ahc",
    "InlineExecutor": "sweep",
    "TestStats": "sweep",
    "make_executor": "sweep",
    "run_tests": "sweep",
    "test_seeds": "sweep",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'planner' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
