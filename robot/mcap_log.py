"""MCAP logs of runs, in Foxglove's JSON schemas plus the project's own.

Topics (JSON messages, schemas under ``robot/schemas``):

=============  =========================  =============================================
topic          schema                     content
=============  =========================  =============================================
/world         foxglove.SceneUpdate       the map (walls, obstacles), once per world
/tf            foxglove.FrameTransform    world -> base_link, every control step
/pose          foxglove.PoseInFrame       the robot's pose in ``world``
/scan          foxglove.LaserScan         the laser scan in ``base_link``
/stimuli       fuzzy_skills.Stimuli       the observation, by variable name
/responses     fuzzy_skills.Responses     the command, by variable name
/sru_firing    fuzzy_skills.SruFiring     a skill's SRU firing strengths (skills only)
/events        foxglove.Log               episode starts and ends
=============  =========================  =============================================

Writing: :class:`McapLogger` writes to ``<path>.part`` and renames it to ``<path>`` when
closed, so an existing log is only ever replaced by a complete one (the rule for a run
that raises or is interrupted is in the class's docstring).

What a kill keeps: the mcap writer holds the current chunk in memory and writes it whole;
the logger passes every write straight to the operating system and closes the chunk when
its records exceed ``chunk_size`` bytes (default 64 KiB = 65,536 bytes, uncompressed),
after every ``flush_steps`` control steps of an episode (default 10 = 1 s of simulated
time) and at every episode's end.  A run killed with SIGKILL therefore loses at most one
chunk: the messages logged since the last closed chunk, which are never more than
``chunk_size`` bytes of records plus one record, and never more than ``flush_steps``
steps together with the episode's start before them.  At the defaults that is at most
66 messages: 10 steps of 6 (``/tf``, ``/pose``, ``/scan``, ``/stimuli``, ``/responses``,
``/sru_firing``) and an episode's start (``/world``, ``/events`` and the first state's
4).  Everything in closed chunks survives the kill, in order, so the recovered file's
messages are a prefix of the run's.
:func:`recover` rewrites such a file
into a valid one.  :func:`summarise` counts topics and messages of a complete or broken
file.  Times: successive episodes are laid end to end on one clock (1 s apart), so log
times increase through the file.
"""

from __future__ import annotations

import json
import logging
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import IO, Any

import numpy as np

from rulebase.errors import FormatError

__all__ = [
    "SCHEMA_NAMES",
    "TOPICS",
    "McapLogger",
    "McapSummary",
    "load_schema",
    "recover",
    "summarise",
    "validate_file",
]

TOPICS: dict[str, str] = {
    "/world": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransform",
    "/pose": "foxglove.PoseInFrame",
    "/scan": "foxglove.LaserScan",
    "/stimuli": "fuzzy_skills.Stimuli",
    "/responses": "fuzzy_skills.Responses",
    "/sru_firing": "fuzzy_skills.SruFiring",
    "/active_skill": "fuzzy_skills.ActiveSkill",
    "/events": "foxglove.Log",
}
SCHEMA_NAMES = tuple(sorted(set(TOPICS.values())))
_log = logging.getLogger(__name__)
_LEVELS = {"debug": 1, "info": 2, "warning": 3, "error": 4, "fatal": 5}


def load_schema(name: str) -> bytes:
    """The JSON Schema text of ``name`` (e.g. ``"foxglove.LaserScan"``)."""
    if name not in SCHEMA_NAMES:
        raise ValueError(f"schema: expected one of {list(SCHEMA_NAMES)}, but got {name!r}")
    return resources.files("robot").joinpath("schemas", f"{name}.json").read_bytes()


def _stamp(t: float) -> dict[str, int]:
    ns = round(t * 1e9)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _quat(theta: float) -> dict[str, float]:
    return {"x": 0.0, "y": 0.0, "z": math.sin(0.5 * theta), "w": math.cos(0.5 * theta)}


def _pose(x: float, y: float, theta: float) -> dict[str, Any]:
    return {"position": {"x": x, "y": y, "z": 0.0}, "orientation": _quat(theta)}


def _finite(v: float, limit: float = 1e300) -> float:
    """Clamp for JSON (``allow_nan=False`` refuses NaN and infinities)."""
    v = float(v)
    if math.isnan(v):
        raise ValueError("MCAP message: expected finite numbers, but got NaN")
    return min(max(v, -limit), limit)


