"""Files by suffix: exact JSON and .rules round trips, FLL, FCL, LaTeX/sympy, clear errors."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from skill_strategies import random_skill, skills

from rulebase import FormatError, RuleSyntaxError, load_skill, save_skill
from rulebase.formats.fcl import dumps as to_fcl
from rulebase.formats.fll import dumps as to_fll
from rulebase.formats.fll import loads as from_fll
from rulebase.formats.json import FORMAT
from rulebase.formats.json import from_document as from_json
from rulebase.formats.json import to_document as to_json
from rulebase.formats.tex import dumps as to_latex
from rulebase.formats.tex import skill_expressions
from rulebase.io import example_names, example_path


@pytest.fixture
def hallway():
    return load_skill(example_path("hallway"))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(skills())
def test_json_round_trip_is_exact(skill):
    text = json.dumps(to_json(skill))
    assert from_json(json.loads(text)) == skill


@pytest.mark.parametrize("suffix", [".rules", ".json"])
def test_file_round_trip_is_exact(tmp_path, hallway, suffix):
    for and_op in ("min", "product"):
        for or_op in ("sum", "max"):
            skill = replace(hallway, and_op=and_op, or_op=or_op)
            path = save_skill(skill, tmp_path / f"s{suffix}")
            assert load_skill(path) == skill


def test_json_document_is_versioned(tmp_path, hallway):
    doc = json.loads(save_skill(hallway, tmp_path / "h.json").read_text())
    assert doc["format"] == FORMAT and doc["version"] == 1
    assert doc["srus"][0]["premise"][0] == [0.45, 0.25]


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("or_op", ["sum", "max"])
def test_fll_load_gives_the_same_outputs(and_op, or_op):
    skill = random_skill(3, p=3, q=2, k=15, and_op=and_op, or_op=or_op, shared_terms=True)
    back = from_fll(to_fll(skill))
    assert (back.and_op, back.or_op) == (and_op, or_op)
    assert [s.name for s in back.srus] == [s.name for s in skill.srus]
    X = np.random.default_rng(0).random((500, 3))
    np.testing.assert_allclose(back.act(X), skill.act(X), rtol=0, atol=1e-12)


def test_fll_text_has_the_takagi_sugeno_shape(hallway):
    text = to_fll(hallway)
    assert text.count("RuleBlock:") == 2 and text.count("OutputVariable:") == 2
    assert "defuzzifier: WeightedAverage" in text and "conjunction: Minimum" in text
    assert "aggregation: none" in text
    # sd = sigma / sqrt 2 ; weights w = s / max s
    assert f"Gaussian 0.45 {0.25 / 2**0.5!r}" in text
    assert f"with {0.08 / 0.1!r}" in text
    text = to_fll(replace(hallway, and_op="product", or_op="max"))
    assert "conjunction: AlgebraicProduct" in text and "aggregation: Maximum" in text


def test_fcl_export(hallway):
    text = to_fcl(hallway)
    assert (
        text.startswith("(*")
        and "FUNCTION_BLOCK hallway" in text
        and text.rstrip().endswith("END_FUNCTION_BLOCK")
    )
    assert text.count("\nFUZZIFY ") == 4 and text.count("\nDEFUZZIFY ") == 2
    assert text.count("RULE ") == 16 and "METHOD : COGS;" in text and "ACCU : NSUM;" in text
    assert "RANGE := (-0.8 .. 0.8);" in text
    assert "ACCU : MAX;" in to_fcl(replace(hallway, or_op="max"))


@pytest.mark.parametrize("and_op", ["min", "product"])
@pytest.mark.parametrize("or_op", ["sum", "max"])
def test_sympy_expression_agrees_with_act(and_op, or_op):
    skill = random_skill(5, p=3, q=2, k=10, and_op=and_op, or_op=or_op, shared_terms=True)
    xs, exprs = skill_expressions(skill)
    X = np.random.default_rng(1).random((400, 3))
    for o, v in enumerate(skill.responses):
        f = sp.lambdify(xs, exprs[v.name], "numpy")
        np.testing.assert_allclose(f(*X.T), skill.act(X)[:, o], rtol=0, atol=1e-9)


def test_latex_document(tmp_path, hallway):
    text = save_skill(hallway, tmp_path / "h.tex").read_text()
    assert text.startswith(r"\documentclass{article}") and text.rstrip().endswith(r"\end{document}")
    assert r"\varphi_{8}" in text and r"\mathit{right\_wall}" in text
    assert r"\frac{\mathit{right\_wall} - 0.45}{0.25}" in text
    assert r"\mathit{turn\_rate} = " in text
    assert text == to_latex(hallway)


def test_examples_ship_in_the_package():
    assert "hallway_example" in example_names()
    assert example_path("hallway") == example_path("hallway_example.rules")
    assert load_skill(example_path()).name == "hallway"


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def _good_doc():
    return to_json(load_skill(example_path("hallway")))


def _doc(**changes):
    doc = _good_doc()
    for key, value in changes.items():
        doc[key] = value
    return json.dumps(doc)


def _sru0(**changes):
    doc = _good_doc()
    doc["srus"][0].update(changes)
    return json.dumps(doc)


BAD_FILES = [
    # (file name, content, error type, message pattern)
    ("a.json", _doc()[:300], FormatError, "expected a complete JSON document, but it is truncated"),
    ("a.json", "", FormatError, "truncated or malformed at line 1, column 1"),
    (
        "a.json",
        json.dumps({"name": "x", "nodes": []}),
        FormatError,
        "expected \"format\": 'fuzzy-skills.skill', but got None",
    ),
    ("a.json", json.dumps([1, 2]), FormatError, "expected a JSON object .* but got a list"),
    ("a.json", _doc(version=2), FormatError, 'expected "version": 1, but got 2'),
    ("a.json", _doc(version="1"), FormatError, "expected \"version\": 1, but got '1'"),
    ("a.json", _doc(name=7), FormatError, "skill.name: expected a string, but got an integer 7"),
    ("a.json", _doc(stimuli={}), FormatError, "skill.stimuli: expected a list, but got an object"),
    (
        "a.json",
        _sru0(premise=[[0.1, "x"]] * 4),
        FormatError,
        r"srus\[0\].premise\[0\]\[1\]: expected a number, but got a string 'x'",
    ),
    (
        "a.json",
        _sru0(premise=[[0.1, 0.2, 0.3]] * 4),
        FormatError,
        r"srus\[0\].premise\[0\]: expected \[mean, sigma\]",
    ),
    (
        "a.json",
        _sru0(premise=[[0.1, -1.0]] * 4),
        FormatError,
        "invalid skill: Gaussian sigma: expected a number > 0, but got -1.0",
    ),
    ("a.json", _sru0(premise=[[0.1, 1.0]] * 3), FormatError, "expected 4 premise sets"),
    ("a.json", _doc(and_op="max"), FormatError, "and_op: expected one of"),
    (
        "a.rules",
        "skill x\nstimulus y in [0, 1]\nrule",
        RuleSyntaxError,
        "a.rules: expected at least one 'response",
    ),
    (
        "a.tex",
        "\\documentclass{article}",
        ValueError,
        "expected a file to read back .* .tex is an export-only",
    ),
    ("a.fcl", "FUNCTION_BLOCK x", ValueError, ".fcl is an export-only format"),
    (
        "a.yaml",
        "x: 1",
        ValueError,
        "expected a file name ending in one of .rules, .json, .fll, .fcl, .tex, but got",
    ),
    ("a.fll", "InputVariable: x\n  range: 0 1\n", FormatError, "expected an 'Engine: NAME' line"),
    (
        "a.fll",
        "Engine: e\nInputVariable: x\n  term: a Triangle 0 1 2\n",
        FormatError,
        "FLL line 3: expected 'term: NAME Gaussian ...'",
    ),
    (
        "a.fll",
        to_fll(random_skill(0)).replace(
            "defuzzifier: WeightedAverage", "defuzzifier: Centroid 100"
        ),
        FormatError,
        "expected 'defuzzifier: WeightedAverage'",
    ),
    (
        "a.fll",
        to_fll(random_skill(0)).replace(" and x1 is", " or x1 is", 1),
        FormatError,
        "expected 'INPUT is TERM'",
    ),
]


@pytest.mark.parametrize(("name", "content", "error", "pattern"), BAD_FILES)
def test_bad_files_give_clear_errors(tmp_path, name, content, error, pattern):
    path = _write(tmp_path, name, content)
    with pytest.raises(error, match=pattern):
        load_skill(path)


def test_missing_file_is_an_os_error(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_skill(tmp_path / "nope.rules")


def test_binary_file_is_a_format_error(tmp_path):
    path = tmp_path / "b.json"
    path.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(FormatError, match="expected UTF-8 text"):
        load_skill(path)


def test_save_rejects_unknown_suffix_and_non_skills(tmp_path, hallway):
    with pytest.raises(ValueError, match=r"but got '.*skill\.txt'"):
        save_skill(hallway, tmp_path / "skill.txt")
    with pytest.raises(TypeError, match="expected a Skill, but got dict"):
        save_skill({}, tmp_path / "skill.json")


# ------------------------------------------------------------------ byte order mark
@pytest.mark.parametrize("suffix", [".rules", ".json", ".fll"])
def test_a_utf8_bom_at_the_start_of_a_file_is_accepted(tmp_path, hallway, suffix):
    text = save_skill(hallway, tmp_path / f"h{suffix}").read_text(encoding="utf-8")
    bom = tmp_path / f"bom{suffix}"
    bom.write_bytes(b"\xef\xbb\xbf" + text.encode("utf-8"))
    back = load_skill(bom)
    assert back == load_skill(tmp_path / f"h{suffix}")


def test_a_bom_inside_a_rule_file_is_still_an_error(tmp_path, hallway):
    path = tmp_path / "h.rules"
    path.write_bytes(str(hallway).replace("\nstimulus", "\n\ufeffstimulus", 1).encode("utf-8"))
    with pytest.raises(RuleSyntaxError, match="line 3, column 1"):
        load_skill(path)


@pytest.mark.parametrize("number", ["\uff10.5", "0.\u0665", "1_0", "nan", "inf", "1e999"])
@pytest.mark.parametrize("where", ["range", "term", "weight"])
def test_only_finite_ascii_numbers_are_numbers_in_fll(hallway, number, where):
    text = to_fll(hallway)
    lines = text.split("\n")
    prefix = {"range": "  range: ", "term": "  term: t1 Gaussian ", "weight": "  rule: if"}[where]
    ln = next(i for i, line in enumerate(lines) if line.startswith(prefix))
    line = lines[ln]
    old = line.split()[-1] if where == "range" else line.split()[3 if where == "term" else -3]
    lines[ln] = line.replace(f" {old}", f" {number}", 1) if where != "weight" else line.replace(
        f"with {old}", f"with {number}"
    )
    with pytest.raises(FormatError, match=rf"FLL line {ln + 1}, column \d+: expected .* finite"):
        from_fll("\n".join(lines))


# ------------------------------------------------------------------ bounded JSON
@pytest.mark.parametrize("opener", ["[", '{"a": ', '{"format": "fuzzy-skills.skill", "x": ['])
def test_deeply_nested_json_is_a_format_error(tmp_path, opener):
    path = _write(tmp_path, "deep.json", opener * 100_000)
    with pytest.raises(FormatError, match=r"deep.json: expected JSON nested at most 32 deep"):
        load_skill(path)


def test_the_depth_bound_counts_brackets_outside_strings_only(tmp_path, hallway):
    skill = replace(hallway, name="x")
    doc = to_json(skill)
    doc["stimuli"][0]["description"] = "[{" * 1000
    path = _write(tmp_path, "s.json", json.dumps(doc))
    assert load_skill(path).stimuli[0].description == "[{" * 1000


@pytest.mark.parametrize(
    ("literal", "shown"),
    [
        ("1" + "0" * 400, "1000000000"),
        ("-" + "9" * 5000, "-999999999"),
        ("1e999", "1e999"),
        ("-1E+400", "-1E+400"),
        ("NaN", "NaN"),
        ("Infinity", "Infinity"),
        ("-Infinity", "-Infinity"),
    ],
)
def test_huge_and_non_finite_json_numbers_are_format_errors(tmp_path, literal, shown):
    text = _doc().replace('"low": 0.0', f'"low": {literal}', 1)
    assert literal in text
    path = _write(tmp_path, "n.json", text)
    with pytest.raises(FormatError, match=r"n.json: expected a finite number .* but got") as info:
        load_skill(path)
    assert shown in str(info.value) and "line " in str(info.value)


def test_from_document_rejects_huge_python_numbers(hallway):
    doc = to_json(hallway)
    doc["stimuli"][0]["low"] = 10**400
    with pytest.raises(FormatError, match=r"stimuli\[0\].low: expected a finite number"):
        from_json(doc)


# ------------------------------------------------------------------ saving
def test_save_checks_the_path_before_rendering(tmp_path, hallway, monkeypatch):
    import rulebase.io as rio

    def render(skill):
        raise AssertionError("rendered before the path was checked")

    monkeypatch.setitem(rio.SUFFIXES, ".tex", (render, rio.SUFFIXES[".tex"][1]))
    with pytest.raises(FileNotFoundError, match="save_skill: expected an existing folder"):
        save_skill(hallway, tmp_path / "nodir" / "h.tex")


def test_a_failing_save_leaves_an_existing_file_whole(tmp_path, hallway, monkeypatch):
    import rulebase.io as rio

    path = save_skill(hallway, tmp_path / "h.rules")
    before = path.read_bytes()
    # text that cannot be encoded, after a long valid prefix: the write fails part-way
    monkeypatch.setitem(
        rio.SUFFIXES, ".rules", (lambda s: str(s) * 50 + "\udc80", rio.SUFFIXES[".rules"][1])
    )
    with pytest.raises(UnicodeEncodeError):
        save_skill(hallway, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["h.rules"]
