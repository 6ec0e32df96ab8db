"""Registration of the Gymnasium ids by entry-point string (imports neither pymunk nor the envs)."""

from __future__ import annotations

__all__ = ["ENV_IDS", "MAX_EPISODE_STEPS", "VECTOR_ENTRY_POINTS", "register_envs"]

# id -> entry point
ENV_IDS: dict[str, str] = {
    "fuzzy_skills/HallwayPass-v0": "robot.envs:HallwayPassEnv",
    "fuzzy_skills/CircleTravel-v0": "robot.envs:CircleTravelEnv",
    "fuzzy_skills/EllipseTravel-v0": "robot.envs:EllipseTravelEnv",
    "fuzzy_skills/HallwayObstacle-v0": "robot.envs:HallwayObstacleEnv",
}
#: id -> vector entry point (:mod:`robot.vector_env`), for ``gymnasium.make_vec(id,
#: num_envs=N, vectorization_mode="vector_entry_point")``
VECTOR_ENTRY_POINTS: dict[str, str] = {
    "fuzzy_skills/HallwayPass-v0": "robot.vector_env:HallwayPassVectorEnv",
    "fuzzy_skills/CircleTravel-v0": "robot.vector_env:CircleTravelVectorEnv",
    "fuzzy_skills/EllipseTravel-v0": "robot.vector_env:EllipseTravelVectorEnv",
    "fuzzy_skills/HallwayObstacle-v0": "robot.vector_env:HallwayObstacleVectorEnv",
}
#: id -> control steps (0.1 s) of the default ``time_limit``: 120 s for the hallway, 90 s a
#: lap for the orbits, 150 s with the obstacle.
MAX_EPISODE_STEPS: dict[str, int] = {
    "fuzzy_skills/HallwayPass-v0": 1200,
    "fuzzy_skills/CircleTravel-v0": 900,
    "fuzzy_skills/EllipseTravel-v0": 900,
    "fuzzy_skills/HallwayObstacle-v0": 1500,
}


def register_envs() -> None:
    """Register the four environments with Gymnasium (idempotent).

    Each registration carries ``max_episode_steps`` (:data:`MAX_EPISODE_STEPS`, the steps
    of the environment's default ``time_limit``), so ``gymnasium.make`` adds Gymnasium's
    ``TimeLimit``.  The environments also end an episode at their own ``time_limit`` (with
    ``info["reason"] == "time limit"``) when stepped unwrapped; to change the limit through
    ``gymnasium.make``, give ``max_episode_steps`` with ``time_limit``.  Each also has a
    vector entry point (:data:`VECTOR_ENTRY_POINTS`): N robots stepped in one call.
    """
    import gymnasium

    for env_id, entry in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id,
                entry_point=entry,
                vector_entry_point=VECTOR_ENTRY_POINTS[env_id],
                max_episode_steps=MAX_EPISODE_STEPS[env_id],
            )