class _FlushingFile:
    """A binary file whose every write goes straight to the operating system.

    The mcap writer writes a chunk and its message indexes with a few ``write`` calls; a
    buffered file would keep them in the process, where a SIGKILL loses them.
    """

    def __init__(self, f: IO[bytes]) -> None:
        self._f = f

    def write(self, data: bytes) -> int:
        n = self._f.write(data)
        self._f.flush()
        return n

    def tell(self) -> int:
        return self._f.tell()

    def flush(self) -> None:
        self._f.flush()


class McapLogger:
    """A context manager writing a run to an MCAP file.

    The log is written to ``<path>.part`` (beside ``path``, where a killed run's partial
    log can be found and given to ``fuzzy-skills mcap-recover``) and renamed to ``path``
    when the log is closed normally (:meth:`close`, or the end of a ``with`` block), so an
    existing file at ``path`` is replaced by a complete log or not at all.  If the ``with``
    block raises (an error, or ``KeyboardInterrupt`` from Ctrl-C), the log is still
    finished as a valid MCAP file (summary, statistics and indexes), but it is kept as
    ``<path>.part`` and ``path`` is left untouched: the run did not end, and its log must
    not pass for a finished one.  A ``.part`` log that holds no message is removed.
    A ``<path>.part`` left by an earlier run is never overwritten (a FileExistsError says
    to recover or remove it).

    What a kill loses: a chunk is closed (written and passed to the operating system)
    when its records exceed ``chunk_size`` bytes, after every ``flush_steps`` control steps
    and at the end of every episode, so a SIGKILL loses at most the one chunk in memory:
    the messages since the last closed chunk.

    Parameters
    ----------
    path : str or Path
        The finished log's name.
    chunk_size : int
        Bytes of (uncompressed) records after which a chunk is closed.
    compression : {"zstd", "lz4", "none"}
    flush_steps : int or None
        Close the chunk after this many control steps (:meth:`log_step` calls) as well;
        None: on size and episode ends only.

    Attributes
    ----------
    path : Path
        The finished log's name.
    part_path : Path
        The name written while the log is open (``<path>.part``).
    message_count : int
        Messages written so far.

    Examples
    --------
    >>> import tempfile, os
    >>> from robot.envs import make_env
    >>> from robot.demonstrators import HallwayDemonstrator
    >>> from robot.simulate import run_episode
    >>> path = os.path.join(tempfile.mkdtemp(), "run.mcap")
    >>> with McapLogger(path) as log:
    ...     _ = run_episode(HallwayDemonstrator(0), make_env("hallway"), seed=0,
    ...                     options={"start_angle_deg": 30}, logger=log, max_steps=20)
    >>> summarise(path).channel_counts["/scan"]   # the start and 20 steps
    21
    >>> os.path.exists(path + ".part")
    False
    """

    def __init__(
        self,
        path: str | Path,
        chunk_size: int = 64 * 1024,
        compression: str = "zstd",
        flush_steps: int | None = 10,
    ) -> None:
        from mcap.writer import CompressionType, Writer

        from rulebase.files import check_output

        comp = {
            "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
        }
        if compression not in comp:
            raise ValueError(
                f"compression: expected one of {sorted(comp)}, but got {compression!r}"
            )
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise ValueError(f"chunk_size: expected bytes >= 1, but got {chunk_size!r}")
        if flush_steps is not None and (
            isinstance(flush_steps, bool) or not isinstance(flush_steps, int) or flush_steps < 1
        ):
            raise ValueError(f"flush_steps: expected steps >= 1 or None, but got {flush_steps!r}")
        self.path = check_output(path, what="mcap log")
        self.part_path = self.path.with_name(self.path.name + ".part")
        check_output(self.part_path, what="mcap log")
        try:
            raw = open(self.part_path, "xb")  # closed in _finish
        except FileExistsError:
            raise FileExistsError(
                f"mcap log: expected no unfinished log at {str(self.part_path)!r} (an "
                "earlier run's; recover it with `fuzzy-skills mcap-recover "
                f"{self.part_path} OUT.mcap` or remove it), but it exists"
            ) from None
        self._raw = raw
        try:
            self._writer = Writer(
                _FlushingFile(raw), chunk_size=chunk_size, compression=comp[compression]
            )
            self._writer.start(profile="", library="fuzzy-skills")
        except BaseException:
            raw.close()
            self.part_path.unlink()
            raise
        self._flush_steps = flush_steps
        self._steps = 0
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._offset = 0.0
        self._last = 0.0
        self._world_id: int | None = None
        self.message_count = 0
        self._closed = False

    # ------------------------------------------------------------ plumbing
    def __enter__(self) -> McapLogger:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        self._finish(complete=exc_type is None)

    def close(self) -> None:
        """Finish the log and rename it to :attr:`path` (idempotent)."""
        self._finish(complete=True)

    def _finish(self, complete: bool) -> None:
        """Write the summary and close the file; rename it into place if ``complete``."""
        if self._closed:
            return
        self._closed = True
        try:
            self._writer.finish()
        except BaseException:
            self._raw.close()
            raise
        self._raw.close()
        if complete:
            self.part_path.replace(self.path)
        elif self.message_count == 0:
            self.part_path.unlink()
        else:
            _log.warning("%s: the run did not end; its log is kept as %s",
                         self.path, self.part_path)

    def _channel(self, topic: str) -> int:
        cid = self._channels.get(topic)
        if cid is None:
            name = TOPICS[topic]
            sid = self._schemas.get(name)
            if sid is None:
                sid = self._writer.register_schema(
                    name=name, encoding="jsonschema", data=load_schema(name)
                )
                self._schemas[name] = sid
            cid = self._writer.register_channel(topic=topic, message_encoding="json", schema_id=sid)
            self._channels[topic] = cid
        return cid

    def write(self, topic: str, message: dict[str, Any], t: float) -> None:
        """Write one message on ``topic`` (one of :data:`TOPICS`) at log time ``t`` (s)."""
        if self._closed:
            raise ValueError(f"McapLogger: expected an open log, but {self.path} is closed")
        ns = round(t * 1e9)
        data = json.dumps(message, allow_nan=False, separators=(",", ":")).encode()
        self._writer.add_message(self._channel(topic), log_time=ns, data=data, publish_time=ns)
        self.message_count += 1
        self._last = max(self._last, t)

    def log(self, text: str, level: str = "info", t: float | None = None) -> None:
        """A ``foxglove.Log`` event on ``/events``."""
        t = self._last if t is None else t
        self.write(
            "/events",
            {
                "timestamp": _stamp(t),
                "level": _LEVELS[level],
                "message": text,
                "name": "fuzzy-skills",
                "file": "",
                "line": 0,
            },
            t,
        )

    # ------------------------------------------------------------ content
    def log_world(self, world: Any, t: float) -> None:
        """The map as a ``foxglove.SceneUpdate`` (walls and obstacle outlines)."""
        from .plotting import world_polylines

        lines = []
        for poly in world_polylines(world):
            lines.append(
                {
                    "type": 0,
                    "pose": _pose(0.0, 0.0, 0.0),
                    "thickness": 0.03,
                    "scale_invariant": False,
                    "points": [{"x": float(px), "y": float(py), "z": 0.0} for px, py in poly],
                    "color": {"r": 0.1, "g": 0.1, "b": 0.1, "a": 1.0},
                    "colors": [],
                    "indices": [],
                }
            )
        entity = {
            "timestamp": _stamp(t),
            "frame_id": "world",
            "id": f"world/{world.name}",
            "lifetime": {"sec": 0, "nsec": 0},
            "frame_locked": False,
            "metadata": [{"key": "world", "value": world.name}],
            "arrows": [],
            "cubes": [],
            "spheres": [],
            "cylinders": [],
            "lines": lines,
            "triangles": [],
            "texts": [],
            "models": [],
        }
        self.write("/world", {"deletions": [], "entities": [entity]}, t)

    def start_episode(self, env: Any, options: dict[str, Any]) -> None:
        """Mark an episode's start (and log its world the first time) at the current pose."""
        self._offset = self._last + (1.0 if self.message_count else 0.0)
        self._steps = 0
        if self._world_id != id(env.world):
            self.log_world(env.world, self._offset)
            self._world_id = id(env.world)
        opts = json.dumps(options, sort_keys=True, default=str)
        self.log(f"episode start: task {env.task}, options {opts}", t=self._offset)
        self._log_state(env, None, None, None)

    def log_step(self, env: Any, action: Any, firing: Any = None, skill: Any = None,
                 active: str | None = None) -> None:
        """Log the state after a step: tf, pose, scan, stimuli, the command, SRU firing and
        (``active``, the name of the skill that gave the command) the active skill."""
        self._log_state(env, action, firing, skill)
        if active is not None:
            self.write("/active_skill", {"timestamp": _stamp(self._offset + env.sim.time),
                                         "skill": str(active)}, self._offset + env.sim.time)
        self._steps += 1
        if self._flush_steps is not None and self._steps % self._flush_steps == 0:
            self._writer.flush()

    def end_episode(self, env: Any, success: bool, failure: bool, reason: str) -> None:
        outcome = "success" if success else ("failure" if failure else "truncated")
        self.log(
            f"episode end: {outcome} ({reason}) after {env.sim.time:.1f} s",
            level="info" if success else "warning",
            t=self._offset + env.sim.time,
        )
        self._writer.flush()

    def _log_state(self, env: Any, action: Any, firing: Any, skill: Any) -> None:
        t = self._offset + env.sim.time
        ts = _stamp(t)
        x, y, th = env.sim.pose
        self.write(
            "/tf",
            {
                "timestamp": ts,
                "parent_frame_id": "world",
                "child_frame_id": "base_link",
                "translation": {"x": x, "y": y, "z": 0.0},
                "rotation": _quat(th),
            },
            t,
        )
        self.write("/pose", {"timestamp": ts, "frame_id": "world", "pose": _pose(x, y, th)}, t)
        spec = env.caster.spec
        self.write(
            "/scan",
            {
                "timestamp": ts,
                "frame_id": "base_link",
                "pose": _pose(spec.mount_x, 0.0, 0.0),
                "start_angle": -0.5 * spec.fov,
                "end_angle": 0.5 * spec.fov,
                "ranges": np.round(env.ranges, 4).tolist(),
                "intensities": [],
            },
            t,
        )
        obs = env._obs
        self.write(
            "/stimuli",
            {
                "timestamp": ts,
                "values": {v.name: _finite(o) for v, o in zip(env.stimuli, obs, strict=True)},
                "units": {v.name: v.unit for v in env.stimuli},
            },
            t,
        )
        if action is not None:
            a = np.asarray(action, dtype=np.float64)
            self.write(
                "/responses",
                {
                    "timestamp": ts,
                    "values": {v.name: _finite(o) for v, o in zip(env.responses, a, strict=True)},
                    "units": {v.name: v.unit for v in env.responses},
                },
                t,
            )
        if firing is not None and skill is not None:
            f = np.clip(np.asarray(firing, dtype=np.float64), 0.0, 1.0)
            names = [s.name for s in skill.srus]
            self.write(
                "/sru_firing",
                {
                    "timestamp": ts,
                    "skill": skill.name,
                    "firing": {n: float(v) for n, v in zip(names, f, strict=True)},
                    "winner": names[int(np.argmax(f))],
                },
                t,
            )


