"""rulebase.constraints: parameters checked against a declared table, one message form."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from planner import RefineParams, SOSParams
from planner.ahc import _REFINE_CONSTRAINTS
from planner.sos import _SOS_CONSTRAINTS
from rulebase.constraints import (
    Boolean,
    Custom,
    Interval,
    Options,
    ParameterError,
    Tuple,
    check,
    describe,
    validate,
)


def test_descriptions():
    assert describe(Interval(int, 1, None)) == "an integer >= 1"
    assert describe(Interval(float, 0, 1)) == "a number in [0, 1]"
    assert describe(Interval(float, 0, 1, closed="left")) == "a number in [0, 1)"
    assert describe(Interval(float, 0, None, closed="neither", inf=True)) == \
        "a number > 0 (or inf)"
    assert describe(Interval(float)) == "a finite number"
    assert describe(Interval(float, None, 0.5, closed="neither")) == "a number < 0.5"
    assert describe([None, Interval(int, 0, None)]) == "None or an integer >= 0"
    assert describe(Options("plain", "natural")) == "'plain' or 'natural'"
    assert describe(Options(1, 2, 3)) == "one of (1, 2, 3)"
    assert describe(Tuple(Boolean())) == "a non-empty sequence of a bool"


def test_conversion_and_bounds():
    assert check(np.int64(3), Interval(int, 1, None), "n") == 3
    assert type(check(np.int64(3), Interval(int, 1, None), "n")) is int
    assert check(1, Interval(float, 0, 1), "r") == 1.0
    assert check(math.inf, Interval(float, 0, None, inf=True), "r") == math.inf
    assert check(np.bool_(True), Boolean(), "b") is True
    assert check([1, 2], Tuple(Interval(float, 0, None)), "t") == (1.0, 2.0)
    assert check(None, [None, Interval(int, 0, None)], "s") is None
    for value, c in [(True, Interval(int)), (1.5, Interval(int)), (math.nan, Interval(float)),
                     (math.inf, Interval(float)), (-math.inf, Interval(float, inf=True)),
                     (0.0, Interval(float, 0, 1, closed="right")),
                     (1.0, Interval(float, 0, 1, closed="left")), ("1", Interval(float)),
                     (1, Boolean()), ("fisher", Options("plain")), ((), Tuple(Boolean())),
                     ("ab", Tuple(Options("a", "b"))), (np.zeros(2), Options(0.0))]:
        with pytest.raises(ParameterError):
            check(value, c, "x")


def test_the_error_is_a_value_and_a_type_error_with_the_usual_message():
    with pytest.raises(ValueError, match=r"^P n: expected an integer >= 1, but got 0$"):
        validate({"n": 0}, {"n": Interval(int, 1, None)}, "P")
    with pytest.raises(TypeError, match=r"^flag: expected a bool, but got 'yes'$"):
        validate({"flag": "yes"}, {"flag": Boolean()})


def test_validate_sets_the_converted_fields_of_a_frozen_dataclass():
    @dataclasses.dataclass(frozen=True)
    class P:
        n: int = 2
        r: float = 1

        def __post_init__(self) -> None:
            validate(self, {"n": Interval(int, 1, None), "r": Interval(float, 0, 1)}, "P")

    p = P(np.int64(4))
    assert (p.n, p.r) == (4, 1.0) and type(p.n) is int and type(p.r) is float


def test_custom_checks_raise_their_own_errors():
    def even(value, label):
        if value % 2:
            raise ValueError(f"{label}: expected an even number, but got {value!r}")
        return value

    assert validate({"k": 4}, {"k": Custom(even)}) == {"k": 4}
    with pytest.raises(ValueError, match="Q k: expected an even number, but got 3"):
        validate({"k": 3}, {"k": Custom(even)}, "Q")


@pytest.mark.parametrize(("cls", "table"), [(RefineParams, _REFINE_CONSTRAINTS),
                                            (SOSParams, _SOS_CONSTRAINTS)])
def test_every_parameter_of_the_planner_classes_is_declared(cls, table):
    assert list(table) == [f.name for f in dataclasses.fields(cls)]
    assert list(cls.__dataclass_fields__) == list(table)  # the table is no pseudo-field
    cls()  # the defaults pass their own table


def test_parameter_error_lives_in_rulebase_errors():
    import rulebase
    import rulebase.constraints
    import rulebase.errors

    assert rulebase.constraints.ParameterError is rulebase.errors.ParameterError
    assert rulebase.ParameterError is rulebase.errors.ParameterError
    assert issubclass(rulebase.errors.ParameterError, (ValueError, TypeError))
