"""MCAP logs: schemas, CRCs, a killed writer and its recovery."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import jsonschema
import numpy as np
import pytest
from mcap.reader import make_reader

from robot.demonstrators import HallwayDemonstrator, OrbitFollower
from robot.envs import make_env
from robot.mcap_log import (
    SCHEMA_NAMES,
    TOPICS,
    McapLogger,
    _stream,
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
    # all topics but /active_skill (a composite's: test_cli_sim), the SRU firing from the skill run
    assert set(seen) == set(TOPICS) - {"/active_skill"}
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


ROOT = Path(__file__).resolve().parents[2]
SKILL = ROOT / "rulebase" / "examples" / "hallway_refined_8.rules"
SIMULATE = ["simulate", str(SKILL), "--task", "hallway", "--straight", "--start-angle", "30",
            "--seed", "0"]
#: The CLI with a tap that prints the logger's message count after every step.
_TAPPED = r"""
import sys
from robot import mcap_log
from robot.cli import main

_step = mcap_log.McapLogger.log_step

def log_step(self, *a, **k):
    _step(self, *a, **k)
    print(self.message_count, flush=True)

mcap_log.McapLogger.log_step = log_step
sys.exit(main(sys.argv[1:]))
"""
#: At the defaults a chunk holds at most 10 steps of 6 messages and an episode's start.
MAX_LOSS = 66


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}


def _messages(path) -> list[tuple[str, int, bytes]]:
    """(topic, log time, data) of every message readable from the start of ``path``."""
    from mcap.records import Channel, Message

    records, _ = _stream(path)
    topics = {r.id: r.topic for r in records if isinstance(r, Channel)}
    return [(topics[r.channel_id], r.log_time, r.data) for r in records
            if isinstance(r, Message)]


def _chunk_ends(path) -> list[int]:
    """Message counts at the end of each chunk of a complete file."""
    from mcap.records import Message, MessageIndex

    ends, n, prev = [], 0, None
    for r in _stream(path)[0]:
        if isinstance(r, Message):
            n += 1
        elif isinstance(r, MessageIndex) and not isinstance(prev, MessageIndex):
            ends.append(n)  # a chunk's message indexes follow it
        prev = r
    return ends


@pytest.fixture(scope="module")
def complete_run(tmp_path_factory):
    """The simulate run without a kill: its messages and its chunks' ends."""
    path = tmp_path_factory.mktemp("complete") / "run.mcap"
    subprocess.run([sys.executable, "-m", "robot", *SIMULATE, "--mcap", str(path)],
                   env=_env(), check=True, capture_output=True, timeout=120)
    assert not path.with_name("run.mcap.part").exists()
    return _messages(path), _chunk_ends(path)


def _recovered(part, tmp_path):
    assert not part.with_name(part.name.removesuffix(".part")).exists()
    broken = summarise(part)
    assert not broken.complete
    fixed = tmp_path / "fixed.mcap"
    n = recover(part, fixed)
    assert n == broken.message_count and validate_file(fixed) == n
    return _messages(fixed)


@pytest.mark.parametrize("kill_at", [30, 500, 1500])
def test_a_killed_simulate_loses_at_most_one_chunk(tmp_path, complete_run, kill_at):
    messages, ends = complete_run
    assert kill_at < len(messages) - MAX_LOSS  # the kill lands before the run ends
    out = tmp_path / "run.mcap"
    proc = subprocess.Popen([sys.executable, "-c", _TAPPED, *SIMULATE, "--mcap", str(out)],
                            stdout=subprocess.PIPE, text=True, env=_env())
    last = 0
    try:
        for line in proc.stdout:
            last = int(line)
            if last >= kill_at:
                break
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    counts = [int(w) for w in proc.stdout.read().split() if w.isdigit()]
    last = max([last, *counts])  # counts printed before the kill landed
    assert proc.returncode == -signal.SIGKILL and kill_at <= last < len(messages)
    got = _recovered(out.with_name("run.mcap.part"), tmp_path)
    assert got == messages[: len(got)]  # an exact prefix: topic, log time and data
    # every chunk closed before the last count was printed is kept: the loss is what had
    # been logged since the last closed chunk, at most one chunk
    assert len(got) in ends
    assert len(got) >= max([e for e in ends if e <= last], default=0)
    assert last - len(got) <= MAX_LOSS


