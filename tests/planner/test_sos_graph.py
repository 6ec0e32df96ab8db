"""SOS over the skill graph: the states are graph nodes, the learned values live on its edges,
and the result is a graph (docs/readings/synthesis.md section 12)."""

from __future__ import annotations

import numpy as np
import pytest
from test_sos import EAST, GRID, KW, NORTH, TrackEnv, on_track

from planner.composite import CompositeSkill, load_composite
from planner.sos import (
    NEW_OPTION,
    SOSMachine,
    SOSParams,
    policy_graph,
    q_from_graph,
    run_policy,
    state_nodes,
)
from rulebase import SkillGraph


@pytest.fixture(scope="module")
def on_srus():
    return on_track(60)


@pytest.fixture(scope="module")
def on_grid():
    return on_track(params=SOSParams(state_grid=GRID, applicable_firing=None))


def _policy_edges(g: SkillGraph) -> dict[tuple[str, str], dict]:
    return {(u, v): d for u, v, d in g.graph.edges(data=True)
            if d["kind"] == "transition" and d["role"] == "policy"}


def test_the_machine_learns_over_grid_cells_that_are_graph_nodes():
    p = SOSParams(state_grid=GRID, applicable_firing=None)
    mach = SOSMachine(SkillGraph.from_skills(EAST, NORTH), TrackEnv(), KW["stimulus_names"], p)
    assert mach.graph.states() == mach.states and len(mach.states) == 12 * 8
    assert mach.graph.skills() == ("east", "north")  # the options' nodes
    G = mach.graph.graph
    for i, node in enumerate(mach.states):  # the Q rows' order
        assert G.nodes[node]["state_index"] == i and G.nodes[node]["kind"] == "state"
    d = G.nodes["grid/3,2"]  # x in [1.5, 2.0), y in [1.0, 1.5)
    assert (d["x_low"], d["x_high"], d["y_low"], d["y_high"]) == (1.5, 2.0, 1.0, 1.5)
    assert G.nodes["grid/11,7"]["x_high"] == 6.0 and G.nodes["grid/0,0"]["y_low"] == 0.0
    # each cell's bounds hold the point the machine puts in it
    for x in ((1.7, 1.2), (0.0, 0.0), (5.99, 3.99), (2.25, 3.1)):
        node = G.nodes[mach.states[mach.cell(np.array(x))]]
        assert node["x_low"] <= x[0] < node["x_high"] and node["y_low"] <= x[1] < node["y_high"]


def test_sru_states_are_the_graphs_sru_nodes():
    mach = SOSMachine(SkillGraph.from_skills(EAST, NORTH), TrackEnv(), KW["stimulus_names"],
                      SOSParams())
    G = mach.graph.graph
    assert mach.graph.states() == ()  # no extra nodes: the SRUs are the states
    assert [G.nodes[n]["state_index"] for n in mach.states] == [0, 1, 2, 3]
    assert all(G.nodes[n]["kind"] == "sru" for n in mach.states)


def test_a_grid_of_unknown_range_needs_the_stimuli():
    with pytest.raises(ValueError, match="range of stimulus 'x'"):
        state_nodes(("grid/0", "grid/1"), (("x", 2, None, None),), ())
    with pytest.raises(ValueError, match="expected 3 cells"):
        state_nodes(("grid/0", "grid/1"), (("x", 3, 0.0, 1.0),))


@pytest.mark.parametrize("which", ["on_srus", "on_grid"])
def test_result_graph_holds_every_visited_state_option_with_its_values(which, request):
    r = request.getfixturevalue(which)
    g = r.graph
    names = r.option_nodes()
    assert names[-1] == r.new_skill.name == "new_srus"
    edges = _policy_edges(g)
    expect = {(r.states[s], names[o]) for s in range(len(r.states))
              for o in range(len(names)) if r.visits[s, o] > 0}
    expect |= {(r.states[s], names[-1]) for s in r.new_states}
    assert set(edges) == expect and len(expect) > 3
    for (u, v), d in edges.items():
        s, o = r.states.index(u), names.index(v)
        assert d["q"] == r.q[s, o] and d["visits"] == r.visits[s, o]
    greedy = {u: v for (u, v), d in edges.items() if d["greedy"]}
    assert greedy == {s: (names[-1] if o == NEW_OPTION else o) for s, o in r.policy().items()}
    # per state: n(s), whether it became singular, the inner loop's trials
    G = g.graph
    for s, node in enumerate(r.states):
        d = G.nodes[node]
        assert d["failures"] == r.failures[s] and d["inner_trials"] == r.inner_trials[s]
        assert d["singular"] is (s in r.singular_states)
    assert any(G.nodes[r.states[s]]["singular"] for s in r.singular_states)
    # each new SRU linked to the state it was born in
    born = {(u, v): d for u, v, d in G.edges(data=True) if d.get("role") == "new_sru_state"}
    assert born == {(f"new_srus/{sru.name}", r.states[s]): {
        "kind": "transition", "q": 0.0, "role": "new_sru_state", "trial": t, "candidate": a}
        for sru, s, t, a in zip(r.new_skill.srus, r.new_states, r.new_sru_trials,
                                r.new_actions, strict=True)}
    # the switches as before: skill -> skill
    sw = [(u, v) for u, v, d in G.edges(data=True) if d.get("role") == "switch"]
    assert sw and all(u in ("east", "north") and v in ("east", "north") for u, v in sw)


