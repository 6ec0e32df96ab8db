"""The robot world and the application: a pymunk Pioneer 3-DX with a laser ranger, the
paper's tasks as Gymnasium environments, demonstrators, MCAP logs, the experiments and the
``fuzzy-skills`` command line.

Importing :mod:`robot` registers the Gymnasium ids ``fuzzy_skills/HallwayPass-v0``,
``fuzzy_skills/CircleTravel-v0``, ``fuzzy_skills/EllipseTravel-v0`` and
``fuzzy_skills/HallwayObstacle-v0`` (by entry-point string: pymunk loads only when an
environment is made).
"""

from ._registry import ENV_IDS, register_envs

__all__ = ["ENV_IDS", "register_envs"]

register_envs()
