"""``fuzzy-skills learn``: demonstrations file in, rule file out, one-line summary."""

from __future__ import annotations

import numpy as np
import pytest

from robot.cli import main
from rulebase import SRU, Gaussian, Skill, Variable


def _skill() -> Skill:
    stim = (Variable("right", 0.0, 4.0, "m"), Variable("left", 0.0, 4.0, "m"))
    resp = (Variable("turn", -1.0, 1.0, "rad/s"), Variable("speed", 0.0, 1.2, "m/s"))
    G = Gaussian
    srus = (
        SRU((G(0.5, 0.4), G(3.0, 0.4)), (G(0.8, 0.1), G(0.3, 0.1)), "a"),
        SRU((G(3.0, 0.4), G(0.5, 0.4)), (G(-0.8, 0.1), G(0.3, 0.1)), "b"),
        SRU((G(2.0, 0.4), G(2.0, 0.4)), (G(0.0, 0.1), G(1.0, 0.1)), "c"),
    )
    return Skill("demo", stim, resp, srus)


@pytest.fixture
def demos_csv(tmp_path):
    sk = _skill()
    rng = np.random.default_rng(0)
    X = rng.uniform(0.0, 4.0, (400, 2))
    Y = sk.act(X)
    path = tmp_path / "demos.csv"
    rows = ["right,left,turn,speed,extra"]
    rows += [",".join(repr(float(v)) for v in (*x, *y, 0.0)) for x, y in zip(X, Y, strict=True)]
    path.write_text("\n".join(rows) + "\n")
    return path, X, Y


def test_learn_writes_a_readable_skill_and_summary(demos_csv, tmp_path, capsys):
    from rulebase.io import load_skill

    path, X, Y = demos_csv
    out = tmp_path / "skill.rules"
    code = main(["learn", str(path), "--stimuli", "right,left", "--responses", "turn,speed",
                 "-o", str(out), "--terms", "3", "--response-terms", "4", "--epochs", "30",
                 "--seed", "1", "--no-progress"])
    assert code == 0
    line = capsys.readouterr().out.strip()
    assert line.startswith("learned ") and "SRUs" in line and "of 9 candidates" in line
    assert "turn" in line and "speed" in line and "% of range" in line and str(out) in line
    skill = load_skill(out)
    assert skill.stimulus_names == ("right", "left")
    assert skill.response_names == ("turn", "speed")
    assert 1 <= skill.n_srus <= 9
    err = skill.act(X) - Y
    assert np.sqrt(np.mean(err**2, axis=0))[0] < 0.2  # turn rate on [-1, 1]
    # the same seed gives the same file
    out2 = tmp_path / "again.rules"
    main(["learn", str(path), "--stimuli", "right,left", "--responses", "turn,speed", "-o",
          str(out2), "--terms", "3", "--response-terms", "4", "--epochs", "30", "--seed", "1",
          "--no-progress"])
    assert out.read_text() == out2.read_text()


def test_learn_npz_with_lbfgs_and_product(tmp_path, capsys):
    sk = _skill()
    rng = np.random.default_rng(1)
    X = rng.uniform(0.0, 4.0, (300, 2))
    Y = sk.act(X)
    path = tmp_path / "demos.npz"
    np.savez(path, right=X[:, 0], left=X[:, 1], turn=Y[:, 0], speed=Y[:, 1])
    out = tmp_path / "skill.json"
    code = main(["learn", str(path), "--stimuli", "right,left", "--responses", "turn,speed",
                 "-o", str(out), "--terms", "3", "--response-terms", "4", "--epochs", "15",
                 "--method", "lbfgs", "--and", "product", "--no-progress"])
    assert code == 0
    assert out.exists()
    assert "learned" in capsys.readouterr().out


def test_learn_errors_are_one_line(demos_csv, tmp_path, capsys):
    path, _, _ = demos_csv
    out = tmp_path / "s.rules"
    code = main(["learn", str(path), "--stimuli", "right,middle", "--responses", "turn",
                 "-o", str(out), "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err
    assert "fuzzy-skills learn: error:" in err and "'middle'" in err and "'extra'" in err
    bad = tmp_path / "bad.csv"
    bad.write_text("right,left,turn\n1,2,3\n1,x,3\n")
    code = main(["learn", str(bad), "--stimuli", "right,left", "--responses", "turn",
                 "-o", str(out), "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err
    assert "line 3, column 'left': expected a number, but got 'x'" in err
    code = main(["learn", str(path), "-o", str(out), "--no-progress"])
    assert code == 2
    assert "expected --stimuli and --responses" in capsys.readouterr().err
    assert not out.exists()


# ------------------------------------------------------------------ the hallway task
@pytest.fixture(scope="module")
def hallway_demos():
    from robot.demonstrators import record_demonstrations

    X, Y, names = record_demonstrations("hallway", seconds=120.0, seed=0)
    return X, Y, names


def test_default_learner_on_hallway_demonstrations(hallway_demos):
    from robot.commands.learn import task_variables
    from robot.envs import make_env
    from robot.simulate import run_episode
    from rulebase import SkillLearner

    X, Y, _ = hallway_demos
    assert X.shape == (1200, 4) and Y.shape == (1200, 2)  # 120 s at 10 Hz
    stimuli, responses = task_variables("hallway")
    est = SkillLearner(random_state=0, name="hallway").fit(X, Y, stimuli=stimuli,
                                                           responses=responses)
    # on the order of the paper's 124 initial SRUs (5 terms per stimulus, 10 per response)
    assert 62 <= est.n_initial_rules_ <= 250, est.n_initial_rules_
    assert est.skill_.stimuli == stimuli  # labels and units kept: readable at once
    assert "right_wall is" in str(est.skill_)
    # the learned skill drives the robot down the hallway (21 m to the end of the right
    # turn), zig-zagging like the demonstrator.  Whether it also makes the final turn
    # depends on the demonstrations: with demo seeds 0-3 and starts 0, 30, 60, -30 degrees,
    # 7 of 16 runs pass; most others collide in the final turn, after 19-20.6 m.
    res = run_episode(est.skill_, make_env("hallway"), seed=5, options={"start_angle_deg": 30})
    assert res.progress > 15.0, (res.progress, res.reason)
    assert res.zigzag > 0.2


def test_learn_with_task_variables(hallway_demos, tmp_path, capsys):
    from rulebase.io import load_skill

    X, Y, names = hallway_demos
    path = tmp_path / "hallway.npz"
    np.savez(path, **{n: c for n, c in zip(names, np.hstack([X, Y]).T, strict=True)})
    out = tmp_path / "hallway.rules"
    code = main(["learn", str(path), "--task", "hallway", "-o", str(out), "--epochs", "5",
                 "--no-progress"])
    assert code == 0
    assert "turn_rate" in capsys.readouterr().out
    skill = load_skill(out)
    assert skill.stimulus_names == names[:4] and skill.response_names == names[4:]
    assert skill.stimuli[0].unit == "m" and skill.stimuli[0].labels
