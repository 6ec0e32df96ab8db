"""The SOS algorithm on a small track: sequencing two skills and a new SRU where both fail.

The track (``TrackEnv``) is a 2-D point that must follow a polyline
``(0, 0) -> (2, 0) -> (2, 2) -> (4, 4) -> (6, 4)`` within 0.4 of it: east, north, north-east,
east.  Skill ``east`` (vx, vy) = (1, 0) and skill ``north`` (0, 1) each work on their legs;
on the diagonal (the state of SRU ``north/n2``) both leave the track, so only a new SRU
(a candidate with vx, vy > 0) gets through.
"""

from __future__ import annotations

from itertools import pairwise
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from toyenv import BandEnv, drifting_skill

from planner.composite import CompositeSkill
from planner.sos import NEW_OPTION, SOSParams, candidate_actions, run_policy, synthesize
from rulebase import SRU, Gaussian, Skill, SkillGraph, Variable

TRACK = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [4.0, 4.0], [6.0, 4.0]])
NAMES = ("x", "y")


def track_distance(p: np.ndarray) -> float:
    best = np.inf
    for a, b in pairwise(TRACK):
        d = b - a
        t = np.clip(np.dot(p - a, d) / np.dot(d, d), 0.0, 1.0)
        best = min(best, float(np.hypot(*(p - (a + t * d)))))
    return best


class TrackEnv(gym.Env):
    """Follow the track to ``x >= 5.5``; leaving it by more than ``width`` is a failure."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, width: float = 0.4, horizon: int = 300, noise: float = 0.005) -> None:
        self.width, self.horizon, self.noise = width, horizon, noise
        self.observation_space = spaces.Box(np.array([-1.0, -1.0], np.float32),
                                            np.array([7.0, 5.0], np.float32))
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._p = self.np_random.uniform(-0.05, 0.05, 2)
        self._t = 0
        return self._p.astype(np.float32), {}

    def step(self, action):
        u = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        self._p = self._p + 0.1 * u + self.noise * self.np_random.standard_normal(2)
        self._t += 1
        failed = track_distance(self._p) > self.width
        success = not failed and self._p[0] >= 5.5
        truncated = not (failed or success) and self._t >= self.horizon
        return (self._p.astype(np.float32), -1.0 if failed else 0.0, failed or success,
                truncated, {"success": success})


X, Y = Variable("x", -1.0, 7.0), Variable("y", -1.0, 5.0)
VX, VY = Variable("vx", -1.0, 1.0), Variable("vy", -1.0, 1.0)


def _skill(name: str, centres: list[tuple[float, float]], action: tuple[float, float]) -> Skill:
    return Skill(name, (X, Y), (VX, VY), tuple(
        SRU((Gaussian(cx, 1.5), Gaussian(cy, 1.5)),
            (Gaussian(action[0], 0.2), Gaussian(action[1], 0.2)), f"{name[0]}{i + 1}")
        for i, (cx, cy) in enumerate(centres)))


EAST = _skill("east", [(1.0, 0.0), (5.0, 4.0)], (1.0, 0.0))
NORTH = _skill("north", [(2.0, 1.0), (3.0, 3.0)], (0.0, 1.0))
KW: dict[str, Any] = {"stimulus_names": NAMES}


def on_track(max_trials: int = 90, **kw: Any) -> Any:
    """SOS of the two track skills from seed 1 with every trial run (the tests' set-up)."""
    return synthesize([EAST, NORTH], TrackEnv(), max_trials=max_trials, seed=1,
                      stop_at_success=False, **KW, **kw)


@pytest.fixture(scope="module")
def learned():
    return on_track()


def _state(result, node: str) -> int:
    return result.states.index(node)


def test_states_and_options(learned):
    assert learned.states == ("east/e1", "east/e2", "north/n1", "north/n2")
    assert learned.options == ("east", "north", NEW_OPTION)
    assert learned.owners == (("east",), ("east",), ("north",), ("north",))
    assert learned.q.shape == (4, 3) and learned.q_new.shape == (4, 16)
    assert learned.candidates.shape == (16, 2)
    assert learned.trials == 90 and len(learned.steps) == 90 and len(learned.sequences) == 90


def test_q_prefers_the_right_skill_per_state(learned):
    q, v = learned.q, learned.visits
    # where both skills were taken, the one that works has the larger Q
    for node, right, wrong in (("north/n1", 1, 0), ("east/e2", 0, 1)):
        s = _state(learned, node)
        assert v[s, right] > 0 and v[s, wrong] > 0
        assert q[s, right] > q[s, wrong] and q[s, wrong] < -10
    # at the start only east is applicable (north's SRUs fire < 0.5 there)
    assert v[_state(learned, "east/e1"), 1] == 0
    assert learned.policy() == {"east/e1": "east", "east/e2": "east", "north/n1": "north",
                                "north/n2": NEW_OPTION}


def test_a_new_sru_is_created_where_both_skills_fail(learned):
    n2 = _state(learned, "north/n2")
    assert learned.singular_states == (n2,)
    p = learned.params
    assert learned.failures[n2] >= p.n_accept
    assert learned.new_states == (n2,)
    assert learned.new_sru_trials[0] >= learned.singular_trials[0] + p.n_accept_new - 1
    vx, vy = learned.candidates[learned.new_actions[0]]
    assert vx > 0 and vy > 0 and vx == vy  # north-east, along the diagonal
    new = learned.new_skill
    assert new is not None and new.stimulus_names == NAMES and new.response_names == ("vx", "vy")
    (sru,) = new.srus
    # premise: where the inner loop decided in that state (the diagonal's start), with the
    # winner SRU's widths; consequent: the candidate's centres and widths
    assert sru.premise[0].mean == pytest.approx(2.0, abs=0.2)
    assert sru.premise[1].mean == pytest.approx(2.0, abs=0.2)
    assert [g.sigma for g in sru.premise] == [1.5, 1.5]
    assert [g.mean for g in sru.consequent] == [vx, vy]
    assert [g.sigma for g in sru.consequent] == [0.25, 0.25]
    assert not learned.terminated


def test_success_rate_rises(learned):
    o = learned.outcomes
    first = learned.first_success
    # nothing passes the diagonal before it is singular and candidates are tried
    assert first is not None and first > learned.singular_trials[0]
    assert o[:10].count("success") == 0
    assert o[-30:].count("success") >= 18
    assert learned.figures()["success_rate"] == pytest.approx(o.count("success") / 90)


def test_greedy_policy_passes(learned):
    run = run_policy(learned, TrackEnv(), seed=3, **KW)
    assert run.outcome == "success"
    assert run.sequence == ("east", "north", NEW_OPTION, "east")
    assert run.states[0] == _state(learned, "east/e1")


def test_graph_has_the_policy_and_switches(learned, tmp_path):
    g = learned.graph
    assert g.skills() == ("east", "north", "new_srus")
    tr = {(u, v): q for u, v, q in g.transitions()}
    assert ("east/e1", "east") in tr and ("north/n1", "north") in tr
    assert ("north/n2", "new_srus") in tr
    assert ("east", "north") in tr  # a switch of skills
    d = g.graph.edges["east/e1", "east"]
    assert d["role"] == "policy" and d["greedy"] is True and d["visits"] > 0
    assert d["q"] == pytest.approx(learned.q[0, 0])
    g.to_graphml(tmp_path / "sos.graphml")
    assert SkillGraph.read_graphml(tmp_path / "sos.graphml") == g


def test_same_seed_same_result_other_seed_differs():
    a = synthesize([EAST, NORTH], TrackEnv(), max_trials=25, seed=7, **KW)
    b = synthesize([EAST, NORTH], TrackEnv(), max_trials=25, seed=7, **KW)
    c = synthesize([EAST, NORTH], TrackEnv(), max_trials=25, seed=8, **KW)
    assert a.outcomes == b.outcomes and a.steps == b.steps and a.sequences == b.sequences
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.q_new, b.q_new)
    assert a.new_skill == b.new_skill and a.graph == b.graph
    assert (a.steps, a.q.tolist()) != (c.steps, c.q.tolist())


