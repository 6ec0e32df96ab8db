"""``fuzzy-skills reproduce --out DIR``: a run gets a folder of its own.

``robot.experiments.report.reproduce`` is replaced by a fake that writes a run's files (or
fails), so that these tests check the command's handling of ``--out`` without running experiments.
"""

from __future__ import annotations

import json

import pytest

import robot.experiments.report
from robot.cli import main


def run(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


def _fake(calls: list, fail: BaseException | None = None, tag: str = "new"):
    def reproduce(out, **kwargs):
        calls.append((out, kwargs))
        out.mkdir(parents=True, exist_ok=True)
        (out / "experiment1").mkdir()
        (out / "experiment1" / "skill.rules").write_text(tag)
        if fail is not None:
            raise fail
        summary = {"seed": kwargs["seed"], "tag": tag, "wall_time_s": 1.0}
        (out / "summary.json").write_text(json.dumps(summary))
        (out / "report.md").write_text(tag)
        return summary

    return reproduce


def _tree(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def _earlier_run(folder):
    folder.mkdir()
    (folder / "summary.json").write_text('{"tag": "old"}')
    (folder / "report.md").write_text("old")
    for name in ("experiment1", "experiment2", "experiment3"):
        (folder / name).mkdir()
        (folder / name / "x.txt").write_text("old")


def test_a_new_folder_gets_the_run(tmp_path, capsys, monkeypatch):
    calls: list = []
    monkeypatch.setattr(robot.experiments.report, "reproduce", _fake(calls))
    out = tmp_path / "run"
    assert run(["reproduce", "--out", str(out), "--seed", "3", "--no-progress"]) == 0
    assert _tree(tmp_path) == ["run", "run/experiment1", "run/experiment1/skill.rules",
                               "run/report.md", "run/summary.json"]
    # it was written elsewhere (a hidden sibling) and renamed
    written_to = calls[0][0]
    assert written_to.parent == out.parent and written_to.name.startswith(".run.")
    assert calls[0][1]["seed"] == 3
    assert "wrote" in capsys.readouterr().out


def test_an_earlier_run_is_refused_with_how_to_overwrite(tmp_path, capsys, monkeypatch):
    calls: list = []
    monkeypatch.setattr(robot.experiments.report, "reproduce", _fake(calls))
    out = tmp_path / "run"
    _earlier_run(out)
    before = _tree(tmp_path)
    code = run(["reproduce", "--experiments", "experiment1", "--seed", "3", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and "--overwrite" in err and "holds files" in err, err
    assert calls == [] and _tree(tmp_path) == before


def test_overwrite_replaces_an_earlier_run_whole(tmp_path, capsys, monkeypatch):
    calls: list = []
    monkeypatch.setattr(robot.experiments.report, "reproduce", _fake(calls))
    out = tmp_path / "run"
    _earlier_run(out)
    code = run(["reproduce", "--experiments", "experiment1", "--seed", "3", "--out", str(out),
                "--overwrite", "--no-progress"])
    assert code == 0
    # one run in the folder: none of the earlier run's experiment2/ and experiment3/
    assert _tree(tmp_path) == ["run", "run/experiment1", "run/experiment1/skill.rules",
                               "run/report.md", "run/summary.json"]
    assert json.loads((out / "summary.json").read_text())["tag"] == "new"


def test_overwrite_refuses_a_folder_without_an_earlier_run(tmp_path, capsys, monkeypatch):
    calls: list = []
    monkeypatch.setattr(robot.experiments.report, "reproduce", _fake(calls))
    out = tmp_path / "home"
    out.mkdir()
    (out / "thesis.tex").write_text("precious")
    code = run(["reproduce", "--out", str(out), "--overwrite"])
    err = capsys.readouterr().err
    assert code == 2 and "summary.json" in err and "--overwrite" in err, err
    assert calls == [] and _tree(tmp_path) == ["home", "home/thesis.tex"]


@pytest.mark.parametrize("error", [RuntimeError("boom"), KeyboardInterrupt()])
@pytest.mark.parametrize("earlier", [False, True])
def test_a_failed_or_interrupted_run_leaves_out_as_it_was(tmp_path, capsys, monkeypatch,
                                                          error, earlier):
    calls: list = []
    monkeypatch.setattr(robot.experiments.report, "reproduce", _fake(calls, fail=error))
    out = tmp_path / "run"
    if earlier:
        _earlier_run(out)
    before = _tree(tmp_path)
    argv = ["reproduce", "--out", str(out), "--no-progress"] + (["--overwrite"] if earlier else [])
    try:
        code = run(argv)
    except (KeyboardInterrupt, RuntimeError):
        code = -1
    assert code in (-1, 1, 130) and calls
    assert _tree(tmp_path) == before  # no empty --out, no hidden leftovers
    if earlier:
        assert json.loads((out / "summary.json").read_text())["tag"] == "old"


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--out", "{tmp}/nodir/run"], "does not exist"),
        (["--out", "{tmp}/afile"], "is a file"),
        (["--experiments", "experiment9"], "--experiments: expected names among"),
        (["--seed", "-1"], "--seed: expected an integer in [0, 2**64)"),
        (["--workers", "-2"], "--workers: expected an integer in [0, 1024]"),
    ],
)
def test_bad_arguments_are_refused_before_any_work(tmp_path, capsys, monkeypatch, argv, message):
    calls: list = []
    monkeypatch.setattr(robot.experiments.report, "reproduce", _fake(calls))
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("x")
    argv = [a.format(tmp=tmp_path) for a in argv]
    assert run(["reproduce", *argv]) == 2
    assert message in capsys.readouterr().err
    assert calls == [] and _tree(tmp_path) == ["afile"]


# a run in a child process whose reproduce writes part of a run, says so, and waits
_WAITING_RUN = """
import sys, time
import robot.experiments.report
from robot.cli import main

def reproduce(out, **kwargs):
    (out / "experiment1").mkdir(parents=True)
    (out / "experiment1" / "skill.rules").write_text("new")
    print("started", flush=True)
    time.sleep(60)
    raise AssertionError("not terminated")

robot.experiments.report.reproduce = reproduce
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("earlier", [False, True])
def test_a_terminated_run_leaves_out_as_it_was(tmp_path, earlier):
    import os
    import signal
    import subprocess
    import sys

    out = tmp_path / "run"
    if earlier:
        _earlier_run(out)
    before = _tree(tmp_path)
    argv = ["reproduce", "--out", str(out), "--no-progress"] + (["--overwrite"] if earlier else [])
    child = subprocess.Popen([sys.executable, "-c", _WAITING_RUN, *argv], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        assert child.stdout.readline().strip() == "started"
        assert any(p.name.endswith(".part") for p in tmp_path.iterdir())  # the run's folder
        child.send_signal(signal.SIGTERM)
        code = child.wait(timeout=30)
    finally:
        child.kill()
        child.communicate()
    assert code == 128 + signal.SIGTERM
    assert _tree(tmp_path) == before  # no hidden .part folder; an earlier run untouched
    if earlier:
        assert json.loads((out / "summary.json").read_text())["tag"] == "old"
