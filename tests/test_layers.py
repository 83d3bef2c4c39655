# SPDX-License-Identifier: Apache-2.0
"""The package layers, read from the source with ``ast`` (lazy imports inside functions included):
the cores and role shells never import the command-line layer, and no two packages import each other."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Source folder → the package it installs as (pyproject.toml's package-dir).
FOLDERS = {"models": "models", "bus": "bus", "supervisor": "supervisor", "agents": "agents", "simhost": "simhost",
           "deploy": "deploy", "coloco": "root"}  # fmt: skip
#: The root package's command line sits above deploy/; its other modules (errors, stats, yaml_files) below.
ROOT_CLI = {"coloco.cli", "coloco.__main__"}
BELOW_DEPLOY = ("models", "bus", "supervisor", "agents", "simhost")


def _package(module: str) -> str | None:
    """The package node of an imported ``coloco.…`` module name (None for other modules)."""
    parts = module.split(".")
    if parts[0] != "coloco":
        return None
    if module in ROOT_CLI:
        return "cli"
    if len(parts) > 1 and parts[1] in FOLDERS and parts[1] != "coloco":
        return parts[1]
    return "root"


def _imports(path: Path) -> list[str]:
    """Every module ``path`` imports, at any depth (``from coloco.deploy import x`` counts as coloco.deploy.x)."""
    out: list[str] = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out += [node.module] + [f"{node.module}.{a.name}" for a in node.names]
    return out


def _own_package(folder: str, path: Path) -> str:
    if folder != "coloco":
        return folder
    return "cli" if f"coloco.{path.stem}" in ROOT_CLI else "root"


def package_graph() -> dict[str, dict[str, list[str]]]:
    """package → imported package → the files that import it."""
    graph: dict[str, dict[str, list[str]]] = {}
    for folder in FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            own = _own_package(folder, path)
            for module in _imports(path):
                other = _package(module)
                if other is not None and other != own:
                    graph.setdefault(own, {}).setdefault(other, []).append(str(path.relative_to(ROOT)))
    return graph


@pytest.mark.parametrize("package", BELOW_DEPLOY)
def test_cores_and_role_shells_never_import_deploy(package: str) -> None:
    users = package_graph().get(package, {})
    assert "deploy" not in users and "cli" not in users, users.get("deploy", []) + users.get("cli", [])


def test_no_import_cycle_between_packages() -> None:
    graph = {p: set(deps) for p, deps in package_graph().items()}
    cycles: list[list[str]] = []

    def visit(node: str, path: list[str]) -> None:
        for nxt in sorted(graph.get(node, ())):
            if nxt in path:
                cycles.append([*path[path.index(nxt) :], nxt])
            elif len(path) < len(FOLDERS) + 1:
                visit(nxt, [*path, nxt])

    for start in sorted(graph):
        visit(start, [start])
    assert cycles == [], cycles


def test_the_walk_sees_the_known_edges() -> None:
    """The check is not vacuous: deploy imports every layer below it and the command line imports deploy."""
    graph = package_graph()
    assert set(BELOW_DEPLOY) <= set(graph["deploy"])
    assert "deploy" in graph["cli"]


def _role_shell_users() -> dict[str, list[str]]:
    """Role-shell module (``*_role``) → the core modules (neither deploy/ nor a role shell) importing it."""
    users: dict[str, list[str]] = {}
    for folder in BELOW_DEPLOY:
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path.stem.endswith("_role"):
                continue
            for module in _imports(path):
                parts = module.split(".")
                if len(parts) == 3 and parts[2].endswith("_role") and (ROOT / parts[1] / f"{parts[2]}.py").exists():
                    users.setdefault(module, []).append(str(path.relative_to(ROOT)))
    return users


def test_cores_never_import_a_role_shell() -> None:
    """Control logic depends on values and messages, never on the thin shells that put it on the bus."""
    assert _role_shell_users() == {}


def test_role_shells_are_thin() -> None:
    """A role shell holds wiring, not control logic: about 80 lines at most."""
    shells = [p for folder in BELOW_DEPLOY for p in (ROOT / folder).glob("*_role.py")]
    assert len(shells) >= 6  # agent base, LIP and WBC agents, LIP and PyBullet worlds, supervisor
    lengths = {str(p.relative_to(ROOT)): len(p.read_text(encoding="utf-8").splitlines()) for p in shells}
    assert {p: n for p, n in lengths.items() if n > 85} == {}
