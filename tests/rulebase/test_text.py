"""The .rules text: exact round trips, readings, and errors with line and column."""

from __future__ import annotations

import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from skill_strategies import random_skill, skills

from rulebase import SRU, Gaussian, RuleSyntaxError, Skill, Variable, parse_skill, reading
from rulebase.io import example_path
from rulebase.text import format_skill, hedged_label


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(skills())
def test_text_round_trip_is_exact(skill):
    text = str(skill)
    back = parse_skill(text)
    assert back == skill
    assert str(back) == text


def test_str_is_format_skill_and_example_round_trips():
    skill = parse_skill(example_path("hallway").read_text())
    assert str(skill) == format_skill(skill)
    assert parse_skill(str(skill)) == skill
    assert skill.n_srus == 8 and skill.stimulus_names == (  # the hallway task's stimuli
        "right_wall",
        "left_wall",
        "centre",
        "heading",
    )


def test_awkward_floats_survive():
    x = Variable("x", -1e-300, 0.1 + 0.2, "m s^-1", (("a", 5e-324), ("b", 0.1 + 0.2)), "d {} #")
    y = Variable("y", 0.0, 1e300)
    skill = Skill(
        "s", (x,), (y,), (SRU((Gaussian(1e-300, 0.1 + 0.2),), (Gaussian(-0.0, 1e-100),), "r.1-a"),)
    )
    text = str(skill)
    assert "0.30000000000000004" in text and "5e-324" in text and 'unit "m s^-1"' in text
    assert parse_skill(text) == skill


def test_syntax_is_free_in_layout_case_and_order():
    text = """
    # a comment line
    skill demo (or=max, and=product)
    stimulus a in [0.0, 1.0]
    stimulus b in [0.0, 2.0] "b" labels lo=0.0 hi=2.0
    response y in [-1.0, 1.0]
    rule one:
        if b is G(1.0, 0.5)     # the order of clauses is free
        and a is G(0.5, 0.25)
        then y is G(0.0, 0.1)
    """
    skill = parse_skill(text)
    assert skill.and_op == "product" and skill.or_op == "max"
    assert skill.srus[0].premise == (Gaussian(0.5, 0.25), Gaussian(1.0, 0.5))
    assert skill.stimuli[1].labels == (("lo", 0.0), ("hi", 2.0))


def test_defaults_without_options():
    skill = parse_skill(
        "skill s\nstimulus x in [0, 1]\nresponse y in [0, 1]\n"
        "rule r: IF x is G(0.5, 0.1) THEN y is G(0.5, 0.1)\n"
    )
    assert (skill.and_op, skill.or_op) == ("min", "sum")


def test_readings_use_labels_and_hedges():
    skill = parse_skill(example_path("hallway").read_text())
    by_name = {s.name: reading(skill, s) for s in skill.srus}
    assert by_name["keep_off_right"].startswith("IF the right wall is fairly near AND")
    assert by_name["keep_off_right"].endswith("THEN turn fairly left at fairly medium speed")
    assert by_name["cruise"] == (
        "IF the right wall is medium AND the left wall is medium AND the way "
        "ahead is open AND the heading is ahead THEN turn straight at fast speed"
    )
    assert "the heading is around -0.35 rad" in by_name["escape_right_wall"]
    assert "very near" in by_name["escape_right_wall"]
    # the readings are comments beside the rules
    text = str(skill)
    for name, words in by_name.items():
        assert f"# {name}: {words}\nrule {name}:" in text


def test_reading_without_labels_uses_low_medium_high():
    v = Variable("x", 0.0, 10.0)
    assert [hedged_label(v, Gaussian(m, 1.0)) for m in (0.0, 2.0, 5.0, 5.5, 6.0, 10.0, 12.0)] == [
        "low",
        "fairly low",
        "medium",
        "medium",
        "fairly medium",
        "high",
        "very high",
    ]
    assert hedged_label(v, Gaussian(2.5, 1.0)) == "around 2.5"
    assert hedged_label(v, Gaussian(5.0, 5.0)) == "anything"
    y = Variable("y", 0.0, 1.0)
    skill = Skill("s", (v,), (y,), (SRU((Gaussian(5.0, 6.0),), (Gaussian(1.0, 0.1),), "r"),))
    assert reading(skill, skill.srus[0]) == "IF ALWAYS THEN y is high"


