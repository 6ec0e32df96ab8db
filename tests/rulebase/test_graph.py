"""The skill graph: queries, exact rebuilds, GraphML and node-link round trips, immutability."""

from __future__ import annotations

import ast
import json
from dataclasses import replace
from pathlib import Path

import matplotlib
import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from skill_strategies import random_skill, skills

from rulebase import SRU, FormatError, Gaussian, Skill, SkillGraph, Variable
from rulebase.common import common_sru_candidates, merge_common
from rulebase.graph import sru_attributes
from rulebase.graph_readwrite import from_scalars, to_scalars
from rulebase.resolution import reduce_skill, resolution_provenance, resolution_tree

matplotlib.use("Agg")


def labelled_skill() -> Skill:
    st = (Variable("right", 0.0, 4.0, "m", (("near", 0.3), ("far", 2.0)), "the right wall"),
          Variable("theta", -90.0, 90.0, "µdeg\r"))
    rs = (Variable("turn", -1.0, 1.0, "rad/s"),)
    srus = (SRU((Gaussian(0.1 + 0.2, 1e-9), Gaussian(-0.0, 1.0 / 3.0)), (Gaussian(5e-324, 1e100),),
                "a.1"),
            SRU((Gaussian(3.0, 0.5), Gaussian(45.0, 10.0)), (Gaussian(-0.5, 0.2),), "b-2"))
    return Skill("wall_follow", st, rs, srus, and_op="product", or_op="max")


def two_skill_graph() -> SkillGraph:
    a = replace(random_skill(1, p=2, q=2, k=6), name="circle")
    b = replace(random_skill(2, p=2, q=2, k=9), name="ellipse")
    g = SkillGraph.from_skills(a, b)
    g = merge_common(g, "circle", "ellipse", common_sru_candidates(a, b, 0.1)[:3])
    return g.with_transitions([
        ("circle/r0", "ellipse", 0.25),
        ("ellipse/r3", "circle", np.float64(-1.5), {"visits": np.int64(4), "note": "x"}),
    ])


def graph_data(G: nx.DiGraph):
    return (dict(G.nodes(data=True)), {(u, v): d for u, v, d in G.edges(data=True)})


def test_queries_and_exact_rebuild():
    sk = labelled_skill()
    other = replace(random_skill(0, p=2, q=1, k=3), name="other")
    g = SkillGraph.from_skills(sk, other)
    assert g.skills() == ("wall_follow", "other")
    assert g.srus("wall_follow") == ("wall_follow/a.1", "wall_follow/b-2")
    assert g.srus("other") == ("other/r0", "other/r1", "other/r2")
    assert g.pool_size() == 5 and g.shared_srus("wall_follow", "other") == ()
    assert g.skill("wall_follow") == sk and g.skill("other") == other
    assert g.sru("wall_follow/a.1") == sk.srus[0]
    assert g.owners("other/r1") == ("other",)
    n = g.graph.nodes["wall_follow/a.1"]
    assert n == {"kind": "sru", "name": "a.1", "origin": "wall_follow", "sru": sk.srus[0]}
    assert n["sru"] is sk.srus[0]  # the node holds the value, not a copy or text
    s = g.graph.nodes["wall_follow"]
    assert s["stimuli"] is sk.stimuli and s["responses"] is sk.responses
    assert g.graph.edges["wall_follow", "wall_follow/b-2"] == {"kind": "has", "order": 1}
    with pytest.raises(KeyError, match="expected one of the skills"):
        g.skill("nope")
    with pytest.raises(KeyError, match="SRU node id"):
        g.sru("wall_follow")


def test_sru_ids_are_unique_across_skills_with_the_same_sru_names():
    a = replace(random_skill(1, k=4), name="a")
    b = replace(random_skill(2, k=4), name="b")  # both name their SRUs r0..r3
    g = SkillGraph.from_skills(a, b)
    assert g.pool_size() == 8 and set(g.srus("a")).isdisjoint(g.srus("b"))


