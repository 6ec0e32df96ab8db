"""The experiments' configs: typed all the way down, hashable, checked, serialised as given."""

import dataclasses
import json

import pytest

from robot.experiments.experiment1 import EXP1_CONSTRAINTS, Exp1Config
from robot.experiments.experiment2 import EXP2_CONSTRAINTS, Exp2Config, Levels
from robot.experiments.experiment3 import EXP3_CONSTRAINTS, Exp3Config
from robot.experiments.params import (
    TABLES,
    UNSET,
    HallwayDemonstratorParams,
    HallwayWorldParams,
    LearnerParams,
    Part,
)
from robot.experiments.report import _plain
from rulebase.errors import ParameterError

CONFIGS = [(Exp1Config, EXP1_CONSTRAINTS), (Exp2Config, EXP2_CONSTRAINTS),
           (Exp3Config, EXP3_CONSTRAINTS)]


@pytest.mark.parametrize(("kind", "table"), CONFIGS)
def test_configs_are_hashable_and_equal_configs_hash_equal(kind, table):
    assert hash(kind()) == hash(kind()) and kind() == kind()
    assert hash(kind.quick()) == hash(kind.quick()) and kind.quick() != kind()
    assert {kind(), kind(), kind.quick()} == {kind(), kind.quick()}


@pytest.mark.parametrize(("kind", "table"), CONFIGS)
def test_every_field_is_declared_and_no_bag_is_left(kind, table):
    names = [f.name for f in dataclasses.fields(kind)]
    assert set(table) == set(names)
    for f in dataclasses.fields(kind):
        assert "Any" not in str(f.type) and "dict" not in str(f.type), f.name
    for part in TABLES:
        assert set(TABLES[part]) == {f.name for f in dataclasses.fields(part)}


def test_a_dict_is_built_into_the_typed_part():
    c = dataclasses.replace(Exp1Config(), demonstrator={"near": 0.8}, learner={"epochs": 3},
                            world={"turn_length": 4.0}, angles=[10, 20],
                            refine_params={"lam": 0.5})
    assert isinstance(c.demonstrator, HallwayDemonstratorParams)
    assert c.demonstrator.as_dict() == {"near": 0.8}  # the whole dict is replaced
    assert c.learner == LearnerParams(epochs=3) and c.angles == (10.0, 20.0)
    assert c.world == HallwayWorldParams(turn_length=4.0) and c.refine_params.lam == 0.5
    assert c.hallway == {"turn_length": 4.0, "turn_back_deg": 90.0}
    assert hash(c) == hash(dataclasses.replace(c))
    e2 = Exp2Config(levels={"ellipse": 12, "circle": 4})
    assert e2.levels == Levels(ellipse=12, circle=4) and e2.levels["circle"] == 4


def test_parts_pass_only_the_fields_given():
    p = LearnerParams(overlap=1.0)
    assert p.as_dict() == {"overlap": 1.0} == dict(**p) and p.epochs is UNSET
    assert repr(p) == "LearnerParams(overlap=1.0)"
    w = HallwayWorldParams(turn_back_deg=None)
    assert w.as_dict() == {"turn_back_deg": None}  # None given is not "not given"
    with pytest.raises(KeyError):
        p["epochs"]


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"learner": {"epoch": 3}}, r"Exp1Config learner: expected keys among .*'epochs'.*"
                                r"but got \['epoch'\]"),
    ({"learner": {"epochs": "3"}}, "LearnerParams epochs: expected an integer, but got '3'"),
    ({"demonstrator": 3}, "Exp1Config demonstrator: expected a HallwayDemonstratorParams"),
    ({"world": {"turn_back_deg": 200.0}}, "HallwayWorldParams turn_back_deg"),
    ({"angles": "30"}, "Exp1Config angles: expected a sequence of a finite number"),
    ({"angles": (30, "60")}, r"Exp1Config angles\[1\]: expected a finite number"),
    ({"refine_params": 0.3}, "Exp1Config refine_params: expected None, a RefineParams"),
    ({"n_tests": True}, "Exp1Config n_tests: expected an integer >= 1, but got True"),
])
def test_bad_parts_are_clear_errors(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        Exp1Config(**kwargs)


@pytest.mark.parametrize("kind", [Exp1Config, Exp2Config, Exp3Config])
def test_the_serialised_config_holds_the_fields_given(kind):
    d = _plain(kind.quick())
    json.dumps(d)
    for f in dataclasses.fields(kind):
        v = getattr(kind.quick(), f.name)
        if isinstance(v, Part):
            assert d[f.name] == v.as_dict()


def test_experiment2_refines_with_the_librarys_default():
    # experiment2.md "One parameter set": no options of its own, full and quick alike
    from planner import RefineParams

    assert Exp2Config().refine_params == RefineParams()
    assert Exp2Config.quick().refine_params == RefineParams()
