"""Registration of the Gymnasium ids by entry-point string (imports neither pymunk nor the envs)."""

from __future__ import annotations

__all__ = ["ENV_IDS", "register_envs"]

# id -> entry point
ENV_IDS: dict[str, str] = {
    "fuzzy_skills/HallwayPass-v0": "robot.envs:HallwayPassEnv",
    "fuzzy_skills/CircleTravel-v0": "robot.envs:CircleTravelEnv",
    "fuzzy_skills/EllipseTravel-v0": "robot.envs:EllipseTravelEnv",
    "fuzzy_skills/HallwayObstacle-v0": "robot.envs:HallwayObstacleEnv",
}


def register_envs() -> None:
    """Register the four environments with Gymnasium (idempotent).

    The environments keep their own time limits (``time_limit`` in seconds), so no
    ``TimeLimit`` wrapper is added.
    """
    import gymnasium

    for env_id, entry in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(id=env_id, entry_point=entry)