@pytest.mark.parametrize("which", ["on_srus", "on_grid"])
def test_the_values_read_back_from_the_edges_are_q(which, request, tmp_path):
    r = request.getfixturevalue(which)
    np.testing.assert_array_equal(r.values_from_graph(), r.q)
    r.graph.to_graphml(tmp_path / "g.graphml")
    back = SkillGraph.read_graphml(tmp_path / "g.graphml")
    assert back == r.graph
    np.testing.assert_array_equal(r.values_from_graph(back), r.q)
    r.graph.to_node_link(tmp_path / "g.json")
    back = SkillGraph.from_node_link(tmp_path / "g.json")
    assert back == r.graph
    np.testing.assert_array_equal(r.values_from_graph(back), r.q)


def test_q_from_graph_refuses_a_graph_without_its_rows(on_srus):
    with pytest.raises(ValueError, match="options among"):
        q_from_graph(on_srus.graph, ("east", "north"), 0.0)
    H = on_srus.graph.to_networkx()
    H.nodes["east/e2"]["state_index"] = 0
    with pytest.raises(ValueError, match=r"state_index 0\.\.3 once each"):
        q_from_graph(SkillGraph(H), on_srus.option_nodes(), 0.0)


@pytest.mark.parametrize("which", ["on_srus", "on_grid"])
def test_the_composites_graph_is_the_results_by_one_function(which, request, tmp_path):
    r = request.getfixturevalue(which)
    c = CompositeSkill.from_result(r, "track")
    for g in (c.graph(), load_composite(c.save(tmp_path / "c.composite")).graph()):
        # the same nodes (the composite knows no failure counts), the same policy edges
        assert set(g.graph.nodes) == set(r.graph.graph.nodes)
        for n, d in g.graph.nodes(data=True):
            assert d.items() <= r.graph.graph.nodes[n].items()
        mine, theirs = _policy_edges(g), _policy_edges(r.graph)
        assert set(mine) == set(theirs)
        for e, d in mine.items():
            assert (d["q"], d["greedy"]) == (theirs[e]["q"], theirs[e]["greedy"])
        born = [(u, v) for u, v, d in g.graph.edges(data=True)
                if d.get("role") == "new_sru_state"]
        assert born == [("new_srus/new1", r.states[r.new_states[0]])]
        np.testing.assert_array_equal(q_from_graph(g, c.options, c.q_init), r.q)
    g.to_graphml(tmp_path / "c.graphml")
    assert SkillGraph.read_graphml(tmp_path / "c.graphml") == g


def test_run_policy_runs_the_result_graphs_skills(on_grid):
    run = run_policy(on_grid, TrackEnv(), seed=3, **KW)
    assert run.states[0] == on_grid.states.index("grid/0,0")


def test_policy_graph_needs_the_new_skill_for_new_srus():
    g = SkillGraph.from_skills(EAST)
    with pytest.raises(ValueError, match="expected a new skill"):
        policy_graph(g, {}, None, {"new1": ("east/e1", {})})
    h = policy_graph(g, {"east/e1": {"east": (-1.0, {})}},
                     switches=[("east", "east", 2.0, {"count": 1})])
    assert h.graph.edges["east/e1", "east"] == {"kind": "transition", "q": -1.0,
                                                "role": "policy", "greedy": True}
    with pytest.raises(ValueError, match="expected a new skill for the bound states"):
        policy_graph(g, {"east/e1": {"east": (-1.0, {})}}, bound=["east/e1"])


def test_policy_graph_needs_the_new_sru_edge_in_a_bound_state(on_grid):
    r = on_grid
    assert r.new_skill is not None
    g = SkillGraph.from_skills(EAST, NORTH)
    with pytest.raises(ValueError, match="expected an edge to 'new_srus' in the bound state"):
        policy_graph(g, {"east/e1": {"east": (5.0, {})}}, r.new_skill, bound=["east/e1"])
    h = policy_graph(g, {"east/e1": {"east": (5.0, {}), r.new_skill.name: (-1.0, {})}},
                     r.new_skill, bound=["east/e1"])
    greedy = {v: d["greedy"] for _, v, d in h.graph.out_edges("east/e1", data=True)}
    assert greedy == {"east": False, r.new_skill.name: True}  # bound, whatever the values


def test_a_state_bound_to_its_new_sru_keeps_its_values_on_the_graph():
    """With ``bind_new_srus``, the learned skills' values in a state with a new SRU stay on
    its edges (read back as ``Q``), and the new SRU's edge is its greedy one."""
    from test_sos import PoseTrackEnv

    from planner.sos import synthesize

    r = synthesize([EAST, NORTH], PoseTrackEnv(), max_trials=90,
                   params=SOSParams(bind_new_srus=True), **{**KW, "seed": 1,
                                                            "stop_at_success": False})
    (s,) = r.new_states
    learned = [o for o in range(len(r.skills)) if r.visits[s, o] > 0]
    assert learned and (r.q[s, learned] != r.params.q_init).any()  # values to keep
    np.testing.assert_array_equal(r.values_from_graph(), r.q)
    out = {v: d for _, v, d in r.graph.graph.out_edges(r.states[s], data=True)
           if d.get("role") == "policy"}
    names = r.option_nodes()
    assert set(out) == {names[o] for o in learned} | {names[-1]}
    assert [v for v, d in out.items() if d["greedy"]] == [names[-1]]
    assert r.policy()[r.states[s]] == NEW_OPTION