def test_a_killed_simulate_at_a_file_size_recovers_a_prefix(tmp_path, complete_run):
    """The plain command, killed when its ``.part`` log reaches 100 kB."""
    messages, ends = complete_run
    out = tmp_path / "run.mcap"
    part = out.with_name("run.mcap.part")
    proc = subprocess.Popen([sys.executable, "-m", "robot", *SIMULATE, "--mcap", str(out)],
                            stdout=subprocess.DEVNULL, env=_env())
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            if part.exists() and part.stat().st_size >= 100_000:
                break
            time.sleep(0.002)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    got = _recovered(part, tmp_path)
    assert 0 < len(got) < len(messages) and len(got) in ends
    assert got == messages[: len(got)]


def test_the_log_on_disk_trails_the_run_by_at_most_one_chunk(tmp_path):
    """Read while the logger is open: what a kill would leave."""
    path = tmp_path / "run.mcap"
    part = tmp_path / "run.mcap.part"
    env = make_env("hallway")
    with McapLogger(path) as log:
        steps = 0

        class Tap:
            def __getattr__(self, name):
                return getattr(log, name)

            def log_step(self, *a, **k):
                nonlocal steps
                log.log_step(*a, **k)
                steps += 1
                on_disk = summarise(part).message_count
                assert 0 <= log.message_count - on_disk <= MAX_LOSS
                if steps % 10 == 0:
                    assert on_disk == log.message_count

        run_episode(_skill_hallway(env), env, seed=0, options={"start_angle_deg": 30},
                    logger=Tap(), max_steps=45)
        assert steps == 45
    assert not part.exists() and summarise(path).complete


def _skill_hallway(env):
    from rulebase.io import load_skill

    return load_skill(SKILL)


def test_an_existing_log_is_replaced_only_by_a_complete_one(tmp_path):
    path = tmp_path / "run.mcap"
    with McapLogger(path) as log:
        run_episode(HallwayDemonstrator(0), make_env("hallway"), seed=0, logger=log, max_steps=5)
    before = path.read_bytes()
    # the run fails before its first message: no file is left, the old log is kept
    with pytest.raises(ValueError, match="options"), McapLogger(path) as log:
        run_episode(HallwayDemonstrator(0), make_env("hallway"), seed=0, logger=log,
                    options={"no_such_option": 1})
    assert path.read_bytes() == before and sorted(os.listdir(tmp_path)) == ["run.mcap"]
    # Ctrl-C during the run: a valid log of what ran, kept as .part beside the old one
    calls = 0

    def interrupted(obs):
        nonlocal calls
        calls += 1
        if calls > 12:
            raise KeyboardInterrupt
        return np.array([0.0, 0.3])

    with pytest.raises(KeyboardInterrupt), McapLogger(path) as log:
        run_episode(interrupted, make_env("hallway"), seed=0, logger=log)
    assert path.read_bytes() == before
    part = tmp_path / "run.mcap.part"
    assert validate_file(part) == 2 + 4 + 12 * 5  # world, start event, start state, 12 steps
    # an unfinished log is never overwritten
    with pytest.raises(FileExistsError, match="mcap-recover"):
        McapLogger(path)
    assert validate_file(part) == 66 and path.read_bytes() == before


def test_recover_writes_its_output_whole_or_not_at_all(tmp_path, monkeypatch):
    path = tmp_path / "run.mcap"
    with McapLogger(path) as log:
        run_episode(HallwayDemonstrator(0), make_env("hallway"), seed=0, logger=log, max_steps=30)
    out = tmp_path / "out.mcap"
    out.write_bytes(b"keep me")
    from mcap.writer import Writer

    def broken(self, *a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(Writer, "finish", broken)
    with pytest.raises(OSError, match="disk full"):
        recover(path, out)
    assert out.read_bytes() == b"keep me"
    assert sorted(os.listdir(tmp_path)) == ["out.mcap", "run.mcap"]
    monkeypatch.undo()
    assert recover(path, out) == validate_file(out) == summarise(path).message_count
    with pytest.raises(ValueError, match="other than the input"):
        recover(path, path)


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
