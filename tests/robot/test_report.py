"""report.md's formatting, on small hand-made results (no experiment runs here)."""

from __future__ import annotations

from robot.experiments.experiment1 import LevelTrial, OtherAngleRow, RefinementRow
from robot.experiments.paper import PAPER
from robot.experiments.report import (
    VERDICT_RULE,
    StageBar,
    compress_runs,
    first_trial_table,
    other_angles_table,
    refinement_table,
    reported_test_lines,
    sharing_table,
    sos_table,
    threshold_table,
    verdict_trials,
    write_report,
)
from robot.experiments.stages import EpisodeFigures, SweepFigures


def _level(srus, angle, passed, reason="passed the hallway", progress=12.0, zigzag=0.3):
    return LevelTrial(srus, srus, angle, EpisodeFigures(passed, 0.0 if not passed else zigzag,
                                                        0.23, 0.2),
                      0.1, reason, progress)


def _row(table, first_cells):
    """The row of ``table`` whose cells start with ``first_cells``, as a list of cells."""
    for line in table[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        if cells[:len(first_cells)] == first_cells:
            return cells
    raise AssertionError(f"no row {first_cells} in {table}")


def _tests(tests, max_trials, used, passed):
    """SweepFigures of ``tests`` tests of which ``passed`` passed, ``used`` their trials."""
    import numpy as np

    ok = np.asarray(used[:passed], dtype=float)
    return SweepFigures(tests, max_trials, passed / tests,
                       float(ok.mean()) if passed else None,
                       float(ok.var()) if passed else None, tuple(used))


def test_first_trial_rows_have_the_papers_outcome_and_a_verdict():
    table = first_trial_table([_level(256, 30.0, True), _level(8, 30.0, True),
                               _level(16, 30.0, True), _level(8, 60.0, False, "collision", 2.34),
                               _level(128, 60.0, False, "collision", 3.0)])
    assert table[0].split("|")[-3:-1] == [" paper ", " verdict "]
    assert _row(table, ["256", "30 deg"])[-2:] == ["-", "-"]  # no such level in the paper
    assert _row(table, ["8", "30 deg"])[-2:] == ["fail", "differs: ours passes, the paper's fails"]
    assert _row(table, ["16", "30 deg"])[-2:] == ["pass", "matches"]
    assert _row(table, ["8", "60 deg"])[-2:] == ["fail", "matches"]
    assert _row(table, ["128", "60 deg"])[-1] == "differs: ours fails, the paper's passes"


def test_a_crashed_run_is_marked_and_has_no_path_figures():
    table = first_trial_table([_level(8, 60.0, False, "collision", 2.34),
                               _level(4, 30.0, False, "turned back", 4.0),
                               _level(16, 30.0, True, zigzag=0.0)])
    crashed = _row(table, ["8", "60 deg"])
    assert crashed[2] == "crashed (collision at 2.3 m)"
    assert crashed[3:6] == ["-", "-", "-"]  # not "0.00", which reads as perfectly straight
    assert _row(table, ["4", "30 deg"])[2] == "fail (turned back at 4.0 m)"
    assert _row(table, ["16", "30 deg"])[2:4] == ["pass", "0.00"]
    other = other_angles_table([OtherAngleRow(-30.0, EpisodeFigures(False, 0.0, 0.2, 0.1),
                                              _tests(2, 40, (40, 40), 0))])
    assert _row(other, ["-30 deg"])[1:5] == ["fail", "-", "-", "-"]


def test_refinement_rows_have_verdicts_by_the_stated_rule():
    table = refinement_table([
        RefinementRow(8, 30.0, _tests(6, 40, (7, 8, 9, 10, 8, 8), 6)),
        RefinementRow(8, 60.0, _tests(6, 40, (17, 30, 5, 20, 20, 15), 6)),
        RefinementRow(4, 30.0, _tests(6, 40, (20, 25, 30, 22, 24, 24), 6)),
        RefinementRow(2, 30.0, _tests(6, 40, (40,) * 6, 0)),
    ])
    assert _row(table, ["8", "30 deg"])[-2:] == ["1.00, 8.21 (sd 1.31)", "matches"]
    v = _row(table, ["8", "60 deg"])[-1]
    assert v.startswith("differs: mean 17.83 outside the paper's 8.66-15.58; standard deviation")
    assert _row(table, ["4", "30 deg"])[-1] == ("differs: ours refine (6 of 6 tests pass "
                                                "within 40 trials)")
    two = _row(table, ["2", "30 deg"])
    assert two[3:5] == ["0.00 (0 of 6)", "- (-)"] and two[-1] == "matches"
    # the rule itself: the paper's spread is a standard deviation (refinement.md 19); inside
    # its mean +- 2 of them, our standard deviation within a factor of 2 of it
    assert verdict_trials(12.12 + 2 * 1.73 - 0.01, 1.73 ** 2, 5, 12.12, 1.73) == "matches"
    assert verdict_trials(12.12 + 2 * 1.73 + 0.01, 1.73 ** 2, 5, 12.12, 1.73).startswith(
        "differs: mean")
    assert verdict_trials(12.12, (2.01 * 1.73) ** 2, 5, 12.12, 1.73) == (
        "differs: standard deviation 3.48, the paper's 1.73")
    assert verdict_trials(12.12, (1.99 * 1.73) ** 2, 5, 12.12, 1.73) == "matches"
    assert verdict_trials(12.12, (0.49 * 1.73) ** 2, 5, 12.12, 1.73).startswith(
        "differs: standard deviation")
    assert verdict_trials(None, None, 0, 12.12, 1.73) == "differs: no test passed"


def test_a_variance_of_one_test_is_undefined_not_zero():
    table = refinement_table([RefinementRow(4, 60.0, _tests(6, 40, (35, 40, 40, 40, 40, 40),
                                                            1))])
    assert _row(table, ["4", "60 deg"])[3:5] == ["0.17 (1 of 6)", "35.00 (-)"]


def _sos_part(n=20, passed=19, singular=19, new=(12, 30)):
    rows = [{"test": i, "success": i < passed, "singular": i < singular,
             "new_srus": 1 if i < len(new) else 0} for i in range(n)]
    used = [10 + i for i in range(passed)]
    import numpy as np

    return {"tests": rows,
            "summary": {"tests": n, "max_trials": 20, "achievement_rate": passed / n,
                        "trials_mean": float(np.mean(used)) if used else None,
                        "trials_var": float(np.var(used)) if used else None,
                        "singular_rate": singular / n, "new_sru_rate": len(new) / n,
                        "new_sru_trials": list(new), "terminated": 1, "candidates": 16}}


def test_experiment3_counts_where_counts_are_meant():
    table = sos_table(_sos_part())
    assert _row(table, ["tests with a singular state"])[2] == "19 of 20"
    assert _row(table, ["tests that created new SRUs"])[2] == "2 of 20"
    assert _row(table, ["achievement rate"])[2:] == ["0.95 (19 of 20)",
                                                     "differs: ours rate 0.95, the paper's 1.00"]
    assert _row(table, ["trials that created new SRUs"])[-1] == "differs: trials 30 outside 10-26"
    assert _row(table, ["candidate new SRUs"])[-1] == "matches"
    assert _row(table, ["tests x max trials"])[-1] == "matches"
    one = sos_table(_sos_part(n=3, passed=1, singular=0, new=()))
    assert _row(one, ["trials to succeed, mean (variance)"])[2] == "10.00 (-)"
    assert _row(one, ["trials that created new SRUs"])[2:] == [
        "-", "differs: no trial created new SRUs"]


def test_experiment3_reports_the_saved_skills_greedy_runs_and_the_trials_run():
    part = _sos_part(n=3, passed=2, singular=0, new=())
    assert not any("greedily" in line or "trials run" in line for line in sos_table(part))
    for i, t in enumerate(part["tests"]):
        t["trials"] = 12 + 4 * i
    part["composite_runs"] = {"passes": 1, "of": 2, "runs": [
        {"test": 0, "outcome": "success", "switches": 2},
        {"test": 1, "outcome": "failure", "switches": 1}]}
    table = sos_table(part)
    assert _row(table, ["trials run per passing test, to its stop (mean)"])[2] == "14.00"
    assert _row(table, ["saved synthesized skills that pass greedily"])[2] == \
        "1 of 2; 2 switches per pass"


def test_experiment2_thresholds_and_pool_have_verdicts():
    table = threshold_table([(0.41, 1), (0.38, 1)])
    assert _row(table, ["0.41"])[1:] == ["1", "0", "differs: ours 1, the paper's 0"]
    assert _row(table, ["0.38"])[-1] == "matches"
    pool = sharing_table(24, 17, {"ellipse": 1.0, "circle": 0.75})
    assert _row(pool, ["pool of SRUs before sharing"])[1:] == ["24", "24", "matches"]
    assert _row(pool, ["pool of SRUs after sharing"])[-1] == "differs: ours 17, the paper's 16"
    assert _row(pool, ["circle's achievement rate after sharing"])[-1] == (
        "differs: ours rate 0.75, the paper's 1.00")


def test_the_verdict_rule_is_stated_once(tmp_path):
    write_report({}, tmp_path / "report.md", seed=0, quick=True, wall_time_s=1.0, times={})
    text = (tmp_path / "report.md").read_text()
    assert text.count(VERDICT_RULE) == 1
    assert "mean +- 2 standard deviations" in VERDICT_RULE
    assert PAPER.experiment1.first_trial_pass[(8, 30.0)] is False


def test_a_long_replay_is_compressed_with_its_switches():
    runs = [["hallway", 148], ["circle", 40]] + [["hallway", 3], ["circle", 1]] * 100
    rep = {"test": 0, "first_success": 41, "last_sequence": ["hallway", "circle", "hallway"],
           "replay": {"outcome": "timeout", "steps": 1500, "runs": runs,
                      "sequence": [n for n, _ in runs]}}
    head, _, policy = reported_test_lines(rep)
    assert "it passed on trial 41, with 2 switches between options" in head
    assert "timeout after 1500 steps and 201 switches" in head
    assert "`new`" not in head  # said only where a new SRU acted
    assert policy.strip().startswith("hallway x 148 -> circle x 40 -> hallway x 3 -> circle")
    assert "... (195 more switches) ..." in policy and len(policy) < 200
    assert compress_runs([]) == "-"
    # a summary without the steps of each run still gives the options, compressed
    old = {**rep, "replay": {"outcome": "success", "steps": 10, "sequence": ["a", "b"]}}
    assert reported_test_lines(old)[2].strip() == "a -> b"


class _Bar:
    """What StageBar needs of a tqdm bar."""

    def __init__(self, total):
        self.total, self.n, self.postfix, self.closed = total, 0, "", False

    def update(self, n):
        self.n += n

    def set_postfix_str(self, s, refresh=True):
        self.postfix = s

    def refresh(self):
        pass

    def close(self):
        self.closed = True


def test_progress_bars_have_a_total_before_the_run_and_grow_past_the_plan():
    planned = {"demonstrations": 1, "refinement": 2, "verify": 3}
    bar = _Bar(sum(planned.values()))
    tick = StageBar(bar, planned)
    tick("demonstrations", 1)
    tick("refinement", 1)
    assert (bar.n, bar.total, bar.postfix) == (2, 6, "refinement 1/2")
    tick("refinement", 1)
    tick("refinement", 1)  # a larger level tried: beyond the plan
    assert (bar.n, bar.total) == (4, 7)
    tick("verify", 1)
    tick.close()  # two verifications fewer than planned: the total is what ran
    assert (bar.n, bar.total, bar.closed) == (5, 5, True)
    from robot.experiments import experiment1, experiment2, experiment3

    for module, config in ((experiment1, experiment1.Exp1Config.quick()),
                           (experiment2, experiment2.Exp2Config.quick()),
                           (experiment3, experiment3.Exp3Config.quick())):
        assert sum(module.planned_stages(config).values()) > 3, module.__name__
    assert experiment3.planned_stages(experiment3.Exp3Config.quick())["tests"] == 3


def test_stage_hook_sees_every_stage_then_the_files(tmp_path, monkeypatch):
    """reproduce's stage_hook gets the experiment's progress calls, its end of run, its
    files and the summary at the end, in that order (benchmarks/stages.py times them)."""
    from robot.experiments import report

    calls = []

    class Fake:
        @staticmethod
        def planned_stages(cfg):
            return {"a": 2}

        @staticmethod
        def run(cfg, *, seed, executor, progress):
            progress("a", 1)
            progress("a", 1)
            return FakeResult()

        @staticmethod
        def write(result, out):
            calls.append(("write",))

    class FakeResult:
        def summary(self):
            return {"x": 1}

    monkeypatch.setattr(report, "_configs", lambda quick, config, experiments: {"fake": None})
    experiment = type("E", (), {"load": lambda self: Fake})()
    monkeypatch.setattr(report, "EXPERIMENTS", {"fake": experiment})
    monkeypatch.setattr(report, "write_report", lambda *a, **k: None)
    report.reproduce(tmp_path, workers=0, progress=False,
                     stage_hook=lambda e, s, n: calls.append((e, s, n)))
    assert calls == [("fake", "a", 1), ("fake", "a", 1), ("fake", "end of run", 1), ("write",),
                     ("fake", "files", 1), ("reproduce", "summary and report", 1)]


def test_experiment3_simulate_flags_name_its_world():
    """The report's ``fuzzy-skills simulate`` command carries experiment 3's world: the
    default's width, obstacle offset and heading axis; a world without them, no flag."""
    from types import SimpleNamespace

    from robot.experiments.experiment3 import Exp3Config
    from robot.experiments.params import ObstacleEnvParams
    from robot.experiments.report import _world_flags

    def flags(env):
        return _world_flags(SimpleNamespace(config=SimpleNamespace(obstacle_env=env)))

    assert flags(Exp3Config().obstacle_env) == \
        " --width 2 --obstacle-y -0.55 --heading-axis segment"
    assert flags(ObstacleEnvParams()) == ""
    assert flags(Exp3Config.learned().obstacle_env) == " --width 3"