def test_stops_at_first_success_by_default():
    r = synthesize([EAST, NORTH], TrackEnv(), max_trials=80, seed=1, **KW)
    assert r.success and r.trials == r.first_success and r.outcomes[-1] == "success"


def test_skill_graph_input_is_the_same_as_the_skills():
    a = synthesize([EAST, NORTH], TrackEnv(), max_trials=15, seed=2, **KW)
    b = synthesize(SkillGraph.from_skills(EAST, NORTH), TrackEnv(), max_trials=15, seed=2, **KW)
    assert a.outcomes == b.outcomes and np.array_equal(a.q, b.q)


def test_without_new_srus_the_diagonal_is_never_passed():
    r = synthesize([EAST, NORTH], TrackEnv(), max_trials=30, seed=1,
                   params=SOSParams(create_srus=False), **KW)
    assert not r.success and r.new_skill is None and r.singular_states == ()
    assert r.failures[_state(r, "north/n2")] >= 20


def test_strict_winner_reading_leaves_no_choice():
    r = synthesize([EAST, NORTH], TrackEnv(), max_trials=20, seed=1,
                   params=SOSParams(applicable_firing=None), **KW)
    # in a state owned by east only east is taken, and so on
    for s, owners in enumerate(r.owners):
        for m, name in enumerate(r.options[:2]):
            if name not in owners:
                assert r.visits[s, m] == 0


def test_gives_up_when_no_candidate_gets_away():
    # one state (one SRU), and one candidate, u = 0, which the drift carries out (S11)
    x0, u0 = Variable("x0", -1.0, 1.0), Variable("u0", -1.0, 1.0)
    still = Skill("still", (x0,), (u0,), (SRU((Gaussian(0.0, 1.0),), (Gaussian(0.0, 0.2),)),))
    params = SOSParams(n_accept=2, n_accept_new=3, partitions=1)
    r = synthesize([still], BandEnv(1), max_trials=40, seed=0, params=params,
                   stimulus_names=["x0"])
    assert r.singular_states == (0,) and r.singular_trials == (2,)
    assert r.terminated and r.terminated_state == 0 and r.inner_trials[0] == 3
    assert r.new_skill is None and r.trials == 5 and r.outcomes == ("failure",) * 5
    assert r.figures()["terminated_state"] == "still/sru"
    # give_up=False abandons that state instead and goes on
    r = synthesize([still], BandEnv(1), max_trials=9, seed=0, stimulus_names=["x0"],
                   params=SOSParams(n_accept=2, n_accept_new=3, partitions=1, give_up=False))
    assert not r.terminated and r.abandoned_states == (0,) and r.trials == 9
    assert r.new_skill is None and r.figures()["abandoned_states"] == ["still/sru"]


def test_candidate_actions_partition_each_response():
    c, s = candidate_actions((VX, VY), (4, 4))
    assert c.shape == (16, 2) and s.shape == (16, 2)
    assert sorted(set(c[:, 0].tolist())) == [-0.75, -0.25, 0.25, 0.75]
    assert np.all(s == 0.25)
    assert candidate_actions((VX, VY), (2, 3))[0].shape == (6, 2)


