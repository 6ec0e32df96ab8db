"""The command line's one error boundary (:func:`robot.cli.main`).

Expected failures give one line ``fuzzy-skills CMD: error: ...`` and status 2; Ctrl-C gives
status 130 after the logs are closed; a closed pipe is quiet; anything else is reported as
a bug in one line, with the traceback behind ``-v``.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from robot.cli import main
from rulebase.io import example_path

RUNS = str(example_path("hallway_refined_8"))


def _one_error_line(err: str, command: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"fuzzy-skills {command}: error: "), err
    return lines[0]


@pytest.fixture
def bad_files(tmp_path):
    import re

    src = tmp_path / "r.json"
    assert main(["convert", RUNS, str(src)]) == 0
    json_text = src.read_text()
    huge = tmp_path / "huge.json"
    huge.write_text(re.sub(r'"high": [0-9.]+', '"high": 1' + "0" * 400, json_text, count=1))
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    empty = tmp_path / "empty.npz"
    empty.write_bytes(b"")
    notzip = tmp_path / "notzip.npz"
    notzip.write_bytes(b"PK\x03\x04 this is not a zip archive")
    return {"huge": huge, "deep": deep, "empty": empty, "notzip": notzip}


@pytest.mark.parametrize(
    ("argv", "command", "needle"),
    [
        (["show", "{huge}"], "show", "huge.json"),
        (["show", "{deep}"], "show", "deep.json"),
        (["learn", "{empty}", "--stimuli", "a", "--responses", "b", "-o", "{tmp}/s.rules"],
         "learn", "empty.npz"),
        (["learn", "{notzip}", "--stimuli", "a", "--responses", "b", "-o", "{tmp}/s.rules"],
         "learn", "notzip.npz"),
        (["simulate", RUNS, "--seed", "-1"], "simulate", "--seed: expected an integer"),
        (["simulate", RUNS, "--start-angle", "nan"], "simulate",
         "--start-angle: expected a finite number of degrees, but got 'nan'"),
        (["demo", "--start-angles", "nan", "-o", "{tmp}/d.csv"], "demo",
         "--start-angles: expected comma-separated finite numbers of degrees"),
        (["reduce", RUNS, "--to", "x"], "reduce", "--to: expected an integer >= 1"),
        (["similar", RUNS, RUNS, "--threshold", "2"], "similar", "--threshold"),
        (["show", "{tmp}/missing.rules"], "show", "missing.rules"),
    ],
)
def test_expected_failures_are_one_line_and_status_2(tmp_path, capsys, bad_files, argv,
                                                     command, needle):
    argv = [a.format(tmp=tmp_path, **bad_files) for a in argv]
    assert main(argv) == 2
    captured = capsys.readouterr()
    line = _one_error_line(captured.err, command)
    assert needle in line
    assert "Traceback" not in captured.err and "math domain error" not in line
    assert "Out of range float values" not in line


def test_usage_errors_are_one_line(capsys):
    assert main(["simulate"]) == 2
    line = _one_error_line(capsys.readouterr().err, "simulate")
    assert "required" in line and "fuzzy-skills simulate -h" in line
    assert main(["no-such-command"]) == 2
    assert "invalid choice" in capsys.readouterr().err


def test_no_command_prints_help_and_status_2(capsys):
    assert main([]) == 2
    assert "usage: fuzzy-skills" in capsys.readouterr().err


def test_version_from_the_package_metadata(capsys):
    from importlib import metadata

    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"fuzzy-skills {metadata.version('fuzzy-skills')}"


def test_version_when_the_package_is_not_installed(capsys, monkeypatch):
    from importlib import metadata

    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(metadata, "version", missing)
    assert main(["--version"]) == 0
    assert "version unknown" in capsys.readouterr().out


def test_an_unexpected_exception_is_reported_as_a_bug(capsys, monkeypatch):
    import robot.commands.formats as formats

    def broken(args):
        raise AttributeError("'NoneType' object has no attribute 'x'")

    monkeypatch.setattr(formats, "_show", broken)
    assert main(["show", RUNS]) == 1
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert "bug" in lines[0] and "report" in lines[0] and "-v" in lines[0]
    assert "AttributeError" in lines[0]
    assert main(["-v", "show", RUNS]) == 1
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "bug" in err


def test_library_error_types_are_expected(capsys, monkeypatch):
    import gymnasium

    import robot.commands.formats as formats

    def gym_fails(args):
        raise gymnasium.error.Error("Seed must be greater or equal to zero")

    monkeypatch.setattr(formats, "_show", gym_fails)
    assert main(["show", RUNS]) == 2
    _one_error_line(capsys.readouterr().err, "show")


def test_ctrl_c_closes_the_log_and_exits_130(tmp_path, capsys, monkeypatch):
    import robot.simulate
    from robot.mcap_log import summarise

    real = robot.simulate.run_episode

    def interrupted(*args, **kwargs):
        real(*args, **{**kwargs, "max_steps": 5})
        raise KeyboardInterrupt

    monkeypatch.setattr(robot.simulate, "run_episode", interrupted)
    mcap = tmp_path / "run.mcap"
    assert main(["simulate", RUNS, "--mcap", str(mcap)]) == 130
    err = capsys.readouterr().err
    assert err.strip() == "fuzzy-skills simulate: interrupted"
    logs = [p for p in (mcap, tmp_path / "run.mcap.part") if p.exists()]
    assert logs and summarise(logs[0]).complete  # the logger was closed
    assert summarise(logs[0]).channel_counts["/scan"] == 6


class _ClosedPipe:
    def write(self, text):
        raise BrokenPipeError(32, "Broken pipe")

    def flush(self):
        raise BrokenPipeError(32, "Broken pipe")


def test_a_closed_pipe_is_quiet_in_process(capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdout", _ClosedPipe())
    assert main(["similar", RUNS, RUNS, "--threshold", "0.1"]) == 1
    assert capsys.readouterr().err == ""


def test_a_closed_pipe_is_quiet(tmp_path):
    env = {**os.environ, "PYTHONPATH": os.getcwd()}
    proc = subprocess.Popen(
        [sys.executable, "-m", "robot", "levels", RUNS],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
    )
    proc.stdout.close()  # the reader goes away before the command writes
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert err == "" and proc.returncode == 1


def test_reproduce_without_dask_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    import robot.experiments.report

    calls = []
    monkeypatch.setattr(robot.experiments.report, "reproduce", lambda *a, **k: calls.append(a))
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    out = tmp_path / "run"
    assert main(["reproduce", "--scheduler", "local", "--out", str(out)]) == 2
    line = _one_error_line(capsys.readouterr().err, "reproduce")
    assert 'pip install -e ".[dask]"' in line and "--scheduler" in line
    assert calls == [] and not out.exists() and list(tmp_path.iterdir()) == []
