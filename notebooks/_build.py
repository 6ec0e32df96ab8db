"""Write the notebooks from their cells (run: python notebooks/_build.py).

The notebooks are stored without outputs; the tests execute them with small settings.
"""

import hashlib
from pathlib import Path

import nbformat

HERE = Path(__file__).parent


def notebook(cells):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nb.cells = [
        nbformat.v4.new_markdown_cell(src) if kind == "md" else nbformat.v4.new_code_cell(src)
        for kind, src in cells
    ]
    for i, cell in enumerate(nb.cells):  # ids from the content: a rebuild changes nothing else
        cell.id = hashlib.sha1(f"{i}:{cell.source}".encode()).hexdigest()[:8]
    return nb


DECOMPOSITION = [
    (
        "md",
        """# Skill decomposition: the hallway (the paper's experiment 1)

A programmed demonstrator plays the paper's human ("when you near a wall, turn toward the other
side", graded as a person steers: the nearer the wall, the harder the turn) in a straight
hallway; like the paper's demonstrations, it sweeps from wall to wall. FALCON learns its
behaviour as initial SRUs, the resolution binary tree reduces them, and the adaptive heuristic
critic tunes a small level until the robot passes the hallway.

`SMALL = True` keeps every step short (the tests run this notebook); set it to `False` for the
paper's settings.""",
    ),
    (
        "code",
        """import os

import matplotlib.pyplot as plt

import planner
import robot  # noqa: F401  (registers the Gymnasium environments)
from robot.experiments.experiment1 import (
    Exp1Config,
    demonstrate,
    hallway_env,
    learn,
    tree,
    turn_profile,
)
from robot.plotting import plot_trajectories
from robot.simulate import run_episode
from rulebase import SkillGraph
from rulebase.resolution import resolution_provenance, tree_levels

SMALL = os.environ.get("FUZZY_SKILLS_SMALL", "1") == "1"
SEED = 0
config = Exp1Config(demo_seconds=120 if SMALL else 480, learner={"epochs": 40} if SMALL else {})
env = hallway_env()""",
    ),
    ("md", "## 1. Demonstrations at 10 Hz"),
    (
        "code",
        """demos = demonstrate(config, SEED)
X, Y = demos.X, demos.Y
print(X.shape, Y.shape, demos.names)
demo = run_episode(config.make_demonstrator(SEED), env, seed=SEED,
                   options={"start_angle_deg": 30})
print("demonstrator:", demo.reason, f"zig-zag {demo.zigzag:.2f}")
plot_trajectories(env.world, demo.trajectory, title="the demonstrator (Fig. 11a)");""",
    ),
    ("md", "## 2. FALCON: initial SRUs"),
    (
        "code",
        """learner = learn(config, demos, SEED)
initial = learner.skill_
print(initial.n_srus, "initial SRUs")
print("\\n".join(str(initial).splitlines()[:14]))""",
    ),
    (
        "code",
        """plt.plot(learner.loss_curve_)
plt.xlabel("epoch")
plt.ylabel("loss")
plt.yscale("log");""",
    ),
    ("md", "## 3. The resolution binary tree"),
    (
        "code",
        """rbt = tree(config, initial, X, SEED)  # distances normalised over the demos' range
levels = tree_levels(rbt)
for n in sorted(levels, reverse=True):
    print(f"level {n:4d}: {levels[n].n_srus} SRUs")""",
    ),
    (
        "code",
        """graph = resolution_provenance(SkillGraph.from_skills(levels[8]), rbt)
graph.draw();""",
    ),
    ("md", "## 4. Every level once, from 30 degrees"),
    (
        "code",
        """runs = {n: run_episode(levels[n], env, seed=SEED, options={"start_angle_deg": 30})
        for n in sorted(levels, reverse=True) if n >= 8}
for n, r in runs.items():
    print(f"{n:4d} SRUs: {'pass' if r.success else r.reason:10s} zig-zag {r.zigzag:.2f}"
          f" sweep {r.sweep:.2f} m, command variation {r.command_variation:.2f}")
plot_trajectories(env.world, [r.trajectory for r in runs.values()],
                  labels=[f"{n} SRUs" for n in runs], title="levels (Fig. 12)");""",
    ),
    (
        "md",
        """How hard each level turns away from the walls (at heading 0): each merge of the tree
averages an SRU that turns with one that goes straight, so the small levels turn away more
weakly than the large ones (not at every step down). The rule has no term that turns the
robot back to the hallway's direction; in the full run (seed 0) 16 and 8 SRUs, which turn
away at a quarter of the bottom level's rate, swing slower (fewer reversals) and wider (a
larger sweep), and weaker still, the robot meets the wall.""",
    ),
    (
        "code",
        """quiet = config.make_demonstrator(SEED, noise=0.0)  # the rule without its turn noise
for name, c in [("demonstrator", quiet)] + [(f"{n} SRUs", levels[n]) for n in runs]:
    prof = turn_profile(c)
    plt.plot(prof.position, prof.turn_rate, label=f"{name} ({prof.turn_away:.2f})")
plt.xlabel("lateral position (-1 right wall, +1 left wall)")
plt.ylabel("turn rate (rad/s)")
plt.legend(fontsize=7);""",
    ),
    ("md", "## 5. Reinforcement refinement of 8 SRUs (AHC)"),
    (
        "code",
        """stats = planner.run_tests(levels[8], hallway_env,
                          n_tests=2 if SMALL else 100, seed=SEED,
                          max_trials=20 if SMALL else 100, params=config.refine_params,
                          max_steps=config.max_steps, options={"start_angle_deg": 30}, workers=0)
print("achievement rate", stats.achievement_rate)
print("trials used", [r.trials_used for r in stats.results])""",
    ),
    (
        "code",
        """tuned = stats.skill
if tuned is not None:
    r = run_episode(tuned, env, seed=SEED, options={"start_angle_deg": 30})
    print("tuned 8 SRUs:", "pass" if r.success else r.reason)
    plot_trajectories(env.world, r.trajectory, title="refined 8 SRUs (Fig. 13)")
    print(tuned)""",
    ),
]

