"""Learning that needs an environment: AHC refinement, common-SRU verification, SOS synthesis,
and sweeps of seeded tests over any ``concurrent.futures.Executor``; :mod:`planner.binding`
binds a skill to an environment for all of them.

Names are imported lazily (PEP 562), so ``import planner`` stays cheap.
"""

from __future__ import annotations

from rulebase.lazy import lazy_exports

# public name -> submodule that defines it
_LAZY = {
    "OUTCOMES": "binding",
    "SkillBinding": "binding",
    "bind_for_refine": "ahc",
    "episode_outcome": "binding",
    "seed_sequence": "binding",
    "RefineParams": "ahc",
    "RefineResult": "ahc",
    "evaluate": "ahc",
    "exploration_sigma": "ahc",
    "refine": "ahc",
    "CommonSRUResult": "verify",
    "CommonVerdict": "verify",
    "ThresholdRow": "verify",
    "candidate_table": "verify",
    "default_thresholds": "verify",
    "find_common_srus": "verify",
    "NEW_OPTION": "sos",
    "PolicyRun": "sos",
    "SOSParams": "sos",
    "SOSResult": "sos",
    "candidate_actions": "sos",
    "check_skills": "sos",
    "run_policy": "sos",
    "synthesize": "sos",
    "InlineExecutor": "sweep",
    "SweepStats": "sweep",
    "make_executor": "sweep",
    "run_tests": "sweep",
    "sweep_seeds": "sweep",
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