# ---------------------------------------------------------------------- reading
@dataclass(frozen=True, slots=True)
class McapSummary:
    """Topics and counts of an MCAP file.

    Attributes
    ----------
    complete : bool
        The file has its summary section (it was closed properly).
    message_count : int
    channel_counts : dict of str to int
        Messages per topic.
    schemas : dict of str to str
        Schema name per topic.
    start_time, end_time : float
        Log times of the first and last message (s).
    """

    complete: bool
    message_count: int
    channel_counts: dict[str, int]
    schemas: dict[str, str]
    start_time: float
    end_time: float

    def __str__(self) -> str:
        head = (
            f"{'complete' if self.complete else 'INCOMPLETE (no summary; counted by streaming)'}: "
            f"{self.message_count} messages, {self.start_time:.3f} s .. {self.end_time:.3f} s"
        )
        rows = [
            f"  {topic:<14} {self.schemas.get(topic, '?'):<28} {n:>8}"
            for topic, n in sorted(self.channel_counts.items())
        ]
        return "\n".join([head, *rows])


def _stream(path: str | Path, validate_crcs: bool = True) -> tuple[list[Any], bool]:
    """All records readable from the start of the file, and whether it ended at a Footer."""
    from mcap.exceptions import McapError
    from mcap.records import Footer
    from mcap.stream_reader import StreamReader

    out: list[Any] = []
    ended = False
    with open(path, "rb") as f:
        try:
            for rec in StreamReader(f, validate_crcs=validate_crcs).records:
                out.append(rec)
                if isinstance(rec, Footer):
                    ended = True
        except McapError as exc:
            _log.debug("%s: stream ends with %s", path, exc)
        except Exception as exc:  # a truncated chunk also raises zstd or struct errors
            _log.debug("%s: stream ends with %r", path, exc)
    return out, ended