SYNTHESIS = [
    (
        "md",
        """# Skill synthesis: common SRUs and SOS (the paper's experiments 2 and 3)

Two similar skills, travelling around an ellipse and around a circle, are learned from an orbit
follower; the SRUs they can share are found by rule similarity and kept only where refinement on
both tasks still succeeds. Then the self-organizing-skill algorithm (SOS) sequences a hallway skill
and a circle skill to pass a hallway with an obstacle, creating new SRUs where both fail.

`SMALL = True` keeps every step short (the tests run this notebook); `False` gives the paper's
budgets.""",
    ),
    (
        "code",
        """import os

import matplotlib.pyplot as plt

import planner
from robot.demonstrators import make_demonstrator, record_demonstrations
from robot.envs import make_env
from robot.experiments import experiment2, experiment3  # registers the environments
from robot.experiments.stages import task_env
from robot.plotting import plot_trajectories
from robot.simulate import run_episode
from rulebase import SkillLearner, reduce_skill
from rulebase.common import similarity_matrix

SMALL = os.environ.get("FUZZY_SKILLS_SMALL", "1") == "1"
SEED = 0
config = experiment2.Exp2Config.quick() if SMALL else experiment2.Exp2Config()""",
    ),
    ("md", "## 1. Two orbit skills, learned and reduced to the paper's sizes (16 and 8 SRUs)"),
    (
        "code",
        """skills = {}
for task, size in (("ellipse", 16), ("circle", 8)):
    demo = make_demonstrator(task, seed=SEED)
    X, Y, names = record_demonstrations(task, seconds=60.0 if SMALL else config.demo_seconds,
                                        seed=SEED, demonstrator=demo)
    env = make_env(task)
    learner = SkillLearner(random_state=SEED, name=task, **config.learner)
    learner.fit(X, Y, stimuli=env.stimuli, responses=env.responses)
    skills[task] = reduce_skill(learner.skill_, size, seed=SEED)
    r = run_episode(skills[task], env, seed=SEED)
    print(f"{task}: {learner.skill_.n_srus} initial SRUs -> {skills[task].n_srus};",
          "greedy lap:", "pass" if r.success else r.reason)
    env.close()
print(skills["circle"])""",
    ),
    ("md", "## 2. Rule similarity and common-SRU candidates"),
    (
        "code",
        """S = similarity_matrix(skills["ellipse"], skills["circle"])
plt.imshow(S, cmap="viridis")
plt.xlabel("circle SRU")
plt.ylabel("ellipse SRU")
plt.colorbar(label="S_rule")
print(planner.candidate_table(skills["ellipse"], skills["circle"], [0.41, 0.38, 0.27, 0.05]))""",
    ),
    ("md", "## 3. Common SRUs, verified by refinement on both tasks"),
    (
        "code",
        """common = planner.find_common_srus(
    skills["ellipse"], task_env("ellipse"), skills["circle"], task_env("circle"),
    thresholds=(0.3, 0.2) if SMALL else None, n_tests=2 if SMALL else 100,
    max_trials=5 if SMALL else 100, params=config.refine_params, seed=SEED, workers=0)
for v in common.accepted + common.rejected:
    print(v.pair.name_a, "+", v.pair.name_b, f"S_rule {v.pair.similarity:.3f}",
          "kept" if v.accepted else "reverted", v.rate_a, v.rate_b)
print("pool of SRUs:", common.pool_before, "->", common.pool_after)
common.graph.draw();""",
    ),
    ("md", "## 4. SOS: a hallway with an obstacle"),
    (
        "code",
        """c3 = experiment3.Exp3Config.quick()
hallway, circle = experiment3.learn_skills(c3, SEED)
env = experiment3.obstacle_env(**c3.obstacle_env)
result = planner.synthesize([hallway, circle], env, max_trials=20 if SMALL else 100,
                            params=c3.sos_params, seed=SEED, options=dict(c3.options),
                            max_steps=c3.max_steps)
print("first success:", result.first_success, "| singular states:", result.singular_states,
      "| new SRUs at trials:", result.new_sru_trials)
plt.plot(result.steps, ".-")
plt.xlabel("trial")
plt.ylabel("control steps");""",
    ),
    (
        "code",
        """run = planner.run_policy(result, env, seed=SEED, options=dict(c3.options),
                         max_steps=c3.max_steps)
print(run.outcome, "after", run.steps, "steps; options:", " -> ".join(run.sequence))
plot_trajectories(env.world, env.trajectory, title="SOS policy, greedy replay")
if result.new_skill is not None:
    print(result.new_skill)""",
    ),
]

