"""The README's two commands are the ones CI runs, and its command table names real commands."""

from __future__ import annotations

import re
from pathlib import Path

from robot.cli import build_parser

ROOT = Path(__file__).parents[2]


def _top_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```bash\n(.*?)```", text, re.S)
    assert block, "README.md has no bash block at its top"
    return [line for line in block.group(1).splitlines() if line and not line.startswith("#")]


def test_readme_top_has_the_main_job_and_the_tests():
    main_job, tests = _top_commands()[:2]
    assert main_job.startswith("pip install -e . && fuzzy-skills reproduce --quick")
    assert tests == 'pip install -e ".[test]" && pytest'


def test_ci_runs_the_readme_commands():
    ci = (ROOT / ".ci" / "run").read_text()
    install, run = _top_commands()[1].split(" && ")
    # CI runs the README's install command (quietly) chained to its test command
    pattern = re.escape(install).replace(r"pip\ install", r"pip\ install(\ -q)?")
    assert re.search(pattern + r" && " + re.escape(run) + r"( |$)", ci, re.M), (install, run)
    assert "fuzzy-skills reproduce --quick" in ci


def test_readme_commands_exist():
    text = (ROOT / "README.md").read_text()
    named = set(re.findall(r"`fuzzy-skills ([a-z-]+)", text))
    named |= {c for row in re.findall(r"\| `fuzzy-skills show`, (.*?) \|", text)
              for c in re.findall(r"`([a-z-]+)`", row)}
    known = set(build_parser()._subparsers._group_actions[0].choices)
    assert named and named <= known, named - known


def test_readme_python_example_runs(tmp_path, monkeypatch):
    """The README's Python example, with one test of one trial (our own file, not user text)."""
    code = re.search(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S).group(1)
    small = code.replace("n_tests=10", "n_tests=1").replace("max_trials=100", "max_trials=1")
    assert small != code
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(small, "README.md", "exec"), namespace)
    assert namespace["skill"].n_srus > 8
    assert 8 in namespace["levels"]
