"""Outputs are checked before any work, and written whole or not at all.

Each command checks every output path (folder, suffix, not a folder) and every argument
before it reads, learns, simulates or opens a file; a command with several outputs that
fails midway leaves none of its new outputs, and an existing output is untouched.
"""

from __future__ import annotations

import pytest

from robot.cli import main
from rulebase.io import example_path

RUNS = str(example_path("hallway_refined_8"))  # a skill that runs on the hallway task


def run(argv: list[str]) -> int:
    """``main(argv)``, with argparse's own exits returned as their status."""
    try:
        return main(argv)
    except SystemExit as exc:  # argparse's usage errors
        return int(exc.code or 0)


def _files(folder):
    return sorted(p.name for p in folder.rglob("*"))


@pytest.fixture
def old_log(tmp_path, capsys):
    """A complete MCAP log of a short run."""
    path = tmp_path / "run.mcap"
    assert main(["simulate", RUNS, "--seconds", "2", "--mcap", str(path)]) in (0, 1)
    capsys.readouterr()
    return path


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["SKILL=unobserved"], "not observed"),
        (["--seed", "-1"], "--seed: expected an integer in [0, 2**64), but got '-1'"),
        (["--start-angle", "inf"], "--start-angle: expected a finite number of degrees, but got "
                                   "'inf'"),
        (["--start-angle", "nan"], "--start-angle: expected a finite number of degrees, but got "
                                   "'nan'"),
        (["--seconds", "nan"], "--seconds: expected a finite number > 0, but got 'nan'"),
        (["--seconds", "0"], "--seconds: expected a finite number > 0, but got '0'"),
        (["--scale", "-1", "--task", "circle"], "--scale: expected a finite number > 0"),
        (["--scale", "0.5"], "--scale: expected --task circle or ellipse"),
        (["--png", "nodir/x.png"], "does not exist"),
        (["--png", "x.jpg"], "--png: expected a file name ending in .png"),
    ],
)
def test_simulate_that_fails_before_the_run_keeps_an_existing_log(
    old_log, tmp_path, capsys, monkeypatch, extra, message
):
    monkeypatch.chdir(tmp_path)
    before = old_log.read_bytes()
    skill = RUNS
    if extra[0] == "SKILL=unobserved":  # a stimulus the hallway task does not observe
        text = example_path("hallway_example").read_text(encoding="utf-8")
        unobserved = tmp_path.parent / "unobserved.rules"
        unobserved.write_text(text.replace("centre", "centre_range"), encoding="utf-8")
        skill, extra = str(unobserved), extra[1:]
    assert run(["simulate", skill, "--seconds", "2", "--mcap", str(old_log), *extra]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err
    assert old_log.read_bytes() == before
    assert _files(tmp_path) == ["run.mcap"]


def test_simulate_with_a_bad_png_writes_no_mcap(tmp_path, capsys):
    mcap = tmp_path / "run.mcap"
    code = run(["simulate", RUNS, "--seconds", "2", "--mcap", str(mcap),
                "--png", str(tmp_path / "nodir" / "x.png")])
    assert code == 2 and "--png" in capsys.readouterr().err
    assert _files(tmp_path) == []


def test_simulate_whose_figure_fails_leaves_no_new_log(tmp_path, capsys, monkeypatch):
    import robot.plotting

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(robot.plotting, "plot_trajectories", broken)
    code = run(["simulate", RUNS, "--seconds", "2", "--mcap", str(tmp_path / "run.mcap"),
                "--png", str(tmp_path / "run.png")])
    assert code == 2 and "disk full" in capsys.readouterr().err
    assert _files(tmp_path) == []


def test_simulate_refuses_one_file_for_two_outputs(tmp_path, capsys):
    code = run(["simulate", RUNS, "--mcap", str(tmp_path / "a.mcap"),
                "--png", str(tmp_path / "a.mcap")])
    assert code == 2 and _files(tmp_path) == []


@pytest.mark.parametrize(
    ("outputs", "bad"),
    [
        (["--graphml", "g.graphml", "--png", "g.txt"], "--png"),
        (["--graphml", "g.graphml", "--json", "nodir/g.json"], "--json"),
        (["--json", "g.json", "--graphml", "g.xml"], "--graphml"),
        (["--graphml", "g.graphml", "--json", "g.graphml"], "--json"),
    ],
)
def test_graph_checks_every_output_before_writing_any(tmp_path, capsys, monkeypatch,
                                                      outputs, bad):
    monkeypatch.chdir(tmp_path)
    assert run(["graph", RUNS, *outputs]) == 2
    assert f"error: {bad}" in capsys.readouterr().err
    assert _files(tmp_path) == []


def test_graph_that_fails_midway_leaves_none_of_its_outputs(tmp_path, capsys, monkeypatch):
    from rulebase.graph import SkillGraph

    def broken(self, *args, **kwargs):
        raise OSError("cannot draw")

    monkeypatch.setattr(SkillGraph, "draw", broken)
    monkeypatch.chdir(tmp_path)
    old = tmp_path / "g.json"
    old.write_text("old\n")
    assert run(["graph", RUNS, "--graphml", "g.graphml", "--json", "g.json",
                "--png", "g.png"]) == 2
    assert "cannot draw" in capsys.readouterr().err
    assert _files(tmp_path) == ["g.json"] and old.read_text() == "old\n"
    # and all three, when nothing fails
    monkeypatch.undo()
    monkeypatch.chdir(tmp_path)
    assert run(["graph", RUNS, "--graphml", "g.graphml", "--json", "g.json",
                "--png", "g.png"]) == 0
    assert _files(tmp_path) == ["g.graphml", "g.json", "g.png"]
    assert old.read_text() != "old\n"


@pytest.fixture
def tiny_demos(tmp_path):
    path = tmp_path / "demos.csv"
    rows = ["a,b,y"] + [f"{i / 40},{(i * 7 % 40) / 40},{(i % 5) / 5}" for i in range(40)]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("out", ["s.txt", "nodir/s.rules", "."])
def test_learn_checks_its_output_before_learning(tiny_demos, tmp_path, capsys, monkeypatch, out):
    from rulebase.learning import SkillLearner

    def never(self, *args, **kwargs):
        raise AssertionError("learn started before its output was checked")

    monkeypatch.setattr(SkillLearner, "fit", never)
    monkeypatch.chdir(tmp_path)
    code = run(["learn", str(tiny_demos), "--stimuli", "a,b", "--responses", "y",
                "-o", out, "--no-progress"])
    assert code == 2 and "error: -o: expected" in capsys.readouterr().err
    assert _files(tmp_path) == ["demos.csv"]


def test_learn_writes_the_skill_whole(tiny_demos, tmp_path, capsys):
    out = tmp_path / "s.json"
    code = run(["learn", str(tiny_demos), "--stimuli", "a,b", "--responses", "y", "--terms",
                "2", "--response-terms", "2", "--epochs", "1", "-o", str(out), "--no-progress"])
    assert code == 0 and _files(tmp_path) == ["demos.csv", "s.json"]


@pytest.mark.parametrize(
    "argv",
    [
        ["reduce", RUNS, "--to", "4", "-o", "s.txt"],
        ["reduce", RUNS, "--to", "4", "-o", "nodir/s.rules"],
        ["convert", RUNS, "out.docx"],
        ["convert", RUNS, "nodir/out.json"],
        ["convert", RUNS, "."],
        ["example", "-o", "nodir/x.rules"],
        ["example", "-o", "x.txt"],
        ["demo", "--seconds", "1", "-o", "d.txt"],
        ["demo", "--seconds", "1", "-o", "nodir/d.csv"],
        ["demo", "--seconds", "1", "--start-angles", "nan", "-o", "d.csv"],
        ["demo", "--seconds", "1", "--start-angles", "10,x", "-o", "d.csv"],
        ["demo", "--seconds", "inf", "-o", "d.csv"],
        ["demo", "--seconds", "1", "--scale", "0.5", "-o", "d.csv"],
        ["demo", "--seconds", "1", "--seed", "-3", "-o", "d.csv"],
        ["mcap-recover", "{log}", "out.txt"],
        ["mcap-recover", "{log}", "nodir/out.mcap"],
        ["mcap-recover", "{log}", "{log}"],
    ],
)
def test_writers_refuse_a_bad_output_or_argument_before_any_work(
    old_log, tmp_path, capsys, monkeypatch, argv
):
    import robot.demonstrators

    def never(*args, **kwargs):
        raise AssertionError("the demonstration started before its arguments were checked")

    monkeypatch.setattr(robot.demonstrators, "record_demonstrations", never)
    monkeypatch.chdir(tmp_path)
    before = old_log.read_bytes()
    argv = [a.format(log=old_log) for a in argv]
    assert run(argv) == 2
    err = capsys.readouterr().err
    assert "error:" in err and "Traceback" not in err, err
    assert _files(tmp_path) == ["run.mcap"] and old_log.read_bytes() == before


def test_demo_start_angles_nan_names_the_option(tmp_path, capsys):
    assert run(["demo", "--start-angles", "0,nan", "-o", str(tmp_path / "d.csv")]) == 2
    err = capsys.readouterr().err
    assert "--start-angles: expected comma-separated finite numbers of degrees, but got 'nan'" \
        in err, err


def test_mcap_recover_writes_its_output_whole(old_log, tmp_path, capsys, monkeypatch):
    import robot.mcap_log

    real = robot.mcap_log.recover

    def fails_midway(broken, out, **kwargs):
        real(broken, out, **kwargs)
        raise OSError("disk full")

    monkeypatch.setattr(robot.mcap_log, "recover", fails_midway)
    assert run(["mcap-recover", str(old_log), str(tmp_path / "fixed.mcap")]) == 2
    assert _files(tmp_path) == ["run.mcap"]