def test_toyenv_needs_stimulus_names():
    band = BandEnv(1)
    with pytest.raises(ValueError, match="stimulus_names"):
        synthesize([drifting_skill(1, push=-0.4)], band, max_trials=2, seed=0)
    r = synthesize([drifting_skill(1, push=-0.4)], band, max_trials=3, seed=0,
                   stimulus_names=["x0"])
    assert r.trials >= 1 and r.states == ("band/r0", "band/r1")


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"stimulus_names": ("x", "z")}, ValueError, r"skill 'east' stimuli.*\['y'\] are missing"),
        ({"stimulus_names": ("x",)}, ValueError, "expected 2 names"),
        ({"max_trials": 0}, ValueError, "max_trials: expected an integer >= 1"),
        ({"max_steps": -1}, ValueError, "max_steps"),
        ({"seed": -1}, ValueError, "seed: expected None or an integer >= 0"),
        ({"params": {"alpha": 0.5}}, TypeError, "params: expected SOSParams"),
        ({"callback": 3}, TypeError, "callback"),
        ({"new_skill_name": "east"}, ValueError, "new_skill_name"),
        ({"passes_to_stop": 0}, ValueError, "passes_to_stop"),
        ({"params": SOSParams(restart_at_singular=True)}, ValueError,
         "restart_at_singular: expected an environment with a pose"),
    ],
)
def test_bad_arguments(kwargs, error, match):
    kw = {**KW, **kwargs}
    with pytest.raises(error, match=match):
        synthesize([EAST, NORTH], TrackEnv(), **kw)


def test_bad_skills():
    env = TrackEnv()
    with pytest.raises(ValueError, match="at least one learned skill"):
        synthesize([], env, **KW)
    with pytest.raises(TypeError, match=r"rulebase\.Skill"):
        synthesize([EAST, "north"], env, **KW)
    with pytest.raises(ValueError, match=r"unique skill names.*'east'"):
        synthesize([EAST, EAST], env, **KW)
    other = Skill("other", (X, Y), (VX, Variable("w", -1.0, 1.0)), EAST.srus)
    with pytest.raises(ValueError, match=r"skill 'other' responses: expected the environment's"):
        synthesize([EAST, other], env, **KW)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"alpha": 1.5}, r"alpha: expected a number in \[0, 1\]"),
        ({"epsilon": -0.1}, "epsilon"),
        ({"n_accept": 0}, "n_accept: expected an integer >= 1"),
        ({"n_accept_new": 2.5}, "n_accept_new"),
        ({"partitions": 0}, "partitions: expected integers >= 1"),
        ({"failure_reward": 1.0}, "failure_reward: expected a negative number"),
        ({"q_init": float("nan")}, "q_init: expected a finite number"),
        ({"applicable_firing": 2.0}, "applicable_firing"),
    ],
)
def test_bad_params(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SOSParams(**kwargs)


def test_partitions_must_match_the_responses():
    with pytest.raises(ValueError, match="one count per response"):
        synthesize([EAST, NORTH], TrackEnv(), params=SOSParams(partitions=(4, 4, 4)), **KW)


GRID = (("x", 12, 0.0, 6.0), ("y", 8, 0.0, 4.0))  # cells of 0.5 x 0.5


@pytest.fixture(scope="module")
def on_grid():
    return on_track(params=SOSParams(state_grid=GRID, applicable_firing=None))


def test_grid_states_are_cells_where_every_skill_applies(on_grid):
    r = on_grid
    assert len(r.states) == 96 and r.states[0] == "grid/0,0" and r.states[-1] == "grid/11,7"
    assert r.owners == ((),) * 96 and r.q.shape == (96, 3)
    start = r.states.index("grid/0,0")
    assert r.visits[start, 0] > 0 and r.visits[start, 1] > 0  # both skills taken there
    assert r.q[start, 0] > r.q[start, 1]  # east is right at the start
    # a new SRU on the diagonal (x in [2, 4], y in [2, 4]), half a cell wide, then passes
    assert r.new_skill is not None and r.first_success > r.singular_trials[0]
    assert r.outcomes[-30:].count("success") >= 5
    sru = r.new_skill.srus[0]
    assert [g.sigma for g in sru.premise] == [0.25, 0.25]
    i, j = map(int, r.states[r.new_states[0]][5:].split(","))
    assert 4 <= i <= 8 and 4 <= j <= 7 and abs(i - j - 1) <= 2  # y = x - 2 on the diagonal
    # the cells are state nodes of the graph, with the policy's edges
    assert r.graph.states() == r.states
    assert r.graph.graph.edges[r.states[start], "east"]["role"] == "policy"
    run = run_policy(r, TrackEnv(), seed=3, **KW)
    assert run.states[0] == start and run.outcome in ("success", "failure", "timeout")


def test_grid_cell_of_values_outside_the_range_is_an_end_cell():
    p = SOSParams(state_grid=(("x", 2), ("y", 2, 0.0, 1.0)), applicable_firing=None)
    from planner.sos import SOSMachine, _as_graph

    m = SOSMachine(_as_graph([EAST, NORTH]), TrackEnv(), NAMES, p)
    assert m.states == ("grid/0,0", "grid/0,1", "grid/1,0", "grid/1,1")
    assert m.cell(np.array([-5.0, 9.0])) == 1 and m.cell(np.array([6.9, 0.2])) == 2
    assert m.cell(np.array([3.0, 0.5])) == 3  # x's own range [-1, 7]: 3 is in the upper half


def test_params_with_a_grid_can_be_replaced():
    import dataclasses

    p = SOSParams(state_grid=(("x", 2), ("y", 2, 0.0, 1.0)), applicable_firing=None)
    q = dataclasses.replace(p, q_init=0.0)  # the normal form, ("x", 2, None, None), passes again
    assert q.state_grid == p.state_grid == (("x", 2, None, None), ("y", 2, 0.0, 1.0))
    assert q.q_init == 0.0
    with pytest.raises(ValueError, match="low < high for 'x'"):
        SOSParams(state_grid=(("x", 2, None, 1.0),))


def test_min_segment_steps_makes_fewer_decisions():
    kw = {**KW, "max_trials": 10, "seed": 4, "stop_at_success": False}
    grid = {"state_grid": GRID, "applicable_firing": None}
    a = synthesize([EAST, NORTH], TrackEnv(), params=SOSParams(**grid), **kw)
    b = synthesize([EAST, NORTH], TrackEnv(), params=SOSParams(min_segment_steps=8, **grid),
                   **kw)
    assert b.visits.sum() <= sum(-(-n // 8) for n in b.steps)
    assert b.visits.sum() < a.visits.sum()


def test_charge_steps_blames_an_earlier_decision_state():
    kw = {**KW, "max_trials": 12, "seed": 1, "stop_at_success": False}
    params = SOSParams(create_srus=False, charge_steps=10_000)
    r = synthesize([EAST, NORTH], TrackEnv(), params=params, **kw)
    fails = r.outcomes.count("failure") + r.outcomes.count("timeout")
    e1 = _state(r, "east/e1")
    assert fails > 0 and r.failures[e1] == fails and r.failures.sum() == fails
    plain = synthesize([EAST, NORTH], TrackEnv(), params=SOSParams(create_srus=False), **kw)
    assert plain.failures[e1] < fails


def test_direct_fail_still_finds_the_diagonal():
    r = on_track(60, params=SOSParams(direct_fail=True))
    assert r.singular_states == (_state(r, "north/n2"),) and r.new_skill is not None


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"min_segment_steps": 0}, ValueError, "min_segment_steps: expected an integer >= 1"),
        ({"charge_steps": -1}, ValueError, "charge_steps: expected an integer >= 0"),
        ({"direct_fail": 1}, TypeError, "direct_fail: expected a bool"),
        ({"state_grid": ()}, ValueError, "state_grid"),
        ({"state_grid": "x"}, TypeError, "state_grid"),
        ({"state_grid": (("x", 0),)}, ValueError, "bins >= 1"),
        ({"state_grid": (("x", 2, 1.0, 0.0),)}, ValueError, "low < high"),
        ({"state_grid": (("x", 2), ("x", 3))}, ValueError, "each stimulus once"),
        ({"state_grid": ((3, 2),)}, TypeError, "state_grid"),
    ],
)
def test_bad_new_params(kwargs, error, match):
    with pytest.raises(error, match=match):
        SOSParams(**kwargs)


