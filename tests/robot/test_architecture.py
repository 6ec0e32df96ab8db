"""The import graph of the three packages: layers one way, no cycle, no private names.

ARCHITECTURE.md: ``rulebase`` imports neither of the others, ``planner`` imports ``rulebase``
only, ``robot`` may import both; no module imports a private name of another module.  Every
import counts, deferred ones inside functions too.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("rulebase", "planner", "robot")


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(module: str, level: int, name: str | None, is_package: bool) -> str:
    if level == 0:
        return name or ""
    base = module.split(".")
    if not is_package:
        base = base[:-1]
    base = base[: len(base) - (level - 1)] if level > 1 else base
    return ".".join([*base, name] if name else base)


def _project(name: str) -> str | None:
    """The project module that ``name`` (a dotted import) lands in, if any."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(module: str) -> list[tuple[str, str | None, int]]:
    """(imported module, imported name or None, line) for every import in ``module``."""
    path = MODULES[module]
    is_package = path.name == "__init__.py"
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, None, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(module, node.level, node.module, is_package)
            for a in node.names:
                sub = f"{target}.{a.name}"
                if sub in MODULES:
                    out.append((sub, None, node.lineno))
                else:
                    out.append((target, a.name, node.lineno))
    return out


def _graph() -> nx.DiGraph:
    g = nx.DiGraph()
    g.add_nodes_from(MODULES)
    for module in MODULES:
        for target, _, _ in _imports(module):
            hit = _project(target)
            if hit is not None and hit != module and not module.startswith(hit + "."):
                g.add_edge(module, hit)  # a package's own __init__ is not a cycle
    return g


def _package_of(module: str) -> str:
    return module.split(".")[0]


def test_no_import_cycle():
    cycles = [c for c in nx.simple_cycles(_graph()) if len(c) > 1]
    assert cycles == []


@pytest.mark.parametrize(
    ("package", "allowed"),
    [("rulebase", {"rulebase"}), ("planner", {"planner", "rulebase"})],
)
def test_layers_import_one_way(package, allowed):
    wrong = [
        (m, t)
        for m, t in _graph().edges
        if _package_of(m) == package and _package_of(t) not in allowed
    ]
    assert wrong == []


def test_no_private_name_crosses_modules():
    wrong = []
    for module in MODULES:
        for target, name, line in _imports(module):
            hit = _project(target)
            if hit is None or hit == module:
                continue
            private_module = any(
                p.startswith("_") and not p.startswith("__")
                for p in hit.split(".")[1:]
            ) and _package_of(hit) != _package_of(module)
            private_name = name is not None and name.startswith("_") and not name.startswith("__")
            if private_module or private_name:
                wrong.append(f"{module}:{line} imports {target}{'.' + name if name else ''}")
    assert wrong == []


#: The modules outside ``robot.experiments`` that may import it: the CLI's entry point.
EXPERIMENTS_USERS = {"robot.commands.reproduce"}


def test_only_the_cli_entry_point_imports_the_experiments():
    """``robot.experiments`` is the application over the library: the library does not
    import it (a command other than ``reproduce`` needing it would move what it needs into
    the library)."""
    wrong = sorted(
        f"{m} imports {t}"
        for m, t in _graph().edges
        if (t == "robot.experiments" or t.startswith("robot.experiments."))
        and not (m == "robot.experiments" or m.startswith("robot.experiments."))
        and m not in EXPERIMENTS_USERS
    )
    assert wrong == []
    assert any(t.startswith("robot.experiments") for _, t in _graph().out_edges(
        "robot.commands.reproduce")), "the check sees the entry point's import"


def test_no_shim_is_left_at_the_old_paths():
    assert "robot.experiment1" not in MODULES and "robot.report" not in MODULES
    assert "rulebase._lazy" not in MODULES and "rulebase._validation" not in MODULES