def test_add_skill_returns_a_new_graph_and_leaves_the_input():
    g = SkillGraph.from_skills(labelled_skill())
    before = graph_data(g.graph)
    h = g.add_skill(replace(random_skill(3), name="new"))
    assert graph_data(g.graph) == before and g.skills() == ("wall_follow",)
    assert h.skills() == ("wall_follow", "new")
    with pytest.raises(ValueError, match="already in the graph"):
        h.add_skill(labelled_skill())
    with pytest.raises(TypeError, match="expected a Skill"):
        g.add_skill("skill")


def test_graph_is_frozen_and_constructor_copies():
    G = SkillGraph.from_skills(labelled_skill()).to_networkx()
    g = SkillGraph(G)
    with pytest.raises(nx.NetworkXError):
        g.graph.add_node("x", kind="skill")
    G.remove_node("wall_follow/a.1")
    assert "wall_follow/a.1" in g.graph and g.skill("wall_follow") == labelled_skill()
    assert SkillGraph() == SkillGraph(nx.DiGraph()) and SkillGraph().skills() == ()


def test_graphml_reads_back_with_networkx_and_as_a_skill_graph(tmp_path):
    g = two_skill_graph().add_skill(labelled_skill())
    path = tmp_path / "g.graphml"
    g.to_graphml(path)
    G = nx.read_graphml(path)
    assert graph_data(G) == graph_data(to_scalars(g.graph))
    back = SkillGraph.read_graphml(path)
    assert back == g
    for name in g.skills():
        assert back.skill(name) == g.skill(name)
    assert back.transitions() == g.transitions()


def test_node_link_reads_back_with_networkx_and_as_a_skill_graph(tmp_path):
    g = two_skill_graph().add_skill(labelled_skill())
    path = tmp_path / "g.json"
    data = g.to_node_link(path)
    G = nx.node_link_graph(json.loads(path.read_text()), edges="edges")
    assert graph_data(G) == graph_data(to_scalars(g.graph))
    assert SkillGraph.from_node_link(path) == g == SkillGraph.from_node_link(data)
    assert SkillGraph.from_node_link(path).skill("wall_follow") == labelled_skill()


def test_files_hold_text_and_reading_rebuilds_the_values_exactly(tmp_path):
    sk = labelled_skill()
    g = two_skill_graph().add_skill(sk)
    G = to_scalars(g.graph)
    n = G.nodes["wall_follow/a.1"]
    assert list(n) == ["kind", "name", "origin", "premise", "consequent"]
    assert json.loads(n["premise"]) == [[0.1 + 0.2, 1e-9], [-0.0, 1.0 / 3.0]]
    assert json.loads(G.nodes["wall_follow"]["stimuli"])[0]["labels"] == [["near", 0.3],
                                                                          ["far", 2.0]]
    for n, d in G.nodes(data=True):
        assert all(isinstance(v, (str, int, float, bool)) for v in d.values()), n
    back = from_scalars(G)
    assert graph_data(back) == graph_data(g.graph)
    for n in g.graph:  # attribute order survives both ways
        assert list(back.nodes[n]) == list(g.graph.nodes[n])
    g.to_graphml(tmp_path / "g.graphml")
    g.to_node_link(tmp_path / "g.json")
    for h in (SkillGraph.read_graphml(tmp_path / "g.graphml"),
              SkillGraph.from_node_link(tmp_path / "g.json")):
        assert graph_data(h.graph) == graph_data(g.graph)
        assert all(list(h.graph.nodes[n]) == list(g.graph.nodes[n]) for n in g.graph)
        m = h.graph.nodes["wall_follow/a.1"]["sru"]
        assert m == sk.srus[0] and m.premise[1].mean == -0.0
        assert str(m.premise[1].mean) == "-0.0" and m.consequent[0].mean == 5e-324
        h.to_graphml(tmp_path / "again.graphml")
        assert (tmp_path / "again.graphml").read_bytes() == (tmp_path / "g.graphml").read_bytes()