def test_reading_joins_non_template_responses_with_and():
    skill = parse_skill(
        'skill demo\nstimulus x in [0, 1] m "the distance" labels near=0.2 far=0.8\n'
        'response y in [-1, 1]\nresponse z in [0, 1] "at {} speed"\nresponse w in [0, 1] "w {}"\n'
        "rule r1: IF x is G(0.2, 0.1) THEN y is G(-0.7, 0.2) AND z is G(1, 0.1) "
        "AND w is G(0.5, 0.1)"
    )
    assert reading(skill, skill.srus[0]) == (
        "IF the distance is near THEN y is fairly low AND at high speed w medium"
    )


H = "skill d\nstimulus x in [0, 1]\nresponse y in [0, 1]\n"
BAD_TEXT = [
    # (text, line, column, message pattern)
    ("", 1, 1, "expected 'skill NAME' at the start, but got the end of the text"),
    ("skil demo", 1, 1, "expected 'skill NAME' at the start, but got 'skil'"),
    ("skill demo (and=max)", 1, 17, "expected and= one of min, product, but got 'max'"),
    ("skill demo (xor=min)", 1, 13, "unknown option 'xor'"),
    ("skill demo (and=min and=min)", 1, 21, "expected ',' or '\\)'"),
    ("skill d\nstimulus x [0, 1]", 2, 12, "expected 'in \\[LOW, HIGH\\]' after 'x', but got '\\['"),
    ("skill d\nstimulus x in [0, one]", 2, 19, "expected the range's high end .*but got 'one'"),
    ("skill d\nstimulus x in [1, 0]", 2, 10, "expected low < high"),
    ("skill d\nstimulus x in [0, 1e999]", 2, 19, "finite"),
    ("skill d\nstimulus x in [0, 1]\nstimulus x in [0, 1]", 3, 10, "'x' is already declared"),
    ('skill d\nstimulus x in [0, 1] "open', 2, 22, "closing"),
    ("skill d\nstimulus x in [0, 1] labels", 2, 28, "expected labels as WORD=VALUE"),
    ("skill d\nstimulus x in [0, 1] labels b=0.5 a=0.1", 2, 10, "increasing order"),
    ("skill d\nstimulus x in [0, 1]\nrule r: IF", 3, 1, "expected at least one 'response"),
    ("skill d\nstimulus x in [0, 1]\nresponse y in [0, 1]", 3, 21, "expected at least one 'rule"),
    (
        H + "rule r: IF z is G(0, 1) THEN y is G(0, 1)",
        4,
        12,
        "unknown variable 'z'",
    ),
    (
        H + "rule r: IF y is G(0, 1) THEN y is G(0, 1)",
        4,
        12,
        "'y' is a response",
    ),
    (
        H + "rule r: IF x is G(0, 0) THEN y is G(0, 1)",
        4,
        22,
        "Gaussian sigma: expected a number > 0, but got 0.0",
    ),
    (
        H + "rule r: IF x is G(0, nan) THEN y is G(0, 1)",
        4,
        22,
        "expected the set's sigma",
    ),
    (
        H + "rule r: IF x is G(0 1) THEN y is G(0, 1)",
        4,
        21,
        "expected ',' between mean and sigma, but got '1'",
    ),
    (
        H + "rule r: IF x is N(0, 1) THEN y is G(0, 1)",
        4,
        17,
        "expected a set 'G\\(mean, sigma\\)', but got 'N'",
    ),
    (
        "skill d\nstimulus x in [0, 1]\nstimulus w in [0, 1]\nresponse y in [0, 1]\n"
        "rule r: IF x is G(0, 1) THEN y is G(0, 1)",
        5,
        25,
        "\\['w'\\] are missing before 'THEN'",
    ),
    (
        "skill d\nstimulus x in [0, 1]\nresponse y in [0, 1]\n"
        "rule r: IF x is G(0, 1) AND x is G(0, 1) THEN y is G(0, 1)",
        4,
        29,
        "'x' repeats",
    ),
    (
        H + "rule r: IF x is G(0, 1) y is G(0, 1)",
        4,
        25,
        "expected 'AND' or 'THEN', but got 'y'",
    ),
    (
        H + "rule r: IF x is G(0, 1) THEN y is G(0, 1)\nrule r: IF x is G(0, 1) THEN y is G(0, 1)",
        5,
        6,
        "'r' repeats",
    ),
    (
        H + "rule r: IF x is G(0, 1) THEN y is G(0, 1)\nstimulus w in [0, 1]",
        5,
        1,
        "expected 'rule NAME: IF ...', but got 'stimulus'",
    ),
    (
        "skill 9d" + H[7:] + "rule r: IF x is G(0, 1) THEN y is G(0, 1)",
        1,
        7,
        "Skill name",
    ),
]


