"""Mutated files of every readable format load or raise only the library's errors.

The mutations are those of ``benchmarks/mutation.py`` (which runs a larger campaign);
here hypothesis drives them at a small budget.
"""

from __future__ import annotations

import importlib.util
import random
import re
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "mutation.py"
_spec = importlib.util.spec_from_file_location("mutation_campaign", BENCH)
mutation = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(mutation)

SEEDS = mutation.seed_files()


def _outcome(tmp_path, suffix, data):
    exc = mutation.try_file(tmp_path / f"m{suffix}", data)
    assert exc is None or isinstance(exc, mutation.LIBRARY_ERRORS), (
        f"{suffix}: {type(exc).__name__}: {exc}"
    )
    return exc


@pytest.mark.parametrize("suffix", mutation.FORMATS)
def test_the_valid_files_load(tmp_path, suffix):
    for data in SEEDS[suffix]:
        assert _outcome(tmp_path, suffix, data) is None


@pytest.mark.parametrize("kind", sorted(mutation.MUTATIONS))
@pytest.mark.parametrize("suffix", mutation.FORMATS)
def test_each_mutation_of_each_format(tmp_path, suffix, kind):
    rng = random.Random(f"{suffix} {kind}")
    for _ in range(3):
        data = mutation.MUTATIONS[kind](rng.choice(SEEDS[suffix]), rng)
        _outcome(tmp_path, suffix, data)


def test_a_bom_mutation_still_loads(tmp_path):
    for suffix in (".rules", ".json", ".fll", ".csv"):
        data = mutation.MUTATIONS["bom"](SEEDS[suffix][0], random.Random(0))
        assert _outcome(tmp_path, suffix, data) is None


@settings(max_examples=150, deadline=None, suppress_health_check=list(HealthCheck))
@given(st.sampled_from(mutation.FORMATS), st.randoms(use_true_random=False))
def test_mutated_files_load_or_raise_a_library_error(tmp_path_factory, suffix, rng):
    data = mutation.mutate(rng.choice(SEEDS[suffix]), rng, members=suffix == ".npz")
    _outcome(tmp_path_factory.getbasetemp(), suffix, data)


def test_the_campaign_prints_its_counts(capsys):
    assert mutation.main(["--n", "20", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    rows = re.findall(r"^(\.\w+)\s+(\d+)\s+(\d+)\s+(\d+)\s+(\d+)$", out, re.M)
    assert [r[0] for r in rows] == list(mutation.FORMATS)
    for _, tried, loaded, errors, escaped in rows:
        assert int(tried) == 20 == int(loaded) + int(errors) + int(escaped)
    assert "exceptions outside the library's errors: 0" in out


def test_the_campaign_rejects_a_count_below_one(capsys):
    with pytest.raises(SystemExit):
        mutation.main(["--n", "0"])
    assert "--n: expected an integer >= 1, but got 0" in capsys.readouterr().err
