"""No planner module imports a private name of another module."""

from __future__ import annotations

import ast
from pathlib import Path

import planner

#: Private modules allowed across packages (none: rulebase.lazy and rulebase.validation are
#: public).
PENDING: set[str] = set()


def _private_imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            module = ("." * node.level) + (node.module or "")
            if module in PENDING:
                continue
            if any(part.startswith("_") and part != "__future__"
                   for part in (node.module or "").split(".")):
                found.append(f"{path.name}: from {module}")
            found += [f"{path.name}: {module}.{a.name}" for a in node.names
                      if a.name.startswith("_")]
        elif isinstance(node, ast.Import):
            found += [f"{path.name}: {a.name}" for a in node.names if a.name not in PENDING
                      and any(p.startswith("_") for p in a.name.split("."))]
    return found


def test_planner_imports_only_public_names():
    root = Path(planner.__file__).parent
    bad = [hit for f in sorted(root.glob("*.py")) for hit in _private_imports(f)]
    assert bad == []


def test_the_check_sees_a_private_import(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("from .ahc import _check_max as x\nfrom rulebase._lazy import y\n")
    assert _private_imports(f) == ["m.py: .ahc._check_max", "m.py: from rulebase._lazy"]