@pytest.mark.parametrize(("text", "line", "column", "pattern"), BAD_TEXT)
def test_malformed_text_names_line_column_and_what_came(text, line, column, pattern):
    with pytest.raises(RuleSyntaxError, match=pattern) as info:
        parse_skill(text)
    err = info.value
    assert (err.line, err.column) == (line, column), str(err)
    assert err.text == text.split("\n")[line - 1]
    assert f"line {line}, column {column}:" in str(err)


def test_non_text_input_is_a_type_error():
    with pytest.raises(TypeError, match="expected rule text as str, but got bytes"):
        parse_skill(b"skill x")


def _check_parse(text):
    try:
        skill = parse_skill(text)
    except RuleSyntaxError as err:
        assert 0 <= err.line <= text.count("\n") + 1
        assert err.column >= 1
        return None
    assert isinstance(skill, Skill)
    return skill


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200))
def test_random_text_raises_only_rule_syntax_error(text):
    _check_parse(text)


SOUP = [
    *list('()[],:=-.0123456789e#"\n xyab'),
    "skill ",
    "stimulus ",
    "response ",
    "rule ",
    " in ",
    "G(",
    "labels ",
    "unit ",
    "IF ",
    "THEN ",
    " AND ",
    " is ",
    "x",
    "y",
    "0.5",
    "1e-300",
    "nan",
    "inf",
]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(SOUP), max_size=120).map("".join))
def test_token_soup_raises_only_rule_syntax_error(text):
    _check_parse(text)


@st.composite
def mutated(draw):
    text = str(random_skill(draw(st.integers(0, 5)), p=2, q=1, k=3))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        j = draw(st.integers(i, min(len(text), i + 12)))
        op = draw(st.sampled_from(["delete", "insert", "replace", "truncate", "duplicate"]))
        junk = draw(
            st.text(max_size=6)
            | st.sampled_from(
                ["(", ")", ",", "nan", "-", "e", '"', "#", "\n", " AND ", " THEN ", "0", "G(1, 0)"]
            )
        )
        if op == "delete":
            text = text[:i] + text[j:]
        elif op == "insert":
            text = text[:i] + junk + text[i:]
        elif op == "replace":
            text = text[:i] + junk + text[j:]
        elif op == "truncate":
            text = text[:i]
        else:
            text = text[:j] + text[i:j] + text[j:]
    return text


@settings(max_examples=400, deadline=None)
@given(mutated())
def test_mutated_rules_raise_only_rule_syntax_error(text):
    _check_parse(text)


def test_error_message_shows_a_caret():
    with pytest.raises(RuleSyntaxError) as info:
        parse_skill(H + "rule r: IF x is G(0, 1) THEN y is G(0, -1)")
    shown = str(info.value).split("\n")
    assert shown[1].strip().startswith("rule r:")
    caret = shown[2].index("^") - 4
    assert re.match(r"-1\)", shown[1][4:][caret:])


# ------------------------------------------------------------------ what a number is
@pytest.mark.parametrize(
    "number",
    ["\u0663", "\u06f3", "\uff10.5", "0.\uff15", "1_0", "1+2j", "2j", "(1+2j)", "0x1p-2", "inf"],
)
def test_only_ascii_decimal_numbers_are_numbers_in_rule_text(number):
    text = f"skill s\nstimulus x in [0, 1]\nresponse y in [0, 1]\nrule r: IF x is G({number}, 1)"
    text += " THEN y is G(0, 1)"
    with pytest.raises(RuleSyntaxError, match="expected the set's mean") as info:
        parse_skill(text)
    assert (info.value.line, info.value.column) == (4, 19)


def test_ascii_numbers_of_every_shape_still_parse():
    for number, value in [("3", 3.0), ("-.5", -0.5), ("+2.", 2.0), ("1E-3", 1e-3)]:
        text = f"skill s\nstimulus x in [0, 1]\nresponse y in [0, 1]\nrule r: IF x is G({number}"
        sk = parse_skill(text + ", 1) THEN y is G(0, 1)")
        assert sk.srus[0].premise[0].mean == value
