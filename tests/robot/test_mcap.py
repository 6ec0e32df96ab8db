"""MCAP logs: schemas, CRCs, a killed writer and its recovery."""

import json
import os
import signal
import subprocess
import sys

import jsonschema
import pytest
from mcap.reader import make_reader

from robot.demonstrators import HallwayDemonstrator, OrbitFollower
from robot.envs import make_env
from robot.mcap_log import (
    SCHEMA_NAMES,
    TOPICS,
    McapLogger,
    load_schema,
    recover,
    summarise,
    validate_file,
)
from robot.simulate import run_episode
from rulebase import SRU, Gaussian, Skill
from rulebase.errors import FormatError


def _skill(env):
    d, h = env.stimuli
    turn, _speed = env.responses
    return Skill(
        "orbit",
        (d, h),
        (turn,),
        (
            SRU((Gaussian(0.5, 0.3), Gaussian(0.0, 1.0)), (Gaussian(0.3, 0.2),), "close"),
            SRU((Gaussian(1.2, 0.3), Gaussian(0.0, 1.0)), (Gaussian(-0.6, 0.2),), "far"),
        ),
    )


def test_every_message_validates_and_crcs_check(tmp_path):
    path = tmp_path / "run.mcap"
    with McapLogger(path) as log:
        env = make_env("hallway")
        run_episode(
            HallwayDemonstrator(0),
            env,
            seed=0,
            options={"start_angle_deg": 30},
            logger=log,
            max_steps=40,
        )
        env = make_env("circle")
        run_episode(
            _skill(env), env, seed=0, options={"start_angle_deg": 0}, logger=log, max_steps=30
        )
    validators = {
        n: jsonschema.Draft202012Validator(json.loads(load_schema(n))) for n in SCHEMA_NAMES
    }
    seen = {}
    last = -1
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            assert TOPICS[channel.topic] == schema.name
            assert json.loads(schema.data) == json.loads(load_schema(schema.name))
            validators[schema.name].validate(json.loads(message.data))
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            assert message.log_time >= last
            last = message.log_time
    assert set(seen) == set(TOPICS)  # all eight topics, the SRU firing from the skill run
    assert seen["/scan"] == 41 + 31 and seen["/sru_firing"] == 30 and seen["/world"] == 2
    assert validate_file(path) == sum(seen.values())
    s = summarise(path)
    assert s.complete and s.message_count == sum(seen.values()) and s.channel_counts == seen


def test_a_corrupted_file_fails_the_checks(tmp_path):
    path = tmp_path / "run.mcap"
    with McapLogger(path) as log:
        run_episode(HallwayDemonstrator(0), make_env("hallway"), seed=0, logger=log, max_steps=60)
    data = bytearray(path.read_bytes())
    data[len(data) // 3] ^= 0xFF
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(FormatError):
        validate_file(bad)
    with pytest.raises(FormatError, match="magic"):
        (tmp_path / "x.mcap").write_bytes(b"not an mcap file")
        summarise(tmp_path / "x.mcap")


_WRITER = r"""
import sys
from robot.demonstrators import OrbitFollower
from robot.envs import make_env
from robot.mcap_log import McapLogger
from robot.simulate import run_episode

class Counting:
    def __init__(self, log):
        self.log = log
    def __getattr__(self, name):
        return getattr(self.log, name)
    def log_step(self, *a, **k):
        self.log.log_step(*a, **k)
        print(self.log.message_count, flush=True)

log = McapLogger(sys.argv[1])
env = make_env("circle", laps=1000, time_limit=1e6)
run_episode(OrbitFollower(0), env, seed=0, logger=Counting(log))
"""


def test_a_killed_writer_keeps_99_percent_and_recovers(tmp_path):
    path = tmp_path / "killed.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-c", _WRITER, str(path)], stdout=subprocess.PIPE, text=True
    )
    last = 0
    try:
        for line in proc.stdout:
            last = int(line)
            if last >= 15000:
                break
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    rest = proc.stdout.read().split()
    last = int(rest[-1]) if rest else last  # counts printed before the kill landed
    assert proc.returncode == -signal.SIGKILL and last >= 15000
    broken = summarise(path)
    assert not broken.complete
    assert broken.message_count >= 0.99 * last
    with pytest.raises(FormatError):
        validate_file(path, schemas=False)
    fixed = tmp_path / "fixed.mcap"
    n = recover(path, fixed)
    assert n == broken.message_count
    assert validate_file(fixed) == n
    assert summarise(fixed).channel_counts == broken.channel_counts


def test_logger_refuses_writes_after_close(tmp_path):
    log = McapLogger(tmp_path / "a.mcap")
    log.log("hello")
    log.close()
    log.close()
    with pytest.raises(ValueError, match="closed"):
        log.log("again")
    assert summarise(tmp_path / "a.mcap").channel_counts == {"/events": 1}


def test_orbit_follower_run_logs_responses(tmp_path):
    with McapLogger(tmp_path / "o.mcap") as log:
        run_episode(OrbitFollower(1), make_env("ellipse"), seed=1, logger=log, max_steps=10)
    assert summarise(tmp_path / "o.mcap").channel_counts["/responses"] == 10