def test_grid_stimuli_must_be_the_environments():
    with pytest.raises(ValueError, match=r"state_grid: expected stimuli.*\['z'\] are missing"):
        synthesize([EAST, NORTH], TrackEnv(), params=SOSParams(state_grid=(("z", 2),)), **KW)


def test_record_on_escape_records_the_new_sru_when_the_robot_gets_away():
    p = SOSParams(record_on_escape=True)
    r = on_track(params=p)
    n2 = r.states.index("north/n2")
    assert r.singular_states == (n2,) and r.new_states == (n2,)
    # recorded in the trial of the first escape, before n_accept_new inner trials
    assert r.new_sru_trials[0] < r.singular_trials[0] + p.n_accept_new - 1
    assert r.inner_trials[n2] < p.n_accept_new
    vx, vy = r.candidates[r.new_actions[0]]
    assert vx > 0 and vy > 0  # north-east, along the diagonal
    assert r.first_success == r.new_sru_trials[0]  # recorded at the end of a passing trial
    assert r.outcomes[-30:].count("success") >= 20
    assert run_policy(r, TrackEnv(), seed=3, **KW).outcome == "success"


def test_record_on_escape_gives_up_after_n_accept_new_failed_trials():
    # the east skill alone, the diagonal far from its SRUs: candidates are tried there, and
    # with so few allowed failures the synthesis ends at S11 unless one passes first
    p = SOSParams(record_on_escape=True, n_accept=2, n_accept_new=2, epsilon_new=0.0,
                  applicable_firing=None)
    r = synthesize([EAST], TrackEnv(width=0.1), max_trials=60, seed=0, params=p, **KW)
    (s,) = r.singular_states
    assert r.terminated and r.terminated_state == s and r.new_states == ()
    assert r.inner_trials[s] == p.n_accept_new and r.trials == r.singular_trials[0] + 2
    assert set(r.outcomes) == {"failure"}


def _short_track(horizon: int, safe_steps: int) -> Any:
    # 70-80 steps take the point past the diagonal but not to the end: no trial passes, and
    # a trial that gets through the diagonal times out on the last leg
    return synthesize([EAST, NORTH], TrackEnv(horizon=horizon), max_trials=90, seed=1,
                      stop_at_success=False, stimulus_names=NAMES,
                      params=SOSParams(record_on_escape=True, record_safe_steps=safe_steps))


def test_record_safe_steps_0_records_nothing_when_no_trial_passes():
    r = _short_track(80, 0)
    n2 = r.states.index("north/n2")
    assert r.singular_states == (n2,) and r.new_states == ()
    assert "success" not in r.outcomes


def test_record_safe_steps_records_where_the_failure_came_later():
    r = _short_track(80, 10)
    n2 = r.states.index("north/n2")
    assert "success" not in r.outcomes
    # the diagonal's new SRU, recorded in a trial that timed out on the last leg
    assert r.new_states == (n2,) and r.new_sru_trials[0] < r.singular_trials[0] + 10
    vx, vy = r.candidates[r.new_actions[0]]
    assert vx > 0 and vy > 0
    # the timeouts are charged on the last leg, not to the diagonal
    (later,) = (s for s in r.singular_states if s != n2)
    assert r.failures[later] >= 10


