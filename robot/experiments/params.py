"""The typed parts of the experiments' configs: the parameters an experiment gives a
learner, a demonstrator, an environment or an episode's reset.

Each part is a frozen, hashable dataclass whose fields are the keyword arguments of the
thing it configures; a field left :data:`UNSET` is not passed, so that thing's own default
applies.  :meth:`Part.as_dict` gives the fields that were set (the keyword arguments, and
the config's entry in ``summary.json``); :meth:`Part.of` builds a part from such a dict
(the path of ``dataclasses.replace(config, learner={...})`` and of JSON overrides).  The
fields set are checked against the part's declared table (:mod:`rulebase.constraints`): their
types here, their ranges by the thing configured.

Examples
--------
>>> p = LearnerParams(overlap=1.0)
>>> p.as_dict(), LearnerParams.of({"overlap": 1.0}) == p, hash(p) == hash(LearnerParams.of(p))
({'overlap': 1.0}, True, True)
>>> dict(**p)
{'overlap': 1.0}
"""

from __future__ import annotations

import dataclasses
import enum
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, TypeVar

from rulebase.constraints import Boolean, Custom, Interval, Options, ParameterError, check, describe
from rulebase.inference import AND_OPS
from rulebase.learning import METHODS

from ..world import HEADING_AXES

__all__ = [
    "UNSET",
    "CircleEnvParams",
    "HallwayDemonstratorParams",
    "HallwayParams",
    "HallwayWorldParams",
    "LearnerParams",
    "ObstacleEnvParams",
    "OrbitDemonstratorParams",
    "Part",
    "ResetOptions",
    "Unset",
    "params_of",
    "part",
    "sequence_of",
]


class Unset(enum.Enum):
    """The type of :data:`UNSET`."""

    UNSET = "UNSET"

    def __repr__(self) -> str:
        return "UNSET"


#: A field not given: the configured thing's own default applies.
UNSET: Literal[Unset.UNSET] = Unset.UNSET

_P = TypeVar("_P", bound="Part")

_NUMBER = Interval(float)
_POSITIVE = Interval(float, 0, None, closed="neither")
_NONNEG = Interval(float, 0, None)


