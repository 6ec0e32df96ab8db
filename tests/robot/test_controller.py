"""The controller that runs outside the simulator."""

from __future__ import annotations

import subprocess
import sys
from importlib import resources

import numpy as np
import pytest

from robot.controller import SkillController
from rulebase.io import load_skill

SKILL = resources.files("rulebase") / "examples" / "hallway_example.rules"


def test_importing_the_controller_imports_no_simulator():
    code = ("import sys, robot.controller; "
            "print('pymunk' in sys.modules, 'rclpy' in sys.modules, 'rosbags' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == ["False", "False", "False"]


@pytest.mark.parametrize("heading", ["odom", "scan"])
def test_the_controller_gives_the_simulation_policy_s_commands(heading):
    from robot.envs import make_env
    from robot.simulate import as_policy

    skill = load_skill(SKILL)
    env = make_env("hallway", heading_noise=0.0)
    policy, _, _ = as_policy(skill, env)
    ctl = SkillController(skill, heading=heading)
    obs, _ = env.reset(seed=0, options={"start_angle_deg": 30})
    angles = env.caster.spec.beam_angles()
    for _ in range(30):
        x, y, th = env.sim.pose
        a = policy(obs)
        c = ctl(env.ranges, angles, pose=(x, y, th))
        if heading == "odom":
            assert c == pytest.approx((a[0], a[1]), abs=1e-12)
        else:  # the heading from the walls, within a degree or so of the pose's
            assert c == pytest.approx((a[0], a[1]), abs=0.15)
        obs, *_ = env.step(a)


def test_the_controller_refuses_what_it_cannot_use():
    skill = load_skill(SKILL)
    ctl = SkillController(skill)
    with pytest.raises(ValueError, match="pose: expected"):
        ctl(np.ones(181), np.radians(np.arange(-90, 91)))
    with pytest.raises(ValueError, match="heading: expected"):
        SkillController(skill, heading="gps")