def test_record_safe_steps_a_failure_soon_after_the_escape_does_not_count():
    r = _short_track(70, 1)
    assert r.states.index("north/n2") in r.new_states
    assert _short_track(70, 10).new_states == ()  # the timeout comes < 10 steps after


def test_inner_chain_records_the_actions_from_s_new_to_safety():
    # without the chain only the diagonal (the singular state) gets a new SRU; with it the
    # inner loop keeps control in the state it enters where both skills have failed, and
    # that state's candidate is recorded with the diagonal's, in the same trial
    plain = on_track(params=SOSParams(record_on_escape=True))
    n1, n2 = plain.states.index("north/n1"), plain.states.index("north/n2")
    assert plain.new_states == (n2,)
    r = on_track(params=SOSParams(record_on_escape=True, inner_chain=True))
    assert r.singular_states == (n2,)
    assert set(r.new_states) == {n1, n2} and len(set(r.new_sru_trials)) == 1
    assert r.first_success == r.new_sru_trials[0]
    assert run_policy(r, TrackEnv(), seed=3, **KW).outcome == "success"
    vx, vy = r.candidates[r.new_actions[r.new_states.index(n2)]]
    assert vx > 0 and vy > 0


def test_inner_chain_is_checked():
    with pytest.raises(ValueError, match="inner_chain"):
        SOSParams(inner_chain=1)
    with pytest.raises(ValueError, match="chain_states"):
        SOSParams(chain_states="visited")


@pytest.mark.parametrize("chain_states", ["negative", "charged"])
def test_chain_states_reads_which_states_are_in_no_skills_i(chain_states):
    # from the diagonal the chain enters east/e2, where no learned skill had been taken:
    # "negative" hands it to the skills (their Q there is q_init, not negative), "charged"
    # keeps it (a state no skill was taken in is in no skill's I)
    r = on_track(params=SOSParams(record_on_escape=True, inner_chain=True,
                                  chain_states=chain_states))
    e2, m = r.states.index("east/e2"), len(r.options)
    by_skills, by_candidates = r.visits[e2, :m].sum(), r.visits[e2, m:].sum()
    if chain_states == "negative":
        assert by_skills > 0 and by_candidates == 0
    else:
        assert by_skills == 0 and by_candidates > 0


def test_a_state_recorded_again_keeps_one_new_sru():
    # a state whose new SRU (a chain's) failed until it was singular again gets its second
    # new SRU in place of the first: one per state, the trial and action of the second
    from planner.sos import SOSMachine, _as_graph, _new_skill, _record, _State

    p = SOSParams(record_on_escape=True, inner_chain=True)
    mach = SOSMachine(_as_graph([EAST, NORTH]), TrackEnv(), NAMES, p)
    st = _State(mach, p)
    st.obs_n[:] = 1
    st.trial = 4
    _record(mach, st, 2, 5)
    _record(mach, st, 3, 1)
    st.trial, st.q_new[2, 7] = 9, -3.0
    st.pending.add(2)
    _record(mach, st, 2, 7)
    assert st.new_order == [(3, 1, 4), (2, 7, 9)] and st.new_srus == {2: 7, 3: 1}
    assert 2 not in st.pending and st.q[2, mach.new] == -3.0
    assert len(_new_skill(mach, st, "new").srus) == 2


@pytest.mark.parametrize("random_ties", [False, True])
def test_inner_random_ties_tries_the_candidates_out_of_index_order(random_ties):
    p = SOSParams(record_on_escape=True, greedy_ties=True, epsilon_new=0.0, q_init=0.0,
                  inner_random_ties=random_ties)
    r = on_track(params=p)
    n2 = r.states.index("north/n2")
    tried = r.visits[n2, len(r.options):] > 0
    in_order = bool(tried[:int(tried.sum())].all())  # a prefix of candidates 0, 1, ...
    assert in_order != random_ties
    assert r.new_states == (n2,)
    vx, vy = r.candidates[r.new_actions[0]]
    assert vx > 0 and vy > 0


def test_record_safe_steps_is_checked():
    with pytest.raises(ValueError, match="record_safe_steps"):
        SOSParams(record_safe_steps=-1)


#: The readings that make a passing trial the greedy run of its values (docs/readings/
#: synthesis.md section 9): ties broken as the greedy run does, Q from 0, S10 as written.
GREEDY = {"epsilon": 0.0, "epsilon_new": 0.0, "greedy_ties": True, "q_init": 0.0,
          "record_on_escape": True}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_with_greedy_ties_the_saved_skill_passes_greedily(seed):
    from planner.composite import CompositeSkill

    r = synthesize([EAST, NORTH], TrackEnv(), max_trials=90, seed=seed,
                   params=SOSParams(**GREEDY), **KW)
    assert r.success and r.new_sru_trials == (r.first_success,)
    c = CompositeSkill.from_text(CompositeSkill.from_result(r, "track").to_text())
    outs = [c.run(TrackEnv(), seed=k, stimulus_names=NAMES)[0] for k in range(4)]
    assert outs == ["success"] * 4


def test_with_random_ties_the_saved_skill_can_fail_greedily():
    from planner.composite import CompositeSkill

    r = synthesize([EAST, NORTH], TrackEnv(), max_trials=90, seed=0,
                   params=SOSParams(epsilon=0.0, epsilon_new=0.0, record_on_escape=True), **KW)
    assert r.success
    c = CompositeSkill.from_result(r, "track")
    assert c.run(TrackEnv(), seed=0, stimulus_names=NAMES)[0] != "success"