def test_values_are_checked_on_the_nodes_and_in_the_files(tmp_path):
    sk = labelled_skill()
    G = SkillGraph.from_skills(sk).to_networkx()
    G.nodes["wall_follow/a.1"]["sru"] = "[[0.3, 1e-9]]"  # text where the SRU belongs
    with pytest.raises(FormatError, match="sru"):
        SkillGraph(G)
    G = SkillGraph.from_skills(sk).to_networkx()
    G.nodes["wall_follow/a.1"]["name"] = "other"
    with pytest.raises(FormatError, match="its SRU's"):
        SkillGraph(G)
    G = SkillGraph.from_skills(sk).to_networkx()
    G.nodes["wall_follow"]["stimuli"] = ("right",)
    with pytest.raises(FormatError, match="tuple of Variable"):
        SkillGraph(G)
    with pytest.raises(ValueError, match="other than"):
        sru_attributes(sk.srus[0], "wall_follow", premise=1)
    H = to_scalars(SkillGraph.from_skills(sk).graph)
    H.nodes["wall_follow/a.1"]["premise"] = "[[0.3]]"
    nx.write_graphml(H, tmp_path / "bad.graphml")
    with pytest.raises(FormatError, match="mean, sigma"):
        SkillGraph.read_graphml(tmp_path / "bad.graphml")


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sk=skills(max_srus=6))
def test_any_skill_survives_both_exports(tmp_path_factory, sk):
    g = SkillGraph.from_skills(sk)
    d = tmp_path_factory.mktemp("rt")
    g.to_graphml(d / "g.graphml")
    g.to_node_link(d / "g.json")
    assert SkillGraph.read_graphml(d / "g.graphml").skill(sk.name) == sk
    assert SkillGraph.from_node_link(d / "g.json").skill(sk.name) == sk
    assert SkillGraph.read_graphml(d / "g.graphml") == g == SkillGraph.from_node_link(d / "g.json")


def test_transitions_are_sanitised_and_checked():
    g = two_skill_graph()
    e = g.graph.edges["ellipse/r3", "circle"]
    assert e == {"kind": "transition", "q": -1.5, "visits": 4, "note": "x"}
    assert type(e["q"]) is float and type(e["visits"]) is int
    before = graph_data(g.graph)
    h = g.with_transitions([("circle/r0", "ellipse", 0.75)])  # replaces the Q-value
    assert dict(((u, v), q) for u, v, q in h.transitions())[("circle/r0", "ellipse")] == 0.75
    assert graph_data(g.graph) == before
    with pytest.raises(KeyError, match="existing node"):
        g.with_transitions([("circle/r0", "nowhere", 0.1)])
    with pytest.raises(ValueError, match="'has' edge"):
        g.with_transitions([("circle", "circle/r1", 0.1)])
    with pytest.raises(TypeError, match="str, int, float or bool"):
        g.with_transitions([("circle/r0", "ellipse", 0.1, {"path": [1, 2]})])
    with pytest.raises(TypeError, match="str, int, float or bool"):
        g.with_transitions([("circle/r0", "ellipse", None)])
    with pytest.raises(ValueError, match="finite"):
        g.with_transitions([("circle/r0", "ellipse", float("nan"))])
    with pytest.raises(ValueError, match=r"\(u, v, q\)"):
        g.with_transitions([("circle/r0", "ellipse")])


