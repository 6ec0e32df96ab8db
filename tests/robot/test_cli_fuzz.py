"""Property-based tests of the command line: random and mutated arguments and input files.

Whatever the argument list or the input file, :func:`robot.cli.main` returns a status in
{0, 1, 2} without an uncaught exception, never reports an internal error (a bug), and a
command that fails (status 2) leaves the folder as it was: no new file, no changed file.
The budget is small (tiny demonstrations, ``--epochs`` 0 or 1, runs of at most 2 s) so that
the suite stays fast; ``reproduce`` runs a stand-in for :func:`robot.experiments.report.reproduce`.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import robot.experiments.report
from robot.cli import main
from rulebase.io import example_path

SETTINGS = settings(max_examples=30, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])

RULES = example_path("hallway_refined_8").read_text(encoding="utf-8")
DEMOS = "a,b,y\n" + "".join(f"{i / 40},{(i * 7 % 40) / 40},{(i % 5) / 5}\n" for i in range(40))


def _fake_reproduce(out, **kwargs):
    out.mkdir(parents=True, exist_ok=True)
    summary = {"seed": kwargs["seed"], "wall_time_s": 0.0}
    (out / "summary.json").write_text(json.dumps(summary))
    return summary


@contextlib.contextmanager
def _workspace():
    """A fresh folder (the working directory) with a good skill, demos, and an MCAP log."""
    old = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)
        try:
            Path("s.rules").write_text(RULES, encoding="utf-8")
            Path("demos.csv").write_text(DEMOS, encoding="utf-8")
            Path("old.mcap").write_bytes(_LOG())
            Path("run").mkdir()
            Path("run", "summary.json").write_text("{}")
            yield Path(tmp)
        finally:
            os.chdir(old)


_LOG_CACHE: list[bytes] = []


def _LOG() -> bytes:
    if not _LOG_CACHE:
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "x.mcap"
            skill = str(example_path("hallway_refined_8"))
            assert main(["simulate", skill, "--seconds", "1", "--mcap", str(path)]) in (0, 1)
            _LOG_CACHE.append(path.read_bytes())
    return _LOG_CACHE[0]


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


def _check(argv: list[str], capsys) -> int:
    with _workspace() as folder:
        before = _snapshot(folder)
        code = main(argv)
        after = _snapshot(folder)
    err = capsys.readouterr().err
    assert code in (0, 1, 2), (argv, code, err)
    assert "internal error" not in err and "Traceback" not in err, (argv, err)
    if code == 2:
        assert after == before, (argv, err, sorted(set(after) ^ set(before)))
        assert err.strip(), argv
    return code


# ------------------------------------------------------------------ random argument lists
NUMBERS = ["0", "1", "2", "-1", "0.5", "nan", "inf", "-inf", "1e999", "x", "", " ", "٣",
           "１", "1_0", "+3", "99999999999999999999999999999999999"]
PATHS = ["s.rules", "demos.csv", "old.mcap", "missing.rules", "nodir/x.rules", "x.txt", ".",
         "out.rules", "out.json", "out.fll", "out.tex", "out.png", "out.graphml", "out.mcap",
         "out.csv", "out.npz", "run", "new-run", "s.rules.json"]
OPTIONS = {
    "show": ([], ["PATH"]),
    "convert": ([], ["PATH", "PATH"]),
    "example": (["-o"], []),
    "reduce": (["--to", "-o", "--seed"], ["PATH"]),
    "levels": (["--seed"], ["PATH"]),
    "similar": (["--threshold", "--method"], ["PATH", "PATH"]),
    "graph": (["--graphml", "--json", "--png", "--merge-threshold"], ["PATH"]),
    "learn": (["--stimuli", "--responses", "--task", "-o", "--terms", "--response-terms",
               "--seed", "--epochs"], ["PATH"]),
    "demo": (["--task", "--seconds", "--seed", "--start-angles", "--scale", "-o"], []),
    "simulate": (["--task", "--start-angle", "--seed", "--scale", "--seconds", "--mcap",
                  "--png"], ["PATH"]),
    "mcap-info": ([], ["PATH"]),
    "mcap-recover": ([], ["PATH", "PATH"]),
    "reproduce": (["--out", "--seed", "--workers", "--experiments"], []),
}
VALUES = {
    "--task": ["hallway", "circle", "ellipse", "obstacle", "moon"],
    "--method": ["lin-lee", "exact", "other"],
    "--stimuli": ["a,b", "a", "b,a", "nope", ",", ""],
    "--responses": ["y", "a", "nope", ""],
    "--experiments": ["experiment1", "experiment9"],
    "--start-angles": ["0,30", "nan", "10,x", ",", "1e999"],
}
SAFE = {  # values that keep a run short
    "--seconds": ["0.5", "1", "nan", "-1", "inf", "x", "0"],
    "--epochs": ["0", "1", "-1", "x"],
    "--terms": ["2", "0", "-1", "x", "100"],
    "--response-terms": ["2", "0", "x"],
}


@st.composite
def argv_lists(draw):
    command = draw(st.sampled_from(sorted(OPTIONS)))
    options, positionals = OPTIONS[command]
    argv = [command]
    argv += [draw(st.sampled_from(PATHS)) for _ in positionals[: draw(
        st.integers(0, len(positionals)))]]
    for opt in draw(st.lists(st.sampled_from(options), max_size=4, unique=True)) if options \
            else []:
        if opt in ("-o", "--graphml", "--json", "--png", "--mcap", "--out"):
            value = draw(st.sampled_from(PATHS))
        else:
            value = draw(st.sampled_from(SAFE.get(opt) or VALUES.get(opt) or NUMBERS))
        argv += [opt, value]
    if command == "demo" and "--seconds" not in argv:
        argv += ["--seconds", "0.5"]
    if command == "simulate" and "--seconds" not in argv:
        argv += ["--seconds", "1"]
    if command == "learn":
        for opt, value in (("--epochs", "1"), ("--terms", "2"), ("--response-terms", "2")):
            if opt not in argv:
                argv += [opt, value]
        argv.append("--no-progress")
    if command == "reproduce":
        argv.append("--no-progress")
    if draw(st.booleans()):  # shuffled: options before positionals, or a stray token
        argv = [argv[0], *draw(st.permutations(argv[1:]))]
    return argv


@SETTINGS
@given(argv=argv_lists())
def test_random_argument_lists(argv, capsys, monkeypatch):
    monkeypatch.setattr(robot.experiments.report, "reproduce", _fake_reproduce)
    _check(argv, capsys)


# ---------------------------------------------------------------- mutated input files
@st.composite
def mutations(draw, text: str):
    data = bytearray(text.encode("utf-8"))
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["delete", "insert", "replace", "truncate"]))
        i = draw(st.integers(0, len(data)))
        if kind == "truncate":
            del data[i:]
        elif kind == "delete":
            del data[i:i + draw(st.integers(1, 40))]
        else:
            piece = draw(st.sampled_from(
                [b"nan", b"1e999", b"-", b"9" * 400, b"\xef\xbb\xbf", b"\xff", b"\n", b"(",
                 b")", b"[" * 50, b"IF", b"THEN", b"AND", b"G(", b",", b"0", b"inf", b"\x00",
                 b'"', b"{", b"}"]))
            if kind == "replace":
                data[i:i + len(piece)] = piece
            else:
                data[i:i] = piece
    return bytes(data)


def _json_text() -> str:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "s.json"
        assert main(["convert", str(example_path("hallway_refined_8")), str(out)]) == 0
        return out.read_text(encoding="utf-8")


JSON = _json_text()


@SETTINGS
@given(data=mutations(RULES), command=st.sampled_from(["show", "convert", "levels", "simulate"]))
def test_mutated_rule_files(data, command, capsys):
    argv = {
        "show": ["show", "m.rules"],
        "convert": ["convert", "m.rules", "out.json"],
        "levels": ["levels", "m.rules"],
        "simulate": ["simulate", "m.rules", "--seconds", "0.5", "--mcap", "old.mcap"],
    }[command]
    _check_with_file("m.rules", data, argv, capsys)


@SETTINGS
@given(data=mutations(JSON), command=st.sampled_from(["show", "convert", "graph"]))
def test_mutated_json_files(data, command, capsys):
    argv = {
        "show": ["show", "m.json"],
        "convert": ["convert", "m.json", "out.fll"],
        "graph": ["graph", "m.json", "--json", "out.json", "--graphml", "out.graphml"],
    }[command]
    _check_with_file("m.json", data, argv, capsys)


@SETTINGS
@given(data=mutations(DEMOS))
def test_mutated_demonstrations(data, capsys):
    argv = ["learn", "m.csv", "--stimuli", "a,b", "--responses", "y", "--terms", "2",
            "--response-terms", "2", "--epochs", "1", "-o", "out.rules", "--no-progress"]
    _check_with_file("m.csv", data, argv, capsys)


def _check_with_file(name: str, data: bytes, argv: list[str], capsys) -> None:
    with _workspace() as folder:
        (folder / name).write_bytes(data)
        before = _snapshot(folder)
        code = main(argv)
        after = _snapshot(folder)
    err = capsys.readouterr().err
    assert code in (0, 1, 2), (argv, code, err)
    assert "internal error" not in err and "Traceback" not in err, (data[:200], err)
    if code == 2:
        assert after == before, (err, sorted(set(after) ^ set(before)))