def test_passes_to_stop_runs_until_that_many_consecutive_passes():
    r = synthesize([EAST, NORTH], TrackEnv(), max_trials=90, seed=0,
                   params=SOSParams(**GREEDY), passes_to_stop=3, **KW)
    assert r.outcomes[-3:] == ("success",) * 3 and r.trials >= r.first_success + 2
    runs = "".join("s" if o == "success" else "f" for o in r.outcomes[:-1])
    assert "sss" not in runs


def _reset_seeds(seed: int, n: int) -> list[int]:
    """The reset seeds ``synthesize(seed=seed)`` gives its first ``n`` trials."""
    _outer, env_ss = np.random.SeedSequence(seed).spawn(2)
    rng = np.random.default_rng(env_ss)
    return [int(rng.integers(2**31 - 1)) for _ in range(n)]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_confirm_greedy_ends_on_a_greedy_pass_of_the_values_it_started_with(seed):
    from planner.composite import CompositeSkill

    params = SOSParams(**{**GREEDY, "epsilon": 0.3, "epsilon_new": 0.3}, confirm_greedy=True)
    r = synthesize([EAST, NORTH], TrackEnv(), max_trials=90, seed=seed, params=params,
                   passes_to_stop=2, **KW)
    assert r.outcomes[-2:] == ("success", "success")
    # the last trial ran without exploration: the greedy run of the values it started with
    c = CompositeSkill.from_result(r, "track", values="pass")
    last = _reset_seeds(seed, r.trials)[-1]
    outcome, steps, _ = c.run(TrackEnv(), seed=last, stimulus_names=NAMES)
    assert (outcome, steps) == ("success", r.steps[-1])


def test_without_confirm_greedy_the_trials_after_a_pass_explore():
    params = SOSParams(**{**GREEDY, "epsilon": 0.3, "epsilon_new": 0.3})
    a = synthesize([EAST, NORTH], TrackEnv(), max_trials=90, seed=0, params=params,
                   passes_to_stop=2, **KW)
    b = synthesize([EAST, NORTH], TrackEnv(), max_trials=90, seed=0,
                   params=SOSParams(**{**GREEDY, "epsilon": 0.3, "epsilon_new": 0.3},
                                    confirm_greedy=True), passes_to_stop=2, **KW)
    n = a.first_success
    assert n == b.first_success  # the same trials up to the first pass
    assert a.outcomes[:n] == b.outcomes[:n] and a.steps[:n] == b.steps[:n]
    assert (a.trials, a.steps) != (b.trials, b.steps)


@pytest.mark.parametrize(("seed", "readings"), [
    (0, {**GREEDY, "epsilon": 0.2, "epsilon_new": 0.2}),
    (1, {**GREEDY, "epsilon": 0.2, "epsilon_new": 0.2}),
    # random ties: the first pass's values fail their greedy runs, and the test goes on
    (0, {"epsilon": 0.0, "epsilon_new": 0.0, "record_on_escape": True}),
    (1, {"epsilon": 0.0, "epsilon_new": 0.0, "record_on_escape": True}),
])
def test_confirm_runs_stops_once_the_values_pass_that_many_greedy_runs(seed, readings):
    from planner.composite import CompositeSkill

    k = 3
    params = SOSParams(**readings, confirm_runs=k)
    r = synthesize([EAST, NORTH], TrackEnv(), max_trials=90, seed=seed, params=params, **KW)
    assert r.success and r.confirmations
    # a check after each pass once the passes would stop the test; the last one passed all
    assert r.confirmations[-1] == (r.trials, k)
    assert all(n < k for _, n in r.confirmations[:-1])
    assert [t for t, _ in r.confirmations] == sorted(
        t for t, o in enumerate(r.outcomes, 1) if o == "success" and t >= r.first_success)
    # the saved skill's greedy runs with the last check's reset seeds are those runs
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(3)[2])
    seeds = [int(rng.integers(2**31 - 1)) for _ in range(k * len(r.confirmations))][-k:]
    c = CompositeSkill.from_text(CompositeSkill.from_result(r, "track").to_text())
    assert [c.run(TrackEnv(), seed=sd, stimulus_names=NAMES)[0] for sd in seeds] == \
        ["success"] * k


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_confirm_values_pass_checks_each_pass_on_the_values_it_started_with(seed):
    from planner.composite import CompositeSkill

    k = 3
    readings = {"epsilon": 0.0, "epsilon_new": 0.0, "record_on_escape": True}
    r = synthesize([EAST, NORTH], TrackEnv(), max_trials=90, seed=seed,
                   params=SOSParams(**readings, confirm_runs=k, confirm_values="pass"),
                   passes_to_stop=1, **KW)
    assert r.success and r.confirmed and r.confirmations[-1] == (r.trials, k)
    # with passes_to_stop=1, a check after every pass from the start, from the first
    passes = [t for t, o in enumerate(r.outcomes, 1) if o == "success" and t not in r.restarted]
    assert [t for t, _ in r.confirmations] == passes
    assert all(n < k for _, n in r.confirmations[:-1])
    # the saved skill ("checked") holds the values the last pass started with, and its
    # greedy runs with the check's reset seeds are the check's runs
    saved = CompositeSkill.from_result(r, "track", "checked")
    assert saved == CompositeSkill.from_result(r, "track", "pass")
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(3)[2])
    seeds = [int(rng.integers(2**31 - 1)) for _ in range(k * len(r.confirmations))][-k:]
    c = CompositeSkill.from_text(saved.to_text())
    assert [c.run(TrackEnv(), seed=sd, stimulus_names=NAMES)[0] for sd in seeds] == \
        ["success"] * k