def test_states_are_nodes_with_scalar_attributes_that_survive_both_exports(tmp_path):
    g = two_skill_graph()
    before = graph_data(g.graph)
    h = g.with_states([("grid/0,1", {"state_index": np.int64(0), "x_low": 0.1 + 0.2}),
                       ("circle/r0", {"state_index": 1, "singular": True})])
    assert graph_data(g.graph) == before  # the input is left as it was
    assert h.states() == ("grid/0,1",)
    assert h.graph.nodes["grid/0,1"] == {"kind": "state", "name": "grid/0,1", "state_index": 0,
                                         "x_low": 0.30000000000000004}
    d = h.graph.nodes["circle/r0"]
    assert d["singular"] is True and d["sru"] == g.sru("circle/r0")  # the SRU kept
    h = h.with_states([("grid/0,1", {"state_index": 7})]).with_transitions(
        [("grid/0,1", "circle", -2.5, {"role": "policy", "greedy": True})])
    assert h.graph.nodes["grid/0,1"]["state_index"] == 7 and h.graph.nodes["grid/0,1"]["x_low"]
    h.to_graphml(tmp_path / "s.graphml")
    assert SkillGraph.read_graphml(tmp_path / "s.graphml") == h
    assert SkillGraph.from_node_link(h.to_node_link(tmp_path / "s.json")) == h
    with pytest.raises(ValueError, match="is a skill"):
        g.with_states([("circle", {"x": 1})])
    with pytest.raises(ValueError, match=r"other than .*'origin'"):
        g.with_states([("circle/r0", {"origin": "x"})])
    with pytest.raises(ValueError, match=r"other than \['kind', 'name'\]"):
        g.with_states([("grid/0", {"kind": "sru"})])
    with pytest.raises(TypeError, match="str, int, float or bool"):
        g.with_states([("grid/0", {"bounds": (0, 1)})])
    with pytest.raises(ValueError, match=r"\(node id, attrs\) pairs"):
        g.with_states([("grid/0",)])


def test_a_policy_over_grid_cells_is_drawn_on_its_grid():
    from matplotlib.figure import Figure

    from rulebase.graph_drawing import draw_policy, grid_layout

    g = SkillGraph.from_skills(labelled_skill(), replace(labelled_skill(), name="other"))
    cells = [(f"grid/{i},{j},{k}", {"x_low": 0.5 * i, "y_low": -1.0 + j, "z_low": float(k)})
             for i in range(3) for j in range(2) for k in range(2)]
    g = g.with_states(cells).with_transitions([
        ("grid/0,0,0", "wall_follow", 1.0, {"role": "policy", "greedy": True}),
        ("grid/0,0,0", "other", 0.5, {"role": "policy", "greedy": False}),
        ("grid/2,1,1", "other", -1.0, {"role": "policy", "greedy": True}),
        ("wall_follow/a.1", "grid/2,1,1", 0.0, {"role": "new_sru_state"}),
        ("wall_follow", "other", -0.5, {"role": "switch", "count": 3}),
    ])
    pos = grid_layout(g, x=("x", "z"), y="y")
    # x: the cell of x, then blocks of 3 cells and a gap per z; y: the cell of y
    assert pos["grid/0,0,0"] == (0.0, 0.0) and pos["grid/2,1,1"] == (2.0 + 4.0, 1.0)
    assert pos["grid/1,0,1"] == (5.0, 0.0)
    ax = Figure().add_subplot()
    assert draw_policy(g, x=("x", "z"), y="y", ax=ax) is ax
    assert "greedy option of 2 cells" in ax.get_title() and "1 new SRUs" in ax.get_title()
    with pytest.raises(ValueError, match="'w_low'"):
        grid_layout(g, x="w", y="y")
    with pytest.raises(ValueError, match="with state nodes, but it has none"):
        grid_layout(two_skill_graph(), x="x", y="y")


def test_shared_srus_after_merging():
    g = two_skill_graph()
    shared = g.shared_srus("circle", "ellipse")
    assert len(shared) == 3 and g.pool_size() == 15 - 3
    for n in shared:
        assert n.startswith("circle+ellipse/") and g.owners(n) == ("circle", "ellipse")
        assert len(g.provenance(n)) == 2