class Part:
    """Base of the parts: :meth:`as_dict`, :meth:`of` and the check of the fields set.

    A subclass is a frozen dataclass whose fields default to :data:`UNSET`; its table (a
    module constant of :data:`TABLES`) declares each field's constraint.
    """

    __slots__ = ()
    __dataclass_fields__: ClassVar[dict[str, Any]]

    def __post_init__(self) -> None:
        table = TABLES[type(self)]
        for name, constraint in table.items():
            value = getattr(self, name)
            if value is not UNSET:
                object.__setattr__(self, name,
                                   check(value, constraint, f"{type(self).__name__} {name}"))

    def as_dict(self) -> dict[str, Any]:
        """The fields that were set, in declaration order."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)  # type: ignore[arg-type]
                if getattr(self, f.name) is not UNSET}

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.as_dict().items())
        return f"{type(self).__name__}({args})"

    def keys(self) -> list[str]:
        """The names of the fields set (so that ``**part`` passes them as keywords)."""
        return list(self.as_dict())

    def __getitem__(self, name: str) -> Any:
        value = getattr(self, name) if name in TABLES[type(self)] else UNSET
        if value is UNSET:
            raise KeyError(name)
        return value

    @classmethod
    def of(cls: type[_P], value: object, label: str | None = None) -> _P:
        """``value`` as a part: a part of this class as it is, a mapping of field names to
        values built into one (unknown names are a :class:`ParameterError`)."""
        if isinstance(value, cls):
            return value
        where = label or cls.__name__
        if not isinstance(value, Mapping):
            raise ParameterError(f"{where}: expected a {cls.__name__} or a dict of its fields "
                                 f"{list(TABLES[cls])}, but got {value!r}")
        unknown = [k for k in value if k not in TABLES[cls]]
        if unknown:
            raise ParameterError(f"{where}: expected keys among {list(TABLES[cls])}, "
                                 f"but got {unknown!r}")
        return cls(**value)


def part(kind: type[Part]) -> Custom:
    """The constraint of a config field holding a ``kind`` part (a dict is built into one)."""
    return Custom(lambda value, label: kind.of(value, label))


def sequence_of(item: object) -> Custom:
    """The constraint of a sequence (not a string), possibly empty, whose items all meet
    ``item``; returned as a tuple."""

    def check_sequence(value: object, label: str) -> tuple[Any, ...]:
        if isinstance(value, (str, bytes)) or not isinstance(value, (tuple, list)):
            raise ParameterError(f"{label}: expected a sequence of {describe(item)}, "
                                 f"but got {value!r}")
        return tuple(check(v, item, f"{label}[{i}]") for i, v in enumerate(value))

    return Custom(check_sequence)


def params_of(kind: type, *, optional: bool = False) -> Custom:
    """The constraint of a config field holding a ``kind`` (a frozen parameters dataclass
    such as :class:`planner.RefineParams`): a ``kind`` as it is, a dict of its fields built
    into one, None if ``optional``."""

    def check_params(value: object, label: str) -> object:
        if value is None and optional:
            return None
        if isinstance(value, kind):
            return value
        if isinstance(value, Mapping):
            return kind(**value)
        raise ParameterError(f"{label}: expected {'None, ' if optional else ''}a "
                             f"{kind.__name__} or a dict of its fields, but got {value!r}")

    return Custom(check_params)


@dataclass(frozen=True, repr=False)
class LearnerParams(Part):
    """Keyword arguments of :class:`rulebase.SkillLearner` (its name, seed and progress are
    the experiment's)."""

    n_stimulus_terms: int | Unset = UNSET
    n_response_terms: int | Unset = UNSET
    and_op: str | Unset = UNSET
    overlap: float | Unset = UNSET
    som_epochs: int | Unset = UNSET
    link_rate: float | Unset | None = UNSET
    support_level: float | Unset = UNSET
    min_support: int | Unset = UNSET
    combine_rules: bool | Unset = UNSET
    method: str | Unset = UNSET
    learning_rate: float | Unset = UNSET
    premise_learning_rate: float | Unset | None = UNSET
    momentum: float | Unset = UNSET
    batch_size: int | Unset | None = UNSET
    epochs: int | Unset = UNSET
    private_epochs: int | Unset = UNSET
    tol: float | Unset = UNSET
    n_iter_no_change: int | Unset = UNSET
    sigma_floor: float | Unset = UNSET
    margin: float | Unset = UNSET


@dataclass(frozen=True, repr=False)
class HallwayDemonstratorParams(Part):
    """Parameters of :class:`robot.demonstrators.HallwayDemonstrator` (its seed is the
    experiment's)."""

    near: float | Unset = UNSET
    swing_deg: float | Unset = UNSET
    front: float | Unset = UNSET
    turn_rate: float | Unset = UNSET
    speed: float | Unset = UNSET
    turn_speed: float | Unset = UNSET
    noise: float | Unset = UNSET
    follow_through: bool | Unset = UNSET
    graded: bool | Unset = UNSET
    close: float | Unset = UNSET
    align: float | Unset = UNSET


@dataclass(frozen=True, repr=False)
class OrbitDemonstratorParams(Part):
    """Parameters of :class:`robot.demonstrators.OrbitFollower` (its seed is the
    experiment's)."""

    distance: float | Unset = UNSET
    speed: float | Unset = UNSET
    k_distance: float | Unset = UNSET
    k_heading: float | Unset = UNSET
    noise: float | Unset = UNSET
    tau: float | Unset = UNSET
    dt: float | Unset = UNSET
    max_turn: float | Unset = UNSET


@dataclass(frozen=True, repr=False)
class HallwayParams(Part):
    """The arguments every hallway environment takes: its corridor
    (:func:`robot.world.hallway_world`), time limit and heading noise."""

    length: float | Unset = UNSET
    width: float | Unset = UNSET
    turn_length: float | Unset = UNSET
    finish_depth: float | Unset = UNSET
    time_limit: float | Unset = UNSET
    heading_noise: float | Unset = UNSET
    heading_axis: str | Unset = UNSET


@dataclass(frozen=True, repr=False)
class HallwayWorldParams(HallwayParams):
    """Arguments of :class:`robot.envs.HallwayPassEnv`: the hallway's, and when it has turned
    back."""

    turn_back_deg: float | Unset | None = UNSET


@dataclass(frozen=True, repr=False)
class ObstacleEnvParams(HallwayParams):
    """Arguments of :class:`robot.envs.HallwayObstacleEnv`: the hallway's, the obstacle
    (:func:`robot.world.hallway_obstacle_world`) and the direction round it."""

    obstacle_x: float | Unset = UNSET
    obstacle_y: float | Unset = UNSET
    obstacle_radius: float | Unset = UNSET
    clockwise: bool | Unset = UNSET


@dataclass(frozen=True, repr=False)
class CircleEnvParams(Part):
    """Arguments of :class:`robot.envs.CircleTravelEnv`."""

    radius: float | Unset = UNSET
    scale: float | Unset = UNSET
    laps: float | Unset = UNSET
    band: float | Unset = UNSET
    distance: float | Unset = UNSET
    time_limit: float | Unset | None = UNSET
    heading_noise: float | Unset = UNSET
    clockwise: bool | Unset = UNSET


@dataclass(frozen=True, repr=False)
class ResetOptions(Part):
    """``reset`` options of an episode (:class:`robot.envs.HallwayPassEnv` and kin): the start
    pose's, and the velocity command the robot starts with (``start_speed`` m/s,
    ``start_turn_rate`` rad/s; at rest when not set)."""

    start_angle_deg: float | Unset = UNSET
    start_x: float | Unset = UNSET
    start_y: float | Unset = UNSET
    start_speed: float | Unset = UNSET
    start_turn_rate: float | Unset = UNSET


_HALLWAY: Mapping[str, Any] = {
    "length": _POSITIVE, "width": _POSITIVE, "turn_length": _NONNEG, "finish_depth": _NONNEG,
    "time_limit": _POSITIVE, "heading_noise": _NONNEG,
    "heading_axis": Options(*HEADING_AXES),
}

#: Each part's declared constraints (of the fields set).
TABLES: Mapping[type[Part], Mapping[str, Any]] = {
    LearnerParams: {
        "n_stimulus_terms": Interval(int), "n_response_terms": Interval(int),
        "and_op": Options(*AND_OPS), "overlap": _NUMBER, "som_epochs": Interval(int),
        "link_rate": [None, _NUMBER], "support_level": _NUMBER,
        "min_support": Interval(int), "combine_rules": Boolean(),
        "method": Options(*METHODS), "learning_rate": _NUMBER,
        "premise_learning_rate": [None, _NUMBER], "momentum": _NUMBER,
        "batch_size": [None, Interval(int)], "epochs": Interval(int),
        "private_epochs": Interval(int), "tol": _NUMBER, "n_iter_no_change": Interval(int),
        "sigma_floor": _NUMBER, "margin": _NUMBER,
    },
    HallwayDemonstratorParams: {
        "near": _POSITIVE, "swing_deg": _NUMBER, "front": _POSITIVE, "turn_rate": _NUMBER,
        "speed": _NUMBER, "turn_speed": _NUMBER, "noise": _NONNEG,
        "follow_through": Boolean(), "graded": Boolean(), "close": _POSITIVE,
        "align": _NUMBER,
    },
    OrbitDemonstratorParams: {
        "distance": _NONNEG, "speed": _NUMBER, "k_distance": _NUMBER, "k_heading": _NUMBER,
        "noise": _NONNEG, "tau": _POSITIVE, "dt": _POSITIVE, "max_turn": _POSITIVE,
    },
    HallwayParams: _HALLWAY,
    HallwayWorldParams: {**_HALLWAY, "turn_back_deg": [None, Interval(float, 0, 180, "right")]},
    ObstacleEnvParams: {**_HALLWAY, "obstacle_x": _NUMBER, "obstacle_y": _NUMBER,
                        "obstacle_radius": _POSITIVE, "clockwise": Boolean()},
    CircleEnvParams: {
        "radius": _POSITIVE, "scale": _POSITIVE, "laps": _POSITIVE, "band": _POSITIVE,
        "distance": _NONNEG, "time_limit": [None, _POSITIVE], "heading_noise": _NONNEG,
        "clockwise": Boolean(),
    },
    ResetOptions: {"start_angle_deg": _NUMBER, "start_x": _NUMBER, "start_y": _NUMBER,
                   "start_speed": _NUMBER, "start_turn_rate": _NUMBER},
}
