"""The synthesized skill as a value: CompositeSkill from an SOS run, its files and its runs."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_sos import EAST, GRID, KW, NORTH, PoseTrackEnv, TrackEnv, on_track

from planner.composite import (
    CompositeSkill,
    compress_decisions,
    count_switches,
    load_composite,
)
from planner.sos import SOSParams, run_policy, synthesize
from rulebase import SkillGraph
from rulebase.errors import FormatError, RuleSyntaxError


@pytest.fixture(scope="module")
def learned():
    return on_track()


@pytest.fixture(scope="module")
def composite(learned):
    return CompositeSkill.from_result(learned, "track")


def test_composite_holds_skills_new_srus_and_policy(learned, composite):
    assert composite.options == ("east", "north", "new_srus")
    assert composite.skills == (EAST, NORTH)
    assert composite.new_skill == learned.new_skill
    assert composite.new_states == {"new1": "north/n2"}
    assert composite.greedy() == {"east/e1": "east", "east/e2": "east", "north/n1": "north",
                                  "north/n2": "new_srus"}
    s = learned.states.index("north/n1")
    assert composite.policy["north/n1"]["north"] == learned.q[s, 1]


def test_greedy_run_is_run_policy(learned, composite):
    for seed in (3, 4, 5):
        env = TrackEnv()
        outcome, steps, decisions = composite.run(env, seed=seed, **KW)
        ref = run_policy(learned, TrackEnv(), seed=seed, **KW)
        assert (outcome, steps) == (ref.outcome, ref.steps)
        merged = [d for i, d in enumerate(decisions) if i == 0 or decisions[i - 1] != d]
        assert tuple(merged) == tuple("new_srus" if o == "new" else o for o in ref.sequence)
        assert len(decisions) == len(ref.states)
    assert outcome == "success"


@pytest.mark.parametrize("suffix", [".composite", ".composite.json"])
def test_files_round_trip_exactly(composite, tmp_path, suffix):
    path = composite.save(tmp_path / f"track{suffix}")
    back = load_composite(path)
    assert back == composite
    assert back.policy == composite.policy and back.new_skill == composite.new_skill
    assert back.to_text() == composite.to_text()


def test_text_reads_as_rules_and_policy_lines(composite):
    text = composite.to_text()
    assert "IN north/n2 USE new_srus Q " in text
    assert "IN east/e1 USE east Q east=" in text
    assert "rule new1: IF x is G(" in text
    assert text.count("begin skill") == 3 and "new new1 IN north/n2" in text


def test_grid_composite_round_trip_and_graph(tmp_path):
    r = on_track(60, params=SOSParams(state_grid=GRID, applicable_firing=None))
    c = CompositeSkill.from_result(r)
    assert c.state_grid is not None and set(c.policy) <= set(c.state_ids())
    for suffix in (".composite", ".composite.json"):
        assert load_composite(c.save(tmp_path / f"g{suffix}")) == c
    g = c.graph()
    assert g.states() == c.state_ids() and set(c.policy) < set(g.states())  # every cell
    edges = {(u, v): d for u, v, d in g.graph.edges(data=True) if d["kind"] == "transition"}
    s, row = next(iter(c.policy.items()))
    for o, q in row.items():
        assert edges[s, o]["q"] == q
    g.to_graphml(tmp_path / "g.graphml")
    assert SkillGraph.read_graphml(tmp_path / "g.graphml") == g


def test_sru_state_graph_has_policy_edges_on_srus(composite):
    g = composite.graph()
    assert g.skills() == ("east", "north", "new_srus")
    d = g.graph.edges["north/n2", "new_srus"]
    assert d["role"] == "policy" and d["greedy"] is True
    assert ("new_srus/new1", "north/n2") in g.graph.edges


def test_compress_and_count_switches():
    seq = ["hallway"] * 3 + ["circle"] * 12 + ["hallway"]
    assert compress_decisions(seq) == "hallway x 3 -> circle x 12 -> hallway"
    assert count_switches(seq) == 2 and count_switches([]) == 0
    assert compress_decisions([]) == ""


def _lines(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize(("old", "new", "match"), [
    ("composite track", "composit track", "expected composite, states"),
    ("segment 1 50", "segment 1 x", "expected an integer for segment steps"),
    ("q_init 0.01", "q_init nan", "expected a number for q_init"),
    ("new_skill new_srus", "new_skill none", "expected skill blocks of"),
    ("IN east/e1 USE east", "IN east/e1 USE north", "expected USE to name an option"),
    ("IN east/e1 USE east Q", "IN nowhere USE east Q", "expected states of the skill"),
])
def test_bad_text_names_the_line(composite, tmp_path, old, new, match):
    text = _lines(composite.to_text(), old, new)
    path = tmp_path / "bad.composite"
    path.write_text(text)
    with pytest.raises(RuleSyntaxError, match=match) as info:
        load_composite(path)
    assert str(path) in str(info.value)
    if "states of the skill" not in match:
        line = next(i for i, t in enumerate(text.split("\n"), 1) if new in t)
        assert info.value.line == line


def test_bad_rule_inside_a_block_has_the_file_line(composite, tmp_path):
    text = composite.to_text()
    lines = text.split("\n")
    k = next(i for i, t in enumerate(lines) if t.startswith("rule n1:"))
    lines[k] = lines[k].replace("IF x is G(", "IF x is H(")
    path = tmp_path / "bad.composite"
    path.write_text("\n".join(lines))
    with pytest.raises(RuleSyntaxError) as info:
        load_composite(path)
    assert info.value.line == k + 1


@pytest.mark.parametrize(("edit", "match"), [
    (lambda d: d.update(format="other"), "expected \"format\""),
    (lambda d: d.update(version=2), "expected \"version\": 1"),
    (lambda d: d.pop("policy"), "expected the key 'policy'"),
    (lambda d: d["skills"][0].update(format="x"), "skills\\[0\\]"),
    (lambda d: d["policy"]["east/e1"].update(east="high"), "expected a finite Q"),
    (lambda d: d["new_states"].clear(), "expected one state per new SRU"),
])
def test_bad_json_is_a_format_error(composite, tmp_path, edit, match):
    doc = composite.to_document()
    edit(doc)
    path = tmp_path / "bad.composite.json"
    path.write_text(json.dumps(doc))
    with pytest.raises(FormatError, match=match):
        load_composite(path)


def test_not_json_and_wrong_suffix(tmp_path):
    path = tmp_path / "x.composite.json"
    path.write_text('{"format": NaN}')
    with pytest.raises(FormatError, match="expected finite numbers"):
        load_composite(path)
    path.write_text("{")
    with pytest.raises(FormatError, match="expected JSON"):
        load_composite(path)
    with pytest.raises(ValueError, match=r"expected a file name ending in \.composite"):
        load_composite(tmp_path / "x.rules")


def test_policy_reports_the_active_skill(composite):
    env = TrackEnv()
    pol = composite.policy_for(env, KW["stimulus_names"])
    obs, _ = env.reset(seed=3)
    assert pol.active_skill is None
    a = pol(obs)
    assert pol.active_skill == "east" and pol.state_id == "east/e1"
    from planner.binding import SkillBinding

    b = SkillBinding(EAST, env, stimuli=pol.mach.stimuli, responses=pol.mach.responses,
                     all_responses=True)
    assert np.allclose(a, b.clip(b.policy(np.asarray(obs, dtype=np.float64))))


def test_keep_option_keeps_the_running_skill_on_ties(tmp_path):
    r = on_track(60, params=SOSParams(state_grid=GRID, applicable_firing=None, keep_option=True))
    c = CompositeSkill.from_result(r)
    assert c.keep_option and "keep_option yes" in c.to_text()
    for suffix in (".composite", ".composite.json"):
        assert load_composite(c.save(tmp_path / f"k{suffix}")).keep_option
    # the same policy without keep_option switches at least as often
    loose = CompositeSkill(c.name, c.skills, c.new_skill, c.new_states, c.policy, c.state_grid,
                           c.applicable_firing, c.min_segment_steps, c.max_segment_steps,
                           c.q_init, False)
    kept = [count_switches(c.run(TrackEnv(), seed=k, **KW)[2]) for k in range(4)]
    free = [count_switches(loose.run(TrackEnv(), seed=k, **KW)[2]) for k in range(4)]
    assert sum(kept) <= sum(free)


def test_bind_new_srus_composite_runs_the_new_sru_as_the_run_did(tmp_path):
    """A composite of a run with ``bind_new_srus`` runs a state's new SRU there, as the
    run's own greedy replay does, though its ``Q`` is below the learned skills' defaults."""
    r = synthesize([EAST, NORTH], PoseTrackEnv(), max_trials=90, seed=1, stop_at_success=False,
                   params=SOSParams(bind_new_srus=True), **KW)
    (s,) = r.new_states
    c = CompositeSkill.from_result(r)
    assert c.bind_new_srus and "bind_new_srus yes" in c.to_text()
    node = r.states[s]
    assert list(c.policy[node]) == ["new_srus"] and c.policy[node]["new_srus"] < c.q_init
    for suffix in (".composite", ".composite.json"):
        assert load_composite(c.save(tmp_path / f"b{suffix}")) == c
    used = False
    for seed in range(4):
        outcome, steps, decisions = c.run(PoseTrackEnv(), seed=seed, **KW)
        ref = run_policy(r, PoseTrackEnv(), seed=seed, **KW)
        assert (outcome, steps) == (ref.outcome, ref.steps)
        merged = [d for i, d in enumerate(decisions) if i == 0 or decisions[i - 1] != d]
        assert tuple(merged) == tuple("new_srus" if o == "new" else o for o in ref.sequence)
        assert len(decisions) == len(ref.states)
        used = used or "new_srus" in decisions
    assert used
    with pytest.raises(RuleSyntaxError, match="expected 'bind_new_srus yes' or 'bind_new_srus "
                       "no', but got 'maybe'"):
        CompositeSkill.from_text(c.to_text().replace("bind_new_srus yes", "bind_new_srus maybe"))


@pytest.mark.parametrize(("keep", "second"), [(True, "north"), (False, "east")])
def test_an_unvisited_state_keeps_or_takes_the_first_option(keep, second):
    # north is best in the start cell; the cell beyond is unvisited (both at q_init)
    c = CompositeSkill("hand", (EAST, NORTH), None, {}, {"grid/0,0": {"east": 0.0, "north": 1.0}},
                       state_grid=GRID, applicable_firing=None, keep_option=keep)
    env = TrackEnv(noise=0.0)
    pol = c.policy_for(env, KW["stimulus_names"])
    obs, _ = env.reset(seed=0)
    for _ in range(12):  # north for 0.5 m: into cell grid/0,1
        obs, *_ = env.step(pol(obs))
    assert pol.decisions[:2] == ["north", second]


def test_values_pass_takes_the_values_the_last_passing_trial_started_with(learned):
    assert learned.q_pass is not None and learned.q_pass.shape == learned.q.shape
    assert not np.array_equal(learned.q_pass, learned.q)  # later trials changed the values
    final = CompositeSkill.from_result(learned, "track")
    passed = CompositeSkill.from_result(learned, "track", values="pass")
    assert passed.policy.keys() == final.policy.keys()
    for s, row in passed.policy.items():
        i = learned.states.index(s)
        for o, q in row.items():
            col = learned.options.index(o) if o in learned.options else len(learned.options) - 1
            want = learned.q[i, col] if o == "new_srus" else learned.q_pass[i, col]
            assert q == want
    with pytest.raises(ValueError, match="values: expected 'final' or 'pass'"):
        CompositeSkill.from_result(learned, "track", values="best")
    never = synthesize([EAST], TrackEnv(), max_trials=2, seed=0,
                       params=SOSParams(create_srus=False), **KW)
    assert not never.success and never.q_pass is None
    with pytest.raises(ValueError, match="no trial passed"):
        CompositeSkill.from_result(never, "track", values="pass")
