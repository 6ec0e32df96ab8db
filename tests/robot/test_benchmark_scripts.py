"""The benchmark scripts that the notes quote still run (tiny settings)."""

import importlib.util
import re
from pathlib import Path

BENCH = Path(__file__).resolve().parents[2] / "benchmarks"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_refinement_hallway_prints_every_levels_first_trial(capsys):
    bench = _load("refinement_hallway")
    assert bench.main(["--first-trials", "--tests", "0", "--angles", "30", "--config",
                       '{"demo_seconds": 40, "learner": {"epochs": 5}}']) == 0
    out = capsys.readouterr().out
    rows = re.findall(r"^\s*(\S+)\s+30\.0 deg: (pass|fail)  zig-zag (\d\.\d\d)  sweep (\d\.\d\d)"
                      r"  command variation (\d+\.\d\d)  turn away (-?\d\.\d\d)$", out, re.M)
    levels = [int(n) for n in re.search(r"levels \[([\d, ]+)\]", out).group(1).split(", ")]
    assert [r[0] for r in rows] == ["demo"] + [str(n) for n in levels]
    assert rows[0][1] == "pass"  # the demonstrator passes its own hallway
    assert "0 tests x 100 trials" in out and "SRUs  30.0 deg: rate" not in out