def summarise(path: str | Path) -> McapSummary:
    """Topics, schemas and message counts of ``path`` (a broken file is streamed)."""
    from mcap.records import Channel, Message, Schema

    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"mcap file: expected an existing file, but got {str(p)!r}")
    with open(p, "rb") as f:
        magic = f.read(8)
    if magic != b"\x89MCAP0\r\n":
        raise FormatError(f"{p}: expected an MCAP file (magic 0x89 MCAP0), but got {magic!r}")
    records, ended = _stream(p, validate_crcs=True)
    schemas = {r.id: r.name for r in records if isinstance(r, Schema)}
    channels = {r.id: r for r in records if isinstance(r, Channel)}
    counts: dict[str, int] = {}
    t0, t1 = math.inf, -math.inf
    n = 0
    for r in records:
        if isinstance(r, Message):
            topic = channels[r.channel_id].topic
            counts[topic] = counts.get(topic, 0) + 1
            t0, t1 = min(t0, r.log_time), max(t1, r.log_time)
            n += 1
    topic_schema = {c.topic: schemas.get(c.schema_id, "?") for c in channels.values()}
    return McapSummary(
        ended, n, counts, topic_schema, 0.0 if n == 0 else t0 / 1e9, 0.0 if n == 0 else t1 / 1e9
    )