def test_foreign_or_broken_graphs_are_refused(tmp_path):
    G = nx.DiGraph()
    G.add_node("x", kind="robot")
    with pytest.raises(FormatError, match="kind"):
        SkillGraph(G)
    G = SkillGraph.from_skills(labelled_skill()).to_networkx()
    G.edges["wall_follow", "wall_follow/a.1"]["order"] = 1  # two SRUs at order 1
    with pytest.raises(FormatError, match="unique SRU orders"):
        SkillGraph(G)
    G = SkillGraph.from_skills(labelled_skill()).to_networkx()
    G.add_edge("wall_follow/a.1", "wall_follow", kind="has", order=5)
    with pytest.raises(FormatError, match="skill -> sru"):
        SkillGraph(G)
    H = nx.path_graph(3, create_using=nx.DiGraph)
    nx.write_graphml(H, tmp_path / "plain.graphml")
    with pytest.raises(FormatError, match="fuzzy-skills-graph"):
        SkillGraph.read_graphml(tmp_path / "plain.graphml")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(FormatError, match="node-link"):
        SkillGraph.from_node_link(tmp_path / "bad.json")
    with pytest.raises(TypeError, match="DiGraph"):
        SkillGraph(nx.Graph())


def test_draw_and_notebook_reprs():
    sk = random_skill(4, p=3, k=20)
    T = resolution_tree(sk, seed=0)
    g = resolution_provenance(SkillGraph.from_skills(reduce_skill(sk, 8, seed=0)), T)
    g = g.add_skill(replace(random_skill(5, p=3, k=5), name="other"))
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    assert g.draw(ax=ax) is ax
    assert "2 skills, 13 SRUs in the pool" in ax.get_title()
    png = g._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    html = g._repr_html_()
    assert "random" in html and "other" in html
    assert "13 SRUs in the pool" in repr(g)


def test_graph_modules_import_no_transform_and_have_no_method_twins():
    import rulebase

    for mod in ("graph", "graph_readwrite", "graph_drawing"):
        tree = ast.parse((Path(rulebase.__file__).parent / f"{mod}.py").read_text("utf-8"))
        imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        assert not imported & {"resolution", "common", "rulebase.resolution", "rulebase.common"}
    assert not hasattr(SkillGraph, "with_resolution")  # resolution_provenance(graph, tree)


def renamed(skill: Skill, name: str, prefix: str) -> Skill:
    srus = tuple(replace(u, name=f"{prefix}{i}") for i, u in enumerate(skill.srus))
    return replace(skill, name=name, srus=srus)


@pytest.mark.parametrize("size", [(10, 5), (9, 4.5), (4, 3)])
def test_every_label_of_a_drawing_is_inside_the_axes_and_the_figure(size):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.text import Text

    sk = random_skill(4, p=3, k=20)
    T = resolution_tree(sk, seed=0)
    g = resolution_provenance(SkillGraph.from_skills(reduce_skill(sk, 8, seed=0)), T)
    g = g.add_skill(replace(random_skill(5, p=3, k=5), name="a_long_skill_name"))
    plain = SkillGraph.from_skills(renamed(random_skill(1, p=2, k=8), "circle", "L8_"),
                                   renamed(random_skill(2, p=2, k=16), "ellipse", "L16_"))
    for graph in (g, two_skill_graph(), plain):  # plain: the pool is the bottom row
        fig = Figure(figsize=size)
        canvas = FigureCanvasAgg(fig)
        ax = graph.draw(ax=fig.add_subplot())
        canvas.draw()
        renderer = canvas.get_renderer()
        texts = [t for t in fig.findobj(Text) if t.get_visible() and t.get_text()]
        assert sum(t.get_rotation() == 90 for t in texts) == graph.pool_size()
        for t in texts:
            box = t.get_window_extent(renderer)
            # networkx's labels are clipped to the axes (clip_on with the axes patch)
            clipped = t.get_clip_on() and (t.get_clip_box() is not None
                                           or t.get_clip_path() is not None)
            inside = ax.bbox if clipped else fig.bbox
            assert (box.x0 >= inside.x0 - 0.5 and box.x1 <= inside.x1 + 0.5
                    and box.y0 >= inside.y0 - 0.5 and box.y1 <= inside.y1 + 0.5), (
                t.get_text(), box.bounds, inside.bounds)
            assert fig.bbox.x0 <= box.x0 and box.x1 <= fig.bbox.x1
            assert fig.bbox.y0 <= box.y0 and box.y1 <= fig.bbox.y1