def test_confirm_values_without_confirm_runs_changes_nothing():
    kw = {"max_trials": 90, "seed": 0, "passes_to_stop": 2, **KW}
    a = synthesize([EAST, NORTH], TrackEnv(), params=SOSParams(**GREEDY), **kw)
    b = synthesize([EAST, NORTH], TrackEnv(),
                   params=SOSParams(**GREEDY, confirm_values="pass"), **kw)
    assert (a.outcomes, a.steps, a.confirmations) == (b.outcomes, b.steps, ())


def test_confirm_values_is_checked():
    with pytest.raises(ValueError, match="confirm_values"):
        SOSParams(confirm_values="start")


def test_confirm_runs_off_is_the_plain_stop():
    a = synthesize([EAST, NORTH], TrackEnv(), max_trials=90, seed=0,
                   params=SOSParams(**GREEDY), **KW)
    assert a.confirmations == () and a.outcomes[-1] == "success"
    assert a.trials == a.first_success


class PoseTrackEnv(TrackEnv):
    """The track with a pose and a ``start_pose`` reset option (as the robot's worlds)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.starts: list[Any] = []

    @property
    def pose(self) -> tuple[float, float, float]:
        return float(self._p[0]), float(self._p[1]), 0.0

    def reset(self, *, seed=None, options=None):
        _obs, info = super().reset(seed=seed)
        start = (options or {}).get("start_pose")
        self.starts.append(start)
        if start is not None:
            self._p = np.array(start[:2], dtype=np.float64)
        return self._p.astype(np.float32), info


def test_restart_at_singular_puts_the_robot_back_in_s_new():
    env = PoseTrackEnv()
    r = synthesize([EAST, NORTH], env, max_trials=90, seed=1, stop_at_success=False,
                   params=SOSParams(restart_at_singular=True), **KW)
    n2 = r.states.index("north/n2")
    assert r.singular_states == (n2,) and r.restarted
    assert len(env.starts) == r.trials
    for t in range(1, r.trials + 1):
        start = env.starts[t - 1]
        assert (start is not None) == (t in r.restarted)
        if start is not None:  # a failed trial before, and a start in the diagonal's state
            assert r.outcomes[t - 2] != "success" and t > r.singular_trials[0]
            assert 1.5 < start[0] < 2.6 and 1.5 < start[1] < 2.6
    # a success from s_new is not a pass of the task
    assert r.first_success not in r.restarted
    assert r.first_success == next(t for t, o in enumerate(r.outcomes, 1)
                                   if o == "success" and t not in r.restarted)
    assert r.new_states == (n2,)
    # the inner loop got its trials sooner than from the start
    plain = on_track()
    assert r.new_sru_trials[0] < plain.new_sru_trials[0]


def test_charged_states_name_where_each_failed_trial_was_charged():
    kw = {**KW, "max_trials": 30, "seed": 1, "stop_at_success": False}
    r = synthesize([EAST, NORTH], PoseTrackEnv(), params=SOSParams(create_srus=False), **kw)
    assert len(r.charged_states) == r.trials
    assert [c is None for c in r.charged_states] == [o == "success" for o in r.outcomes]
    counts = np.bincount([c for c in r.charged_states if c is not None],
                         minlength=len(r.states))
    assert np.array_equal(counts, r.failures) and counts.sum() > 0


def test_restart_new_singular_starts_the_next_trial_in_the_state_just_singular():
    kw = {**KW, "max_trials": 90, "seed": 1, "stop_at_success": False}
    env = PoseTrackEnv()
    r = synthesize([EAST, NORTH], env, params=SOSParams(
        restart_at_singular=True, restart_new_singular=True), **kw)
    late = synthesize([EAST, NORTH], PoseTrackEnv(),
                      params=SOSParams(restart_at_singular=True), **kw)
    (t_sing,) = r.singular_trials
    assert r.singular_states == late.singular_states and t_sing == late.singular_trials[0]
    # S5 -> S6 -> S7: the next trial starts in s_new, not only after the inner loop acted
    assert r.restarted[0] == t_sing + 1 and late.restarted[0] > t_sing + 1
    start = env.starts[t_sing]
    assert 1.5 < start[0] < 2.6 and 1.5 < start[1] < 2.6
    assert r.first_success not in r.restarted


def test_restart_new_singular_needs_restart_at_singular():
    kw = {**KW, "max_trials": 30, "seed": 1, "stop_at_success": False}
    r = synthesize([EAST, NORTH], PoseTrackEnv(),
                   params=SOSParams(restart_new_singular=True), **kw)
    assert r.singular_states and not r.restarted


@pytest.mark.parametrize("bind", [False, True])
def test_bind_new_srus_gives_a_state_with_a_new_sru_to_it(bind):
    kw = {**KW, "seed": 1, "stop_at_success": False}
    short, long = (synthesize([EAST, NORTH], PoseTrackEnv(), max_trials=m,
                              params=SOSParams(bind_new_srus=bind), **kw) for m in (32, 90))
    (s,) = long.new_states
    assert short.new_states == (s,) and short.new_sru_trials == (32,)
    learned = slice(0, len(long.skills))
    grew = (long.visits[s, learned] > short.visits[s, learned]).any()
    # bound: the learned skills are not taken in s after its new SRU was recorded
    assert grew != bind
    assert long.policy()[long.states[s]] == NEW_OPTION
    rows = CompositeSkill.from_result(long).policy[long.states[s]]
    assert (list(rows) == [long.option_nodes()[-1]]) == bind


ESCAPE = {"create_srus": False, "charge_escape": 6, "escape_lookback": 20}


def test_charge_escape_moves_the_charge_not_what_is_learned():
    kw = {**KW, "max_trials": 12, "seed": 1, "stop_at_success": False}
    env = PoseTrackEnv()
    r = synthesize([EAST, NORTH], env, params=SOSParams(**ESCAPE), **kw)
    plain = synthesize([EAST, NORTH], PoseTrackEnv(),
                       params=SOSParams(create_srus=False), **kw)
    # the replays neither learn nor draw from the trials' streams
    assert r.outcomes == plain.outcomes and np.array_equal(r.q, plain.q)
    fails = r.outcomes.count("failure") + r.outcomes.count("timeout")
    assert fails > 0 and r.failures.sum() == plain.failures.sum() == fails
    # the collisions were replayed from the trials' recorded poses, after the trial ended
    replays = [s for s in env.starts if s is not None]
    assert len(env.starts) == r.trials + len(replays) and replays
    again = synthesize([EAST, NORTH], PoseTrackEnv(), params=SOSParams(**ESCAPE), **kw)
    assert np.array_equal(again.failures, r.failures)


def test_charge_escape_charges_a_state_a_candidate_gets_away_from():
    # east alone leaves the track past its first corner (x = 2.4); every step is a decision;
    # a replay is one step of a candidate, then east again, so from a decision at x a
    # candidate going back west stays on the track about 1 + (2.475 - x) / 0.1 steps
    kw = {**KW, "max_trials": 3, "seed": 0, "stop_at_success": False}
    grid = {"state_grid": (("x", 32, -1.0, 7.0), ("y", 6, -1.0, 5.0)),
            "applicable_firing": None, "min_segment_steps": 1, "max_segment_steps": 1}

    def run(**p: Any):
        r = synthesize([EAST], PoseTrackEnv(), params=SOSParams(create_srus=False, **grid, **p),
                       **kw)
        assert r.outcomes == ("failure",) * 3 and r.failures.sum() == 3
        return r, sorted({int(r.states[i][5:].split(",")[0]) for i in np.flatnonzero(r.failures)})

    plain, last = run()
    assert last == [13]  # x in [2.25, 2.5): the last decision before leaving the track
    short, xs = run(charge_escape=2, escape_lookback=30)  # the last decision still escapes
    assert np.array_equal(short.failures, plain.failures)
    _, xs = run(charge_escape=8, escape_lookback=30)
    assert xs and max(xs) <= 11  # x < 1.75: 8 steps away from the contact
    blind, _ = run(charge_escape=8, escape_lookback=2)  # no escape within 2 steps: as before
    assert np.array_equal(blind.failures, plain.failures)


class MotionTrackEnv(PoseTrackEnv):
    """The track with inertia: a step moves by the mean of the last command and this one, so
    that the command held (``motion``, as the robot's ``(speed, turn_rate)``) is part of the
    state, and the ``start_speed``/``start_turn_rate`` reset options set it."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.options: list[dict[str, Any]] = []
        self.states: set[tuple[float, ...]] = set()  # every (pose, motion) reached

    @property
    def motion(self) -> tuple[float, float]:
        return float(self._u[0]), float(self._u[1])

    def reset(self, *, seed=None, options=None):
        out = super().reset(seed=seed, options=options)
        opts = dict(options or {})
        self.options.append(opts)
        self._u = np.array([opts.get("start_speed", 0.0), opts.get("start_turn_rate", 0.0)])
        self.states.add((*self.pose, *self.motion))
        return out

    def step(self, action):
        u = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        mean, self._u = 0.5 * (self._u + u), u
        out = super().step(mean)
        self.states.add((*self.pose, *self.motion))
        return out


def test_escape_motion_recorded_replays_from_the_pose_and_motion_of_a_decision():
    kw = {**KW, "max_trials": 12, "seed": 1, "stop_at_success": False}
    env = MotionTrackEnv()
    r = synthesize([EAST, NORTH], env, params=SOSParams(**ESCAPE, escape_motion="recorded"),
                   **kw)
    rest_env = MotionTrackEnv()
    rest = synthesize([EAST, NORTH], rest_env, params=SOSParams(**ESCAPE), **kw)
    # the replays learn nothing, whatever their start
    assert r.outcomes == rest.outcomes and np.array_equal(r.q, rest.q)
    replays = [o for o in env.options if "start_pose" in o]
    assert replays and len(env.options) == r.trials + len(replays)
    for o in replays:  # each starts where a trial was, moving as it moved there
        assert set(o) >= {"start_pose", "start_speed", "start_turn_rate"}
        assert (*o["start_pose"], o["start_speed"], o["start_turn_rate"]) in env.states
    assert any(o["start_speed"] or o["start_turn_rate"] for o in replays)
    # "rest" (the default) gives the pose alone, as before the option
    rest_replays = [o for o in rest_env.options if "start_pose" in o]
    assert rest_replays and all(set(o) == {"start_pose"} for o in rest_replays)


def test_escape_motion_recorded_needs_a_motion():
    with pytest.raises(ValueError, match="escape_motion='recorded': expected an environment "
                                         "with a motion"):
        synthesize([EAST, NORTH], PoseTrackEnv(),
                   params=SOSParams(charge_escape=5, escape_motion="recorded"), **KW)
    with pytest.raises(ValueError, match="escape_motion: expected 'rest' or 'recorded'"):
        SOSParams(escape_motion="moving")


def test_charge_escape_needs_a_pose():
    with pytest.raises(ValueError, match="charge_escape: expected an environment with a pose"):
        synthesize([EAST, NORTH], TrackEnv(), params=SOSParams(charge_escape=5), **KW)
    with pytest.raises(ValueError, match="escape_lookback"):
        SOSParams(escape_lookback=0)
