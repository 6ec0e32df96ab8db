"""``fuzzy-skills reduce``, ``levels``, ``similar`` and ``graph`` on rule files."""

from __future__ import annotations

from dataclasses import replace

import networkx as nx
import numpy as np
import pytest

from robot.cli import main
from rulebase import SRU, Gaussian, Skill, SkillGraph, Variable, load_skill, save_skill
from rulebase.common import common_sru_candidates
from rulebase.resolution import reduce_skill


def skill(n: int, seed: int, name: str) -> Skill:
    rng = np.random.default_rng(seed)
    st = (Variable("dist", 0.0, 4.0, "m"), Variable("heading", -90.0, 90.0, "deg"))
    rs = (Variable("turn", -1.0, 1.0, "rad/s"), Variable("speed", 0.0, 1.2, "m/s"))

    def sets(vs):
        return tuple(Gaussian(float(rng.uniform(v.low, v.high)),
                              float(rng.uniform(0.05, 0.3) * v.span)) for v in vs)

    return Skill(name, st, rs, tuple(SRU(sets(st), sets(rs), f"r{k}") for k in range(n)))


@pytest.fixture()
def files(tmp_path):
    paths = {}
    for name, n, seed in (("hallway", 30, 0), ("circle", 8, 1), ("ellipse", 16, 2)):
        paths[name] = save_skill(skill(n, seed, name), tmp_path / f"{name}.rules")
    return paths


def test_reduce_writes_the_level(files, tmp_path, capsys):
    out = tmp_path / "small.rules"
    assert main(["reduce", str(files["hallway"]), "--to", "8", "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    small = load_skill(out)
    assert small.n_srus == 8
    assert small == reduce_skill(load_skill(files["hallway"]), 8, seed=0)
    assert main(["reduce", str(files["hallway"]), "--to", "4", "--seed", "3"]) == 0
    printed = capsys.readouterr().out
    assert printed.count("rule L4_") == 4


def test_reduce_to_a_missing_level_is_a_clear_error(files, capsys):
    assert main(["reduce", str(files["hallway"]), "--to", "10"]) == 2
    err = capsys.readouterr().err
    assert "expected one of the levels [32, 16, 8, 4, 2, 1]" in err and "but got 10" in err


def test_levels_table(files, capsys):
    assert main(["levels", str(files["hallway"])]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split() == ["level", "SRUs", "dummies", "copies"]
    rows = [[int(x) for x in line.split()] for line in lines[2:]]
    assert [r[0] for r in rows] == [32, 16, 8, 4, 2, 1]
    assert rows[0][1:3] == [30, 2] and [r[1] for r in rows[1:]] == [16, 8, 4, 2, 1]
    assert sum(r[2] for r in rows) == 2 and rows[1][3] == 2  # the two dummies' siblings are copied


def test_similar_lists_the_candidate_pairs(files, capsys):
    assert main(["similar", str(files["circle"]), str(files["ellipse"]), "--threshold", "0.1"]) == 0
    out = capsys.readouterr().out.splitlines()
    want = common_sru_candidates(load_skill(files["circle"]), load_skill(files["ellipse"]), 0.1)
    assert out[0].startswith(f"{len(want)} common-SRU candidates")
    rows = [line.split() for line in out[2:]]
    assert [(r[1], r[2], float(r[3])) for r in rows] == [
        (p.name_a, p.name_b, round(p.similarity, 4)) for p in want]


def test_similar_refuses_bad_thresholds_and_other_variables(files, tmp_path, capsys):
    assert main(["similar", str(files["circle"]), str(files["ellipse"]), "--threshold",
                 "1.5"]) == 2
    assert "expected a number in [0, 1]" in capsys.readouterr().err
    other = skill(5, 3, "other")
    other = replace(other, stimuli=(Variable("range", 0.0, 4.0), other.stimuli[1]))
    path = save_skill(other, tmp_path / "other.rules")
    assert main(["similar", str(files["circle"]), str(path), "--threshold", "0.3"]) == 2
    assert "same stimuli and responses" in capsys.readouterr().err


def test_graph_exports(files, tmp_path, capsys):
    g, j, png = tmp_path / "g.graphml", tmp_path / "g.json", tmp_path / "g.png"
    args = ["graph", str(files["circle"]), str(files["ellipse"]), "--graphml", str(g),
            "--json", str(j), "--png", str(png), "--merge-threshold", "0.0"]
    assert main(args) == 0
    assert "2 skills, 16 SRUs in the pool (24 before sharing)" in capsys.readouterr().out
    back = SkillGraph.read_graphml(g)
    assert back == SkillGraph.from_node_link(j)
    assert len(back.shared_srus("circle", "ellipse")) == 8
    assert nx.read_graphml(g).number_of_nodes() == back.graph.number_of_nodes()
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert main(["graph", str(files["circle"]), str(files["hallway"])]) == 0
    assert "38 SRUs in the pool" in capsys.readouterr().out


def test_graph_refuses_two_skills_of_one_name(files, capsys):
    assert main(["graph", str(files["circle"]), str(files["circle"])]) == 2
    assert "already in the graph" in capsys.readouterr().err