def recover(broken: str | Path, out: str | Path, chunk_size: int = 64 * 1024) -> int:
    """Rewrite the readable part of a (killed) MCAP file into a valid file.

    Schemas, channels and every message readable from the start are copied (a truncated
    last chunk is lost); ``out`` is written whole or not at all (a temporary name beside
    it, renamed into place when complete).  Returns the number of messages written.
    """
    from mcap.records import Channel, Message, Schema
    from mcap.writer import Writer

    from rulebase.files import atomic_path, check_output

    if Path(broken).resolve() == Path(out).resolve():
        raise ValueError(
            f"mcap-recover: expected an output other than the input, but got {str(out)!r}"
        )
    summarise(broken)  # checks existence and magic
    check_output(out, what="mcap-recover output")
    records, _ = _stream(broken, validate_crcs=True)
    n = 0
    with atomic_path(out) as tmp, open(tmp, "wb") as f:
        w = Writer(f, chunk_size=chunk_size)
        w.start(profile="", library="fuzzy-skills recover")
        sid: dict[int, int] = {}
        cid: dict[int, int] = {}
        for r in records:
            if isinstance(r, Schema) and r.id not in sid:
                sid[r.id] = w.register_schema(name=r.name, encoding=r.encoding, data=r.data)
            elif isinstance(r, Channel) and r.id not in cid:
                cid[r.id] = w.register_channel(
                    topic=r.topic,
                    message_encoding=r.message_encoding,
                    schema_id=sid.get(r.schema_id, 0),
                    metadata=dict(r.metadata),
                )
            elif isinstance(r, Message) and r.channel_id in cid:
                w.add_message(
                    cid[r.channel_id],
                    log_time=r.log_time,
                    data=r.data,
                    publish_time=r.publish_time,
                    sequence=r.sequence,
                )
                n += 1
        w.finish()
    return n


def validate_file(path: str | Path, schemas: bool = True) -> int:
    """Check a file: CRCs on, read fully through the index and by streaming to the Footer,
    counts equal to the statistics, and (``schemas=True``) every message valid against its
    JSON Schema.  Returns the message count; raises :class:`FormatError` otherwise.
    """
    from mcap.reader import make_reader

    counts: dict[str, int] = {}
    validators: dict[int, Any] = {}
    try:
        with open(path, "rb") as f:
            reader = make_reader(f, validate_crcs=True)
            stats = reader.get_summary().statistics
            for schema, channel, message in reader.iter_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                if schemas:
                    v = validators.get(schema.id)
                    if v is None:
                        import jsonschema

                        spec = json.loads(schema.data)
                        cls = jsonschema.validators.validator_for(
                            spec, default=jsonschema.Draft202012Validator
                        )
                        v = validators[schema.id] = cls(spec)
                    err = next(iter(v.iter_errors(json.loads(message.data))), None)
                    if err is not None:
                        raise FormatError(
                            f"{path}: message on {channel.topic} at {message.log_time} ns: "
                            "expected it "
                            f"to match {schema.name}, but {err.message}"
                        )
    except FormatError:
        raise
    except Exception as exc:  # McapError, CRC errors, zstd/lz4 errors on corrupt chunks
        raise FormatError(
            f"{path}: expected a valid MCAP file, but reading failed: {exc!r}"
        ) from exc
    total = sum(counts.values())
    if stats is None or stats.message_count != total:
        raise FormatError(
            f"{path}: expected {getattr(stats, 'message_count', None)} messages from "
            f"the statistics, but read {total}"
        )
    records, ended = _stream(path, validate_crcs=True)
    from mcap.records import Message

    streamed = sum(isinstance(r, Message) for r in records)
    if not ended or streamed != total:
        raise FormatError(
            f"{path}: expected streaming to reach the Footer with {total} messages, "
            f"but got {streamed} (footer: {ended})"
        )
    return total