SOS = [
    (
        "md",
        """# Skill synthesis by SOS, step by step (the paper's experiment 3)

Two learned skills, hallway passing and circle traveling, are sequenced by the SOS algorithm
(Lin & Lee, section 4.2, steps S1-S12) to pass a hallway with a round obstacle: an outer
Q-learning loop picks a skill in each state, and where every skill keeps failing (a *singular*
state) an inner loop learns new SRUs from 16 candidate actions.  The result is a
`CompositeSkill`: the skills, the new SRUs and the learned switching policy, which can be read,
saved, loaded, drawn and run.

The two skills are the paper's inputs, as experiment 3 takes them when it runs alone: the
shipped examples of experiment 1's final 8-SRU hallway skill, learned and refined in a straight
hallway (it has never seen the obstacle), and experiment 2's refined 8-SRU circle skill
(`experiment3.example_skills()`). The world is experiment 3's: experiment 1's 2 m hallway
with the obstacle against its right wall (`docs/readings/synthesis.md`, section 15).
`SMALL = True` keeps every step short (the tests run this notebook).""",
    ),
    (
        "code",
        """import os
import tempfile
from dataclasses import replace
from pathlib import Path

import matplotlib.pyplot as plt

import robot  # noqa: F401  (registers the Gymnasium environments)
from planner.composite import CompositeSkill, compress_decisions, count_switches, load_composite
from planner.sos import synthesize
from robot.experiments import experiment3
from robot.plotting import plot_trajectories

SMALL = os.environ.get("FUZZY_SKILLS_SMALL", "1") == "1"
SEED = 0
c3 = experiment3.Exp3Config()""",
    ),
    ("md", "## 1. The learned skills: hallway passing (8 SRUs) and circle traveling"),
    (
        "code",
        """hallway, circle = experiment3.example_skills()
print(hallway.name, hallway.n_srus, "SRUs over", hallway.stimulus_names)
print(circle.name, circle.n_srus, "SRUs over", circle.stimulus_names)""",
    ),
    ("md", "## 2. SOS: the outer loop sequences the skills, the inner loop makes new SRUs"),
    (
        "code",
        """env = experiment3.obstacle_env(**c3.obstacle_env)
# SMALL: a state is singular after 3 failures, its new SRU recorded after 3 inner trials
params = replace(c3.sos_params, n_accept=3, n_accept_new=3) if SMALL else c3.sos_params
result = synthesize([hallway, circle], env, max_trials=15 if SMALL else c3.max_trials,
                    params=params, seed=SEED, options=dict(c3.options),
                    max_steps=300 if SMALL else c3.max_steps)
print("trials:", result.trials, "| outcomes:", " ".join(o[0] for o in result.outcomes))
print("singular states:", [result.states[s] for s in result.singular_states])
print("new SRUs:", [result.states[s] for s in result.new_states], "at trials",
      result.new_sru_trials)
plt.plot(range(1, result.trials + 1), result.steps, ".-")
plt.xlabel("trial")
plt.ylabel("control steps");""",
    ),
    ("md", "## 3. The synthesized skill: its text, a file, and a greedy run"),
    (
        "code",
        """composite = CompositeSkill.from_result(result, "obstacle_pass")
text = composite.to_text()
print("\\n".join(line for line in text.split("\\n") if line.startswith(("IN ", "new ")))[:1500])
folder = Path(tempfile.mkdtemp())
for name in ("obstacle_pass.composite", "obstacle_pass.composite.json"):
    assert load_composite(composite.save(folder / name)) == composite
outcome, steps, decisions = composite.run(env, seed=SEED, options=dict(c3.options),
                                          max_steps=300 if SMALL else c3.max_steps)
print(outcome, "after", steps, "steps,", count_switches(decisions), "switches:",
      compress_decisions(decisions))
plot_trajectories(env.world, env.trajectory, title="the synthesized skill, greedy");""",
    ),
    (
        "md",
        """## 4. The skill graph: the states, the learned values on its edges, the new SRUs

SOS learns over a skill graph: the grid's cells are `state` nodes (with their bounds per
stimulus), the options are its skill nodes. The result is that graph with what was learned:
an edge from each visited cell to each option taken there, carrying `Q(s, m)`, its visits and
whether it is the greedy one; per cell its failure count `n(s)` and whether it became
singular; each new SRU linked to the cell it was born in; the switches between skills. The
`Q` table read back from the edges is the one learned, also from the GraphML file.""",
    ),
    (
        "code",
        """import numpy as np

from rulebase import SkillGraph
from rulebase.graph_drawing import draw_policy

g = result.graph
policy = [(u, v, d) for u, v, d in g.graph.edges(data=True) if d.get("role") == "policy"]
print(len(g.states()), "cells as state nodes,", len(policy), "policy edges,",
      sum(d["greedy"] for *_, d in policy), "of them greedy")
print("a cell:", g.graph.nodes[g.states()[0]])
g.to_graphml(folder / "skill_graph.graphml")
back = SkillGraph.read_graphml(folder / "skill_graph.graphml")
assert back == g and np.array_equal(result.values_from_graph(back), result.q)
assert composite.graph().states() == g.states()  # the composite's graph: the same function
fig, ax = plt.subplots(figsize=(9, 7))
draw_policy(g, x=("obstacle_distance", "right_wall"), y=("obstacle_heading", "left_wall"),
            ax=ax);""",
    ),
]

import robot.experiments.experiment1  # noqa: E402,F401  (checked importable when building)

if __name__ == "__main__":
    for name, cells in (("01_skill_decomposition", DECOMPOSITION),
                        ("02_skill_synthesis", SYNTHESIS),
                       ("03_skill_synthesis_sos", SOS)):
        path = HERE / f"{name}.ipynb"
        nbformat.write(notebook(cells), path)
        print("wrote", path)
